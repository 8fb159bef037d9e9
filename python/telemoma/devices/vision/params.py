"""Validated configuration of the vision device (the `params:` of a `type: vision` device).

    params:
      camera: realsense          # realsense[:SERIAL] | webcam[:N] | ros:/camera | bag:PATH | file:PATH (camera.py)
      camera_params: {}          # per-source settings: width, height, fps, depth_m, hfov_deg, color_topic, ...
      model_complexity: 1        # MediaPipe holistic 0 | 1 | 2
      mirrored: false            # the image is a selfie view (left/right swapped)
      overlay_topic: ""          # default /telemoma/vision/<device name>/overlay; "none" = do not publish
      show: auto                 # cv2.imshow the overlay: auto (when a display exists) | true | false
      publish_raw: true          # publish the keypoint stream on /telemoma/raw/vision/keypoints (recording)
      mapping: {...}             # MappingParams fields
      filter: {...}              # FilterParams fields
      depth: {...}               # DepthParams fields (depth.py)
      reference: {...}           # ReferenceParams fields
    and the replay keys of every device: source, bag, topic_prefix, rate, loop.

Every field below declares its parameter (config/params.py): `telemoma devices --params vision`.
"""

from dataclasses import dataclass, field
from typing import Any, Dict, Mapping

from ...config.fields import make, schema_of
from ...config.fields import param as p
from ...config.params import ParamError, Rule, Schema, choice, flag, mapping, section, text
from ..base import REPLAY_PARAMS
from .depth import DepthParams

ParamsError = ParamError  # the name this module's errors always had


@dataclass(frozen=True)
class MappingParams:
    base_gain: float = p(1.0, above=0.0, hi=100.0, help="m/s of base speed per m of hip offset beyond the dead zone")
    base_dead_zone_m: float = p(0.1, lo=0.0, hi=2.0, help="hip offset that does not move the base (m)")
    base_max_vel: float = p(0.3, above=0.0, hi=5.0, help="m/s")
    lateral: bool = p(True, help="sideways hip offset drives vy (omni bases; a diff base ignores it)")
    yaw_gain: float = p(1.0, above=0.0, hi=100.0, help="rad/s per rad of hip yaw beyond the dead zone")
    yaw_dead_zone_rad: float = p(0.25, lo=0.0, hi=3.2, help="hip yaw that does not turn the base (rad)")
    yaw_max_vel: float = p(0.5, above=0.0, hi=5.0, help="rad/s")
    arm_gain: float = p(1.0, above=0.0, hi=10.0, help="robot EE metres per operator hand metre")
    arm_rotation: bool = p(True, help="follow the palm's orientation too")
    rotation_gain: float = p(1.0, above=0.0, hi=10.0, help="robot radians per palm radian")
    # The hip frame the hands are measured in follows the hips through a small backlash: tracking
    # noise inside the band does not shake the arms; walking and turning are followed (lag <= band),
    # and the offset a motion leaves settles (time constant arm_frame_settle_s) down to a third of
    # the band, so neither noise (inside that) nor a large bias (outside it) reaches the arms.
    arm_frame_band_m: float = p(0.015, lo=0.0, hi=1.0, help="backlash of the hip frame (m)")
    arm_frame_band_rad: float = p(0.06, lo=0.0, hi=3.2, help="backlash of the hip frame (rad)")
    arm_frame_settle_s: float = p(0.7, above=0.0, hi=60.0, help="time constant of the hip frame's settling (s)")
    max_hand_step_m: float = p(0.15, above=0.0, hi=2.0, help="a larger jump between frames is a glitch: re-anchor")
    max_hand_step_rad: float = p(1.0, above=0.0, hi=3.2, help="a larger turn between frames is a glitch (rad)")
    torso_gain: float = p(1.0, above=0.0, hi=10.0, help="robot torso metres per metre of hip-ankle change")
    torso_dead_zone_m: float = p(0.03, lo=0.0, hi=1.0, help="hip-ankle change that does not move the torso (m)")
    grip_close: float = p(0.35, above=0.0, hi=5.0, help="pinch / palm length below this closes the gripper")
    grip_open: float = p(0.6, above=0.0, hi=5.0, help="... and above this opens it again (hysteresis)")
    min_visibility: float = p(0.5, lo=0.0, hi=1.0, help="landmark visibility below this counts as not seen")

    RULES = (Rule("grip_close", "need 0 < grip_close < grip_open", lambda v: v["grip_close"] < v["grip_open"]),)


