"""Shared fixtures: a private roscore on a free port for the whole test session, one rospy node
for the test process (rospy allows one per process), and child processes that are always reaped."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from typing import Dict, Iterator, List, Optional, Sequence

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared")
VENV_BIN = os.path.dirname(sys.executable)


def pytest_configure(config: pytest.Config) -> None:
    """A private base for tmp_path: pytest's default /tmp/pytest-of-USER keeps only the 3 newest runs, so on
    a machine where other pytest runs start meanwhile (other checkouts, other users of one account) a
    long test's temporary directory is deleted under it. `--basetemp` still wins."""
    if config.option.basetemp is None and not hasattr(config, "workerinput"):
        config.option.basetemp = tempfile.mkdtemp(prefix="telemoma-pytest-")
        config._telemoma_basetemp = config.option.basetemp  # type: ignore[attr-defined]


def pytest_unconfigure(config: pytest.Config) -> None:
    """Remove the private base after a run that passed; keep it (with what failed) otherwise."""
    base = getattr(config, "_telemoma_basetemp", None)
    if base and getattr(config, "_telemoma_passed", False):
        shutil.rmtree(base, ignore_errors=True)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    session.config._telemoma_passed = exitstatus == 0  # type: ignore[attr-defined]
    if exitstatus != 0 and getattr(session.config, "_telemoma_basetemp", None):
        print(f"\ntemporary files of this run kept in {session.config._telemoma_basetemp}")  # type: ignore


def pytest_collection_modifyitems(config: pytest.Config, items: List[pytest.Item]) -> None:
    """A test that uses the private roscore needs ROS: mark it `ros` (the Python 3.8 leg deselects those)."""
    for item in items:
        if {"ros_master", "ros_node"} & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.ros)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _master_up(uri: str) -> bool:
    import xmlrpc.client

    try:
        code, _, _ = xmlrpc.client.ServerProxy(uri).getSystemState("/probe")
        return code == 1
    except OSError:
        return False


@pytest.fixture(scope="session")
def ros_master() -> Iterator[str]:
    """ROS_MASTER_URI of a private roscore, exported to this process and its children."""
    if shutil.which("roscore") is None:
        pytest.fail("roscore not found: run `make test` (scripts/setup.sh installs Debian's ros-core)")
    port = free_port()
    uri = f"http://127.0.0.1:{port}"
    home = tempfile.mkdtemp(prefix="telemoma-ros-")
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOME=home, ROS_IP="127.0.0.1")
    env.pop("ROS_HOSTNAME", None)
    proc = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 30
    while not _master_up(uri):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"roscore on port {port} did not come up")
        time.sleep(0.1)
    os.environ.update(ROS_MASTER_URI=uri, ROS_HOME=home, ROS_IP="127.0.0.1")
    os.environ.pop("ROS_HOSTNAME", None)
    yield uri
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
    shutil.rmtree(home, ignore_errors=True)


@pytest.fixture(scope="session")
def ros_node(ros_master: str) -> str:
    """The test process's own rospy node (initialised once: rospy allows one node per process)."""
    import rospy

    rospy.init_node("telemoma_tests", anonymous=True, disable_signals=True)
    return rospy.get_name()


class Processes:
    """Child processes (nodes, CLIs) started by a test, killed at its end."""

    def __init__(self) -> None:
        self.procs: List[subprocess.Popen] = []

    def start(self, args: Sequence[str], env: Optional[Dict[str, str]] = None, **kw: object) -> subprocess.Popen:
        full_env = dict(os.environ)
        full_env.update(env or {})
        full_env.setdefault("PYTHONUNBUFFERED", "1")
        kw.setdefault("stdout", subprocess.PIPE)
        kw.setdefault("stderr", subprocess.STDOUT)
        p = subprocess.Popen(list(args), env=full_env, start_new_session=True, text=True, **kw)  # type: ignore[arg-type]
        self.procs.append(p)
        return p

    def telemoma(self, *args: str, **kw: object) -> subprocess.Popen:
        return self.start([os.path.join(VENV_BIN, "telemoma"), *args], **kw)  # type: ignore[arg-type]

    def stop_all(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGINT)
                    p.wait(5)
                except (subprocess.TimeoutExpired, ProcessLookupError):
                    try:
                        os.killpg(p.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    p.wait(5)


@pytest.fixture(autouse=True)
def _fresh_node_parameters(request: pytest.FixtureRequest) -> Iterator[None]:
    """rospy keeps `_rate:=50`-style arguments on the master as ~parameters (as rosrun does): a test that
    starts teleop that way must not set the rate of every later teleop on the shared master."""
    yield
    if "ros_master" not in request.fixturenames and "ros_node" not in request.fixturenames:
        return
    import xmlrpc.client

    uri = os.environ.get("ROS_MASTER_URI", "")
    for name in ("/telemoma_teleop",):
        try:
            code, _, exists = xmlrpc.client.ServerProxy(uri).hasParam("/pytest", name)
            if code == 1 and exists:
                xmlrpc.client.ServerProxy(uri).deleteParam("/pytest", name)
        except OSError:
            pass


@pytest.fixture
def procs() -> Iterator[Processes]:
    p = Processes()
    yield p
    p.stop_all()


def wait_for(predicate, timeout: float = 10.0, interval: float = 0.02, what: str = "condition"):
    """Poll `predicate` until it returns a truthy value; fail the test with `what` on timeout."""
    deadline = time.monotonic() + timeout
    while True:
        v = predicate()
        if v:
            return v
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(interval)


@pytest.fixture
def shared_dir() -> str:
    """../shared (reference URDFs etc.), or skip with the reason when this checkout has none."""
    if not os.path.isdir(SHARED):
        pytest.skip(f"{SHARED} is absent: the upstream reference files live outside the project")
    return SHARED
