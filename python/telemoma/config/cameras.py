"""A robot's camera streams (configs/robots/<robot>.yaml `cameras:`), as recorded and simulated.

    cameras:
      head:                                   # the name used in datasets (head_image, head_depth)
        color: /xtion/rgb/image_raw/compressed        # sensor_msgs/CompressedImage, JPEG
        depth: /xtion/depth/image_raw/compressedDepth # sensor_msgs/CompressedImage, PNG 16UC1 (mm), optional
        frame: xtion_rgb_optical_frame
        width: 640
        height: 480
        rate_hz: 30                           # nominal rate (the simulator publishes at it)
        min_rate_hz: 25                       # an episode whose stream fell below is flagged
"""

import re
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

from .yamlfile import ConfigError

_KEYS = {"color", "depth", "frame", "width", "height", "rate_hz", "min_rate_hz"}
_NAME = re.compile(r"^[a-z][a-z0-9_]{0,31}$")
_TOPIC = re.compile(r"^/[A-Za-z0-9_/]+$")


@dataclass(frozen=True)
class CameraSpec:
    name: str
    color: str
    depth: Optional[str]
    frame: str
    width: int
    height: int
    rate_hz: float
    min_rate_hz: float

    def topics(self) -> Tuple[str, ...]:
        return (self.color,) + ((self.depth,) if self.depth else ())


def parse_cameras(data: Any, where: str) -> Tuple[CameraSpec, ...]:
    """The `cameras:` mapping validated; errors name the file (`where`) and the key."""
    if data is None:
        return ()
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: cameras: expected a mapping of camera name -> streams")
    out = []
    for name, spec in data.items():
        if not isinstance(name, str) or not _NAME.match(name):
            raise ConfigError(f"{where}: cameras: {name!r} is not a lower-case identifier")
        if not isinstance(spec, dict):
            raise ConfigError(f"{where}: cameras.{name}: expected a mapping")
        unknown = set(spec) - _KEYS
        if unknown:
            raise ConfigError(f"{where}: cameras.{name}: unknown key {sorted(unknown)[0]!r}; "
                              f"allowed: {', '.join(sorted(_KEYS))}")
        topics: Dict[str, Optional[str]] = {}
        for k in ("color", "depth"):
            v = spec.get(k)
            if v is None and k == "depth":
                topics[k] = None
                continue
            if not isinstance(v, str) or not _TOPIC.match(v):
                raise ConfigError(f"{where}: cameras.{name}.{k}: expected an absolute topic name, got {v!r}")
            topics[k] = v
        nums = {}
        for k, default, lo, hi in (("width", 640, 16, 4096), ("height", 480, 16, 4096)):
            v = spec.get(k, default)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ConfigError(f"{where}: cameras.{name}.{k}: a whole number in [{lo}, {hi}], got {v!r}")
            nums[k] = v
        rates = {}
        for k, default in (("rate_hz", 30.0), ("min_rate_hz", None)):
            v = spec.get(k, default)
            if v is None:
                v = 0.8 * rates["rate_hz"]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= 1000:
                raise ConfigError(f"{where}: cameras.{name}.{k}: a rate in (0, 1000] Hz, got {v!r}")
            rates[k] = float(v)
        frame = spec.get("frame", f"{name}_optical_frame")
        if not isinstance(frame, str) or not frame:
            raise ConfigError(f"{where}: cameras.{name}.frame: expected a frame name, got {frame!r}")
        out.append(CameraSpec(name, str(topics["color"]), topics["depth"], frame, nums["width"], nums["height"],
                              rates["rate_hz"], rates["min_rate_hz"]))
    return tuple(out)
