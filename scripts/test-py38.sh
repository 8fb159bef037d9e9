#!/usr/bin/env bash
# The Python 3.8 leg, as on a ROS Noetic robot PC (Ubuntu 20.04: CPython 3.8, numpy 1.17): a venv at
# .venv38 with the OLDEST versions pyproject.toml declares (requirements-oldest.txt pins them), the C++
# extension built for 3.8, and every test that needs neither ROS nor MediaPipe (PY38_TESTS below, minus
# the tests marked `ros`). Arguments go to pytest. Skips, saying so, when no CPython 3.8 is found.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
say() { printf '\033[1m[py38]\033[0m %s\n' "$*"; }
die() { printf '\033[1;31m[py38] error:\033[0m %s\n' "$*" >&2; exit 1; }

# Test modules of the leg: channel, kinematics, devices' parsers (fed from recorded bags), config and
# schemas. A test in these files that needs a roscore is marked `ros`.
PY38_TESTS=(
  tests/test_channel.py tests/test_schema.py tests/test_config.py tests/test_robot_arm.py
  tests/test_kinematics_fk.py tests/test_kinematics_refmodel.py tests/test_kinematics_solvers.py
  tests/test_can_safety.py tests/test_keyboard.py tests/test_vr_parser.py tests/test_phone_replay.py
)
# Not yet here: tests/test_export_*.py (they need the [export] extra, whose bounds are not pinned for 3.8,
# and recordings made on the simulator).

# A CPython 3.8, found the way scripts/setup.sh finds 3.11 (the real binary, not a pyenv shim).
PY=""
for c in "${TELEMOMA_PYTHON38:-}" python3.8 /usr/bin/python3.8 /root/.pyenv/versions/3.8*/bin/python3.8 /usr/local/bin/python3.8; do
  [ -n "$c" ] || continue
  if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys, venv; assert sys.version_info[:2] == (3, 8)' 2>/dev/null; then
    PY=$("$c" -c 'import sys; print(sys.executable)'); break
  fi
done
if [ -z "$PY" ]; then
  say "SKIPPED: no CPython 3.8 with venv found (set TELEMOMA_PYTHON38=/path/to/python3.8 to run this leg)"
  exit 0
fi

VPY=$ROOT/.venv38/bin/python
if [ ! -x "$VPY" ]; then
  say "creating .venv38 with $PY"
  "$PY" -m venv .venv38 || die "could not create .venv38 with $PY"
fi
SITE=$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
# pip must not see Debian's packages while it installs and checks (the .pth is written again below).
rm -f "$SITE/zz_debian_ros.pth"
stamp=.venv38/.telemoma-deps
if [ ! -f "$stamp" ] || [ requirements-oldest.txt -nt "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  say "installing the oldest declared dependencies into .venv38 (requirements-oldest.txt)"
  "$VPY" -m pip install -q --upgrade "pip<25" >/dev/null || die "pip upgrade failed"
  "$VPY" -m pip install -q -r requirements-oldest.txt || die "pip install -r requirements-oldest.txt failed"
  touch "$stamp"
fi
say "building the C++ extension for $("$VPY" -c 'import platform; print("CPython", platform.python_version())')"
# --no-deps: the pins above are what is tested; `pip check` then proves they satisfy pyproject.toml.
"$VPY" -m pip install -q --no-build-isolation --no-deps -e . -Cbuild-dir=build/{wheel_tag} \
  || die "building telemoma for Python 3.8 failed (see the compiler output above)"
"$VPY" -m pip check >/dev/null || { "$VPY" -m pip check; die "the oldest pins do not satisfy pyproject.toml"; }
# Debian's ROS 1 Python packages (ros_comm 1.15, the series Noetic ships for Python 3.8) are pure Python:
# appended after the venv's own packages, as scripts/setup.sh does for .venv, so the device parsers can
# be fed from recorded bags through Debian's rosbag. No roscore runs in this leg (`-m "not ros"`).
if [ -d /usr/lib/python3/dist-packages ]; then
  echo "/usr/lib/python3/dist-packages" > "$SITE/zz_debian_ros.pth"
fi
say "numpy $("$VPY" -c 'import numpy; print(numpy.__version__)'), PyYAML $("$VPY" -c 'import yaml; print(yaml.__version__)')"
junit=()
[ -n "${TELEMOMA_JUNIT:-}" ] && junit=(--junitxml="${TELEMOMA_JUNIT}-py38.xml")
say "pytest (${#PY38_TESTS[@]} modules, -m 'not ros')"
# Only the leg's own pytest plugin: with Debian's packages on sys.path, pytest would also load their pytest11
# entry points, built for the system Python (Debian 13's typeguard 4 cannot import on 3.8).
PYTEST_DISABLE_PLUGIN_AUTOLOAD=1 "$VPY" -m pytest -p pytest_timeout -p no:cacheprovider -m "not ros" "${junit[@]}" \
  "${PY38_TESTS[@]}" "$@"
