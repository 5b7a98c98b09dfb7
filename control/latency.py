"""Latency compensation: predict the state forward over a known command latency before the
tracker solves, so that its command fits the state the car will be in when it acts.

The commands issued over the last ``latency_s`` are still on their way to the actuators; the car
will drive them first. :class:`LatencyCompensated` keeps them and rolls the observed state
forward through them on the kinematic bicycle model (paper Eq. 1), each held for one control
period (the oldest for the part of it that is still to come), then hands the predicted state to
the wrapped tracker. With ``latency_s = 0`` it is the tracker itself.
"""

from __future__ import annotations

import math
from collections import deque

from parksuite.control.base import Command, Observation


def bicycle_roll(obs: Observation, v: float, delta: float, duration: float,
                 wheelbase: float) -> Observation:
    """``obs`` moved along an arc at speed ``v`` (m/s) and steer ``delta`` (rad) for
    ``duration`` s (exact arc of Eq. 1)."""
    d = v * duration
    k = math.tan(delta) / wheelbase
    dyaw = d * k
    if abs(dyaw) < 1e-9:
        x = obs.x + d * math.cos(obs.yaw + 0.5 * dyaw)
        y = obs.y + d * math.sin(obs.yaw + 0.5 * dyaw)
    else:
        x = obs.x + (math.sin(obs.yaw + dyaw) - math.sin(obs.yaw)) / k
        y = obs.y - (math.cos(obs.yaw + dyaw) - math.cos(obs.yaw)) / k
    return Observation(obs.t + duration, x, y, obs.yaw + dyaw, v, delta)


class LatencyCompensated:
    """A tracker that solves for the state ``latency_s`` ahead.

    Parameters
    ----------
    tracker
        Anything with ``reset()`` and ``step(Observation) -> Command``.
    latency_s : float
        Known command latency, s.
    wheelbase : float
        m.
    dt : float
        Control period, s.
    """

    def __init__(self, tracker, *, latency_s: float, wheelbase: float, dt: float = 0.05) -> None:
        if not math.isfinite(latency_s) or latency_s < 0:
            raise ValueError(f"latency_s: must be a finite number >= 0 in s, got {latency_s!r}")
        self.tracker, self.latency_s, self.l, self.dt = tracker, latency_s, wheelbase, dt
        self._sent: deque = deque()  # (steer, speed) of the commands still in flight

    def reset(self) -> None:
        self._sent.clear()
        self.tracker.reset()

    def advance(self) -> None:
        """The next segment (a :class:`parksuite.control.segments.SegmentSequencer` inside)."""
        self.tracker.advance()

    def predict(self, obs: Observation) -> Observation:
        """The state at ``obs.t + latency_s`` after the commands in flight."""
        remaining = self.latency_s
        out = obs
        n = len(self._sent)
        # of the commands in flight the oldest has acted for part of its period already
        for i, (steer, speed) in enumerate(self._sent):
            span = remaining - (n - 1 - i) * self.dt if i == 0 else self.dt
            span = min(max(span, 0.0), remaining)
            if span > 0:
                out = bicycle_roll(out, speed, steer, span, self.l)
                remaining -= span
        if remaining > 1e-12:  # latency beyond the commands sent so far: hold the last one
            steer, speed = self._sent[-1] if self._sent else (obs.steer, obs.v)
            out = bicycle_roll(out, speed, steer, remaining, self.l)
        return out

    def step(self, obs: Observation) -> Command:
        if self.latency_s <= 0:
            return self.tracker.step(obs)
        cmd = self.tracker.step(self.predict(obs))
        self._sent.append((cmd.steer, cmd.speed))
        while len(self._sent) > math.ceil(self.latency_s / self.dt - 1e-9):
            self._sent.popleft()
        return cmd
