#!/bin/bash
# Profile the control tick with py-spy: `telemoma bench loop` (private roscore + simulator) sampled
# while the loop thread holds the GIL, folded into per-function shares of the loop's samples.
# Usage: scripts/profile-tick.sh [ROBOT] [SECONDS]   (default tiago 8); raw stacks in /tmp/telemoma-tick.txt
set -euo pipefail
cd "$(dirname "$0")/.."
ROBOT=${1:-tiago}
SECONDS_=${2:-8}
OUT=/tmp/telemoma-tick.txt
.venv/bin/py-spy record --rate 1000 --gil --threads --format raw --nonblocking -o "$OUT" -- \
  .venv/bin/python -m telemoma.cli -q bench loop --robot "$ROBOT" --duration "$SECONDS_" >/dev/null
.venv/bin/python - "$OUT" <<'PY'
import collections
import sys

total, n = collections.Counter(), 0
for line in open(sys.argv[1]):
    stack, count = line.rsplit(" ", 1)
    if "ControlLoop.run" not in stack:
        continue
    n += int(count)
    for f in set(fr.split(" (")[0] for fr in stack.split(";")):
        total[f] += int(count)
print(f"{n} samples in the control loop (GIL held); share of them per function:")
for f, c in total.most_common(40):
    print(f"  {100.0 * c / max(n, 1):5.1f} %  {f}")
PY
