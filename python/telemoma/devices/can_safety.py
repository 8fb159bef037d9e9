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
from typing import Any, Callable, Dict, List, Optional, Tuple

from ..channel.schema import SafetySignal, now
from ..config import ConfigError, load_yaml
from ..paths import configs_dir
from .base import Device, DeviceError, Probe

SIGNALS = ("estop", "reset", "deadman", "left_engage", "right_engage", "mode")
CHECKSUMS = ("xor8", "sum8")


@dataclass(frozen=True)
class BitField:
    byte: int
    bit: int = 0
    length: int = 1
    active_low: bool = False

    def read(self, data: bytes) -> int:
        v = (data[self.byte] >> self.bit) & ((1 << self.length) - 1)
        return (v ^ 1) if (self.active_low and self.length == 1) else v


@dataclass(frozen=True)
class FrameSpec:
    name: str
    id: int
    dlc: int
    extended: bool
    timeout: Optional[float]
    signals: Dict[str, BitField]
    counter: Optional[BitField] = None
    checksum: Optional[Tuple[int, str]] = None  # (byte, kind)


# ---------------------------------------------------------------------------------- layout


def _int(where: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ConfigError(f"{where}: expected an integer in [{lo}, {hi}], got {v!r}")
    return v


def _field(where: str, d: Any, dlc: int) -> BitField:
    if not isinstance(d, dict):
        raise ConfigError(f"{where}: expected a mapping {{byte, bit, length, active_low}}, got {d!r}")
    for k in d:
        if k not in ("byte", "bit", "length", "active_low"):
            raise ConfigError(f"{where}: unknown key {k!r}; allowed: byte, bit, length, active_low")
    byte = _int(f"{where}.byte", d.get("byte"), 0, dlc - 1)
    bit = _int(f"{where}.bit", d.get("bit", 0), 0, 7)
    length = _int(f"{where}.length", d.get("length", 1), 1, 8 - bit)
    low = d.get("active_low", False)
    if not isinstance(low, bool):
        raise ConfigError(f"{where}.active_low: expected true or false, got {low!r}")
    return BitField(byte, bit, length, low)


def _seconds(where: str, params: Dict[str, Any], key: str, default: float, lo: float, hi: float) -> float:
    """A finite number of seconds in [lo, hi] (NaN would never retry, 0 would spin)."""
    v = params.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
        raise DeviceError(f"{where}: {key} must be a number of seconds in [{lo}, {hi}], got {v!r}")
    return float(v)


BUS_ERROR_LOG_PERIOD_S = 10.0


def parse_frames(frames: Any, where: str, where_frame: Optional[Callable[[int], str]] = None) -> List[FrameSpec]:
    """Validate a frame layout (a list of frame mappings); errors name the field (and file:line)."""
    if not isinstance(frames, list) or not frames:
        raise ConfigError(f"{where}: frames: expected a non-empty list of frame layouts")
    out: List[FrameSpec] = []
    ids: Dict[Tuple[int, bool], str] = {}
    allowed = ("name", "id", "dlc", "extended", "timeout", "signals", "counter", "checksum")
    for i, f in enumerate(frames):
        w = f"{where_frame(i) if where_frame else where}: frames[{i}]"
        if not isinstance(f, dict):
            raise ConfigError(f"{w}: expected a mapping")
        for k in f:
            if k not in allowed:
                raise ConfigError(f"{w}: unknown key {k!r}; allowed: {', '.join(allowed)}")
        name = str(f.get("name", f"frame{i}"))
        ext = f.get("extended", False)
        if not isinstance(ext, bool):
            raise ConfigError(f"{w}.extended: expected true or false")
        fid = _int(f"{w}.id", f.get("id"), 0, 0x1FFFFFFF if ext else 0x7FF)
        if (fid, ext) in ids:
            raise ConfigError(f"{w}.id: 0x{fid:X} is already used by frame {ids[(fid, ext)]!r}")
        ids[(fid, ext)] = name
        dlc = _int(f"{w}.dlc", f.get("dlc"), 1, 8)
        timeout = f.get("timeout")
        if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                    or not math.isfinite(timeout) or not 0.005 <= timeout <= 10.0):
            raise ConfigError(f"{w}.timeout: expected seconds in [0.005, 10], got {timeout!r}")
        sigs = f.get("signals", {})
        if not isinstance(sigs, dict) or not sigs:
            raise ConfigError(f"{w}.signals: expected a non-empty mapping of signal -> bit field")
        signals: Dict[str, BitField] = {}
        for s, d in sigs.items():
            if s not in SIGNALS:
                raise ConfigError(f"{w}.signals: unknown signal {s!r}; known: {', '.join(SIGNALS)}")
            signals[s] = _field(f"{w}.signals.{s}", d, dlc)
            if s != "mode" and signals[s].length != 1:
                raise ConfigError(f"{w}.signals.{s}: a boolean signal has length 1")
        counter = _field(f"{w}.counter", f["counter"], dlc) if "counter" in f else None
        checksum = None
        if "checksum" in f:
            c = f["checksum"]
            if not isinstance(c, dict) or c.get("kind") not in CHECKSUMS:
                raise ConfigError(f"{w}.checksum: expected {{byte: N, kind: {' | '.join(CHECKSUMS)}}}, got {c!r}")
            checksum = (_int(f"{w}.checksum.byte", c.get("byte"), 0, dlc - 1), str(c["kind"]))
        out.append(FrameSpec(name, fid, dlc, ext, None if timeout is None else float(timeout), signals,
                             counter, checksum))
    return out


