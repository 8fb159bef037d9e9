"""Robot-interface settings: per-robot defaults, overridden by the profile's `interface:` section
and then by keyword options, validated on load by the one parameter schema (unknown key, wrong
type, NaN/inf, value not allowed); an error in the profile names its file and line."""

import difflib
import os
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

from ..config import ConfigError, load_yaml
from ..config.params import Param, ParamError, Schema, choice, flag, integer, number, text
from .base import RobotError

# Durations, rates, distances and efforts must be > 0.
_POSITIVE = ("_s", "_hz", "_m", "_rad", "_effort")

# key -> (default, allowed values or None): each robot module declares its options once.
Spec = Dict[str, Tuple[Any, Optional[Sequence[Any]]]]


def _param(name: str, default: Any, allowed: Optional[Sequence[Any]]) -> Param:
    if allowed is not None:
        return choice(name, default, allowed)
    if isinstance(default, bool):
        return flag(name, default)
    if isinstance(default, int):
        return integer(name, default)
    if isinstance(default, float):
        return number(name, default, above=0.0 if name.endswith(_POSITIVE) else None)
    return text(name, default)


def spec_schema(spec: Spec) -> Schema:
    """The parameter schema a robot module's SPEC declares."""
    return Schema(*(_param(k, d, allowed) for k, (d, allowed) in spec.items()))


def _located(where: str, exc: ParamError) -> str:
    """`where` (a profile path) with the line of the offending interface key, when it has one."""
    if exc.keys and exc.keys[0] == "interface" and os.path.isfile(where):
        try:
            return load_yaml(where).where(*exc.keys)
        except ConfigError:
            pass
    return where


def _message(spec: Spec, source: str, values: Mapping[str, Any], exc: ParamError) -> str:
    """The error in the words robot options always used ("unknown option key 'x'", "must be > 0")."""
    k = exc.keys[1] if len(exc.keys) > 1 else ""
    if exc.problem == "unknown":
        close = difflib.get_close_matches(str(k), list(spec), 1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return f"unknown {source} key {k!r}{hint}; allowed: {', '.join(sorted(spec))}"
    default, allowed = spec[k]
    v = values[k]
    if allowed is not None:
        return f"{source} {k!r} must be one of {list(allowed)}, got {v!r}"
    if exc.problem == "type":
        return f"{source} {k!r} must be a {type(default).__name__}, got {v!r}"
    if exc.problem == "finite":
        return f"{source} {k!r} must be a finite number, got {v!r}"
    return f"{source} {k!r} must be > 0, got {v!r}"


def resolve(spec: Spec, interface: Mapping[str, Any], options: Mapping[str, Any], where: str) -> Dict[str, Any]:
    schema = spec_schema(spec)
    out: Dict[str, Any] = {}
    for source, values in (("interface", interface), ("option", options)):
        try:
            checked = schema.validate(values, (source,))
        except ParamError as exc:
            raise RobotError(f"{_located(where, exc)}: {_message(spec, source, values, exc)}") from exc
        out.update(checked if source == "interface" else {k: checked[k] for k in values})
    return out
