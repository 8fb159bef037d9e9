"""What an episode's metadata says: who/what/when, per-topic counts and rates, and quality flags."""

import os
import subprocess
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from .writer import TopicCount


def software_version() -> str:
    """`git describe` of the checkout (or the installed package version)."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=here, capture_output=True,
                             text=True, timeout=5)
        if out.returncode == 0 and out.stdout.strip():
            return out.stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        pass
    from .. import __version__

    return str(__version__)


@dataclass
class QualitySettings:
    min_loop_hz: float  # an episode whose control loop ran slower is flagged
    min_camera_hz: Dict[str, float] = field(default_factory=dict)  # topic -> minimum rate


@dataclass
class EpisodeTally:
    """Counted on the writer thread, tick by tick, while an episode runs."""

    ticks: int = 0
    first_tick: float = 0.0
    last_tick: float = 0.0
    stale_while_engaged: int = 0
    stale_parts: Dict[str, int] = field(default_factory=dict)
    overruns_at_start: int = 0
    dropped_at_start: Dict[str, int] = field(default_factory=dict)
    prev_engaged: Dict[str, bool] = field(default_factory=dict)


def topic_table(counts: Dict[str, TopicCount]) -> Dict[str, Dict[str, float]]:
    out = {}
    for topic, c in sorted(counts.items()):
        span = c.last - c.first
        out[topic] = {"messages": c.messages, "rate_hz": round((c.messages - 1) / span, 2) if span > 0 else 0.0,
                      "bytes": c.bytes}
    return out


def quality_flags(tally: EpisodeTally, counts: Dict[str, TopicCount], dropped: Dict[str, int],
                  overruns: int, q: QualitySettings, duration: float) -> List[str]:
    flags = []
    span = tally.last_tick - tally.first_tick
    loop_hz = (tally.ticks - 1) / span if span > 0 else 0.0
    if duration >= 1.0 and loop_hz < q.min_loop_hz:
        flags.append(f"loop_rate_low ({loop_hz:.1f} Hz < {q.min_loop_hz:.1f})")
    for topic, lo in sorted(q.min_camera_hz.items()):
        c = counts.get(topic)
        rate = 0.0 if c is None or c.last <= c.first else (c.messages - 1) / (c.last - c.first)
        if duration >= 1.0 and rate < lo:
            flags.append(f"camera_rate_low ({topic} {rate:.1f} Hz < {lo:.1f})")
    if tally.stale_while_engaged:
        flags.append(f"stale_while_engaged ({tally.stale_while_engaged} ticks)")
    if sum(dropped.values()):
        flags.append(f"dropped_frames ({sum(dropped.values())})")
    return flags


def episode_metadata(base: Dict[str, Any], index: int, outcome: str, start_wall: float, end_wall: float,
                     tally: EpisodeTally, counts: Dict[str, TopicCount], dropped: Dict[str, int], overruns: int,
                     q: QualitySettings, error: Optional[str] = None) -> Dict[str, Any]:
    duration = max(0.0, end_wall - start_wall)
    span = tally.last_tick - tally.first_tick
    meta = dict(base)
    meta.update({
        "index": index,
        "outcome": outcome,
        "start_wall": start_wall,
        "end_wall": end_wall,
        "duration_s": round(duration, 3),
        "ticks": tally.ticks,
        "loop_rate_hz": round((tally.ticks - 1) / span, 2) if span > 0 else 0.0,
        "loop_overruns": overruns,
        "dropped": dict(sorted(dropped.items())),
        "stale_parts": dict(sorted(tally.stale_parts.items())),
        "topics": topic_table(counts),
        "flags": quality_flags(tally, counts, dropped, overruns, q, duration),
    })
    if error:
        meta["recording_error"] = error
    return meta
