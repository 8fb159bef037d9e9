#!/usr/bin/env bash
# Runs `telemoma bench ik --collisions` (10,000 queries, all solvers incl. TRAC-IK) on every chain of the issue, stores the JSON
# documents in bench/ik_results/<robot>_<chain>.json. Usage: bash bench/ik_all.sh [queries]
set -euo pipefail
cd "$(dirname "$0")/.."
Q=${1:-10000}
mkdir -p bench/ik_results
for rc in "fetch arm" "fetch arm_torso" "tiago left" "tiago right" "tiago left_torso" "tiago right_torso" "hsr whole_body"; do
  set -- $rc
  /usr/bin/time -f "$1/$2: %e s wall" .venv/bin/python -m telemoma.kinematics.bench --robot "$1" --chain "$2" --collisions \
    --queries "$Q" --json > "bench/ik_results/$1_$2.json"
done
