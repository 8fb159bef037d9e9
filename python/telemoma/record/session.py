"""One recorded teleoperation session: the episode state machine and the taps that feed the writer.

States: idle (nothing written) and recording (one open bag, DIR/episode_NNNN.active.bag). Events:
start (idle -> recording; while recording it is refused), success / failure (the bag is closed with
its final metadata and renamed DIR/episode_NNNN.bag), discard (closed and deleted). The session keeps
running between episodes. Taps run on their producers' threads and only enqueue (never wait):

- the control loop's tick: the consolidated action and the observation's fields (-> Action,
  Observation messages, converted on the writer thread);
- every device's `handle_raw` (live or replayed): its raw message on /telemoma/raw/<kind>/...;
- ROS subscriptions (raw bytes, type name and md5 checked): cameras, /tf, /tf_static, /joint_states.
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
from .metadata import EpisodeTally, QualitySettings, episode_metadata, software_version
from .repair import repair_dir
from .writer import BagWriter, Close, Item, Open

log = logging.getLogger("telemoma.record")
GIL_SWITCH_S = 0.001
# episode buttons every device of a kind has: the phone page's Rec / Success / Failure / Discard
DEFAULT_BUTTONS: Dict[str, Dict[Tuple[str, int], str]] = {
    "phone": {("joy", 3): "start", ("joy", 4): "success", ("joy", 5): "failure", ("joy", 6): "discard"},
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


def _joints(msg: Any) -> Any:
    return None if msg is None else (msg.name, msg.position, msg.velocity)


class TickRecord:
    """One control tick as enqueued by the loop; expanded into Action + Observation by the writer."""

    __slots__ = ("rec", "action", "obs", "tick", "joints", "tally", "t")

    def __init__(self, rec: "RecordingSession", action: Action, obs: Any, tick: int, joints: Any,
                 tally: EpisodeTally, t: float) -> None:
        self.rec, self.action, self.obs, self.tick, self.joints, self.tally, self.t = (rec, action, obs, tick,
                                                                                        joints, tally, t)

    def messages(self) -> List[Tuple[str, Any]]:
        from ..channel.schema import Observation

        self.rec._tally(self.tally, self.action, self.t)
        obs = None
        if self.obs is not None:
            arms, bp, bv, torso, head = self.obs
            obs = Observation(stamp=0.0, arms=arms, base_pose=bp, base_velocity=bv, torso=torso, head=head)
            for side, st in arms.items():
                self.rec._frames[side] = st.frame
        return [(topics.ACTION, convert.action_msg(self.action, self.tick, self.t, self.rec._frames)),
                (topics.OBSERVATION, convert.observation_msg(obs, self.tick, self.t, _joints(self.joints)))]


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
        self.writer = BagWriter(maxsize=settings.queue_size)
        self._lock = threading.Lock()
        self.recording = False  # read by the taps without the lock (a bool is atomic)
        self.index = 0
        self.tally = EpisodeTally()
        self._start_wall = 0.0
        self._tick = 0
        self._frames: Dict[str, str] = {}
        self._joints: Any = None  # newest sensor_msgs/JointState
        self._subs: List[Any] = []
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
        # The writer and ROS receive threads share the GIL with the control loop: a short switch
        # interval (default 5 ms) bounds how long the loop can wait for it behind them.
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, GIL_SWITCH_S))
        self.writer.start()
        for name, dev in self.session.devices.items():
            self._tap_device(name, dev)
        self.session.loop.add_tick_listener(self.on_tick)
        if ros:
            self._subscribe()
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
                    self.writer.submit(Item(f"{prefix}/{topic}", m, stamp + offset))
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

    def _subscribe(self) -> None:
        from .taps import RawSubscriber

        md5 = topics.standard_md5s()
        robot = self.session.robot  # its joint-state topic (HSR: /hsrb/joint_states), known before start()
        js = (getattr(robot, "opt", None) or {}).get("joint_states") or "/joint_states"
        wanted = [(t, topics.COMPRESSED_IMAGE) for c in self.profile.cameras for t in c.topics()]
        wanted += [(topics.TF, topics.TF_MESSAGE), (topics.TF_STATIC, topics.TF_MESSAGE), (js, topics.JOINT_STATE)]
        for topic, typ in wanted:
            keep = self._keep_joints if typ == topics.JOINT_STATE else None
            self._subs.append(RawSubscriber(topic, typ, md5[typ], self, on_msg=keep))

    def _keep_joints(self, msg: Any) -> None:
        self._joints = msg

    # ------------------------------------------------------------------ control thread
    def on_tick(self, action: Action) -> None:
        """Called by the control loop after each apply(): one non-blocking enqueue, nothing else
        (conversion, tallies and serialisation happen on the writer thread)."""
        if not self.recording:
            return
        obs = self.session.channel.observation
        snap = None if obs is None else (obs.arms, obs.base_pose, obs.base_velocity, obs.torso, obs.head)
        self._tick += 1
        now = time.time()
        self.writer.submit(Item(topics.ACTION, TickRecord(self, action, snap, self._tick, self._joints, self.tally,
                                                          now), now))

    def _tally(self, t: EpisodeTally, action: Action, now: float) -> None:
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
        self.index = next_index(self.directory)
        name = topics.episode_name(self.index)
        path = os.path.join(self.directory, name + topics.ACTIVE_SUFFIX)
        if not self.writer.control(Open(path)):
            return False, "recorder busy: try again"
        self.tally = EpisodeTally(overruns_at_start=self.session.loop.stats.overruns,
                                  dropped_at_start=dict(self.writer.stats.dropped))
        self._start_wall = time.time()
        meta = json.dumps(dict(self.base_meta, index=self.index, start_wall=self._start_wall))
        first = convert.episode_msg(self.index, "recording", self.profile.name, self.settings.task,
                                    self.settings.operator, meta, self._start_wall)
        latched = {"topic": topics.EPISODE, "type": first._type, "md5sum": first._md5sum,
                   "message_definition": first._full_text, "latching": "1"}  # `rosbag play` latches it
        self.writer.submit(Item(topics.EPISODE, first, self._start_wall, header=latched))
        self.recording = True
        msg = f"episode {self.index} recording -> {path} (started by {source})"
        log.info("%s", msg)
        return True, msg

    def _end_episode(self, event: str, source: str) -> Tuple[bool, str]:
        self.recording = False
        index, start, tally = self.index, self._start_wall, self.tally
        end = time.time()
        overruns = self.session.loop.stats.overruns - tally.overruns_at_start
        final = None if event == "discard" else os.path.join(self.directory, topics.episode_name(index) + ".bag")

        def last(counts: Dict[str, Any]) -> Any:
            dropped = {k: v - tally.dropped_at_start.get(k, 0) for k, v in self.writer.stats.dropped.items()}
            dropped = {k: v for k, v in dropped.items() if v}
            meta = episode_metadata(self.base_meta, index, event, start, end, tally, counts, dropped, overruns,
                                    self.quality)
            self.episodes.append(meta)
            return topics.EPISODE, convert.episode_msg(index, event, self.profile.name, self.settings.task,
                                                       self.settings.operator, json.dumps(meta), end), end

        def done(path: Optional[str]) -> None:
            meta = self.episodes[-1] if self.episodes and self.episodes[-1]["index"] == index else {}
            flags = meta.get("flags") or []
            log.info("episode %d %s (%s; %d ticks, %.1f s)%s", index, "discarded" if path is None else
                     f"saved as {event}: {path}", source, tally.ticks, end - start,
                     f" FLAGGED: {', '.join(flags)}" if flags else "")
            with self.finished:
                self.finished.notify_all()

        if not self.writer.control(Close(final, last, done)):
            return False, "recorder busy: the episode could not be closed"
        return True, f"episode {index} ends as {event}"

    def stop(self) -> None:
        if self.recording:
            ok, msg = self.request(self.settings.end_as, "session end")
            log.info("%s", msg)
        for s in self._subs:
            s.unregister()
        self.writer.stop()
        sys.setswitchinterval(self._switch)

    def status(self) -> str:
        state = f"recording episode {self.index}" if self.recording else "idle"
        if self.writer.error:
            state = f"stopped ({self.writer.error})"
        return f"recorder: {state}; {len(self.episodes)} episodes finished; queue {self.writer.backlog}"
