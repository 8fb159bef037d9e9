"""Self-collision avoidance in the tracking IK (C++ SelfCollision) and its profile configuration.

Scripted hand streams drive Tiago's left hand straight at the right hand, the torso and the base, and
HSR's hand at its base: without the collision model the tracked arm comes closer than the margin (for
Tiago it goes into the obstacle); with it the nearest checked pair never comes closer than the margin,
the hand keeps tracking the target in the directions the obstacle leaves free (within 5 mm), and the
step reports `collision`. The start configurations are fixed scenarios (found by sampling); on other
configurations the free-direction error can be larger where several pairs hold the arm at once.
"""

import math

import numpy as np
import pytest
import yaml

from telemoma import kinematics as kin
from telemoma.config import ConfigError, load_yaml
from telemoma.kinematics.collision import CollisionConfig, collision_for, load_collision, parse_collision
from telemoma.paths import project_root

SIM_INIT = {r: yaml.safe_load(open(f"{project_root()}/python/telemoma/sim/robots/{r}.yaml"))["initial_positions"]
            for r in ("tiago", "hsr")}


_ENV = {}  # id(SelfCollision) -> (robot, positions of the joints outside the chain) for _contact_normals


def _contact_normals(chain, sc):
    """q -> unit normals (obstacle to arm) of every checked pair within margin + 5 mm of contact: one
    single-pair model per pair, so that the free directions are those none of the touching pairs blocks."""
    robot, others = _ENV[id(sc)]
    cfg = load_collision(robot)
    singles = []
    for pr in cfg.pairs:
        one = collision_for(robot, chain, config=CollisionConfig(cfg.margin, cfg.influence, cfg.shapes, (pr,)))
        if one.num_pairs:
            one.set_positions(others)
            singles.append(one)

    def normals(q):
        out = []
        for one in singles:
            d, _, a, o = one.closest(q)
            if d < sc.margin + 5e-3 and np.linalg.norm(a - o) > 1e-9:
                out.append((a - o) / np.linalg.norm(a - o))
        return out
    return normals


def _free_part(e, normals):
    """|e minus its projection on the cone of the directions into the obstacles (-normals)|: the part of
    the tracking error no touching pair blocks (exact: the projection lies on a face of <= 3 generators)."""
    from itertools import combinations

    best = float(np.linalg.norm(e))
    G = [-np.asarray(n) for n in normals]
    for k in (1, 2, 3):
        for sub in combinations(G, k):
            A = np.array(sub).T
            lam, *_ = np.linalg.lstsq(A, e, rcond=None)
            if np.all(lam >= -1e-12):
                best = min(best, float(np.linalg.norm(e - A @ lam)))
    return best


def _tiago_left(right_shift=0.0):
    """Left chain, its collision model (others at the simulator's home pose; the right hand moved
    `right_shift` m toward the middle) and the left arm's home configuration."""
    init = SIM_INIT["tiago"]
    left, right = kin.chain_for("tiago", "left"), kin.chain_for("tiago", "right")
    sc = collision_for("tiago", left)
    others = {k: v for k, v in init.items() if k not in left.joint_names}
    if right_shift:
        q_r = np.array([init[n] for n in right.joint_names])
        p, quat = right.fk(q_r)
        q_r2, ok = right.ik(p + [0.0, right_shift, 0.0], quat, q_r)
        assert ok
        others.update(zip(right.joint_names, q_r2))
    sc.set_positions(others)
    _ENV[id(sc)] = ("tiago", others)
    return left, sc, np.array([init[n] for n in left.joint_names])


def _stream_line(chain, q0, goal_pos, ticks):
    """Target poses: a straight line from FK(q0) to goal_pos (orientation kept), then held."""
    p0, quat = chain.fk(q0)
    for k in range(ticks):
        yield p0 + min(1.0, k / (0.6 * ticks)) * (np.asarray(goal_pos) - p0), quat


