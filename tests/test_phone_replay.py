"""The phone's raw-stream parser from a recorded bag (tests/data/make_vr_bags.py: vr_phone_session.bag),
replayed through the device's `source: bag` path like any recorded session."""

import logging
import os
from typing import Any, List

import numpy as np
import pytest

from telemoma.channel.schema import ArmCommand, GripperCommand
from telemoma.devices.phone import PhoneDevice
from telemoma.devices.replay import start_device

BAG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "vr_phone_session.bag")


def test_recorded_phone_session(caplog):
    out: List[Any] = []
    dev = PhoneDevice("phone_left", ["left_arm", "left_gripper"], {"source": "bag", "bag": BAG, "rate": 5.0},
                      out.append)
    with caplog.at_level(logging.WARNING, logger="telemoma.device.phone_left"):
        rep = start_device(dev)
        assert rep is not None and rep.finished.wait(5)
    arm = [s for s in out if isinstance(s, ArmCommand)]
    assert {s.side for s in arm} == {"left"}
    moved = np.sum([s.delta for s in arm if s.engaged], axis=0)
    # engaged forward 5 cm, up 2 cm, and after the lost frames up 1 cm more; nothing else is followed
    assert moved[:3] == pytest.approx([0.05, 0.0, 0.03], abs=1.5e-3)
    assert max(float(np.linalg.norm(s.delta[:3])) for s in arm) < 0.01  # no jump anywhere
    engaged = [s.engaged for s in arm]
    assert sum(1 for a, b in zip(engaged, engaged[1:]) if b and not a) == 3  # engage, re-engage, after loss
    assert len([r for r in caplog.records if "lost tracking" in r.getMessage()]) == 1
    grip = [s.opening for s in out if isinstance(s, GripperCommand)]
    assert grip[0] == 1.0 and grip[-1] == 0.0 and sorted(set(grip)) == [0.0, 1.0]
