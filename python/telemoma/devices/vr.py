"""HTC Vive and Meta Quest (through SteamVR) controllers via OpenVR (`openvr` on PyPI).

A thread polls both controllers (and the headset) at `rate_hz` and turns every reading into the VR raw
stream messages (vr_mapping.VR_RAW_TOPICS), which go through the same parser as a recording.

    params:
      rate_hz: 90             # polling rate (SteamVR's own tracking rate is 90 Hz for Vive/Quest)
      layout: auto            # auto | vive (trackpad) | quest (joystick + analog grip)
      application: background # background: needs SteamVR running; other: lets OpenVR start SteamVR
      gain: 1.0               # + every key of vr_params.VRMappingParams (gripper_mode, base_max_vel, ...)

(`telemoma devices --params vr` lists them all.)
"""

import math
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..channel.schema import now
from ..config.params import Schema, choice, number
from ..frames import quat_from_matrix
from .base import REPLAY_PARAMS, DeviceError, Probe
from .vr_mapping import VRStreamDevice
from .vr_msgs import joy_msg, load_raw_message_types, pose_msg
from .vr_params import VR_MAPPING
from .worker import Worker

# What to do about each OpenVR init error (the rest get a generic hint with the error's name).
_INIT_HINTS: Dict[str, str] = {
    "PathRegistryNotFound": "SteamVR is not installed for this user (no ~/.config/openvr/openvrpaths.vrpath). "
                            "Install Steam and SteamVR, run SteamVR once, then start teleop again.",
    "InstallationNotFound": "SteamVR is not installed (or was moved). Install SteamVR from Steam and run it once.",
    "InstallationCorrupt": "the SteamVR installation is damaged. Verify SteamVR's files in Steam "
                           "(Properties > Installed files > Verify) and try again.",
    "VRClientDLLNotFound": "SteamVR's client library was not found. Reinstall or verify SteamVR.",
    "NoServerForBackgroundApp": "SteamVR is not running. Start SteamVR (and put the headset on so its "
                                "controllers wake up), or set params.application: other to let OpenVR start it.",
    "HmdNotFound": "SteamVR is running but finds no headset. Connect the headset (Vive: link box powered, "
                   "USB and DisplayPort plugged in; Quest: Link cable or Air Link/Steam Link active).",
    "HmdNotFoundPresenceFailed": "SteamVR finds no headset. Connect and power the headset, then restart SteamVR.",
    "VRServiceStartupFailed": "SteamVR's service did not start. Start SteamVR by hand and check its log.",
    "InitCanceledByUser": "starting SteamVR was cancelled. Start SteamVR and try again.",
    "AnotherAppLaunching": "another VR application is starting. Wait for it, then try again.",
    "ShuttingDown": "SteamVR is shutting down. Wait, restart SteamVR, then try again.",
    "NoConfigPath": "SteamVR's config directory is missing. Run SteamVR once to create it.",
    "NoLogPath": "SteamVR's log directory is missing. Run SteamVR once to create it.",
    "PathRegistryNotWritable": "SteamVR cannot write ~/.config/openvr. Fix that directory's permissions.",
    "UserConfigDirectoryInvalid": "SteamVR's user config directory is invalid. Run SteamVR once and retry.",
    "Retry": "SteamVR is busy starting. Try again in a few seconds.",
}


def explain_init_error(exc: BaseException) -> str:
    """An OpenVR init error as a plain sentence saying what to do."""
    name = type(exc).__name__
    key = name.split("Init_", 1)[1] if "Init_" in name else name
    hint = _INIT_HINTS.get(key)
    if hint is None:
        hint = (f"make sure SteamVR is installed and running and the headset and controllers are on "
                f"({name}).")
    return f"VR (OpenVR) is not available: {hint}"


def _import_openvr() -> Any:
    try:
        import openvr
    except ImportError as exc:  # pragma: no cover - it is in requirements.txt
        raise DeviceError("VR (OpenVR) is not available: the python package 'openvr' is not installed "
                          "(.venv/bin/pip install openvr)") from exc
    return openvr


