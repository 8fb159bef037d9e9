"""Self-collision models for a robot's arm trackers: one SelfCollision per arm chain (from the profile's
`collision` section) and the environment each tick -- the measured positions of the joints outside the
chain (torso, head, grippers), with the other arms at the joints their trackers last commanded (newer
than their measured state)."""

import logging
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

import numpy as np

from .readers import index_or_slice

log = logging.getLogger("telemoma.robot.collision")

Environment = Callable[[], Optional[Dict[str, float]]]


def arm_collisions(robot: str, arms: Mapping[str, Any], urdf: str,
                   joint_states: Any) -> Dict[str, Tuple[Any, Environment]]:
    """side -> (SelfCollision, environment) for every arm of `arms` (ArmPart-like: .chain, .tracker);
    empty when the robot has no collision section (logged) or the model cannot be built (logged)."""
    from ..kinematics import UrdfTree
    from ..kinematics.collision import collision_for, load_collision

    try:
        cfg = load_collision(robot)
    except (ValueError, OSError) as exc:
        log.error("%s: self-collision model not loaded: %s", robot, exc)
        return {}
    if cfg is None:
        log.info("%s: no collision section in the profile; arms move without self-collision checks", robot)
        return {}
    try:
        tree = UrdfTree(urdf)
        movable = {j.name for j in tree.joints if j.type != "fixed" and j.mimic is None}
    except ValueError as exc:
        log.error("%s: self-collision model not loaded: %s", robot, exc)
        return {}
    out: Dict[str, Tuple[Any, Environment]] = {}
    for side, part in arms.items():
        try:
            sc = collision_for(robot, part.chain, urdf, cfg)
        except ValueError as exc:
            log.error("%s %s arm: self-collision model not loaded: %s", robot, side, exc)
            continue
        own = set(part.chain.joint_names)
        names = tuple(sorted(movable - own))
        others = [(o, [n for n in o.chain.joint_names if n in movable and n not in own])
                  for s, o in arms.items() if s != side]
        out[side] = (sc, ArmEnvironment(joint_states, names, others))
        log.info("%s %s arm: self-collision avoidance on %d pairs, margin %.3f m", robot, side, sc.num_pairs,
                 sc.margin)
    return out


class ArmEnvironment:
    """The positions of the joints outside one arm's chain, for its SelfCollision: the measured ones
    in the newest joint state, overridden by the other arms' last commanded joints.

    `apply_to(sc)` sets them on the model by index (no dict, no name lookups per tick) and skips the
    model update when nothing moved; calling it gives them as a dict (tests, tools)."""

    def __init__(self, joint_states: Any, names: Tuple[str, ...], others: Any) -> None:
        self.joint_states = joint_states
        self.names = names
        # (other arm part, its joints outside this chain, their indices in its chain vector: a slice when
        # consecutive, as an arm's joints are, so a tick reads a view instead of fancy indexing)
        self.others = [(part, tuple(jn), index_or_slice([list(part.chain.joint_names).index(n) for n in jn]))
                       for part, jn in others]
        self._index: Dict[Tuple[str, ...], List[int]] = {}  # names -> SelfCollision tree joint indices
        self._applied: Optional[Tuple[List[int], List[float]]] = None

    def _measured(self) -> Tuple[Tuple[str, ...], Optional[np.ndarray]]:
        js = self.joint_states
        if js is None:
            return (), None
        present = js.present(self.names)
        return present, (js.positions(present) if present else None)

    def __call__(self) -> Optional[Dict[str, float]]:
        present, q = self._measured()
        pos: Dict[str, float] = {} if q is None else dict(zip(present, (float(v) for v in q)))
        for part, joint_names, idx in self.others:
            tr = part.tracker
            if tr is not None and tr.q_ref is not None:
                pos.update(zip(joint_names, (float(v) for v in tr.q_ref[idx])))
        return pos or None

    def apply_to(self, sc: Any) -> None:
        """Set the positions on `sc` (later entries win, as in the dict); no update when unchanged."""
        present, q = self._measured()
        names: Tuple[str, ...] = present if q is not None else ()
        values: List[float] = q.tolist() if q is not None else []
        for part, joint_names, idx in self.others:
            tr = part.tracker
            if tr is not None and tr.q_ref is not None:
                names += joint_names
                values += tr.q_ref[idx].tolist()
        if not names:
            return
        index = self._index.get(names)
        if index is None:
            index = self._index[names] = list(sc.joint_indices(list(names)))
        if self._applied is not None and self._applied[0] is index and self._applied[1] == values:
            return  # the same positions as last tick: the model is already placed
        sc.set_positions_at(index, values)
        self._applied = (index, values)
