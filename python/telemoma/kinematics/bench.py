"""`telemoma bench ik`: this project's IK against TRAC-IK and KDL on TRAC-IK's published protocol.

Protocol (TRAC-IK README / benchmark): random joint configurations within the limits (the soft limits
where the URDF has them), targets from FK, eps 1e-5 on every component of the position (m) and
rotation-vector (rad) error, one deadline of 5 ms per query, every query seeded at the nominal pose
(mid-limits). Every call is timed as a Python caller makes it (the binding included). Every claimed
solution is re-checked here, independently of the solver: joint limits with 1e-6 slack, pose error per
component <= eps computed with KDL's FK (ChainFkSolverPos_recursive, not the project's FK). A query
counts as solved only when the solver claims success, the check accepts it and the call returned
within the deadline; `rejected` counts claims the check refused.

Solvers: `telemoma` (global IK), `kdl_nr_jl` / `kdl_lma` (KDL, with the deadline checked inside the
solve loop and random restarts, as TRAC-IK's benchmark runs KDL), `trac_ik` (pytracik from PyPI, with
the same limits; reported as missing when it does not import).

`tracking`: seeds at random configurations, targets FK of the seed with every joint perturbed by at most
0.02 rad (or m). `tracking_ik` times one TrackingIK tick (the per-tick teleoperation solver) on the same
queries and counts the 10 ms ticks to eps 1e-5 (same independent check); with `--collisions` it runs
with the robot's self-collision model on and off (other joints at the simulator's home pose). The same
ticks are also timed inside C++ (`cpp_tick_*`: wall and thread CPU time, the latter without preemption
on a busy machine), over all seeds and over the seeds that start inside the margin.

Run: python -m telemoma.kinematics.bench --robot tiago --chain left --queries 10000 --collisions --json
"""

import argparse
import json
import math
import sys
import time
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from telemoma import kinematics as kin

SOLVERS = ("telemoma", "kdl_nr_jl", "kdl_lma", "trac_ik")
LIMIT_SLACK = 1e-6


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", choices=sorted(kin.CHAINS), help="robot whose chain is benchmarked")
    parser.add_argument("--chain", help="chain name (see --list)")
    parser.add_argument("--queries", type=int, default=10000, help="number of random queries (default 10000)")
    parser.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    parser.add_argument("--list", action="store_true", help="print the chain names and exit")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the queries")
    parser.add_argument("--tol", type=float, default=1e-5, help="eps per error component (m / rad)")
    parser.add_argument("--timeout-ms", type=float, default=5.0, help="deadline per query (ms)")
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help="comma-separated subset of " + ", ".join(SOLVERS))
    parser.add_argument("--collisions", action="store_true",
                        help="also time tracking_ik with the robot's self-collision model (on and off)")
    parser.add_argument("--urdf", help="URDF file to use instead of the bundled description")


def _stats(ms: List[float], ok: List[bool], rejected: int = 0) -> Dict[str, float]:
    a = np.asarray(ms, dtype=float)
    return {
        "solve_rate": round(100.0 * float(np.mean(ok)), 3) if len(ok) else 0.0,
        "mean_ms": round(float(np.mean(a)), 5) if len(a) else 0.0,
        "median_ms": round(float(np.median(a)), 5) if len(a) else 0.0,
        "p99_ms": round(float(np.percentile(a, 99)), 5) if len(a) else 0.0,
        "rejected": rejected,
    }


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix (numpy, independent of the C++ log map)."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        return 0.5 * w
    if math.pi - angle < 1e-4:  # near pi: axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        k = int(np.argmax(axis))
        axis = B[k] / max(axis[k], 1e-12)
        axis /= np.linalg.norm(axis)
        if np.dot(axis, w) < 0:
            axis = -axis
        return axis * angle
    return w * (angle / (2.0 * math.sin(angle)))


