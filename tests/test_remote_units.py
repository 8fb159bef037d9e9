"""The remote channel's parts on their own: message validation, clock sync, token and certificate
checks, control arbitration, video settings (no processes)."""

import json
import os
import stat

import numpy as np
import pytest

from telemoma.channel.schema import Action, ArmAction, ArmCommand, BaseCommand, TorsoCommand
from telemoma.remote import auth
from telemoma.remote.clock import ClockSync
from telemoma.remote.control import ControlArbiter, Operator
from telemoma.remote.protocol import (
    ProtocolError,
    decode_frame,
    encode_action,
    encode_frame,
    loads,
    merge_unsent,
    parse_action,
)
from telemoma.remote.video import Adapter, VideoRequest


def _action(**kw):
    a = Action(stamp=10.0, arms={"left": ArmAction(mode="delta", delta=np.array([0.01, 0, 0, 0, 0, 0.02]),
                                                   engaged=True), "right": ArmAction()},
               grippers={"left": 0.5, "right": None}, base=np.array([0.1, 0.0, 0.2]), torso_delta=0.001,
               sources={"base": "k", "left_arm": "vr"})
    for k, v in kw.items():
        setattr(a, k, v)
    return a


def test_an_action_round_trips_into_channel_samples_stamped_on_arrival():
    msg = json.loads(json.dumps(encode_action(_action(), 7)))
    seq, t, samples, estop = parse_action(msg, "remote:x", 123.0, ["left", "right"])
    assert (seq, t, estop) == (7, 10.0, False)
    by = {(type(s).__name__, getattr(s, "side", "")): s for s in samples}
    left = by[("ArmCommand", "left")]
    assert left.engaged and np.allclose(left.delta, [0.01, 0, 0, 0, 0, 0.02]) and left.stamp == 123.0
    assert not by[("ArmCommand", "right")].engaged
    assert by[("GripperCommand", "left")].opening == 0.5
    assert np.allclose(by[("BaseCommand", "")].twist, [0.1, 0.0, 0.2])
    assert by[("TorsoCommand", "")].delta == pytest.approx(0.001)
    assert all(s.source == "remote:x" for s in samples)


@pytest.mark.parametrize("patch, why", [
    ({"base": [1e9, 0, 0]}, "sanity bound"),
    ({"base": [0.1, 0]}, "expected a list of 3"),
    ({"arms": {"middle": {"mode": "hold", "e": False}}}, "arms are"),
    ({"arms": {"left": {"mode": "delta", "e": True, "d": [0.9, 0, 0, 0, 0, 0]}}}, "exceeds 0.5 m"),
    ({"arms": {"left": {"mode": "fly", "e": True}}}, "mode"),
    ({"grip": {"left": 1.5}}, "outside [0.0, 1.0]"),
    ({"seq": -1}, "seq"),
    ({"t": "now"}, "action.t"),
    ({"pickle": "x"}, "unknown key"),
    ({"estop": 1}, "true or false"),
])
def test_bad_actions_are_refused_with_a_reason(patch, why):
    msg = dict(encode_action(_action(), 1), **patch)
    with pytest.raises(ProtocolError, match=why.replace("[", r"\[").replace("]", r"\]")):
        parse_action(json.loads(json.dumps(msg)), "r", 1.0, ["left", "right"])


def test_only_json_objects_of_bounded_size_are_decoded():
    with pytest.raises(ProtocolError, match="not JSON"):
        loads('{"type": "action", "base": [NaN, 0, 0]}')
    with pytest.raises(ProtocolError, match="binary"):
        loads(b"\x80\x04pickle")
    with pytest.raises(ProtocolError, match="exceeds"):
        loads(json.dumps({"type": "x", "pad": "y" * 20000}))
    with pytest.raises(ProtocolError, match="JSON object"):
        loads("[1, 2]")


def test_an_unsent_action_is_merged_into_the_next_one():
    a = encode_action(_action(), 0)
    b = encode_action(_action(base=np.array([0.3, 0, 0])), 0)
    m = merge_unsent(a, b)
    assert m["base"] == [0.3, 0.0, 0.0]  # absolute: the newest
    assert m["arms"]["left"]["d"][0] == pytest.approx(0.02)  # relative: summed, not lost
    assert m["torso"]["d"] == pytest.approx(0.002)


