"""The simulator's self-collision check of the trajectory inputs the real robot's safety layer guards
(shared/ROBOTS.md: Tiago's `/arm_{side}_controller/safe_command`, `/torso_controller/safe_command` and
the `/safe_arm_{side}_controller/follow_joint_trajectory` action; see `guarded()`): each point is checked
with the robot's collision shapes and pairs (the `collision` section of configs/robots/<robot>.yaml, the
model the tracking IK keeps its margin against) and the trajectory is stopped before the first point
that comes closer than the margin -- the IK's `collision.margin` unless given -- while getting nearer
than the point before it (an arm already inside the margin may move out of it, never deeper). Robots
without a collision section are not checked.
"""

import logging
import math
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

log = logging.getLogger("telemoma.sim.collision")


class SafeCommandCheck:
    """Surface distance of the robot's checked pairs at a configuration (C++ TreeCollision)."""

    def __init__(self, urdf_xml: str, robot: str, margin: Optional[float] = None) -> None:
        from telemoma.kinematics import TreeCollision, UrdfTree
        from telemoma.kinematics.collision import load_collision, resolve_shapes

        cfg = load_collision(robot)
        if cfg is None:
            raise ValueError(f"robot {robot!r} has no collision section")
        self.tree = UrdfTree(urdf_xml)
        self.names = [j.name for j in self.tree.joints]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.checker = TreeCollision(self.tree, resolve_shapes(self.tree, cfg.shapes), list(cfg.pairs))
        if margin is not None and not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 0):
            raise ValueError(f"collision margin must be a finite number >= 0, got {margin!r}")
        # m: a point whose nearest pair is closer than this (and nearer than before) is refused
        self.threshold = cfg.margin if margin is None else float(margin)

    def distance(self, positions: Dict[str, float]) -> Tuple[float, Optional[Tuple[str, str]]]:
        q = np.full(len(self.names), math.nan)
        for n, v in positions.items():
            i = self.index.get(n)
            if i is not None:
                q[i] = v
        return self.checker.check(q)

    def first_collision(self, base: Dict[str, float], joints: Sequence[str],
                        points: np.ndarray) -> Optional[Tuple[int, float, Tuple[str, str]]]:
        """(index, distance, pair) of the first point (rows of `points`, one value per joint) that comes
        closer than the margin and nearer than the point before it (the first: `base`, the robot now),
        with the other joints at `base`; None when every point is clear."""
        pos = dict(base)
        d_prev, _ = self.distance(pos)
        for k, row in enumerate(points):
            pos.update(zip(joints, (float(v) for v in row)))
            d, pair = self.distance(pos)
            if pair is not None and d < self.threshold and d < d_prev:
                return k, d, pair
            d_prev = d
        return None


def guarded(name: str) -> bool:
    """True for a trajectory input the real robot's safety layer checks: a `safe_command` topic or an
    action of a `safe_...` controller (PAL's `/safe_arm_{side}_controller/follow_joint_trajectory`)."""
    return any(part.startswith("safe_") for part in name.split("/"))


def make_check(urdf_xml: str, robot: str, margin: Optional[float] = None) -> Optional[SafeCommandCheck]:
    """The check for `robot` (margin: the profile's `collision.margin` unless given), or None (logged)
    when the robot has no collision model."""
    try:
        return SafeCommandCheck(urdf_xml, robot, margin)
    except (ValueError, OSError) as exc:
        log.info("safe_command: no self-collision check for %s (%s)", robot, exc)
        return None
