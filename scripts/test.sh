#!/usr/bin/env bash
# The whole check suite: ruff, vermin (Python 3.8 syntax), pytest on the 3.11 venv, then the Python 3.8
# leg (scripts/test-py38.sh: the ROS-free tests on CPython 3.8 with the oldest declared numpy).
# Arguments go to the 3.11 pytest run. Environment:
#   TELEMOMA_PY38=0        skip the Python 3.8 leg (default 1)
#   TELEMOMA_SLOW=0        leave out the tests marked slow (a catkin workspace build, `pip install .[vision]`
#                          into a clean venv: several minutes each; default 1 runs them)
#   TELEMOMA_JUNIT=PREFIX  write JUnit XML to PREFIX-py311.xml and PREFIX-py38.xml (scripts/soak-tests.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
say() { printf '\033[1m[test]\033[0m %s\n' "$*"; }
say "ruff"
lint_dirs=(python tests); [ -d bench ] && lint_dirs+=(bench)
.venv/bin/ruff check "${lint_dirs[@]}"
say "vermin -t=3.8- python/"
.venv/bin/vermin -q --no-tips --violations -t=3.8- python
junit=()
[ -n "${TELEMOMA_JUNIT:-}" ] && junit=(--junitxml="${TELEMOMA_JUNIT}-py311.xml")
say "pytest"
rc=0
slow=()
[ "${TELEMOMA_SLOW:-1}" = 0 ] && slow=(-m "not slow")
.venv/bin/python -m pytest "${junit[@]}" "${slow[@]}" "$@" || rc=$?
if [ "${TELEMOMA_PY38:-1}" != 0 ]; then
  say "Python 3.8 leg"
  bash scripts/test-py38.sh -q || { r=$?; [ "$rc" != 0 ] || rc=$r; }
fi
exit "$rc"
