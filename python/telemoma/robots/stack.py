"""A private ROS stack for the demo and the loop benchmark: a roscore on a free port (or a given
master) plus the fake-controller simulator as child processes, always cleaned up.

Never touches an existing master unless one is given explicitly: the private master's URI is put
into this process's environment (rospy reads it at init) and the children's.
"""

import logging
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import xmlrpc.client
from typing import List, Optional

from .base import RobotError

log = logging.getLogger("telemoma.stack")


class StackError(RobotError):
    """The private roscore or the simulator could not be started."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def master_up(uri: str) -> bool:
    try:
        code, _, _ = xmlrpc.client.ServerProxy(uri).getSystemState("/telemoma_stack")
        return code == 1
    except (OSError, xmlrpc.client.Error):
        return False


def _stop(proc: Optional[subprocess.Popen], name: str, timeout: float = 5.0) -> None:
    if proc is None or proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait)
            return
        except subprocess.TimeoutExpired:
            log.warning("%s (pid %d) did not exit on %s", name, proc.pid, sig.name)


class SimStack:
    """`with SimStack("tiago") as uri:` -> a private roscore + `telemoma sim --robot tiago`."""

    def __init__(self, robot: str, master: Optional[str] = None, sim_args: Optional[List[str]] = None,
                 start_sim: bool = True, timeout: float = 20.0) -> None:
        self.robot = robot
        self.master = master
        self.sim_args = list(sim_args or [])
        self.start_sim = start_sim
        self.timeout = timeout
        self.roscore: Optional[subprocess.Popen] = None
        self.sim: Optional[subprocess.Popen] = None
        self.home = tempfile.mkdtemp(prefix="telemoma-stack-")
        self.sim_log = os.path.join(self.home, "sim.log")
        self.uri = ""
        self._saved_env = {k: os.environ.get(k) for k in ("ROS_MASTER_URI", "ROS_HOME", "ROS_IP", "ROS_HOSTNAME")}

    # --------------------------------------------------------------------------------- start
    def __enter__(self) -> str:
        try:
            self.start()
        except BaseException:
            self.close()
            raise
        return self.uri

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        if self.master:
            self.uri = self.master
            if not master_up(self.uri):
                raise StackError(f"no ROS master answers at {self.uri} (given with --master)")
            os.environ["ROS_MASTER_URI"] = self.uri
        else:
            self._start_roscore()
        if self.start_sim:
            self._start_sim()

    def _start_roscore(self) -> None:
        exe = shutil.which("roscore")
        if exe is None:
            raise StackError("roscore not found on PATH: run `make setup` (it installs Debian's ros-core), "
                             "or pass --master URI to use a running ROS master")
        port = free_port()
        self.uri = f"http://127.0.0.1:{port}"
        os.environ.update(ROS_MASTER_URI=self.uri, ROS_HOME=self.home, ROS_IP="127.0.0.1")
        os.environ.pop("ROS_HOSTNAME", None)
        self.roscore = subprocess.Popen([exe, "-p", str(port)], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.monotonic() + self.timeout
        while not master_up(self.uri):
            if self.roscore.poll() is not None:
                raise StackError(f"roscore on port {port} exited with code {self.roscore.returncode}")
            if time.monotonic() > deadline:
                raise StackError(f"roscore on port {port} did not answer within {self.timeout:.0f} s")
            time.sleep(0.1)
        log.info("private roscore at %s (pid %d)", self.uri, self.roscore.pid)

    def _start_sim(self) -> None:
        cmd = [sys.executable, "-m", "telemoma.cli", "sim", "--robot", self.robot] + self.sim_args
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        with open(self.sim_log, "w") as out:
            self.sim = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        time.sleep(0.2)
        if self.sim.poll() is not None:
            raise StackError(f"the simulator exited at once (code {self.sim.returncode}):\n{self.sim_tail()}")
        log.info("simulator `%s` started (pid %d, log %s)", " ".join(cmd[2:]), self.sim.pid, self.sim_log)

    def sim_tail(self, lines: int = 15) -> str:
        try:
            with open(self.sim_log) as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return ""

    def check_sim(self) -> None:
        if self.sim is not None and self.sim.poll() is not None:
            raise StackError(f"the simulator exited (code {self.sim.returncode}):\n{self.sim_tail()}")

    # --------------------------------------------------------------------------------- close
    def close(self) -> None:
        _stop(self.sim, "simulator")
        _stop(self.roscore, "roscore")
        self.sim = self.roscore = None
        for k, v in self._saved_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        shutil.rmtree(self.home, ignore_errors=True)
