"""Robot-interface settings: per-robot defaults, overridden by the profile's `interface:` section
and then by keyword options, validated on load (unknown key, wrong type, value not allowed)."""

from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

from .base import RobotError

# Durations, rates, distances and efforts must be > 0.
_POSITIVE = ("_s", "_hz", "_m", "_rad", "_effort")

# key -> (default, allowed values or None)
Spec = Dict[str, Tuple[Any, Optional[Sequence[Any]]]]


def _type_ok(default: Any, value: Any) -> bool:
    if isinstance(default, bool):
        return isinstance(value, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if isinstance(default, int):
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, type(default))


def resolve(spec: Spec, interface: Mapping[str, Any], options: Mapping[str, Any], where: str) -> Dict[str, Any]:
    out = {k: d for k, (d, _) in spec.items()}
    for source, values in (("interface", interface), ("option", options)):
        for k, v in values.items():
            if k not in spec:
                raise RobotError(f"{where}: unknown {source} key {k!r}; allowed: {', '.join(sorted(spec))}")
            default, allowed = spec[k]
            if not _type_ok(default, v):
                raise RobotError(f"{where}: {source} {k!r} must be a {type(default).__name__}, got {v!r}")
            if allowed is not None and v not in allowed:
                raise RobotError(f"{where}: {source} {k!r} must be one of {list(allowed)}, got {v!r}")
            if isinstance(default, float):
                v = float(v)
                if k.endswith(_POSITIVE) and not v > 0:
                    raise RobotError(f"{where}: {source} {k!r} must be > 0, got {v!r}")
            out[k] = v
    return out
