"""Where the project's data directories are (configs/, urdf/, launch/, tests/data/)."""

import os

_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def project_root() -> str:
    return os.environ.get("TELEMOMA_ROOT", _ROOT)


def configs_dir() -> str:
    return os.environ.get("TELEMOMA_CONFIG_DIR", os.path.join(project_root(), "configs"))


def data_dir() -> str:
    """Bundled recordings (the demo session, regression bags)."""
    return os.path.join(project_root(), "tests", "data")


def device_config(name: str) -> str:
    """A device's own config file (a key map, a CAN layout) by path, or by file name in
    configs/devices/ (".yaml" optional); returned unchanged when neither exists, so the caller's
    "no such file" names what the user wrote."""
    if os.path.isabs(name) or os.path.exists(name):
        return name
    cand = os.path.join(configs_dir(), "devices", name if name.endswith(".yaml") else name + ".yaml")
    return cand if os.path.exists(cand) else name