@dataclass(frozen=True)
class FilterParams:
    enabled: bool = p(True, help="one-euro filter on the keypoints")
    min_cutoff: float = p(0.5, above=0.0, hi=100.0, help="Hz, when still (tuned with `telemoma bench vision`)")
    beta: float = p(40.0, lo=0.0, hi=1e4, help="cut-off rise per m/s of speed")
    d_cutoff: float = p(1.0, above=0.0, hi=100.0, help="Hz, of the speed estimate")
    rot_min_cutoff: float = p(0.2, above=0.0, hi=100.0, help="Hz, orientation when still")
    rot_beta: float = p(2.0, lo=0.0, hi=1e4, help="per rad/s (quaternion units)")


@dataclass(frozen=True)
class ReferenceParams:
    countdown_s: float = p(3.0, lo=0.0, hi=60.0, help="s before the reference pose is taken")
    still_m: float = p(0.05, above=0.0, hi=1.0, help="the operator counts as still within this (m)")
    still_rad: float = p(0.2, above=0.0, hi=3.2, help="... and this (rad)")
    gesture_s: float = p(1.0, above=0.0, hi=60.0, help="s a retake gesture must be held")


@dataclass(frozen=True)
class VisionParams:
    camera: str = "realsense"
    camera_params: Dict[str, Any] = field(default_factory=dict)
    model_complexity: int = 1
    mirrored: bool = False
    overlay_topic: str = ""
    show: str = "auto"
    publish_raw: bool = True
    mapping: MappingParams = field(default_factory=MappingParams)
    filter: FilterParams = field(default_factory=FilterParams)
    depth: DepthParams = field(default_factory=DepthParams)
    reference: ReferenceParams = field(default_factory=ReferenceParams)


def _camera(v: str) -> str:
    if not v:
        raise ValueError("camera must be a source string (realsense, webcam, ros:/ns, bag:PATH, file:PATH)")
    return v


def _show(v: Any) -> str:
    return {True: "true", False: "false"}.get(v, v)  # YAML reads `show: true` as a bool


VISION = Schema(
    text("camera", "realsense", check=_camera,
         help="realsense[:SERIAL] | webcam[:N] | ros:/camera | bag:PATH | file:PATH"),
    mapping("camera_params", help="per-source settings: width, height, fps, depth_m, hfov_deg, color_topic, ..."),
    choice("model_complexity", 1, (0, 1, 2), help="MediaPipe holistic model"),
    flag("mirrored", False, help="the image is a selfie view (left/right swapped)"),
    text("overlay_topic", "", help="default /telemoma/vision/<device name>/overlay; none = do not publish"),
    choice("show", "auto", ("auto", "true", "false", True, False), help="cv2.imshow the overlay"),
    flag("publish_raw", True, help="publish the keypoint stream (for recording)"),
    section("mapping", schema_of(MappingParams), cls=MappingParams, help="body -> robot mapping"),
    section("filter", schema_of(FilterParams), cls=FilterParams, help="keypoint filter"),
    section("depth", schema_of(DepthParams), cls=DepthParams, help="depth sampling"),
    section("reference", schema_of(ReferenceParams), cls=ReferenceParams, help="reference pose"),
)


def vision_params(params: Mapping[str, Any], device: str = "vision", path: tuple = ("params",)) -> VisionParams:
    """The validated params (ParamsError naming the key otherwise; `path` is where they sit)."""
    try:
        v = (VISION + REPLAY_PARAMS).validate(params, path)
    except ParamError as exc:
        raise ParamsError(f"vision device: {exc} (device {device})", exc.keys) from exc
    v = dict(v, show=_show(v["show"]), camera_params=dict(v["camera_params"] or {}))
    return make(VisionParams, v)
