"""After rospy.init_node, the command line's own log lines still reach the terminal."""

import os
import subprocess
import sys

SCRIPT = r"""
import logging, sys
logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s", stream=sys.stderr)
from telemoma.rosnode import init_node
import rospy
name = init_node("telemoma_log_probe")
logging.getLogger("telemoma.probe").info("still visible after init_node as %s", name)
rospy.loginfo("from rospy")
rospy.signal_shutdown("done")
"""


def test_init_node_keeps_the_terminal_log(ros_master):
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    assert "telemoma.probe: still visible after init_node as /telemoma_log_probe" in r.stderr
    assert (r.stdout + r.stderr).count("from rospy") == 1  # rospy's own lines are printed once, not twice
    assert "rospy.core: signal_shutdown" not in r.stderr  # rospy internals: only WARNING and up
