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
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from .param import Param, ParamError, Path, construct, dotted, is_number

__all__ = ["Param", "ParamError", "Path", "Rule", "Schema", "construct", "dotted", "is_number"]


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


def section(name: str, schema: "Schema", *, help: str = "", cls: Optional[type] = None,
            optional: bool = False, required: bool = False) -> Param:
    """A nested mapping of `schema`; its default is the schema's defaults (None when `optional`:
    absent or null means "not configured")."""
    default: Any = None
    if not optional and not required:
        values = schema.validate({}, ())
        default = values if cls is None else construct(cls, values, ())
    return Param(name, default, help, "section", schema=schema, cls=cls, optional=optional, required=required)


def names(name: str, default: Sequence[str] = (), *, help: str = "") -> Param:
    """A list of distinct non-empty strings (joints, topics)."""
    return Param(name, tuple(default), help, "names")


def table(name: str, value: "Any", *, help: str = "", key_check: Optional[Callable[[Any], Any]] = None,
          required: bool = False) -> Param:
    """A mapping of names the user chooses to values: settings of one Schema, or one Param each
    (`rows` shows the key as <name>)."""
    if isinstance(value, Param):
        return Param(name, {}, help, "table", item=value, key_check=key_check, required=required)
    return Param(name, {}, help, "table", schema=value, key_check=key_check, required=required)


def records(name: str, schema: "Schema", *, help: str = "") -> Param:
    """A list of settings of one schema."""
    return Param(name, (), help, "records", schema=schema)


def required(p: Param) -> Param:
    """`p`, but the key must be given."""
    return dataclasses.replace(p, required=True)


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
            elif p.required:
                where = dotted(path + (name,))
                raise ParamError(f"missing key {where}" + (f" ({p.help})" if p.help else ""), path, "missing")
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
                if p.optional or p.required:
                    out.append((prefix + p.name, "a mapping" + (", or null: none" if p.optional else ""),
                                p.default_text(), p.help))
                out.extend(p.schema.rows(prefix + p.name + "."))
            elif p.type == "table" and p.item is not None:
                out.append((prefix + p.name, p.describe(), p.default_text(), p.help))
            elif p.type in ("table", "records") and p.schema is not None:
                out.append((prefix + p.name, p.describe(), p.default_text(), p.help))
                inner = "<name>" if p.type == "table" else "[]"
                out.extend(p.schema.rows(prefix + p.name + ("." if p.type == "table" else "") + inner + "."))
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

