"""Initialising this process's rospy node without losing the terminal log, and with /rosout.

rospy.init_node loads ROS's logging configuration, which replaces the root logger's handlers with
the ROS log file: every `telemoma.*` log line would then vanish from the terminal. Here the
handlers the command line set up are put back (skipping rospy's own `rosout` records, which ROS
already prints), so users see what happened and the ROS log file still gets everything. The
`telemoma` logger also gets rospy's /rosout handler, so rqt_console, `rostopic echo /rosout` and
bags see telemoma's lines at their levels (DEBUG, INFO, WARN, ERROR, FATAL).

Node names are stable (`telemoma_teleop`, `telemoma_sim`): a second node of the same name replaces
the first, as in any ROS node; `__name:=other` renames one, `anonymous=True` adds a unique suffix.
"""

import logging


class _NotRosout(logging.Filter):
    """rosout records are printed by ROS's own handler; rospy's internal chatter only from WARNING."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.name.startswith("rosout"):
            return False
        return not (record.name.startswith("rospy") and record.levelno < logging.WARNING)


def _add_rosout_handler() -> None:
    from rospy.impl.rosout import RosOutHandler

    lg = logging.getLogger("telemoma")
    if not any(isinstance(h, RosOutHandler) for h in lg.handlers):
        lg.addHandler(RosOutHandler())


def init_node(name: str, anonymous: bool = False, disable_signals: bool = True) -> str:
    """Initialise the node once (rospy allows one per process) and return its name."""
    import rospy

    if rospy.core.is_initialized():
        return rospy.get_name()
    root = logging.getLogger()
    kept = list(root.handlers)
    level = root.level
    rospy.init_node(name, anonymous=anonymous, disable_signals=disable_signals)
    for handler in kept:
        if handler not in root.handlers:
            if not any(isinstance(f, _NotRosout) for f in handler.filters):
                handler.addFilter(_NotRosout())
            root.addHandler(handler)
    if kept:
        root.setLevel(level)
    # a logging configuration may also disable loggers that already exist: ours must keep talking
    for lname, lg in logging.Logger.manager.loggerDict.items():
        if lname.startswith("telemoma") and isinstance(lg, logging.Logger):
            lg.disabled = False
    _add_rosout_handler()
    return rospy.get_name()


def shutting_down() -> bool:
    """True from the moment rospy begins to shut down.

    rospy closes every topic in a pre-shutdown hook, before `rospy.is_shutdown()` turns true, so a
    publish racing the shutdown fails on a closed topic while is_shutdown() still says False.
    """
    import rospy

    return rospy.core.is_shutdown_requested() or rospy.is_shutdown()
