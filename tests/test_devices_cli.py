"""`telemoma devices`: every registered device type listed with a status, --json, --types, errors."""

import json
import os
import subprocess
import sys

from telemoma.devices.cli import STATUSES, probe_type
from telemoma.devices.registry import DEVICE_TYPES, DeviceType

TELEMOMA = os.path.join(os.path.dirname(sys.executable), "telemoma")


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([TELEMOMA, "-q", "devices", *args], capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)


def test_json_lists_every_device_type_with_a_status() -> None:
    r = run("--json")
    assert r.returncode == 0, r.stderr
    rows = {row["kind"]: row for row in json.loads(r.stdout)}
    assert set(rows) == set(DEVICE_TYPES)
    for row in rows.values():
        assert row["status"] in STATUSES and row["message"]
    assert rows["scripted"]["status"] == "present"
    # no hardware on this machine: each says why, in words a user can act on
    assert rows["keyboard"]["status"] == "absent" and "not a terminal" in rows["keyboard"]["message"]
    assert rows["can"]["status"] in ("absent", "present")
    assert "SocketCAN" in rows["can"]["message"]
    if rows["spacemouse"]["status"] == "absent":
        assert "SpaceMouse" in rows["spacemouse"]["message"]


def test_table_and_selection() -> None:
    r = run("keyboard", "scripted")
    assert r.returncode == 1  # asked for the keyboard, which is absent here (no terminal)
    lines = r.stdout.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == ["keyboard", "scripted"]
    assert "present" in lines[1]
    assert "error: not present: keyboard" in r.stderr
    assert run("scripted").returncode == 0


def test_absent_vr_exits_1_without_openvr_noise() -> None:
    r = run("vr")
    if "present" == r.stdout.split()[1]:
        return  # a machine with SteamVR running
    assert r.returncode == 1 and "error: not present: vr" in r.stderr
    assert "VR Path Registry" not in r.stderr + r.stdout  # OpenVR's own stderr line is swallowed
    assert run().returncode == 0  # listing everything is not a question about one device


def test_types_lists_what_each_device_drives() -> None:
    r = run("--types", "--json")
    rows = {row["kind"]: row for row in json.loads(r.stdout)}
    assert rows["can"]["drives"] == [] and "base" in rows["spacemouse"]["drives"]
    assert "drives: safety only" in run("--types", "can").stdout


def test_unknown_type_and_bad_timeout_are_errors() -> None:
    r = run("hovercraft")
    assert r.returncode == 2 and "unknown device type(s) hovercraft" in r.stderr
    assert run("--timeout", "0").returncode == 2


def test_missing_module_and_failing_probe_never_crash() -> None:
    missing = probe_type(DeviceType("ghost", "no_such_module", "Ghost", frozenset(), "a ghost"))
    assert missing.status == "not installed" and "not installed" in missing.message
    no_cls = probe_type(DeviceType("ghost", "base", "NoSuchClass", frozenset(), "a ghost"))
    assert no_cls.status == "not installed" and "has no NoSuchClass" in no_cls.message
    broken = probe_type(DeviceType("ghost", "registry", "DeviceType", frozenset(), "no probe()"))
    assert broken.status == "error" and "probe failed: AttributeError" in broken.message


def test_bundled_configs_construct_their_keyboard_spacemouse_and_can_devices() -> None:
    """The params in configs/*.yaml are valid for these device types (checked by the devices)."""
    from telemoma.channel.assignment import load_assignment
    from telemoma.devices.registry import device_class
    from telemoma.paths import configs_dir

    built = []
    for f in sorted(os.listdir(configs_dir())):
        if not f.endswith(".yaml"):
            continue
        a = load_assignment(f[:-5])
        for name, spec in a.devices.items():
            if spec.kind in ("keyboard", "spacemouse", "can"):
                device_class(spec.kind)(name, spec.parts, spec.params, lambda s: None)
                built.append((f, spec.kind, spec.params.get("index")))
    assert ("two_spacemice_keyboard_base.yaml", "spacemouse", 0) in built
    assert ("two_spacemice_keyboard_base.yaml", "spacemouse", 1) in built
    assert ("vr_with_can_estop.yaml", "can", None) in built