_OPENVR_NOISE = ("Unable to read VR Path Registry",)


def _without_openvr_noise(fn: Any) -> Any:
    """Call fn() with the C library's stderr (fd 2) captured: OpenVR prints "Unable to read VR Path
    Registry" on every failed init, which DeviceError already explains; other lines are passed on."""
    import os
    import sys
    import tempfile

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        return fn()
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            return fn()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            rest = [ln for ln in tmp.read().decode("utf-8", "replace").splitlines()
                    if ln.strip() and not any(n in ln for n in _OPENVR_NOISE)]
            if rest:
                print("\n".join(rest), file=sys.stderr)


def _init_openvr(openvr: Any, application: str) -> Any:
    app = openvr.VRApplication_Background if application == "background" else openvr.VRApplication_Other
    try:
        return _without_openvr_noise(lambda: openvr.init(app))
    except openvr.OpenVRError as exc:
        raise DeviceError(explain_init_error(exc)) from exc


# ------------------------------------------------------------------------------------ readings
def pose_from_matrix34(m: Any) -> Tuple[np.ndarray, np.ndarray]:
    """OpenVR's HmdMatrix34_t (row-major 3x4 [R|t]) -> position, quaternion x, y, z, w."""
    a = np.array([[m[i][j] for j in range(4)] for i in range(3)], dtype=np.float64)
    return a[:, 3].copy(), quat_from_matrix(a[:, :3])


@dataclass(frozen=True)
class ControllerLayout:
    """Where a controller model puts the contract's axes in OpenVR's legacy controller state."""

    name: str
    stick_axis: int  # rAxis index of the joystick / trackpad
    trigger_axis: int
    grip_axis: Optional[int]  # analog grip, or None: only the digital grip button
    pad_needs_touch: bool  # a trackpad reads (0, 0) when untouched; ignore stale values


VIVE = ControllerLayout("vive", stick_axis=0, trigger_axis=1, grip_axis=None, pad_needs_touch=True)
QUEST = ControllerLayout("quest", stick_axis=0, trigger_axis=1, grip_axis=2, pad_needs_touch=False)
LAYOUTS: Dict[str, ControllerLayout] = {"vive": VIVE, "quest": QUEST}


def _bit(mask: int, button: int) -> int:
    return 1 if (int(mask) >> int(button)) & 1 else 0


def joy_from_controller_state(openvr: Any, state: Any, layout: ControllerLayout) -> Tuple[List[float], List[int]]:
    """An OpenVR VRControllerState_t -> the contract's Joy axes and buttons."""
    pressed, touched = int(state.ulButtonPressed), int(state.ulButtonTouched)
    ax = state.rAxis
    trigger = float(ax[layout.trigger_axis].x)
    grip_btn = _bit(pressed, openvr.k_EButton_Grip)
    grip = float(ax[layout.grip_axis].x) if layout.grip_axis is not None else float(grip_btn)
    sx, sy = float(ax[layout.stick_axis].x), float(ax[layout.stick_axis].y)
    stick_button = openvr.k_EButton_SteamVR_Touchpad  # == k_EButton_Axis0: joystick click on Touch
    if layout.pad_needs_touch and not _bit(touched, stick_button):
        sx = sy = 0.0
    trigger_btn = _bit(pressed, openvr.k_EButton_SteamVR_Trigger) or int(trigger >= 0.9)
    menu = _bit(pressed, openvr.k_EButton_ApplicationMenu)  # Vive: menu; Touch: B / Y
    a_x = _bit(pressed, openvr.k_EButton_A)
    b_y = menu if layout is QUEST else 0
    axes = [trigger, grip, sx, sy]
    buttons = [int(grip_btn or grip >= 0.5), trigger_btn, menu, _bit(pressed, stick_button), a_x, b_y]
    return axes, buttons


def layout_for_model(model: str) -> ControllerLayout:
    """The layout of a controller from its Prop_ControllerType_String / model name."""
    m = model.lower()
    if "vive" in m or "wand" in m:
        return VIVE
    return QUEST  # Oculus/Meta Touch, and joystick controllers in general


