"""The simulator's safe_command self-collision check (what PAL's safe_command path does on the real
Tiago): each point of a trajectory received on a `safe_command` topic is checked with the robot's
collision shapes and pairs (the `collision` section of configs/robots/<robot>.yaml, the same model the
tracking IK keeps its margin against); the trajectory is stopped before the first point that would
collide. Robots without a collision section are not checked.
"""

import logging
import math
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

log = logging.getLogger("telemoma.sim.collision")


class SafeCommandCheck:
    """Surface distance of the robot's checked pairs at a configuration (C++ TreeCollision)."""

    def __init__(self, urdf_xml: str, robot: str, threshold: float = 0.0) -> None:
        from telemoma.kinematics import TreeCollision, UrdfTree
        from telemoma.kinematics.collision import load_collision, resolve_shapes

        cfg = load_collision(robot)
        if cfg is None:
            raise ValueError(f"robot {robot!r} has no collision section")
        self.tree = UrdfTree(urdf_xml)
        self.names = [j.name for j in self.tree.joints]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.checker = TreeCollision(self.tree, resolve_shapes(self.tree, cfg.shapes), list(cfg.pairs))
        self.threshold = threshold  # m: a point whose nearest pair is closer than this collides

    def distance(self, positions: Dict[str, float]) -> Tuple[float, Optional[Tuple[str, str]]]:
        q = np.full(len(self.names), math.nan)
        for n, v in positions.items():
            i = self.index.get(n)
            if i is not None:
                q[i] = v
        return self.checker.check(q)

    def first_collision(self, base: Dict[str, float], joints: Sequence[str],
                        points: np.ndarray) -> Optional[Tuple[int, float, Tuple[str, str]]]:
        """(index, distance, pair) of the first point (rows of `points`, one value per joint) that
        collides, with the other joints at `base`; None when every point is clear."""
        pos = dict(base)
        for k, row in enumerate(points):
            pos.update(zip(joints, (float(v) for v in row)))
            d, pair = self.distance(pos)
            if pair is not None and d < self.threshold:
                return k, d, pair
        return None


def make_check(urdf_xml: str, robot: str) -> Optional[SafeCommandCheck]:
    """The check for `robot`, or None (logged) when the robot has no collision model."""
    try:
        return SafeCommandCheck(urdf_xml, robot)
    except (ValueError, OSError) as exc:
        log.info("safe_command: no self-collision check for %s (%s)", robot, exc)
        return None
