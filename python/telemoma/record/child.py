"""The recorder process: everything heavy about recording runs here, off the control process's GIL.

The control process (`link.ProcLink`) sends batches of small records over a pipe: each control
tick's action and observation, device raw messages already serialised, and the episode's open and
close. This process subscribes to the cameras, /tf, /tf_static and the joint states itself (raw
bytes through rospy.AnyMsg: nothing is deserialised but the joint states), converts ticks into
telemoma_msgs, serialises, and writes the bag with the same `BagWriter` (bounded queue, 0.5 s
flush). It answers with its log lines, its drops, write errors and each closed episode's metadata.
It runs at a lower CPU priority than the control loop (nice, SCHED_BATCH): on a busy machine the
loop gets the CPU first, and a recorder that cannot keep up drops (counted) rather than slowing it.
A control process killed with its process group kills this one too; one killed alone leaves an EOF
here: the open bag is closed as it stands (still *.active.bag) and the next start repairs it.
"""

import collections
import logging
import os
import pickle
import signal
import threading
import time
from types import SimpleNamespace
from typing import Any, Deque, Dict, List, Optional, Tuple

from . import convert, topics
from .metadata import EpisodeTally, episode_metadata
from .writer import BagWriter, Close, Item, Open

log = logging.getLogger("telemoma.record")
NICE = 10  # the recorder process's niceness above the control process's


class _Forward(logging.Handler):
    """Log records of this process -> the control process, which logs them as its own."""

    def __init__(self, send: Any) -> None:
        super().__init__(logging.INFO)
        self.send = send

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.send(("log", record.levelno, record.name, record.getMessage()))
        except Exception:  # noqa: BLE001 - the control process is gone
            pass


class Tick:
    """One control tick: expanded into Action + Observation on the writer thread, in tick order."""

    __slots__ = ("child", "tick", "t", "action", "obs", "tally")

    def __init__(self, child: "Child", tick: int, t: float, action: Any, obs: Any, tally: EpisodeTally) -> None:
        self.child, self.tick, self.t, self.action, self.obs, self.tally = child, tick, t, action, obs, tally

    def messages(self) -> List[Tuple[str, Any]]:
        from ..channel.schema import Observation

        c = self.child
        _tally(self.tally, self.action, self.t)
        obs = None
        if self.obs is not None:
            arms, bp, bv, torso, head = self.obs
            obs = Observation(stamp=0.0, arms=arms, base_pose=bp, base_velocity=bv, torso=torso, head=head)
            for side, st in arms.items():
                c.frames[side] = st.frame
        return [(topics.ACTION, convert.action_msg(self.action, self.tick, self.t, c.frames)),
                (topics.OBSERVATION, convert.observation_msg(obs, self.tick, self.t, c.joints_at(self.t)))]


def _tally(t: EpisodeTally, action: Any, now: float) -> None:
    """Per-episode counts (writer thread, in tick order)."""
    if t.ticks == 0:
        t.first_tick = now
        t.prev_engaged = {}
    t.ticks += 1
    t.last_tick = now
    for part in action.stale:
        t.stale_parts[part] = t.stale_parts.get(part, 0) + 1
        if t.prev_engaged.get(part):
            t.stale_while_engaged += 1
    for side, a in action.arms.items():
        t.prev_engaged[f"{side}_arm"] = a.engaged
    t.prev_engaged["base"] = bool(action.base.any())


