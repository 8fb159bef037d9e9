"""Crash safety and a full disk: SIGKILL of the recorder mid-episode loses at most the last second and
the next start repairs the bag; a full file system stops recording with one message while the
control loop keeps running."""

import os
import re
import signal
import subprocess
import tempfile
import time

import numpy as np
import pytest

from conftest import VENV_BIN, wait_for
from record_rig import SCRIPTED, start_sim
from telemoma.record import topics
from telemoma.record.bagread import read_episode

TELEMOMA = os.path.join(VENV_BIN, "telemoma")


@pytest.fixture
def sim(ros_node, procs):
    return start_sim(procs)


def _config(tmp_path, rate: int = 100) -> str:
    p = tmp_path / "scripted.yaml"
    p.write_text(SCRIPTED.replace("devices:", f"rate_hz: {rate}\ndevices:"))
    return str(p)


def test_sigkill_loses_at_most_a_second_and_the_next_start_repairs(sim, procs, tmp_path):
    d = str(tmp_path / "eps")
    cfg = _config(tmp_path)
    tele = procs.telemoma("teleop", "--robot", "tiago", "--config", cfg, "--record", d)
    active = os.path.join(d, "episode_0001" + topics.ACTIVE_SUFFIX)
    # the episode opens (and the recorder process writes camera frames) before the robot is connected:
    # wait for the control loop's devices, which start right before it runs
    for line in tele.stdout:
        if re.search(r"device \S+ \(scripted\) drives", line):
            break
    wait_for(lambda: os.path.exists(active) and os.path.getsize(active) > 200_000, timeout=60, interval=0.05,
             what="the episode to be written")
    time.sleep(1.5)
    killed_at = time.time()
    os.killpg(tele.pid, signal.SIGKILL)
    tele.wait(10)
    assert os.path.exists(active)
    with pytest.raises(ValueError, match="record repair"):
        read_episode(active)  # unindexed: unreadable until repaired
    # the next recording session in DIR repairs it first
    tele2 = procs.telemoma("teleop", "--robot", "tiago", "--config", cfg, "--record", d, "--duration", "1.5")
    out, _ = tele2.communicate(timeout=90)
    assert tele2.returncode == 0, out[-3000:]
    assert "repaired an unfinished recording" in out and "episode_0001.bag" in out
    ep = read_episode(os.path.join(d, "episode_0001.bag"))
    assert ep.outcome == "interrupted" and ep.meta.get("repaired") is True
    assert ep.meta["task"] == "" and ep.meta["robot"] == "tiago"
    assert killed_at - ep.stamps[-1] <= 1.0, f"lost {killed_at - ep.stamps[-1]:.2f} s"
    assert len(ep.actions) > 100 and np.all(np.diff(ep.stamps) > 0)
    assert os.path.exists(os.path.join(d, "episode_0002.bag"))  # the new session recorded its own


def test_record_repair_cli(tmp_path):
    d = tmp_path / "empty"
    d.mkdir()
    p = subprocess.run([TELEMOMA, "record", "repair", str(d)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "nothing to repair" in p.stdout
    bad = d / ("episode_0007" + topics.ACTIVE_SUFFIX)
    bad.write_bytes(b"not a bag at all")
    p = subprocess.run([TELEMOMA, "record", "repair", str(d)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "episode_0007" in p.stdout and "cannot reindex" in p.stdout
    assert bad.exists()  # left alone for a human to look at


@pytest.fixture
def small_fs():
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    d = tempfile.mkdtemp(prefix="telemoma-full-")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", d], capture_output=True, text=True)
    if r.returncode != 0:
        os.rmdir(d)
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    yield d
    subprocess.run(["umount", "-l", d])
    os.rmdir(d)


def test_full_disk_stops_recording_once_and_the_loop_goes_on(sim, procs, tmp_path, small_fs):
    import rospy
    from sensor_msgs.msg import JointState

    cfg = _config(tmp_path, rate=50)
    tele = procs.telemoma("teleop", "--robot", "tiago", "--config", cfg, "--record", small_fs, "--duration", "6")
    lines = []
    for line in tele.stdout:
        lines.append(line)
        if "RECORDING STOPPED" in line:
            break
    assert any("RECORDING STOPPED" in ln for ln in lines), "".join(lines)[-3000:]
    # the robot keeps being driven after recording stopped: the arm joints still move
    first = rospy.wait_for_message("/joint_states", JointState, timeout=10)
    time.sleep(0.5)
    later = rospy.wait_for_message("/joint_states", JointState, timeout=10)
    assert np.max(np.abs(np.subtract(later.position, first.position))) > 1e-3
    rest, _ = tele.communicate(timeout=60)
    out = "".join(lines) + rest
    assert tele.returncode == 0, out[-3000:]
    assert out.count("RECORDING STOPPED") == 1 + out.count("  RECORDING STOPPED")  # one log line (+ summary)
    assert "No space left on device" in out
    m = re.search(r"ran (\d+) ticks in ([\d.]+) s \(([\d.]+) Hz", out)
    assert m and float(m.group(3)) > 40.0, out[-2000:]  # nominal 50 Hz: the loop kept its rate


def test_unwritable_directory_is_a_clear_error(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    p = subprocess.run([TELEMOMA, "teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--record",
                        str(target / "sub"), "--duration", "0.5"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "cannot record into" in p.stderr and str(target) in p.stderr
