"""Install metadata: pyproject.toml declares the runtime dependencies (base + extras) that scripts/setup.sh
installs, the Python 3.8 leg pins exactly their lower bounds, and `pip install .[vision]` into a clean
venv gives an importable package with a working `telemoma --help` (slow: builds the C++ extension)."""

import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT

tomllib = pytest.importorskip("tomllib", reason="tomllib is Python >= 3.11 (the main leg reads pyproject.toml)")


def project() -> dict:
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["project"]


def name_of(req: str) -> str:
    return re.split(r"[\s;<>=!~\[]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def pins(path: str) -> dict:
    out = {}
    with open(os.path.join(ROOT, path)) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            m = re.match(r"^([A-Za-z0-9_.-]+)==([0-9][^\s;]*)$", line)
            if m:
                out[m.group(1).lower().replace("_", "-")] = m.group(2)
    return out


def lower_bounds() -> dict:
    p = project()
    out = {}
    for req in p["dependencies"] + [r for rs in p["optional-dependencies"].values() for r in rs]:
        m = re.search(r">=\s*([0-9][^,;\s]*)", req)
        if m:
            out.setdefault(name_of(req), m.group(1))
    return out


def test_runtime_dependencies_and_extras_are_declared() -> None:
    p = project()
    assert {name_of(r) for r in p["dependencies"]} == {"numpy", "pyyaml", "rosbags"}
    assert {"vision", "vr", "devices", "web", "export", "ros"} <= set(p["optional-dependencies"])
    assert p["requires-python"] == ">=3.8"


def test_the_python38_leg_pins_exactly_the_declared_lower_bounds() -> None:
    oldest, bounds = pins("requirements-oldest.txt"), lower_bounds()
    assert {"numpy", "pyyaml", "python-can"} <= set(oldest)
    for name, version in oldest.items():
        assert bounds.get(name) == version, f"requirements-oldest.txt pins {name}=={version}, " \
                                            f"pyproject.toml declares >={bounds.get(name)}"


def test_nodeps_pins_match_the_vision_extra() -> None:
    vision = {name_of(r): r for r in project()["optional-dependencies"]["vision"]}
    for name, version in pins("requirements-nodeps.txt").items():
        assert name in vision and f"=={version}" in vision[name], (name, version, vision.get(name))


def test_setup_installs_the_declared_dependencies() -> None:
    out = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "deps.py"), "vision", "web"],
                         check=True, capture_output=True, text=True).stdout.split("\n")
    names = {name_of(r) for r in out if r}
    assert {"numpy", "pyyaml", "opencv-python-headless", "websockets"} <= names
    assert "mediapipe" not in names  # installed --no-deps from requirements-nodeps.txt
    bad = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "deps.py"), "nonsense"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown extra" in bad.stderr


@pytest.mark.slow
@pytest.mark.timeout(1800)  # downloads + a C++ build in pip's isolated environment
def test_pip_install_vision_into_a_clean_venv(tmp_path) -> None:
    """What a user without scripts/setup.sh does: a fresh venv, `pip install .[vision]` (the C++ extension
    built in pip's isolated build environment), then the package and its command work."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV", "ROS_"))}
    r = subprocess.run(["nice", py, "-m", "pip", "install", "-q", f"{ROOT}[vision]",
                        f"-Cbuild-dir={tmp_path / 'build'}"], env=env, cwd=str(tmp_path),
                       capture_output=True, text=True, timeout=1500)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    r = subprocess.run([str(venv / "bin" / "telemoma"), "--help"], env=env, cwd=str(tmp_path),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "usage: telemoma" in r.stdout, r.stdout + r.stderr
    # the package imports from the venv (not this checkout), with its extension and the vision stack
    code = ("import telemoma, telemoma._kinematics, cv2, mediapipe, yaml, numpy; "
            "from telemoma.devices.vision import mapping; print(telemoma.__file__)")
    r = subprocess.run([py, "-c", code], env=env, cwd=str(tmp_path), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().startswith(str(venv)), r.stdout
