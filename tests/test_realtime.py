"""Real-time scheduling of the control thread (--rt-priority): only the loop's thread, only while it runs,
never the threads it starts; refused cleanly where the system does not allow it."""

import logging
import os
import shutil
import subprocess
import sys
import threading

import pytest

from conftest import ROOT
from telemoma import realtime

RESET = getattr(os, "SCHED_RESET_ON_FORK", 0)
linux_only = pytest.mark.skipif(not hasattr(os, "sched_setscheduler"), reason="no sched_setscheduler here")


def _policy() -> int:
    return os.sched_getscheduler(0) & ~RESET


def _allowed() -> bool:
    """Whether this process may take SCHED_RR (root, CAP_SYS_NICE or an rtprio limit)."""
    out = {}

    def probe() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(1))
            out["ok"] = True
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            out["ok"] = False

    t = threading.Thread(target=probe)
    t.start()
    t.join()
    return out["ok"]


def test_the_priority_is_checked_before_anything_runs():
    assert realtime.check(0) == 0 and realtime.check(realtime.MAX_PRIORITY) == realtime.MAX_PRIORITY
    for bad in (-1, realtime.MAX_PRIORITY + 1):
        with pytest.raises(ValueError, match="rt-priority"):
            realtime.check(bad)
    r = subprocess.run([sys.executable, "-m", "telemoma.cli", "demo", "--rt-priority", "80"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2 and "--rt-priority 80: expected 0 (off) or 1..49" in r.stderr
    r = subprocess.run([sys.executable, "-m", "telemoma.cli", "bench", "record", "--rt-priority", "high"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2 and "expected an integer 0..49, got 'high'" in r.stderr


@linux_only
def test_only_the_calling_thread_and_only_until_normal():
    if not _allowed():
        pytest.skip("this process may not take SCHED_RR (not root, no CAP_SYS_NICE, no rtprio limit): "
                    "test_refused_priority_leaves_normal_scheduling covers it")
    seen = {}

    def control() -> None:
        assert realtime.apply(7, "control loop")
        seen["control"] = (_policy(), os.sched_getparam(0).sched_priority)

        def child() -> None:
            seen["child"] = _policy()

        t = threading.Thread(target=child)  # rospy's and pools' threads started from the control thread
        t.start()
        t.join()
        realtime.normal()
        seen["after"] = _policy()

    t = threading.Thread(target=control)
    t.start()
    t.join()
    assert seen["control"] == (os.SCHED_RR, 7)
    assert seen["child"] == os.SCHED_OTHER, "a thread started by the control thread must not inherit SCHED_RR"
    assert seen["after"] == os.SCHED_OTHER
    assert _policy() == os.SCHED_OTHER, "the test's own thread was never changed"


@linux_only
def test_refused_priority_leaves_normal_scheduling():
    """An unprivileged user with no rtprio limit: apply() says why and the thread stays normal."""
    code = ("import logging, os, sys; logging.basicConfig(level=logging.INFO, stream=sys.stdout);"
            "from telemoma import realtime;"
            "ok = realtime.apply(5, 'control loop');"
            "print('result', ok, os.sched_getscheduler(0) & ~getattr(os, 'SCHED_RESET_ON_FORK', 0))")

    def no_rtprio() -> None:  # a plain user on a robot PC: RLIMIT_RTPRIO 0
        import resource

        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))

    cmd = [sys.executable, "-c", code]
    if os.geteuid() == 0:  # root keeps CAP_SYS_NICE through any rlimit: start the child without it
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip("running as root and no setpriv (util-linux) to drop CAP_SYS_NICE")
        cmd = [setpriv, "--inh-caps=-sys_nice", "--bounding-set=-sys_nice", "--"] + cmd
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "python"))
    r = subprocess.run(cmd, capture_output=True, text=True, cwd="/", env=env, preexec_fn=no_rtprio, timeout=60)
    assert r.returncode == 0, r.stderr
    assert f"result False {os.SCHED_OTHER}" in r.stdout
    assert "control loop: real-time priority 5 refused" in r.stdout and "normal scheduling" in r.stdout


@linux_only
def test_a_teleop_session_runs_its_loop_real_time_and_gives_it_back(caplog):
    from telemoma.channel.assignment import load_assignment
    from telemoma.robots import create_robot, load_profile
    from telemoma.teleop import TeleopSession

    profile = load_profile("tiago")
    session = TeleopSession(load_assignment(os.path.join(ROOT, "configs", "scripted.yaml")), profile,
                            create_robot(profile, dry_run=True), 100.0)
    policies = []
    session.loop.add_tick_listener(lambda action: policies.append(_policy()))
    allowed = _allowed()
    out = {}

    def control() -> None:
        with caplog.at_level(logging.INFO, logger="telemoma.realtime"):
            session.start()
            try:
                out["stats"] = session.run(0.5, rt_priority=3)
            finally:
                session.stop()
        out["after"] = _policy()

    t = threading.Thread(target=control)
    t.start()
    t.join(60)
    assert not t.is_alive()
    assert out["stats"].ticks >= 1 and policies
    expected = os.SCHED_RR if allowed else os.SCHED_OTHER
    assert set(policies) == {expected}
    assert out["after"] == os.SCHED_OTHER
    msgs = " ".join(r.getMessage() for r in caplog.records)
    assert ("real-time scheduling (SCHED_RR 3)" in msgs) if allowed else ("refused" in msgs)
