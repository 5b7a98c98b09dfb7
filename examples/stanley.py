"""A third path tracker, loaded only through the controller plugin interface.

    parksuite track --controller parksuite.examples.stanley:Stanley

Forward segments: Stanley's front-axle law (Thrun et al., "Stanley: The robot that won the
DARPA Grand Challenge", J. Field Robotics 23(9), 2006, sec. 9.2)::

    delta = -theta_e - atan(k e_fa / (k_soft + |v|))

with ``e_fa`` the front axle's lateral offset from the path (m, positive left of the path's
heading) and ``theta_e`` the heading error (rad).

Reversing segments (every segment of the paper's manoeuvre): the rear-wheel-feedback law of
Paden et al., "A survey of motion planning and control techniques for self-driving urban
vehicles", IEEE Trans. Intelligent Vehicles 1(1), 2016, sec. V-B, with the error at the rear
axle::

    omega = v kappa cos(theta_e) / (1 - kappa e) - k_theta |v| theta_e
            - k_e v sin(theta_e) / theta_e * e,      delta = atan(l omega / v)

Why not Stanley's law in reverse: its convergence rests on the steered axle leading. Reversing,
the front axle trails; with delta = -theta_e + ... the heading obeys d(theta_e)/dt =
-|v| tan(delta) / l ~ +|v| theta_e / l, which grows: the law steers the car away from the
path. The rear-wheel law linearises to e'' + k_theta e' + k_e e = 0 per unit distance for
either sign of v (d e / ds = theta_e, d theta_e / ds = -k_theta theta_e - k_e e), so it
converges in reverse as it does forward; and since every term of omega carries v, delta =
atan(l (omega / v)) needs no division by a speed that passes through zero at a cusp.

Gains scale with the wheelbase l: the error decays over a distance of about ``DECAY_WB`` l,
critically damped (k_e = 1 / L0^2, k_theta = 2 / L0, L0 = DECAY_WB l), so the same law serves
the paper car (l = 2.6 m) and the Apollo kit.
"""

from __future__ import annotations

import math

import numpy as np

from parksuite.control import Command, Observation, Reference
from parksuite.models import Vehicle

DECAY_WB = 0.6  # the error's decay distance L0, in wheelbases (dimensionless)
K_STANLEY = 2.5  # Stanley's cross-track gain k, 1/s
K_SOFT_M_S = 0.5  # Stanley's softening speed, m/s


class Stanley:
    """Stanley's law forward, rear-wheel feedback in reverse (see the module docstring).

    Parameters
    ----------
    reference : Reference
        One segment's path and speed profile.
    vehicle : Vehicle
        ``wheelbase`` m and ``max_steer`` rad are used.
    dt : float
        Control period, s.
    decay_wb : float
        The rear-wheel law's error decay distance, in wheelbases.
    """

    def __init__(self, reference: Reference, vehicle: Vehicle, *, dt: float,
                 decay_wb: float = DECAY_WB) -> None:
        if not decay_wb > 0:
            raise ValueError(f"decay_wb: must be a positive number of wheelbases, got {decay_wb}")
        self.ref, self.dt = reference, dt
        self.l, self.max_steer = vehicle.wheelbase, vehicle.max_steer
        length = decay_wb * self.l
        self.k_e, self.k_theta = 1.0 / length**2, 2.0 / length  # 1/m^2, 1/m
        p = reference.path
        self._xy = np.stack([p.x, p.y], axis=1)

    def reset(self) -> None:
        self.ref.reset()

    def _errors(self, x: float, y: float, yaw: float, i: int) -> tuple[float, float, float]:
        """(lateral offset m, heading error rad, curvature 1/m) against path sample ``i``."""
        p = self.ref.path
        yr = float(p.yaw[i])
        e = -math.sin(yr) * (x - float(p.x[i])) + math.cos(yr) * (y - float(p.y[i]))
        return e, math.remainder(yaw - yr, math.tau), float(p.kappa[i])

    def step(self, obs: Observation) -> Command:
        i, s, _ = self.ref.nearest(obs.x, obs.y)
        speed = self.ref.speed_command(s, self.dt)
        if self.ref.direction > 0:
            fx, fy = obs.x + self.l * math.cos(obs.yaw), obs.y + self.l * math.sin(obs.yaw)
            j = int(np.argmin(np.sum((self._xy - (fx, fy)) ** 2, axis=1)))
            e, th, _ = self._errors(fx, fy, obs.yaw, j)
            delta = -th - math.atan(K_STANLEY * e / (K_SOFT_M_S + abs(obs.v)))
        else:
            e, th, kappa = self._errors(obs.x, obs.y, obs.yaw, i)
            sinc = math.sin(th) / th if abs(th) > 1e-9 else 1.0
            # omega / v, with sign(v) the segment's direction (-1): no division by the speed
            w_over_v = (kappa * math.cos(th) / (1.0 - kappa * e) + self.k_theta * th
                        - self.k_e * sinc * e)
            delta = math.atan(self.l * w_over_v)
        delta = min(max(delta, -self.max_steer), self.max_steer)
        return Command(steer=delta, speed=speed)
