"""What the operator console shows and where its buttons go: a remote link, or a local session."""

import logging
import math
import threading
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..channel.schema import SafetySignal, now

log = logging.getLogger("telemoma.remote")

FrameItem = Tuple[Any, bytes, Dict[str, Any]]  # (change key, jpeg, header)
Targets = Dict[str, Tuple[str, Sequence[float]]]


def _finite(x: Any) -> Any:
    """JSON without NaN: NaN/inf become None, recursively."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


class ConsoleSource:
    robot = ""
    no_recorder = "not recording (start teleop with --record DIR)"

    def __init__(self, session: Any) -> None:
        self.session = session
        self.robot = session.profile.name
        self._rates: List[float] = []

    def loop_rate(self) -> Optional[float]:
        p = self.session.loop.stats.period_s
        vals = p.recent() if hasattr(p, "recent") else p  # a ring of the newest periods, or a list
        recent = [float(x) for x in vals[-100:]]
        return (len(recent) / sum(recent)) if recent and sum(recent) > 0 else None

    def operator_parts(self) -> Dict[str, Dict[str, Any]]:
        """Per part: the device that owns it here, and this side's engaged/stale/clamped."""
        a = self.session.assignment
        act = getattr(self.session.robot, "last_action", None) or getattr(self.session, "last_action", None)
        out: Dict[str, Dict[str, Any]] = {}
        for part in self.session.profile.parts:
            d: Dict[str, Any] = {"owner": a.owner.get(part, "")}
            if act is not None:
                d["live"] = part in act.sources
                d["stale"] = part in act.stale
                side = part.split("_")[0]
                if part.endswith("_arm") and side in act.arms:
                    d["engaged"], d["clamped"] = act.arms[side].engaged, act.arms[side].clamped
            out[part] = d
        return out

    def overlay_frames(self) -> Dict[str, FrameItem]:
        """The vision devices' operator overlays (skeleton, hands, engagement), as extra 'cameras'."""
        from .video import encode_jpeg

        out: Dict[str, FrameItem] = {}
        cache = self.__dict__.setdefault("_overlays", {})
        for name, dev in getattr(self.session, "devices", {}).items():
            img = getattr(dev, "overlay", None)
            if not isinstance(img, np.ndarray) or img.ndim != 3:
                continue
            item = cache.get(name)
            if item is None or item[0] != id(img):
                h, w = img.shape[:2]
                item = (id(img), encode_jpeg(img, w, h, 70), {"camera": f"vision:{name}", "w": w, "h": h, "q": 70,
                                                               "age_ms": None})
                cache[name] = item
            out[f"vision:{name}"] = item
        return out

    def estop(self) -> None:
        self.session.channel.emergency_stop("console")

    def reset(self) -> None:
        self.session.channel.submit(SafetySignal(source="console", reset=True))

    def control(self, kind: str) -> None:
        pass

    def video(self, req: Dict[str, Any]) -> None:
        pass

    def record(self, what: str) -> None:
        """An episode button: start / success / failure / discard, to this process's recorder (the
        handler the /telemoma/episode/* services and the device keys call too)."""
        from ..channel.episodes import EVENTS, episode_request
        from .protocol import ProtocolError

        if what not in EVENTS:
            raise ProtocolError(f"record: unknown episode event {what!r}; expected one of {', '.join(EVENTS)}")
        ok, msg = episode_request(what, "console")
        (log.info if ok else log.warning)("console: episode %s %s: %s", what, "done" if ok else "refused", msg)
        self.__dict__["_record_reply"] = {"event": what, "ok": ok, "message": msg}

    def recording(self) -> Dict[str, Any]:
        from ..channel.episodes import episode_status

        st = episode_status()
        note = self.no_recorder if st is None else ""
        return {"available": st is not None, "state": st, "note": note, "last": self.__dict__.get("_record_reply")}

    def state(self) -> Dict[str, Any]:
        raise NotImplementedError

    def frames(self) -> Dict[str, FrameItem]:
        return {}

    def scene(self) -> Tuple[Dict[str, float], Sequence[float], Targets]:
        raise NotImplementedError


