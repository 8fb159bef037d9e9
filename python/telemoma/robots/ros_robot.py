"""The robot interface shared by Tiago++, HSR and Fetch: consolidated actions -> commands on the
robot's own controllers, observations <- its state topics.

A robot module only declares its parts (which chain drives which arm, which writer carries which
joints, gripper ranges, base topic); this class composes the per-part controllers (parts/) and
runs them each tick, in order: a torso coupled into an arm chain, the arms, an own-controller torso,
grippers, head, base (which adds the base motion whole-body arms asked for). It owns the
lifecycle (graph check, first state, stop) and reads everything through a transport: live ROS
(transport.RosTransport) or the offline bus (offline.OfflineTransport), with one clock for the
state timeout, rate policies and stamps. Metrics are observers (metrics.CommandMetrics) attached
with `attach()`.
"""

import logging
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import clock as _clock
from ..channel.schema import Action, Observation
from ..node.conditions import Condition
from .arm_collision import arm_collisions
from .base import RobotError, RobotInterface
from .description import build_chain, load_description
from .graph import Requirement
from .options import Spec, resolve
from .parts import PartController, Tick
from .parts.arm import ArmController
from .parts.base import BaseController
from .parts.gripper import GripperController
from .parts.head import HeadController
from .parts.torso import TorsoController
from .profile import RobotProfile
from .rate_policy import Throttled
from .readers import JointStateReader, OdometryReader
from .transport import PUBLISH_MODES, RosTransport
from .urdf_limits import joint_limits
from .writers import TwistWriter

log = logging.getLogger("telemoma.robot")

# The part classes under their former names (robot modules and tests use them).
ArmPart, GripperPart, TorsoPart, HeadPart, BasePart = (ArmController, GripperController, TorsoController,
                                                       HeadController, BaseController)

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
    "publish": (PUBLISH_MODES[0], PUBLISH_MODES),  # see transport.py: never blocks on a subscriber
    "state_timeout_s": (0.5, None),  # joint states older than this: the arms do not move
}


