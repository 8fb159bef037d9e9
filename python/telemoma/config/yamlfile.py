"""Safe YAML loading that remembers where every value came from.

Errors name the file and line (`configs/x.yaml:12: ...`), duplicate keys are errors (YAML would
silently keep the last one), and only plain data is constructed (no python/object tags).
"""

import os
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import yaml

from ..errors import TelemomaError

Path = Tuple[Any, ...]


class ConfigError(TelemomaError, ValueError):
    """A configuration problem; the message starts with `file:line:` where known."""


@dataclass
class LoadedYaml:
    data: Any
    path: str
    lines: Dict[Path, int]  # key path -> 1-based line of that value

    def line(self, *keys: Any) -> Optional[int]:
        """Line of the value at `keys`, falling back to the nearest enclosing value."""
        p: Path = tuple(keys)
        while p:
            if p in self.lines:
                return self.lines[p]
            p = p[:-1]
        return self.lines.get((), None)

    def where(self, *keys: Any) -> str:
        ln = self.line(*keys)
        return f"{self.path}:{ln}" if ln else self.path

    def error(self, message: str, *keys: Any) -> ConfigError:
        return ConfigError(f"{self.where(*keys)}: {message}")


def _build(node: yaml.Node, path: Path, lines: Dict[Path, int], src: str) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out: Dict[Any, Any] = {}
        for knode, vnode in node.value:
            if not isinstance(knode, yaml.ScalarNode):
                raise ConfigError(f"{src}:{knode.start_mark.line + 1}: mapping keys must be plain scalars")
            key = _scalar(knode, src)
            if key in out:
                raise ConfigError(
                    f"{src}:{knode.start_mark.line + 1}: duplicate key {key!r} "
                    f"(first at line {lines[path + (key,)]})"
                )
            out[key] = _build(vnode, path + (key,), lines, src)
            lines[path + (key,)] = knode.start_mark.line + 1  # a key's error points at the key
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(v, path + (i,), lines, src) for i, v in enumerate(node.value)]
    return _scalar(node, src)


def _scalar(node: yaml.Node, src: str) -> Any:
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_object(node, deep=True)
    except yaml.constructor.ConstructorError as exc:
        raise ConfigError(f"{src}:{node.start_mark.line + 1}: {exc.problem}") from exc
    finally:
        loader.dispose()


def load_yaml(path: str, text: Optional[str] = None) -> LoadedYaml:
    """Load `path` (or `text`, reported as `path`) as plain data with line numbers."""
    if text is None:
        if not os.path.isfile(path):
            raise ConfigError(f"{path}: no such file")
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark is not None else path
        raise ConfigError(f"{where}: malformed YAML: {getattr(exc, 'problem', exc)}") from exc
    if node is None:
        raise ConfigError(f"{path}: file is empty")
    lines: Dict[Path, int] = {}
    return LoadedYaml(_build(node, (), lines, path), path, lines)
