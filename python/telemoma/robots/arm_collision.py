"""Self-collision models for a robot's arm trackers: one SelfCollision per arm chain (from the profile's
`collision` section) and the environment each tick -- the measured positions of the joints outside the
chain (torso, head, grippers), with the other arms at the joints their trackers last commanded (newer
than their measured state)."""

import logging
from typing import Any, Callable, Dict, Mapping, Optional, Tuple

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
        out[side] = (sc, _environment(joint_states, names, others))
        log.info("%s %s arm: self-collision avoidance on %d pairs, margin %.3f m", robot, side, sc.num_pairs,
                 sc.margin)
    return out


def _environment(joint_states: Any, names: Tuple[str, ...], others: Any) -> Environment:
    def env() -> Optional[Dict[str, float]]:
        have = set(joint_states.names()) if joint_states is not None else set()
        present = tuple(n for n in names if n in have)
        q = joint_states.positions(present) if present else None
        pos: Dict[str, float] = {} if q is None else dict(zip(present, (float(v) for v in q)))
        for part, joint_names in others:
            tr = part.tracker
            if tr is not None and tr.q_ref is not None:
                vals = dict(zip(part.chain.joint_names, (float(v) for v in tr.q_ref)))
                pos.update((n, vals[n]) for n in joint_names)
        return pos or None

    return env
