#!/usr/bin/env bash
# The whole check suite: ruff, vermin (Python 3.8 for ROS Noetic robot PCs), pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
say() { printf '\033[1m[test]\033[0m %s\n' "$*"; }
say "ruff"
lint_dirs=(python tests); [ -d bench ] && lint_dirs+=(bench)
.venv/bin/ruff check "${lint_dirs[@]}"
say "vermin -t=3.8- python/"
.venv/bin/vermin -q --no-tips --violations -t=3.8- python
say "pytest"
.venv/bin/python -m pytest "$@"
