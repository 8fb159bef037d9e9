"""Safe YAML loading that remembers where every value came from.

Errors name the file and line (`configs/x.yaml:12: ...`), duplicate keys are errors (YAML would
silently keep the last one), and only plain data is constructed (no python/object tags).
"""

import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Set, Tuple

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


# Aliases are shared, not copied (as PyYAML's own constructor does), so a file that nests aliases in
# aliases ("billion laughs") costs what it is long; what it would expand to is still capped, because
# code that walks the data visits every occurrence.
MAX_VALUES = 100_000  # values the document expands to, counting every alias occurrence
MAX_DEPTH = 64  # nesting of mappings and sequences
MAX_BYTES = 4 << 20


class _Builder:
    def __init__(self, src: str, lines: Dict[Path, int]) -> None:
        self.src = src
        self.lines = lines
        self.built: Dict[int, Any] = {}  # id(node) -> value, for aliased (repeated) nodes
        self.active: Set[int] = set()  # collection nodes being built (an alias to one is a cycle)
        self.loader = yaml.SafeLoader("")

    def close(self) -> None:
        self.loader.dispose()

    def where(self, node: yaml.Node) -> str:
        return f"{self.src}:{node.start_mark.line + 1}"

    def size(self, root: yaml.Node) -> int:
        """How many values `root` expands to (every alias occurrence counted), without expanding it."""
        memo: Dict[int, int] = {}
        stack: List[Tuple[yaml.Node, bool]] = [(root, False)]
        on_path: Set[int] = set()
        while stack:
            node, done = stack.pop()
            key = id(node)
            if done:
                on_path.discard(key)
                kids = _children(node)
                memo[key] = min(MAX_VALUES + 1, 1 + sum(memo[id(k)] for k in kids))
                continue
            if key in memo:
                continue
            if key in on_path:
                raise ConfigError(f"{self.where(node)}: an alias refers to the node that contains it "
                                  f"(a recursive structure is not configuration data)")
            if len(on_path) >= MAX_DEPTH:
                raise ConfigError(f"{self.where(node)}: nested deeper than {MAX_DEPTH} levels")
            kids = _children(node)
            if not kids:
                memo[key] = 1
                continue
            on_path.add(key)
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in memo)
        return memo[id(root)]

    def build(self, node: yaml.Node, path: Path) -> Any:
        key = id(node)
        if key in self.built:  # an alias: the same value again (its inner lines stay at the anchor)
            self.lines.setdefault(path, node.start_mark.line + 1)
            return self.built[key]
        self.lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            out: Dict[Any, Any] = {}
            self.built[key] = out
            for knode, vnode in node.value:
                if not isinstance(knode, yaml.ScalarNode):
                    raise ConfigError(f"{self.where(knode)}: mapping keys must be plain scalars")
                k = self.scalar(knode)
                if k in out:
                    first = self.lines[path + (k,)]
                    raise ConfigError(f"{self.where(knode)}: duplicate key {k!r} (first at line {first})")
                out[k] = self.build(vnode, path + (k,))
                self.lines[path + (k,)] = knode.start_mark.line + 1  # a key's error points at the key
            return out
        if isinstance(node, yaml.SequenceNode):
            seq: List[Any] = []
            self.built[key] = seq
            seq.extend(self.build(v, path + (i,)) for i, v in enumerate(node.value))
            return seq
        return self.scalar(node)

    def scalar(self, node: yaml.Node) -> Any:
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.constructor.ConstructorError as exc:
            raise ConfigError(f"{self.where(node)}: {exc.problem}") from exc


def _children(node: yaml.Node) -> List[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [n for kv in node.value for n in kv]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _read_text(path: str) -> str:
    if not os.path.isfile(path):
        raise ConfigError(f"{path}: no such file")
    with open(path, "rb") as fh:
        raw = fh.read(MAX_BYTES + 1)
    if len(raw) > MAX_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_BYTES >> 20} MiB; not a configuration file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ConfigError(f"{path}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
                          f"save the file as UTF-8") from None


def load_yaml(path: str, text: Optional[str] = None) -> LoadedYaml:
    """Load `path` (or `text`, reported as `path`) as plain data with line numbers."""
    if text is None:
        text = _read_text(path)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply (more than {MAX_DEPTH} levels allowed)") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark is not None else path
        raise ConfigError(f"{where}: malformed YAML: {getattr(exc, 'problem', exc)}") from exc
    if node is None:
        raise ConfigError(f"{path}: file is empty")
    lines: Dict[Path, int] = {}
    b = _Builder(path, lines)
    try:
        n = b.size(node)
        if n > MAX_VALUES:
            raise ConfigError(f"{path}: expands to more than {MAX_VALUES} values through nested aliases "
                              f"(a 'billion laughs' file?); refused")
        return LoadedYaml(b.build(node, ()), path, lines)
    finally:
        b.close()
