"""One parameter schema: devices, robot profiles and options, and the simulator declare their
parameters once (name, type, range, default, help) and one validator checks them all.

    SCHEMA = Schema(
        number("rate_hz", 50.0, lo=1, hi=1000, help="command rate (Hz)"),
        choice("layout", "auto", ("auto", "vive", "quest"), help="controller layout"),
    )
    values = SCHEMA.validate(params, ("params",))   # every key, defaults filled in

or, for a frozen dataclass, field metadata from `param()` and `build(cls, values, path)`.

The rules are the same everywhere: an unknown (misspelt) key is an error that names the closest
known one; numbers must be finite (NaN and inf are refused) and inside their range; bools are not
numbers. A `ParamError` carries the key path of the offending value, so the caller that knows
where the mapping came from (a YAML file) can put `file:line` in front of it.
"""

import dataclasses
import difflib
import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from .yamlfile import ConfigError

Path = Tuple[Any, ...]


class ParamError(ConfigError):
    """A parameter that is unknown, of the wrong type or out of range; `keys` is its path and
    `problem` what is wrong (unknown, type, finite, range, rule, check), for callers that word it."""

    def __init__(self, message: str, keys: Path = (), problem: str = "") -> None:
        super().__init__(message)
        self.keys = tuple(keys)
        self.problem = problem


def dotted(path: Iterable[Any]) -> str:
    """("limits", "base_max_vel", 0) -> "limits.base_max_vel[0]"."""
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else ("." if out else "") + str(k)
    return out


def is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    help: str = ""
    type: str = "any"  # bool | int | float | str | choice | vector | list | section | mapping | any
    lo: Optional[float] = None
    hi: Optional[float] = None
    lo_open: bool = False  # lo itself is not allowed ("> lo")
    hi_open: bool = False
    choices: Tuple[Any, ...] = ()  # choice: the allowed values; list: the allowed items
    size: Optional[int] = None  # vector: how many numbers
    schema: Optional["Schema"] = None  # section: the nested schema
    cls: Optional[type] = None  # section: the dataclass it builds
    check: Optional[Callable[[Any], Any]] = None  # extra check/conversion; raises ValueError(why)
    optional: bool = False  # null is allowed (= not set)

    def range_text(self) -> str:
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            return f"in {'(' if self.lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if self.hi_open else ']'}"
        if lo is not None:
            return f"{'>' if self.lo_open else '>='} {_fmt(lo)}"
        if hi is not None:
            return f"{'<' if self.hi_open else '<='} {_fmt(hi)}"
        return ""

    def describe(self, finite: bool = False) -> str:
        rng = (" " + self.range_text()) if self.range_text() else ""
        fin = "finite " if finite else ""
        t = self.type
        if t == "bool":
            return "true or false"
        if t == "int":
            return f"a {fin}integer{rng}".replace("a integer", "an integer")
        if t == "float":
            return f"a {fin}number{rng}"
        if t == "str":
            return "a string"
        if t == "choice":
            shown = [("true" if c else "false") if isinstance(c, bool) else str(c) for c in self.choices]
            return "one of " + ", ".join(dict.fromkeys(shown))
        if t == "vector":
            n = f"{self.size} " if self.size else ""
            return f"a list of {n}{fin}numbers{rng}"
        if t == "list":
            return "a list of " + ", ".join(str(c) for c in self.choices) if self.choices else "a list"
        if t in ("section", "mapping"):
            return "a mapping"
        return "a value"

    def _in_range(self, x: float) -> bool:
        if self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo)):
            return False
        return not (self.hi is not None and (x > self.hi or (self.hi_open and x == self.hi)))

    def convert(self, v: Any, path: Path) -> Any:
        """The validated value (converted: floats, tuples, dataclasses) or ParamError."""
        if v is None and self.optional:
            return None
        t = self.type

        def bad(finite: bool = False, problem: str = "type") -> ParamError:
            return ParamError(f"{dotted(path)}: expected {self.describe(finite)}, got {v!r}", path,
                              "finite" if finite else problem)

        def outside(x: float) -> ParamError:
            if self.lo is not None and self.hi is not None:  # "rate_hz must be in [1, 1000], got -5"
                rel = dotted(path[1:] if path[:1] == ("params",) else path)
                return ParamError(f"{rel} must be {self.range_text()}, got {v!r}", path, "range")
            return bad(problem="range")  # "limits.ee_step_m: expected a number > 0, got -1"

        if t == "bool":
            if not isinstance(v, bool):
                raise bad()
            out: Any = v
        elif t in ("int", "float"):
            if not is_number(v) or (t == "int" and not float(v).is_integer()):
                raise bad()
            if not math.isfinite(v):
                raise bad(finite=True)
            if not self._in_range(float(v)):
                raise outside(float(v))
            out = int(v) if t == "int" else float(v)
        elif t == "str":
            if not isinstance(v, str):
                raise bad()
            out = v
        elif t == "choice":
            if isinstance(v, bool) and not any(isinstance(c, bool) for c in self.choices) or v not in self.choices:
                raise bad()
            out = v
        elif t == "vector":
            if not isinstance(v, (list, tuple)) or (self.size is not None and len(v) != self.size) \
                    or not all(is_number(x) for x in v):
                raise bad()
            if not all(math.isfinite(x) for x in v):
                raise bad(finite=True)
            for x in v:
                if not self._in_range(float(x)):
                    raise outside(float(x))
            out = tuple(float(x) for x in v)
        elif t == "list":
            if not isinstance(v, list) or (self.choices and any(x not in self.choices for x in v)):
                raise bad()
            out = list(v)
        elif t == "section":
            assert self.schema is not None
            vals = self.schema.validate(v, path)
            out = vals if self.cls is None else construct(self.cls, vals, path)
        elif t == "mapping":
            if not isinstance(v, Mapping):
                raise bad()
            out = dict(v)
        else:
            out = v
        if self.check is not None:
            try:
                out = self.check(out)
            except ParamError:
                raise
            except (ValueError, TypeError) as exc:
                raise ParamError(f"{dotted(path)}: {exc}", path, "check") from exc
        return out

    def default_text(self) -> str:
        d = self.default
        if self.type == "section":
            return "(section)"
        if isinstance(d, bool):
            return "true" if d else "false"
        if d is None:
            return "-"
        if isinstance(d, (tuple, list)):
            return "[" + ", ".join(_fmt(x) if is_number(x) else str(x) for x in d) + "]"
        if is_number(d):
            return _fmt(d)
        return repr(d) if d == "" else str(d)


