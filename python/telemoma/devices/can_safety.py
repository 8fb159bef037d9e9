"""CAN-bus safety hardware: an e-stop box, a deadman foot pedal, per-arm engage buttons.

    params:
      interface: socketcan       # any python-can interface ("virtual" in tests)
      channel: can0
      bitrate: 500000            # optional, for interfaces that set it
      deadman: true              # motion needs this device's deadman signal held
      on_malformed: ignore       # wrong DLC / bad checksum / bad counter: ignore (logged) or estop
      on_unknown_id: ignore      # ignore | log | estop (estop only on a bus dedicated to safety)
      rate_hz: 50                # supervision and signal rate
      layout: path.yaml          # the frames below in their own file (or inline `frames:`)
      frames:
        - name: estop_box
          id: 0x101
          dlc: 2
          timeout: 0.1           # s: silent longer than this -> e-stop latched, as if pressed
          signals:
            estop: {byte: 0, bit: 0, active_low: true}   # a cut wire reads as pressed
            reset: {byte: 0, bit: 1}
          counter: {byte: 1, bit: 0, length: 4}         # must count up by one per frame
          checksum: {byte: 1, kind: xor8}               # optional: xor8 or sum8 of the other bytes
        - name: pedal
          id: 0x102
          dlc: 1
          timeout: 0.1
          signals: {deadman: {byte: 0, bit: 0}, left_engage: {byte: 0, bit: 1}, mode: {byte: 0, bit: 4, length: 2}}

Signals: estop, reset (rising edge releases the channel's latch), deadman, left_engage,
right_engage, mode (an integer). The channel gates all motion on the deadman, and each arm on its
engage button where the layout has one (held = that arm may move; a silent frame = released);
mode is decoded and exposed in `state`.

Raw stream: `frames` (std_msgs/String), one frame per message in candump form `101#0103`.
"""

import math
import os
import threading
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from .. import clock as _clock
from ..channel.schema import SafetySignal, now
from ..config.params import Schema, anything, choice, flag, integer, number, text
from .base import REPLAY_PARAMS, Device, DeviceError, DeviceParamError, Probe
from .can_layout import (  # noqa: F401 - the layout API is part of this device's
    CHECKSUMS,
    SIGNALS,
    BitField,
    FrameSpec,
    checksum,
    format_frame,
    layout_path,
    load_layout,
    parse_frame_text,
    parse_frames,
)
from .worker import Retry, Worker

PARAMS = Schema(
    text("interface", "socketcan", help="any python-can interface (virtual in tests)"),
    text("channel", "can0", help="the bus"),
    integer("bitrate", None, 1000, 10_000_000, optional=True, help="for interfaces that set it"),
    flag("deadman", False, help="motion needs this device's deadman signal held"),
    choice("on_malformed", "ignore", ("ignore", "estop"), help="wrong DLC / checksum / counter: ignore or e-stop"),
    choice("on_unknown_id", "ignore", ("ignore", "log", "estop"), help="frames with other ids"),
    number("rate_hz", 50.0, 5.0, 1000.0, help="supervision and signal rate"),
    number("reconnect_s", 1.0, 0.05, 60.0, help="s between attempts to reopen a failed bus"),
    text("layout", None, check=load_layout, help="the frame layout in its own file (path or name in configs/devices/)"),
    anything("frames", None, check=lambda v: parse_frames(v, ""), help="or the frame layout inline"),
) + REPLAY_PARAMS

BUS_ERROR_LOG_PERIOD_S = 10.0


@dataclass
class _FrameState:
    last_ok: Optional[float] = None
    counter: Optional[int] = None
    values: Dict[str, int] = field(default_factory=dict)


