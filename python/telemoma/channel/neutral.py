"""A fresh start for every part: after an e-stop reset, a deadman re-press or a device's stop, a part
moves again only once its input has been seen at neutral — the rule the arms have (release, then
engage again), for the base, torso, head and grippers.

Neutral is: a zero twist (stick centred, keys released), a zero torso/head delta, an absolute torso or
head target where the part is now, a gripper command at the opening the gripper holds. A part whose
device sends nothing for its staleness timeout, and at least RELEASE_SILENCE_S, counts as released too
(a device that only sends while a key is held); the floor keeps a stream that only stalled (a loaded
machine, a network hiccup of a remote operator holding the stick) from counting as a release. Samples
that are not neutral are dropped, not queued.
"""

import logging
from typing import Callable, Dict, Iterable, Optional

import numpy as np

from .schema import BaseCommand, GripperCommand, HeadCommand, PartCommand, TorsoCommand

log = logging.getLogger("telemoma.channel")

GATED_PARTS = ("base", "torso", "head", "left_gripper", "right_gripper")
TWIST_EPS = 1e-3  # m/s, rad/s
TORSO_EPS_M = 0.02
HEAD_EPS_RAD = 0.05
GRIPPER_EPS = 0.05
RELEASE_SILENCE_S = 0.5  # silence that counts as a release, at least (the base's timeout is 0.15 s)


class FreshStart:
    def __init__(self) -> None:
        self.waiting: Dict[str, float] = {}  # part -> newest of (armed at, last refused sample's stamp)
        self.reason: Dict[str, str] = {}
        self.refs: Dict[str, object] = {}  # where the part is now (absolute torso/head, gripper opening)
        self.refused = 0
        self._told: Dict[str, bool] = {}

    def arm(self, parts: Iterable[str], t: float, reason: str, refs: Optional[Dict[str, object]] = None) -> None:
        parts = [p for p in parts if p in GATED_PARTS]
        for p in parts:
            self.waiting[p] = t
            self.reason[p] = reason
            self._told[p] = False
        self.refs.update(refs or {})

    def admit(self, sample: PartCommand) -> bool:
        """Whether this sample may be used (call with the channel lock held)."""
        part = sample.part
        if part not in self.waiting:
            return True
        if self._neutral(sample):
            del self.waiting[part]
            log.info("%s: input back at neutral after the %s: it moves again", part, self.reason.get(part, "stop"))
            return True
        self.waiting[part] = max(self.waiting[part], float(sample.stamp or 0.0))
        self.refused += 1
        if not self._told.get(part):
            self._told[part] = True
            log.warning("%s: input from %s is not at neutral after the %s: held until it is (centre the stick, "
                        "release the keys)", part, sample.source, self.reason.get(part, "stop"))
        return False

    def expire(self, t: float, timeout: Callable[[str], float]) -> None:
        """Parts whose device has sent nothing for its timeout: released, so the next input is fresh."""
        for part, since in list(self.waiting.items()):
            if t - since > max(timeout(part), RELEASE_SILENCE_S):
                del self.waiting[part]

    def _neutral(self, s: PartCommand) -> bool:
        if isinstance(s, BaseCommand):
            return not s.stop and float(np.max(np.abs(s.twist))) < TWIST_EPS
        if isinstance(s, TorsoCommand):
            if s.delta is not None:
                return abs(s.delta) < 1e-9
            ref = self.refs.get("torso")
            return ref is None or abs(float(s.height) - float(ref)) < TORSO_EPS_M  # type: ignore[arg-type]
        if isinstance(s, HeadCommand):
            if s.relative:
                return s.pan == 0.0 and s.tilt == 0.0
            ref = self.refs.get("head")
            return ref is None or max(abs(s.pan - ref[0]), abs(s.tilt - ref[1])) < HEAD_EPS_RAD  # type: ignore
        if isinstance(s, GripperCommand):
            ref = self.refs.get(s.part)
            return ref is None or abs(s.opening - float(ref)) < GRIPPER_EPS  # type: ignore[arg-type]
        return True