# -------------------------------------------------------------------------------- declarations
def number(name: str, default: Optional[float], lo: Optional[float] = None, hi: Optional[float] = None,
           *, above: Optional[float] = None, below: Optional[float] = None, help: str = "",
           optional: bool = False) -> Param:
    """A finite float in [lo, hi]; `above`/`below` give an open bound (> above, < below)."""
    return Param(name, None if default is None else float(default), help, "float",
                 above if above is not None else lo, below if below is not None else hi,
                 above is not None, below is not None, optional=optional)


def integer(name: str, default: Optional[int], lo: Optional[int] = None, hi: Optional[int] = None,
            *, help: str = "", optional: bool = False) -> Param:
    return Param(name, default, help, "int", lo, hi, optional=optional)


def flag(name: str, default: bool, *, help: str = "") -> Param:
    return Param(name, default, help, "bool")


def text(name: str, default: Optional[str], *, help: str = "", check: Optional[Callable[[Any], Any]] = None,
         optional: bool = False) -> Param:
    return Param(name, default, help, "str", check=check, optional=optional or default is None)


def choice(name: str, default: Any, choices: Sequence[Any], *, help: str = "") -> Param:
    return Param(name, default, help, "choice", choices=tuple(choices))


def vector(name: str, default: Optional[Sequence[float]], size: Optional[int] = None, lo: Optional[float] = None,
           hi: Optional[float] = None, *, above: Optional[float] = None, help: str = "",
           optional: bool = False) -> Param:
    d = None if default is None else tuple(float(x) for x in default)
    n = size if size is not None else (len(d) if d is not None else None)
    return Param(name, d, help, "vector", above if above is not None else lo, hi, above is not None,
                 size=n, optional=optional)


def items(name: str, default: Sequence[Any], allowed: Sequence[Any] = (), *, help: str = "") -> Param:
    """A list whose items are from `allowed` (any items when empty)."""
    return Param(name, tuple(default), help, "list", choices=tuple(allowed))


