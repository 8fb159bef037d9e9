"""Vision pipeline benchmark: frame rate of the whole pipeline next to bare MediaPipe, jitter, lag.

- fps: 640x480 frames made from a real photograph of a person (scikit-image's astronaut,
  letterboxed, with sub-pixel shake and sensor noise; the second half pans the image) with a noisy
  depth plane. "mediapipe" is MediaPipe holistic alone; "pipeline" is the device's live path on the
  same frames in the same run: capture (copy), MediaPipe, depth lifting, keypoint message, body
  quantities, filter, mapping, channel submit, overlay (at its 10 Hz). Blocks of frames alternate
  between the two so a busy machine slows both alike.
- keypoint_noise_mm: per-axis std of the lifted 3-D shoulder/hip points over the still frames.
- jitter_mm: 3-D std of the commanded end-effector position (integrated arm deltas) of a still
  synthetic operator whose keypoints carry that measured noise: "raw" without any smoothing,
  "filtered" with the defaults (One Euro filter + the hip frame's backlash), "one_euro_only" with
  the filter but no backlash. The photograph shows no hands, hence the synthetic hand.
- lag_ms: delay of the filtered commanded EE position behind the unfiltered one while the hand
  moves (0.5 Hz, +-10 cm), from the cross-correlation peak at 1 ms resolution.
"""

import argparse
import json
import time
from typing import Any, Dict, List, Optional, Tuple

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frames", type=int, default=60, help="camera frames per pipeline variant (default 60)")
    p.add_argument("--json", action="store_true", help="print JSON only")
    p.add_argument("--seed", type=int, default=0)


