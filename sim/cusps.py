"""Driving a manoeuvre of several segments to the end of each: the steering set at standstill
before a segment starts, a creep speed floor while a segment has length left, and a stall
watch, as production park assists do.

- **Steering at standstill.** Where a segment starts with a curvature kappa0 (a full-lock arc
  after a cusp), the car first turns its wheels to atan(l kappa0) standing still, brakes on,
  and sets off only once the steer is within ``settle_rad`` of it (or after ``settle_max_s``):
  a tracker starting at zero speed cannot steer the car onto a curved path (at v = 0 the
  bicycle model has no lateral authority), so it would leave the path at once. The steering
  travel done this way is counted in ``standstill_steer_rad``.
- **Creep floor.** While the active segment has more than ``stop_distance_m`` left, the speed
  command is at least ``creep_m_s`` in the segment's direction: a short segment (0.1 m for the
  paper car) whose speed profile never leaves zero is still driven to its end.
- **Stall.** A car standing still for ``stall_s`` with length left on its segment, steering
  settled, ends the run with status ``stalled`` and the reason, well before the timeout.

Lengths and speeds are for the paper car and scale with L / 4.30 m (:meth:`for_vehicle`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parksuite.models import Vehicle
from parksuite.models.paper_numbers import length_scale


@dataclass(frozen=True)
class CuspPolicy:
    """The thresholds (SI units, paper-car scale)."""

    settle_rad: float = 0.01  # steer error at which a segment may start, rad
    settle_max_s: float = 5.0  # longest wait for the steering, s
    creep_m_s: float = 0.10  # speed floor while a segment has length left, m/s
    stop_distance_m: float = 0.02  # remaining length below which the floor lifts, m
    stall_s: float = 5.0  # standstill with length left that ends the run, s

    def for_vehicle(self, vehicle: Vehicle) -> CuspPolicy:
        k = length_scale(vehicle.length)
        return CuspPolicy(self.settle_rad, self.settle_max_s, self.creep_m_s * k,
                          self.stop_distance_m * k, self.stall_s)


class SegmentGuard:
    """One run's cusp handling (see the module docstring)."""

    def __init__(self, policy: CuspPolicy, wheelbase: float, stop_speed_m_s: float) -> None:
        self.p, self.wheelbase, self.stop_speed = policy, wheelbase, stop_speed_m_s
        self.target = 0.0  # steer to set before moving, rad
        self.settled = True
        self._since: float | None = None  # when the segment's settling began, s
        self._still_since: float | None = None  # when the car last stood still, s

    def start_segment(self, reference, t: float) -> None:
        """A segment begins at time ``t`` (s): its initial curvature sets the steer target."""
        kappa0 = float(reference.path.kappa[0]) if reference.path.kappa.size else 0.0
        self.target = math.atan(self.wheelbase * kappa0)
        self.settled, self._since, self._still_since = False, t, None

    def settling(self, t: float, steer: float) -> bool:
        """Whether the car must still stand and steer (measured steer ``steer``, rad)."""
        if not self.settled and (abs(steer - self.target) <= self.p.settle_rad
                                 or t - self._since >= self.p.settle_max_s):
            self.settled = True
        return not self.settled

    def speed(self, v_cmd: float, remaining_m: float, direction: int) -> float:
        """The speed command with the creep floor while ``remaining_m`` (m) is left."""
        if remaining_m > self.p.stop_distance_m and v_cmd * direction < self.p.creep_m_s:
            return direction * self.p.creep_m_s
        return v_cmd

    def stalled(self, t: float, v: float, remaining_m: float) -> str | None:
        """Why the run ends if the car has stood still with length left for ``stall_s``."""
        if abs(v) >= self.stop_speed or remaining_m <= self.p.stop_distance_m \
                or not self.settled:
            self._still_since = None
            return None
        if self._still_since is None:
            self._still_since = t
        if t - self._still_since >= self.p.stall_s:
            return (f"stalled: the car stood still for {self.p.stall_s:g} s at t = {t:.2f} s "
                    f"with {remaining_m:.3f} m of its segment left")
        return None
