"""The robot interface shared by Tiago++, HSR and Fetch: consolidated actions -> commands on the
robot's own controllers, observations <- its state topics.

A robot module only declares its parts (which chain drives which arm, which writer carries which
joints, gripper ranges, base topic); this class runs them each tick:

- arms: one ArmTracker (tracking IK) per arm slot; its joints go to one or more writers;
- torso: its own controller (TorsoMapper-limited target), or coupled into an arm chain (HSR's
  arm_lift, a whole-body chain's torso joint): the joint moves and the arm target moves with it;
- grippers: opening [0, 1] -> the controller's range, sent when it changes;
- head: relative or absolute pan/tilt, clipped to the URDF limits;
- base: BaseMapper (velocity + acceleration limits, diff-drive lateral policy) plus any base
  motion a whole-body chain asks for. A base whose command stream has stopped (stale, e-stop,
  deadman) is stopped at once, not ramped down: the controllers' own limits handle the rest.
"""

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..channel.schema import Action, ArmAction, ArmState, Observation, now
from ..node.conditions import Condition
from .arm import ArmSettings, ArmTracker
from .arm_collision import arm_collisions
from .base import RobotError, RobotInterface
from .options import Spec, resolve
from .profile import RobotProfile
from .ros_io import (
    JointStateReader,
    OdometryReader,
    Requirement,
    Throttled,
    TwistWriter,
    ensure_node,
    relative_pose,
    set_publish_mode,
    wait_for_graph,
)
from .urdf_limits import joint_limits

log = logging.getLogger("telemoma.robot")

_HOLD = ArmAction()
GRIPPER_RESEND_S = 0.5

COMMON: Spec = {
    "joint_states": ("/joint_states", None),
    "odom": ("/odom", None),
    "urdf_param": ("/robot_description", None),
    "horizon_s": (0.05, None),  # time_from_start of each tick's one-point trajectory
    "connect_timeout_s": (5.0, None),
    "max_lead_m": (0.03, None),
    "max_lead_rad": (0.3, None),
    "stop_repeats": (5, None),  # zero twists sent after the base stops, then silence (twist_mux)
    "base_lateral": ("refuse", ("refuse", "rotate")),
    "publish": ("sync", ("sync", "queued")),  # see ros_io.publisher
    "state_timeout_s": (0.5, None),  # joint states older than this: the arms do not move
}


@dataclass
class ArmPart:
    side: str
    chain: Any
    state_names: Tuple[str, ...]  # non-virtual chain joints, read from joint_states
    outputs: List[Tuple[Any, np.ndarray]]  # (writer, chain indices of its joints)
    weights: Optional[np.ndarray] = None
    torso_index: Optional[int] = None  # chain index of the joint that carries torso commands
    torso_scale: float = 1.0  # chain joint change per metre of torso command
    tracker: Optional[ArmTracker] = None
    virtual: bool = False
    last_stamp: float = 0.0  # stamp of the newest device sample seen
    pending_stamp: float = 0.0  # stamp of the oldest sample not yet sent (throttled writers)


@dataclass
class GripperPart:
    side: str
    writer: Any
    closed: float
    opened: float
    state_joints: Tuple[str, ...]
    state_scale: float = 1.0  # sum(state joints) * scale = value in command units
    last: Optional[float] = None
    sent_at: float = 0.0

    def command(self, opening: float) -> float:
        return self.closed + opening * (self.opened - self.closed)

    def opening(self, state: Optional[np.ndarray]) -> float:
        if state is None:
            return 1.0 if self.last is None else self.last
        v = float(np.sum(state)) * self.state_scale
        return float(np.clip((v - self.closed) / (self.opened - self.closed), 0.0, 1.0))


@dataclass
class TorsoPart:
    joint: str
    lower: float
    upper: float
    max_vel: float
    writer: Any = None  # None: coupled into the arm `coupled`
    coupled: Optional[str] = None
    target: Optional[float] = None


@dataclass
class HeadPart:
    writer: Any
    names: Tuple[str, ...]  # the controller's joint order
    pan: str
    tilt: str
    lower: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (pan, tilt)
    upper: np.ndarray = field(default_factory=lambda: np.zeros(2))
    target: Optional[np.ndarray] = None


