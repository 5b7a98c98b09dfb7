"""State estimator: an extended Kalman filter on the kinematic bicycle model (paper Eq. 1) that
fuses delayed localisation fixes with wheel odometry and the measured steering angle.

State ``[x, y, yaw, bx, by]``: the rear-axle pose (m, m, rad) and the localisation's slowly
drifting position bias (m, a random walk). Each control period the filter predicts with the
odometry speed ``v`` and the measured steer ``delta`` over an arc of the bicycle model:

    x' = x + d cos(yaw + d k / 2),  y' = y + d sin(yaw + d k / 2),  yaw' = yaw + d k,
    d = v dt,  k = tan(delta) / l

with process noise from the odometry's speed noise and scale error and from the steering
sensor's uncertainty, and a random walk on the bias. A fix ``z = [x + bx, y + by, yaw] + n``
taken at a past control instant is applied there: the filter rolls back to that instant's
stored estimate, updates, and re-predicts to now with the stored inputs (exact handling of a
latency of whole control periods; fixes are taken at control instants).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control.base import Observation


@dataclass(frozen=True)
class EstimatorNoise:
    """The estimator's noise model (the car's sensor specifications), SI units, 1 sigma."""

    position_sigma_m: float  # fix position noise per axis, m
    heading_sigma_rad: float  # fix heading noise, rad
    bias_walk_m_per_sqrt_s: float  # bias random walk, m/sqrt(s)
    speed_sigma_m_s: float  # odometry speed noise, m/s
    speed_scale_sigma: float  # odometry scale uncertainty (wheel radius), fraction
    steer_sigma_rad: float  # steering sensor uncertainty (offset, deadband, play), rad

    def floored(self) -> EstimatorNoise:
        """Small floors so that a zero-noise spec keeps the filter well conditioned."""
        return EstimatorNoise(max(self.position_sigma_m, 1e-4),
                              max(self.heading_sigma_rad, 1e-4),
                              self.bias_walk_m_per_sqrt_s,
                              max(self.speed_sigma_m_s, 1e-4),
                              max(self.speed_scale_sigma, 1e-3),
                              max(self.steer_sigma_rad, 1e-4))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class BicycleEKF:
    """The filter. ``initial`` is the first fix (x, y, yaw), taken at rest at step 0.

    Parameters
    ----------
    wheelbase : float
        m.
    dt : float
        Control period, s.
    noise : EstimatorNoise
    initial : (x, y, yaw)
        m, m, rad.
    history : int
        Control periods kept for fixes that arrive late (latency up to ``history * dt``).
    """

    def __init__(self, *, wheelbase: float, dt: float, noise: EstimatorNoise,
                 initial: tuple[float, float, float], history: int = 40) -> None:
        self.l, self.dt, self.history = wheelbase, dt, history
        self.noise = noise.floored()
        n = self.noise
        self._r = (n.position_sigma_m**2, n.position_sigma_m**2, n.heading_sigma_rad**2)
        x0 = [float(initial[0]), float(initial[1]), float(initial[2]), 0.0, 0.0]
        P0 = [[0.0] * 5 for _ in range(5)]
        for i in range(3):
            P0[i][i] = self._r[i]
        self.step_index = 0
        # per step k: the estimate at k (before that step's fix) and the input from k to k+1
        self._states: dict[int, tuple[list[float], list[list[float]]]] = {0: (x0, P0)}
        self._inputs: dict[int, tuple[float, float]] = {}
        self._x, self._P = x0, P0

    def _predict(self, x: list[float], P: list[list[float]], v: float, delta: float
                 ) -> tuple[list[float], list[list[float]]]:
        # scalar arithmetic on Python floats: a 5-state filter is cheaper without numpy
        n, dt, wb = self.noise, self.dt, self.l
        k = math.tan(delta) / wb
        d = v * dt
        yaw_mid = x[2] + 0.5 * d * k
        c, s = math.cos(yaw_mid), math.sin(yaw_mid)
        xn = [x[0] + d * c, x[1] + d * s, x[2] + d * k, x[3], x[4]]
        # F = I + fa e0 e2^T + fb e1 e2^T: F P F^T by row then column operations
        fa, fb = -d * s, d * c
        p2 = P[2]
        r0 = [a + fa * b for a, b in zip(P[0], p2, strict=True)]
        r1 = [a + fb * b for a, b in zip(P[1], p2, strict=True)]
        Pn = [r0, r1, list(p2), list(P[3]), list(P[4])]
        for row in Pn:
            row[0] += fa * row[2]
            row[1] += fb * row[2]
        # input Jacobian columns: d (x, y, yaw) / d d and / d k
        g1 = (c - 0.5 * d * k * s, s + 0.5 * d * k * c, k)
        g2 = (-0.5 * d * d * s, 0.5 * d * d * c, d)
        sd = math.hypot(n.speed_sigma_m_s, n.speed_scale_sigma * abs(v)) * dt  # sigma of d, m
        sk = n.steer_sigma_rad / (wb * math.cos(delta) ** 2)  # sigma of k, 1/m
        qd, qk = sd * sd, sk * sk
        for i in range(3):
            row, a1, a2 = Pn[i], qd * g1[i], qk * g2[i]
            for j in range(3):
                row[j] += a1 * g1[j] + a2 * g2[j]
        qb = n.bias_walk_m_per_sqrt_s**2 * dt
        Pn[3][3] += qb
        Pn[4][4] += qb
        return xn, Pn

    def _update(self, x: list[float], P: list[list[float]], z: tuple[float, float, float]
                ) -> tuple[list[float], list[list[float]]]:
        # H = [I3 | bias columns]: H P is rows (0 + 3, 1 + 4, 2) of P
        HP = ([a + b for a, b in zip(P[0], P[3], strict=True)],
              [a + b for a, b in zip(P[1], P[4], strict=True)], P[2])
        r = self._r
        s00, s01, s02 = HP[0][0] + HP[0][3] + r[0], HP[0][1] + HP[0][4], HP[0][2]
        s11, s12 = HP[1][1] + HP[1][4] + r[1], HP[1][2]
        s22 = HP[2][2] + r[2]
        # S^-1 by cofactors (S is symmetric positive definite)
        c00, c01, c02 = s11 * s22 - s12 * s12, s02 * s12 - s01 * s22, s01 * s12 - s02 * s11
        c11, c12 = s00 * s22 - s02 * s02, s01 * s02 - s00 * s12
        c22 = s00 * s11 - s01 * s01
        inv_det = 1.0 / (s00 * c00 + s01 * c01 + s02 * c02)
        Si = ((c00 * inv_det, c01 * inv_det, c02 * inv_det),
              (c01 * inv_det, c11 * inv_det, c12 * inv_det),
              (c02 * inv_det, c12 * inv_det, c22 * inv_det))
        y = (z[0] - x[0] - x[3], z[1] - x[1] - x[4], _wrap(z[2] - x[2]))
        # K = (HP)^T S^-1, one row per state
        K = [[HP[0][i] * Si[0][j] + HP[1][i] * Si[1][j] + HP[2][i] * Si[2][j]
              for j in range(3)] for i in range(5)]
        xn = [x[i] + K[i][0] * y[0] + K[i][1] * y[1] + K[i][2] * y[2] for i in range(5)]
        Pn = [[P[i][j] - K[i][0] * HP[0][j] - K[i][1] * HP[1][j] - K[i][2] * HP[2][j]
               for j in range(5)] for i in range(5)]
        for i in range(5):  # symmetrise
            for j in range(i + 1, 5):
                m = 0.5 * (Pn[i][j] + Pn[j][i])
                Pn[i][j] = Pn[j][i] = m
        return xn, Pn

    def step(self, v: float, delta: float, fixes: list[tuple[int, float, float, float]]
             ) -> None:
        """Advance one control period with the odometry ``v`` (m/s) and measured steer
        ``delta`` (rad) held over it, then apply ``fixes`` (step index, x, y, yaw) that
        arrived during it."""
        k = self.step_index
        self._inputs[k] = (v, delta)
        self.step_index = k + 1
        if fixes and min(f[0] for f in fixes) <= k:
            self.apply_fixes(fixes)  # rolls back and re-predicts through k + 1
        else:
            self._x, self._P = self._predict(self._x, self._P, v, delta)
            self._states[k + 1] = (self._x, self._P)
            self.apply_fixes(fixes)
        old = k + 1 - self.history
        self._states.pop(old, None)
        self._inputs.pop(old, None)

    def apply_fixes(self, fixes: list[tuple[int, float, float, float]]) -> None:
        """Apply fixes taken at past (or the current) control steps, oldest first."""
        if not fixes:
            return
        fixes = sorted(fixes)
        first = fixes[0][0]
        if first not in self._states:
            raise ValueError(f"fix from step {first} is older than the estimator's history "
                             f"({self.history} periods)")
        by_step: dict[int, list] = {}
        for f in fixes:
            by_step.setdefault(f[0], []).append(f[1:])
        x, P = self._states[first]
        for j in range(first, self.step_index + 1):
            if j > first:
                x, P = self._predict(x, P, *self._inputs[j - 1])
            for z in by_step.get(j, ()):
                x, P = self._update(x, P, z)
            self._states[j] = (x, P)
        self._x, self._P = x, P

    def observation(self, t: float, v: float, steer: float) -> Observation:
        """The estimate as the controllers' Observation (odometry speed, measured steer)."""
        x = self._x
        return Observation(t, x[0], x[1], x[2], v, steer)

    @property
    def x(self) -> np.ndarray:
        """The state estimate [x, y, yaw, bx, by] (m, m, rad, m, m)."""
        return np.array(self._x)

    @property
    def P(self) -> np.ndarray:
        """The estimate's covariance, 5 x 5."""
        return np.array(self._P)

    @property
    def pose_sigma(self) -> tuple[float, float, float]:
        """1-sigma uncertainty of x, y (m) and yaw (rad)."""
        P = self._P
        return (math.sqrt(P[0][0]), math.sqrt(P[1][1]), math.sqrt(P[2][2]))
