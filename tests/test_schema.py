"""Validation at the channel boundary: every bad value is rejected with a message naming the field."""

import math

import numpy as np
import pytest

from telemoma.channel.schema import (
    ArmCommand,
    ArmState,
    BaseCommand,
    GripperCommand,
    HeadCommand,
    InvalidCommand,
    TorsoCommand,
)


@pytest.mark.parametrize(
    "kwargs, field, value",
    [
        (dict(delta=[0.0, math.nan, 0, 0, 0, 0]), "right_arm.delta", "nan"),
        (dict(delta=[0.0, 0.0, math.inf, 0, 0, 0]), "right_arm.delta", "inf"),
        (dict(delta=[0.0, 0.0, 0.0]), "right_arm.delta", "shape (3,)"),
        (dict(delta=[[0.0] * 6]), "right_arm.delta", "shape (1, 6)"),
        (dict(delta=["a"] * 6), "right_arm.delta", "not a numeric vector"),
        (dict(delta=[0.9, 0, 0, 0, 0, 0]), "right_arm.delta", "0.9"),
        (dict(delta=[0, 0, 0, 4.0, 0, 0]), "right_arm.delta", "4.0"),
        (dict(pose=[0, 0, 0, 0, 0, 0, 2.0]), "right_arm.pose.orientation", "not unit length"),
        (dict(pose=[0, 0, 0, 0, 0, 0]), "right_arm.pose", "expected 7 values"),
        (dict(delta=[0] * 6, pose=[0, 0, 0, 0, 0, 0, 1]), "right_arm", "exactly one of"),
        (dict(), "right_arm", "exactly one of"),
        (dict(delta=[0] * 6, engaged="yes"), "right_arm.engaged", "'yes'"),
        (dict(delta=[0] * 6, stamp=math.nan), "right_arm.stamp", "nan"),
    ],
)
def test_arm_command_rejects(kwargs, field, value):
    with pytest.raises(InvalidCommand) as err:
        ArmCommand(side="right", source="vr", **kwargs)
    assert field in str(err.value)
    assert value in str(err.value)


def test_arm_command_unknown_side_and_missing_source():
    with pytest.raises(InvalidCommand, match="unknown side 'middle'"):
        ArmCommand(side="middle", source="vr", delta=[0] * 6)
    with pytest.raises(InvalidCommand, match="left_arm.source: a device name is required"):
        ArmCommand(side="left", source="", delta=[0] * 6)


def test_valid_arm_command_is_frozen_and_normalised():
    c = ArmCommand(side="left", source="vr", pose=[0.1, 0.2, 0.3, 0, 0, 0, 1.0005])
    assert c.part == "left_arm"
    assert np.isclose(np.linalg.norm(c.pose[3:]), 1.0)
    with pytest.raises(ValueError):
        c.pose[0] = 5.0  # read-only: a consumer cannot corrupt a validated command


@pytest.mark.parametrize("opening, msg", [(1.2, "outside [0.0, 1.0]"), (-0.1, "outside"),
                                           (math.nan, "non-finite"), ("open", "expected a number"),
                                           (True, "expected a number")])
def test_gripper_rejects(opening, msg):
    with pytest.raises(InvalidCommand, match="left_gripper.opening") as err:
        GripperCommand(side="left", opening=opening, source="vr")
    assert msg in str(err.value)


def test_base_torso_head_reject():
    with pytest.raises(InvalidCommand, match=r"base.twist: non-finite value in \[0.1, nan, 0.0\]"):
        BaseCommand(twist=[0.1, math.nan, 0.0], source="cam")
    with pytest.raises(InvalidCommand, match="base.twist: expected 3 values"):
        BaseCommand(twist=[0.1, 0.0], source="cam")
    with pytest.raises(InvalidCommand, match=r"base.twist: \[50.0, 0.0, 0.0\] exceeds"):
        BaseCommand(twist=[50.0, 0.0, 0.0], source="cam")
    with pytest.raises(InvalidCommand, match="torso: exactly one of delta, height"):
        TorsoCommand(source="cam")
    with pytest.raises(InvalidCommand, match="torso.delta: 3.0 is outside"):
        TorsoCommand(source="cam", delta=3.0)
    with pytest.raises(InvalidCommand, match="head.pan: non-finite"):
        HeadCommand(pan=math.inf, tilt=0.0, source="keys")


def test_observation_state_validation():
    s = ArmState([0.1, 0.0, 0.2], [0, 0, 0, 1], 0.5)
    assert s.gripper == 0.5
    with pytest.raises(InvalidCommand, match="arm_state.position: non-finite"):
        ArmState([0.1, math.nan, 0.2], [0, 0, 0, 1], 0.5)
    with pytest.raises(InvalidCommand, match="arm_state.orientation"):
        ArmState([0.1, 0.0, 0.2], [0, 0, 0, 0], 0.5)


_BAD3 = [np.array([0.0, np.nan, 0.0]), np.array([0.0, 0.0, -np.inf]), np.zeros(2), np.zeros((3, 1)),
         np.array(["0", "0", "x"], dtype=object), [0.0, math.nan, 0.0]]


@pytest.mark.parametrize("bad", _BAD3, ids=["nan", "inf", "short", "2-d", "text", "list-nan"])
def test_the_per_tick_checks_still_refuse_bad_arrays(bad):
    """The checks run on Python floats now (cheaper per tick): NaN, inf, wrong shapes, huge values and
    non-numbers, as numpy arrays or lists, are still refused for arms, the base and observations."""
    delta = np.concatenate([np.asarray(bad, dtype=object).ravel(), [0.0, 0.0, 0.0]]) if np.ndim(bad) == 1 else bad
    with pytest.raises(InvalidCommand):
        ArmCommand(side="left", source="vr", delta=delta)
    with pytest.raises(InvalidCommand):
        BaseCommand(twist=bad, source="cam")
    with pytest.raises(InvalidCommand):
        ArmState(bad, [0, 0, 0, 1], 0.5)


def test_huge_values_overflowing_the_norm_are_refused():
    with pytest.raises(InvalidCommand, match="translation"):
        ArmCommand(side="left", source="vr", delta=np.array([1e308, 1e308, 0, 0, 0, 0]))
    with pytest.raises(InvalidCommand, match="rotation"):
        ArmCommand(side="left", source="vr", delta=[0, 0, 0, 1e200, 1e200, 0])
    with pytest.raises(InvalidCommand, match="exceeds the sanity bound"):
        BaseCommand(twist=np.array([1e308, 0, 0]), source="cam")


def test_a_command_keeps_its_own_copy_of_the_callers_array():
    d = np.array([0.001, 0.0, 0.0, 0.0, 0.0, 0.01])
    c = ArmCommand(side="left", source="vr", delta=d)
    d[0] = 0.4  # the device reuses its buffer
    assert c.delta[0] == 0.001 and not c.delta.flags.writeable
    t = np.array([0.1, 0.0, 0.2])
    b = BaseCommand(twist=t, source="keys")
    t[0] = 9.0
    assert b.twist[0] == 0.1
    s = ArmState([1, 2, 3], np.array([0, 0, 0, 2.0]) / 2.0005, 0.5)
    assert s.position.dtype == np.float64 and np.isclose(np.linalg.norm(s.orientation), 1.0)
    with pytest.raises(InvalidCommand, match="not unit length"):
        ArmState([1, 2, 3], [0, 0, 0, 2.0], 0.5)