class Child:
    def __init__(self, conn: Any, cfg: Dict[str, Any]) -> None:
        self.conn = conn
        self.cfg = cfg
        self._send_lock = threading.Lock()
        self.writer = BagWriter(maxsize=int(cfg["queue_size"]), flush_s=float(cfg["flush_s"]),
                                on_error=lambda text: self.send(("error", text)))
        self.recording = False
        self.tally = EpisodeTally()
        self.dropped_at_open: Dict[str, int] = {}
        self.frames: Dict[str, str] = {}
        self.joints: Deque[Tuple[float, Any]] = collections.deque(maxlen=200)
        self.types: Dict[str, Any] = {}  # (md5, full text) -> the stand-in class rosbag needs
        self._warned: Dict[str, bool] = {}
        self._subs: List[Any] = []
        self._reported: Dict[str, int] = {}

    def send(self, msg: Any) -> None:
        data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
        with self._send_lock:
            self.conn.send_bytes(data)

    # ------------------------------------------------------------------ ROS side
    def subscribe(self) -> None:
        import rospy

        rospy.init_node("telemoma_recorder", anonymous=True, disable_signals=True, log_level=rospy.WARN)
        for topic, typ, md5 in self.cfg["subscriptions"]:
            self._subs.append(rospy.Subscriber(topic, rospy.AnyMsg, self._on_ros, callback_args=(topic, typ, md5),
                                               queue_size=10, buff_size=1 << 24))

    def _on_ros(self, msg: Any, args: Tuple[str, str, str]) -> None:
        topic, typ, md5 = args
        hdr = getattr(msg, "_connection_header", None) or {}
        if hdr.get("type") != typ or hdr.get("md5sum") != md5:
            if not self._warned.get(topic):
                self._warned[topic] = True
                log.warning("%s: publisher sends %s (md5 %s), expected %s: not recorded", topic, hdr.get("type"),
                            hdr.get("md5sum"), typ)
            return
        now = time.time()
        if typ == topics.JOINT_STATE:
            from sensor_msgs.msg import JointState

            js = JointState()
            js.deserialize(msg._buff)
            self.joints.append((now, (js.name, js.position, js.velocity)))
        if self.recording:
            pytype = self._pytype(md5, hdr.get("message_definition", ""))
            self.writer.submit(Item(topic, (typ, msg._buff, md5, pytype), now, raw=True))

    def joints_at(self, t: float) -> Any:
        """The newest joint state received at or before `t` (never a later one), or None."""
        for stamp, js in reversed(self.joints):
            if stamp <= t:
                return js
        return None

    def _pytype(self, md5: str, text: str) -> Any:
        key = md5 + text
        p = self.types.get(key)
        if p is None:
            p = self.types[key] = SimpleNamespace(_md5sum=md5, _full_text=text)
        return p

    # ------------------------------------------------------------------ records from the control process
    def handle(self, op: Tuple[Any, ...]) -> bool:
        kind = op[0]
        w = self.writer
        if kind == "tick":
            _, tick, t, action, obs = op
            if self.recording:
                w.submit(Item(topics.ACTION, Tick(self, tick, t, action, obs, self.tally), t))
        elif kind in ("raw", "must"):  # must: the episode's own messages, never dropped (waits for room)
            _, topic, (typ, data, md5, text), t, header = op
            item = Item(topic, (typ, data, md5, self._pytype(md5, text)), t, raw=True, header=header)
            if kind == "must":
                if not w.control(item, timeout=30.0):
                    log.error("recorder: cannot queue %s (queue full for 30 s)", topic)
            elif self.recording:
                w.submit(item)
        elif kind == "open":
            self.tally = EpisodeTally()
            self.frames = {}
            self.dropped_at_open = dict(w.stats.dropped)
            self.recording = True
            if not w.control(Open(op[1]), timeout=30.0):
                log.error("recorder: cannot open %s (queue full)", op[1])
        elif kind == "close":
            self.recording = False
            self._close(op[1], op[2])
        elif kind == "stop":
            return False
        return True

    def _close(self, seq: int, info: Dict[str, Any]) -> None:
        tally, at_open = self.tally, self.dropped_at_open
        out: Dict[str, Any] = {}

        def last(counts: Dict[str, Any]) -> Any:
            dropped = dict(info["dropped"])
            for k, v in self.writer.stats.dropped.items():
                if v - at_open.get(k, 0):
                    dropped[k] = dropped.get(k, 0) + v - at_open.get(k, 0)
            meta = episode_metadata(info["base_meta"], info["index"], info["event"], info["start"], info["end"],
                                    tally, counts, dropped, info["overruns"], info["quality"])
            out["meta"] = meta
            msg = convert.episode_msg(info["index"], info["event"], info["robot"], info["task"], info["operator"],
                                      __import__("json").dumps(meta), info["end"])
            return topics.EPISODE, msg, info["end"]

        def done(path: Optional[str]) -> None:
            self.send(("closed", seq, path, out.get("meta"), tally.ticks))

        if not self.writer.control(Close(info["final"], last, done), timeout=30.0):
            log.error("recorder: cannot close episode %s (queue full)", info["index"])
            self.send(("closed", seq, None, None, tally.ticks))

    def report_drops(self) -> None:
        d = dict(self.writer.stats.dropped)
        if d != self._reported:
            self._reported = d
            self.send(("dropped", d))

    def run(self) -> None:
        stop = threading.Event()

        def reporter() -> None:
            while not stop.wait(0.5):
                self.report_drops()

        threading.Thread(target=reporter, name="telemoma-recorder-report", daemon=True).start()
        while True:
            try:
                data = self.conn.recv_bytes()
            except (EOFError, OSError):
                log.warning("recorder: the control process went away; the open episode stays unfinished")
                break
            if not all(self.handle(op) for op in pickle.loads(data)):
                break
        for s in self._subs:
            s.unregister()
        self.writer.stop(timeout=60.0)
        stop.set()
        self.report_drops()


def yield_cpu(nice: int) -> None:
    """Let the control loop have the CPU first: a lower priority (nice) and SCHED_BATCH, so the
    scheduler never preempts a running control thread to wake this process (Linux; else nice only)."""
    try:
        os.nice(nice)
    except OSError:
        pass
    batch = getattr(os, "SCHED_BATCH", None)
    if batch is not None:
        try:
            os.sched_setscheduler(0, batch, os.sched_param(0))
        except OSError:
            pass


def main(fd: int) -> int:
    """`python -m telemoma.record.child FD`: FD is this end of the control process's socket pair."""
    from multiprocessing.connection import Connection

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group: the control process ends us
    conn = Connection(fd)
    cfg = pickle.loads(conn.recv_bytes())
    yield_cpu(int(cfg.get("nice", NICE)))
    try:
        child = Child(conn, cfg)
        root = logging.getLogger("telemoma")
        root.handlers = [_Forward(child.send)]
        root.setLevel(logging.INFO)
        root.propagate = False
        import rosbag  # noqa: F401

        convert._msgs()
        child.writer.start()
        if cfg["ros"]:
            child.subscribe()
    except Exception as exc:  # noqa: BLE001 - reported to the control process, which says why
        conn.send_bytes(pickle.dumps(("failed", f"{type(exc).__name__}: {exc}")))
        return 1
    child.send(("ready", os.getpid()))
    child.run()
    if cfg["ros"]:
        import rospy

        rospy.signal_shutdown("recorder finished")
    try:
        child.send(("bye",))
    except OSError:
        pass
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main(int(sys.argv[1])))
