"""Time-parameterised reference along a planned path.

The path is driven at the scenario's reference speed with a trapezoidal profile (accelerate
from rest and stop at the goal at ``accel``). The reference front-wheel angle is
delta_ref = atan(l kappa): the car faces +x with yaw = atan(h'(x)) and reverses (v < 0), so
d(yaw)/dt = -|v| kappa = v kappa, and Eq. (1), d(yaw)/dt = v tan(delta) / l, gives
tan(delta) = l kappa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from parksuite.planner import Path


@dataclass(frozen=True)
class SpeedProfile:
    """Trapezoidal |speed| over a path of ``length`` m: ``cruise`` m/s, ``accel`` m/s^2."""

    length: float
    cruise: float
    accel: float

    @cached_property
    def _phases(self) -> tuple[float, float, float]:
        """(peak speed m/s, accel time s, cruise time s)."""
        peak = min(self.cruise, math.sqrt(self.accel * self.length))
        t_acc = peak / self.accel
        s_cruise = self.length - peak * t_acc
        return peak, t_acc, max(s_cruise, 0.0) / peak

    @property
    def duration(self) -> float:
        _, t_acc, t_cru = self._phases
        return 2 * t_acc + t_cru

    def s_and_speed(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance travelled (m) and |speed| (m/s) at time(s) t (s)."""
        peak, ta, tc = self._phases
        a = self.accel
        t = np.asarray(t, dtype=float)
        t1 = np.minimum(np.maximum(t, 0.0), ta)
        t2 = np.minimum(np.maximum(t - ta, 0.0), tc)
        t3 = np.minimum(np.maximum(t - (ta + tc), 0.0), ta)
        return (0.5 * a * (t1 * t1 - t3 * t3) + peak * (t2 + t3), a * (t1 - t3))

    def s_at(self, t: np.ndarray) -> np.ndarray:
        """Distance travelled at time t (s), m."""
        return self.s_and_speed(t)[0]

    def s_samples(self, t0: float, dt: float, n: int) -> list[float]:
        """Distance travelled (m) at t0 + i dt, i = 0..n-1 (s), as Python floats.

        The same function as :meth:`s_at`, evaluated phase by phase in scalar arithmetic: for
        the dozen samples of a control horizon, numpy's per-call cost would dominate.
        """
        peak, ta, tc = self._phases
        a = self.accel
        t_cruise_end = ta + tc
        s_acc = 0.5 * a * (ta * ta)
        out = []
        for i in range(n):
            t = t0 + i * dt
            if t <= 0.0:
                out.append(0.0)
            elif t <= ta:
                out.append(0.5 * a * (t * t))
            elif t <= t_cruise_end:
                out.append(s_acc + peak * (t - ta))
            else:
                t3 = min(t - t_cruise_end, ta)
                out.append(0.5 * a * (ta * ta - t3 * t3) + peak * (tc + t3))
        return out

    def t_at(self, s: float) -> float:
        """Inverse of :meth:`s_at` (s)."""
        peak, ta, tc = self._phases
        a = self.accel
        s = min(max(s, 0.0), self.length)
        s_acc = 0.5 * a * ta * ta
        if s <= s_acc:
            return math.sqrt(2 * s / a)
        if s <= s_acc + peak * tc:
            return ta + (s - s_acc) / peak
        rem = max(self.length - s, 0.0)
        return self.duration - math.sqrt(2 * rem / a)


