"""What a simulator config exposes, without starting a node (`telemoma sim --list`).

The lines are the same as the ones a started simulator logs (SimNode.exposed; a test keeps the two
equal), so the list can be printed without a ROS master and without touching a running simulator.
"""

from typing import List

from .config import SimConfig


def _resolve(ns: str, name: str) -> str:
    return name if name.startswith("/") else f"{ns.rstrip('/')}/{name}"


def _cv2() -> bool:
    try:
        import cv2  # noqa: F401
    except ImportError:
        return False
    return True


def exposed(cfg: SimConfig, camera: bool = False, set_description: bool = True) -> List[str]:
    out: List[str] = []
    if set_description:
        out.append("param /robot_description (bundled URDF)")
    out.append(f"pub {cfg.joint_states_topic} sensor_msgs/JointState")
    out.append("pub /tf /tf_static tf2_msgs/TFMessage")
    for c in cfg.controllers:
        out += [f"sub {_resolve(c.ns, t)} trajectory_msgs/JointTrajectory" for t in c.commands]
        if c.state:
            out.append(f"pub {_resolve(c.ns, 'state')} control_msgs/JointTrajectoryControllerState")
            out.append(f"srv {_resolve(c.ns, 'query_state')} control_msgs/QueryTrajectoryState")
        out += [f"action {_resolve(c.ns, a)} control_msgs/FollowJointTrajectoryAction" for a in c.actions]
        if c.grasp_services is not None:
            out += [f"srv {_resolve(c.ns, w)} std_srvs/Empty" for w in ("grasp", "release")]
    for g in cfg.grippers:
        out.append(f"action {g.ns.rstrip('/')}/{g.action} control_msgs/GripperCommandAction "
                   f"(gap {g.gap[0]}...{g.gap[1]} m)")
    b = cfg.base
    out.append(f"sub {b.command} geometry_msgs/Twist (timeout {b.timeout} s, {b.model})")
    out += [f"pub {t} nav_msgs/Odometry" for t in (b.odom,) + tuple(b.extra_odom)]
    if cfg.twist_mux is not None:
        m = cfg.twist_mux
        out += [f"sub {t.topic} geometry_msgs/Twist (twist_mux {t.name}, priority {t.priority}, timeout {t.timeout} s)"
                for t in m.topics]
        out += [f"sub {lk.topic} std_msgs/Bool (twist_mux lock, priority {lk.priority})" for lk in m.locks]
        out.append(f"pub {m.output} geometry_msgs/Twist (twist_mux output)")
    if cfg.cmd_vel_mux is not None:
        x = cfg.cmd_vel_mux
        out += [f"sub {t} geometry_msgs/Twist (mux {x.name} input)" for t in x.inputs]
        out += [f"pub {x.output} geometry_msgs/Twist (mux output)", f"pub {x.name}/selected std_msgs/String",
                f"srv {x.name}/select topic_tools/MuxSelect"]
    if cfg.cartesian_twist is not None:
        ct = cfg.cartesian_twist
        out.append(f"sub {ct.topic} geometry_msgs/TwistStamped ({ct.root} -> {ct.tip}, timeout {ct.timeout} s)")
    if camera and cfg.camera is not None:
        out += [f"pub {cfg.camera.image} sensor_msgs/Image", f"pub {cfg.camera.info} sensor_msgs/CameraInfo"]
        if _cv2():
            out.append(f"pub {cfg.camera.image}/compressed sensor_msgs/CompressedImage")
    if camera:
        from .rgbd import robot_cameras

        for spec in robot_cameras(cfg.robot):  # the robot profile's RGB-D cameras (sim/rgbd.py)
            out.append(f"pub {spec.color} sensor_msgs/CompressedImage (jpeg)")
            if spec.depth:
                out.append(f"pub {spec.depth} sensor_msgs/CompressedImage (png 16UC1)")
    return out
