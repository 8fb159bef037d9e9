"""The command line: --help on every subcommand, the dry-run teleop and the channel benchmark."""

import json
import os
import subprocess
import sys

import pytest

from telemoma.cli import build_parser

TELEMOMA = os.path.join(os.path.dirname(sys.executable), "telemoma")


def run(*args, timeout=120):
    return subprocess.run([TELEMOMA, *args], capture_output=True, text=True, timeout=timeout)


def _subcommands():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    out = []
    for name, p in sub.choices.items():
        out.append((name,))
        if name == "bench":
            bsub = next(a for a in p._actions if a.dest == "bench")
            out += [("bench", b) for b in bsub.choices]
    return out


@pytest.mark.parametrize("cmd", _subcommands(), ids=lambda c: " ".join(c))
def test_every_subcommand_has_help(cmd):
    r = run(*cmd, "--help", timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("usage: telemoma " + " ".join(cmd))


def test_no_command_prints_help_and_fails():
    r = run()
    assert r.returncode == 2 and "teleop" in r.stdout


def test_dry_run_teleop_runs_the_channel_end_to_end():
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--duration", "2", timeout=60)
    assert r.returncode == 0, r.stderr
    assert "device script (scripted) drives" in r.stderr
    assert "tick 100 base=[0.1 0.  0.1]" in r.stderr  # the dry-run robot logs the consolidated commands
    ticks = int(r.stderr.split("ran ", 1)[1].split()[0])
    assert 100 <= ticks <= 201  # 2 s at 100 Hz; a busy machine skips missed deadlines, never adds ticks


def test_teleop_bad_config_fails_clearly(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("devices:\n  x:\n    type: scripted\n    parts: [base]\n    params: {rate_hz: -5}\n")
    r = run("teleop", "--robot", "tiago", "--config", str(bad), "--dry-run", "--duration", "0.5", timeout=60)
    assert r.returncode == 1
    assert "scripted device: rate_hz must be in [1, 1000], got -5" in r.stderr


def test_bench_channel_json_shape():
    r = run("bench", "channel", "--json", "--duration", "1", timeout=60)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("tick_us", "period_jitter_ms"):
        assert d[key]["median"] > 0 and d[key]["p99"] >= d[key]["median"]
    # the achieved rate is the machine's (a figure, not a test); it must be what was counted, and a
    # paced loop never runs faster than asked
    # (rate = tick-to-tick periods over their total, which lies within the run's duration)
    assert d["ticks"] > 1 and d["rate_hz"] >= (d["ticks"] - 2) / d["duration_s"]
    assert d["rate_hz"] <= d["nominal_hz"] * 1.05 and d["samples_accepted"] > 0


@pytest.mark.parametrize("args, message", [
    (("--rate", "5000"), "--rate: the control rate must be a number of Hz in [1, 1000], got 5000"),
    (("--rate", "0"), "--rate: the control rate must be a number of Hz in [1, 1000], got 0"),
    (("--rate", "nan"), "got nan"),
    (("--duration", "nan"), "--duration: expected a number of seconds > 0, got nan"),
    (("--duration", "-1"), "--duration: expected a number of seconds > 0, got -1"),
])
def test_teleop_rejects_bad_rate_and_duration(args, message):
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", *args, timeout=60)
    assert r.returncode == 2 and message in r.stderr
    assert "Traceback" not in r.stderr


def test_teleop_rate_parameter_and_its_errors():
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--duration", "1", "_rate:=20")
    assert r.returncode == 0, r.stderr
    assert "ran 20 ticks" in r.stderr or "ran 19 ticks" in r.stderr or "ran 21 ticks" in r.stderr
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "_rate:=5000")
    assert r.returncode == 1 and "parameter /telemoma_teleop/rate: the control rate must be" in r.stderr
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "_rat:=10")
    assert r.returncode == 1 and "parameter /telemoma_teleop/rat: unknown parameter" in r.stderr
    r = run("teleop", "--config", "scripted", "--dry-run", "_robot:=hsr", "_devices/script/rate_hz:=-3")
    assert r.returncode == 1
    assert "scripted.yaml:7: scripted device: rate_hz must be in [1, 1000], got -3" in r.stderr
    assert "(set by parameter /telemoma_teleop/devices/script/rate_hz)" in r.stderr


