"""Kinematics for TeleMoMa: URDF chains, FK, Jacobians, global and tracking IK, base/torso mapping.

The numerics live in the C++ extension ``telemoma._kinematics`` (Eigen + orocos-kdl + urdfdom); this
module re-exports its classes and adds the robot descriptions and the chain table.

Main names (see the C++ docstrings for all options):

- ``Chain(urdf_xml, base, tip, *, virtual_planar_base=False, base_range=2.0, base_velocity=(0.3, 0.3, 1.0),
  soft_limits=True)`` with ``dof``, ``joint_names``, ``lower``, ``upper`` (the ``<safety_controller>`` soft
  limits where the URDF has them, as the robot's controllers enforce them; ``hard_lower``/``hard_upper``
  are ``<limit>``; ``-inf``/``inf`` for continuous joints; use
  ``continuous`` / ``nominal``), ``velocity_limits``, ``fk(q) -> (pos, quat_xyzw)``, ``fk_matrix(q)``,
  ``jacobian(q) -> (6, dof)``, ``ik(pos, quat_xyzw, seed=None, tol=1e-5, timeout_ms=5.0) -> (q, ok)``.
- ``TrackingIK(chain, weights=None, posture=None, damping=None, *, error_damping, posture_gain, gain,
  max_linear_speed, max_angular_speed, collision=None)`` with ``step(q, target_pos, target_quat_xyzw, dt,
  out=None)`` and ``step_delta(q, delta_pos, delta_rotvec, dt, out=None)`` -> ``TrackingResult`` (``q``,
  ``dq``, ``clamped``, ``collision``, ``pos_error``, ``rot_error``, ``min_distance``, ``base_twist``); pass
  a ``TrackingResult()`` as ``out`` to reuse it (no allocation per tick).
  ``collision``: a ``SelfCollision`` (see ``telemoma.kinematics.collision.collision_for``): every checked
  pair stays at least its margin apart; the arm slides along the obstacle (``collision`` / ``clamped``).
- ``UrdfTree(urdf_xml, *, soft_limits=True)``: every link and joint (``joints``, ``joint(name)``,
  ``links``, ``collision(link)``, ``link_poses(positions)``) -- the project's one URDF reader.
  Joints with weight > 1 (base, torso: see ``default_weights``) move only when the primary joints
  cannot do the task and take no part in the posture task. On virtual-base chains the base velocity
  limits apply per axis in the chain frame; re-anchor the base joints to 0 each tick to get them in the
  base frame. A correction too fast for the velocity limits is scaled down as a whole (``clamped``).
- ``BaseMapper(kind, max_vel, max_acc, lateral="refuse", lateral_gain=1.0, max_reverse=None)`` with
  ``step(twist_xyw, dt)``, ``reset()``, ``lateral_refused``, ``saturated``. Velocity limits scale the
  whole twist (direction kept); acceleration limits act per axis.
- ``TorsoMapper(lower, upper, max_vel)`` with ``step(current, delta, dt)``.
- ``CHAINS``, ``chain_for(robot, name, urdf=None)``, ``bundled_urdf(robot)``, ``robot_urdf(robot, param)``.

Bad input (malformed URDF, unknown link, wrong vector length, NaN/inf) raises ``ValueError``.
"""

import os
import socket
import xmlrpc.client
from pathlib import Path
from typing import Any, Dict, Optional, Tuple
from urllib.parse import urlparse

from telemoma._kinematics import (  # noqa: F401  (re-exported API)
    BaseMapper,
    Chain,
    SelfCollision,
    TorsoMapper,
    TrackingIK,
    TrackingResult,
    TreeCollision,
    UrdfJoint,
    UrdfTree,
    bench_global,
    bench_tracking,
)

__all__ = [
    "CHAINS",
    "DEFAULT_WEIGHTS",
    "ROBOTS",
    "URDF_FILES",
    "BaseMapper",
    "Chain",
    "SelfCollision",
    "TorsoMapper",
    "TrackingIK",
    "TrackingResult",
    "TreeCollision",
    "UrdfJoint",
    "UrdfTree",
    "bundled_urdf",
    "chain_for",
    "default_weights",
    "robot_urdf",
    "urdf_dir",
]

ROBOTS = ("tiago", "hsr", "fetch")

URDF_FILES = {"tiago": "tiago_dual.urdf", "hsr": "hsrb.urdf", "fetch": "fetch.urdf"}

