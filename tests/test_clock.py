"""The one clock: virtual time runs scheduled callbacks in order and drives the loop's deadlines."""

import pytest

from telemoma import clock
from telemoma.channel.consolidate import Channel
from telemoma.channel.loop import ControlLoop
from telemoma.channel.schema import BaseCommand, now
from telemoma.robots.dry_run import DryRunRobot
from telemoma.robots.profile import load_profile


def test_virtual_clock_runs_callbacks_at_their_time_in_order():
    vc = clock.VirtualClock(10.0)
    seen = []
    vc.call_at(10.5, lambda: seen.append(("b", vc.now())))
    vc.call_at(10.2, lambda: seen.append(("a", vc.now())))
    vc.call_at(10.5, lambda: seen.append(("c", vc.now())))  # same time: scheduling order
    vc.advance_to(10.4)
    assert seen == [("a", 10.2)] and vc.now() == 10.4
    vc.sleep(0.2)
    assert seen == [("a", 10.2), ("b", 10.5), ("c", 10.5)] and vc.now() == pytest.approx(10.6)
    vc.advance_to(1.0)  # time never runs backwards
    assert vc.now() == pytest.approx(10.6) and vc.pending == 0


def test_use_swaps_the_current_clock_for_samples_and_the_loop():
    vc = clock.VirtualClock(100.0)
    profile = load_profile("tiago")
    with clock.use(vc):
        assert now() == 100.0 and BaseCommand(twist=[0.1, 0.0, 0.0], source="kb").stamp == 100.0
        robot = DryRunRobot(profile)
        loop = ControlLoop(Channel(profile, None, 100.0), robot, 100.0)
        stats = loop.run(duration=1.0)
    assert clock.current() is not vc and isinstance(clock.current(), clock.WallClock)
    # Deadlines on virtual time: exactly one tick per period, none overrun, the time is exact.
    assert stats.ticks == 100 and stats.overruns == 0
    assert vc.now() == pytest.approx(101.0)
    assert robot.ticks == 100
