"""`telemoma bench ik`: this project's IK vs KDL's NR_JL and LMA solvers on the same queries.

Protocol (TRAC-IK README): random joint configurations within the limits, targets from FK, tolerance
1e-5 on every component of the position (m) and rotation-vector (rad) error, at most 5 ms per query,
every query seeded from the nominal pose (mid-limits). A query counts as solved only when the returned
configuration is within the limits and meets the tolerance, checked with the same FK for every solver.
KDL solvers get random restarts until the timeout, as in the TRAC-IK benchmark. Times are wall-clock
per query over all queries (failures count with the time they used), measured in C++.

The `tracking` scenario seeds each solver at a random configuration and targets FK of that
configuration with every joint perturbed by at most 0.02 rad (or m). `tracking_ik` times one tick of
TrackingIK (the per-tick teleoperation solver) on the same scenario and reports how many 10 ms ticks it
needs to bring the EE within 1e-4 m / 1e-3 rad.

Run: python -m telemoma.kinematics.bench --robot fetch --chain arm --queries 10000 --json
"""

import argparse
import json
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np

from telemoma import kinematics as kin

SOLVERS = ("telemoma", "kdl_nr_jl", "kdl_lma")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", choices=sorted(kin.CHAINS), help="robot whose chain is benchmarked")
    parser.add_argument("--chain", help="chain name (see --list)")
    parser.add_argument("--queries", type=int, default=10000, help="number of random queries (default 10000)")
    parser.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    parser.add_argument("--list", action="store_true", help="print the chain names and exit")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the queries")
    parser.add_argument("--tol", type=float, default=1e-5, help="tolerance per error component (m / rad)")
    parser.add_argument("--timeout-ms", type=float, default=5.0, help="time budget per query (ms)")
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help="comma-separated subset of " + ", ".join(SOLVERS))
    parser.add_argument("--urdf", help="URDF file to use instead of the bundled description")


def _stats(ms: np.ndarray, ok: np.ndarray) -> Dict[str, float]:
    return {
        "solve_rate": round(100.0 * float(np.mean(ok)), 3) if len(ok) else 0.0,
        "mean_ms": round(float(np.mean(ms)), 5) if len(ms) else 0.0,
        "median_ms": round(float(np.median(ms)), 5) if len(ms) else 0.0,
        "p99_ms": round(float(np.percentile(ms, 99)), 5) if len(ms) else 0.0,
    }


def _targets(chain: Any, configs: np.ndarray) -> np.ndarray:
    out = np.empty((len(configs), 7))
    for i, q in enumerate(configs):
        pos, quat = chain.fk(q)
        out[i, :3] = pos
        out[i, 3:] = quat
    return out


def _progress(msg: str) -> None:
    print("[bench ik] " + msg, file=sys.stderr, flush=True)


def _run_solvers(chain: Any, solvers: List[str], targets: np.ndarray, seeds: np.ndarray, args: argparse.Namespace,
                 label: str) -> Dict[str, Dict[str, float]]:
    out = {}
    for k, name in enumerate(solvers):
        t0 = time.perf_counter()
        r = kin.bench_global(chain, name, targets, seeds, args.tol, args.timeout_ms, args.seed + 101 * (k + 1))
        ms, ok = np.asarray(r["ms"]), np.asarray(r["ok"], dtype=bool)
        out[name] = _stats(ms, ok)
        st = out[name]
        _progress(f"{label} {name:<9} solve {st['solve_rate']:.2f} %  mean {st['mean_ms']:.4f} ms"
                  f"  ({time.perf_counter() - t0:.1f} s)")
    return out