@dataclass
class BasePart:
    writer: Any
    mapper: Any
    reader: Optional[OdometryReader]
    origin: Optional[np.ndarray] = None
    zeros_left: int = 0


class RosRobot(RobotInterface):
    """Subclasses set SPEC (their interface settings) and implement _build(urdf)."""

    SPEC: Spec = {}
    NODE_NAME = "telemoma_teleop"

    def __init__(self, profile: RobotProfile, **options: Any) -> None:
        super().__init__(profile)
        self.opt = resolve(dict(COMMON, **self.SPEC), profile.interface, options, profile.path or profile.name)
        self.arms: Dict[str, ArmPart] = {}
        self.grippers: Dict[str, GripperPart] = {}
        self.torso: Optional[TorsoPart] = None
        self.head: Optional[HeadPart] = None
        self.base: Optional[BasePart] = None
        self.joints: Optional[JointStateReader] = None
        self.urdf = ""
        self.latency_ms: Optional[List[float]] = None  # set to [] to record sample -> publish latency
        self.on_publish: Optional[Callable[[str, float], None]] = None
        self.ee_errors: Dict[str, List[float]] = {s: [] for s in profile.arms}
        self.sent: Dict[str, int] = {}
        self._closers: List[Any] = []
        self._throttled: List[Throttled] = []
        self._warned: set = set()
        self._state_stale = Condition(log, f"%s for more than {self.opt['state_timeout_s']:.2f} s: arms hold",
                                      "%s: joint states back after %.1f s; arms follow again")
        self._last_t: Optional[float] = None
        self._obs: Optional[Observation] = None
        self._obs_joints_t = -1.0
        self._started = False
        self._stopped = False
        self._travel = 0.0
        self._last_pose: Optional[np.ndarray] = None

    # ------------------------------------------------------------------------- subclass API
    def _build(self, urdf: str) -> None:
        raise NotImplementedError

    def _chain(self, urdf: str, name: str) -> Any:
        from ..kinematics import CHAINS, Chain

        table = CHAINS[self.profile.name]
        if name not in table:
            raise RobotError(f"{self.profile.name}: unknown chain {name!r}; known: {', '.join(sorted(table))}")
        base, tip, kw = table[name]
        try:
            return Chain(urdf, base, tip, **kw)
        except ValueError as exc:
            raise RobotError(f"{self.profile.name}: cannot build the {base} -> {tip} chain from the robot "
                             f"description: {exc}") from exc

    def _writer(self, w: Any) -> Any:
        if w not in self._closers:
            self._closers.append(w)
        if isinstance(w, Throttled) and w not in self._throttled:
            self._throttled.append(w)
        return w

    def _add_arm(self, side: str, chain: Any, outputs: Sequence[Tuple[Any, Sequence[str]]],
                 torso_joint: Optional[str] = None, torso_scale: float = 1.0) -> ArmPart:
        from ..kinematics import default_weights

        names = list(chain.joint_names)
        virtual = bool(getattr(chain, "virtual_planar_base", False))
        outs = []
        for writer, joints in outputs:
            outs.append((self._writer(writer), np.array([names.index(j) for j in joints], dtype=int)))
        tidx = names.index(torso_joint) if torso_joint in names else None
        part = ArmPart(side, chain, tuple(names[3:] if virtual else names), outs, default_weights(chain), tidx,
                       torso_scale, virtual=virtual)
        self.arms[side] = part
        return part

    def _limits(self, names: Sequence[str]):
        return joint_limits(self.urdf, names)

    # ------------------------------------------------------------------------------- start/stop
    def _load_urdf(self) -> str:
        import rospy

        param = self.opt["urdf_param"]
        try:
            if rospy.has_param(param):
                value = rospy.get_param(param)
                if isinstance(value, str) and value.strip():
                    log.info("%s: robot description from the %s parameter", self.profile.name, param)
                    return value
        except (OSError, rospy.ROSException) as exc:
            log.warning("cannot read %s (%s); using the bundled description", param, exc)
        from ..kinematics import bundled_urdf

        log.info("%s: no %s parameter; using the bundled description", self.profile.name, param)
        return bundled_urdf(self.profile.name)

    def requirements(self) -> List[Requirement]:
        reqs: List[Requirement] = []
        for w in self._closers:
            r = w.requirement() if hasattr(w, "requirement") else None
            if r is not None and r not in reqs:
                reqs.append(r)
        return reqs

    def start(self) -> None:
        if self._started:
            return
        ensure_node(self.NODE_NAME)
        set_publish_mode(self.opt["publish"])
        self.urdf = self._load_urdf()
        self.joints = self._writer(JointStateReader(self.opt["joint_states"]))
        self._build(self.urdf)
        timeout = self.opt["connect_timeout_s"]
        try:
            wait_for_graph(self.requirements(), timeout, self.profile.name)
            self._wait_connections(timeout)
            self._wait_first_state(timeout)
        except RobotError:
            self._close()
            raise
        self._init_trackers()
        if self.base is not None and self.base.reader is not None:
            self.base.origin = self.base.reader.pose
        self._started = True
        self._stopped = False
        log.info("%s: connected (%s)", self.profile.name, ", ".join(r.describe() for r in self.requirements()))

    def _needed_joints(self) -> List[str]:
        names: List[str] = []
        for a in self.arms.values():
            names += a.state_names
        if self.torso is not None:
            names.append(self.torso.joint)
        if self.head is not None:
            names += [self.head.pan, self.head.tilt]
        return names

    def _wait_connections(self, timeout: float) -> None:
        """The controllers' subscriptions registered; wait until they are connected too, or the first
        command (e.g. a single gripper command) would be lost."""
        deadline = time.monotonic() + timeout
        while True:
            waiting = [w for w in self._closers if hasattr(w, "connected") and not w.connected()]
            if not waiting:
                return
            if time.monotonic() > deadline:
                names = ", ".join(getattr(w, "topic", getattr(w, "ns", "?")) for w in waiting)
                raise RobotError(f"{self.profile.name}: no connection to the subscribers of {names} after "
                                 f"{timeout:.1f} s (a firewall, or ROS_IP/ROS_HOSTNAME not reachable?)")
            time.sleep(0.01)

    def _wait_first_state(self, timeout: float) -> None:
        assert self.joints is not None
        need = tuple(self._needed_joints())
        deadline = time.monotonic() + timeout
        while self.joints.positions(need) is None or (
                self.base is not None and self.base.reader is not None and self.base.reader.pose is None):
            if time.monotonic() > deadline:
                have = set(self.joints.names())
                if not have:
                    what = f"no message on {self.joints.topic}"
                elif self.joints.positions(need) is None:
                    what = f"{self.joints.topic} lacks joints {sorted(set(need) - have)} (or has NaN positions)"
                else:
                    what = f"no message on {self.base.reader.topic}"  # type: ignore[union-attr]
                raise RobotError(f"{self.profile.name}: {what} after {timeout:.1f} s. Is the simulator or robot "
                                 "running and publishing its state?")
            time.sleep(0.02)

    def _init_trackers(self) -> None:
        from ..kinematics import TrackingIK

        settings = ArmSettings(max_lead_m=self.opt["max_lead_m"], max_lead_rad=self.opt["max_lead_rad"])
        collisions = arm_collisions(self.profile.name, self.arms, self.urdf, self.joints)
        for a in self.arms.values():
            q0 = self._arm_q(a)
            assert q0 is not None
            sc, env = collisions.get(a.side, (None, None))
            ik = TrackingIK(a.chain, a.weights, q0, collision=sc)  # posture: the configuration the robot started in
            a.tracker = ArmTracker(a.side, a.chain, ik, settings, environment=env)

    def stop(self) -> None:
        if self._stopped:
            return
        self._stopped = True
        if self._started and self.base is not None:
            try:
                zero = np.zeros(3)
                for _ in range(max(1, self.opt["stop_repeats"])):
                    self.base.writer.send(zero)
                    time.sleep(0.005)
            except Exception:  # the master may already be gone at shutdown
                log.exception("could not send the final zero twist")
        self._close()
        self._started = False

    def _close(self) -> None:
        for w in self._closers:
            try:
                w.close()
            except Exception:
                log.debug("closing %s failed", w, exc_info=True)
        self._closers = []

    # --------------------------------------------------------------------------------- observe
    def _arm_q(self, a: ArmPart) -> Optional[np.ndarray]:
        assert self.joints is not None
        stale = self._started and time.monotonic() - self.joints.received > self.opt["state_timeout_s"]
        if stale != self._state_stale.active:  # said when it starts and when it ends, every time
            self._state_stale.update(stale, f"{self.profile.name}: no joint state on {self.joints.topic}")
        if stale:
            # Never integrate commands against a state the robot stopped reporting.
            return None
        q = self.joints.positions(a.state_names)
        if q is None or not a.virtual:
            return q
        return np.concatenate([np.zeros(3), q])

    def observe(self) -> Optional[Observation]:
        if not self._started or self.joints is None:
            return None
        jt = self.joints.received
        if jt != self._obs_joints_t or self._obs is None:
            self._obs_joints_t = jt
            self._obs = self._observe_joints()
        obs = self._obs
        if obs is None:
            return None
        obs.stamp = now()
        b = self.base
        if b is not None and b.reader is not None and b.reader.pose is not None and b.origin is not None:
            pose = b.reader.pose
            if pose is not self._last_pose:
                if self._last_pose is not None:
                    self._travel += math.hypot(pose[0] - self._last_pose[0], pose[1] - self._last_pose[1])
                self._last_pose = pose
            obs.base_pose = relative_pose(b.origin, pose)
            obs.base_velocity = b.reader.velocity
        return obs

    def _observe_joints(self) -> Optional[Observation]:
        assert self.joints is not None
        arms: Dict[str, ArmState] = {}
        clamped: Dict[str, str] = {}
        for side, a in self.arms.items():
            q = self._arm_q(a)
            if q is None:
                continue
            pos, quat = a.chain.fk(q)
            g = self.grippers.get(side)
            opening = 1.0 if g is None else g.opening(self.joints.positions(g.state_joints))
            arms[side] = ArmState(np.asarray(pos), np.asarray(quat), opening, frame=a.chain.base)
            tr = a.tracker
            if tr is not None and tr.clamped:
                clamped[f"{side}_arm"] = tr.clamped
            if tr is not None and tr.active and tr.target_pos is not None:
                err = self.ee_errors.setdefault(side, [])
                err.append(float(np.linalg.norm(tr.target_pos - np.asarray(pos))))
                if len(err) > 100000:
                    del err[:50000]
        obs = Observation(stamp=now(), arms=arms, clamped=clamped)
        if self.torso is not None:
            t = self.joints.positions((self.torso.joint,))
            obs.torso = None if t is None else float(t[0])
        if self.head is not None:
            h = self.joints.positions((self.head.pan, self.head.tilt))
            obs.head = None if h is None else (float(h[0]), float(h[1]))
        return obs

    # ----------------------------------------------------------------------------------- apply
    def _warn_once(self, key: str, msg: str, *args: object) -> None:
        if key not in self._warned:
            self._warned.add(key)
            log.warning(msg, *args)

    def _count(self, part: str, stamp: float = 0.0) -> None:
        self.sent[part] = self.sent.get(part, 0) + 1
        if stamp > 0.0:
            t = now()
            if self.latency_ms is not None:
                self.latency_ms.append((t - stamp) * 1e3)
            if self.on_publish is not None:
                self.on_publish(part, stamp)

    def apply(self, action: Action) -> None:
        if not self._started:
            raise RobotError(f"{self.profile.name}: apply() before start()")
        t = action.stamp
        dt = 0.01 if self._last_t is None else min(0.05, max(0.002, t - self._last_t))
        self._last_t = t
        coupled = self.torso is not None and self.torso.coupled is not None
        if coupled:
            self._apply_torso(action, dt)  # moves the arm chain's torso joint before the arm step
        base_extra = np.zeros(3)
        for side, a in self.arms.items():
            act = action.arms.get(side, _HOLD)
            if action.estopped:
                act = _HOLD
                if a.tracker is not None:
                    a.tracker.active = False
            q = self._step_arm(a, act, dt)
            if a.virtual and a.tracker is not None:
                base_extra += a.tracker.base_twist
            if q is not None:
                # Latency runs from the oldest device sample not yet commanded to the command that
                # carries it; ticks that only finish a step or settle do not count.
                if act.mode != "hold" and act.stamp != a.last_stamp:
                    a.last_stamp = act.stamp
                    a.pending_stamp = a.pending_stamp or act.stamp
                sent = False
                for writer, idx in a.outputs:
                    sent = writer.send(q[idx]) is not False or sent  # False: a throttled writer held it
                if sent:
                    self._count(f"{side}_arm", a.pending_stamp)
                    a.pending_stamp = 0.0
        if not coupled:
            self._apply_torso(action, dt)  # after the arms: they are the latency-critical commands
        for side in action.arms:
            if side not in self.arms:
                self._warn_once(f"arm:{side}", "%s has no %s arm slot; ignoring its commands", self.profile.name, side)
        for side, opening in action.grippers.items():
            if opening is None:
                continue
            g = self.grippers.get(side)
            if g is None:
                self._warn_once(f"grip:{side}", "%s has no %s gripper; ignoring it", self.profile.name, side)
                continue
            # Sent when it changes, and again every GRIPPER_RESEND_S while commanded (a lost or
            # overridden command does not stick).
            if g.last is None or abs(opening - g.last) > 1e-3 or t - g.sent_at > GRIPPER_RESEND_S:
                g.writer.send(np.array([g.command(opening)]))
                g.last, g.sent_at = opening, t
                self._count(f"{side}_gripper")
        if action.head is not None:
            self._apply_head(action.head)
        self._apply_base(action, base_extra, dt)
        for w in self._throttled:
            w.flush()

    def _step_arm(self, a: ArmPart, act: ArmAction, dt: float) -> Optional[np.ndarray]:
        tr = a.tracker
        if tr is None:
            return None
        if act.mode == "hold" and not tr.active:
            return None  # nothing new: send nothing, and no state lookup on the hot path
        return tr.step(act, self._arm_q(a), dt)

    def _apply_torso(self, action: Action, dt: float) -> None:
        tp = self.torso
        if tp is None:
            if action.torso_delta or action.torso_height is not None:
                self._warn_once("torso", "%s has no torso; ignoring torso commands", self.profile.name)
            return
        if action.estopped or (action.torso_delta == 0.0 and action.torso_height is None):
            tp.target = None if action.estopped else tp.target
            return
        assert self.joints is not None
        if tp.coupled is not None:
            self._torso_coupled(tp, action, dt)
            return
        if tp.target is None:
            m = self.joints.positions((tp.joint,))
            if m is None:
                return
            tp.target = float(m[0])
        goal = action.torso_height if action.torso_height is not None else tp.target + action.torso_delta
        step = tp.max_vel * dt
        tp.target = float(np.clip(np.clip(goal, tp.target - step, tp.target + step), tp.lower, tp.upper))
        tp.writer.send(np.array([tp.target]))
        self._count("torso")

    def _torso_coupled(self, tp: TorsoPart, action: Action, dt: float) -> None:
        """Torso commands on a joint of an arm chain: move that joint, and the arm target with it."""
        a = self.arms[tp.coupled]  # type: ignore[index]
        tr, i = a.tracker, a.torso_index
        if tr is None or i is None:
            return
        q_meas = self._arm_q(a)
        if q_meas is None:
            return
        # Continue from the last command while the arm is where we sent it (the measured joints lag
        # the command by the controller's horizon); re-anchor only when it is not.
        if tr.q_ref is None or (not tr.active and np.max(np.abs(tr.q_ref - q_meas)) > 0.02):
            tr.anchor(q_meas)
        tr.active = True
        tr._hold_time = 0.0
        cur = float(tr.q_ref[i])
        if action.torso_height is not None:
            delta = (action.torso_height * a.torso_scale) - cur
        else:
            delta = action.torso_delta * a.torso_scale
        step = tp.max_vel * a.torso_scale * dt
        lo, hi = tp.lower * a.torso_scale, tp.upper * a.torso_scale
        new = float(np.clip(cur + np.clip(delta, -step, step), max(lo, a.chain.lower[i]), min(hi, a.chain.upper[i])))
        before = np.asarray(a.chain.fk(tr.q_ref)[0])
        tr.q_ref[i] = new
        tr.target_pos = tr.target_pos + (np.asarray(a.chain.fk(tr.q_ref)[0]) - before)
        tp.target = new / a.torso_scale

    def _apply_head(self, head: Tuple[float, float, bool]) -> None:
        hp = self.head
        if hp is None:
            self._warn_once("head", "%s has no head controller; ignoring head commands", self.profile.name)
            return
        pan, tilt, relative = head
        if hp.target is None or not relative:
            assert self.joints is not None
            m = self.joints.positions((hp.pan, hp.tilt))
            if m is None:
                return
            hp.target = m.copy()
        goal = hp.target + (pan, tilt) if relative else np.array([pan, tilt])
        hp.target = np.clip(goal, hp.lower, hp.upper)
        values = np.array([hp.target[0] if n == hp.pan else hp.target[1] for n in hp.names])
        hp.writer.send(values)
        self._count("head")

    def _apply_base(self, action: Action, extra: np.ndarray, dt: float) -> None:
        b = self.base
        if b is None:
            return
        live = "base" in action.sources and not action.estopped
        if action.estopped or np.max(np.abs(extra)) < 1e-4:
            extra = np.zeros(3)  # IK rounding noise must not keep the base "moving"
        if live:
            cmd = np.asarray(b.mapper.step(action.base + extra, dt))
            if b.mapper.lateral_refused:
                self._warn_once("lateral", "%s: diff-drive base cannot move sideways; lateral velocity refused",
                                self.profile.name)
        else:
            # No live base command: the operator's motion stops now (never ramped down on a lost
            # stream); only a whole-body arm's own base motion continues.
            b.mapper.reset()
            if not extra.any():
                if b.zeros_left > 0:
                    b.writer.send(np.zeros(3))
                    b.zeros_left -= 1
                    self._count("base")
                return
            vmax = np.asarray(self.profile.limits.base_max_vel)
            cmd = np.clip(extra, -vmax, vmax)
        b.writer.send(cmd)
        self._count("base")
        b.zeros_left = self.opt["stop_repeats"] if np.any(cmd != 0.0) else max(0, b.zeros_left - 1)

    # ------------------------------------------------------------------------------ helpers
    def _base_part(self, topic: str) -> BasePart:
        from ..kinematics import BaseMapper

        lim = self.profile.limits
        mapper = BaseMapper(self.profile.base, np.asarray(lim.base_max_vel), np.asarray(lim.base_max_acc),
                            self.opt["base_lateral"])
        reader = self._writer(OdometryReader(self.opt["odom"]))
        self.base = BasePart(self._writer(TwistWriter(topic)), mapper, reader)
        return self.base

    def _head_part(self, writer: Any, names: Sequence[str], pan: str, tilt: str) -> HeadPart:
        lim = self._limits([pan, tilt])
        self.head = HeadPart(self._writer(writer), tuple(names), pan, tilt,
                             np.array([lim[pan].lower, lim[tilt].lower]), np.array([lim[pan].upper, lim[tilt].upper]))
        return self.head

    def _torso_part(self, joint: str, writer: Any = None, coupled: Optional[str] = None) -> TorsoPart:
        lim = self._limits([joint])[joint]
        lo, hi = self.profile.limits.torso_range
        self.torso = TorsoPart(joint, max(lo, lim.lower), min(hi, lim.upper),
                               min(self.profile.limits.torso_max_vel, lim.velocity),
                               None if writer is None else self._writer(writer), coupled)
        return self.torso

    def tracking_error(self) -> Dict[str, Dict[str, float]]:
        out = {}
        for side, errs in self.ee_errors.items():
            if errs:
                a = np.asarray(errs) * 1e3
                out[side] = {"mean_mm": float(a.mean()), "p95_mm": float(np.percentile(a, 95)),
                             "max_mm": float(a.max()), "n": int(a.size)}
        return out

    def base_distance(self) -> float:
        """Path length (m) the base travelled since start, from odometry."""
        return self._travel