class CanSafetyDevice(Device):
    kind = "can"
    RAW_TOPICS = {"frames": "std_msgs/String"}
    PARAMS = PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.read_params()
        where = f"can device {self.name}"
        if p["layout"] is not None and p["frames"] is not None:
            raise DeviceParamError(f"device {self.name}: params: give layout or frames, not both", ("params", "frames"))
        frames = p["layout"] if p["layout"] is not None else p["frames"]
        if frames is None:
            raise DeviceParamError(f"device {self.name}: params.frames: a frame layout is needed (frames or layout)",
                                   ("params",))
        self.frames: List[FrameSpec] = frames
        self.by_id: Dict[Tuple[int, bool], FrameSpec] = {(f.id, f.extended): f for f in self.frames}
        self.interface = p["interface"]
        self.channel = p["channel"]
        self.bitrate = p["bitrate"]
        self.require_deadman = p["deadman"]
        self.on_malformed = p["on_malformed"]
        self.on_unknown_id = p["on_unknown_id"]
        self.rate = p["rate_hz"]
        self.reconnect_s = p["reconnect_s"]
        has = {s for f in self.frames for s in f.signals}
        if self.require_deadman and "deadman" not in has:
            raise DeviceParamError(f"{where}: deadman: true needs a frame with a 'deadman' signal",
                                   ("params", "deadman"))
        if "estop" not in has and not any(f.timeout for f in self.frames):
            raise DeviceParamError(f"{where}: no 'estop' signal and no supervised frame (timeout): nothing to do",
                                   ("params",))
        self._fs: Dict[str, _FrameState] = {f.name: _FrameState() for f in self.frames}
        self._lock = threading.Lock()
        self._started_at: Optional[float] = None
        self._bus: Any = None
        self._bus_ok = False
        self._live = False  # reading a real bus (start()), not a recording
        self._fault_estop = False  # a malformed frame under on_malformed: estop, until the next good frame
        self._silent: List[str] = []
        self._logged_ids: set = set()
        self.worker = Worker(f"can-{self.name}", self.log)
        self.counts = {"frames": 0, "malformed": 0, "unknown": 0, "latched": 0, "bus_errors": 0}
        self._bus_errors_logged = (-math.inf, 0)  # (when, count then): bus errors are logged rate-limited
        self.last_signal: Optional[SafetySignal] = None

    # ------------------------------------------------------------------ decoding
    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        if topic != "frames":
            raise DeviceError(f"can: unknown raw topic {topic!r}")
        try:
            fid, ext, data = parse_frame_text(getattr(msg, "data", msg))
        except ValueError as exc:
            self._malformed(None, str(exc), stamp)
            return
        if self._started_at is None:
            self._started_at = stamp
        self.frame(fid, ext, data, stamp)
        self._ensure_ticker()

    def frame(self, fid: int, extended: bool, data: bytes, t: float) -> None:
        """One received frame at time t (channel clock)."""
        spec = self.by_id.get((fid, extended))
        if spec is None:
            self.counts["unknown"] += 1
            if self.on_unknown_id != "ignore" and fid not in self._logged_ids:
                self._logged_ids.add(fid)
                self.log.warning("can %s: frame with unknown id 0x%X ignored", self.name, fid)
            if self.on_unknown_id == "estop":
                self._latch_fault(f"unknown id 0x{fid:X}", t)
            return
        if len(data) != spec.dlc:
            self._malformed(spec, f"DLC {len(data)}, expected {spec.dlc}", t)
            return
        if spec.checksum is not None:
            byte, kind = spec.checksum
            want = checksum(data, byte, kind)
            if data[byte] != want:
                self._malformed(spec, f"{kind} checksum 0x{data[byte]:02X}, expected 0x{want:02X}", t)
                return
        st = self._fs[spec.name]
        with self._lock:
            if spec.counter is not None:
                c = spec.counter.read(data)
                stale = st.last_ok is None or (spec.timeout is not None and t - st.last_ok > spec.timeout)
                if st.counter is not None and not stale and c != (st.counter + 1) % (1 << spec.counter.length):
                    bad = f"counter {c} after {st.counter}"
                    st.counter = c  # resynchronise, but do not trust this frame
                else:
                    st.counter, bad = c, ""
            else:
                bad = ""
        if bad:
            self._malformed(spec, bad, t)
            return
        values = {s: b.read(data) for s, b in spec.signals.items()}
        with self._lock:
            prev = st.values
            st.values, st.last_ok = values, t
            self.counts["frames"] += 1
            self._fault_estop = False
        reset_edge = bool(values.get("reset")) and not prev.get("reset")
        for s in ("left_engage", "right_engage", "mode"):
            if s in values and values[s] != prev.get(s):
                self.log.info("can %s: %s = %d", self.name, s, values[s])
        if values.get("estop") and not prev.get("estop"):
            self.log.error("can %s: EMERGENCY STOP pressed on %s", self.name, spec.name)
        self.supervise(t, reset=reset_edge)

    def _malformed(self, spec: Optional[FrameSpec], why: str, t: float) -> None:
        self.counts["malformed"] += 1
        self.log.warning("can %s: malformed frame%s ignored: %s", self.name,
                         f" {spec.name} (0x{spec.id:X})" if spec else "", why)
        if self.on_malformed == "estop":
            self._latch_fault(why, t)

    def _latch_fault(self, why: str, t: float) -> None:
        with self._lock:
            self._fault_estop = True
        self.log.error("can %s: e-stop latched: %s", self.name, why)
        self.supervise(t)

    # ------------------------------------------------------------------ supervision
    def state(self) -> Dict[str, int]:
        """Newest value of every decoded signal (estop/deadman as seen on the bus)."""
        with self._lock:
            out: Dict[str, int] = {}
            for st in self._fs.values():
                out.update(st.values)
            return out

    def silent_frames(self, t: float) -> List[str]:
        started = self._started_at if self._started_at is not None else t
        out = []
        for f in self.frames:
            if f.timeout is None:
                continue
            last = self._fs[f.name].last_ok
            if (last if last is not None else started) < t - f.timeout:
                out.append(f.name)
        return out

    def supervise(self, t: Optional[float] = None, reset: bool = False) -> SafetySignal:
        """Emit the current safety state: e-stop if pressed, silent, faulted or the bus is down."""
        t = now() if t is None else t
        silent = self.silent_frames(t)
        with self._lock:
            values = [st.values for st in self._fs.values()]
            fault = self._fault_estop
        pressed = any(v.get("estop") for v in values)
        dead = [v["deadman"] for v in values if "deadman" in v]
        deadman_frames = [f.name for f in self.frames if "deadman" in f.signals]
        deadman: Optional[bool] = None
        if deadman_frames:
            deadman = bool(dead) and len(dead) == len(deadman_frames) and all(dead) \
                and not any(n in silent for n in deadman_frames)
        estop = pressed or bool(silent) or fault or (self._live and not self._bus_ok)
        if silent != self._silent:
            if silent:
                self.log.error("can %s: no frame from %s within its timeout: e-stop latched", self.name,
                               ", ".join(silent))
                self.counts["latched"] += 1
            else:
                self.log.warning("can %s: all safety frames are back; reset the e-stop to move", self.name)
            self._silent = silent
        gated = tuple(side for side in ("left", "right")
                      if any(f"{side}_engage" in f.signals for f in self.frames))
        enabled = tuple(side for side in gated
                        if any(v.get(f"{side}_engage") for v in values) and not silent)
        sig = SafetySignal(source=self.name, estop=estop, reset=reset and not estop, deadman=deadman,
                           arms_enabled=enabled if gated else None, gated_arms=gated, stamp=t)
        self.last_signal = sig
        self.emit(sig)
        return sig

    # ------------------------------------------------------------------ bus
    def _open_bus(self) -> Any:
        import can  # python-can, imported here to keep device import light

        kw: Dict[str, Any] = {"interface": self.interface, "channel": self.channel}
        if self.bitrate:
            kw["bitrate"] = int(self.bitrate)
        if self.on_unknown_id == "ignore":  # let the kernel drop the rest of a busy robot bus
            kw["can_filters"] = [{"can_id": f.id, "can_mask": 0x1FFFFFFF if f.extended else 0x7FF,
                                  "extended": f.extended} for f in self.frames]
        try:
            return can.Bus(**kw)
        except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as exc:
            hint = ""
            if self.interface == "socketcan":
                hint = (f"; is {self.channel} up? (`ip link set {self.channel} up type can bitrate "
                        f"{self.bitrate or 500000}`)")
            raise DeviceError(f"can {self.name}: cannot open {self.interface} channel {self.channel}: {exc}{hint}") \
                from exc

    def start(self) -> None:
        self._bus = self._open_bus()
        self._bus_ok = self._live = True
        self._started_at = now()
        self.worker.reset()
        self.worker.start(self._run)
        self.log.info("can %s: supervising %s on %s/%s", self.name, ", ".join(f.name for f in self.frames),
                      self.interface, self.channel)

    def _run(self) -> None:
        import can

        period = 1.0 / self.rate
        next_sup = now()
        retry = Retry(self.reconnect_s)
        while not self.worker.stopping:
            t = now()
            if not self._bus_ok:
                if retry.due(t):
                    try:
                        self._bus = self._open_bus()
                        self._bus_ok = True
                        self.log.warning("can %s: bus reopened; reset the e-stop to move", self.name)
                    except DeviceError as exc:
                        self.log.debug("%s", exc)
                self.worker.wait(min(period, retry.wait_s(now())))
            else:
                try:
                    msg = self._bus.recv(timeout=max(0.0, min(period, next_sup - t)))
                except (can.CanError, OSError, ValueError) as exc:
                    self.log.error("can %s: bus failed (%s): e-stop latched; retrying every %.1f s",
                                   self.name, exc, self.reconnect_s)
                    self._close_bus()
                    retry = Retry(self.reconnect_s)  # the first reopen attempt is right away
                    msg = None
                if msg is not None:
                    self._receive(msg)
            if now() >= next_sup:
                next_sup = now() + period
                try:
                    self.supervise()
                except Exception:  # supervision must keep running
                    self.log.exception("can %s: supervision failed", self.name)

    def _receive(self, msg: Any) -> None:
        if msg.is_error_frame:
            self._bus_error(msg.arbitration_id)
            return
        if msg.is_remote_frame:
            return
        try:
            self.frame(msg.arbitration_id, bool(msg.is_extended_id), bytes(msg.data[:msg.dlc]), now())
        except Exception:  # one bad frame must not stop supervision
            self.log.exception("can %s: frame 0x%X failed to decode", self.name, msg.arbitration_id)

    def _bus_error(self, code: int) -> None:
        """Count a bus-error frame; log the first and then at most one summary per BUS_ERROR_LOG_PERIOD_S."""
        self.counts["bus_errors"] += 1
        t = now()
        last, seen = self._bus_errors_logged
        if t - last >= BUS_ERROR_LOG_PERIOD_S:
            self._bus_errors_logged = (t, self.counts["bus_errors"])
            more = self.counts["bus_errors"] - seen - 1
            self.log.warning("can %s: bus error frame (0x%X)%s", self.name, code,
                             f"; {more} more since the last report" if more > 0 else "")

    def _close_bus(self) -> None:
        self._bus_ok = False
        bus, self._bus = self._bus, None
        if bus is not None:
            try:
                bus.shutdown()
            except Exception:  # closing a dead bus may fail in many ways; it is gone either way
                pass

    def _ensure_ticker(self) -> None:
        """Replay: supervise at rate_hz between recorded frames, so a silent recording latches. On a
        virtual clock (offline replay) the supervision is scheduled on that clock, not on a thread
        that sleeps in wall time, so the replay does not depend on the machine's speed."""
        clk = _clock.current()
        if getattr(clk, "virtual", False):
            if not self._virtual_ticker:
                self._virtual_ticker = True
                self._virtual_tick(clk, clk.now())
        elif not self.worker.running and not self.worker.stopping:
            self.worker.start(lambda: self.worker.every(self.rate, self.supervise))

    _virtual_ticker = False

    def _virtual_tick(self, clk: Any, t: float) -> None:
        if not self._virtual_ticker:  # stopped
            return
        self.supervise(t)
        nxt = t + 1.0 / self.rate
        clk.call_at(nxt, lambda: self._virtual_tick(clk, nxt))

    def stop(self) -> None:
        self._virtual_ticker = False
        self.worker.stop()
        self._close_bus()

    @classmethod
    def probe(cls) -> Probe:
        try:
            import can  # noqa: F401
        except ImportError as exc:
            return Probe(cls.kind, False, f"python-can is not installed ({exc}); pip install python-can")
        ifaces = []
        try:
            for n in sorted(os.listdir("/sys/class/net")):
                with open(f"/sys/class/net/{n}/type") as fh:
                    if fh.read().strip() == "280":  # ARPHRD_CAN
                        ifaces.append(n)
        except OSError:
            pass
        if ifaces:
            return Probe(cls.kind, True, f"SocketCAN interfaces: {', '.join(ifaces)}")
        return Probe(cls.kind, False, "python-can installed; no SocketCAN interface (none in /sys/class/net); "
                     "other python-can interfaces can be set in params")
