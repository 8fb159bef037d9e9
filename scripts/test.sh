#!/usr/bin/env bash
# The whole check suite: ruff, vermin (Python 3.8 for ROS Noetic robot PCs), pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
say() { printf '\033[1m[test]\033[0m %s\n' "$*"; }
say "ruff"
.venv/bin/ruff check python tests bench
say "vermin -t=3.8- python/"
.venv/bin/vermin -q --no-tips --violations -t=3.8- python
say "pytest"
.venv/bin/python -m pytest "$@"
