"""A fake ros_controllers JointTrajectoryController: `command` topics (JointTrajectory), a `state` topic
(JointTrajectoryControllerState), FollowJointTrajectory action servers and the `query_state` service.

Behaviour as the real controller: a trajectory runs over its time_from_start and replaces the running
one from its start time; a new goal or a topic command preempts the active goal; cancelling stops the
joints where they are; results carry the real error codes. The simulated joints follow the desired
state no faster than their URDF velocity limits (position limits: the soft limits where the URDF has
them). Bad commands are refused with a log line and change nothing. A trajectory on a guarded input
(a `safe_command` topic, a `safe_..._controller` action: sim/collision_check.py) is checked for
self-collision point by point with the IK's margin and stopped before the first point that would come
closer, as PAL's safe_command path does; such an action goal ends aborted (PATH_TOLERANCE_VIOLATED,
the pair in the error string) once the arm has stopped.
"""

import math
from typing import List, Optional, Sequence

import numpy as np
import rospy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from telemoma.msgs import control_msgs, control_srvs

from . import trajectory as tj
from .action_server import batched_action_server
from .collision_check import guarded
from .config import ControllerConfig
from .runtime import SimContext


def _resolve(ns: str, name: str) -> str:
    return name if name.startswith("/") else f"{ns.rstrip('/')}/{name}"


def raw_points(points: Sequence[JointTrajectoryPoint]) -> List[tj.RawPoint]:
    return [tj.RawPoint(p.positions, p.velocities, p.time_from_start.to_sec()) for p in points]


class _Goal:
    """The goal being executed and what it must meet."""

    def __init__(self, gh, goal_tol: np.ndarray, path_tol: np.ndarray, goal_time: float) -> None:
        self.gh = gh
        self.goal_tol = goal_tol
        self.path_tol = path_tol
        self.goal_time = goal_time
        self.last_feedback = 0.0
        self.stopped = ""  # why a guarded goal was cut short (self-collision), "" otherwise