class Reference:
    """Reference states and controls along ``path`` for a car of ``wheelbase`` m.

    ``speed`` is signed (negative: reversing); states are (x, y, yaw), controls (v, delta).
    ``segment`` is its index in the manoeuvre (set by :class:`SegmentedReference`).
    """

    segment = 0

    def __init__(self, path: Path, speed: float, accel: float, wheelbase: float) -> None:
        self.path = path
        self.direction = math.copysign(1.0, speed)
        self.profile = SpeedProfile(path.length, abs(speed), accel)
        self.wheelbase = wheelbase
        self.delta = np.arctan(wheelbase * path.kappa)
        self._xy = np.stack([path.x, path.y], axis=1)
        self._ds = float(path.s[1] - path.s[0])  # samples are uniform in s
        self._xl, self._yl, self._sl = path.x.tolist(), path.y.tolist(), path.s.tolist()
        self._rows = np.stack([path.x, path.y, path.yaw, self.delta], axis=1).tolist()
        self._dl = self.delta.tolist()
        self._last = 0

    @property
    def duration(self) -> float:
        return self.profile.duration

    def reset(self) -> None:
        self._last = 0

    def nearest(self, x: float, y: float) -> tuple[int, float, float]:
        """Nearest path sample, by descent from the last match (a car moves a few samples per
        control step), with a full search when the descent ends far from the path.

        Returns (index, s, signed lateral error). The lateral error is the signed distance from
        the point (x, y) to the path, positive to the left of the car's heading (the +x-facing
        tangent of y(x)), measured on the segment through the nearest sample.
        """
        xs, ys = self._xl, self._yl
        n = len(xs)
        i = self._last
        d = (xs[i] - x) ** 2 + (ys[i] - y) ** 2
        while i + 1 < n and (xs[i + 1] - x) ** 2 + (ys[i + 1] - y) ** 2 < d:
            i += 1
            d = (xs[i] - x) ** 2 + (ys[i] - y) ** 2
        while i > 0 and (xs[i - 1] - x) ** 2 + (ys[i - 1] - y) ** 2 < d:
            i -= 1
            d = (xs[i] - x) ** 2 + (ys[i] - y) ** 2
        if d > 0.25:  # more than 0.5 m away: the descent may have stopped in a local minimum
            diff = self._xy - (x, y)
            i = int(np.argmin(np.einsum("ij,ij->i", diff, diff)))
        self._last = i
        return (i, *self._project(i, x, y))

    def _project(self, i: int, x: float, y: float) -> tuple[float, float]:
        xs, ys, ss = self._xl, self._yl, self._sl
        j = min(i, len(xs) - 2)
        dx, dy = xs[j + 1] - xs[j], ys[j + 1] - ys[j]
        seg = math.hypot(dx, dy)
        tx, ty = dx / seg, dy / seg  # unit tangent in the travel direction
        rx, ry = x - xs[j], y - ys[j]
        along = min(max(rx * tx + ry * ty, -ss[j]), ss[-1] - ss[j])
        # the heading faces against travel when reversing: its left is direction * (-ty, tx)
        lateral = self.direction * (-ty * rx + tx * ry)
        return ss[j] + along, lateral

    def point_at(self, s: float) -> tuple[float, float, float, float]:
        """(x, y, yaw, delta_ref) at one arc length s (m), as Python floats."""
        n = len(self._xl)
        u = min(max(s / self._ds, 0.0), n - 1.0)
        i = min(int(u), n - 2)
        w = u - i
        (x0, y0, yaw0, d0), (x1, y1, yaw1, d1) = self._rows[i], self._rows[i + 1]
        return x0 + w * (x1 - x0), y0 + w * (y1 - y0), yaw0 + w * (yaw1 - yaw0), d0 + w * (d1 - d0)

    def speed_command(self, s_now: float, dt: float) -> float:
        """Signed zero-order-hold speed over the next ``dt`` s from the point at ``s_now``:
        (s(t + dt) - s(t)) / dt on the profile, m/s (non-zero at rest at the start)."""
        s0, s1 = self.profile.s_samples(self.profile.t_at(s_now), dt, 2)
        return self.direction * (s1 - s0) / dt

    def horizon(self, s_now: float, n: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Reference states (n + 1, 3) at t(s_now) + i dt and controls (n + 1, 2), i = 0..n.

        The reference speed of sample i is the zero-order-hold speed that carries the car from
        sample i to sample i + 1, (s_{i+1} - s_i) / dt, so that a car at rest at the start of the
        profile is asked to move (the profile's instantaneous speed there is zero).
        """
        t0 = self.profile.t_at(s_now)
        s = self.profile.s_at(t0 + dt * np.arange(n + 2))
        sh = s[:-1]
        p = self.path
        states = np.empty((n + 1, 3))
        states[:, 0] = np.interp(sh, p.s, p.x)
        states[:, 1] = np.interp(sh, p.s, p.y)
        states[:, 2] = np.interp(sh, p.s, p.yaw)
        u = np.empty((n + 1, 2))
        u[:, 0] = np.diff(s)
        u[:, 0] *= self.direction / dt
        u[:, 1] = np.interp(sh, p.s, self.delta)
        return states, u

    def lookahead(self, s_now: float, n: int, dt: float
                  ) -> tuple[tuple[float, float, float], list[float]]:
        """What the MPC needs of :meth:`horizon`, in scalar arithmetic: the first reference
        state (x, y, yaw) and the reference controls of samples 0..n-1 interleaved
        (v_0, delta_0, v_1, delta_1, ...), as Python floats (equal to
        ``horizon(s_now, n, dt)`` to rounding)."""
        s = self.profile.s_samples(self.profile.t_at(s_now), dt, n + 1)
        k = self.direction / dt
        d, last, inv_ds = self._dl, len(self._dl) - 2, 1.0 / self._ds
        controls = []
        for j in range(n):  # 0 <= s <= length: linear interpolation of delta on the samples
            sj = s[j]
            u = sj * inv_ds
            i = int(u)
            if i > last:
                i = last
            controls += (k * (s[j + 1] - sj), d[i] + (u - i) * (d[i + 1] - d[i]))
        x, y, yaw, _ = self.point_at(s[0])
        return (x, y, yaw), controls
