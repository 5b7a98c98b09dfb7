"""Tracking a path of several segments: one reference and one tracker per segment, switched at
the cusps.

Each segment's :class:`Reference` has its own speed profile, signed by the segment's direction,
which stops at the segment's end. The closed loop (``parksuite.sim.loop``) drives the active
segment; when the car is at its end (within the loop's end tolerance) and stopped, it calls
:meth:`SegmentedReference.advance` and :meth:`SegmentSequencer.advance`: the direction and the
reference switch and the car sets off on the next segment. Arc length ``s`` counts from the
start of the whole manoeuvre (the segments' lengths before the active one, plus the distance
along it).
"""

from __future__ import annotations

import copy

from parksuite.control.base import Command, Observation
from parksuite.control.reference import Reference


class SegmentedReference:
    """References of consecutive segments; the one being driven is :attr:`active`."""

    is_segmented = True

    def __init__(self, refs: list[Reference]) -> None:
        if not refs:
            raise ValueError("refs: need at least one segment")
        self.refs = refs
        for k, r in enumerate(refs):
            r.segment = k
        self.offsets = [0.0]
        for r in refs[:-1]:
            self.offsets.append(self.offsets[-1] + r.path.length)
        self.k = 0

    @property
    def active(self) -> Reference:
        return self.refs[self.k]

    @property
    def is_last(self) -> bool:
        return self.k == len(self.refs) - 1

    @property
    def length(self) -> float:
        """Total arc length of the manoeuvre, m."""
        return self.offsets[-1] + self.refs[-1].path.length

    @property
    def segment_end(self) -> float:
        """Arc length at the active segment's end, m."""
        return self.offsets[self.k] + self.active.path.length

    @property
    def duration(self) -> float:
        """Sum of the segments' profile durations, s (the stops at the cusps not included)."""
        return sum(r.duration for r in self.refs)

    def reset(self) -> None:
        self.k = 0
        for r in self.refs:
            r.reset()

    def __copy__(self) -> SegmentedReference:
        """An independent copy (each reference keeps its own search state)."""
        out = SegmentedReference([copy.copy(r) for r in self.refs])
        out.k = self.k
        return out

    def advance(self) -> None:
        if not self.is_last:
            self.k += 1

    def nearest(self, x: float, y: float) -> tuple[int, float, float]:
        i, s, lat = self.active.nearest(x, y)
        return i, self.offsets[self.k] + s, lat

    def point_at(self, s: float):
        return self.active.point_at(s - self.offsets[self.k])


class SegmentSequencer:
    """One tracker per segment; steps the active one."""

    def __init__(self, trackers: list) -> None:
        self.trackers = trackers
        self.k = 0

    @property
    def cfg(self):  # the MPC's settings (the same for every segment), for the run's record
        return getattr(self.trackers[0], "cfg", None)

    def reset(self) -> None:
        self.k = 0
        for t in self.trackers:
            t.reset()

    def advance(self) -> None:
        if self.k < len(self.trackers) - 1:
            self.k += 1

    def step(self, obs: Observation) -> Command:
        return self.trackers[self.k].step(obs)
