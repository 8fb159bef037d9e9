"""Per-part controllers: a robot interface is a composition of these (arm, gripper, torso, head,
base), each behind one small interface. A robot module builds them from its profile and options
(`RosRobot._add_arm`, `_torso_part`, ...); each tick the robot calls `apply(tick)` on every part in
order, and `observe(obs)` when the joint state is new.

What a part needs from its robot (`host`): the joint-state reader (`host.joints`), the arm state
with its staleness rule (`host.arm_q`), `host.count(part, stamp)` for every command sent (metrics
observers hook there), `host.warn_once`, `host.opt` and `host.profile`.
"""

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

NO_BASE_MOTION = np.zeros(3)
NO_BASE_MOTION.setflags(write=False)  # a tick's base_extra until a whole-body arm adds to it (shared)


@dataclass
class Tick:
    """One tick's consolidated action and what the parts pass each other within the tick."""

    action: Any
    t: float
    dt: float
    # base motion asked by whole-body arms; replaced (tick.base_extra = tick.base_extra + v), never written
    base_extra: np.ndarray = field(default_factory=lambda: NO_BASE_MOTION)


class PartController:
    """The interface of every part controller."""

    name = "part"

    def writers(self) -> Sequence[Any]:
        """The writers (and readers) this part owns: start() waits for them, stop() closes them."""
        return ()

    def needed_joints(self) -> Sequence[str]:
        """Joints that must be in the joint state before the robot counts as connected."""
        return ()

    def start(self) -> None:
        """Called once the first state arrived (initialise from the measured state)."""

    def stop(self) -> None:
        """Called at robot stop, after the base's final zero twists, before the writers close."""

    def apply(self, tick: Tick) -> None:
        """Turn this tick's action into commands for this part."""

    def observe(self, obs: Any) -> None:
        """Add this part's state to the observation being built."""
