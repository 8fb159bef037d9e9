"""The asyncio-loop-in-a-thread lifecycle the web servers share (telemoma.lifecycle.LoopThread): start waits
until the server is listening or says why not, callbacks and coroutines run on the loop from any thread,
stop is thread-safe, idempotent and joins with one policy; and the simulator's cameras and the demo's
progress line run on the one thread lifecycle (Worker)."""

import asyncio
import logging
import threading
import time

import pytest

from conftest import wait_for
from telemoma import lifecycle
from telemoma.lifecycle import LoopThread, Worker

log = logging.getLogger("test.lifecycle")


def _server(lt: LoopThread, seen: list):
    async def serve() -> None:
        seen.append(("serving", threading.current_thread().name))
        lt.ready()
        await lt.stopped()
        seen.append(("closing", threading.current_thread().name))
    return serve


def test_start_call_submit_stop() -> None:
    lt = LoopThread("test-loop", log, "the test server")
    seen: list = []
    assert lt.start(_server(lt, seen)) == ""
    assert lt.running and seen == [("serving", "test-loop")]
    assert lt.start(_server(lt, seen)) == "" and len(seen) == 1  # a second start while running: nothing
    called = threading.Event()
    lt.call(lambda: (seen.append(("call", threading.current_thread().name)), called.set()))
    assert called.wait(10)

    async def work(x: int) -> int:
        return x * 2

    fut = lt.submit(work(21))
    assert fut is not None and fut.result(10) == 42
    lt.stop()
    assert not lt.running and ("closing", "test-loop") in seen and ("call", "test-loop") in seen
    lt.stop()  # twice is fine
    lt.call(lambda: seen.append("after stop"))  # the loop is closed: nothing runs, nothing raises

    async def late() -> None:
        seen.append("late coroutine")

    assert lt.submit(late()) is None
    assert "after stop" not in seen and "late coroutine" not in seen
    # ... and it starts again after a stop (a device restarted)
    assert lt.start(_server(lt, seen)) == "" and lt.running
    lt.stop()
    assert seen.count(("serving", "test-loop")) == 2


def test_start_reports_why_the_server_could_not_start() -> None:
    lt = LoopThread("t-err", log, "the test server")

    async def cannot() -> None:
        lt.ready("cannot listen on 127.0.0.1:1: permission denied")

    assert lt.start(cannot) == "cannot listen on 127.0.0.1:1: permission denied"
    wait_for(lambda: not lt.running, 10, what="the loop thread to end")

    async def returns() -> None:
        return None

    lt2 = LoopThread("t-ret", log, "the test server")
    assert lt2.start(returns) == "the test server ended before it was serving"

    async def raises() -> None:
        raise OSError("no such device")

    lt3 = LoopThread("t-raise", log, "the test server")
    assert lt3.start(raises) == "the test server failed: no such device"


def test_start_gives_up_after_its_timeout() -> None:
    lt = LoopThread("t-slow", log, "the slow server")

    async def slow() -> None:
        await lt.stopped()  # never says ready

    t0 = time.monotonic()
    assert lt.start(slow, timeout_s=0.2) == "the slow server did not start within 0.2 s"
    assert time.monotonic() - t0 >= 0.2
    lt.stop()  # the stop event still reaches it
    assert not lt.running


def test_stop_from_the_loop_thread_and_the_join_policy(caplog, monkeypatch) -> None:
    lt = LoopThread("t-self", log, "the test server")
    seen: list = []
    assert lt.start(_server(lt, seen)) == ""
    lt.call(lt.stop)  # a handler may stop its own server: no join of itself, no deadlock
    wait_for(lambda: ("closing", "t-self") in seen, 10, what="the server to close")
    stuck = LoopThread("t-stuck", log, "the stuck server")
    release = threading.Event()

    async def ignores_stop() -> None:
        stuck.ready()
        await stuck.stopped()
        release.wait(30)  # blocks the loop: its thread cannot end

    assert stuck.start(ignores_stop) == ""
    monkeypatch.setattr(lifecycle, "LOOP_JOIN_TIMEOUT_S", 0.05)
    try:
        with caplog.at_level(logging.WARNING):
            stuck.stop()
    finally:
        release.set()
    assert "the stuck server: event loop did not stop within 0.1 s" in caplog.text


def test_the_event_is_made_on_the_running_loop() -> None:
    """Python 3.8's asyncio.Event binds to the loop current at construction: LoopThread makes it inside."""
    lt = LoopThread("t-ev", log)
    loops: list = []

    async def serve() -> None:
        loops.append(asyncio.get_event_loop())
        lt.ready()
        await lt.stopped()

    assert lt.start(serve) == ""
    assert loops == [lt.loop]
    lt.stop()


def test_sim_cameras_and_demo_progress_use_the_worker_lifecycle() -> None:
    from telemoma.demo import Progress
    from telemoma.sim.rgbd import RgbdCameras

    cams = RgbdCameras([], lambda: 0.0)
    prog = Progress(None, None, None)
    assert isinstance(cams._worker, Worker) and isinstance(prog._worker, Worker)
    prog.start()
    assert prog._worker.running and prog._worker.thread.name == "demo-progress"
    prog.stop()
    assert not prog._worker.running


@pytest.mark.parametrize("module", ["telemoma.remote.server", "telemoma.remote.console", "telemoma.devices.web.server"])
def test_the_servers_have_no_loop_lifecycle_of_their_own(module) -> None:
    import importlib
    import inspect

    src = inspect.getsource(importlib.import_module(module))
    assert "LoopThread(" in src
    for copied in ("new_event_loop", "call_soon_threadsafe", "run_coroutine_threadsafe", "threading.Thread("):
        assert copied not in src, f"{module} still writes its own {copied}"