def _stream_joints(chain, q0, q1, ticks):
    """Target poses: FK along the joint-space line q0 -> q1 (a recorded-like hand stream), then held."""
    for k in range(ticks):
        yield chain.fk(q0 + min(1.0, k / (0.6 * ticks)) * (q1 - q0))


def _track(chain, q0, stream, sc, use_collision, weights=None, virtual=False):
    """Runs the tracking IK over the stream; returns (min distance, worst free-direction error, hits)."""
    ik = kin.TrackingIK(chain, weights=weights, posture=q0, collision=sc if use_collision else None)
    res = kin.TrackingResult()
    q = q0.copy()
    dmin, worst_free, hits = math.inf, 0.0, 0
    normals = _contact_normals(chain, sc) if use_collision and id(sc) in _ENV else None
    for pos, quat in stream:
        ik.step(q, pos, quat, 0.01, out=res)
        q = np.array(res.q)
        assert np.all(q >= chain.lower - 1e-12) and np.all(q <= chain.upper + 1e-12)
        d, pair, c_arm, c_obst = sc.closest(q)
        dmin = min(dmin, d)
        hits += bool(res.collision)
        if use_collision:
            # free directions: orthogonal to the contact normals of every pair touching the margin (the
            # nearest pair's alone without the per-pair models)
            ns = normals(q) if normals is not None else []
            if not ns:
                ns = [(c_arm - c_obst) / max(np.linalg.norm(c_arm - c_obst), 1e-12)]
            e = np.asarray(pos) - chain.fk(q)[0]
            worst_free = max(worst_free, _free_part(e, ns))
    return dmin, worst_free, hits


def _check(chain, q0, make_stream, sc, weights=None):
    d_free, _, _ = _track(chain, q0, make_stream(), sc, False, weights)
    assert d_free < sc.margin, f"without the model the stream must come closer than the margin ({d_free})"
    d, free_err, hits = _track(chain, q0, make_stream(), sc, True, weights)
    assert d >= sc.margin, f"min distance {d:.4f} m below the margin {sc.margin} m"
    assert free_err <= 5e-3, f"tracking error along the free directions {free_err * 1e3:.1f} mm"
    assert hits > 0  # the step reported that a collision constraint held it back


def test_tiago_left_hand_at_the_right_hand():
    left, sc, q0 = _tiago_left(right_shift=0.17)
    right = kin.chain_for("tiago", "right")
    q_r = np.array([SIM_INIT["tiago"][n] for n in right.joint_names])
    goal = right.fk(q_r)[0] + [0.0, 0.17, 0.0]  # where the right hand now is
    _check(left, q0, lambda: _stream_line(left, q0, goal, 300), sc)


# Start configurations of the left arm with the gripper 7-20 cm from the torso / the base, nearest pair
# (gripper, obstacle), found by sampling the collision model. The stream pushes the hand straight at
# the obstacle (1 cm into it) and then slides it 4 cm along the surface.
START = {
    "torso_fixed_link": [-0.042, 0.186, 3.678, 1.785, 1.279, -1.14, -0.071],
    "base_link": [1.347, 0.917, 1.904, 1.04, 1.152, -1.184, 1.284],
}


def _stream_push_slide(chain, q_start, n, depth, tangent, ticks=300):
    p0, quat = chain.fk(q_start)
    for k in range(ticks):
        yield p0 - min(1.0, k / 100) * depth * n + max(0.0, min(1.0, (k - 150) / 100)) * 0.04 * tangent, quat


@pytest.mark.parametrize("obstacle", sorted(START))
def test_tiago_left_hand_at_the_torso_and_the_base(obstacle):
    left, sc, _ = _tiago_left()
    q_start = np.array(START[obstacle])
    d, pair, c_arm, c_obst = sc.closest(q_start)
    assert pair == ("gripper_left_base_link", obstacle) and 0.05 < d < 0.25
    n = (c_arm - c_obst) / np.linalg.norm(c_arm - c_obst)  # from the obstacle to the hand
    # along the surface: down the (vertical) torso, sideways over the base
    tangent = np.cross(n, [0.0, 1.0, 0.0]) if obstacle == "base_link" else np.array([0.0, 0.0, -1.0])
    tangent /= np.linalg.norm(tangent)
    depth = d + 0.01  # straight through the margin, 1 cm into the obstacle
    _check(left, q_start, lambda: _stream_push_slide(left, q_start, n, depth, tangent), sc)