class RosRobot(RobotInterface):
    """Subclasses set SPEC (their interface settings) and implement _build(urdf)."""

    SPEC: Spec = {}
    NODE_NAME = "telemoma_teleop"

    def __init__(self, profile: RobotProfile, transport: Any = None, **options: Any) -> None:
        super().__init__(profile)
        self.opt = resolve(dict(COMMON, **self.SPEC), profile.interface, options, profile.path or profile.name)
        self.transport = transport if transport is not None else RosTransport(self.opt["publish"])
        self.clock: _clock.Clock = self.transport.clock
        self._now = self.clock.now
        self._state_timeout = float(self.opt["state_timeout_s"])
        self.arms: Dict[str, ArmController] = {}
        self.grippers: Dict[str, GripperController] = {}
        self.torso: Optional[TorsoController] = None
        self.head: Optional[HeadController] = None
        self.base: Optional[BaseController] = None
        self.joints: Optional[JointStateReader] = None
        self.urdf = ""
        self.observers: List[Any] = []
        self.collisions: Dict[str, Any] = {}  # side -> (SelfCollision, environment) for the arm trackers
        self.sent: Dict[str, int] = {}
        self._closers: List[Any] = []
        self._throttled: List[Throttled] = []
        self._order: List[PartController] = []
        self._observing: List[PartController] = []
        self._warned: set = set()
        self._state_stale = Condition(log, f"%s for more than {self.opt['state_timeout_s']:.2f} s: arms hold",
                                      "%s: joint states back after %.1f s; arms follow again", clock=self.clock.now)
        self._last_t: Optional[float] = None
        self._obs: Optional[Observation] = None
        self._obs_joints_t = -1.0
        self._started = False
        self._stopped = False

    def attach(self, observer: Any) -> Any:
        """Add a metrics observer (on_command / on_arm / on_base_pose); returns it."""
        self.observers.append(observer)
        return observer

    # ------------------------------------------------------------------------- subclass API
    def _build(self, urdf: str) -> None:
        raise NotImplementedError

    def _chain(self, urdf: str, name: str) -> Any:
        return build_chain(self.profile.name, urdf, name)

    def _writer(self, w: Any) -> Any:
        if w not in self._closers:
            self._closers.append(w)
        if isinstance(w, Throttled) and w not in self._throttled:
            self._throttled.append(w)
        return w

    def _add_arm(self, side: str, chain: Any, outputs: Sequence[Tuple[Any, Sequence[str]]],
                 torso_joint: Optional[str] = None, torso_scale: float = 1.0) -> ArmController:
        part = ArmController(self, side, chain, [(self._writer(w), j) for w, j in outputs], torso_joint, torso_scale)
        self.arms[side] = part
        return part

    def _gripper_part(self, side: str, writer: Any, closed: float, opened: float, state_joints: Sequence[str],
                      state_scale: float = 1.0) -> GripperController:
        g = GripperController(self, side, self._writer(writer), closed, opened, tuple(state_joints), state_scale)
        self.grippers[side] = g
        return g

    def _limits(self, names: Sequence[str]):
        return joint_limits(self.urdf, names)

    def _base_part(self, topic: str, cls: type = BaseController, **kw: Any) -> BaseController:
        from ..kinematics import BaseMapper

        lim = self.profile.limits
        mapper = BaseMapper(self.profile.base, np.asarray(lim.base_max_vel), np.asarray(lim.base_max_acc),
                            self.opt["base_lateral"])
        reader = self._writer(OdometryReader(self.opt["odom"], self.transport))
        self.base = cls(self, self._writer(TwistWriter(topic, transport=self.transport)), mapper, reader, **kw)
        return self.base

    def _head_part(self, writer: Any, names: Sequence[str], pan: str, tilt: str) -> HeadController:
        lim = self._limits([pan, tilt])
        self.head = HeadController(self, self._writer(writer), names, pan, tilt,
                                   np.array([lim[pan].lower, lim[tilt].lower]),
                                   np.array([lim[pan].upper, lim[tilt].upper]))
        return self.head

    def _torso_part(self, joint: str, writer: Any = None, coupled: Optional[str] = None) -> TorsoController:
        lim = self._limits([joint])[joint]
        lo, hi = self.profile.limits.torso_range
        self.torso = TorsoController(self, joint, max(lo, lim.lower), min(hi, lim.upper),
                                     min(self.profile.limits.torso_max_vel, lim.velocity),
                                     None if writer is None else self._writer(writer), coupled)
        return self.torso

    def _parts_in_order(self) -> List[PartController]:
        t = self.torso
        coupled = t is not None and t.coupled is not None
        order: List[PartController] = [t] if coupled else []  # type: ignore[list-item]
        order += list(self.arms.values())
        if t is not None and not coupled:
            order.append(t)
        order += list(self.grippers.values())
        order += [p for p in (self.head, self.base) if p is not None]
        return order

    # ------------------------------------------------------------------------------- start/stop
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
        self.transport.connect(self.NODE_NAME)
        self.urdf = load_description(self.transport, self.opt["urdf_param"], self.profile.name)
        self.joints = self._writer(JointStateReader(self.opt["joint_states"], self.transport))
        self._build(self.urdf)
        self._order = self._parts_in_order()
        # the parts that add to a new observation (the base adds its odometry every tick; grippers add nothing)
        self._observing = [p for p in self._order
                           if p is not self.base and type(p).observe is not PartController.observe]
        timeout = self.opt["connect_timeout_s"]
        try:
            self.transport.wait_for(self.requirements(), timeout, self.profile.name)
            self._wait_connections(timeout)
            self._wait_first_state(timeout)
        except RobotError:
            self._close()
            raise
        self._started = True  # before the parts start: they read the (now fresh) state
        self.collisions = arm_collisions(self.profile.name, self.arms, self.urdf, self.joints)
        for p in self._order:
            p.start()
        self._stopped = False
        log.info("%s: connected (%s)", self.profile.name, ", ".join(r.describe() for r in self.requirements()))

    def _needed_joints(self) -> List[str]:
        names: List[str] = []
        for p in self._order:
            names += [n for n in p.needed_joints() if n not in names]
        return names

    def _wait_connections(self, timeout: float) -> None:
        """The controllers' subscriptions registered; wait until they are connected too, or the first
        command (e.g. a single gripper command) would be lost."""
        deadline = self.clock.now() + timeout
        while True:
            waiting = [w for w in self._closers if hasattr(w, "connected") and not w.connected()]
            if not waiting:
                return
            if self.clock.now() > deadline:
                names = ", ".join(getattr(w, "topic", getattr(w, "ns", "?")) for w in waiting)
                raise RobotError(f"{self.profile.name}: no connection to the subscribers of {names} after "
                                 f"{timeout:.1f} s (a firewall, or ROS_IP/ROS_HOSTNAME not reachable?)")
            self.clock.sleep(0.01)

    def _wait_first_state(self, timeout: float) -> None:
        assert self.joints is not None
        need = tuple(self._needed_joints())
        deadline = self.clock.now() + timeout
        while self.joints.positions(need) is None or (self.base is not None and not self.base.ready()):
            if self.clock.now() > deadline:
                have = set(self.joints.names())
                if not have:
                    what = f"no message on {self.joints.topic}"
                elif self.joints.positions(need) is None:
                    what = f"{self.joints.topic} lacks joints {sorted(set(need) - have)} (or has NaN positions)"
                else:
                    what = f"no message on {self.base.reader.topic}"  # type: ignore[union-attr]
                raise RobotError(f"{self.profile.name}: {what} after {timeout:.1f} s. Is the simulator or robot "
                                 "running and publishing its state?")
            self.clock.sleep(0.02)

    def stop(self) -> None:
        if self._stopped:
            return
        self._stopped = True
        if self._started and self.base is not None:
            try:
                zero = np.zeros(3)
                for _ in range(max(1, self.opt["stop_repeats"])):
                    self.base.writer.send(zero)
                    self.clock.sleep(0.005)
            except Exception:  # the master may already be gone at shutdown
                log.exception("could not send the final zero twist")
        if self._started:
            for p in self._order:
                try:
                    p.stop()
                except Exception:
                    log.exception("stopping %s failed", p.name)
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
    def arm_q(self, a: ArmController) -> Optional[np.ndarray]:
        """The arm's measured chain configuration; None when absent or older than state_timeout_s."""
        joints = self.joints
        assert joints is not None
        if self._started:
            stale = self._now() - joints.received > self._state_timeout
            if stale != self._state_stale.active:  # said when it starts and when it ends, every time
                self._state_stale.update(stale, f"{self.profile.name}: no joint state on {joints.topic}")
            if stale:
                # Never integrate commands against a state the robot stopped reporting.
                return None
        q = joints.positions(a.state_names)
        if q is None or not a.virtual:
            return q
        return np.concatenate([np.zeros(3), q])

    _arm_q = arm_q

    def observe(self) -> Optional[Observation]:
        if not self._started or self.joints is None:
            return None
        t = self._now()
        jt = self.joints.received
        obs = self._obs
        if jt != self._obs_joints_t or obs is None:
            self._obs_joints_t = jt
            obs = Observation(stamp=t, arms={})
            for p in self._observing:
                p.observe(obs)
            self._obs = obs
        obs.stamp = t
        if self.base is not None:
            self.base.observe(obs)
        return obs

    # ----------------------------------------------------------------------------------- apply
    def warn_once(self, key: str, msg: str, *args: object) -> None:
        if key not in self._warned:
            self._warned.add(key)
            log.warning(msg, *args)

    _warn_once = warn_once

    def count(self, part: str, stamp: float = 0.0) -> None:
        """One command sent for `part`; `stamp`: the oldest device sample it carries (0: none)."""
        sent = self.sent
        sent[part] = sent.get(part, 0) + 1
        if stamp > 0.0:
            for m in self.observers:
                m.on_command(part, stamp)

    _count = count

    def apply(self, action: Action) -> None:
        if not self._started:
            raise RobotError(f"{self.profile.name}: apply() before start()")
        t = action.stamp
        dt = 0.01 if self._last_t is None else min(0.05, max(0.002, t - self._last_t))
        self._last_t = t
        self._warn_absent(action)
        tick = Tick(action, t, dt)  # one per call: apply() may be called from two threads (a stop, a test)
        for p in self._order:
            p.apply(tick)
        for w in self._throttled:
            w.flush()

    def _warn_absent(self, action: Action) -> None:
        name = self.profile.name
        if not action.arms.keys() <= self.arms.keys():  # (one set comparison per tick when all is there)
            for side in action.arms:
                if side not in self.arms:
                    self.warn_once(f"arm:{side}", "%s has no %s arm slot; ignoring its commands", name, side)
        if not action.grippers.keys() <= self.grippers.keys():
            for side, opening in action.grippers.items():
                if opening is not None and side not in self.grippers:
                    self.warn_once(f"grip:{side}", "%s has no %s gripper; ignoring it", name, side)
        if self.torso is None and (action.torso_delta or action.torso_height is not None):
            self.warn_once("torso", "%s has no torso; ignoring torso commands", name)
        if self.head is None and action.head is not None:
            self.warn_once("head", "%s has no head controller; ignoring head commands", name)
