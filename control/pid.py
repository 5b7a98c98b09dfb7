"""PID speed loop (paper Fig. 13) with output limits and anti-windup by conditional
integration (the integrator freezes while the output saturates in the same direction)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class PID:
    """u = kp e + ki int(e) + kd de/dt, clipped to [-1, 1] (a normalised longitudinal force).

    Gains are per m/s of speed error: kp (1/(m/s)), ki (1/m), kd (s/m).
    """

    kp: float = 2.0
    ki: float = 1.0
    kd: float = 0.0
    limit: float = 1.0
    _integral: float = 0.0
    _prev_error: float | None = None

    def reset(self) -> None:
        self._integral, self._prev_error = 0.0, None

    def step(self, target: float, measured: float, dt: float) -> float:
        e = target - measured
        de = 0.0 if self._prev_error is None else (e - self._prev_error) / dt
        self._prev_error = e
        trial = self._integral + e * dt
        u = self.kp * e + self.ki * trial + self.kd * de
        if abs(u) > self.limit and (u > 0) == (e > 0):
            u = self.kp * e + self.ki * self._integral + self.kd * de  # freeze the integrator
        else:
            self._integral = trial
        return min(max(u, -self.limit), self.limit)


def split_longitudinal(u: float, v: float, v_eps: float = 0.02) -> tuple[float, float]:
    """Split a signed force command into (drive in [-1, 1], brake in [0, 1]).

    A command that opposes the motion (and the car is moving faster than ``v_eps`` m/s) brakes;
    otherwise it drives.
    """
    if abs(v) > v_eps and u * v < 0:
        return 0.0, min(abs(u), 1.0)
    return u, 0.0
