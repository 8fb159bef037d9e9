"""One declared parameter: its type, range, default and help, how it is described, and the
conversion that validates a value (the one place the rules live; config/params.py declares and
groups them into schemas)."""

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Dict, Iterable, Mapping, Optional, Tuple

from .yamlfile import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from .params import Schema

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
    key_check: Optional[Callable[[Any], Any]] = None  # table: checks each key; raises ValueError(why)
    item: Optional["Param"] = None  # table: each value is this parameter (else a section of `schema`)
    optional: bool = False  # null is allowed (= not set)
    required: bool = False  # the key must be given (no default)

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
        if t == "names":
            return "a list of distinct names"
        if t == "table":
            return "a mapping of name -> " + (self.item.describe(finite) if self.item is not None else "settings")
        if t == "records":
            return "a list of settings"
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
        elif t == "names":
            if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) and x for x in v):
                raise bad()
            if len(set(v)) != len(v):
                raise ParamError(f"{dotted(path)}: duplicate names in {v!r}", path, "check")
            out = tuple(v)
        elif t == "table":  # name -> settings; the names are the user's (controller namespaces, joints)
            if not isinstance(v, Mapping):
                raise bad()
            out = {}
            for k, sub in v.items():
                if self.key_check is not None:
                    try:
                        self.key_check(k)
                    except (ValueError, TypeError) as exc:
                        raise ParamError(f"{dotted(path)}: {exc}", path + (k,), "check") from exc
                out[k] = self.item.convert(sub, path + (k,)) if self.item is not None \
                    else self.schema.validate(sub, path + (k,))  # type: ignore[union-attr]
        elif t == "records":  # a list of sections
            assert self.schema is not None
            if not isinstance(v, list):
                raise bad()
            out = [self.schema.validate(sub, path + (i,)) for i, sub in enumerate(v)]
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
        if self.required:
            return "required"
        if self.type == "section":
            return "-" if d is None else "(section)"
        if isinstance(d, bool):
            return "true" if d else "false"
        if d is None:
            return "-"
        if isinstance(d, (tuple, list)):
            return "[" + ", ".join(_fmt(x) if is_number(x) else str(x) for x in d) + "]"
        if is_number(d):
            return _fmt(d)
        return repr(d) if d == "" else str(d)



def construct(cls: type, values: Dict[str, Any], path: Path) -> Any:
    names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    try:
        return cls(**{k: v for k, v in values.items() if k in names})
    except ParamError as exc:
        if exc.keys:
            raise
        raise ParamError(f"{dotted(path)}: {exc}" if path else str(exc), path) from exc
