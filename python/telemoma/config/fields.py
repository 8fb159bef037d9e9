"""Parameters declared as dataclass fields, and the declarations printed as tables.

    @dataclass(frozen=True)
    class ArmMappingParams:
        gain: float = param(1.0, lo=0.0, hi=10.0, help="robot metres per hand metre")

    schema_of(ArmMappingParams)          # its Schema (config/params.py), cached
    build(ArmMappingParams, {"gain": 2}) # validated instance, ParamError naming the key otherwise
"""

import dataclasses
from typing import Any, Dict, Mapping, Optional, Sequence

from .params import (
    Param,
    Path,
    Rule,
    Schema,
    anything,
    choice,
    construct,
    flag,
    integer,
    mapping,
    number,
    section,
    text,
    vector,
)


def param(default: Any, **kw: Any) -> Any:
    """A dataclass field declaring its parameter: `gain: float = param(1.0, lo=0, hi=10, help=...)`.
    Keywords as for number()/vector()/choice(): lo, hi, above, below, choices, help, optional."""
    return dataclasses.field(default=default, metadata={"param": kw})


_SCHEMAS: Dict[type, Schema] = {}


def _param_of(f: "dataclasses.Field[Any]") -> Param:
    kw = dict(f.metadata.get("param", {}))
    if f.default is not dataclasses.MISSING:
        d = f.default
    elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        d = f.default_factory()  # type: ignore[misc]
    else:
        raise TypeError(f"{f.name}: a parameter needs a default")
    h = kw.pop("help", "")
    if "choices" in kw:
        return choice(f.name, d, kw["choices"], help=h)
    if dataclasses.is_dataclass(d):
        return section(f.name, schema_of(type(d)), help=h, cls=type(d))
    if isinstance(d, bool):
        return flag(f.name, d, help=h)
    if isinstance(d, int):
        return integer(f.name, d, kw.get("lo"), kw.get("hi"), help=h)
    if isinstance(d, float):
        return number(f.name, d, kw.get("lo"), kw.get("hi"), above=kw.get("above"), below=kw.get("below"),
                      help=h, optional=kw.get("optional", False))
    if isinstance(d, tuple):
        return vector(f.name, d, None, kw.get("lo"), kw.get("hi"), above=kw.get("above"), help=h)
    if isinstance(d, str):
        return text(f.name, d, help=h)
    if isinstance(d, dict):
        return mapping(f.name, help=h)
    return anything(f.name, d, help=h)


def schema_of(cls: type, rules: Sequence[Rule] = ()) -> Schema:
    """The schema a dataclass declares with `param()` fields (cached per class)."""
    if cls not in _SCHEMAS:
        _SCHEMAS[cls] = Schema(*(_param_of(f) for f in dataclasses.fields(cls)),  # type: ignore[arg-type]
                               rules=tuple(getattr(cls, "RULES", ())) + tuple(rules))
    return _SCHEMAS[cls]


def make(cls: type, values: Mapping[str, Any], path: Path = ()) -> Any:
    """A dataclass from the validated values of its fields (other keys are ignored)."""
    return construct(cls, dict(values), path)


def build(cls: type, values: Optional[Mapping[str, Any]], path: Path = ()) -> Any:
    """`cls(**values)`, validated against the schema its fields declare."""
    return construct(cls, schema_of(cls).validate(values, path), path)


def table(schema: Schema, markdown: bool = False) -> str:
    """The declared parameters as a text (or Markdown) table, for `telemoma devices --params`."""
    rows = schema.rows()
    if markdown:
        lines = ["| parameter | value | default | meaning |", "| --- | --- | --- | --- |"]
        cell = lambda x: x.replace("|", "\\|")  # noqa: E731
        lines += [f"| `{n}` | {cell(w)} | `{d}` | {cell(h)} |" for n, w, d, h in rows]
        return "\n".join(lines)
    wn = max([len(r[0]) for r in rows] + [9])
    wd = max([len(r[2]) for r in rows] + [7])
    out = [f"{'parameter':<{wn}}  {'default':<{wd}}  value / meaning"]
    for n, w, d, h in rows:
        out.append(f"{n:<{wn}}  {d:<{wd}}  {w}" + (f"; {h}" if h else ""))
    return "\n".join(out)