# robot -> chain name -> (base link, tip link, Chain keyword options)
CHAINS: Dict[str, Dict[str, Tuple[str, str, Dict[str, Any]]]] = {
    "fetch": {
        "arm": ("torso_lift_link", "gripper_link", {}),
        "arm_torso": ("base_link", "gripper_link", {}),
    },
    "tiago": {
        "left": ("torso_lift_link", "arm_left_tool_link", {}),
        "right": ("torso_lift_link", "arm_right_tool_link", {}),
        "left_torso": ("base_footprint", "arm_left_tool_link", {}),
        "right_torso": ("base_footprint", "arm_right_tool_link", {}),
    },
    "hsr": {
        "whole_body": ("base_footprint", "hand_palm_link", {"virtual_planar_base": True}),
        "arm": ("base_footprint", "hand_palm_link", {}),
    },
}

# Per-joint cost for whole-body tracking: the base and the torso move only when the arm needs them.
# (HSR's arm_lift_joint is an arm joint -- the torso follows it -- so it keeps weight 1.)
DEFAULT_WEIGHTS = {"base_x": 50.0, "base_y": 50.0, "base_yaw": 50.0, "torso_lift_joint": 500.0}


def urdf_dir() -> Path:
    """Directory of the bundled URDFs: $TELEMOMA_URDF_DIR, else <repo>/urdf."""
    env = os.environ.get("TELEMOMA_URDF_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent.parent.parent / "urdf"


def _check_robot(robot: str) -> None:
    if robot not in URDF_FILES:
        raise ValueError("unknown robot {!r}; expected one of {}".format(robot, ", ".join(ROBOTS)))


def bundled_urdf(robot: str) -> str:
    """The project's own kinematic URDF of `robot` ("tiago", "hsr" or "fetch") as a string."""
    _check_robot(robot)
    path = urdf_dir() / URDF_FILES[robot]
    if not path.is_file():
        raise FileNotFoundError(
            f"bundled URDF {path} not found (set TELEMOMA_URDF_DIR to the directory holding {URDF_FILES[robot]})")
    return path.read_text()


def _timeout_transport(timeout: float) -> xmlrpc.client.Transport:
    class _T(xmlrpc.client.Transport):
        def make_connection(self, host):  # type: ignore[override]
            conn = super().make_connection(host)
            conn.timeout = timeout
            return conn

    return _T()


def _param_from_master(param: str, timeout: float) -> Optional[str]:
    """Value of `param` from the ROS master in $ROS_MASTER_URI, or None (never blocks > ~2*timeout).

    Talks the ROS master XML-RPC API directly (what rospy.get_param does) so that an unreachable or
    hung master costs a bounded time instead of rospy's retry loop.
    """
    uri = os.environ.get("ROS_MASTER_URI")
    if not uri:
        return None
    parsed = urlparse(uri)
    host, port = parsed.hostname, parsed.port or 11311
    if not host:
        return None
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
        proxy = xmlrpc.client.ServerProxy(uri, transport=_timeout_transport(timeout))
        code, _msg, value = proxy.getParam("/telemoma_urdf_lookup", param)
    except (OSError, xmlrpc.client.Error, ValueError):
        return None
    if code != 1 or not isinstance(value, str) or not value.strip():
        return None
    return value


def robot_urdf(robot: str, param: str = "/robot_description", timeout: float = 0.5) -> str:
    """The robot's URDF: the ROS parameter `param` when a master is reachable and has it, else bundled."""
    _check_robot(robot)
    value = _param_from_master(param, timeout)
    if value is not None:
        return value
    return bundled_urdf(robot)


def chain_for(robot: str, name: str, urdf: Optional[str] = None) -> Chain:
    """The named chain of CHAINS[robot] built from `urdf` (default: the bundled description)."""
    _check_robot(robot)
    chains = CHAINS[robot]
    if name not in chains:
        expected = ", ".join(sorted(chains))
        raise ValueError(f"unknown chain {name!r} for robot {robot!r}; expected one of {expected}")
    base, tip, options = chains[name]
    return Chain(bundled_urdf(robot) if urdf is None else urdf, base, tip, **options)


def default_weights(chain: Chain) -> "Any":
    """Per-joint weights for TrackingIK: DEFAULT_WEIGHTS for base/torso joints, 1 for the rest."""
    import numpy as np

    return np.array([DEFAULT_WEIGHTS.get(n, 1.0) for n in chain.joint_names])
