"""Devices built from an assignment, with their parameter errors at the config's file:line.

`telemoma teleop` builds them to run; `telemoma teleop --check` builds them too (no hardware is
opened before `start()`), so the check runs every device's own validation - the declared schema
and the device's cross-checks - and reports what it finds with the file and line of the value.
"""

from typing import Callable, Collection, Dict, List, Optional

from ..channel.assignment import Assignment, DeviceSpec
from ..channel.schema import Observation, Sample
from ..config import ConfigError
from .base import Device, DeviceError, DeviceParamError
from .registry import device_class


def located(spec: DeviceSpec, exc: Exception) -> str:
    """A device error with the file:line of the value it is about (or of the device entry)."""
    keys = exc.keys if isinstance(exc, DeviceParamError) else ()
    return f"{spec.where_of(*keys)}: {exc}"


def build_device(spec: DeviceSpec, parts: Collection[str], emit: Callable[[Sample], None],
                 observation: Optional[Callable[[], Optional[Observation]]] = None) -> Device:
    """One device of an assignment; a ConfigError (bad params) or DeviceError naming the file and line."""
    cls = device_class(spec.kind)
    try:
        return cls(spec.name, list(parts), spec.params, emit, observation)
    except (DeviceParamError, ConfigError) as exc:  # a bad value in the config
        raise ConfigError(located(spec, exc)) from exc
    except DeviceError as exc:  # e.g. a phone given two arms: still said at the device's entry
        raise DeviceError(located(spec, exc)) from exc


def build_devices(assignment: Assignment, have: Collection[str], emit: Callable[[Sample], None],
                  observation: Optional[Callable[[], Optional[Observation]]] = None) -> Dict[str, Device]:
    """Every device of `assignment`, each given the parts it drives that the robot has (`have`)."""
    return {name: build_device(spec, [p for p in spec.parts if p in have], emit, observation)
            for name, spec in assignment.devices.items()}


def check_devices(assignment: Assignment, have: Collection[str]) -> List[str]:
    """The parameter errors of every device (file:line: message), without starting any."""
    errors: List[str] = []
    for spec in assignment.devices.values():
        try:
            build_device(spec, [p for p in spec.parts if p in have], lambda s: None)
        except (ConfigError, DeviceError) as exc:
            errors.append(str(exc))
    return errors
