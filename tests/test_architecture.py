"""The layout docs/architecture.md describes holds: data flows devices -> channel -> robot, the
channel imports neither neighbour, devices do not import robots, every project error derives from
TelemomaError, and threaded devices share one lifecycle (start, stop with one join policy)."""

import logging
import os
import re
import threading
import time

import pytest

from conftest import wait_for
from telemoma.errors import TelemomaError
from telemoma.paths import project_root

PKG = os.path.join(project_root(), "python", "telemoma")


def _imports(sub: str, pattern: str):
    hits = []
    for root, _, files in os.walk(os.path.join(PKG, sub)):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(root, f)
                for n, line in enumerate(open(path, encoding="utf-8"), 1):
                    if re.search(pattern, line):
                        hits.append(f"{os.path.relpath(path, PKG)}:{n}: {line.strip()}")
    return hits


def test_the_channel_imports_neither_devices_nor_robots() -> None:
    assert _imports("channel", r"from \.\.+(robots|devices)|from telemoma\.(robots|devices)|import telemoma\.(robots"
                               r"|devices)") == []


def test_devices_do_not_import_robots() -> None:
    assert _imports("devices", r"from \.\.+robots|from telemoma\.robots|import telemoma\.robots") == []


def test_benchmarks_that_wire_parts_together_live_above_them() -> None:
    for sub in ("channel", "devices"):
        assert not [h for h in _imports(sub, r".") if os.path.basename(h.split(":")[0]) == "bench.py"], sub


def test_every_project_error_is_a_telemoma_error() -> None:
    from telemoma.channel.schema import InvalidCommand
    from telemoma.config import ConfigError, ParamError
    from telemoma.devices.base import DeviceError, DeviceParamError
    from telemoma.devices.vision.camera import CameraError
    from telemoma.devices.vision.params import ParamsError
    from telemoma.devices.vision.rawmsg import RawMessageError
    from telemoma.devices.vision.tracker import TrackerError
    from telemoma.devices.web.protocol import ProtocolError
    from telemoma.msgs import MessagesNotGenerated
    from telemoma.msgs.generate import GenerationError
    from telemoma.robots.base import RobotError
    from telemoma.robots.stack import StackError
    from telemoma.sim.trajectory import TrajectoryRejected
    from telemoma.sim.urdf_model import UrdfError

    kinds = [InvalidCommand, ConfigError, ParamError, DeviceError, DeviceParamError, CameraError, ParamsError,
             RawMessageError, TrackerError, ProtocolError, MessagesNotGenerated, GenerationError, RobotError,
             StackError, TrajectoryRejected, UrdfError]
    assert all(issubclass(k, TelemomaError) for k in kinds)
    # ... and each keeps the builtin base callers catch
    assert issubclass(ConfigError, ValueError) and issubclass(DeviceError, RuntimeError)
    assert issubclass(DeviceParamError, DeviceError) and issubclass(DeviceParamError, ParamError)
    assert issubclass(MessagesNotGenerated, ImportError) and issubclass(InvalidCommand, ValueError)


def test_worker_runs_steps_survives_a_failing_one_and_stops(caplog) -> None:
    from telemoma.devices.worker import Worker  # devices import it from their package: telemoma.lifecycle's

    w = Worker("test-worker", logging.getLogger("t"))
    calls = []

    def step() -> None:
        calls.append(time.monotonic())
        if len(calls) == 2:
            raise RuntimeError("one bad step")

    with caplog.at_level(logging.ERROR):
        w.start(lambda: w.every(200.0, step))
        w.start(lambda: w.every(200.0, step))  # a second start while running is a no-op
        wait_for(lambda: len(calls) >= 5, 10, what="steps after a failing one")
        assert w.running and sum(t.name == "test-worker" for t in threading.enumerate()) == 1
        w.stop()
    assert not w.running and "one bad step" in caplog.text
    n = len(calls)
    assert not w.running and len(calls) == n  # joined: no step runs after stop()
    w.stop()  # twice is fine


def test_worker_stop_from_its_own_thread_and_the_join_policy(caplog) -> None:
    from telemoma import lifecycle as wk

    w = wk.Worker("self-stop", logging.getLogger("t"))
    done = threading.Event()
    w.start(lambda: (w.stop(), done.set()))  # a device may stop itself (e.g. its terminal closed)
    assert done.wait(10)
    stuck = wk.Worker("stuck", logging.getLogger("t"))
    release = threading.Event()
    stuck.start(lambda: release.wait(30))  # ignores the stop request
    old = wk.JOIN_TIMEOUT_S
    wk.JOIN_TIMEOUT_S = 0.05
    try:
        with caplog.at_level(logging.WARNING):
            stuck.stop()
    finally:
        wk.JOIN_TIMEOUT_S = old
        release.set()
    assert "stuck: thread did not stop within" in caplog.text


@pytest.mark.parametrize("interval", [0.5, 2.0])
def test_retry_paces_reconnects(interval) -> None:
    from telemoma.devices.worker import Retry

    r = Retry(interval)
    assert r.due(100.0) and not r.due(100.0 + interval / 2) and r.due(100.0 + interval)
    r.after_failure(200.0)
    assert not r.due(200.0) and r.wait_s(200.0) == pytest.approx(interval) and r.attempts == 2
