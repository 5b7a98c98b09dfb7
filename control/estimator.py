"""State estimator: an extended Kalman filter on the kinematic bicycle model (paper Eq. 1) that
fuses delayed localisation fixes with wheel odometry and the measured steering angle, and
estimates the steering sensor's zero offset.

State ``[x, y, yaw, bx, by, wx, wy, bd]``: the rear-axle pose (m, m, rad); the localisation's
slowly drifting position bias (m, a random walk per axis); its time-correlated wander (m, a
first-order Gauss-Markov process per axis, :mod:`parksuite.sim.errors.gauss_markov`'s model); and
the steering offset ``bd`` (rad: the wheels stand at the measured angle plus ``bd``; constant, with
a prior of the car's alignment tolerance). Each control period the filter predicts with the odometry
speed ``v`` and the steer ``delta = delta_meas + bd`` over an arc of the bicycle model:

    x' = x + d cos(yaw + d k / 2),  y' = y + d sin(yaw + d k / 2),  yaw' = yaw + d k,
    d = v dt,  k = tan(delta) / l

with process noise from the odometry's speed noise and scale error and from the steering
sensor's uncertainty (deadband, play, resolution; not the offset, which is a state). A fix
``z = [x + bx + wx, y + by + wy, yaw] + n`` taken at a past control instant is applied there:
the filter rolls back to that instant's stored estimate, updates, and re-predicts to now with
the stored inputs (exact handling of a latency of whole control periods).

Estimating the offset keeps the filter consistent when the car's steering is misaligned: a
fixed offset folded into white steering noise makes the heading error correlated over the run,
which white noise does not describe (the filter is then overconfident).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from parksuite.control.base import Observation
from parksuite.models.deferred import Deferred

ekf_kernels = Deferred("parksuite.control.ekf_kernels")  # numba: 0.2 s; only a filter needs it

N_STATE = 8
BD = 7  # index of the steering offset


@dataclass(frozen=True)
class EstimatorNoise:
    """The estimator's noise model (the car's sensor specifications), SI units, 1 sigma."""

    position_sigma_m: float  # fix position white noise per axis, m
    heading_sigma_rad: float  # fix heading noise, rad
    bias_walk_m_per_sqrt_s: float  # bias random walk, m/sqrt(s)
    speed_sigma_m_s: float  # odometry speed noise, m/s
    speed_scale_sigma: float  # odometry scale uncertainty (wheel radius), fraction
    steer_sigma_rad: float  # steering sensor's white uncertainty (deadband, play, resolution)
    steer_offset_sigma_rad: float = 0.0  # prior of the steering offset, rad
    wander_sigma_m: float = 0.0  # fixes' Gauss-Markov wander per axis, m
    wander_tau_s: float = 10.0  # its correlation time, s

    def floored(self) -> EstimatorNoise:
        """Small floors so that a zero-noise spec keeps the filter well conditioned."""
        return EstimatorNoise(max(self.position_sigma_m, 1e-4),
                              max(self.heading_sigma_rad, 1e-4),
                              self.bias_walk_m_per_sqrt_s,
                              max(self.speed_sigma_m_s, 1e-4),
                              max(self.speed_scale_sigma, 1e-3),
                              max(self.steer_sigma_rad, 1e-4),
                              self.steer_offset_sigma_rad, self.wander_sigma_m,
                              self.wander_tau_s)


@functools.cache
def _kernels():
    """The filter's predict, update and pose NEES, compiled by numba
    (:mod:`parksuite.control.ekf_kernels`, imported on first use: importing numba costs ~0.2 s)."""
    return ekf_kernels.predict_arc, ekf_kernels.update_fix, ekf_kernels.pose_nees


def load_kernels() -> None:
    """Load (or compile) the filter's kernels now, with a first call of each: a process about
    to fork workers that filter calls it once, and every worker inherits them."""
    x, eye = np.zeros(N_STATE), np.eye(N_STATE)
    predict, update, nees = _kernels()
    predict(x, eye, 0.0, 0.0, 1.0, 0.05, 1.0, eye, 0.0, 0.0, 0.0)
    update(x, eye, 0.0, 0.0, 0.0, np.eye(3))
    nees(x, eye, 0.0, 0.0, 0.0)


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
        self.noise = n = noise.floored()
        self._R = np.diag([n.position_sigma_m**2, n.position_sigma_m**2,
                           n.heading_sigma_rad**2])
        self._phi = math.exp(-dt / n.wander_tau_s)
        q = np.zeros(N_STATE)
        q[3] = q[4] = n.bias_walk_m_per_sqrt_s**2 * dt
        q[5] = q[6] = (1.0 - self._phi**2) * n.wander_sigma_m**2
        self._Q = np.diag(q)
        x0 = np.zeros(N_STATE)
        x0[:3] = initial
        # the first fix holds the pose up to its white noise and the wander (the bias starts
        # at zero); the offset is known to the alignment tolerance
        P0 = np.zeros((N_STATE, N_STATE))
        P0[:3, :3] = self._R
        P0[5, 5] = P0[6, 6] = n.wander_sigma_m**2
        P0[0, 5] = P0[5, 0] = P0[1, 6] = P0[6, 1] = -n.wander_sigma_m**2
        P0[0, 0] += n.wander_sigma_m**2
        P0[1, 1] += n.wander_sigma_m**2
        P0[BD, BD] = n.steer_offset_sigma_rad**2
        self.step_index = 0
        # per step k: the estimate at k (before that step's fix) and the input from k to k+1
        self._states: dict[int, tuple[np.ndarray, np.ndarray]] = {0: (x0, P0)}
        self._inputs: dict[int, tuple[float, float]] = {}
        self._x, self._P = x0, P0

    def _predict(self, x: np.ndarray, P: np.ndarray, v: float, delta_meas: float
                 ) -> tuple[np.ndarray, np.ndarray]:
        n = self.noise
        return _kernels()[0](x, P, v, delta_meas, self.l, self.dt, self._phi, self._Q,
                             n.speed_sigma_m_s, n.speed_scale_sigma, n.steer_sigma_rad)

    def _update(self, x: np.ndarray, P: np.ndarray, z: tuple[float, float, float]
                ) -> tuple[np.ndarray, np.ndarray]:
        return _kernels()[1](x, P, float(z[0]), float(z[1]), float(z[2]), self._R)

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
        return Observation(t, float(x[0]), float(x[1]), float(x[2]), v, steer)

    def nees(self, x: float, y: float, yaw: float) -> float:
        """The normalised estimation error squared of the pose (x, y, yaw) against the true
        one: chi-square with 3 degrees of freedom for a consistent filter."""
        return _kernels()[2](self._x, self._P, float(x), float(y), float(yaw))

    @property
    def x(self) -> np.ndarray:
        """The state estimate [x, y, yaw, bx, by, wx, wy, bd] (m, m, rad, m, m, m, m, rad)."""
        return self._x.copy()

    @property
    def P(self) -> np.ndarray:
        """The estimate's covariance, 8 x 8."""
        return self._P.copy()

    @property
    def pose_sigma(self) -> tuple[float, float, float]:
        """1-sigma uncertainty of x, y (m) and yaw (rad)."""
        P = self._P
        return (math.sqrt(P[0, 0]), math.sqrt(P[1, 1]), math.sqrt(P[2, 2]))
