"""Loop statistics are bounded: a fixed ring for percentiles, exact streaming count/sum/max."""

import time
import tracemalloc

import numpy as np
import pytest

from telemoma.channel import loop as loop_module
from telemoma.channel.consolidate import Channel
from telemoma.channel.loop import ControlLoop, LoopStats, Window
from telemoma.robots.dry_run import DryRunRobot
from telemoma.robots.profile import load_profile


def test_a_long_run_uses_constant_memory_and_keeps_exact_totals():
    st = LoopStats()
    for k in range(20000):  # fill the rings (with distinct float objects, as a real run does)
        st.add(1e-5 + k * 1e-12 - k * 1e-12, 0.001 + k * 1e-15 - k * 1e-15)
    # only what this test and the stats code allocate: threads left by earlier tests allocate too
    mine = [tracemalloc.Filter(True, __file__), tracemalloc.Filter(True, loop_module.__file__)]
    tracemalloc.start()
    before = tracemalloc.take_snapshot().filter_traces(mine)
    for k in range(200_000):  # 200 s at 1 kHz (was two floats per tick forever: ~1.8 GB per 8 h)
        st.add(1e-5 + (k % 10) * 1e-6, 0.001 + (0.0005 if k == 150_000 else 0.0))
    after = tracemalloc.take_snapshot().filter_traces(mine)
    tracemalloc.stop()
    grown = sum(d.size_diff for d in after.compare_to(before, "filename"))
    assert grown < 64 * 1024, grown
    s = st.summary(1000.0)
    assert s["tick_us"]["max"] == pytest.approx(19.0)
    assert s["tick_us"]["mean"] == pytest.approx((20000 * 10 + 200_000 * 14.5) / 220_000, abs=0.01)
    assert s["period_jitter_ms"]["max"] == pytest.approx(0.5)  # the one late tick, long out of the ring
    assert st.rate_hz == pytest.approx(1000.0, rel=1e-3) and s["window_ticks"] == 8192


def test_window_percentiles_are_over_the_newest_values():
    w = Window(size=100)
    for v in range(1000):
        w.append(float(v))
    assert len(w) == 1000 and list(w.recent()) == [float(v) for v in range(900, 1000)]
    assert w.summary()["median"] == pytest.approx(949.5) and w.summary()["max"] == 999.0
    assert np.isnan(Window().summary()["median"])


def test_the_control_loop_reports_through_the_bounded_stats():
    profile = load_profile("tiago")
    loop = ControlLoop(Channel(profile, None, 200.0), DryRunRobot(profile, log_every=10 ** 9), 200.0)
    t0 = time.monotonic()
    st = loop.run(max_ticks=100)
    assert st.ticks == 100 and len(st.tick_s) == 100 and len(st.period_s) == 99
    s = st.summary(200.0)
    # the achieved rate is this machine's; it is the counted periods' rate and never beats the nominal
    assert 0.0 < s["rate_hz"] <= 200.0 * 1.05 and s["rate_hz"] == pytest.approx(99 / sum(st.period_s.recent()))
    assert time.monotonic() - t0 < 99 / s["rate_hz"] + 30
