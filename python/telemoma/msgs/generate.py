"""Generate the Python classes of the message packages Debian lacks (control_msgs, topic_tools' MuxSelect).

Uses Debian's genmsg/genpy. Actions are expanded the way genaction does (Goal, Result, Feedback and the
actionlib wrappers ActionGoal/ActionResult/ActionFeedback/Action), so the md5sums equal upstream ones.
Dependencies outside the shipped packages (std_msgs, trajectory_msgs, actionlib_msgs, geometry_msgs) are
read from the installed classes' definitions, so no .msg files of those packages are needed. A package
that is already installed for real is skipped, never shadowed. Also writes a .pth into the venv so
child processes (rostopic, rosbag, roslaunch nodes) import the generated packages too.

Usage: python -m telemoma.msgs.generate [--quiet] [--out DIR] [--force] [--no-pth]
"""

import argparse
import importlib
import os
import shutil
import sys
import sysconfig
import tempfile
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

from telemoma.errors import TelemomaError
from telemoma.msgs import DEFINITIONS_DIR, GENERATED_DIR, PACKAGES, installed_elsewhere, package_root

PTH_NAME = "telemoma_msgs.pth"
_SEPARATOR = "=" * 80


class GenerationError(TelemomaError, RuntimeError):
    pass


@dataclass
class PackageDefs:
    """The message and service texts of one package, actions already expanded."""

    name: str
    msgs: Dict[str, str] = field(default_factory=dict)  # short type -> .msg text
    srvs: Dict[str, str] = field(default_factory=dict)  # short type -> .srv text


def expand_action(name: str, text: str) -> Dict[str, str]:
    """The seven messages genaction makes from `name`.action."""
    parts = _split_action(text)
    if len(parts) != 3:
        raise GenerationError(f"{name}.action: expected goal --- result --- feedback, got {len(parts)} parts")
    goal, result, feedback = parts
    hdr = "Header header\n"
    return {
        f"{name}Goal": goal,
        f"{name}Result": result,
        f"{name}Feedback": feedback,
        f"{name}ActionGoal": f"{hdr}actionlib_msgs/GoalID goal_id\n{name}Goal goal\n",
        f"{name}ActionResult": f"{hdr}actionlib_msgs/GoalStatus status\n{name}Result result\n",
        f"{name}ActionFeedback": f"{hdr}actionlib_msgs/GoalStatus status\n{name}Feedback feedback\n",
        f"{name}Action": (f"{name}ActionGoal action_goal\n{name}ActionResult action_result\n"
                          f"{name}ActionFeedback action_feedback\n"),
    }


def _split_action(text: str) -> List[str]:
    parts: List[str] = [""]
    for line in text.splitlines(keepends=True):
        if line.strip() == "---":
            parts.append("")
        else:
            parts[-1] += line
    return parts


def load_definitions(package: str, root: str = DEFINITIONS_DIR) -> PackageDefs:
    pdir = os.path.join(root, package)
    if not os.path.isdir(pdir):
        raise GenerationError(f"no definitions for {package} in {root}")
    defs = PackageDefs(package)
    for sub, ext in (("msg", ".msg"), ("action", ".action"), ("srv", ".srv")):
        d = os.path.join(pdir, sub)
        if not os.path.isdir(d):
            continue
        for fname in sorted(os.listdir(d)):
            if not fname.endswith(ext):
                continue
            short = fname[: -len(ext)]
            with open(os.path.join(d, fname), encoding="utf-8") as f:
                text = f.read()
            if ext == ".msg":
                defs.msgs[short] = text
            elif ext == ".srv":
                defs.srvs[short] = text
            else:
                defs.msgs.update(expand_action(short, text))
    return defs


def _register_installed(ctx: object, full_type: str) -> None:
    """Register `full_type` and its dependencies from the installed genpy class's _full_text."""
    import genmsg.msg_loader as loader

    if ctx.is_registered(full_type):  # type: ignore[attr-defined]
        return
    pkg, short = full_type.split("/")
    try:
        cls = getattr(importlib.import_module(f"{pkg}.msg"), short)
    except (ImportError, AttributeError) as exc:
        deb = "python3-" + pkg.replace("_", "-")
        raise GenerationError(f"dependency {full_type} is not importable ({exc}); install {deb}") from exc
    chunks = cls._full_text.split(_SEPARATOR)
    texts = {full_type: chunks[0]}
    for chunk in chunks[1:]:
        head, _, body = chunk.strip("\n").partition("\n")
        if not head.startswith("MSG: "):
            raise GenerationError(f"unexpected section {head!r} in {full_type}'s definition")
        texts[head[5:].strip()] = body
    for name, text in texts.items():
        if not ctx.is_registered(name):  # type: ignore[attr-defined]
            loader.load_msg_from_string(ctx, text, name)


def _external_types(defs: PackageDefs) -> List[str]:
    import genmsg.msg_loader as loader
    from genmsg import base as gbase
    from genmsg import msgs as gmsgs

    ctx = loader.MsgContext.create_default()
    found: List[str] = []
    texts = list(defs.msgs.items()) + [(k + "Request", v.split("\n---")[0]) for k, v in defs.srvs.items()]
    texts += [(k + "Response", v.split("---", 1)[1] if "---" in v else "") for k, v in defs.srvs.items()]
    for short, text in texts:
        spec = loader.load_msg_from_string(ctx, text, f"{defs.name}/{short}")
        for t in spec.types:
            bare = gmsgs.resolve_type(gmsgs.bare_msg_type(t), defs.name)
            if gmsgs.is_builtin(bare) or bare.startswith(defs.name + "/") or bare in found:
                continue
            if gbase.SEP not in bare:
                continue
            found.append(bare)
    return found


