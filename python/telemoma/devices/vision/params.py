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
"""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Type, TypeVar

from .depth import DepthParams

T = TypeVar("T")


class ParamsError(ValueError):
    """A vision device parameter that is missing, unknown or out of range."""


@dataclass(frozen=True)
class MappingParams:
    base_gain: float = 1.0  # m/s of base speed per m of hip offset beyond the dead zone
    base_dead_zone_m: float = 0.1
    base_max_vel: float = 0.3  # m/s
    lateral: bool = True  # sideways hip offset drives vy (omni bases; a diff base ignores it)
    yaw_gain: float = 1.0  # rad/s per rad of hip yaw beyond the dead zone
    yaw_dead_zone_rad: float = 0.25
    yaw_max_vel: float = 0.5  # rad/s
    arm_gain: float = 1.0  # robot EE metres per operator hand metre
    arm_rotation: bool = True  # follow the palm's orientation too
    rotation_gain: float = 1.0
    # The hip frame the hands are measured in follows the hips through a small backlash: tracking
    # noise inside the band does not shake the arms; walking and turning are followed (lag <= band),
    # and the offset a motion leaves settles (time constant arm_frame_settle_s) down to a third of
    # the band, so neither noise (inside that) nor a large bias (outside it) reaches the arms.
    arm_frame_band_m: float = 0.015
    arm_frame_band_rad: float = 0.06
    arm_frame_settle_s: float = 0.7
    max_hand_step_m: float = 0.15  # a larger jump between frames is a tracking glitch: re-anchor
    max_hand_step_rad: float = 1.0
    torso_gain: float = 1.0  # robot torso metres per metre of hip-ankle change
    torso_dead_zone_m: float = 0.03
    grip_close: float = 0.35  # pinch / palm length below this closes the gripper ...
    grip_open: float = 0.6  # ... and above this opens it again (hysteresis)
    min_visibility: float = 0.5

    def __post_init__(self) -> None:
        for k in ("base_gain", "base_max_vel", "yaw_gain", "yaw_max_vel", "arm_gain", "rotation_gain",
                  "max_hand_step_m", "max_hand_step_rad", "torso_gain", "arm_frame_settle_s"):
            if not getattr(self, k) > 0:
                raise ParamsError(f"vision mapping.{k} must be > 0, got {getattr(self, k)}")
        for k in ("base_dead_zone_m", "yaw_dead_zone_rad", "torso_dead_zone_m", "arm_frame_band_m",
                  "arm_frame_band_rad"):
            if not getattr(self, k) >= 0:
                raise ParamsError(f"vision mapping.{k} must be >= 0, got {getattr(self, k)}")
        if not 0 < self.grip_close < self.grip_open:
            raise ParamsError("vision mapping: need 0 < grip_close < grip_open, "
                              f"got {self.grip_close}, {self.grip_open}")
        if not 0 <= self.min_visibility <= 1:
            raise ParamsError(f"vision mapping.min_visibility must be in [0, 1], got {self.min_visibility}")


@dataclass(frozen=True)
class FilterParams:
    enabled: bool = True
    min_cutoff: float = 0.5  # Hz, when still (tuned with `telemoma bench vision`)
    beta: float = 40.0  # cut-off rise per m/s of speed
    d_cutoff: float = 1.0
    rot_min_cutoff: float = 0.2
    rot_beta: float = 2.0  # per rad/s (quaternion units)

    def __post_init__(self) -> None:
        if not (self.min_cutoff > 0 and self.d_cutoff > 0 and self.beta >= 0 and self.rot_min_cutoff > 0
                and self.rot_beta >= 0):
            raise ParamsError("vision filter: cut-offs must be > 0 and betas >= 0")


@dataclass(frozen=True)
class ReferenceParams:
    countdown_s: float = 3.0
    still_m: float = 0.05
    still_rad: float = 0.2
    gesture_s: float = 1.0

    def __post_init__(self) -> None:
        if not (self.countdown_s >= 0 and self.still_m > 0 and self.still_rad > 0 and self.gesture_s > 0):
            raise ParamsError("vision reference: need countdown_s >= 0 and still_m, still_rad, gesture_s > 0")


def build(cls: Type[T], values: Any, where: str) -> T:
    """`cls(**values)` with every key known and every value of the field's type (bools are not numbers)."""
    if values is None:
        values = {}
    if not isinstance(values, Mapping):
        raise ParamsError(f"{where}: expected a mapping, got {values!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kw: Dict[str, Any] = {}
    for k, v in values.items():
        f = fields.get(k)
        if f is None:
            raise ParamsError(f"{where}: unknown key {k!r}; allowed: {', '.join(sorted(fields))}")
        default = f.default
        if isinstance(default, bool):
            if not isinstance(v, bool):
                raise ParamsError(f"{where}.{k}: expected true or false, got {v!r}")
        elif isinstance(default, (int, float)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParamsError(f"{where}.{k}: expected a finite number, got {v!r}")
            v = type(default)(v)
        kw[k] = v
    try:
        return cls(**kw)
    except ParamsError:
        raise
    except (ValueError, TypeError) as exc:
        raise ParamsError(f"{where}: {exc}") from exc


_TOP = {"camera", "camera_params", "model_complexity", "mirrored", "overlay_topic", "show", "publish_raw",
        "mapping", "filter", "depth", "reference", "source", "bag", "topic_prefix", "rate", "loop"}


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


def vision_params(params: Mapping[str, Any], device: str = "vision") -> VisionParams:
    where = f"device {device}"
    unknown = sorted(set(params) - _TOP)
    if unknown:
        raise ParamsError(f"{where}: unknown parameter {unknown[0]!r}; allowed: {', '.join(sorted(_TOP))}")
    camera = params.get("camera", "realsense")
    if not isinstance(camera, str) or not camera:
        raise ParamsError(f"{where}: camera must be a source string (realsense, webcam, ros:/ns, bag:PATH, file:PATH)")
    cp = params.get("camera_params", {}) or {}
    if not isinstance(cp, Mapping):
        raise ParamsError(f"{where}: camera_params must be a mapping")
    mc = params.get("model_complexity", 1)
    if mc not in (0, 1, 2) or isinstance(mc, bool):
        raise ParamsError(f"{where}: model_complexity must be 0, 1 or 2, got {mc!r}")
    show = params.get("show", "auto")
    show = {True: "true", False: "false"}.get(show, show)
    if show not in ("auto", "true", "false"):
        raise ParamsError(f"{where}: show must be auto, true or false, got {show!r}")
    for k in ("mirrored", "publish_raw"):
        if not isinstance(params.get(k, False), bool):
            raise ParamsError(f"{where}: {k} must be true or false, got {params.get(k)!r}")
    topic = params.get("overlay_topic", "") or ""
    if not isinstance(topic, str):
        raise ParamsError(f"{where}: overlay_topic must be a string")
    return VisionParams(
        camera=camera, camera_params=dict(cp), model_complexity=int(mc), mirrored=bool(params.get("mirrored", False)),
        overlay_topic=topic, show=str(show), publish_raw=bool(params.get("publish_raw", True)),
        mapping=build(MappingParams, params.get("mapping"), f"{where} mapping"),
        filter=build(FilterParams, params.get("filter"), f"{where} filter"),
        depth=build(DepthParams, params.get("depth"), f"{where} depth"),
        reference=build(ReferenceParams, params.get("reference"), f"{where} reference"),
    )