class RemoteConsoleSource(ConsoleSource):
    no_recorder = "not recording: recording runs in local teleop (--record), not with --remote"

    def __init__(self, session: Any, link: Any) -> None:
        super().__init__(session)
        self.link = link

    def estop(self) -> None:
        super().estop()
        self.link.send_control("estop")  # at once, not only with the next tick's action

    def reset(self) -> None:
        super().reset()
        self.link.send_control("reset")

    def control(self, kind: str) -> None:
        self.link.send_control(kind)

    def video(self, req: Dict[str, Any]) -> None:
        allowed = {"camera", "width", "height", "quality", "fps", "adaptive"}
        self.link.send_control("video", **{k: v for k, v in req.items() if k in allowed})

    def state(self) -> Dict[str, Any]:
        ln = self.link
        obs = ln.observation
        parts = self.operator_parts()
        for p, d in (ln.parts or {}).items():
            parts.setdefault(p, {}).update({f"robot_{k}": v for k, v in d.items()})
        return _finite({"robot": self.robot, "mode": "remote", "url": ln.s.url, "link": ln.summary(),
                        "parts": parts, "estop_here": self.session.channel.estopped,
                        "estop_robot": ln.robot_estopped, "controller": ln.controller,
                        "loop_hz": self.loop_rate(), "recording": self.recording(),
                        "base_velocity": None if obs is None else [float(x) for x in obs.base_velocity],
                        "cameras": {c: {"age_ms": f.age_s * 1e3, "w": f.header.get("w"), "h": f.header.get("h"),
                                        "q": f.header.get("q"), "dropped": f.header.get("dropped"),
                                        "enc": f.header.get("enc", "jpeg")}
                                    for c, f in ln.frames.items()}})

    def frames(self) -> Dict[str, FrameItem]:
        out = self.overlay_frames()
        for cam, f in list(self.link.frames.items()):
            h = dict(f.header, age_ms=f.age_s * 1e3)
            data = self._depth_view(cam, f) if f.header.get("enc") == "png16" else f.jpeg
            if data:
                out[cam] = (f.header.get("seq"), data, h)
        return out

    def _depth_view(self, cam: str, f: Any) -> bytes:
        """A depth frame false-coloured as JPEG for the page (once per frame)."""
        from .depth import colorize, decode_png16
        from .video import encode_jpeg

        cache = self.__dict__.setdefault("_depth_jpeg", {})
        seq = f.header.get("seq")
        if cam not in cache or cache[cam][0] != seq:
            mm = decode_png16(f.jpeg)
            if mm is None:
                log.warning("depth camera %s: a frame is not a 16-bit PNG; not shown", cam)
                cache[cam] = (seq, b"")
            else:
                cache[cam] = (seq, encode_jpeg(colorize(mm), mm.shape[1], mm.shape[0], 80))
        return bytes(cache[cam][1])

    def scene(self) -> Tuple[Dict[str, float], Sequence[float], Targets]:
        obs = self.link.observation
        if obs is None:
            return {}, (0.0, 0.0, 0.0), {}
        targets = self.link.targets if hasattr(self.link, "targets") else {}
        return dict(obs.joints), [float(x) for x in obs.base_pose], targets


class LocalConsoleSource(ConsoleSource):
    """A one-node teleop session: ROS cameras and joint states read here, encoded for the page."""

    def __init__(self, session: Any) -> None:
        super().__init__(session)
        from .video import CameraHub

        self.hub = CameraHub()
        self._closers: List[Any] = []
        self._jpeg: Dict[str, FrameItem] = {}
        self._lock = threading.Lock()
        self.joints: Any = dict
        try:
            import rospy

            if not rospy.core.is_initialized():
                raise ImportError("no ROS node (dry run)")
            from .sources import JointStates, RosCameras, profile_cameras

            self.joints = JointStates(str(session.profile.interface.get("joint_states", "/joint_states")))
            self._closers += [self.joints, RosCameras(self.hub, profile_cameras(session.profile))]
        except ImportError:  # dry run without ROS: state only
            pass

    def state(self) -> Dict[str, Any]:
        obs = self.session.channel.observation
        cams = {}
        for name, (_, _, h) in self.frames().items():
            if name.startswith("vision:"):
                continue
            cams[name] = {"age_ms": h["age_ms"], "w": h["w"], "h": h["h"], "q": h["q"], "dropped": 0}
        return _finite({"robot": self.robot, "mode": "local", "parts": self.operator_parts(),
                        "estop_here": self.session.channel.estopped, "estop_robot": self.session.channel.estopped,
                        "loop_hz": self.loop_rate(), "recording": self.recording(), "link": None,
                        "base_velocity": None if obs is None else [float(x) for x in obs.base_velocity],
                        "cameras": cams})

    def frames(self) -> Dict[str, FrameItem]:
        from .video import encode_jpeg

        out = self.overlay_frames()
        for name in self.hub.names:
            f = self.hub.latest(name)
            if f is None:
                continue
            with self._lock:
                item = self._jpeg.get(name)
                if item is None or item[0] != f.seq:
                    h, w = f.rgb.shape[:2]
                    item = (f.seq, encode_jpeg(f.rgb, w, h, 70),
                            {"camera": name, "t": f.stamp, "w": w, "h": h, "q": 70})
                    self._jpeg[name] = item
            out[name] = (item[0], item[1], dict(item[2], age_ms=(now() - f.stamp) * 1e3))
        return out

    def scene(self) -> Tuple[Dict[str, float], Sequence[float], Targets]:
        obs = self.session.channel.observation
        base = [0.0, 0.0, 0.0] if obs is None else [float(x) for x in obs.base_pose]
        return self.joints(), base, robot_targets(self.session.robot)


def robot_targets(robot: Any) -> Targets:
    """Commanded end-effector targets of a ROS robot interface (side -> (arm base link, xyz))."""
    out: Targets = {}
    for side, a in (getattr(robot, "arms", None) or {}).items():
        tr = getattr(a, "tracker", None)
        pos = getattr(tr, "target_pos", None)
        if tr is not None and getattr(tr, "active", False) and pos is not None:
            out[side] = (str(getattr(a.chain, "base", "")), [float(x) for x in np.asarray(pos)])
    return out