def benchmark(robot: str, chain_name: str, queries: int, args: argparse.Namespace,
              urdf: Optional[str] = None) -> Dict[str, Any]:
    chain = kin.chain_for(robot, chain_name, urdf)
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    for s in solvers:
        if s not in SOLVERS:
            raise ValueError("unknown solver {!r}; expected a subset of {}".format(s, ", ".join(SOLVERS)))
    _progress(f"{robot}/{chain_name}: {chain.dof} DoF, {queries} queries, tol {args.tol:g}, "
              f"timeout {args.timeout_ms:g} ms")

    # Global: random configurations, seeds at the nominal pose.
    configs = chain.random_configurations(queries, args.seed)
    targets = _targets(chain, configs)
    seeds = np.tile(chain.nominal, (queries, 1))
    result: Dict[str, Any] = {
        "robot": robot,
        "chain": chain_name,
        "dof": chain.dof,
        "queries": queries,
        "global": _run_solvers(chain, solvers, targets, seeds, args, "global  "),
    }

    # Tracking: seed = random configuration, target = FK(seed + perturbation <= 0.02 per joint).
    rng = np.random.default_rng(args.seed + 1)
    q0 = chain.random_configurations(queries, args.seed + 1)
    perturbed = np.clip(q0 + rng.uniform(-0.02, 0.02, size=q0.shape), chain.lower, chain.upper)
    t_targets = _targets(chain, perturbed)
    result["tracking"] = _run_solvers(chain, solvers, t_targets, q0, args, "tracking")

    tracker = kin.TrackingIK(chain, weights=kin.default_weights(chain))
    r = kin.bench_tracking(tracker, t_targets, q0, 0.01, 200, 1e-4, 1e-3)
    first, ticks = np.asarray(r["first_tick_us"]), np.asarray(r["ticks"])
    all_ticks = np.asarray(r["tick_us"])
    converged = (np.asarray(r["final_pos_error"]) <= 1e-4) & (np.asarray(r["final_rot_error"]) <= 1e-3)
    result["tracking_ik"] = {
        "dt_s": 0.01,
        "tick_median_us": round(float(np.median(all_ticks)), 3),
        "tick_p99_us": round(float(np.percentile(all_ticks, 99)), 3),
        "first_tick_median_us": round(float(np.median(first)), 3),
        "first_tick_p99_us": round(float(np.percentile(first, 99)), 3),
        "converged_rate": round(100.0 * float(np.mean(converged)), 3),
        "mean_ticks": round(float(np.mean(ticks)), 2),
        "max_final_pos_error_m": float(np.max(r["final_pos_error"])),
    }
    t = result["tracking_ik"]
    _progress(f"tracking_ik tick median {t['tick_median_us']:.2f} us p99 {t['tick_p99_us']:.2f} us, "
              f"converged {t['converged_rate']:.2f} % in {t['mean_ticks']:.1f} ticks")
    return result


def _print_table(res: Dict[str, Any]) -> None:
    print(f"{res['robot']}/{res['chain']}  dof {res['dof']}  queries {res['queries']}")
    for scenario in ("global", "tracking"):
        for name, s in res[scenario].items():
            print(f"  {scenario:<8} {name:<9} solve {s['solve_rate']:7.3f} %  mean {s['mean_ms']:.4f}  "
                  f"median {s['median_ms']:.4f}  p99 {s['p99_ms']:.4f} ms")
    t = res["tracking_ik"]
    print(f"  tracking_ik tick median {t['tick_median_us']:.2f} us  p99 {t['tick_p99_us']:.2f} us  "
          f"converged {t['converged_rate']:.2f} %  mean ticks {t['mean_ticks']:.1f}")


def run(args: argparse.Namespace) -> int:
    if args.list:
        robots = [args.robot] if args.robot else sorted(kin.CHAINS)
        for robot in robots:
            for name in kin.CHAINS[robot]:
                print(name if args.robot else f"{robot} {name}")
        return 0
    if not args.robot or not args.chain:
        print("telemoma bench ik: --robot and --chain are required (or --list)", file=sys.stderr)
        return 2
    if args.chain not in kin.CHAINS[args.robot]:
        expected = ", ".join(kin.CHAINS[args.robot])
        print(f"telemoma bench ik: unknown chain {args.chain!r} for {args.robot}; expected one of {expected}",
              file=sys.stderr)
        return 2
    if args.queries < 1:
        print("telemoma bench ik: --queries must be >= 1", file=sys.stderr)
        return 2
    urdf = None
    if args.urdf:
        with open(args.urdf) as f:
            urdf = f.read()
    try:
        res = benchmark(args.robot, args.chain, args.queries, args, urdf)
    except ValueError as e:
        print(f"telemoma bench ik: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        _print_table(res)
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="telemoma bench ik", description=__doc__.split("\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