def test_hsr_hand_toward_the_base():
    """HSR's hand pushed straight down at its base, then slid 4 cm forward (the arm chain: on the
    whole-body chain the IK moves the virtual base out of the way instead)."""
    chain = kin.chain_for("hsr", "arm")
    sc = collision_for("hsr", chain)
    sc.set_positions({k: v for k, v in SIM_INIT["hsr"].items() if k not in chain.joint_names})
    q_start = np.array([0.561, -2.433, 0.041, -1.503, -1.045])
    d, pair, _, _ = sc.closest(q_start)
    assert pair == ("hand_palm_link", "base_link") and 0.1 < d < 0.25
    down = np.array([0.0, 0.0, 1.0])
    stream = lambda: _stream_push_slide(chain, q_start, down, d + 0.01, np.array([1.0, 0.0, 0.0]))  # noqa: E731
    _check(chain, q_start, stream, sc, kin.default_weights(chain))


def test_profiles_declare_pairs_and_the_default_margin():
    for robot in ("tiago", "hsr", "fetch"):
        cfg = load_collision(robot)
        assert cfg is not None and cfg.margin == pytest.approx(0.03) and cfg.pairs
        assert all(a != b for a, b in cfg.pairs)
    tiago = load_collision("tiago")
    assert ("arm_left_3_link", "torso_lift_link") not in tiago.pairs  # excluded: adjacent
    assert ("gripper_left_base_link", "gripper_right_base_link") in tiago.pairs
    # within one arm: the wrist and gripper off the upper arm / shoulder (not the adjacent links)
    assert ("gripper_left_base_link", "arm_left_1_link") in tiago.pairs
    assert ("arm_left_7_link", "arm_left_3_link") in tiago.pairs
    assert ("arm_left_7_link", "arm_left_6_link") not in tiago.pairs
    fetch = load_collision("fetch")
    assert ("gripper_link", "torso_lift_link") in fetch.pairs and ("gripper_link", "shoulder_pan_link") in fetch.pairs


@pytest.mark.parametrize("robot,chains", [("tiago", ("left", "right", "left_torso", "right_torso")),
                                          ("hsr", ("whole_body",)), ("fetch", ("arm", "arm_torso"))])
def test_home_pose_is_clear_of_the_margin(robot, chains):
    """The simulator's home pose keeps every checked pair (body and within-arm) beyond the margin."""
    init = yaml.safe_load(open(f"{project_root()}/python/telemoma/sim/robots/{robot}.yaml"))["initial_positions"]
    for name in chains:
        chain = kin.chain_for(robot, name)
        sc = collision_for(robot, chain)
        sc.set_positions({k: v for k, v in init.items() if k not in chain.joint_names})
        d, pair = sc.distance(np.array([init.get(n, 0.0) for n in chain.joint_names]))
        assert d > sc.margin, f"{robot}/{name}: {pair} {d:.3f} m at home"


def test_fetch_hand_at_its_torso():
    """Fetch's hand driven into its torso stops at the margin (fitted capsules of the Fetch meshes)."""
    init = yaml.safe_load(open(f"{project_root()}/python/telemoma/sim/robots/fetch.yaml"))["initial_positions"]
    arm = kin.chain_for("fetch", "arm")
    sc = collision_for("fetch", arm)
    sc.set_positions({k: v for k, v in init.items() if k not in arm.joint_names})
    q0 = np.array([init[n] for n in arm.joint_names])
    d, pair, c_arm, c_obst = sc.closest(q0)
    n = (c_arm - c_obst) / np.linalg.norm(c_arm - c_obst)
    p0, quat = arm.fk(q0)
    stream = [(p0 - min(1.0, k / 100) * (d + 0.05) * n, quat) for k in range(250)]
    d_free, _, _ = _track(arm, q0, iter(stream), sc, False)
    assert d_free < sc.margin
    d_on, _, hits = _track(arm, q0, iter(stream), sc, True)
    assert d_on >= sc.margin and hits > 0


