"""Robot-interface settings: per-robot defaults, overridden by the profile's `interface:` section
and then by keyword options, validated on load by the one parameter schema (unknown key, wrong
type, NaN/inf, value not allowed); an error in the profile names its file and line."""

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


def resolve(spec: Spec, interface: Mapping[str, Any], options: Mapping[str, Any], where: str) -> Dict[str, Any]:
    schema = spec_schema(spec)
    try:
        out = schema.validate(interface, ("interface",))
        given = schema.validate(options, ("option",))
    except ParamError as exc:
        raise RobotError(f"{_located(where, exc)}: {exc}") from exc
    out.update({k: given[k] for k in options})
    return out
