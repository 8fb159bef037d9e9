"""One recorded teleoperation session: the episode state machine and the taps that feed the writer.

States: idle (nothing written) and recording (one open bag, DIR/episode_NNNN.active.bag). Events:
start (idle -> recording; while recording it is refused), success / failure (the bag is closed with
its final metadata and renamed DIR/episode_NNNN.bag), discard (closed and deleted). The session keeps
running between episodes. The bag is written by a separate recorder process (`child`, fed through
`link.ProcLink`), so image traffic and bag serialisation never take this process's GIL. Taps run on
their producers' threads and only enqueue (never wait):

- the control loop's tick: the consolidated action and the observation's fields (-> Action,
  Observation messages, converted in the recorder process);
- every device's `handle_raw` (live or replayed): its raw message on /telemoma/raw/<kind>/...
  (serialised on the device's thread);
- the recorder process subscribes itself (raw bytes, type name and md5 checked): cameras, /tf,
  /tf_static, the joint states.
"""

import json
import logging
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from ..channel.schema import Action
from . import convert, topics
from .link import ProcLink, RecorderStartError
from .metadata import QualitySettings, software_version
from .repair import repair_dir

log = logging.getLogger("telemoma.record")
GIL_SWITCH_S = 0.001
# episode buttons every device of a kind has: the phone and Quest pages' Rec / Success / Failure / Discard
DEFAULT_BUTTONS: Dict[str, Dict[Tuple[str, int], str]] = {
    "phone": {("joy", 3): "start", ("joy", 4): "success", ("joy", 5): "failure", ("joy", 6): "discard"},
    "quest_web": {("episode", 0): "start", ("episode", 1): "success", ("episode", 2): "failure",
                  ("episode", 3): "discard"},
}


class RecordError(RuntimeError):
    """The recording directory cannot be used; the message says why."""


@dataclass
class RecordSettings:
    directory: str
    task: str = ""
    operator: str = ""
    end_as: str = "success"  # what an episode still open when the session ends becomes
    start_now: bool = True  # the first episode starts with the session
    min_loop_hz: Optional[float] = None  # default: 90 % of the loop rate
    queue_size: int = 4000
    # device button -> episode event: {(device, raw topic, button index): event}
    buttons: Dict[Tuple[str, str, int], str] = field(default_factory=dict)


def check_directory(path: str) -> str:
    """Create DIR if needed and prove it is writable, or raise RecordError naming it."""
    path = os.path.abspath(path)
    try:
        os.makedirs(path, exist_ok=True)
        probe = os.path.join(path, f".telemoma-write-test-{os.getpid()}")
        with open(probe, "wb") as f:
            f.write(b"x")
        os.unlink(probe)
    except OSError as exc:
        raise RecordError(f"cannot record into {path}: {exc.strerror or exc}") from exc
    return path


def next_index(directory: str) -> int:
    best = 0
    for name in os.listdir(directory):
        if name.startswith("episode_"):
            digits = name[len("episode_"):len("episode_") + 4]
            if digits.isdigit():
                best = max(best, int(digits))
    return best + 1


def _raw(msg: Any) -> Tuple[str, bytes, str, str]:
    """A genpy message serialised (on the producer's thread): what the recorder writes as is."""
    import io

    buf = io.BytesIO()
    msg.serialize(buf)
    return (msg._type, buf.getvalue(), msg._md5sum, msg._full_text)


