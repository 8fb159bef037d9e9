"""Body tracking from a still image (`telemoma vision IMAGE`) or a live camera (`--camera SOURCE`).

A still image prints the landmarks that matter (hips, shoulders, ankles, wrists, nose), the body
quantities (hip centre, hip yaw, hip-ankle distance, palm poses, grip) and which parts would be
engaged; with no person it says so and exits 1. Depth comes from a depth image aligned to the
colour image (--depth, 16-bit PNG in mm) or a constant plane (--depth-m); without depth only image
coordinates are reported. Live, the overlay is published on ROS (when a master is reachable), shown
when a display exists, and the commands the operator would send are logged once a second.
"""

import argparse
import json
import logging
import sys
import time
from typing import Any, Dict, List

log = logging.getLogger("telemoma.vision.cli")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("image", nargs="?", help="a still image (png/jpg) of the operator")
    p.add_argument("--camera", metavar="SOURCE",
                   help="run live from realsense[:SERIAL], webcam[:N], ros:/NAMESPACE, bag:PATH or file:PATH")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--depth", metavar="DEPTH.png", help="depth aligned to the image: 16-bit PNG in mm")
    g.add_argument("--depth-m", type=float, metavar="METRES", help="a constant depth plane (testing)")
    p.add_argument("--hfov", type=float, default=69.0, help="horizontal field of view of an image file (deg)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--overlay", metavar="OUT.png", help="write the operator overlay image")
    p.add_argument("--duration", type=float, default=None, help="live: stop after this many seconds")
    p.add_argument("--model-complexity", type=int, choices=(0, 1, 2), default=1, help="MediaPipe model size")


def _still(args: argparse.Namespace) -> int:
    import numpy as np

    from .body import body_state
    from .camera import CameraError, Intrinsics
    from .depth import lift
    from .filesource import constant_depth, read_depth_png, read_image
    from .report import report
    from .tracker import HolisticTracker, TrackerError

    try:
        rgb = read_image(args.image)
        h, w = rgb.shape[:2]
        intr = Intrinsics.from_fov(w, h, args.hfov)
        depth = None
        if args.depth:
            depth = read_depth_png(args.depth)
            if depth.shape != (h, w):
                raise CameraError(f"depth image {args.depth!r} is {depth.shape[1]}x{depth.shape[0]}, "
                                  f"the image {w}x{h}: they must be aligned")
        elif args.depth_m is not None:
            depth = constant_depth(args.depth_m, w, h)
        with HolisticTracker(still=True, model_complexity=args.model_complexity) as tracker:
            kp = tracker.process(rgb)
    except (CameraError, TrackerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    lift(kp, depth, intr)
    doc: Dict[str, Any] = {"image": args.image, "width": w, "height": h,
                           "depth": "file" if args.depth else "constant" if depth is not None else None}
    doc.update(report(kp, body_state(kp)))
    if args.overlay:
        import cv2

        from .overlay import draw_overlay

        cv2.imwrite(args.overlay, cv2.cvtColor(draw_overlay(rgb, kp), cv2.COLOR_RGB2BGR))
    if args.json:
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        _print_text(doc, np)
    if not doc["person"]:
        if not args.json:
            print(f"no person found in {args.image}", file=sys.stderr)
        return 1
    return 0


def _print_text(doc: Dict[str, Any], np: Any) -> None:
    if not doc["person"]:
        print(f"{doc['image']}: no person")
        return
    print(f"{doc['image']} ({doc['width']}x{doc['height']}, depth: {doc['depth'] or 'none'}): person found")
    for name, lm in doc["landmarks"].items():
        xyz = lm.get("xyz_m")
        print(f"  {name:15s} x={lm['x']:.3f} y={lm['y']:.3f} vis={lm['visibility']:.2f}"
              + (f" xyz={xyz} m" if xyz else ""))
    b = doc["body"]
    print(f"  hip centre {b['hip_center_m']} m, hip yaw {b['hip_yaw_rad']} rad, hip-ankle {b['hip_ankle_m']} m")
    for side, hand in b["hands"].items():
        print(f"  {side} hand: tracked={hand['tracked']} palm={hand['palm_pose']} grip={hand['grip']}")
    print("  engaged: " + ", ".join(f"{k}={'yes' if v else 'no'}" for k, v in doc["engaged"].items()))


def _live(args: argparse.Namespace) -> int:
    import signal
    import threading

    from ...channel.schema import PARTS
    from ..base import DeviceError
    from .device import VisionDevice

    _maybe_init_ros()
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    latest: Dict[str, Any] = {}

    def emit(sample: Any) -> None:
        latest[getattr(sample, "part", "?")] = sample

    cam_params: Dict[str, Any] = {}
    if args.depth_m is not None:
        cam_params["depth_m"] = args.depth_m
    params = {"camera": args.camera, "camera_params": cam_params, "model_complexity": args.model_complexity}
    try:
        dev = VisionDevice("vision", [p for p in PARTS if p != "head"], params, emit)
        dev.start()
    except DeviceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    t0 = time.monotonic()
    try:
        while not stop.wait(1.0):
            st = dev.mapper.status
            parts: List[str] = [f"{dev.frames} frames", f"reference {st.reference}"]
            if st.reference == "countdown":
                parts.append(f"{st.remaining_s:.1f} s")
            parts.append("base " + " ".join(f"{v:+.2f}" for v in st.base))
            parts += [f"{s} arm {'ENGAGED' if st.engaged[s] else 'released'}" for s in ("left", "right")]
            log.info("%s", ", ".join(parts))
            if args.duration is not None and time.monotonic() - t0 >= args.duration:
                break
            if dev.worker.ended:
                break
    finally:
        dev.stop()
        if args.overlay and dev.overlay is not None:
            import cv2

            cv2.imwrite(args.overlay, cv2.cvtColor(dev.overlay, cv2.COLOR_RGB2BGR))
    return 0


def _maybe_init_ros() -> None:
    """Start a node to publish the overlay if a ROS master answers; run without ROS otherwise."""
    try:
        import rosgraph
    except ImportError:
        return
    if not rosgraph.is_master_online():
        log.info("no ROS master: the overlay is not published (shown only when a display exists)")
        return
    from ...rosnode import init_node

    init_node("telemoma_vision")


def run(args: argparse.Namespace) -> int:
    if args.camera and args.image:
        print("error: give either IMAGE or --camera SOURCE, not both", file=sys.stderr)
        return 2
    if args.camera:
        if args.depth:
            print("error: --depth is for a still IMAGE; a live source brings its own depth (or use --depth-m)",
                  file=sys.stderr)
            return 2
        return _live(args)
    if not args.image:
        print("error: give an IMAGE to analyse or --camera SOURCE to run live (see --help)", file=sys.stderr)
        return 2
    return _still(args)