def test_camera_frames_carry_their_header():
    h, jpeg = decode_frame(encode_frame({"camera": "head", "t": 1.5}, b"\xff\xd8data"))
    assert h == {"camera": "head", "t": 1.5} and jpeg == b"\xff\xd8data"
    with pytest.raises(ProtocolError):
        decode_frame(b"XXXX\x00\x00\x00\x01{")


def test_clock_offset_comes_from_the_fastest_exchange():
    c = ClockSync()
    # peer clock = local + 5 s; symmetric 2 ms trip, then a 200 ms one delayed on the way back
    c.add(100.0, 105.001, 100.002)
    c.add(101.0, 106.001, 101.2)
    assert c.offset == pytest.approx(5.0, abs=1e-6)
    assert c.rtt == pytest.approx(0.2)
    assert c.add(5.0, 0.0, 4.0) is None  # a negative round trip is not a sample


def test_token_file_is_created_private_once(tmp_path):
    p = str(tmp_path / "sub" / "token")
    token, created = auth.ensure_token(p)
    assert created and len(token) >= 40
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o600
    assert auth.ensure_token(p) == (token, False)
    os.chmod(p, 0o644)
    with pytest.raises(auth.AuthError, match="chmod 600"):
        auth.read_token(p)


def test_hmac_answers_only_match_the_token_nonce_and_client():
    mac = auth.response("secret-token-1234", "n1", "c1")
    assert auth.verify("secret-token-1234", "n1", "c1", mac)
    assert not auth.verify("secret-token-1234", "n2", "c1", mac)  # replayed to another challenge
    assert not auth.verify("secret-token-1234", "n1", "c2", mac)
    assert not auth.verify("other-token-12345", "n1", "c1", mac)


def test_the_robot_certificate_is_remembered_and_a_changed_one_refused(tmp_path):
    kh = str(tmp_path / "known")
    fp = auth.check_server_cert(b"cert-one", "robot:8765", known_hosts=kh)
    assert auth.check_server_cert(b"cert-one", "robot:8765", known_hosts=kh) == fp
    with pytest.raises(auth.AuthError, match="changed"):
        auth.check_server_cert(b"cert-two", "robot:8765", known_hosts=kh)
    with pytest.raises(auth.AuthError, match="pinned"):
        auth.check_server_cert(b"cert-one", "other:1", pinned="AB:CD", known_hosts=kh)


def test_control_passes_only_on_release_approval_or_expiry():
    arb = ControlArbiter(["left", "right"], reserve_s=10.0)
    a, b, c = (Operator(f"1.2.3.4:{i}", f"id{i}", n) for i, n in enumerate("abc"))
    assert arb.join(a, 0.0) == "controller"
    assert arb.join(b, 0.0) == "waiting"
    assert arb.release(b, "released") is None  # only the controller can release
    assert arb.release(a, "released") is b and arb.controller is b and a in arb.waiting
    assert arb.approve(1.0) is a and arb.controller is a  # the robot operator hands it back
    assert arb.leave(a, 2.0)  # link dropped: control reserved for a
    assert arb.join(c, 3.0) == "waiting"
    a2 = Operator("1.2.3.4:9", "id0", "a")
    assert arb.join(a2, 4.0) == "controller"  # the same operator reconnecting gets it back
    assert arb.leave(a2, 5.0)
    assert arb.expire(20.0) is not None and arb.controller.role == "controller"
    assert "take-over" in " ".join(arb.events)


def test_arms_are_held_until_released_after_a_control_change():
    arb = ControlArbiter(["left"])
    arb.join(Operator("p", "i", "n"), 0.0)
    engaged = ArmCommand("left", "r", delta=[0.01, 0, 0, 0, 0, 0], engaged=True, stamp=1.0)
    out = arb.gate([engaged, BaseCommand([0.1, 0, 0], "r", stamp=1.0)])
    assert not out[0].engaged and np.allclose(out[0].delta, 0) and isinstance(out[1], BaseCommand)
    arb.gate([ArmCommand("left", "r", delta=[0.0] * 6, engaged=False, stamp=1.1)])
    assert arb.gate([engaged])[0].engaged
    stop = arb.stop_samples("r", 2.0)
    assert isinstance(stop[0], BaseCommand) and not np.any(stop[0].twist) and not stop[1].engaged
    assert not any(isinstance(s, TorsoCommand) for s in stop)


