#!/usr/bin/env bash
# A separate venv with LeRobot's own dataset loader, to prove `telemoma export --format lerobot`
# opens with LeRobotDataset (tests/test_export_lerobot.py uses it when present). Not part of
# `make setup`: it is ~6 GB (PyTorch) and only this check needs it.
#
# Why these pins: LeRobot 0.4.x is the last release for Python 3.11 that reads dataset v3.0 (0.5+
# needs Python 3.12). Its own pins (torch<2.11) would download a CUDA build of several GB; this
# machine carries torch 2.14.1 + torchvision 0.29.1 wheels for Python 3.11 on disk, so LeRobot is
# installed without its dependency pins (--no-deps) and the loader's imports are added by hand.
# Video decoding: torchvision 0.29 has no VideoReader, so torchcodec 0.14 (pairs with torch 2.14),
# which needs Debian's FFmpeg libraries. Everything runs on the CPU.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${LEROBOT_VENV:-.venv-lerobot}"
PY="${PYTHON:-python3.11}"
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  apt-get install -y --no-install-recommends libavdevice59 libavfilter8 libavformat59 libavcodec59 \
    libswscale6 libswresample4 libavutil57 >/dev/null
fi
"$PY" -m venv "$VENV"
"$VENV/bin/pip" install -q torch==2.14.1 torchvision==0.29.1
"$VENV/bin/pip" install -q --no-deps lerobot==0.4.4
"$VENV/bin/pip" install -q 'datasets>=4,<5' pandas pyarrow 'av>=15,<16' 'huggingface-hub>=0.34.2,<0.36' \
  jsonlines packaging einops 'draccus==0.10.0' termcolor deepdiff fsspec Pillow 'opencv-python-headless<4.13' \
  'accelerate>=1.10,<2' 'torchcodec==0.14.*'
"$VENV/bin/python" -c "from lerobot.datasets.lerobot_dataset import LeRobotDataset; print('LeRobotDataset importable')"
