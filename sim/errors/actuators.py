"""What stands between the controller's commands and the plant's actuators: command latency,
steering misalignment, deadband and backlash, and drive and brake gain errors.

:class:`Actuators` takes each control period's (steer, drive, brake) and advances the plant
over the period in pieces: a command issued at t acts from t + ``latency_s`` (rounded to the
plant's integration step), and until the first one arrives the car holds still (wheels straight,
brakes on). The steering chain, in order: the command rounded to the bus's resolution
``steer_command_step_rad``, a deadband (a change of the command smaller than
``steer_deadband_rad`` from the last one the actuator followed leaves it where it is), backlash
(the wheels follow the actuator only once it has taken up the play, ``steer_backlash_rad`` in
total), then the misalignment ``steer_offset_rad`` added. Gains: drive and brake scaled by
``1 + gain_error`` and clipped to the actuators' ranges.
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np

from parksuite.sim.errors.profiles import Actuation


def quantise(value: float, step: float) -> float:
    """``value`` rounded to the nearest multiple of ``step`` (its unit; 0: unchanged)."""
    return step * round(value / step) if step > 0 else value


def draw_per_seed(actuation: Actuation, rng: np.random.Generator) -> Actuation:
    """One car's actuation errors drawn from the profile's ranges (``per_seed``): the steering
    offset and the gain errors uniform in +-(the value), deadband and backlash uniform in
    [0, the value]; the latency as given. The draws come from the run's own stream, in this
    order."""
    u = rng.uniform(-1.0, 1.0, 3)
    v = rng.uniform(0.0, 1.0, 2)
    return dataclasses.replace(
        actuation, per_seed=False,
        steer_offset_rad=abs(actuation.steer_offset_rad) * float(u[0]),
        drive_gain_error=abs(actuation.drive_gain_error) * float(u[1]),
        brake_gain_error=abs(actuation.brake_gain_error) * float(u[2]),
        steer_deadband_rad=actuation.steer_deadband_rad * float(v[0]),
        steer_backlash_rad=actuation.steer_backlash_rad * float(v[1]))


class Actuators:
    """The actuation path of one run.

    Parameters
    ----------
    plant
        Anything with ``advance(steer, drive, brake, duration)`` and ``step_s`` (its
        integration step, s).
    actuation : Actuation
    """

    def __init__(self, plant, actuation: Actuation) -> None:
        self.plant, self.a = plant, actuation
        h = plant.step_s
        self.delay_s = round(actuation.latency_s / h) * h
        self._queue: deque = deque()  # (t_apply, steer, drive, brake)
        self._active = (0.0, 0.0, 1.0)  # before the first command: straight, braked
        self._followed: float | None = None  # last command the actuator followed (deadband)
        self._wheel: float | None = None  # wheel-side angle behind the play (backlash)

    def _steer(self, cmd: float) -> float:
        a = self.a
        cmd = quantise(cmd, a.steer_command_step_rad)
        if self._followed is None or abs(cmd - self._followed) >= a.steer_deadband_rad:
            self._followed = cmd
        act = self._followed
        half = 0.5 * a.steer_backlash_rad
        if self._wheel is None:
            self._wheel = act
        elif act > self._wheel + half:
            self._wheel = act - half
        elif act < self._wheel - half:
            self._wheel = act + half
        return self._wheel + a.steer_offset_rad

    def apply(self, t: float, steer: float, drive: float, brake: float, duration: float) -> None:
        """Issue the commands at time ``t`` (s) and advance the plant by ``duration`` s."""
        a = self.a
        drive = min(max(drive * (1.0 + a.drive_gain_error), -1.0), 1.0)
        brake = min(max(brake * (1.0 + a.brake_gain_error), 0.0), 1.0)
        self._queue.append((t + self.delay_s, self._steer(steer), drive, brake))
        h = self.plant.step_s
        now, end = t, t + duration
        while True:
            while self._queue and self._queue[0][0] <= now + 0.5 * h:
                self._active = self._queue.popleft()[1:]
            nxt = self._queue[0][0] if self._queue else end
            stop = min(nxt, end)
            n = round((stop - now) / h)
            if n > 0:
                self.plant.advance(*self._active, n * h)
                now += n * h
            if stop >= end - 0.5 * h:
                return
            now = max(now, stop)