class JointTrajectoryController:
    FEEDBACK_PERIOD = 0.04  # s (25 Hz)

    def __init__(self, cfg: ControllerConfig, ctx: SimContext, state_rate_hz: float = 50.0) -> None:
        self.cfg = cfg
        self.name = cfg.ns.rstrip("/").split("/")[-1]
        self.ctx = ctx
        self.joints = list(cfg.joints)
        self.idx = ctx.store.indices(self.joints)
        self.limits = ctx.store.limits(self.idx)
        self.traj: Optional[tj.Trajectory] = None
        self.goal: Optional[_Goal] = None
        self.state_period = 1.0 / state_rate_hz
        self._last_state = 0.0
        self.cm = control_msgs()
        self._servers: List[object] = []
        self._subs: List[rospy.Subscriber] = []
        self._services: List[rospy.Service] = []
        self.state_pub: Optional[rospy.Publisher] = None
        self.exposed: List[str] = []  # "kind name type" lines for the start-up log
        self.collision_stops = 0  # safe_command trajectories stopped by the self-collision check

    # ---- set-up ---------------------------------------------------------------------------------
    def start(self) -> None:
        from std_srvs.srv import Empty, EmptyResponse

        for topic in self.cfg.commands:
            name = _resolve(self.cfg.ns, topic)
            self._subs.append(rospy.Subscriber(name, JointTrajectory, self._on_command, callback_args=name,
                                               queue_size=1))
            self.exposed.append(f"sub {name} trajectory_msgs/JointTrajectory")
        if self.cfg.state:
            name = _resolve(self.cfg.ns, "state")
            self.state_pub = rospy.Publisher(name, self.cm.JointTrajectoryControllerState, queue_size=1)
            self.exposed.append(f"pub {name} control_msgs/JointTrajectoryControllerState")
            qname = _resolve(self.cfg.ns, "query_state")
            self._services.append(rospy.Service(qname, control_srvs().QueryTrajectoryState, self._on_query))
            self.exposed.append(f"srv {qname} control_msgs/QueryTrajectoryState")
        for action in self.cfg.actions:
            name = _resolve(self.cfg.ns, action)
            server = batched_action_server(name, self.cm.FollowJointTrajectoryAction,
                                           lambda gh, name=name: self._on_goal(gh, name), self._on_cancel)
            server.start()
            self.ctx.add_server(server)
            self._servers.append(server)
            self.exposed.append(f"action {name} control_msgs/FollowJointTrajectoryAction")
        if self.cfg.grasp_services is not None:
            grasp, release = self.cfg.grasp_services

            def service(target: float, what: str):
                def handler(_req):
                    self._move_to(np.full(len(self.joints), target), 0.5, what)
                    return EmptyResponse()
                return handler

            for what, target in (("grasp", grasp), ("release", release)):
                name = _resolve(self.cfg.ns, what)
                self._services.append(rospy.Service(name, Empty, service(target, what)))
                self.exposed.append(f"srv {name} std_srvs/Empty")

    def stop(self) -> None:
        for s in self._subs:
            s.unregister()
        for s in self._services:
            s.shutdown()
        if self.state_pub is not None:
            self.state_pub.unregister()

    # ---- inputs ---------------------------------------------------------------------------------
    def _build(self, msg: JointTrajectory, now: float) -> tj.Trajectory:
        actual = self.ctx.store.position[self.idx]
        current = self.traj if self.ctx.store.owns(self, self.idx) else None
        return tj.build(self.joints, self.limits, msg.joint_names, raw_points(msg.points),
                        msg.header.stamp.to_sec(), now, current, actual)

    def _take(self, traj: tj.Trajectory) -> None:
        """Install `traj` (lock held): claim the joints, stopping controllers that shared them."""
        for other in self.ctx.store.claim(self, self.idx):
            if hasattr(other, "displaced"):
                other.displaced(self.name)  # type: ignore[attr-defined]
        self.traj = traj

    def _on_command(self, msg: JointTrajectory, topic: str) -> None:
        with self.ctx.lock:
            now = self.ctx.now()
            if not msg.points:  # an empty trajectory stops the controller (ros_controllers)
                self._preempt_goal("stopped by an empty trajectory on " + topic)
                self._take(tj.hold(now, self.ctx.store.position[self.idx]))
                return
            try:
                traj = self._build(msg, now)
            except tj.TrajectoryRejected as exc:
                rospy.logwarn_throttle(1.0, f"{self.name}: rejected trajectory on {topic}: {exc}")
                return
            if guarded(topic):
                traj, _ = self._safe(traj, topic)
            self._preempt_goal(f"preempted by a trajectory on {topic}")
            self._take(traj)

    def _safe(self, traj: tj.Trajectory, topic: str):
        """(`traj` stopped before its first point that would collide, why or "") (lock held)."""
        check = getattr(self.ctx, "collision", None)
        if check is None:
            return traj, ""
        hit = check.first_collision(self.ctx.store.all_positions(), self.joints, traj.q[1:])
        if hit is None:
            return traj, ""
        k, d, pair = hit
        self.collision_stops += 1
        why = (f"point {k} would collide ({pair[0]} - {pair[1]} {d * 100:.1f} cm, margin "
               f"{check.threshold * 100:.1f} cm); stopped before it")
        rospy.logwarn_throttle(1.0, f"{self.name}: {topic}: {why}")
        return tj.truncate(traj, k), why

    def _on_goal(self, gh, action: str = "") -> None:
        goal = gh.get_goal()
        result = self.cm.FollowJointTrajectoryResult()
        with self.ctx.lock:
            now = self.ctx.now()
            try:
                traj = self._build(goal.trajectory, now)
                goal_tol = tj.tolerances(self.joints, [(t.name, t.position) for t in goal.goal_tolerance],
                                         self.cfg.goal_tolerance)
                path_tol = tj.tolerances(self.joints, [(t.name, t.position) for t in goal.path_tolerance],
                                         math.inf)
            except tj.TrajectoryRejected as exc:
                result.error_code, result.error_string = exc.code, str(exc)
                rospy.logwarn(f"{self.name}: rejected goal {gh.get_goal_id().id}: {exc} (error_code {exc.code})")
                rejected = True
            else:
                rejected = False
                stopped = ""
                if guarded(action):
                    traj, stopped = self._safe(traj, action)
                self._preempt_goal("preempted by a new goal")
                gt = goal.goal_time_tolerance.to_sec()
                self._take(traj)
                self.goal = _Goal(gh, goal_tol, path_tol, gt if gt > 0 else self.cfg.goal_time)
                self.goal.stopped = stopped
        # our lock is released: talking to actionlib is safe now
        if rejected:
            gh.set_rejected(result, result.error_string)
        else:
            gh.set_accepted()

    def _on_cancel(self, gh) -> None:
        with self.ctx.lock:
            if self.goal is None or self.goal.gh.get_goal_id().id != gh.get_goal_id().id:
                return
            self.goal = None
            if self.ctx.store.owns(self, self.idx):
                self.traj = tj.hold(self.ctx.now(), self.ctx.store.position[self.idx])
        result = self.cm.FollowJointTrajectoryResult(error_code=tj.SUCCESSFUL, error_string="canceled")
        gh.set_canceled(result, "canceled")

    def _on_query(self, req):
        resp = control_srvs().QueryTrajectoryStateResponse()
        with self.ctx.lock:
            t = req.time.to_sec() or self.ctx.now()
            if self.traj is not None:
                q, v = self.traj.sample(t)
            else:
                q, v = self.ctx.store.position[self.idx].copy(), np.zeros(len(self.idx))
        resp.name, resp.position, resp.velocity = self.joints, q.tolist(), v.tolist()
        resp.acceleration = [0.0] * len(self.joints)
        return resp

    def _move_to(self, target: np.ndarray, duration: float, why: str) -> None:
        with self.ctx.lock:
            now = self.ctx.now()
            current = self.traj if self.ctx.store.owns(self, self.idx) else None
            anchor = current.sample(now)[0] if current else self.ctx.store.position[self.idx].copy()
            self._preempt_goal(f"preempted by {why}")
            self._take(tj.Trajectory(now, anchor, np.zeros_like(anchor), [duration], target[None, :], None))

    # ---- goal bookkeeping (lock held; actionlib calls deferred) ----------------------------------
    def _preempt_goal(self, why: str) -> None:
        if self.goal is None:
            return
        gh, self.goal = self.goal.gh, None
        result = self.cm.FollowJointTrajectoryResult(error_code=tj.SUCCESSFUL, error_string=why)
        self.ctx.defer(lambda: gh.set_canceled(result, why))

    def _finish_goal(self, code: int, text: str) -> None:
        gh, self.goal = self.goal.gh, None  # type: ignore[union-attr]
        result = self.cm.FollowJointTrajectoryResult(error_code=code, error_string=text)
        if code == tj.SUCCESSFUL:
            self.ctx.defer(lambda: gh.set_succeeded(result, text))
        else:
            rospy.logwarn(f"{self.name}: goal {gh.get_goal_id().id} aborted: {text}")
            self.ctx.defer(lambda: gh.set_aborted(result, text))

    def displaced(self, by: str) -> None:
        """Another controller took (some of) our joints: stop, as a switched-off controller does."""
        self._preempt_goal(f"preempted: {by} took over the joints")
        self.traj = None
        self.ctx.store.release(self)

    # ---- per tick (lock held) -------------------------------------------------------------------
    def update(self, now: float, dt: float) -> None:
        if self.traj is None or not self.ctx.store.owns(self, self.idx):
            return
        desired, _ = self.traj.sample(now)
        store = self.ctx.store
        actual = store.position[self.idx]
        new = tj.step_toward(actual, desired, self.limits.velocity, dt)
        store.write(self.idx, new, (new - actual) / dt if dt > 0 else np.zeros_like(new))
        if self.goal is not None:
            self._check_goal(now, desired, new)

    def _check_goal(self, now: float, desired: np.ndarray, actual: np.ndarray) -> None:
        assert self.goal is not None and self.traj is not None
        err = np.abs(desired - actual)
        if now < self.traj.end:
            bad = np.nonzero(err > self.goal.path_tol)[0]
            if bad.size:
                i = int(bad[0])
                self._finish_goal(tj.PATH_TOLERANCE_VIOLATED,
                                  f"{self.joints[i]} off its path by {err[i]:.4f} > {self.goal.path_tol[i]:.4f}")
                self.traj = tj.hold(now, actual)
                return
            if now - self.goal.last_feedback >= self.FEEDBACK_PERIOD:
                self.goal.last_feedback = now
                fb = self.cm.FollowJointTrajectoryFeedback()
                self._fill(fb, now, desired, actual)
                gh = self.goal.gh
                self.ctx.defer(lambda: gh.publish_feedback(fb))
            return
        final_err = np.abs(self.traj.goal - actual)
        if np.all(final_err <= self.goal.goal_tol) and self.goal.stopped:
            self._finish_goal(tj.PATH_TOLERANCE_VIOLATED, "self-collision: " + self.goal.stopped)
        elif np.all(final_err <= self.goal.goal_tol):
            self._finish_goal(tj.SUCCESSFUL, "")
        elif now > self.traj.end + self.goal.goal_time:
            i = int(np.argmax(final_err - self.goal.goal_tol))
            self._finish_goal(tj.GOAL_TOLERANCE_VIOLATED,
                              f"{self.joints[i]} is {final_err[i]:.4f} from its goal (tolerance "
                              f"{self.goal.goal_tol[i]:.4f}) {self.goal.goal_time:.2f} s after the end")

    def _fill(self, msg, now: float, desired: np.ndarray, actual: np.ndarray) -> None:
        msg.header.stamp = rospy.Time.from_sec(now)
        msg.joint_names = self.joints
        dv = self.traj.sample(now)[1] if self.traj is not None else np.zeros(len(self.idx))
        av = self.ctx.store.velocity[self.idx]
        msg.desired = JointTrajectoryPoint(positions=desired.tolist(), velocities=dv.tolist())
        msg.actual = JointTrajectoryPoint(positions=actual.tolist(), velocities=av.tolist())
        msg.error = JointTrajectoryPoint(positions=(desired - actual).tolist(), velocities=(dv - av).tolist())

    def state_message(self, now: float):
        """The state to publish now, or None when it is not due (lock held)."""
        if self.state_pub is None or not self.ctx.due(now, self._last_state, self.state_period):
            return None
        self._last_state = now
        actual = self.ctx.store.position[self.idx].copy()
        desired = self.traj.sample(now)[0] if (self.traj is not None and self.ctx.store.owns(self, self.idx)) \
            else actual
        msg = self.cm.JointTrajectoryControllerState()
        self._fill(msg, now, desired, actual)
        return msg
