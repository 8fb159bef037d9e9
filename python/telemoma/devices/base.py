"""The one small interface every human-interface device implements.

A device is a parser from its own signals (controller poses, key events, landmarks, ...) to parts of
the channel's action. It runs at its own rate (its own thread or callbacks) and hands each sample to
`emit`, which is thread-safe and validates. A device never talks to a robot.

Every device can also be fed from a recording: `RAW_TOPICS` names the ROS topics (relative, e.g.
"left/pose") and message types of its raw readings, and `handle_raw` parses one of them. Live
sources call `handle_raw` too, so a live session and its recording go through the same code.
"""

import abc
import logging
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Dict, FrozenSet, Mapping, Optional, Sequence, Tuple

from telemoma.errors import TelemomaError

from ..channel.schema import Observation, Sample
from ..config.params import ParamError, Schema, choice, flag, number, text

Emit = Callable[[Sample], None]
ObservationGetter = Callable[[], Optional[Observation]]


class DeviceError(TelemomaError, RuntimeError):
    """A device that cannot start or run; the message says what to do about it."""


class DeviceParamError(DeviceError, ParamError):
    """A device parameter that is unknown, of the wrong type or out of range. `keys` is its path in
    the device's config entry (("params", "gain")), so the caller can add the file:line."""

    def __init__(self, message: str, keys: Tuple[Any, ...] = ()) -> None:
        DeviceError.__init__(self, message)
        self.keys = tuple(keys)


# Params every device accepts for replaying a recording instead of reading its hardware (replay.py).
REPLAY_PARAMS = Schema(
    choice("source", "live", ("live", "bag"), help="live hardware, or a recorded raw stream"),
    text("bag", "", help="source: bag - the recording (a ROS 1 bag)"),
    text("topic_prefix", "", help="source: bag - namespace of the raw topics (default /telemoma/raw/<type>)"),
    number("rate", 1.0, above=0.0, hi=100.0, help="source: bag - playback speed (1 = as recorded)"),
    flag("loop", False, help="source: bag - start again at the end"),
)


@dataclass
class Probe:
    """Result of `Device.probe()`: is the hardware/runtime there, and what to do if not."""

    kind: str
    present: bool
    message: str


class Device(abc.ABC):
    kind: ClassVar[str] = ""
    drives: ClassVar[FrozenSet[str]] = frozenset()  # parts this device can drive
    RAW_TOPICS: ClassVar[Dict[str, str]] = {}  # relative topic -> ROS type, e.g. {"joy": "sensor_msgs/Joy"}
    PARAMS: ClassVar[Schema] = REPLAY_PARAMS  # every parameter the device takes (`telemoma devices --params`)

    def __init__(
        self,
        name: str,
        parts: Sequence[str],
        params: Mapping[str, Any],
        emit: Emit,
        observation: Optional[ObservationGetter] = None,
    ) -> None:
        self.name = name
        self.parts = frozenset(parts)
        self.params = dict(params)
        self._emit = emit
        self._observation = observation or (lambda: None)
        self.log = logging.getLogger(f"telemoma.device.{name}")

    def read_params(self, schema: Optional[Schema] = None) -> Dict[str, Any]:
        """The device's params validated against its declared schema (defaults filled in), or a
        DeviceParamError naming the key: unknown and misspelt keys, NaN and out-of-range are errors."""
        try:
            return (schema or self.PARAMS).validate(self.params, ("params",))
        except ParamError as exc:
            raise DeviceParamError(f"{self.kind} device: {exc} (device {self.name})", exc.keys) from exc

    def emit(self, sample: Sample) -> None:
        """Send one sample to the channel, but only for parts this device was assigned."""
        part = getattr(sample, "part", None)
        if part != "safety" and part not in self.parts:
            return
        self._emit(sample)

    def observation(self) -> Optional[Observation]:
        return self._observation()

    def toggled_opening(self, side: str, current: Optional[float]) -> float:
        """The gripper opening a toggle button asks for: close an open gripper, open a closed one.

        `current` is the opening this device last commanded; before its first command the robot's
        observed opening decides, and with no observation the gripper is taken to be open."""
        if current is None:
            obs = self.observation()
            st = obs.arms.get(side) if obs is not None else None
            current = st.gripper if st is not None else 1.0
        return 0.0 if current >= 0.5 else 1.0

    @abc.abstractmethod
    def start(self) -> None:
        """Open the hardware (or recording) and begin emitting. Raise DeviceError if it cannot."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Stop emitting and release the hardware; safe to call twice."""

    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        """Parse one raw reading (live or recorded). `stamp` is the channel clock (monotonic s)."""
        raise DeviceError(f"device {self.kind!r} has no recorded-stream parser")

    @classmethod
    def probe(cls) -> Probe:
        """Cheap check whether this device's hardware/runtime is present (for `telemoma devices`)."""
        return Probe(cls.kind, True, "no hardware needed")
