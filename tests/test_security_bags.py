"""A bag is data, never code: tests/data/crafted_definition.bag (made by make_crafted_bag.py) carries
a definition that runs a Python statement when Debian's rosbag reads it. Replaying it through the
project's readers must run nothing, decode with the installed classes only, and refuse connections
whose type or md5 is not the installed one, naming topic, type and md5."""

import os
import subprocess
import time

import pytest

from conftest import wait_for
from telemoma.bags import BagError, read_typed
from telemoma.devices.base import DeviceError
from telemoma.devices.keyboard import KeyboardDevice
from telemoma.devices.replay import BagReplayer, read_bag, start_device
from telemoma.devices.spacemouse import SpaceMouseDevice

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
CRAFTED = os.path.join(DATA, "crafted_definition.bag")
KEYS = "/telemoma/raw/keyboard/keys"
VENV_PY = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), ".venv", "bin", "python")


@pytest.fixture
def canary(tmp_path, monkeypatch):
    path = tmp_path / "canary"
    monkeypatch.setenv("TELEMOMA_CANARY", str(path))
    return path


def test_the_crafted_bag_really_runs_code_in_debian_rosbag(tmp_path):
    """The control: the file is hostile (so the tests below can fail)."""
    canary = tmp_path / "canary"
    code = ("import rosbag\n"
            f"with rosbag.Bag({CRAFTED!r}) as b:\n"
            f"    list(b.read_messages(topics=[{KEYS!r}]))\n")
    subprocess.run([VENV_PY, "-c", code], env=dict(os.environ, TELEMOMA_CANARY=str(canary)),
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)
    assert canary.read_text() == "ran"


def test_replaying_the_crafted_bag_runs_nothing_and_decodes_with_the_installed_class(canary):
    got = []
    dev = KeyboardDevice("keys", ["base"], {"source": "bag", "bag": CRAFTED}, got.append)
    rep = start_device(dev)
    assert isinstance(rep, BagReplayer)
    try:
        wait_for(rep.finished.is_set, 10, what="the replay to end")
    finally:
        rep.stop()
    assert rep.delivered == 3
    assert [type(m).__module__ for _, m, _ in rep.messages] == ["std_msgs.msg._String"] * 3
    assert [m.data for _, m, _ in rep.messages] == ["w"] * 3
    assert not canary.exists()


def test_a_connection_with_another_md5_is_refused_naming_topic_type_and_md5(canary):
    dev = SpaceMouseDevice("mouse", ["base"], {"source": "bag", "bag": CRAFTED,
                                              "topic_prefix": "/telemoma/raw/spacemouse"}, lambda s: None)
    with pytest.raises(DeviceError) as e:
        start_device(dev)
    msg = str(e.value)
    assert "/telemoma/raw/spacemouse/status" in msg and "std_msgs/String" in msg
    assert "md5 992ce8a1687cec8c8bd883ec73ca41d1" in msg  # what is installed
    assert "refused" in msg
    assert not canary.exists()


def test_a_connection_of_an_unexpected_type_is_refused(canary):
    with pytest.raises(BagError, match=r"/telemoma/raw/vr/left/joy is recorded as evil_msgs/Payload .*"
                                       r"expected sensor_msgs/Joy"):
        read_typed(CRAFTED, {"/telemoma/raw/vr/left/joy": "sensor_msgs/Joy"})
    assert not canary.exists()


def test_only_expected_topics_are_looked_at_and_type_names_are_checked(canary):
    # the two hostile connections are not among the topics asked for: they are not even decoded
    assert len(read_bag(CRAFTED, {KEYS: "std_msgs/String"})) == 3
    for bad in ("os/system", "std_msgs/String; rm", "../x/y"):
        with pytest.raises(BagError):
            read_typed(CRAFTED, {KEYS: bad})
    assert not canary.exists()


def test_the_demo_refuses_the_crafted_bag_and_runs_nothing(tmp_path):
    """`telemoma demo --bag FILE`, the path of the original attack: the VR device's stream has an
    evil type, so the demo stops with the reason; the payload never runs."""
    canary = tmp_path / "canary"
    t0 = time.monotonic()
    p = subprocess.run([os.path.join(os.path.dirname(VENV_PY), "telemoma"), "demo", "--bag", CRAFTED],
                       env=dict(os.environ, TELEMOMA_CANARY=str(canary)), capture_output=True, text=True,
                       timeout=120)
    out = p.stdout + p.stderr
    assert p.returncode != 0, out
    assert "evil_msgs/Payload" in out and "refused" in out, out
    assert not canary.exists()
    assert time.monotonic() - t0 < 120


def test_no_reader_of_the_project_imports_debian_rosbag():
    code = ("import sys\n"
            "from telemoma.devices.replay import read_bag\n"
            f"read_bag({CRAFTED!r}, {{{KEYS!r}: 'std_msgs/String'}})\n"
            "from telemoma.devices.vision.rosimage import BagCameraSource\n"
            "assert 'rosbag' not in sys.modules and 'genpy.dynamic' not in sys.modules, sorted(sys.modules)\n")
    subprocess.run([VENV_PY, "-c", code], check=True, timeout=60)


def test_a_truncated_or_garbage_file_is_a_clear_error(tmp_path):
    for name, data in (("empty.bag", b""), ("garbage.bag", b"#ROSBAG V2.0\n" + os.urandom(500)),
                       ("cut.bag", open(CRAFTED, "rb").read()[:3000])):
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(BagError, match=name):
            read_typed(str(p), {KEYS: "std_msgs/String"})
    with pytest.raises(BagError, match="no such file"):
        read_typed(str(tmp_path / "missing.bag"), {KEYS: "std_msgs/String"})
