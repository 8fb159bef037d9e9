"""The simulator's cameras (`telemoma sim --camera`) in a process of their own, as on a robot, where
each camera driver is its own process: rendering, JPEG/PNG encoding and sending ~9 MB/s of images
never hold the simulator's GIL while its controllers take a command.

The simulator starts the child node `<sim node>_cameras` (`python -m telemoma.sim.camera_proc`) with
the same topics the cameras had in-process (sim/camera.py, sim/rgbd.py), waits until it has
advertised them, shares the base's yaw (the rendered view turns with it) through 8 bytes of shared
memory, and stops it at the end; a simulator that dies leaves an EOF on the child's stdin, which
ends the child. The child runs under SCHED_BATCH (Linux) at the simulator's niceness: the same share
of the CPU, but a frame falling due never preempts a running thread of another process (a robot's
camera drivers run on the robot's computer, not on the cores of the operator's control loop); the
frames are stamped when they are published. `--camera-sched normal` keeps the default class.
"""

import argparse
import json
import logging
import mmap
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from typing import Any, List, Optional

log = logging.getLogger("telemoma.sim.cameras")
VIEW = struct.Struct("<d")
SCHED_CHOICES = ("batch", "normal")


class CameraProcessError(RuntimeError):
    """The camera process did not come up; the message says why."""


class CameraProcess:
    """The simulator's side: start, feed the view, stop."""

    def __init__(self, config_path: str, node_name: str, sched: str = "batch") -> None:
        if sched not in SCHED_CHOICES:
            raise ValueError(f"camera scheduling must be one of {SCHED_CHOICES}, got {sched!r}")
        self.config_path, self.node_name, self.sched = config_path, node_name, sched
        self.exposed: List[str] = []
        self.proc: Optional[subprocess.Popen] = None  # type: ignore[type-arg]
        self._fd = os.memfd_create("telemoma-sim-view") if hasattr(os, "memfd_create") else -1
        if self._fd < 0:
            raise CameraProcessError("the camera process needs Linux (memfd_create)")
        os.ftruncate(self._fd, VIEW.size)
        self._view = mmap.mmap(self._fd, VIEW.size)
        self._next_check = 0.0
        self._reported = False

    def start(self, timeout: float = 60.0) -> None:
        import rospy

        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p),
                   ROS_NAMESPACE=rospy.get_namespace())
        rd, wr = os.pipe()
        cmd = [sys.executable, "-m", "telemoma.sim.camera_proc", "--config", self.config_path,
               "--name", self.node_name, "--view-fd", str(self._fd), "--ready-fd", str(wr), "--sched", self.sched]
        try:
            self.proc = subprocess.Popen(cmd, pass_fds=(self._fd, wr), env=env, stdin=subprocess.PIPE)
        finally:
            os.close(wr)
        ready: List[Any] = []
        with os.fdopen(rd, "rb") as f:
            reader = threading.Thread(target=lambda: ready.append(f.readline()), name="sim-cameras-ready",
                                      daemon=True)
            reader.start()
            reader.join(timeout)
        line = ready[0] if ready else b""
        try:
            msg = json.loads(line.decode("utf-8")) if line else {}
        except ValueError:
            msg = {}
        if "exposed" not in msg:
            code = self.proc.poll()
            self.stop()
            raise CameraProcessError(f"the camera process did not start within {timeout:.0f} s" if code is None
                                     else f"the camera process exited with code {code}; its error is above")
        self.exposed = list(msg["exposed"])
        log.info("sim cameras: process %d (%s scheduling) publishes %d topics", self.proc.pid, self.sched,
                 len(self.exposed))

    def set_view(self, yaw: float) -> None:
        """The base's yaw for the next frames (the simulator's tick); says once if the process died."""
        if self._fd < 0:
            return
        VIEW.pack_into(self._view, 0, yaw)
        now = time.monotonic()
        if now >= self._next_check and self.proc is not None:
            self._next_check = now + 1.0
            code = self.proc.poll()
            if code is not None and not self._reported:
                self._reported = True
                log.error("sim cameras: the camera process exited (code %s): no camera images from now on", code)

    def stop(self, timeout: float = 10.0) -> None:
        p = self.proc
        if p is not None and p.poll() is None:
            try:
                p.stdin.close()  # type: ignore[union-attr]  # EOF: the child stops its cameras and exits
                p.wait(timeout)
            except (OSError, subprocess.TimeoutExpired):
                p.kill()
                p.wait(timeout)
        if self._fd >= 0:
            self._view.close()
            os.close(self._fd)
            self._fd = -1


# --------------------------------------------------------------------------- the child process
def set_sched(sched: str) -> None:
    """This process's Linux scheduling class, for its threads so far and the ones they start: batch
    (SCHED_BATCH: never preempts a running thread on waking) or normal (SCHED_OTHER)."""
    policy = getattr(os, "SCHED_BATCH" if sched == "batch" else "SCHED_OTHER", None)
    if policy is None:
        return
    try:
        tids = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        tids = [0]
    for tid in tids:
        try:
            os.sched_setscheduler(tid, policy, os.sched_param(0))
        except ProcessLookupError:  # the thread has ended
            pass
        except OSError as exc:
            log.warning("scheduling class %s not set for thread %d (%s)", sched, tid, exc)


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m telemoma.sim.camera_proc",
                                description="the simulator's camera node (started by `telemoma sim --camera`)")
    p.add_argument("--config", required=True, help="the simulator's config file")
    p.add_argument("--name", required=True, help="ROS node name")
    p.add_argument("--view-fd", type=int, required=True, help="shared memory holding the base yaw (8 bytes)")
    p.add_argument("--ready-fd", type=int, required=True, help="a pipe: one JSON line once advertised")
    p.add_argument("--sched", choices=SCHED_CHOICES, default="batch")
    args = p.parse_args(argv)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group: the simulator stops us
    set_sched(args.sched)
    from ..rosnode import init_node
    from .config import load

    cfg = load(path=args.config)
    view = mmap.mmap(args.view_fd, VIEW.size)
    init_node(args.name, anonymous=False, disable_signals=True)
    from .camera import SyntheticCamera
    from .rgbd import RgbdCameras, robot_cameras

    camera = SyntheticCamera(cfg.camera) if cfg.camera is not None else None
    specs = list(robot_cameras(cfg.robot))
    rgbd = RgbdCameras(specs, lambda: VIEW.unpack_from(view, 0)[0]) if specs else None
    exposed: List[str] = list(camera.exposed) if camera is not None else []
    if rgbd is not None:
        if camera is not None and any(c.spec.color == cfg.camera.image + "/compressed" for c in rgbd.cameras):
            camera.compressed_pub = None  # the RGB-D camera publishes that topic
        exposed += rgbd.exposed
        rgbd.start()
    stop = threading.Event()

    def watch() -> None:  # the simulator closed our stdin, or died
        sys.stdin.buffer.read()
        stop.set()

    threading.Thread(target=watch, name="sim-cameras-watch", daemon=True).start()
    with os.fdopen(args.ready_fd, "w", encoding="utf-8") as ready:
        ready.write(json.dumps({"exposed": exposed}) + "\n")
    import rospy

    while not stop.is_set() and not rospy.is_shutdown():
        if camera is not None:
            camera.maybe_publish(rospy.get_time())
        stop.wait(0.01 if camera is not None else 0.5)
    if rgbd is not None:
        rgbd.stop()
    rospy.signal_shutdown("simulator stopped")
    time.sleep(0.05)
    return 0


if __name__ == "__main__":
    sys.exit(main())