def layout_path(name: str) -> str:
    """A layout given by path, or by file name in configs/devices/ (like can_safety_layout.yaml)."""
    if os.path.isabs(name) or os.path.exists(name):
        return name
    cand = os.path.join(configs_dir(), "devices", name if name.endswith(".yaml") else name + ".yaml")
    return cand if os.path.exists(cand) else name


def checksum(data: bytes, skip: int, kind: str) -> int:
    """xor8 / sum8 of all bytes but the checksum byte itself."""
    acc = 0
    for i, b in enumerate(data):
        if i != skip:
            acc = (acc ^ b) if kind == "xor8" else (acc + b) & 0xFF
    return acc


# ---------------------------------------------------------------------------------- frames


def format_frame(fid: int, data: bytes, extended: bool = False) -> str:
    """candump form: 3 hex digits for standard ids, 8 for extended."""
    return (f"{fid:08X}" if extended else f"{fid:03X}") + "#" + data.hex().upper()


def parse_frame_text(text: str) -> Tuple[int, bool, bytes]:
    """(id, extended, data) from `101#0103`; ValueError on anything else."""
    if not isinstance(text, str) or len(text) > 64 or text.count("#") != 1:
        raise ValueError(f"not a frame in candump form: {text!r}")
    ids, _, hexdata = text.partition("#")
    if len(ids) not in (3, 8) or len(hexdata) % 2 or len(hexdata) > 16:
        raise ValueError(f"not a frame in candump form: {text!r}")
    return int(ids, 16), len(ids) == 8, bytes.fromhex(hexdata)


@dataclass
class _FrameState:
    last_ok: Optional[float] = None
    counter: Optional[int] = None
    values: Dict[str, int] = field(default_factory=dict)


class CanSafetyDevice(Device):
    kind = "can"
    RAW_TOPICS = {"frames": "std_msgs/String"}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.params
        where = f"can device {self.name}"
        try:
            if "layout" in p:
                y = load_yaml(layout_path(str(p["layout"])))
                frames = y.data.get("frames") if isinstance(y.data, dict) else None
                self.frames = parse_frames(frames, y.where("frames"), lambda i: y.where("frames", i))
            else:
                self.frames = parse_frames(p.get("frames"), where)
        except ConfigError as exc:
            raise DeviceError(str(exc)) from exc
        self.by_id: Dict[Tuple[int, bool], FrameSpec] = {(f.id, f.extended): f for f in self.frames}
        self.interface = str(p.get("interface", "socketcan"))
        self.channel = str(p.get("channel", "can0"))
        self.bitrate = p.get("bitrate")
        self.require_deadman = bool(p.get("deadman", False))
        self.on_malformed = str(p.get("on_malformed", "ignore"))
        self.on_unknown_id = str(p.get("on_unknown_id", "ignore"))
        if self.on_malformed not in ("ignore", "estop"):
            raise DeviceError(f"{where}: on_malformed must be ignore or estop, got {self.on_malformed!r}")
        if self.on_unknown_id not in ("ignore", "log", "estop"):
            raise DeviceError(f"{where}: on_unknown_id must be ignore, log or estop, got {self.on_unknown_id!r}")
        self.rate = float(p.get("rate_hz", 50.0))
        if not 5.0 <= self.rate <= 1000.0:
            raise DeviceError(f"{where}: rate_hz must be in [5, 1000], got {self.rate}")
        self.reconnect_s = _seconds(where, p, "reconnect_s", 1.0, 0.05, 3600.0)
        has = {s for f in self.frames for s in f.signals}
        if self.require_deadman and "deadman" not in has:
            raise DeviceError(f"{where}: deadman: true needs a frame with a 'deadman' signal")
        if "estop" not in has and not any(f.timeout for f in self.frames):
            raise DeviceError(f"{where}: no 'estop' signal and no supervised frame (timeout): nothing to do")
        self._fs: Dict[str, _FrameState] = {f.name: _FrameState() for f in self.frames}
        self._lock = threading.Lock()
        self._started_at: Optional[float] = None
        self._bus: Any = None
        self._bus_ok = False
        self._live = False  # reading a real bus (start()), not a recording
        self._fault_estop = False  # a malformed frame under on_malformed: estop, until the next good frame
        self._silent: List[str] = []
        self._logged_ids: set = set()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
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
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"can-{self.name}", daemon=True)
        self._thread.start()
        self.log.info("can %s: supervising %s on %s/%s", self.name, ", ".join(f.name for f in self.frames),
                      self.interface, self.channel)

    def _run(self) -> None:
        import can

        period = 1.0 / self.rate
        next_sup = now()
        next_retry = 0.0
        while not self._stop.is_set():
            t = now()
            if not self._bus_ok:
                if t >= next_retry:
                    next_retry = t + self.reconnect_s
                    try:
                        self._bus = self._open_bus()
                        self._bus_ok = True
                        self.log.warning("can %s: bus reopened; reset the e-stop to move", self.name)
                    except DeviceError as exc:
                        self.log.debug("%s", exc)
                self._stop.wait(min(period, max(0.0, next_retry - now())))
            else:
                try:
                    msg = self._bus.recv(timeout=max(0.0, min(period, next_sup - t)))
                except (can.CanError, OSError, ValueError) as exc:
                    self.log.error("can %s: bus failed (%s): e-stop latched; retrying every %.1f s",
                                   self.name, exc, self.reconnect_s)
                    self._close_bus()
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
        """Replay: supervise at rate_hz between recorded frames, so a silent recording latches."""
        if self._thread is None and not self._stop.is_set():
            self._thread = threading.Thread(target=self._tick, name=f"can-sup-{self.name}", daemon=True)
            self._thread.start()

    def _tick(self) -> None:
        while not self._stop.wait(1.0 / self.rate):
            self.supervise()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._thread = None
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
