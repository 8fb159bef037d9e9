#!/usr/bin/env bash
# Soak: run the test suite N times from a fresh clone and print per-test failure counts.
#
#   scripts/soak-tests.sh N [PYTEST ARGS...]
#
# The clone (git clone of this checkout's HEAD, or SOAK_REF) goes to a temporary directory and gets its
# own set-up (scripts/setup.sh), exactly as CI does. Run 1 has a CPU hog busy on one core throughout
# (stress-ng --cpu 1 when installed, else a Python busy loop); runs 2..N run on the machine as it is.
# Each run is scripts/test.sh (ruff, vermin, pytest and the Python 3.8 leg) with JUnit XML written per
# leg; at the end a table lists every test that failed in any run, with its failures under the hog and
# without, plus each run's wall time and counts. Exit status: 0 when no test failed in any run.
#
# Environment:
#   SOAK_REF=<commit>   what to clone (default: HEAD of this checkout; uncommitted changes are NOT in it)
#   SOAK_HOG=first|all|none   which runs get the CPU hog (default: first)
#   SOAK_PY38=0|1       run the Python 3.8 leg in each run (default: 1 without PYTEST ARGS, 0 with them)
#   SOAK_KEEP=1         keep the temporary clone and its logs (default: removed after the table)
#   SOAK_DIR=<dir>      where to put the clone (default: mktemp -d)
# Example (a quick check of the script itself): scripts/soak-tests.sh 1 tests/test_channel.py -k real_time
set -euo pipefail
say() { printf '\033[1m[soak]\033[0m %s\n' "$*"; }
die() { printf '\033[1;31m[soak] error:\033[0m %s\n' "$*" >&2; exit 2; }

