"""`telemoma demo` and `telemoma bench loop` as a user runs them: own private roscore + simulator,
clean exit codes, clear errors, no leftover processes."""

import json
import os
import re
import shutil
import subprocess
import sys

from conftest import ROOT, VENV_BIN, wait_for

TELEMOMA = os.path.join(VENV_BIN, "telemoma")
SHORT_BAG = os.path.join(ROOT, "tests", "data", "vr_reanchor.bag")  # 3 s of right-hand motion


def run(*args, env=None, timeout=120):
    e = dict(os.environ)
    for k in ("ROS_MASTER_URI", "ROS_HOME"):  # the demo must not need (or touch) a running master
        e.pop(k, None)
    e.update(env or {})
    return subprocess.run([TELEMOMA, *args], capture_output=True, text=True, timeout=timeout, env=e,
                          cwd="/")


def test_demo_runs_a_recording_on_its_own_stack_and_reports():
    p = run("-q", "demo", "--robot", "fetch", "--bag", SHORT_BAG, "--json")
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    summary = json.loads(p.stdout[p.stdout.index("{"):])
    assert summary["robot"] == "fetch"
    # the achieved rate and latency are this machine's figures (printed by the demo), not a test:
    # the loop is paced, so it never beats its nominal rate, and it ran the whole recording
    assert summary["ticks"] > 100 and 0 < summary["rate_hz"] <= 100.0 * 1.05
    assert summary["commands_sent"].get("right_arm", 0) > 0
    assert "left_arm" not in summary["commands_sent"]  # Fetch has one arm: the left hand is ignored
    lat = summary["latency_ms"]
    assert lat["n"] > 0 and 0 < lat["p50"] <= lat["p99"] < float("inf")
    assert "right" in summary["ee_tracking_error"]
    # progress lines are printed once per second
    assert p.stdout.count("ticks=") >= 2


def _processes_of(uri: str):
    """Pids of this user's processes that use the ROS master at `uri` (its roscore, simulator, nodes):
    another test's or a benchmark's simulator on the same machine is not the demo's."""
    port = uri.rstrip("/").rsplit(":", 1)[1]
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/environ", "rb") as f:
                env = f.read().split(b"\0")
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().split(b"\0")
        except OSError:  # ended meanwhile, or not ours
            continue
        if f"ROS_MASTER_URI={uri}".encode() in env or (b"-p" in cmd and port.encode() in cmd):
            found.append(int(pid))
    return found


def test_demo_cleans_up_its_roscore_and_simulator():
    p = run("-q", "demo", "--robot", "hsr", "--bag", SHORT_BAG)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "demo summary (hsr)" in p.stdout and "command latency" in p.stdout
    m = re.search(r"simulator at (http://\S+?),", p.stdout)
    assert m, p.stdout[-2000:]
    assert _processes_of(m.group(1)) == [], "the demo left its roscore or simulator running"


def test_demo_without_roscore_says_so():
    assert shutil.which("roscore", path=VENV_BIN) is None
    p = run("demo", env={"PATH": VENV_BIN})  # no Debian ROS on PATH
    assert p.returncode == 1
    assert "roscore not found" in p.stderr and "make setup" in p.stderr


def test_demo_needs_a_recorded_device():
    p = run("demo", "--config", "scripted")
    assert p.returncode == 1 and "source: bag" in p.stderr


def test_demo_and_bench_help():
    for args in (["demo", "--help"], ["bench", "loop", "--help"]):
        p = run(*args)
        assert p.returncode == 0 and "--robot" in p.stdout


def test_bench_loop_prints_the_figures():
    p = subprocess.run([sys.executable, "-m", "telemoma.cli", "-q", "bench", "loop", "--robot", "tiago",
                        "--duration", "1.5", "--json"], capture_output=True, text=True, timeout=120,
                       env={k: v for k, v in os.environ.items() if k != "ROS_MASTER_URI"})
    assert p.returncode == 0, p.stderr[-2000:]
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert set(r["latency_ms"]) >= {"p50", "p99"} and r["latency_ms"]["p50"] > 0
    assert r["latency_ms"]["p99"] >= r["latency_ms"]["p50"] and r["latency_ms"]["n"] > 0
    # the rate is the machine's figure; a paced loop never beats the nominal rate
    assert r["cpu_ms_per_tick"] > 0 and r["ticks"] > 0 and 0 < r["rate_hz"] <= r["nominal_hz"] * 1.05


def test_ctrl_c_stops_the_demo_and_its_children():
    import signal
    import time

    e = {k: v for k, v in os.environ.items() if k not in ("ROS_MASTER_URI", "ROS_HOME")}
    p = subprocess.Popen([TELEMOMA, "demo", "--robot", "tiago"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, env=e, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        lines = []
        while time.monotonic() < deadline:  # wait until the session runs
            line = p.stdout.readline()
            lines.append(line)
            if "ticks=" in line:
                break
        assert any("ticks=" in x for x in lines), "".join(lines)
        os.kill(p.pid, signal.SIGINT)  # the demo process only, as a terminal's Ctrl-C reaches it
        out, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130, out[-2000:]
    assert "interrupted" in out
    # The private roscore and the simulator (their own process groups) must be gone.
    import re

    pids = [int(m) for m in re.findall(r"\(pid (\d+)", "".join(lines) + out)]
    assert len(pids) == 2, out[-2000:]
    def gone(pid: int) -> bool:
        try:
            with open(f"/proc/{pid}/status") as f:
                return "zombie" in f.read().lower()
        except FileNotFoundError:
            return True

    # the demo has exited: its children were signalled and waited for; allow their reaping to be seen
    wait_for(lambda: all(gone(pid) for pid in pids), 5, what=f"roscore and sim ({pids}) to be gone")