def generate_package(defs: PackageDefs, out_root: str) -> List[str]:
    """Write `<out_root>/<pkg>/{__init__,msg/*,srv/*}.py`; returns the full type names written."""
    import genmsg.msg_loader as loader
    import genpy.generator as gen

    ctx = loader.MsgContext.create_default()
    for ext in _external_types(defs):
        _register_installed(ctx, ext)
    specs = {}
    for short, text in defs.msgs.items():
        full = f"{defs.name}/{short}"
        specs[short] = loader.load_msg_from_string(ctx, text, full)
        ctx.register(full, specs[short])
    pkg_dir = os.path.join(out_root, defs.name)
    written: List[str] = []
    os.makedirs(pkg_dir, exist_ok=True)
    with open(os.path.join(pkg_dir, "__init__.py"), "w", encoding="utf-8") as f:
        f.write("# Generated by telemoma.msgs.generate; do not edit.\n")
    for sub, items in (("msg", sorted(specs)), ("srv", sorted(defs.srvs))):
        if not items:
            continue
        sdir = os.path.join(pkg_dir, sub)
        os.makedirs(sdir, exist_ok=True)
        for short in items:
            full = f"{defs.name}/{short}"
            if sub == "msg":
                lines = gen.msg_generator(ctx, specs[short], {})
            else:
                spec = loader.load_srv_from_string(ctx, defs.srvs[short], full)
                lines = gen.srv_generator(ctx, spec, {})
            with open(os.path.join(sdir, f"_{short}.py"), "w", encoding="utf-8") as f:
                f.write("\n".join(lines) + "\n")
            written.append(full)
        with open(os.path.join(sdir, "__init__.py"), "w", encoding="utf-8") as f:
            f.writelines(f"from ._{short} import *\n" for short in items)
    return written


def venv_site_packages() -> str:
    return sysconfig.get_paths()["purelib"]


def write_pth(roots: Sequence[str], site_dir: Optional[str] = None) -> Optional[str]:
    """A .pth in the interpreter's site-packages listing `roots`; None when not writable (not fatal)."""
    site_dir = site_dir or venv_site_packages()
    path = os.path.join(site_dir, PTH_NAME)
    try:
        if not roots:
            if os.path.exists(path):
                os.remove(path)
            return None
        with open(path, "w", encoding="utf-8") as f:
            f.writelines(os.path.abspath(r) + "\n" for r in roots)
        return path
    except OSError:
        return None


def generate(out_dir: str = GENERATED_DIR, force: bool = False, pth: bool = True,
             log=print) -> Dict[str, List[str]]:
    """Generate every shipped package not installed for real. Returns {package: [types]}."""
    result: Dict[str, List[str]] = {}
    roots: List[str] = []
    for package in PACKAGES:
        real = None if force else installed_elsewhere(package)
        if real is not None:
            log(f"{package}: using the installed package at {real} (not generating)")
            continue
        defs = load_definitions(package)
        root = package_root(package, out_dir)
        # Write into a temporary sibling first so a failed run never leaves a half package behind.
        os.makedirs(out_dir, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=f".{package}-", dir=out_dir)
        try:
            types = generate_package(defs, tmp)
            if os.path.isdir(root):
                shutil.rmtree(root)
            os.makedirs(root)
            os.replace(os.path.join(tmp, package), os.path.join(root, package))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        result[package] = types
        roots.append(root)
        log(f"{package}: generated {len(types)} types into {root}")
    if pth:
        where = write_pth(roots)
        if where:
            log(f"wrote {where}")
        elif roots:
            log(f"warning: could not write {PTH_NAME} into {venv_site_packages()}; child processes "
                f"need PYTHONPATH={os.pathsep.join(roots)}")
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m telemoma.msgs.generate",
                                     description=__doc__.strip().split("\n\n")[0])
    parser.add_argument("--quiet", action="store_true", help="print only errors")
    parser.add_argument("--out", default=GENERATED_DIR, help=f"output directory (default {GENERATED_DIR})")
    parser.add_argument("--force", action="store_true",
                        help="generate even where a real package is installed (for tests)")
    parser.add_argument("--no-pth", action="store_true", help="do not write the .pth into site-packages")
    args = parser.parse_args(argv)
    try:
        import genmsg  # noqa: F401
        import genpy  # noqa: F401
    except ImportError as exc:
        print(f"error: genmsg/genpy not importable ({exc}): install python3-genmsg python3-genpy "
              f"(make setup does)", file=sys.stderr)
        return 1
    log = (lambda *_a, **_k: None) if args.quiet else print
    try:
        generate(os.path.abspath(args.out), force=args.force,
                 pth=not args.no_pth and os.path.abspath(args.out) == GENERATED_DIR, log=log)
    except Exception as exc:  # genmsg raises many kinds; the user needs the message, not a trace
        print(f"error: message generation failed: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