[ $# -ge 1 ] && [[ "$1" =~ ^[1-9][0-9]*$ ]] || die "usage: $0 N [PYTEST ARGS...]   (N >= 1 runs)"
N=$1; shift
SRC=$(cd "$(dirname "$0")/.." && pwd)
REF=${SOAK_REF:-$(git -C "$SRC" rev-parse HEAD)}
HOG_MODE=${SOAK_HOG:-first}
case "$HOG_MODE" in first|all|none) ;; *) die "SOAK_HOG must be first, all or none (got $HOG_MODE)";; esac
if [ $# -gt 0 ]; then PY38=${SOAK_PY38:-0}; else PY38=${SOAK_PY38:-1}; fi
[ -n "$(git -C "$SRC" status --porcelain --untracked-files=no)" ] && \
  say "note: $SRC has uncommitted changes; the soak tests the committed $REF only"

WORK=${SOAK_DIR:-$(mktemp -d /tmp/telemoma-soak.XXXXXX)}
mkdir -p "$WORK"
HOG_PID=""
cleanup() {
  if [ -n "$HOG_PID" ]; then kill "$HOG_PID" 2>/dev/null || true; wait "$HOG_PID" 2>/dev/null || true; fi
  if [ "${SOAK_KEEP:-0}" != 1 ]; then rm -rf "$WORK"; else say "kept $WORK"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

say "cloning $(git -C "$SRC" log -1 --format='%h %s' "$REF") into $WORK/telemoma"
git clone -q --no-hardlinks "$SRC" "$WORK/telemoma"
git -C "$WORK/telemoma" checkout -q "$REF"
# The reference files that tests read from ../shared (CI lays a copy beside its clone too).
[ -d "$SRC/../shared" ] && ln -s "$(cd "$SRC/../shared" && pwd)" "$WORK/shared"
cd "$WORK/telemoma"
say "set-up (log: $WORK/setup.log)"
t0=$(date +%s)
nice bash scripts/setup.sh > "$WORK/setup.log" 2>&1 || { tail -30 "$WORK/setup.log"; die "set-up failed"; }
say "set-up took $(( $(date +%s) - t0 )) s"

start_hog() {
  if command -v stress-ng >/dev/null 2>&1; then
    stress-ng --cpu 1 --quiet > /dev/null 2>&1 &
  else
    python3 -c 'while True: pass' &
  fi
  HOG_PID=$!
}
stop_hog() {
  [ -n "$HOG_PID" ] || return 0
  kill "$HOG_PID" 2>/dev/null || true; wait "$HOG_PID" 2>/dev/null || true; HOG_PID=""
}

: > "$WORK/runs.tsv"
for i in $(seq 1 "$N"); do
  hog=0
  { [ "$HOG_MODE" = all ] || { [ "$HOG_MODE" = first ] && [ "$i" = 1 ]; }; } && hog=1
  [ "$hog" = 1 ] && start_hog
  say "run $i/$N$([ "$hog" = 1 ] && echo ' with a CPU hog on one core (pid '"$HOG_PID"')') (log: $WORK/run-$i.log)"
  t0=$(date +%s)
  rc=0
  TELEMOMA_JUNIT="$WORK/junit-$i" TELEMOMA_PY38="$PY38" bash scripts/test.sh -p no:cacheprovider "$@" \
    > "$WORK/run-$i.log" 2>&1 || rc=$?
  secs=$(( $(date +%s) - t0 ))
  stop_hog
  printf '%s\t%s\t%s\t%s\n' "$i" "$hog" "$rc" "$secs" >> "$WORK/runs.tsv"
  say "run $i: exit $rc in $secs s: $(grep -E '^=* ?[0-9]+ (passed|failed).* in [0-9.]+s' "$WORK/run-$i.log" | tr -d '=' | paste -sd'|' -)"
done

# The table: per test, failures (failed or error) under the hog and without, from every leg's JUnit XML.
python3 - "$WORK" <<'EOF'
import glob, os, sys, xml.etree.ElementTree as ET
from collections import defaultdict

work = sys.argv[1]
runs = [line.split("\t") for line in open(os.path.join(work, "runs.tsv")).read().split("\n") if line]
hogged = {r[0]: r[1] == "1" for r in runs}
n_hog = sum(hogged.values())
n_plain = len(runs) - n_hog
stats = defaultdict(lambda: {"runs": 0, "fail_hog": 0, "fail": 0, "skip": 0, "time": 0.0})
problems = []
for i, _, rc, _ in runs:
    files = sorted(glob.glob(os.path.join(work, f"junit-{i}-*.xml")))
    if not files and rc != "0":
        problems.append(f"run {i}: exit {rc} and no JUnit XML (collection error or set-up failure? see run-{i}.log)")
    for f in files:
        leg = f.rsplit("-", 1)[1][:-4]
        for tc in ET.parse(f).iter("testcase"):
            name = f"{leg}:{tc.get('classname', '')}::{tc.get('name', '')}"
            s = stats[name]
            s["runs"] += 1
            s["time"] += float(tc.get("time") or 0)
            if tc.find("failure") is not None or tc.find("error") is not None:
                s["fail_hog" if hogged[i] else "fail"] += 1
            elif tc.find("skipped") is not None:
                s["skip"] += 1
failed = sorted((k for k, s in stats.items() if s["fail_hog"] or s["fail"]),
                key=lambda k: -(stats[k]["fail_hog"] + stats[k]["fail"]))
print()
print(f"runs: {len(runs)} ({n_hog} with a CPU hog on one core); tests seen: {len(stats)}")
print("run  hog  exit  wall_s")
for i, h, rc, secs in runs:
    print(f"{i:>3}  {'yes' if h == '1' else 'no':>3}  {rc:>4}  {secs:>6}")
print()
if failed:
    print(f"{'test':<100} {'fail(hog)':>9} {'fail':>5} {'runs':>5}")
    for k in failed:
        s = stats[k]
        print(f"{k:<100} {s['fail_hog']:>4}/{n_hog:<4} {s['fail']:>2}/{n_plain:<2} {s['runs']:>5}")
else:
    print("per-test failures: 0 in every run (hog included)")
slow = sorted(stats.items(), key=lambda kv: -kv[1]["time"])[:15]
print()
print("slowest tests (mean s per run):")
for k, s in slow:
    print(f"  {s['time'] / max(1, s['runs']):7.2f}  {k}")
for p in problems:
    print("PROBLEM:", p)
sys.exit(1 if failed or problems or any(r[2] != "0" for r in runs) else 0)
EOF
