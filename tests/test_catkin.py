"""The robot-PC install path (README "On the robot PC (ROS Noetic)"): this checkout in a catkin workspace's
src/, `catkin_make` builds it with the system's ROS (no venv), `source devel/setup.bash`, the C++
extension imports from the devel space, and `roslaunch telemoma demo.launch` runs teleop against the
simulator until Ctrl-C. catkin_lint finds no problem. Slow: a full C++ build (about 2-4 min on 2 cores)."""

import os
import re
import shutil
import signal
import subprocess
import time

import pytest

from conftest import ROOT, VENV_BIN, free_port

pytestmark = [pytest.mark.slow, pytest.mark.ros, pytest.mark.timeout(1800)]  # the build: minutes on 2 busy cores

# A robot PC's shell: the system's tools only (no venv, no pyenv shims, no ROS variables of the tests).
CLEAN_ENV = {"PATH": "/usr/sbin:/usr/bin:/sbin:/bin", "HOME": os.environ.get("HOME", "/root"), "LANG": "C.UTF-8"}


def need(*tools: str) -> None:
    missing = [t for t in tools if shutil.which(t, path=CLEAN_ENV["PATH"]) is None]
    if missing:
        pytest.fail(f"{', '.join(missing)} not found: run `make test` (scripts/setup.sh installs Debian's "
                    "catkin, catkin-tools and catkin-lint)")


def copy_checkout(dest: str) -> None:
    """The checkout as `git clone` gives it (tracked files plus new, not-ignored ones; no .venv, no build)."""
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True).stdout.decode().split("\0")
    os.makedirs(dest)
    for f in filter(None, files):
        src = os.path.join(ROOT, f)
        if not os.path.lexists(src):  # deleted in the work tree, not yet committed
            continue
        os.makedirs(os.path.dirname(os.path.join(dest, f)), exist_ok=True)
        if os.path.islink(src):
            os.symlink(os.readlink(src), os.path.join(dest, f))
        else:
            shutil.copy2(src, os.path.join(dest, f))


def in_ws(ws: str, script: str, timeout: float, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", script], cwd=ws, env=CLEAN_ENV, timeout=timeout, text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, **kw)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    need("catkin_make", "catkin_lint", "roslaunch", "git")
    ws = str(tmp_path_factory.mktemp("catkin_ws"))
    copy_checkout(os.path.join(ws, "src", "telemoma"))
    t0 = time.monotonic()
    r = in_ws(ws, "nice catkin_make -j2 2>&1", 1500)
    assert r.returncode == 0, r.stdout[-4000:]
    print(f"catkin_make took {time.monotonic() - t0:.0f} s")
    return ws  # under tmp_path's base: removed after a run that passed, kept to look at otherwise


def test_catkin_lint_is_clean() -> None:
    need("catkin_lint")
    r = subprocess.run(["catkin_lint", "--strict", ROOT], env=CLEAN_ENV, text=True, capture_output=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "found 0 problems" in r.stdout + r.stderr, r.stdout + r.stderr


def test_devel_space_imports_the_extension_with_the_system_python(workspace) -> None:
    r = in_ws(workspace, "source devel/setup.bash && python3 -c '"
                         "import sys, telemoma._kinematics as k, telemoma.paths as p; "
                         "print(sys.executable, k.__file__, p.project_root())'", 60)
    assert r.returncode == 0, r.stdout
    exe, ext, root = r.stdout.split()[-3:]
    assert exe.startswith("/usr/bin/python3")  # not a venv
    assert ext.startswith(os.path.join(workspace, "devel", "lib")), ext  # the catkin-built extension
    assert root == os.path.join(workspace, "src", "telemoma")  # configs/, urdf/ found in the package


def user_site_rosbags(workspace: str) -> str:
    """What `pip3 install --user rosbags` gives a robot PC: rosbags (pure Python) in a directory of its own;
    its imports (numpy, lz4, typing_extensions) come from Debian's packages."""
    target = os.path.join(workspace, "user-site")
    if not os.path.isdir(os.path.join(target, "rosbags")):
        r = subprocess.run([os.path.join(VENV_BIN, "pip"), "install", "-q", "--no-deps", "--target", target,
                            "rosbags"], text=True, capture_output=True, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
    return target


def test_roslaunch_demo_runs_from_the_workspace(workspace) -> None:
    port = free_port()
    env = dict(CLEAN_ENV, ROS_HOME=workspace, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
               PYTHONPATH=user_site_rosbags(workspace))
    script = f"source devel/setup.bash && exec roslaunch -p {port} telemoma demo.launch robot:=tiago"
    p = subprocess.Popen(["bash", "-c", script], cwd=workspace, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, start_new_session=True)
    lines = []
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:  # teleop says which device drives what once the session runs
            line = p.stdout.readline()
            if not line and p.poll() is not None:
                break
            lines.append(line)
            if "telemoma.teleop: device vr (vr) drives" in line:
                break
        out = "".join(lines)
        if "drives base" not in out:  # say where the workspace's python3 found the package and its messages
            where = in_ws(workspace, "source devel/setup.bash && python3 -c 'import telemoma.msgs as m; "
                                     "print(m.__file__, m.SOURCES)'; ls -la src/telemoma/python/telemoma/msgs", 60)
            pytest.fail(f"{out[-4000:]}\n--- diagnosis:\n{where.stdout}")
        # the teleop node's commands reach the simulator's topics (the base twist goes out every tick)
        echo = subprocess.run(["bash", "-c", "source devel/setup.bash && exec rostopic echo -n 1 /key_vel"],
                              cwd=workspace, env=env, capture_output=True, text=True, timeout=60)
        assert echo.returncode == 0 and "linear:" in echo.stdout, echo.stdout + echo.stderr
        os.killpg(p.pid, signal.SIGINT)  # Ctrl-C: roslaunch stops both nodes
        rest, _ = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(10)
    full = out + rest
    assert "Traceback" not in full, full[-4000:]
    ran = re.search(r"telemoma.teleop: ran (\d+) ticks", full)
    assert ran and int(ran.group(1)) > 0, full[-3000:]
    assert "telemoma sim: stopped" in full and "shutting down processing monitor" in full, full[-3000:]