def make_frames(n: int, rng: np.random.Generator) -> List[Tuple[np.ndarray, np.ndarray]]:
    import cv2
    import skimage.data

    from ..devices.vision.filesource import letterbox

    base = letterbox(skimage.data.astronaut(), 640, 480)
    out = []
    for i in range(n):
        if i < n // 2:
            dx, dy = rng.uniform(-0.5, 0.5, 2)
        else:
            dx, dy = 20.0 * np.sin(2 * np.pi * 0.5 * (i - n // 2) / 30.0), 0.0
        m = np.float32([[1, 0, dx], [0, 1, dy]])
        img = cv2.warpAffine(base, m, (640, 480), flags=cv2.INTER_LINEAR)
        img = np.clip(img.astype(np.int16) + rng.normal(0, 2.0, img.shape).astype(np.int16), 0, 255).astype(np.uint8)
        depth = (1.5 + rng.normal(0, 0.005, (480, 640))).astype(np.float32)
        out.append((img, depth))
    return out


def _fps(frames: List[Tuple[np.ndarray, np.ndarray]]) -> Dict[str, Any]:
    from ..channel.consolidate import Channel
    from ..channel.schema import PARTS, now
    from ..devices.vision.camera import Frame, Intrinsics
    from ..devices.vision.device import VisionDevice
    from ..devices.vision.pipeline import FramePipeline
    from ..devices.vision.rawmsg import KEYPOINTS_TOPIC, encode
    from ..devices.vision.tracker import HolisticTracker
    from ..robots.profile import load_profile

    intr = Intrinsics.from_fov(640, 480)
    channel = Channel(load_profile("tiago"))
    dev = VisionDevice("bench", [p for p in PARTS if p != "head"], {"reference": {"countdown_s": 0.5}},
                       channel.submit)
    bare = HolisticTracker()
    pipe = FramePipeline(HolisticTracker(), dev.cfg.depth)
    t_bare = t_pipe = 0.0
    noise: List[np.ndarray] = []
    block = 10
    for b0 in range(0, len(frames), block):
        chunk = frames[b0:b0 + block]
        t = time.perf_counter()
        for img, _ in chunk:
            bare.process(img)
        t_bare += time.perf_counter() - t
        t = time.perf_counter()
        for k, (img, depth) in enumerate(chunk):
            frame = Frame(img.copy(), depth.copy(), intr, now())
            kp = pipe.process(frame)
            msg = encode(kp, time.time(), frame.frame_id)
            dev.handle_raw(KEYPOINTS_TOPIC, msg, frame.stamp)
            dev._publish_overlay(frame.rgb, kp, time.time(), frame.frame_id)
            if b0 + k < len(frames) // 2:
                noise.append(kp.pose_xyz[[11, 12, 23, 24]])
        t_pipe += time.perf_counter() - t
    bare.close()
    pipe.close()
    n = len(frames)
    arr = np.array(noise)  # (frames, 4, 3)
    std = np.nanstd(arr[5:], axis=0)  # skip MediaPipe's first frames of settling
    return {"pipeline": n / t_pipe, "mediapipe": n / t_bare,
            "keypoint_noise_mm": float(np.nanmedian(std) * 1000.0), "person_frames": int(dev.frames or n)}


def _commanded(noise_m: float, filtered: bool, moving: bool, rng: np.random.Generator, fps: float = 30.0,
               seconds: float = 10.0, backlash: Optional[bool] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Times and commanded right-EE z (still: 3-D positions) of a synthetic operator."""
    from ..channel.schema import ArmCommand
    from ..devices.vision.body import body_state
    from ..devices.vision.mapping import BodyMapper
    from ..devices.vision.params import FilterParams, MappingParams, ReferenceParams
    from ..devices.vision.synthetic import HandPose, OperatorPose, Scene, still_noise

    scene = Scene()
    fp = FilterParams() if filtered else FilterParams(enabled=False)
    mp = MappingParams() if (filtered if backlash is None else backlash) else MappingParams(
        arm_frame_band_m=0.0, arm_frame_band_rad=0.0)
    m = BodyMapper("bench", mp, fp, ReferenceParams(countdown_s=0.2))
    ts, pos = [], []
    p = np.zeros(3)
    n = int(seconds * fps)
    for i in range(n + 10):
        t = i / fps
        k = i - 10  # the first 10 frames take the reference
        z = 0.3 + (0.1 * np.sin(2 * np.pi * 0.5 * k / fps) if moving and k > 0 else 0.0)
        pose = OperatorPose(hands={"left": HandPose((0.3, 0.2, 0.3)), "right": HandPose((0.3, -0.2, z))})
        kp = still_noise(scene.keypoints(pose), rng, noise_m)
        for s in m.step(body_state(kp), kp, t, 1000.0 + t):
            if isinstance(s, ArmCommand) and s.side == "right" and s.engaged:
                p = p + s.delta[:3]
        if k >= 0:
            ts.append(t)
            pos.append(p.copy())
    return np.array(ts), np.array(pos)


def _lag_ms(t: np.ndarray, raw: np.ndarray, filt: np.ndarray) -> float:
    grid = np.arange(t[0], t[-1], 0.001)
    a = np.interp(grid, t, raw - raw.mean())
    b = np.interp(grid, t, filt - filt.mean())
    best, best_c = 0, -np.inf
    for shift in range(0, 400):  # filtered behind raw by `shift` ms
        c = float(np.dot(a[: len(a) - shift], b[shift:]))
        if c > best_c:
            best, best_c = shift, c
    return float(best)


def measure(n_frames: int = 60, seed: int = 0) -> Dict[str, Any]:
    rng = np.random.default_rng(seed)
    fps = _fps(make_frames(n_frames, rng))
    noise_m = max(fps["keypoint_noise_mm"], 1.0) / 1000.0
    jit = {}
    for key, filtered, backlash in (("raw", False, False), ("filtered", True, True), ("one_euro_only", True, False)):
        _, pos = _commanded(noise_m, filtered, False, rng, seconds=30.0, backlash=backlash)
        jit[key] = float(np.linalg.norm(pos.std(axis=0)) * 1000.0)
    t, raw = _commanded(noise_m, False, True, np.random.default_rng(seed + 1))
    _, filt = _commanded(noise_m, True, True, np.random.default_rng(seed + 1))
    return {
        "fps": {"pipeline": round(fps["pipeline"], 2), "mediapipe": round(fps["mediapipe"], 2),
                "overhead_pct": round(100.0 * (fps["mediapipe"] / fps["pipeline"] - 1.0), 1)},
        "jitter_mm": {k: round(v, 2) for k, v in jit.items()},
        "lag_ms": _lag_ms(t, raw[:, 2], filt[:, 2]),
        "keypoint_noise_mm": round(fps["keypoint_noise_mm"], 2),
        "frames": n_frames, "resolution": [640, 480],
    }


def run(args: argparse.Namespace) -> int:
    if args.frames < 10:
        print("error: --frames must be at least 10")
        return 2
    res = measure(args.frames, args.seed)
    if args.json:
        print(json.dumps(res))
    else:
        f = res["fps"]
        print(f"pipeline {f['pipeline']:.1f} fps, MediaPipe alone {f['mediapipe']:.1f} fps "
              f"(overhead {f['overhead_pct']:+.1f} %)")
        print(f"commanded EE jitter (still): raw {res['jitter_mm']['raw']:.2f} mm, "
              f"filtered {res['jitter_mm']['filtered']:.2f} mm; added lag {res['lag_ms']:.0f} ms")
        print(f"keypoint noise (real frames): {res['keypoint_noise_mm']:.2f} mm")
    return 0
