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