class RecordingSession:
    def __init__(self, settings: RecordSettings, session: Any, config_path: str, profile: Any) -> None:
        if settings.end_as not in ("success", "failure", "discard"):
            raise RecordError(f"--end-as must be success, failure or discard, got {settings.end_as!r}")
        unknown = sorted({d for d, _, _ in settings.buttons} - set(session.devices))
        if unknown:
            raise RecordError(f"--episode-button: no device named {unknown[0]!r} in this session "
                              f"(devices: {', '.join(session.devices) or 'none'})")
        self.settings = settings
        self.session = session  # teleop.TeleopSession
        self.profile = profile
        self.directory = check_directory(settings.directory)
        self.writer = ProcLink(maxsize=settings.queue_size)
        self._lock = threading.Lock()
        self.recording = False  # read by the taps without the lock (a bool is atomic)
        self.index = 0
        self._overruns_at_start = 0
        self._dropped_at_start: Dict[str, int] = {}
        self._start_wall = 0.0
        self._tick = 0
        self.episodes: List[Dict[str, Any]] = []  # metadata of the finished episodes
        self.finished = threading.Condition()
        self._switch = sys.getswitchinterval()
        rate = float(session.rate_hz)
        cams = {}
        for c in profile.cameras:
            for t in c.topics():
                cams[t] = c.min_rate_hz
        self.quality = QualitySettings(settings.min_loop_hz or 0.9 * rate, cams)
        self.base_meta = self._base_metadata(config_path)

    # ------------------------------------------------------------------ set-up
    def _base_metadata(self, config_path: str) -> Dict[str, Any]:
        try:
            with open(config_path, encoding="utf-8") as f:
                text = f.read()
        except OSError:
            text = ""
        kinds: Dict[str, int] = {}
        for dev in self.session.devices.values():
            kinds[dev.kind] = kinds.get(dev.kind, 0) + 1
        self._prefix = {name: dev.params.get("topic_prefix") or topics.raw_prefix(dev.kind, name, kinds[dev.kind] > 1)
                        for name, dev in self.session.devices.items()}
        devices = [{"name": n, "kind": d.kind, "parts": sorted(d.parts), "source": d.params.get("source", "live"),
                    "raw_prefix": self._prefix[n], "raw_topics": dict(d.RAW_TOPICS)}
                   for n, d in self.session.devices.items()]
        return {"robot": self.profile.name, "config": config_path, "config_text": text, "devices": devices,
                "task": self.settings.task, "operator": self.settings.operator, "software": software_version(),
                "rate_hz": float(self.session.rate_hz), "arms": list(self.profile.arms),
                "cameras": [{"name": c.name, "color": c.color, "depth": c.depth, "frame": c.frame}
                            for c in self.profile.cameras]}

    def start(self, ros: bool = True) -> None:
        """Repair what a killed recorder left, start the writer and install the taps."""
        # Import the bag writer and our message classes here, once, before any thread needs them:
        # telemoma.msgs adjusts sys.path while it activates, which a concurrent import could trip over.
        try:
            import rosbag  # noqa: F401

            convert._msgs()
        except ImportError as exc:
            raise RecordError(f"cannot record: {exc}") from exc
        for path, outcome in repair_dir(self.directory):
            log.warning("repaired an unfinished recording: %s (%s)", path, outcome)
        try:
            self.writer.start(self._subscriptions() if ros else [], ros)
        except RecorderStartError as exc:
            raise RecordError(f"cannot record: {exc}") from exc
        # The sender and reader threads share the GIL with the control loop: a short switch interval
        # (default 5 ms) bounds how long the loop can wait for it behind them.
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, GIL_SWITCH_S))
        for name, dev in self.session.devices.items():
            self._tap_device(name, dev)
        self.session.loop.add_tick_listener(self.on_tick)
        if self.settings.start_now:
            ok, msg = self.request("start", "session")
            if not ok:
                log.error("%s", msg)

    def _tap_device(self, name: str, dev: Any) -> None:
        from .taps import raw_message

        prefix = self._prefix[name]
        types = dict(dev.RAW_TOPICS)
        orig = dev.handle_raw
        offset = time.time() - time.monotonic()
        buttons = dict(DEFAULT_BUTTONS.get(dev.kind, {}))
        buttons.update({(t, i): e for (d, t, i), e in self.settings.buttons.items() if d == name})
        for t, i in buttons:
            if types.get(t) not in ("sensor_msgs/Joy",):
                raise RecordError(f"--episode-button {name}:{t}:{i}: {name} ({dev.kind}) has no button topic {t!r}; "
                                  f"its raw topics: {', '.join(f'{k} ({v})' for k, v in types.items())}")
        held: Dict[Tuple[str, int], bool] = {}

        def tapped(topic: str, msg: Any, stamp: float) -> None:
            if self.recording and topic in types:
                m = raw_message(types[topic], msg)
                if m is not None:
                    self.writer.submit(f"{prefix}/{topic}", ("raw", f"{prefix}/{topic}", _raw(m), stamp + offset,
                                                             None))
            if buttons:
                self._buttons(name, topic, msg, buttons, held)
            orig(topic, msg, stamp)

        dev.handle_raw = tapped

    def _buttons(self, name: str, topic: str, msg: Any, buttons: Dict[Tuple[str, int], str],
                 held: Dict[Tuple[str, int], bool]) -> None:
        """Rising edges of configured buttons -> episode events (on the device's thread; the
        request only queues the bag's open/close)."""
        values = list(getattr(msg, "buttons", []) or [])
        for (t, i), event in buttons.items():
            if t != topic:
                continue
            down = i < len(values) and bool(values[i])
            if down and not held.get((t, i)):
                ok, text = self.request(event, f"{name} button {i}")
                (log.info if ok else log.warning)("%s", text)
            held[(t, i)] = down

    def _subscriptions(self) -> List[Tuple[str, str, str]]:
        """(topic, type, md5) the recorder process subscribes to: cameras, tf, the joint states."""
        md5 = topics.standard_md5s()
        robot = self.session.robot  # its joint-state topic (HSR: /hsrb/joint_states), known before start()
        js = (getattr(robot, "opt", None) or {}).get("joint_states") or "/joint_states"
        wanted = [(t, topics.COMPRESSED_IMAGE) for c in self.profile.cameras for t in c.topics()]
        wanted += [(topics.TF, topics.TF_MESSAGE), (topics.TF_STATIC, topics.TF_MESSAGE), (js, topics.JOINT_STATE)]
        return [(t, typ, md5[typ]) for t, typ in wanted]

    # ------------------------------------------------------------------ control thread
    def on_tick(self, action: Action) -> None:
        """Called by the control loop after each apply(): one non-blocking enqueue, nothing else
        (pickling happens on the sender thread; conversion, tallies and serialisation in the recorder
        process)."""
        if not self.recording:
            return
        obs = self.session.channel.observation
        snap = None if obs is None else (obs.arms, obs.base_pose, obs.base_velocity, obs.torso, obs.head)
        self._tick += 1
        self.writer.submit(topics.ACTION, ("tick", self._tick, time.time(), action, snap))

    # ------------------------------------------------------------------ episodes (any thread)
    def request(self, event: str, source: str) -> Tuple[bool, str]:
        """start / success / failure / discard from a device, a service or the terminal."""
        if event not in topics.EVENTS:
            return False, f"unknown episode event {event!r}; expected one of {', '.join(topics.EVENTS)}"
        with self._lock:
            if self.writer.error is not None:
                return False, f"recording stopped: {self.writer.error}"
            if event == "start":
                if self.recording:
                    return False, f"episode {self.index} is already recording (end it first)"
                return self._start_episode(source)
            if not self.recording:
                return False, "no episode is recording (start one first)"
            return self._end_episode(event, source)

    def _start_episode(self, source: str) -> Tuple[bool, str]:
        # the recorder process creates (and a discard deletes) files after this returns: the
        # directory alone could hand out an index again, so indices also count up in the session
        self.index = max(next_index(self.directory), self.index + 1)
        name = topics.episode_name(self.index)
        path = os.path.join(self.directory, name + topics.ACTIVE_SUFFIX)
        if not self.writer.control(("open", path)):
            return False, f"recording stopped: {self.writer.error}"
        self._overruns_at_start = self.session.loop.stats.overruns
        self._dropped_at_start = dict(self.writer.local_dropped)
        self._start_wall = time.time()
        meta = json.dumps(dict(self.base_meta, index=self.index, start_wall=self._start_wall))
        first = convert.episode_msg(self.index, "recording", self.profile.name, self.settings.task,
                                    self.settings.operator, meta, self._start_wall)
        latched = {"topic": topics.EPISODE, "type": first._type, "md5sum": first._md5sum,
                   "message_definition": first._full_text, "latching": "1"}  # `rosbag play` latches it
        self.writer.control(("must", topics.EPISODE, _raw(first), self._start_wall, latched))
        self.recording = True
        msg = f"episode {self.index} recording -> {path} (started by {source})"
        log.info("%s", msg)
        return True, msg

    def _end_episode(self, event: str, source: str) -> Tuple[bool, str]:
        self.recording = False
        index, start = self.index, self._start_wall
        end = time.time()
        dropped = {k: v - self._dropped_at_start.get(k, 0) for k, v in self.writer.local_dropped.items()}
        info = {"index": index, "event": event, "start": start, "end": end, "base_meta": self.base_meta,
                "final": None if event == "discard" else os.path.join(self.directory,
                                                                      topics.episode_name(index) + ".bag"),
                "overruns": self.session.loop.stats.overruns - self._overruns_at_start,
                "dropped": {k: v for k, v in dropped.items() if v}, "quality": self.quality,
                "robot": self.profile.name, "task": self.settings.task, "operator": self.settings.operator}

        def done(path: Optional[str], meta: Optional[Dict[str, Any]], ticks: int) -> None:
            """On the link's reader thread, once the recorder process has closed the bag."""
            if meta is not None:
                self.episodes.append(meta)
            flags = (meta or {}).get("flags") or []
            if path is None and info["final"] is not None:
                log.error("episode %d could not be saved (see the recorder's messages above)", index)
            log.info("episode %d %s (%s; %d ticks, %.1f s)%s", index, "discarded" if path is None else
                     f"saved as {event}: {path}", source, ticks, end - start,
                     f" FLAGGED: {', '.join(flags)}" if flags else "")
            with self.finished:
                self.finished.notify_all()

        if not self.writer.control(("close", info), done):
            return False, f"recording stopped: {self.writer.error}; the episode could not be closed"
        return True, f"episode {index} ends as {event}"

    def stop(self) -> None:
        if self.recording:
            ok, msg = self.request(self.settings.end_as, "session end")
            log.info("%s", msg)
        self.writer.stop()
        sys.setswitchinterval(self._switch)

    def status(self) -> str:
        state = f"recording episode {self.index}" if self.recording else "idle"
        if self.writer.error:
            state = f"stopped ({self.writer.error})"
        return f"recorder: {state}; {len(self.episodes)} episodes finished; queue {self.writer.backlog}"
