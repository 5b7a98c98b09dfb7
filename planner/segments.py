"""Paths of several segments: each driven in one direction, joined at cusps where the car stops
and changes gear.

A :class:`Segment` is a direction (+1 forward, -1 reverse) and its arc-length samples
(:class:`parksuite.planner.path.Path`, in the order of travel, ``s`` from 0 at the segment's start).
The car faces +x along every segment with yaw = atan(y'(x)); the curvature is that of y(x), so the
reference steer is atan(l kappa) in either direction, and a segment that ends with the next
one's heading and curvature hands over without steering at standstill.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parksuite.models.criteria import gear_changes
from parksuite.planner.path import Path

JSON_STEP_M = 0.05  # spacing of the samples in plan --json, m (the paths are sampled at 0.01 m)


@dataclass(frozen=True)
class Segment:
    direction: int  # +1 forward, -1 reverse
    path: Path

    @property
    def length(self) -> float:
        return self.path.length

    @property
    def kappa_max(self) -> float:
        return float(np.abs(self.path.kappa).max())

    def to_dict(self) -> dict:
        p = self.path
        step = max(1, round(JSON_STEP_M / max(float(p.s[1] - p.s[0]), 1e-9))) if len(p) > 1 \
            else 1
        idx = list(range(0, len(p), step))
        if idx[-1] != len(p) - 1:
            idx.append(len(p) - 1)
        return {"direction": "forward" if self.direction > 0 else "reverse",
                "length_m": self.length, "kappa_max": self.kappa_max,
                "samples": [[float(p.x[i]), float(p.y[i]), float(p.yaw[i]), float(p.kappa[i]),
                             float(p.s[i])] for i in idx]}


def directions(segments: tuple[Segment, ...]) -> list[int]:
    return [s.direction for s in segments]


class SegmentedPlan:
    """What a plan of driving segments derives from its ``segments`` (mixed into the search's
    and the planner plugins' results)."""

    segments: tuple[Segment, ...]

    @property
    def path_segments(self) -> tuple[Segment, ...]:
        return self.segments

    @property
    def gear_changes(self) -> int:
        return gear_changes([s.direction for s in self.segments])

    @property
    def kappa_max(self) -> float:
        return max((s.kappa_max for s in self.segments), default=float("nan"))

    @property
    def path_length(self) -> float:
        return sum(s.length for s in self.segments)

