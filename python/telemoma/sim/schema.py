"""The simulator's parameters, declared once (config/params.py): every key of a robot's sim file
(sim/robots/<robot>.yaml or `telemoma sim --config PATH`), its type, range, default and meaning.

`SCHEMA.validate` checks a whole file (unknown keys name the closest known one); sim/config.py turns
the values into the simulator's dataclasses and adds the checks that span keys. `telemoma sim
--params` prints this table.
"""

from typing import Any, Sequence

from telemoma.config.params import (
    Param,
    Schema,
    choice,
    flag,
    integer,
    names,
    number,
    records,
    required,
    section,
    table,
    text,
    vector,
)


def absolute_topic(t: Any) -> str:
    if not t:
        raise ValueError("expected a topic name, got an empty string")
    if not t.startswith("/"):
        raise ValueError(f"topic {t!r} must be absolute (start with /)")
    return str(t)


def _nonempty(s: Any) -> str:
    if not s:
        raise ValueError("expected a non-empty string")
    return str(s)


def topic(name: str, help: str) -> Param:
    return required(text(name, None, help=help + " (absolute topic)", check=absolute_topic))


def name(name_: str, help: str, default: Any = None) -> Param:
    p = text(name_, default, help=help, check=_nonempty)
    return p if default is not None else required(p)


def name_list(name_: str, help: str, default: Sequence[str] = ()) -> Param:
    return names(name_, default, help=help)


def _namespace(ns: Any) -> None:
    if not isinstance(ns, str) or not ns.startswith("/"):
        raise ValueError(f"namespace {ns!r} must be absolute (start with /)")


WHEELS = Schema(
    name("left", "left wheel joint"),
    name("right", "right wheel joint"),
    required(number("radius", None, above=0, help="wheel radius (m)")),
    required(number("separation", None, above=0, help="distance between the wheels (m)")),
)

BASE = Schema(
    required(choice("model", None, ("omni", "diff"), help="omni: x, y and yaw; diff: x and yaw (wheels)")),
    topic("command", "geometry_msgs/Twist command topic of the base controller"),
    topic("odom", "nav_msgs/Odometry topic the base publishes"),
    name_list("extra_odom", "further odometry topics with the same pose (e.g. HSR's wheel odometry)"),
    required(number("timeout", None, above=0, help="a command older than this stops the base (s)")),
    required(vector("max_vel", None, 3, lo=0, help="velocity limits [x (m/s), y (m/s), yaw (rad/s)]")),
    vector("max_acc", None, 3, above=0, optional=True,
           help="acceleration limits [x, y, yaw]; null: commands take effect at once"),
    required(number("odom_rate_hz", None, above=0, help="odometry publishing rate (Hz)")),
    section("wheels", WHEELS, optional=True, help="wheel joints to turn in /joint_states (diff drive)"),
)

MUX_INPUT = Schema(
    name("name", "input name (as in the robot's twist_mux yaml)"),
    topic("topic", "input topic"),
    required(integer("priority", None, 0, 255, help="higher wins")),
    required(number("timeout", None, lo=0, help="the input is ignored once silent this long (s; locks: 0 = never)")),
)

TWIST_MUX = Schema(
    topic("output", "where the winning input goes (the base command)"),
    required(records("topics", MUX_INPUT, help="velocity inputs (geometry_msgs/Twist)")),
    records("locks", MUX_INPUT, help="std_msgs/Bool locks: while true, inputs at or below the priority are blocked"),
)

CMD_VEL_MUX = Schema(
    topic("name", "the mux's service namespace (topic_tools mux: select, add, list)"),
    topic("output", "where the selected input goes"),
    required(name_list("inputs", "input topics; the first is selected at start")),
)

GRASP = Schema(
    required(number("grasp", None, help="position a grasp call moves the gripper joint to")),
    required(number("release", None, help="position a release call moves it to")),
)

CONTROLLER = Schema(
    required(name_list("joints", "the controller's joints, in its order")),
    name_list("commands", "trajectory_msgs/JointTrajectory topics under the namespace (command, safe_command)"),
    name_list("actions", "FollowJointTrajectory servers (relative to the namespace, or absolute)"),
    flag("state", True, help="publish <ns>/state (false: the real controller publishes none)"),
    required(number("goal_tolerance", None, above=0, help="final position tolerance of a goal (rad or m)")),
    required(number("goal_time", None, lo=0, help="time after the trajectory's end a goal may take (s)")),
    section("grasp_services", GRASP, optional=True, help="std_srvs/Empty grasp and release services"),
)

GRIPPER = Schema(
    name("action", "GripperCommand action name under the namespace"),
    required(name_list("joints", "the two finger joints")),
    required(vector("gap", None, 2, lo=0, help="[min, max] opening (m)")),
    required(number("max_effort", None, above=0, help="largest effort a goal may ask (N)")),
    required(number("tolerance", None, above=0, help="position tolerance of a goal (m)")),
)

CARTESIAN_TWIST = Schema(
    topic("topic", "geometry_msgs/TwistStamped command topic"),
    name("root", "frame the twist is expressed in"),
    name("tip", "link the twist moves"),
    required(number("timeout", None, above=0, help="a twist older than this stops the arm (s)")),
    name("controller", "the joint controller (a key of controllers) whose joints move"),
)

CAMERA = Schema(
    topic("image", "sensor_msgs/Image topic (rgb8)"),
    topic("info", "sensor_msgs/CameraInfo topic"),
    name("frame", "optical frame of the images"),
    required(integer("width", None, 1, 4096, help="pixels")),
    required(integer("height", None, 1, 4096, help="pixels")),
    required(number("rate_hz", None, above=0, help="frames per second")),
)

FRAMES = Schema(name("odom", "odometry frame"), name("base", "base frame"))
JOINT_STATES = Schema(topic("topic", "sensor_msgs/JointState topic"),
                      required(number("rate_hz", None, above=0, help="publishing rate (Hz)")))

SCHEMA = Schema(
    name("robot", "which robot the file describes (tiago, hsr, fetch)"),
    name("urdf", "URDF file, relative to the simulator's data directory or absolute"),
    required(number("rate_hz", None, above=0, help="integration tick (Hz)")),
    section("frames", FRAMES, required=True, help="frame names of /tf"),
    section("joint_states", JOINT_STATES, required=True, help="the joint state stream"),
    required(number("tf_rate_hz", None, above=0, help="/tf publishing rate (Hz)")),
    section("base", BASE, required=True, help="the mobile base's controller"),
    section("twist_mux", TWIST_MUX, optional=True, help="a twist_mux in front of the base (Tiago)"),
    section("cmd_vel_mux", CMD_VEL_MUX, optional=True, help="a topic_tools mux in front of the base (Fetch)"),
    table("controllers", CONTROLLER, required=True, key_check=_namespace,
          help="joint trajectory controllers by absolute namespace"),
    table("grippers", GRIPPER, key_check=_namespace, help="GripperCommand action servers by absolute namespace"),
    section("cartesian_twist", CARTESIAN_TWIST, optional=True, help="a Cartesian twist interface (Fetch)"),
    table("initial_positions", number("position", None), help="joint -> start position (rad or m)"),
    section("camera", CAMERA, optional=True, help="the rendered head camera (--camera)"),
)