class Checker:
    """The independent check of a claimed solution: limits with slack, per-component pose error <= eps."""

    def __init__(self, chain: Any, eps: float) -> None:
        self.chain = chain
        self.eps = eps
        self.lower = np.asarray(chain.lower) - LIMIT_SLACK
        self.upper = np.asarray(chain.upper) + LIMIT_SLACK
        try:
            chain.kdl_fk(chain.nominal)
            self.fk: Callable[[np.ndarray], np.ndarray] = chain.kdl_fk
            self.fk_name = "KDL ChainFkSolverPos_recursive"
        except ValueError:  # mimic joints: KDL chains cannot express them
            self.fk = chain.fk_matrix
            self.fk_name = "telemoma FK (KDL cannot express this chain)"

    def target(self, q: np.ndarray) -> np.ndarray:
        return self.fk(q)

    def accepts(self, q: np.ndarray, T: np.ndarray) -> bool:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.chain.dof,) or not np.all(np.isfinite(q)):
            return False
        if np.any(q < self.lower) or np.any(q > self.upper):
            return False
        F = self.fk(q)
        if np.any(np.abs(F[:3, 3] - T[:3, 3]) > self.eps):
            return False
        return bool(np.all(np.abs(_rotvec(T[:3, :3] @ F[:3, :3].T)) <= self.eps))


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    if w > 1e-6:
        return np.array([(R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                         (R[1, 0] - R[0, 1]) / (4 * w), w])
    k = int(np.argmax(np.diag(R)))
    i, j = (k + 1) % 3, (k + 2) % 3
    s = math.sqrt(max(0.0, 1.0 + R[k, k] - R[i, i] - R[j, j])) * 2.0
    v = np.zeros(4)
    v[k] = s / 4.0
    v[i] = (R[i, k] + R[k, i]) / s
    v[j] = (R[j, k] + R[k, j]) / s
    v[3] = (R[j, i] - R[i, j]) / s
    return v / np.linalg.norm(v)


def _trac_ik(chain: Any, urdf: str, args: argparse.Namespace) -> Tuple[Optional[Callable], str]:
    """A solve(pos, quat, seed) -> (q, ok) for TRAC-IK, or (None, why not)."""
    try:
        import pytracik  # type: ignore[import-not-found]
    except ImportError as exc:
        return None, f"pytracik does not import ({exc}); pip install pytracik"
    if chain.virtual_planar_base:
        return None, "TRAC-IK cannot express a virtual planar base"
    try:
        solver = pytracik.TRAC_IK(chain.base, chain.tip, urdf, args.timeout_ms * 1e-3, args.tol, pytracik.Speed)
        pytracik.set_joint_limits(solver, [float(v) for v in chain.lower], [float(v) for v in chain.upper])
    except Exception as exc:  # pytracik raises plain RuntimeErrors
        return None, f"pytracik could not load the chain: {exc}"

    def solve(pos: np.ndarray, quat: np.ndarray, seed: np.ndarray) -> Tuple[np.ndarray, bool]:
        r = pytracik.ik(solver, seed, pos[0], pos[1], pos[2], quat[0], quat[1], quat[2], quat[3])
        return np.asarray(r[1:]), bool(r[0] >= 0)

    return solve, ""


def _solvers(chain: Any, urdf: str, names: List[str], args: argparse.Namespace) -> Tuple[Dict[str, Callable], Dict]:
    tol, tmo = args.tol, args.timeout_ms
    out: Dict[str, Callable] = {}
    missing: Dict[str, str] = {}
    for name in names:
        if name == "telemoma":
            out[name] = lambda p, q, s: chain.ik(p, q, s, tol, tmo)
        elif name in ("kdl_nr_jl", "kdl_lma"):
            kind = name[4:]
            try:
                chain.kdl_ik(chain.fk(chain.nominal)[0], chain.fk(chain.nominal)[1], None, kind, tol, tmo)
            except ValueError as exc:
                missing[name] = str(exc)
                continue
            out[name] = lambda p, q, s, kind=kind: chain.kdl_ik(p, q, s, kind, tol, tmo)
        elif name == "trac_ik":
            fn, why = _trac_ik(chain, urdf, args)
            if fn is None:
                missing[name] = why
            else:
                out[name] = fn
    return out, missing


def _progress(msg: str) -> None:
    print("[bench ik] " + msg, file=sys.stderr, flush=True)


def _run_solvers(solvers: Dict[str, Callable], check: Checker, targets: List[np.ndarray], seeds: np.ndarray,
                 timeout_ms: float, label: str) -> Dict[str, Dict[str, float]]:
    out = {}
    poses = [(T[:3, 3].copy(), _quat_xyzw(T[:3, :3])) for T in targets]
    for name, solve in solvers.items():
        t_start = time.perf_counter()
        ms, ok, rejected = [], [], 0
        for (pos, quat), T, seed in zip(poses, targets, seeds):
            t0 = time.perf_counter()
            q, claimed = solve(pos, quat, seed)
            dt_ms = (time.perf_counter() - t0) * 1e3
            good = bool(claimed) and check.accepts(q, T)
            rejected += bool(claimed) and not good
            ms.append(dt_ms)
            ok.append(good and dt_ms <= timeout_ms)
        out[name] = st = _stats(ms, ok, rejected)
        _progress(f"{label} {name:<9} solve {st['solve_rate']:.2f} %  mean {st['mean_ms']:.4f} ms  p99 "
                  f"{st['p99_ms']:.4f} ms  rejected {rejected}  ({time.perf_counter() - t_start:.1f} s)")
    return out


def _tracking_ik(chain: Any, check: Checker, targets: List[np.ndarray], seeds: np.ndarray,
                 collision: Any = None) -> Dict[str, Any]:
    tracker = kin.TrackingIK(chain, weights=kin.default_weights(chain), collision=collision)
    res = kin.TrackingResult()
    ticks_us: List[float] = []
    first_us: List[float] = []
    ticks, converged, in_collision = [], [], []
    for T, q0 in zip(targets, seeds):
        pos, quat = T[:3, 3].copy(), _quat_xyzw(T[:3, :3])
        q = np.array(q0, dtype=float)
        if collision is not None:
            in_collision.append(collision.distance(q)[0] < collision.margin)
        done, t = False, 0
        while t < 200 and not done:
            t0 = time.perf_counter()
            tracker.step(q, pos, quat, 0.01, out=res)
            us = (time.perf_counter() - t0) * 1e6
            ticks_us.append(us)
            if t == 0:
                first_us.append(us)
            q = np.array(res.q)
            t += 1
            done = check.accepts(q, T)
        ticks.append(t)
        converged.append(done)
    a = np.asarray(ticks_us)
    out = {
        "dt_s": 0.01,
        "tick_mean_us": round(float(a.mean()), 3),
        "tick_median_us": round(float(np.median(a)), 3),
        "tick_p99_us": round(float(np.percentile(a, 99)), 3),
        "first_tick_p99_us": round(float(np.percentile(first_us, 99)), 3),
        "converged_rate": round(100.0 * float(np.mean(converged)), 3),
        "mean_ticks": round(float(np.mean(ticks)), 2),
    }
    # The same queries timed inside C++ (the issue's per-tick budget): wall and thread CPU time per tick.
    rows = np.array([np.r_[T[:3, 3], _quat_xyzw(T[:3, :3])] for T in targets])
    cpp = kin.bench_tracking(kin.TrackingIK(chain, weights=kin.default_weights(chain), collision=collision),
                             rows, np.asarray(seeds, dtype=float), 0.01, 200, 1e-5, 1e-5)
    wall, cpu = np.asarray(cpp["tick_us"]), np.asarray(cpp["tick_cpu_us"])
    out["cpp_tick_median_us"] = round(float(np.median(wall)), 3)
    out["cpp_tick_p99_us"] = round(float(np.percentile(wall, 99)), 3)
    out["cpp_tick_cpu_p99_us"] = round(float(np.percentile(cpu, 99)), 3)
    if collision is not None:
        free = ~np.asarray(in_collision, dtype=bool)
        out["seeds_within_margin"] = int(np.sum(~free))
        out["converged_rate_clear_seeds"] = round(100.0 * float(np.mean(np.asarray(converged)[free])), 3) \
            if free.any() else 0.0
        owner = np.repeat(np.arange(len(seeds)), np.asarray(cpp["ticks"]))
        inside = ~free[owner]
        if inside.any():
            out["cpp_tick_p99_us_seeds_within_margin"] = round(float(np.percentile(wall[inside], 99)), 3)
            out["cpp_tick_cpu_p99_us_seeds_within_margin"] = round(float(np.percentile(cpu[inside], 99)), 3)
    return out


def _collision_model(robot: str, chain: Any, urdf: Optional[str]) -> Any:
    from .collision import collision_for

    sc = collision_for(robot, chain, urdf)
    if sc is None:
        return None
    try:
        from telemoma.sim.config import load as load_sim

        home = load_sim(robot).initial_positions
    except Exception:  # the simulator's config is optional here: other joints then sit at 0
        home = {}
    sc.set_positions({k: v for k, v in home.items() if k not in chain.joint_names})
    return sc


def benchmark(robot: str, chain_name: str, queries: int, args: argparse.Namespace,
              urdf: Optional[str] = None) -> Dict[str, Any]:
    urdf_xml = urdf if urdf is not None else kin.bundled_urdf(robot)
    chain = kin.chain_for(robot, chain_name, urdf_xml)
    names = [s.strip() for s in args.solvers.split(",") if s.strip()]
    for s in names:
        if s not in SOLVERS:
            raise ValueError("unknown solver {!r}; expected a subset of {}".format(s, ", ".join(SOLVERS)))
    solvers, missing = _solvers(chain, urdf_xml, names, args)
    check = Checker(chain, args.tol)
    _progress(f"{robot}/{chain_name}: {chain.dof} DoF, {queries} queries, eps {args.tol:g}, deadline "
              f"{args.timeout_ms:g} ms, check FK: {check.fk_name}")
    for name, why in missing.items():
        _progress(f"{name}: not run: {why}")

    configs = chain.random_configurations(queries, args.seed)
    targets = [check.target(q) for q in configs]
    seeds = np.tile(chain.nominal, (queries, 1))
    result: Dict[str, Any] = {
        "robot": robot, "chain": chain_name, "dof": chain.dof, "queries": queries,
        "eps": args.tol, "timeout_ms": args.timeout_ms, "timing": "python caller (binding included)",
        "check_fk": check.fk_name, "not_run": missing,
        "global": _run_solvers(solvers, check, targets, seeds, args.timeout_ms, "global  "),
    }
    rng = np.random.default_rng(args.seed + 1)
    q0 = chain.random_configurations(queries, args.seed + 1)
    perturbed = np.clip(q0 + rng.uniform(-0.02, 0.02, size=q0.shape), chain.lower, chain.upper)
    t_targets = [check.target(q) for q in perturbed]
    result["tracking"] = _run_solvers(solvers, check, t_targets, q0, args.timeout_ms, "tracking")
    result["tracking_ik"] = _tracking_ik(chain, check, t_targets, q0)
    t = result["tracking_ik"]
    _progress(f"tracking_ik tick median {t['tick_median_us']:.2f} us p99 {t['tick_p99_us']:.2f} us (C++: p99 "
              f"{t['cpp_tick_p99_us']:.2f} us wall, {t['cpp_tick_cpu_p99_us']:.2f} us CPU), "
              f"converged {t['converged_rate']:.2f} % in {t['mean_ticks']:.1f} ticks")
    if args.collisions:
        sc = _collision_model(robot, chain, urdf)
        if sc is None:
            result["tracking_ik_collisions"] = None
            _progress(f"--collisions: {robot} has no collision section in its profile")
        else:
            result["tracking_ik_collisions"] = c = _tracking_ik(chain, check, t_targets, q0, sc)
            c["pairs"] = sc.num_pairs
            _progress(f"tracking_ik+collisions tick median {c['tick_median_us']:.2f} us p99 {c['tick_p99_us']:.2f} us "
                      f"(C++: p99 {c['cpp_tick_p99_us']:.2f} us wall, {c['cpp_tick_cpu_p99_us']:.2f} us CPU),"
                      f" converged {c['converged_rate']:.2f} % ({c['converged_rate_clear_seeds']:.2f} % of the "
                      f"{queries - c['seeds_within_margin']} seeds clear of the margin)")
    return result


def _print_table(res: Dict[str, Any]) -> None:
    print(f"{res['robot']}/{res['chain']}  dof {res['dof']}  queries {res['queries']}  eps {res['eps']:g}  "
          f"deadline {res['timeout_ms']:g} ms  ({res['timing']})")
    for scenario in ("global", "tracking"):
        for name, s in res[scenario].items():
            print(f"  {scenario:<8} {name:<9} solve {s['solve_rate']:7.3f} %  mean {s['mean_ms']:.4f}  "
                  f"median {s['median_ms']:.4f}  p99 {s['p99_ms']:.4f} ms  rejected {s['rejected']}")
    for name, why in res["not_run"].items():
        print(f"  {name}: not run: {why}")
    for key in ("tracking_ik", "tracking_ik_collisions"):
        t = res.get(key)
        if t:
            print(f"  {key:<22} tick mean {t['tick_mean_us']:.2f}  median {t['tick_median_us']:.2f}  p99 "
                  f"{t['tick_p99_us']:.2f} us  C++ p99 {t['cpp_tick_p99_us']:.2f} us wall / "
                  f"{t['cpp_tick_cpu_p99_us']:.2f} us CPU  converged {t['converged_rate']:.2f} %  "
                  f"mean ticks {t['mean_ticks']:.1f}")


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
