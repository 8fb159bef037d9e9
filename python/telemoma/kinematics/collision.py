"""Self-collision model of a robot from the `collision` section of its profile (configs/robots/<robot>.yaml).

    collision:
      margin: 0.03          # m the tracking IK keeps between the surfaces of every checked pair (default 0.03)
      influence: 0.05       # m beyond the margin at which a pair becomes a constraint (default 0.05)
      shapes:               # per link, in the link frame: capsules and spheres fitted to its geometry
        base_link:
          - {capsule: [[0.1, 0, 0.1], [-0.1, 0, 0.1]], radius: 0.27}
          - {sphere: [0, 0, 0.2], radius: 0.1}
        arm_left_3_link:
          - {to: arm_left_4_link, radius: 0.06}   # capsule from this link's origin to that link's origin
      groups:               # names for sets of links
        left_arm: [arm_left_3_link, arm_left_4_link]
      pairs:                # what to keep apart: [link or group, link or group]
        - [left_arm, base_link]
      exclude:              # adjacent / never-colliding link pairs removed from the expansion
        - [arm_left_3_link, base_link]

Errors name the file and line. `collision_for(robot, chain)` builds the C++ SelfCollision for one chain.
"""

import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ..config import ConfigError, LoadedYaml, load_yaml

Vec3 = Tuple[float, float, float]
_KEYS = {"margin", "influence", "shapes", "groups", "pairs", "exclude"}


@dataclass(frozen=True)
class ShapeSpec:
    link: str
    a: Optional[Vec3]  # None with `to`: resolved against the URDF
    b: Optional[Vec3]
    radius: float
    to: str = ""


@dataclass(frozen=True)
class CollisionConfig:
    margin: float
    influence: float
    shapes: Tuple[ShapeSpec, ...]
    pairs: Tuple[Tuple[str, str], ...]  # link pairs (groups expanded, exclusions removed)
    path: str = ""


def _vec(y: LoadedYaml, v: Any, keys: Sequence[Any]) -> Vec3:
    if not isinstance(v, list) or len(v) != 3 or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
        raise y.error(f"collision.{'.'.join(map(str, keys))}: expected [x, y, z] (3 finite numbers), got {v!r}",
                      "collision", *keys)
    return (float(v[0]), float(v[1]), float(v[2]))


def _number(y: LoadedYaml, v: Any, keys: Sequence[Any], lo: float, strict: bool) -> float:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and \
        (v > lo if strict else v >= lo)
    if not ok:
        raise y.error(f"collision.{'.'.join(map(str, keys))}: expected a number {'>' if strict else '>='} {lo}, "
                      f"got {v!r}", "collision", *keys)
    return float(v)


def _shape(y: LoadedYaml, link: str, k: int, d: Any) -> ShapeSpec:
    keys = ("shapes", link, k)
    if not isinstance(d, dict):
        raise y.error(f"collision.shapes.{link}[{k}]: expected a mapping with sphere, capsule or to",
                      "collision", *keys)
    kinds = [key for key in ("sphere", "capsule", "to") if key in d]
    unknown = set(d) - {"sphere", "capsule", "to", "radius"}
    if unknown or len(kinds) != 1 or "radius" not in d:
        raise y.error(f"collision.shapes.{link}[{k}]: expected exactly one of sphere, capsule, to, plus radius; "
                      f"got keys {sorted(d)}", "collision", *keys)
    r = _number(y, d["radius"], keys + ("radius",), 0.0, strict=False)
    kind = kinds[0]
    if kind == "sphere":
        c = _vec(y, d["sphere"], keys + ("sphere",))
        return ShapeSpec(link, c, c, r)
    if kind == "capsule":
        pts = d["capsule"]
        if not isinstance(pts, list) or len(pts) != 2:
            raise y.error(f"collision.shapes.{link}[{k}].capsule: expected two points [[x, y, z], [x, y, z]]",
                          "collision", *keys)
        return ShapeSpec(link, _vec(y, pts[0], keys + ("capsule", 0)), _vec(y, pts[1], keys + ("capsule", 1)), r)
    if not isinstance(d["to"], str) or not d["to"]:
        raise y.error(f"collision.shapes.{link}[{k}].to: expected a link name", "collision", *keys)
    return ShapeSpec(link, None, None, r, d["to"])


def _names(y: LoadedYaml, v: Any, keys: Sequence[Any]) -> List[str]:
    if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
        raise y.error(f"collision.{'.'.join(map(str, keys))}: expected a list of names, got {v!r}", "collision", *keys)
    return list(v)


