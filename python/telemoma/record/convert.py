"""Channel actions and observations -> telemoma_msgs messages (run on the writer thread)."""

from typing import Any, Dict, Optional, Sequence, Tuple

from ..channel.schema import Action, Observation


def _msgs() -> Any:
    from ..msgs import _import

    return _import("telemoma_msgs.msg")


def stamp(t_wall: float) -> Any:
    import rospy

    return rospy.Time.from_sec(t_wall)


def action_msg(action: Action, tick: int, t_wall: float, frames: Dict[str, str]) -> Any:
    m = _msgs()
    out = m.Action()
    out.header.stamp = stamp(t_wall)
    out.tick = tick
    for side, a in sorted(action.arms.items()):
        am = m.ArmAction(side=side, mode=a.mode, frame=frames.get(side, ""), engaged=bool(a.engaged),
                         reanchor=bool(a.reanchor), clamped=bool(a.clamped), source=a.source)
        am.delta = [float(x) for x in a.delta] if a.mode == "delta" else [0.0] * 6
        am.pose = [float(x) for x in a.pose] if a.pose is not None and a.mode == "pose" else [0.0] * 7
        am.joints = [float(x) for x in a.joints] if a.joints is not None and a.mode == "joints" else []
        g = action.grippers.get(side)
        am.has_gripper = g is not None
        am.gripper = float(g) if g is not None else 0.0
        out.arms.append(am)
    out.base = [float(x) for x in action.base]
    out.torso_delta = float(action.torso_delta)
    out.has_torso_height = action.torso_height is not None
    out.torso_height = float(action.torso_height or 0.0)
    out.has_head = action.head is not None
    if action.head is not None:
        out.head_pan, out.head_tilt = float(action.head[0]), float(action.head[1])
        out.head_relative = bool(action.head[2])
    out.estopped = bool(action.estopped)
    out.stale = list(action.stale)
    items = sorted(action.sources.items())
    out.source_parts = [k for k, _ in items]
    out.source_devices = [v for _, v in items]
    return out


def observation_msg(obs: Optional[Observation], tick: int, t_wall: float,
                    joints: Optional[Tuple[Sequence[str], Sequence[float], Sequence[float]]]) -> Any:
    m = _msgs()
    out = m.Observation()
    out.header.stamp = stamp(t_wall)
    out.tick = tick
    if obs is not None:
        for side, st in sorted(obs.arms.items()):
            a = m.ArmState(side=side, frame=st.frame, gripper=float(st.gripper))
            p, q = st.position, st.orientation
            a.pose.position.x, a.pose.position.y, a.pose.position.z = (float(p[0]), float(p[1]), float(p[2]))
            (a.pose.orientation.x, a.pose.orientation.y, a.pose.orientation.z,
             a.pose.orientation.w) = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            out.arms.append(a)
        out.base_pose = [float(x) for x in obs.base_pose]
        out.base_velocity = [float(x) for x in obs.base_velocity]
        out.has_torso = obs.torso is not None
        out.torso = float(obs.torso or 0.0)
        out.has_head = obs.head is not None
        if obs.head is not None:
            out.head_pan, out.head_tilt = float(obs.head[0]), float(obs.head[1])
    if joints is not None:
        names, pos, vel = joints
        out.joint_names = list(names)
        out.joint_positions = [float(x) for x in pos]
        out.joint_velocities = [float(x) for x in vel] if len(vel) == len(pos) else []
    return out


def episode_msg(index: int, outcome: str, robot: str, task: str, operator: str, meta_json: str,
                t_wall: float) -> Any:
    m = _msgs()
    out = m.Episode(index=index, outcome=outcome, robot=robot, task=task, operator=operator,
                    metadata_json=meta_json)
    out.header.stamp = stamp(t_wall)
    return out
