"""Pure pursuit for reversing (paper Eq. 39): delta = atan(2 l e / ld^2).

The preview point lies |ld| ahead along the path in the direction of travel (behind the car
when reversing, hence the paper's negative ld = -0.5 m); ``e`` is the preview point's lateral
offset in the car frame, positive to the left of the heading. Reversing along the circle through
the rear axle and the preview point that is tangent to the heading needs the same sign of
delta as driving forward on it, so Eq. (39) holds for either sign of ld.

Lateral (tracking) error, used for every metric: the signed distance from the rear-axle
centre to the path, positive to the left of the heading (see ``Reference.nearest``).
"""

from __future__ import annotations

import math

from parksuite.control.base import Command, Observation
from parksuite.control.reference import Reference
from parksuite.models.paper_numbers import PAPER_LD_M


class PurePursuit:
    """Pure-pursuit steering with the reference speed profile.

    Parameters
    ----------
    reference : Reference
    wheelbase : float
        m.
    max_steer : float
        rad; the output is clipped to +/- this.
    preview : float
        Preview distance ld, m (negative: reversing, as in the paper).
    dt : float
        Control period, s (the speed command holds for it).
    """

    def __init__(self, reference: Reference, *, wheelbase: float, max_steer: float,
                 preview: float = PAPER_LD_M, dt: float = 0.05) -> None:
        if preview == 0 or not math.isfinite(preview):
            raise ValueError(f"preview: must be a non-zero distance in m, got {preview}")
        self.ref, self.l, self.max_steer, self.preview = reference, wheelbase, max_steer, preview
        self.dt = dt

    def reset(self) -> None:
        self.ref.reset()

    def step(self, obs: Observation) -> Command:
        _, s, _ = self.ref.nearest(obs.x, obs.y)
        px, py = self._preview_point(s + abs(self.preview))
        dx, dy = px - obs.x, py - obs.y
        e = -math.sin(obs.yaw) * dx + math.cos(obs.yaw) * dy
        delta = math.atan(2.0 * self.l * e / (self.preview * self.preview))
        delta = min(max(delta, -self.max_steer), self.max_steer)
        return Command(steer=delta, speed=self.ref.speed_command(s, self.dt))

    def _preview_point(self, s: float) -> tuple[float, float]:
        """Path point at arc length s; beyond the goal, the straight extension of the path
        along its final tangent (so the preview distance stays |ld| up to the goal)."""
        p = self.ref.path
        over = s - p.length
        if over <= 0.0:
            px, py, _, _ = self.ref.point_at(s)
            return px, py
        tx, ty = p.x[-1] - p.x[-2], p.y[-1] - p.y[-2]
        norm = math.hypot(tx, ty)
        return float(p.x[-1] + over * tx / norm), float(p.y[-1] + over * ty / norm)
