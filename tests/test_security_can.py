"""CAN safety device faults: a bus that floods error frames does not flood the log, and a reconnect
period that would never retry (NaN) or spin (0) is refused at load (by the device's declared
parameter schema: reconnect_s in [0.05, 60])."""

import logging

import can
import pytest

from conftest import wait_for
from telemoma.devices.base import DeviceError
from telemoma.devices.can_safety import CanSafetyDevice
from test_can_safety import FRAMES, Sender


def test_bus_error_frames_are_counted_and_logged_rate_limited(request, caplog):
    channel = f"telemoma-test-{request.node.name}"
    dev = CanSafetyDevice("safety", [], {"interface": "virtual", "channel": channel, "frames": FRAMES,
                                          "on_unknown_id": "log"}, lambda s: None)
    tx = Sender(channel)
    with caplog.at_level(logging.WARNING, logger="telemoma.device"):
        dev.start()
        try:
            tx.healthy(2)
            for _ in range(2000):
                tx.bus.send(can.Message(arbitration_id=0x20000004, is_error_frame=True, is_extended_id=True,
                                        data=[0] * 8))
            wait_for(lambda: dev.counts["bus_errors"] == 2000, 10, what="2000 error frames")
        finally:
            dev.stop()
            tx.close()
    lines = [r for r in caplog.records if "bus error frame" in r.getMessage()]
    assert 1 <= len(lines) <= 3, len(lines)  # was one line per frame (575 lines for 2,000)


@pytest.mark.parametrize("bad", [float("nan"), 0, -1, float("inf"), "1", True])
def test_reconnect_period_must_be_finite_and_positive(request, bad):
    with pytest.raises(DeviceError, match=r"reconnect_s.*in \[0\.05, 60\], got"):
        CanSafetyDevice("safety", [], {"interface": "virtual", "channel": request.node.name, "frames": FRAMES,
                                       "reconnect_s": bad}, lambda s: None)
    dev = CanSafetyDevice("safety", [], {"interface": "virtual", "channel": request.node.name, "frames": FRAMES,
                                         "reconnect_s": 0.5}, lambda s: None)
    assert dev.reconnect_s == 0.5
