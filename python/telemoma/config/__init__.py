"""Configuration is data: YAML files validated on load, errors with file and line."""

from .params import ParamError, Schema
from .yamlfile import ConfigError, LoadedYaml, load_yaml

__all__ = ["ConfigError", "LoadedYaml", "ParamError", "Schema", "load_yaml"]
