"""Every bundled config's VR / phone / Quest device params are accepted by the device itself (the
assignment check does not look inside params), and the bundled demo recording parses cleanly."""

import glob
import os
from typing import Any, List

import numpy as np
import pytest

from telemoma.channel.assignment import load_assignment
from telemoma.devices.registry import device_class
from telemoma.devices.replay import read_bag
from telemoma.devices.vr import OpenVRDevice
from telemoma.devices.vr_mapping import VR_RAW_TOPICS
from telemoma.paths import configs_dir, data_dir

OURS = ("vr", "phone", "quest_web")


def _configs() -> List[str]:
    out = []
    for path in sorted(glob.glob(os.path.join(configs_dir(), "*.yaml"))):
        a = load_assignment(path)
        if any(s.kind in OURS for s in a.devices.values()):
            out.append(path)
    return out


@pytest.mark.parametrize("path", _configs(), ids=os.path.basename)
def test_config_params_are_valid(path):
    a = load_assignment(path)
    for spec in a.devices.values():
        if spec.kind in OURS:
            dev = device_class(spec.kind)(spec.name, list(spec.parts), spec.params, lambda s: None)
            assert dev.parts == frozenset(spec.parts)


def test_bundled_demo_recording_parses():
    bag = os.path.join(data_dir(), "demo_session.bag")
    if not os.path.isfile(bag):
        pytest.skip("the demo recording is not bundled in this checkout")
    out: List[Any] = []
    dev = OpenVRDevice("vr", ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"], {},
                       out.append)
    prefix = "/telemoma/raw/vr/"
    msgs = read_bag(bag, {prefix + t: ty for t, ty in VR_RAW_TOPICS.items()})
    for topic, msg, t in msgs:
        dev.handle_raw(topic[len(prefix):], msg, t)
    parts = {s.part for s in out}
    assert {"left_arm", "right_arm", "base"} <= parts
    engaged = [s for s in out if s.part.endswith("_arm") and s.engaged]
    assert engaged and np.any([np.linalg.norm(s.delta) > 0 for s in engaged])