def parse_collision(y: LoadedYaml, section: Any) -> CollisionConfig:
    """Validates the `collision` mapping of the profile in `y`."""
    if not isinstance(section, dict):
        raise y.error("collision: expected a mapping", "collision")
    unknown = sorted(set(section) - _KEYS)
    if unknown:
        raise y.error(f"collision: unknown key {unknown[0]!r}; allowed: {', '.join(sorted(_KEYS))}",
                      "collision", unknown[0])
    margin = _number(y, section.get("margin", 0.03), ("margin",), 0.0, strict=False)
    influence = _number(y, section.get("influence", 0.05), ("influence",), 0.0, strict=True)
    shapes_in = section.get("shapes") or {}
    if not isinstance(shapes_in, dict):
        raise y.error("collision.shapes: expected a mapping link -> list of shapes", "collision", "shapes")
    shapes: List[ShapeSpec] = []
    for link, lst in shapes_in.items():
        if not isinstance(lst, list) or not lst:
            raise y.error(f"collision.shapes.{link}: expected a non-empty list of shapes", "collision", "shapes", link)
        shapes.extend(_shape(y, str(link), k, d) for k, d in enumerate(lst))
    groups_in = section.get("groups") or {}
    if not isinstance(groups_in, dict):
        raise y.error("collision.groups: expected a mapping name -> list of links", "collision", "groups")
    groups: Dict[str, List[str]] = {str(g): _names(y, v, ("groups", g)) for g, v in groups_in.items()}
    with_shapes = {s.link for s in shapes}

    def expand(name: str, keys: Sequence[Any]) -> List[str]:
        links = groups.get(name, [name])
        missing = [ln for ln in links if ln not in with_shapes]
        if missing:
            raise y.error(f"collision.{'.'.join(map(str, keys))}: {missing[0]!r} is neither a group nor a link with "
                          "shapes", "collision", *keys)
        return links

    exclude = set()
    for k, pr in enumerate(section.get("exclude") or []):
        a, b = _names(y, pr, ("exclude", k)) if isinstance(pr, list) and len(pr) == 2 else (None, None)
        if a is None:
            raise y.error(f"collision.exclude[{k}]: expected [link, link]", "collision", "exclude", k)
        exclude.add((a, b))
        exclude.add((b, a))
    pairs: List[Tuple[str, str]] = []
    pairs_in = section.get("pairs") or []
    if not isinstance(pairs_in, list):
        raise y.error("collision.pairs: expected a list of [link or group, link or group]", "collision", "pairs")
    for k, pr in enumerate(pairs_in):
        if not isinstance(pr, list) or len(pr) != 2 or not all(isinstance(x, str) for x in pr):
            raise y.error(f"collision.pairs[{k}]: expected [link or group, link or group], got {pr!r}",
                          "collision", "pairs", k)
        for a in expand(pr[0], ("pairs", k, 0)):
            for b in expand(pr[1], ("pairs", k, 1)):
                if a != b and (a, b) not in exclude and (a, b) not in pairs and (b, a) not in pairs:
                    pairs.append((a, b))
    return CollisionConfig(margin, influence, tuple(shapes), tuple(pairs), y.path if hasattr(y, "path") else "")


def load_collision(robot: str, path: Optional[str] = None) -> Optional[CollisionConfig]:
    """The `collision` section of configs/robots/<robot>.yaml (or `path`); None when it has none."""
    if path is None:
        from ..paths import configs_dir

        path = os.path.join(configs_dir(), "robots", f"{robot}.yaml")
    y = load_yaml(path)
    if not isinstance(y.data, dict):
        raise ConfigError(f"{path}: a robot profile must be a mapping")
    if "collision" not in y.data:
        return None
    cfg = parse_collision(y, y.data["collision"])
    return CollisionConfig(cfg.margin, cfg.influence, cfg.shapes, cfg.pairs, path)


def resolve_shapes(tree: Any, shapes: Sequence[ShapeSpec]) -> List[Tuple[str, Vec3, Vec3, float]]:
    """(link, a, b, radius) with `to` shapes resolved against the URDF tree; ValueError for unknown links."""
    poses: Optional[Dict[str, Any]] = None
    out = []
    links = set(tree.links)
    for s in shapes:
        if s.link not in links:
            raise ValueError(f"collision shape on unknown link {s.link!r} (robot {tree.robot_name!r})")
        if not s.to:
            out.append((s.link, s.a, s.b, s.radius))
            continue
        if s.to not in links:
            raise ValueError(f"collision shape of {s.link!r}: unknown link {s.to!r}")
        # the path s.link -> s.to: fixed joints, the last one may rotate (its child's origin stays put)
        path, link = [], s.to
        while link != s.link:
            j = next((j for j in tree.joints if j.child == link), None)
            if j is None:
                raise ValueError(f"collision shape of {s.link!r}: {s.to!r} is not below {s.link!r}")
            path.append(j)
            link = j.parent
        if any(j.type != "fixed" for j in path[1:]) or path[0].type == "prismatic":
            raise ValueError(f"collision shape of {s.link!r}: the origin of {s.to!r} moves relative to it")
        if poses is None:
            poses = tree.link_poses({})
        b = _origin_in(poses[s.link], poses[s.to])
        out.append((s.link, (0.0, 0.0, 0.0), b, s.radius))
    return out


def collision_for(robot: str, chain: Any, urdf: Optional[str] = None,
                  config: Optional[CollisionConfig] = None, margin: Optional[float] = None) -> Any:
    """The SelfCollision of `chain` from the robot's profile (None when the profile has no collision section)."""
    from . import SelfCollision, UrdfTree, bundled_urdf

    cfg = config if config is not None else load_collision(robot)
    if cfg is None:
        return None
    tree = UrdfTree(urdf if urdf is not None else bundled_urdf(robot))
    shapes = resolve_shapes(tree, cfg.shapes)
    return SelfCollision(tree, chain, shapes, list(cfg.pairs), margin=cfg.margin if margin is None else margin,
                         influence=cfg.influence)


def _origin_in(frame: Any, pose: Any) -> Vec3:
    """The origin of `pose` in `frame` (both rigid 4x4): R^T (p - o) on floats in a fixed order, the
    same bits on every CPU (LAPACK's solve does not give that: its BLAS kernels are chosen per CPU)."""
    m, p = frame.tolist(), pose.tolist()
    d = [p[k][3] - m[k][3] for k in range(3)]
    return tuple(m[0][c] * d[0] + m[1][c] * d[1] + m[2][c] * d[2] for c in range(3))  # type: ignore[return-value]
