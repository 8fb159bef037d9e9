"""Test rig for the remote channel: `telemoma sim` and `telemoma remote serve` as child processes,
the operator's RemoteLink in the test process (another process than the server), odometry watched
at the simulator; the robot operator's approval page as its script uses it."""

import json
import os
import ssl
import subprocess
import threading
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from conftest import free_port, wait_for
from telemoma.channel.schema import Action, ArmAction
from telemoma.remote.auth import read_token
from telemoma.remote.client import ClientSettings, RemoteLink


class RobotSide:
    """`telemoma remote serve` with its own token, certificate and log file."""

    def __init__(self, procs: Any, tmp: str, robot: str = "tiago", extra: Sequence[str] = (),
                 port: Optional[int] = None, dry_run: bool = False, host: str = "127.0.0.1",
                 prefix: Sequence[str] = (), stdin: bool = False) -> None:
        self.tmp, self.robot, self.procs, self.extra, self.dry_run, self.host = tmp, robot, procs, extra, dry_run, host
        self.prefix = list(prefix)
        self.stdin = stdin
        self.port = port or free_port()
        self.token_path = os.path.join(tmp, "robot-token")
        self.cert_dir = os.path.join(tmp, "certs")
        self.log_path = os.path.join(tmp, "serve.log")
        self.proc: Optional[subprocess.Popen] = None
        self.start()

    def start(self) -> None:
        log = open(self.log_path, "a")
        args = ["remote", "serve", "--robot", self.robot, "--host", self.host, "--port", str(self.port),
                "--token-file", self.token_path, "--cert-dir", self.cert_dir, *self.extra]
        if self.dry_run:
            args.append("--dry-run")
        env = {"XDG_CONFIG_HOME": os.path.join(self.tmp, "robot-cfg")}
        kw = {"stdin": subprocess.PIPE} if self.stdin else {"stdin": subprocess.DEVNULL}
        if self.prefix:
            from conftest import VENV_BIN

            self.proc = self.procs.start(self.prefix + [os.path.join(VENV_BIN, "telemoma"), *args], stdout=log,
                                         stderr=subprocess.STDOUT, env=env, **kw)
        else:
            self.proc = self.procs.telemoma(*args, stdout=log, stderr=subprocess.STDOUT, env=env, **kw)
        n = self.text().count("listening on")
        wait_for(lambda: self.text().count("listening on") > n or self.proc.poll() is not None, 40,
                 what="remote serve to listen")
        assert self.proc.poll() is None, self.text()[-3000:]

    def command(self, line: str) -> None:
        """A line on the robot operator's console (stdin)."""
        assert self.proc is not None and self.proc.stdin is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def stop(self) -> None:
        import signal

        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            self.proc.wait(15)

    def text(self) -> str:
        with open(self.log_path) as f:
            return f.read()

    @property
    def url(self) -> str:
        return f"wss://{self.host}:{self.port}"

    def link(self, name: str = "tester", video: Optional[List[Dict[str, Any]]] = None, wait: bool = True,
             url: str = "") -> RemoteLink:
        s = ClientSettings(url=url or self.url, token=read_token(self.token_path), name=name,
                           known_hosts=os.path.join(self.tmp, "known_robots"), video=video or [])
        link = RemoteLink(s)
        link.start()
        if wait:
            wait_for(lambda: link.welcomed.is_set() or link.fatal, 20, what="the welcome")
            assert not link.fatal, link.fatal
        return link


