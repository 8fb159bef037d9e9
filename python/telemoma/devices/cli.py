"""List every input device type and whether its hardware/runtime is present and working.

Each device type's `probe()` is called (with a time limit); a device whose module is not part of
this installation says "not installed", and one whose probe fails says why - never a crash.
With --types, list the device types, the parts each can drive, and exit without probing. With
--params TYPE (or `all`), print the parameters each device type declares: name, allowed values,
default and meaning (--markdown: the tables in the README).
Exit code: 0, or 1 when a device type named on the command line is not present (absent, not
installed or failing); errors go to stderr.
"""

import argparse
import json
import sys
import threading
from dataclasses import asdict, dataclass
from typing import List, Optional

from ..config.fields import table
from .base import REPLAY_PARAMS
from .registry import DEVICE_TYPES, DeviceType, device_class

STATUSES = ("present", "absent", "not installed", "error")


@dataclass
class DeviceStatus:
    kind: str
    status: str  # one of STATUSES
    message: str
    summary: str


def probe_type(t: DeviceType, timeout: float = 10.0) -> DeviceStatus:
    """Import one device type and run its probe in a thread, so a hanging runtime cannot hang us."""
    result: List[DeviceStatus] = []

    def work() -> None:
        import importlib

        modname = f"telemoma.devices.{t.module}"
        try:
            mod = importlib.import_module(modname)
        except ImportError as exc:
            own = exc.name is not None and modname.startswith(exc.name)
            msg = "not installed (no module in this installation)" if own else f"missing dependency: {exc}"
            result.append(DeviceStatus(t.kind, "not installed", msg, t.summary))
            return
        except Exception as exc:  # a broken module must not break the listing
            result.append(DeviceStatus(t.kind, "error", f"import failed: {type(exc).__name__}: {exc}", t.summary))
            return
        cls = getattr(mod, t.cls, None)
        if cls is None:
            result.append(DeviceStatus(t.kind, "not installed", f"{modname} has no {t.cls} yet", t.summary))
            return
        try:
            p = cls.probe()
            result.append(DeviceStatus(t.kind, "present" if p.present else "absent", str(p.message), t.summary))
        except Exception as exc:
            result.append(DeviceStatus(t.kind, "error", f"probe failed: {type(exc).__name__}: {exc}", t.summary))

    th = threading.Thread(target=work, name=f"probe-{t.kind}", daemon=True)
    th.start()
    th.join(timeout)
    if not result:
        return DeviceStatus(t.kind, "error", f"probe did not answer within {timeout:.0f} s", t.summary)
    return result[0]


def probe_all(kinds: Optional[List[str]] = None, timeout: float = 10.0) -> List[DeviceStatus]:
    return [probe_type(DEVICE_TYPES[k], timeout) for k in (kinds or list(DEVICE_TYPES))]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("kinds", nargs="*", metavar="TYPE", help="device types to check (default: all)")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of a table")
    p.add_argument("--types", action="store_true", help="list device types and the parts they can drive")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for each probe (default 10)")
    p.add_argument("--params", metavar="TYPE", help="print the parameters a device type declares (all: every type)")
    p.add_argument("--markdown", action="store_true", help="with --params: Markdown tables (the README's)")


def params_text(kinds: List[str], markdown: bool = False) -> str:
    """The declared parameters of each device type (what the README's device tables show); the
    replay keys every device takes are listed once, at the end."""
    out = []
    for k in kinds:
        schema = device_class(k).PARAMS
        own = schema.only(n for n in schema.params if n not in REPLAY_PARAMS)
        if markdown:
            out.append(f"#### `{k}` ({DEVICE_TYPES[k].summary})\n\n{table(own, markdown=True)}\n")
        else:
            out.append(f"{k}: {DEVICE_TYPES[k].summary}\n{table(own)}\n")
    head = "#### every device: replaying a recording\n\n" if markdown else "every device: replaying a recording\n"
    out.append(head + table(REPLAY_PARAMS, markdown) + "\n")
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    unknown = [k for k in args.kinds if k not in DEVICE_TYPES]
    if unknown:
        print(f"error: unknown device type(s) {', '.join(unknown)}; known: {', '.join(DEVICE_TYPES)}",
              file=sys.stderr)
        return 2
    if not args.timeout > 0:
        print(f"error: --timeout must be > 0, got {args.timeout}", file=sys.stderr)
        return 2
    kinds = args.kinds or list(DEVICE_TYPES)
    if args.params is not None:
        if args.params != "all" and args.params not in DEVICE_TYPES:
            print(f"error: unknown device type {args.params}; known: {', '.join(DEVICE_TYPES)} (or all)",
                  file=sys.stderr)
            return 2
        print(params_text(list(DEVICE_TYPES) if args.params == "all" else [args.params], args.markdown), end="")
        return 0
    if args.types:
        rows = [{"kind": k, "drives": sorted(DEVICE_TYPES[k].drives), "summary": DEVICE_TYPES[k].summary}
                for k in kinds]
        if args.json:
            print(json.dumps(rows, indent=2))
        else:
            for r in rows:
                print(f"{r['kind']:<11} {r['summary']}\n{'':<11} drives: {', '.join(r['drives']) or 'safety only'}")
        return 0
    statuses = probe_all(kinds, args.timeout)
    if args.json:
        print(json.dumps([asdict(s) for s in statuses], indent=2))
    else:
        for s in statuses:
            print(f"{s.kind:<11} {s.status:<14} {s.message}")
    missing = [s.kind for s in statuses if s.status != "present"]
    if args.kinds and missing:  # asked about these devices: say so in the exit code too
        print(f"error: not present: {', '.join(missing)}", file=sys.stderr)
        return 1
    return 0