def section(name: str, schema: "Schema", *, help: str = "", cls: Optional[type] = None) -> Param:
    values = schema.validate({}, ())
    default = values if cls is None else construct(cls, values, ())
    return Param(name, default, help, "section", schema=schema, cls=cls)


def mapping(name: str, *, help: str = "") -> Param:
    """A free-form mapping (checked by whoever uses it)."""
    return Param(name, None, help, "mapping", optional=True)


def anything(name: str, default: Any = None, *, help: str = "", check: Optional[Callable[[Any], Any]] = None) -> Param:
    return Param(name, default, help, "any", check=check, optional=True)


@dataclass(frozen=True)
class Rule:
    """A check across fields: `ok(values)` must hold, else `key: message`."""

    key: str
    message: str
    ok: Callable[[Dict[str, Any]], bool]


class Schema:
    def __init__(self, *params: Param, rules: Sequence[Rule] = ()) -> None:
        self.params: Dict[str, Param] = {}
        for p in params:
            if p.name in self.params:
                raise ValueError(f"parameter {p.name!r} is declared twice")
            self.params[p.name] = p
        self.rules = tuple(rules)

    def __add__(self, other: "Schema") -> "Schema":
        return Schema(*self.params.values(), *other.params.values(), rules=self.rules + other.rules)

    def __contains__(self, name: object) -> bool:
        return name in self.params

    def only(self, names: Iterable[str]) -> "Schema":
        keep = set(names)
        return Schema(*(p for n, p in self.params.items() if n in keep),
                      rules=[r for r in self.rules if r.key in keep])

    def defaults(self) -> Dict[str, Any]:
        return self.validate({})

    def validate(self, values: Optional[Mapping[str, Any]], path: Path = ()) -> Dict[str, Any]:
        """Every declared key (given or default), validated; ParamError (with the key path) otherwise."""
        if values is None:
            values = {}
        if not isinstance(values, Mapping):
            raise ParamError(f"{dotted(path) or 'params'}: expected a mapping, got {values!r}", path)
        unknown = [k for k in values if k not in self.params]
        if unknown:
            raise ParamError(unknown_message(path, unknown, list(self.params)), path + (unknown[0],), "unknown")
        out: Dict[str, Any] = {}
        for name, p in self.params.items():
            if name in values:
                out[name] = p.convert(values[name], path + (name,))
            else:  # a fresh copy of a mutable default
                out[name] = dict(p.default) if isinstance(p.default, dict) else p.default
        for r in self.rules:
            if not r.ok(out):
                raise ParamError(f"{dotted(path + (r.key,))}: {r.message}", path + (r.key,), "rule")
        return out

    def rows(self, prefix: str = "") -> List[Tuple[str, str, str, str]]:
        """(name, what, default, help) of every parameter, nested sections flattened (a.b)."""
        out: List[Tuple[str, str, str, str]] = []
        for p in self.params.values():
            if p.type == "section" and p.schema is not None:
                out.extend(p.schema.rows(prefix + p.name + "."))
            else:
                out.append((prefix + p.name, p.describe(), p.default_text(), p.help))
        return out


def unknown_message(path: Path, unknown: Sequence[Any], known: Sequence[str]) -> str:
    k = unknown[0]
    close = difflib.get_close_matches(str(k), [str(n) for n in known], 1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    allowed = ", ".join(sorted(str(n) for n in known)) or "none"
    names = ", ".join(str(u) for u in unknown)
    if not path or path == ("params",):
        return f"unknown params {names} (unknown parameter {k!r}{hint}); allowed: {allowed}"
    leaf = next((str(p) for p in reversed(path) if not isinstance(p, int)), "params")
    return f"{dotted(path)}: unknown key {k!r} (an unknown setting: unknown {leaf} {names}{hint}); allowed: {allowed}"


def construct(cls: type, values: Dict[str, Any], path: Path) -> Any:
    names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    try:
        return cls(**{k: v for k, v in values.items() if k in names})
    except ParamError as exc:
        if exc.keys:
            raise
        raise ParamError(f"{dotted(path)}: {exc}" if path else str(exc), path) from exc