# ------------------------------------------------------------------------------------ device
PARAMS = Schema(
    number("rate_hz", 90.0, 1.0, 1000.0, help="polling rate (SteamVR tracks at 90 Hz)"),
    choice("layout", "auto", ("auto", "vive", "quest"), help="controller layout: vive (trackpad) or quest (stick)"),
    choice("application", "background", ("background", "other"),
           help="background: needs SteamVR running; other: lets OpenVR start SteamVR"),
) + VR_MAPPING + REPLAY_PARAMS


class OpenVRDevice(VRStreamDevice):
    kind = "vr"
    PARAMS = PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.values
        self.rate_hz = p["rate_hz"]
        self.layout_name = p["layout"]
        self.application = p["application"]
        self.worker = Worker(f"openvr-{self.name}", self.log)
        self._openvr: Any = None
        self._system: Any = None
        self.polls = 0

    @classmethod
    def probe(cls) -> Probe:
        try:
            openvr = _import_openvr()
            _init_openvr(openvr, "background")
        except DeviceError as exc:
            return Probe(cls.kind, False, str(exc))
        try:
            return Probe(cls.kind, True, "SteamVR is running (OpenVR initialised)")
        finally:
            openvr.shutdown()

    def start(self) -> None:
        openvr = _import_openvr()
        self._system = _init_openvr(openvr, self.application)
        load_raw_message_types()
        self._openvr = openvr
        self.worker.start(lambda: self.worker.every(self.rate_hz, self._poll))
        self.log.info("OpenVR polling both controllers at %.0f Hz (layout %s)", self.rate_hz, self.layout_name)

    def stop(self) -> None:
        self.worker.stop()
        if self._openvr is not None:
            self._openvr.shutdown()
            self._openvr = self._system = None

    # -- live polling
    def _layout(self, index: int) -> ControllerLayout:
        if self.layout_name != "auto":
            return LAYOUTS[self.layout_name]
        ov = self._openvr
        try:
            model = self._system.getStringTrackedDeviceProperty(index, ov.Prop_ControllerType_String)
        except ov.OpenVRError:
            model = ""
        return layout_for_model(model)

    def _poll(self) -> None:
        self.poll_once()  # a runtime hiccup is logged by the worker; the channel holds the arms meanwhile

    def poll_once(self) -> None:
        ov, system = self._openvr, self._system
        poses = system.getDeviceToAbsoluteTrackingPose(ov.TrackingUniverseStanding, 0, ov.k_unMaxTrackedDeviceCount)
        stamp, wall = now(), time.time()
        roles = (("left", ov.TrackedControllerRole_LeftHand), ("right", ov.TrackedControllerRole_RightHand))
        for side, role in roles:
            idx = system.getTrackedDeviceIndexForControllerRole(role)
            if idx == ov.k_unTrackedDeviceIndexInvalid or not system.isTrackedDeviceConnected(idx):
                continue  # contract: a controller that is not there publishes nothing
            pose = poses[idx]
            if pose.bPoseIsValid:
                pos, quat = pose_from_matrix34(pose.mDeviceToAbsoluteTracking)
            else:
                pos, quat = np.full(3, math.nan), np.array([0.0, 0.0, 0.0, 1.0])
            ok, state = system.getControllerState(idx)
            if ok:
                axes, buttons = joy_from_controller_state(ov, state, self._layout(idx))
                self.handle_raw(f"{side}/joy", joy_msg(axes, buttons, wall), stamp)
            self.handle_raw(f"{side}/pose", pose_msg(pos, quat, wall=wall), stamp)
        hmd = poses[ov.k_unTrackedDeviceIndex_Hmd]
        if hmd.bPoseIsValid:
            pos, quat = pose_from_matrix34(hmd.mDeviceToAbsoluteTracking)
            self.handle_raw("hmd/pose", pose_msg(pos, quat, wall=wall), stamp)
        self.polls += 1
