#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian 12/13 machine: Debian's ROS 1 packages, a CPython 3.11
# venv at .venv/ that also sees Debian's pure-Python ROS packages, the Python dependencies and the
# C++ extension. Every step says what it does; a step that cannot succeed says how to fix it.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
say() { printf '\033[1m[setup]\033[0m %s\n' "$*"; }
die() { printf '\033[1;31m[setup] error:\033[0m %s\n' "$*" >&2; exit 1; }

APT_PACKAGES=(
  ros-core python3-rospy python3-rosbag python3-roslaunch python3-rostopic python3-rosnode
  python3-rosservice python3-rosparam python3-actionlib python3-actionlib-msgs python3-genpy
  python3-genmsg python3-std-msgs python3-std-srvs python3-geometry-msgs python3-sensor-msgs
  python3-nav-msgs python3-trajectory-msgs python3-tf2-msgs python3-visualization-msgs
  python3-diagnostic-msgs
  rviz xvfb xauth            # launch/telemoma.rviz: rviz:=true, and its headless load test
  liborocos-kdl-dev liburdfdom-dev libeigen3-dev libusb-1.0-0 g++ make
  catkin catkin-tools catkin-lint   # the robot-PC path: a catkin workspace (tests/test_catkin.py) ...
  ros-environment   # ... whose devel/setup.bash sets ROS_PACKAGE_PATH (Debian 13: only a catkin Recommends)
  pybind11-dev python3-dev python3-numpy python3-yaml   # ... builds the extension for the system python3
  python3-lz4 python3-typing-extensions   # rosbags' imports for the system python3 (catkin path)
  chromium chromium-driver   # headless browser for the phone/Quest page tests
)

[ -r /etc/debian_version ] || die "this set-up targets Debian 12 or 13 (no /etc/debian_version here)"
say "Debian $(cat /etc/debian_version)"

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || die "missing Debian packages (${missing[*]}); rerun as root: sudo $0"
    SUDO=sudo
  else
    SUDO=
  fi
  say "installing ${#missing[@]} Debian packages: ${missing[*]}"
  $SUDO apt-get update -qq || die "apt-get update failed; check the network/apt sources and rerun"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    || die "apt-get install failed for: ${missing[*]}"
else
  say "Debian packages present"
fi

# A CPython 3.11: Debian 12's own, or pyenv's on machines where the system Python is 3.13.
PY=""
for c in "${TELEMOMA_PYTHON:-}" python3.11 /usr/bin/python3.11 /root/.pyenv/versions/3.11*/bin/python3.11 /usr/local/bin/python3.11; do
  [ -n "$c" ] || continue
  if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys, venv; assert sys.version_info[:2] == (3, 11)' 2>/dev/null; then
    PY=$("$c" -c 'import sys; print(sys.executable)'); break  # the real binary, not a pyenv shim
  fi
done
if [ -z "$PY" ]; then
  sys_py=$(python3 -c 'import platform; print(platform.python_version())' 2>/dev/null || echo none)
  hint="Debian 12: apt-get install python3.11 python3.11-venv"
  case "$(cut -d. -f1 /etc/debian_version)" in
    13|trixie*) hint="Debian 13 has no python3.11 package (its python3 is $sys_py, and mediapipe 0.10.21 and \
numpy<2 have no wheels for 3.13): install a CPython 3.11 another way, e.g. pyenv (\`pyenv install 3.11\`, \
found in /root/.pyenv/versions/3.11*) or a source build (./configure --prefix=/usr/local && make altinstall)";;
  esac
  die "no CPython 3.11 with venv found (looked for: ${TELEMOMA_PYTHON:+\$TELEMOMA_PYTHON=$TELEMOMA_PYTHON, }python3.11 on \
PATH, /usr/bin/python3.11, /root/.pyenv/versions/3.11*/bin/python3.11, /usr/local/bin/python3.11). $hint; or set \
TELEMOMA_PYTHON=/path/to/python3.11, and rerun"
fi

if [ ! -x .venv/bin/python ]; then
  say "creating .venv with $PY"
  "$PY" -m venv .venv || die "could not create .venv with $PY"
fi
VPY=$ROOT/.venv/bin/python
SITE=$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
PTH="$SITE/zz_debian_ros.pth"
# pip must not see Debian's packages while it installs, or it would count Debian's PyYAML (built for
# the system Python) as already satisfying the venv's requirement.
rm -f "$PTH"

# Runtime dependencies come from pyproject.toml (base + these extras, via scripts/deps.py); the build,
# test and lint tools from requirements.txt.
EXTRAS=(ros vision vr devices web export)
stamp=.venv/.telemoma-deps
if [ ! -f "$stamp" ] || ! "$VPY" -c "import yaml, numpy" 2>/dev/null || [ requirements.txt -nt "$stamp" ] \
   || [ requirements-nodeps.txt -nt "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  say "installing Python dependencies into .venv (pyproject.toml [${EXTRAS[*]}], requirements.txt)"
  "$VPY" -m pip install -q --upgrade pip >/dev/null || die "pip upgrade failed"
  mkdir -p build
  "$VPY" scripts/deps.py "${EXTRAS[@]}" > build/runtime-requirements.txt || die "could not read pyproject.toml"
  "$VPY" -m pip install -q -r build/runtime-requirements.txt -r requirements.txt \
    || die "pip install of pyproject.toml's dependencies and requirements.txt failed"
  if [ -s requirements-nodeps.txt ]; then
    # MediaPipe's declared dependencies drag in jax and a GUI OpenCV that fights the headless one.
    "$VPY" -m pip install -q --no-deps -r requirements-nodeps.txt || die "pip install --no-deps -r requirements-nodeps.txt failed"
  fi
  touch "$stamp"
else
  say "Python dependencies present"
fi
# Debian's ROS packages are pure Python; appended *after* the venv's site-packages so compiled
# modules installed in the venv (PyYAML, numpy, netifaces) shadow the system ones.
echo "/usr/lib/python3/dist-packages" > "$PTH"

say "building the C++ extension and installing telemoma into .venv"
"$VPY" -m pip install -q --no-build-isolation --no-deps -e . \
  -Cbuild-dir=build/{wheel_tag} || die "building telemoma failed (see the compiler output above)"

if "$VPY" -c "import telemoma.msgs.generate" 2>/dev/null; then
  say "generating control_msgs Python classes"
"$VPY" -m telemoma.msgs.generate --quiet || die "control_msgs generation failed"
fi

say "ready: .venv/bin/telemoma --help"
