"""Depth frames for the remote operator: 16-bit millimetres, sent as lossless 16-bit PNG.

A depth camera is a hub slot like a colour one (CameraHub.put_depth), named e.g. `head_depth`; its
frames go out on the same drop-not-queue path, as PNG (the `enc` of the frame header is "png16", the
unit "mm", 0 = no reading). Resizing uses the nearest sample, so no depth is invented across an edge.
The console shows depth false-coloured (near = warm), which only the operator's side computes.

From ROS: sensor_msgs/Image 16UC1 (mm, the real robots' openni2) or 32FC1 (m, Gazebo), and
compressedDepth CompressedImage in the 16UC1 PNG form (a 12-byte header, then the PNG).
"""

from typing import Any, Optional

import numpy as np

MAX_MM = 65535
ENC = "png16"


def to_mm(depth: np.ndarray) -> np.ndarray:
    """uint16 mm from uint16 mm or float metres (NaN, inf, <= 0 and beyond 65.535 m become 0)."""
    if depth.ndim != 2:
        raise ValueError(f"a depth image is 2-D, got shape {depth.shape}")
    if depth.dtype == np.uint16:
        return np.ascontiguousarray(depth)
    if depth.dtype.kind != "f":
        raise ValueError(f"depth must be uint16 mm or float metres, got {depth.dtype}")
    mm = np.nan_to_num(depth.astype(np.float64) * 1000.0, nan=0.0, posinf=0.0, neginf=0.0)
    mm[(mm <= 0) | (mm > MAX_MM)] = 0
    return np.rint(mm).astype(np.uint16)


def encode_png16(depth_mm: np.ndarray, width: int, height: int) -> bytes:
    import cv2

    img = depth_mm
    if img.shape[1] != width or img.shape[0] != height:
        img = cv2.resize(img, (width, height), interpolation=cv2.INTER_NEAREST)
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(img, dtype=np.uint16), [int(cv2.IMWRITE_PNG_COMPRESSION), 1])
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def decode_png16(data: bytes) -> Optional[np.ndarray]:
    """uint16 (h, w) mm, or None if `data` is not a 16-bit single-channel PNG."""
    import cv2

    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint16 or img.ndim != 2:
        return None
    return img


def colorize(depth_mm: np.ndarray, max_mm: float = 0.0) -> np.ndarray:
    """RGB uint8 for display: near warm, far cool, no reading black. max_mm 0: the frame's 99th
    percentile of valid readings."""
    import cv2

    valid = depth_mm > 0
    if not max_mm:
        max_mm = float(np.percentile(depth_mm[valid], 99)) if valid.any() else 1.0
    scaled = np.clip(depth_mm.astype(np.float32) * (255.0 / max(max_mm, 1.0)), 0, 255).astype(np.uint8)
    bgr = cv2.applyColorMap(255 - scaled, cv2.COLORMAP_JET)
    bgr[~valid] = 0
    return np.ascontiguousarray(bgr[..., ::-1])


def from_image_msg(msg: Any) -> np.ndarray:
    """uint16 mm from a sensor_msgs/Image (16UC1 or 32FC1); ValueError otherwise."""
    enc = getattr(msg, "encoding", "")
    dtypes = {"16UC1": np.dtype("<u2"), "mono16": np.dtype("<u2"), "32FC1": np.dtype("<f4")}
    if enc not in dtypes:
        raise ValueError(f"unsupported depth encoding {enc!r} (expected 16UC1 or 32FC1)")
    dt = dtypes[enc].newbyteorder(">" if getattr(msg, "is_bigendian", 0) else "<")
    h, w = int(msg.height), int(msg.width)
    step = int(getattr(msg, "step", 0)) or w * dt.itemsize
    raw = bytes(msg.data)
    if step < w * dt.itemsize or len(raw) < h * step:
        raise ValueError("short depth image data")
    rows = np.frombuffer(raw, np.uint8)[: h * step].reshape(h, step)[:, : w * dt.itemsize]
    return to_mm(np.ascontiguousarray(rows).view(dt).reshape(h, w).astype(dt.newbyteorder("=")))


def from_compressed_msg(msg: Any) -> np.ndarray:
    """uint16 mm from a compressedDepth CompressedImage ("16UC1; compressedDepth png")."""
    fmt = str(getattr(msg, "format", ""))
    if "16UC1" not in fmt and "mono16" not in fmt:
        raise ValueError(f"unsupported compressed depth format {fmt!r} (expected 16UC1 compressedDepth)")
    data = bytes(msg.data)
    png = data[data.find(b"\x89PNG"):] if b"\x89PNG" in data[:64] else b""
    img = decode_png16(png) if png else None
    if img is None:
        raise ValueError("cannot decode the compressed depth image")
    return img