class Driver:
    """Sends one action per 10 ms, like the operator's control loop; what it sends can be changed."""

    def __init__(self, link: RemoteLink, arms: Sequence[str] = ("left", "right"), engaged: bool = False,
                 delta: Sequence[float] = (0.0,) * 6, base: Sequence[float] = (0.0,) * 3) -> None:
        self.link = link
        self.arms = list(arms)
        self.base = np.array(base, float)
        self.engaged = engaged
        self.delta = np.array(delta, float)
        self.estop = False
        self.sent = 0
        self.last_sent = 0.0
        self._stop = threading.Event()
        self.paused = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def action(self) -> Action:
        arms = {}
        for s in self.arms:
            a = ArmAction(mode="delta" if self.engaged else "hold", engaged=self.engaged)
            if self.engaged:
                a.delta = self.delta.copy()
            arms[s] = a
        src = {"base": "drv"}
        if self.engaged:
            src.update({f"{s}_arm": "drv" for s in self.arms})
        return Action(stamp=time.monotonic(), arms=arms, grippers={s: None for s in self.arms},
                      base=self.base.copy(), sources=src, estopped=self.estop)

    def _run(self) -> None:
        nxt = time.monotonic()
        while not self._stop.is_set():
            if not self.paused.is_set() and self.link.connected:
                self.link.send_action(self.action())
                self.sent += 1
                self.last_sent = time.monotonic()
            nxt += 0.01
            self._stop.wait(max(0.0, nxt - time.monotonic()))

    def stop(self) -> None:
        self._stop.set()
        self._t.join(2.0)


class Odometry:
    """The simulator's odometry twist, with receive times."""

    def __init__(self, topic: str = "/mobile_base_controller/odom") -> None:
        import rospy
        from nav_msgs.msg import Odometry as Odom

        self.lock = threading.Lock()
        self.samples: List[Tuple[float, float]] = []  # (monotonic, vx)
        self.sub = rospy.Subscriber(topic, Odom, self._cb, queue_size=50)

    def _cb(self, m: Any) -> None:
        with self.lock:
            self.samples.append((time.monotonic(), float(m.twist.twist.linear.x)))
            if len(self.samples) > 20000:
                del self.samples[:10000]

    def vx(self) -> float:
        with self.lock:
            return self.samples[-1][1] if self.samples else 0.0

    def stopped_since(self, t0: float, eps: float = 1e-3) -> Optional[float]:
        """Time after t0 of the first odometry sample at rest that stays at rest."""
        with self.lock:
            s = [x for x in self.samples if x[0] >= t0]
        for i, (t, v) in enumerate(s):
            if abs(v) < eps and all(abs(w) < eps for _, w in s[i:]):
                return t - t0
        return None

    def close(self) -> None:
        self.sub.unregister()


def start_sim(procs: Any, robot: str = "tiago", camera: bool = True, prefix: Sequence[str] = ()) -> Any:
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    args = ["-q", "sim", "--robot", robot] + (["--camera"] if camera else [])
    if prefix:
        from conftest import VENV_BIN

        return procs.start(list(prefix) + [os.path.join(VENV_BIN, "telemoma"), *args])
    return procs.telemoma(*args, stdout=subprocess.DEVNULL)


def page_url(side: RobotSide) -> str:
    """The approval page's URL with its token, as `remote serve` wrote it beside the token file."""
    path = os.path.join(side.tmp, "approval-url.txt")
    wait_for(lambda: os.path.exists(path), 20, what="the approval page URL file")
    assert os.stat(path).st_mode & 0o077 == 0  # only the user can read the token
    with open(path) as f:
        url = f.read().strip()
    assert url.startswith("https://127.0.0.1:") and "token=" in url, url  # loopback and TLS by default
    assert url.split("token=")[1] not in side.text()  # the token is never logged
    return url


def no_verify() -> ssl.SSLContext:
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    ctx.check_hostname = False
    ctx.verify_mode = ssl.CERT_NONE  # the robot's self-signed certificate
    return ctx


class PageSocket:
    """The page's WebSocket, as the page's script uses it."""

    def __init__(self, url: str, **kw: Any) -> None:
        from websockets.sync.client import connect

        base, token = url.split("/?token=")
        self.ws = connect(base.replace("https://", "wss://") + f"/ws?token={token}", ssl=no_verify(),
                          open_timeout=10, **kw)

    def state(self, pred: Callable[[Dict[str, Any]], bool], what: str) -> Dict[str, Any]:
        def one():
            m = json.loads(self.ws.recv(5))
            return m if m["type"] == "state" and pred(m) else None

        return wait_for(one, 15, interval=0.0, what=what)

    def ask(self, msg: Any) -> Dict[str, Any]:
        self.ws.send(json.dumps(msg))

        def one():
            m = json.loads(self.ws.recv(5))
            return m if m["type"] == "result" else None

        return wait_for(one, 10, interval=0.0, what=f"the answer to {msg}")

    def close(self) -> None:
        self.ws.close()