def test_video_settings_are_validated_and_adapted_to_the_link():
    r = VideoRequest.parse({"type": "video", "camera": "head", "width": 640, "height": 480, "quality": 80, "fps": 15})
    assert (r.width, r.height, r.quality, r.fps, r.adaptive) == (640, 480, 80, 15.0, True)
    for bad in ({"camera": "head", "quality": 200}, {"camera": "head", "fps": -1}, {"camera": "h", "evil": 1}):
        with pytest.raises(ProtocolError):
            VideoRequest.parse(bad)
    a = Adapter(r)
    for _ in range(6):  # 80 -> 25 in steps of 10
        a.on_drop()
    assert a.quality == Adapter.MIN_QUALITY and a.size() == (640, 480)
    a.on_drop()
    assert a.size()[0] < 640  # quality first, then resolution
    for _ in range(1000):  # about a minute without a drop at 15 fps
        a.on_sent()
    assert a.size() == (640, 480) and a.quality == 80


def test_vision_overlays_become_console_frames_encoded_once_per_new_image():
    import types

    from telemoma.remote.console_sources import ConsoleSource

    dev = types.SimpleNamespace(overlay=np.full((48, 64, 3), 200, np.uint8))
    c = ConsoleSource(types.SimpleNamespace(profile=types.SimpleNamespace(name="tiago"), devices={"cam": dev}))
    first = c.overlay_frames()["vision:cam"]
    assert first[1][:2] == b"\xff\xd8" and (first[2]["w"], first[2]["h"]) == (64, 48)
    assert c.overlay_frames()["vision:cam"][1] is first[1]  # same image: not encoded again
    dev.overlay = np.zeros((48, 64, 3), np.uint8)
    assert c.overlay_frames()["vision:cam"][1] != first[1]


def test_the_3d_view_reads_the_urdf_visuals_and_places_links_by_the_joints():
    import math

    from telemoma.kinematics import bundled_urdf
    from telemoma.remote.scene3d import link_poses, quat_from_rpy, visuals
    from telemoma.sim.urdf_model import UrdfModel

    assert np.allclose(quat_from_rpy(0, 0, math.pi / 2), [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)])
    xml = bundled_urdf("tiago")
    vis = visuals(xml)
    kinds = {v["kind"] for items in vis.values() for v in items}
    assert kinds <= {"box", "cylinder", "sphere"} and len(vis) > 10
    model = UrdfModel.from_string(xml)
    base = (np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
    low = link_poses(model, {"torso_lift_joint": 0.0}, base)
    high = link_poses(model, {"torso_lift_joint": 0.3}, base)
    assert high["arm_left_1_link"][0][2] - low["arm_left_1_link"][0][2] == pytest.approx(0.3, abs=1e-6)


def test_take_over_requests_are_approved_or_refused_by_the_robot_operator():
    arb = ControlArbiter(["left"], reserve_s=10.0)
    a, b, c = (Operator(f"1.2.3.4:{i}", f"id{i}", n, number=i + 1) for i, n in enumerate("abc"))
    arb.join(a, 0.0)
    assert arb.join(b, 1.0) == "waiting" and arb.join(c, 2.0) == "waiting"
    assert arb.requests == [b, c] and b.request == "pending"
    assert arb.refuse(b) and b.request == "refused" and arb.controller is a and arb.requests == [c]
    assert not arb.refuse(b) and not arb.refuse(a)  # nothing pending: nothing changes
    assert not arb.take(b, 3.0) and b.request == "pending"  # control is held: asking again is a request
    assert arb.requests == [c, b]
    assert arb.approve(4.0, b) is b and arb.controller is b and c.request == "pending"  # the one named
    assert a.role == "waiting" and a.request == "" and b.request == ""
    assert arb.approve(5.0) is c  # none named: the oldest request, not the released operator
    assert arb.approve(6.0, Operator("9.9.9.9:1", "x", "stranger")) is None and arb.controller is c
    assert arb.release(c, "released") is a  # no request left: the first waiting operator
