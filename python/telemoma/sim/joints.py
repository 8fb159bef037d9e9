"""The simulated robot's joint state, shared by its controllers.

Each joint is written by one controller at a time (its owner): when controllers share joints (Fetch's
arm_with_torso_controller and arm_controller) the one commanded last takes them over and the others
stop, as a controller manager switching conflicting controllers does.
"""

from typing import Dict, List, Optional, Sequence

import numpy as np

from .trajectory import JointLimits
from .urdf_model import UrdfModel


class JointStore:
    def __init__(self, model: UrdfModel, initial: Dict[str, float]) -> None:
        self.model = model
        self.names: List[str] = [j.name for j in model.independent()]
        self.index: Dict[str, int] = {n: i for i, n in enumerate(self.names)}
        unknown = sorted(set(initial) - set(self.index))
        if unknown:
            raise ValueError(f"initial_positions: {unknown} are not movable, non-mimic joints of the URDF")
        self.lower = np.array([model.joints[n].lower for n in self.names])
        self.upper = np.array([model.joints[n].upper for n in self.names])
        self.max_vel = np.array([model.joints[n].velocity for n in self.names])
        self.position = np.zeros(len(self.names))
        for n, v in initial.items():
            i = self.index[n]
            if not self.lower[i] <= v <= self.upper[i]:
                raise ValueError(f"initial_positions: {n} = {v} is outside [{self.lower[i]}, {self.upper[i]}]")
            self.position[i] = v
        # joints without an initial value start at 0 clipped into their range
        for n, i in self.index.items():
            if n not in initial:
                self.position[i] = float(np.clip(0.0, self.lower[i], self.upper[i]))
        self.velocity = np.zeros(len(self.names))
        self.owner: List[Optional[object]] = [None] * len(self.names)

    def indices(self, joints: Sequence[str]) -> np.ndarray:
        missing = [j for j in joints if j not in self.index]
        if missing:
            raise ValueError(f"joints {missing} are not movable, non-mimic joints of the URDF")
        return np.array([self.index[j] for j in joints], dtype=int)

    def limits(self, idx: np.ndarray) -> JointLimits:
        return JointLimits(self.lower[idx], self.upper[idx], self.max_vel[idx])

    def claim(self, who: object, idx: np.ndarray) -> List[object]:
        """Make `who` the owner of `idx`; returns the previous owners it displaced."""
        displaced = []
        for i in idx:
            prev = self.owner[i]
            if prev is not None and prev is not who and prev not in displaced:
                displaced.append(prev)
            self.owner[i] = who
        return displaced

    def release(self, who: object) -> None:
        for i, o in enumerate(self.owner):
            if o is who:
                self.owner[i] = None
                self.velocity[i] = 0.0

    def owns(self, who: object, idx: np.ndarray) -> bool:
        return all(self.owner[i] is who for i in idx)

    def write(self, idx: np.ndarray, pos: np.ndarray, vel: np.ndarray) -> None:
        self.position[idx] = pos
        self.velocity[idx] = vel

    def all_positions(self) -> Dict[str, float]:
        """Every movable joint including mimics (HSR torso = 0.5 x arm_lift), for joint_states and tf."""
        return self.model.resolve_mimics(dict(zip(self.names, self.position.tolist())))

    def all_velocities(self) -> Dict[str, float]:
        vel = dict(zip(self.names, self.velocity.tolist()))
        for j in self.model.joints.values():
            if j.mimic and j.mimic[0] in vel:
                vel[j.name] = vel[j.mimic[0]] * j.mimic[1]
        return vel