def test_verbose_and_quiet_after_the_subcommand():
    r = run("teleop", "-v", "--robot", "tiago", "--config", "scripted", "--dry-run", "--duration", "0.3")
    assert r.returncode == 0, r.stderr
    assert " DEBUG " in r.stderr
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--duration", "0.3", "-q")
    assert r.returncode == 0 and " INFO " not in r.stderr


def test_check_errors_go_to_stderr_and_ok_to_stdout(tmp_path):
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--check", "_rate:=50")
    assert r.returncode == 0 and "ok:" in r.stdout and "at 50 Hz" in r.stdout and r.stderr.strip() == ""
    r = run("teleop", "--robot", "tiago", "--config", "nope", "--check")
    assert r.returncode == 1 and r.stdout == "" and "error: nope: no such configuration" in r.stderr


def test_demo_with_a_missing_bag_fails_before_starting_anything():
    r = run("demo", "--bag", "/nonexistent.bag", timeout=60)
    assert r.returncode == 1 and "--bag /nonexistent.bag: no such file (nothing was started)" in r.stderr
    assert "roscore" not in r.stderr and "simulator" not in r.stderr


@pytest.mark.parametrize("spec, message", [
    ("foo:bar", "unknown camera source 'foo:bar'; valid: realsense[:SERIAL], webcam["),
    ("webcam:/dev/video99", "camera source 'webcam:/dev/video99': /dev/video99 does not exist"),
])
def test_vision_camera_source_errors(spec, message):
    r = run("vision", "--camera", spec, "--duration", "1", timeout=120)
    assert r.returncode == 1 and message in r.stderr
    assert "the file does not exist" not in r.stderr


def test_vision_ros_camera_without_a_master_says_so():
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")
    r = subprocess.run([TELEMOMA, "vision", "--camera", "ros:/camera", "--duration", "1"], capture_output=True,
                       text=True, timeout=120, env=env)
    assert r.returncode == 1
    assert "no ROS master at ROS_MASTER_URI=http://127.0.0.1:9 to subscribe to /camera/color/image_raw" in r.stderr
    assert "no ROS node in this process" not in r.stderr


def test_sim_list_prints_once_without_a_master():
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")
    r = subprocess.run([TELEMOMA, "sim", "--robot", "hsr", "--list"], capture_output=True, text=True, timeout=60,
                       env=env)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert "sub /hsrb/command_velocity geometry_msgs/Twist" in r.stdout or lines
    assert len(lines) == len(set(lines)) and all(" " in ln for ln in lines)


def test_sim_errors_go_to_stderr():
    r = run("sim", "--robot", "tiago", "--rate", "0")
    assert r.returncode == 2 and r.stdout == "" and "--rate must be in" in r.stderr


def test_end_of_a_replayed_recording_and_silent_streams_are_said():
    # a device parameter over the config's: the short re-anchor recording instead of the demo session
    r = run("teleop", "--robot", "tiago", "--config", "demo_vr", "--dry-run", "--duration", "6",
            "_devices/vr/bag:=tests/data/vr_reanchor.bag", timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "device vr: the recording tests/data/vr_reanchor.bag has been replayed to its end" in r.stderr
    assert "base (vr): its stream went silent: the base stops" in r.stderr
    assert "left_arm (vr): its stream went silent: the arm holds" in r.stderr


def test_profile_flag_and_demo_rate_checked():
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--check", "--profile", "configs/robots/hsr.yaml")
    assert r.returncode == 1 and "robots/hsr.yaml: this profile is for 'hsr', not 'tiago'" in r.stderr
    r = run("teleop", "--robot", "hsr", "--config", "scripted", "--check", "--profile", "configs/robots/hsr.yaml")
    assert r.returncode == 0 and "valid for hsr" in r.stdout
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--check", "--profile", "nope")
    assert r.returncode == 1 and "error: nope: no such robot profile" in r.stderr
    r = run("demo", "--rate", "5000", timeout=60)
    assert r.returncode == 2 and "--rate: the control rate must be" in r.stderr
