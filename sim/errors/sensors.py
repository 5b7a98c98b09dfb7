"""What the car's sensors make of the true state: localisation fixes (noisy, biased, delayed),
wheel odometry and the steering-angle sensor, and the estimator that fuses them into what the
controller sees.

:class:`Sensing` sits between the plant and the controller. Each control instant it takes the
true :class:`~parksuite.control.Observation`, draws the sensor readings from the profile (all draws
from one seeded generator, in a fixed order) and returns the estimator's state. With a profile whose
localisation and odometry are ideal, no :class:`Sensing` is made and the controller sees the
true state.

- A fix is taken at the control instants spaced ``1 / rate_hz`` apart (the first at t = 0):
  the true pose plus the bias (a random walk per axis) plus the wander (a first-order
  Gauss-Markov process per axis, ``wander_sigma_m`` and ``wander_tau_s``, from a stream of its
  own: :mod:`parksuite.sim.errors.gauss_markov`) plus white noise; it reaches the
  estimator ``latency_s`` later (at the first control instant at or after that time).
- Odometry: ``v_meas = (1 + wheel_radius_error) v + N(0, speed_sigma)``, rounded to the
  report's resolution ``speed_step_m_s``.
- Steering sensor: it reads the actuator side, so a misalignment ``steer_offset_rad`` of the
  wheels (this car's, drawn per seed where the profile says so) is not seen:
  ``delta_meas = delta - steer_offset``, rounded to the report's resolution ``steer_step_rad``.

The estimator (:class:`parksuite.control.estimator.BicycleEKF`) models the wander and estimates the
steering offset, with the profile's offset magnitude as its prior (a range drawn uniformly per
seed has a standard deviation of the range over sqrt 3): it knows the car's tolerances, never
the values drawn for this car.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from parksuite.control import Observation
from parksuite.control.estimator import BicycleEKF, EstimatorNoise
from parksuite.models import Vehicle
from parksuite.sim.errors.actuators import quantise
from parksuite.sim.errors.gauss_markov import GaussMarkov
from parksuite.sim.errors.profiles import Actuation, ErrorProfile

EPS_S = 1e-9  # s, tolerance on control-instant times
DRIVE_ACCEL_M_S2 = 3.0  # the plants' full-drive acceleration, m/s^2 (how fast v can change)


class Sensing:
    """Sensors plus estimator for one run.

    Parameters
    ----------
    profile : ErrorProfile
    rng : numpy Generator
        The run's sensor stream.
    vehicle : Vehicle
    dt : float
        Control period, s.

    The estimator's noise model is the profile's sensor specification plus what the filter's
    inputs cannot know about the motion within a period: the steering moves by up to
    ``max_steer_rate * dt`` and the speed by up to ``DRIVE_ACCEL_M_S2 * dt`` between two
    readings, and the filter integrates their mean; a quarter of each is taken as 1 sigma.
    """

    def __init__(self, profile: ErrorProfile, rng: np.random.Generator, *, vehicle: Vehicle,
                 dt: float, actuation: Actuation | None = None) -> None:
        self.p, self.rng, self.dt = profile, rng, dt
        loc, act, odo = profile.localisation, profile.actuation, profile.odometry
        self.actuation = actuation or act  # this car's (drawn per seed or as given)
        self.fix_period = 1.0 / loc.rate_hz
        self.latency_steps = math.ceil(loc.latency_s / dt - EPS_S)
        self._next_fix_t = 0.0
        self._bias = [0.0, 0.0]
        self._last_bias_t = 0.0
        self._pending: deque = deque()  # (deliver_t, step, x, y, yaw)
        # the fixes' slow wander, from its own stream (the white draws stay as they were)
        self._wander = (GaussMarkov(loc.wander_sigma_m, loc.wander_tau_s,
                                    np.random.default_rng(rng.bit_generator.seed_seq.spawn(1)[0]))
                        if loc.wander_sigma_m > 0 else None)
        # rounding to a step q: uniform error, sigma q / sqrt(12); a range drawn per seed,
        # uniform in [0, a] or +-a: RMS a / sqrt(3)
        ranged = 1.0 / math.sqrt(3.0) if act.per_seed else 1.0
        steer_sigma = math.sqrt((ranged * act.steer_deadband_rad) ** 2
                                + (0.5 * ranged * act.steer_backlash_rad) ** 2
                                + (odo.steer_step_rad**2 + act.steer_command_step_rad**2) / 12
                                + (0.25 * vehicle.max_steer_rate * dt) ** 2)
        speed_sigma = math.sqrt(odo.speed_sigma_m_s**2 + odo.speed_step_m_s**2 / 12
                                + (0.25 * DRIVE_ACCEL_M_S2 * dt) ** 2)
        offset_sigma = abs(act.steer_offset_rad) * ranged
        self.noise = EstimatorNoise(loc.position_sigma_m, loc.heading_sigma_rad,
                                    loc.bias_walk_m_per_sqrt_s, speed_sigma,
                                    abs(odo.wheel_radius_error), steer_sigma,
                                    offset_sigma, loc.wander_sigma_m, loc.wander_tau_s)
        self.wheelbase = vehicle.wheelbase
        self.ekf: BicycleEKF | None = None
        self._step = 0
        self._prev: tuple[float, float] | None = None  # (v, delta) measured at the last step
        self._first: tuple[float, float, float] | None = None  # the fix taken at rest
        self.last_nees = math.nan  # of the pose estimate at the last observe

    def _fix(self, obs: Observation) -> tuple[float, float, float]:
        loc, rng = self.p.localisation, self.rng
        walk = loc.bias_walk_m_per_sqrt_s
        if walk > 0:
            h = obs.t - self._last_bias_t
            if h > 0:
                self._bias[0] += walk * math.sqrt(h) * rng.standard_normal()
                self._bias[1] += walk * math.sqrt(h) * rng.standard_normal()
            self._last_bias_t = obs.t
        sp, sh = loc.position_sigma_m, loc.heading_sigma_rad
        nx, ny, nh = rng.standard_normal(3)
        wx, wy = self._wander.at(obs.t) if self._wander is not None else (0.0, 0.0)
        return (obs.x + self._bias[0] + sp * nx + wx, obs.y + self._bias[1] + sp * ny + wy,
                obs.yaw + sh * nh)

    @property
    def sigma(self) -> tuple[float, float, float]:
        """The estimator's 1-sigma uncertainty of x, y (m) and yaw (rad) now."""
        return self.ekf.pose_sigma if self.ekf is not None else (0.0, 0.0, 0.0)

    def first_fix(self, obs: Observation) -> tuple[float, float, float]:
        """The fix the car takes at rest before the run (x, y, yaw: where it believes it
        stands), drawn once; the first :meth:`observe` starts the filter from it."""
        if self._first is None:
            self._first = self._fix(obs)
            self._next_fix_t += self.fix_period
        return self._first

    def observe(self, obs: Observation) -> Observation:
        """What the controller sees at this control instant, given the true state ``obs``."""
        odo, rng = self.p.odometry, self.rng
        v_meas = quantise((1.0 + odo.wheel_radius_error) * obs.v + odo.speed_sigma_m_s
                          * rng.standard_normal(), odo.speed_step_m_s)
        steer_meas = quantise(obs.steer - self.actuation.steer_offset_rad, odo.steer_step_rad)
        if self.ekf is None:
            fix: tuple[float, float, float] | None = self.first_fix(obs)
        else:
            due = obs.t >= self._next_fix_t - EPS_S
            fix = self._fix(obs) if due else None
            if due:
                self._next_fix_t += self.fix_period
        if self.ekf is None:  # at rest before the run: the first fix initialises the filter
            self.ekf = BicycleEKF(wheelbase=self.wheelbase, dt=self.dt, noise=self.noise,
                                  initial=fix,
                                  history=max(40, self.latency_steps + 4))
        else:
            if fix is not None:
                self._pending.append((obs.t + self.p.localisation.latency_s, self._step, *fix))
            arrived = []
            while self._pending and self._pending[0][0] <= obs.t + EPS_S:
                arrived.append(self._pending.popleft()[1:])
            # the period's motion: the mean of the readings at its two ends (trapezoidal)
            v0, d0 = self._prev
            self.ekf.step(0.5 * (v0 + v_meas), 0.5 * (d0 + steer_meas), arrived)
        self._step += 1
        self._prev = (v_meas, steer_meas)
        self.last_nees = self.ekf.nees(obs.x, obs.y, obs.yaw)
        return self.ekf.observation(obs.t, v_meas, steer_meas)