@pytest.mark.parametrize("bad,message", [
    ("margin: -1", r"collision.margin: expected a number >= 0"),
    ("shapes: {base_link: [{sphere: [0, 0], radius: 0.1}]}",
     r"collision.shapes.base_link.0.sphere: expected \[x, y, z\]"),
    ("shapes: {base_link: [{cube: 1, radius: 0.1}]}", r"expected exactly one of sphere, capsule, to"),
    ("pairs: [[nolink, base_link]]\n  shapes: {base_link: [{sphere: [0, 0, 0], radius: 0.1}]}",
     r"'nolink' is neither a group nor a link with shapes"),
    ("surprise: 1", r"unknown key 'surprise'"),
])
def test_collision_config_errors_name_file_and_line(tmp_path, bad, message):
    path = tmp_path / "robot.yaml"
    path.write_text("name: x\ncollision:\n  " + bad + "\n")
    y = load_yaml(str(path))
    pattern = r"robot.yaml:\d+: " + message if "collision." in message else message
    with pytest.raises(ConfigError, match=pattern):
        parse_collision(y, y.data["collision"])


def test_shapes_on_unknown_links_and_moving_to_links_are_refused():
    chain = kin.chain_for("tiago", "left")
    tree = kin.UrdfTree(kin.bundled_urdf("tiago"))
    with pytest.raises(ValueError, match="unknown link"):
        kin.SelfCollision(tree, chain, [("nolink", (0, 0, 0), (0, 0, 0), 0.1)], [])
    from telemoma.kinematics.collision import ShapeSpec, resolve_shapes

    with pytest.raises(ValueError, match="moves relative"):  # arm_left_5 is two moving joints below arm_left_3
        resolve_shapes(tree, [ShapeSpec("arm_left_3_link", None, None, 0.05, "arm_left_5_link")])
    with pytest.raises(ValueError, match="radius"):
        kin.SelfCollision(tree, chain, [("base_link", (0, 0, 0), (0, 0, 0), -1.0)], [])


def test_arm_tracker_reports_clamped_collision():
    """The robot interface's tracker: operator deltas push the left hand at the right hand; the tracker
    says `clamped == "collision"` (the observation reports it per part) and the hand keeps the margin."""
    from telemoma.channel.schema import ArmAction
    from telemoma.robots.arm import ArmSettings, ArmTracker

    left, sc, q0 = _tiago_left(right_shift=0.17)
    right = kin.chain_for("tiago", "right")
    q_r = np.array([SIM_INIT["tiago"][n] for n in right.joint_names])
    p, quat = right.fk(q_r)
    q_r2, _ = right.ik(p + [0.0, 0.17, 0.0], quat, q_r)
    others = dict(zip(right.joint_names, (float(v) for v in q_r2)))
    ik = kin.TrackingIK(left, posture=q0, collision=sc)
    tr = ArmTracker("left", left, ik, ArmSettings(), environment=lambda: others)
    q = q0.copy()
    seen = set()
    for k in range(150):
        act = ArmAction(mode="delta", delta=np.array([0.0, -0.004, 0.0, 0.0, 0.0, 0.0]), engaged=True,
                        reanchor=(k == 0))
        q_cmd = tr.step(act, q, 0.01)
        assert q_cmd is not None
        q = q_cmd
        seen.add(tr.clamped)
        assert sc.distance(q)[0] >= sc.margin
    assert "collision" in seen and tr.clamped == "collision" and tr.collision_ticks > 0
