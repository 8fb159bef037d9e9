"""A fake parallel gripper behind a control_msgs/GripperCommand action (Fetch's gripper_controller):
command.position is the gap between the fingers (each finger moves half of it), clamped to the gap
range; max_effort is clamped to (0, max] with max as the default, as robot_controllers' gripper does."""

import math
from typing import List, Optional

import numpy as np
import rospy

from telemoma.msgs import control_msgs

from .action_server import batched_action_server
from .config import GripperConfig
from .runtime import SimContext

GIVE_UP_S = 5.0  # a goal not reached by then is aborted as stalled


class GripperActionController:
    def __init__(self, cfg: GripperConfig, ctx: SimContext) -> None:
        self.cfg = cfg
        self.ctx = ctx
        self.name = cfg.ns.rstrip("/").split("/")[-1]
        self.idx = ctx.store.indices(list(cfg.joints))
        ctx.store.claim(self, self.idx)
        self.finger_vel = ctx.store.max_vel[self.idx].min()
        self.target_gap: Optional[float] = None
        self.goal = None
        self.goal_start = 0.0
        self.cm = control_msgs()
        self.server = None
        self.exposed: List[str] = []

    def start(self) -> None:
        name = f"{self.cfg.ns.rstrip('/')}/{self.cfg.action}"
        self.server = batched_action_server(name, self.cm.GripperCommandAction, self._on_goal, self._on_cancel)
        self.server.start()
        self.ctx.add_server(self.server)
        self.exposed.append(f"action {name} control_msgs/GripperCommandAction (gap {self.cfg.gap[0]}..."
                            f"{self.cfg.gap[1]} m)")

    def gap(self) -> float:
        return float(self.ctx.store.position[self.idx].sum())

    def _result(self, reached: bool, stalled: bool):
        return self.cm.GripperCommandResult(position=self.gap(), effort=0.0, stalled=stalled, reached_goal=reached)

    def _on_goal(self, gh) -> None:
        cmd = gh.get_goal().command
        if not (math.isfinite(cmd.position) and math.isfinite(cmd.max_effort)):
            rospy.logwarn(f"{self.name}: rejected goal with non-finite position/effort "
                          f"({cmd.position}, {cmd.max_effort})")
            gh.set_rejected(self._result(False, False), "non-finite position or max_effort")
            return
        with self.ctx.lock:
            old, self.goal = self.goal, gh
            self.target_gap = float(np.clip(cmd.position, *self.cfg.gap))
            self.goal_start = self.ctx.now()
            self.ctx.store.claim(self, self.idx)
            if old is not None:
                res = self._result(False, False)
                self.ctx.defer(lambda: old.set_canceled(res, "preempted by a new goal"))
        gh.set_accepted()

    def _on_cancel(self, gh) -> None:
        with self.ctx.lock:
            if self.goal is None or self.goal.get_goal_id().id != gh.get_goal_id().id:
                return
            self.goal, self.target_gap = None, self.gap()
            res = self._result(False, False)
        gh.set_canceled(res, "canceled")

    def displaced(self, by: str) -> None:
        self.target_gap = None

    def update(self, now: float, dt: float) -> None:
        if self.target_gap is None or not self.ctx.store.owns(self, self.idx):
            return
        store = self.ctx.store
        cur = store.position[self.idx]
        want = np.full(2, self.target_gap / 2)
        new = cur + np.clip(want - cur, -self.finger_vel * dt, self.finger_vel * dt)
        store.write(self.idx, new, (new - cur) / dt if dt > 0 else np.zeros(2))
        if self.goal is None:
            return
        gh = self.goal
        if abs(self.gap() - self.target_gap) <= self.cfg.tolerance:
            self.goal = None
            res = self._result(True, False)
            self.ctx.defer(lambda: gh.set_succeeded(res, ""))
        elif now - self.goal_start > GIVE_UP_S:
            self.goal = None
            res = self._result(False, True)
            self.ctx.defer(lambda: gh.set_aborted(res, "gripper did not reach the goal"))
        else:
            fb = self.cm.GripperCommandFeedback(position=self.gap(), effort=0.0, stalled=False, reached_goal=False)
            self.ctx.defer(lambda: gh.publish_feedback(fb))
