"""Ackermann steering: the two front wheels' angles for a bicycle steering angle, and back.

Both front wheels' axes pass through one turn centre on the rear axle line, l / tan(delta)
to the side of the rear axle's midpoint (l: wheelbase, m; t: track, m; angles in rad).
"""

from __future__ import annotations

import math

import numpy as np

from parksuite.models.scenario import Vehicle


def ackermann(delta: float, wheelbase: float, track: float) -> tuple[float, float]:
    """Left and right wheel angles (rad) for the bicycle angle ``delta`` (positive: left).

    cot(delta_left) = cot(delta) - t / (2 l), cot(delta_right) = cot(delta) + t / (2 l).
    """
    t = math.tan(delta)
    k = track / (2.0 * wheelbase)
    return math.atan(t / (1.0 - k * t)), math.atan(t / (1.0 + k * t))


def ackermann_many(delta: np.ndarray, wheelbase: float, track: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ackermann` over an array of bicycle angles (rad): the left and the right wheels'
    angles, arrays of ``delta``'s shape (the same formula in numpy, for many poses at once)."""
    t = np.tan(delta)
    k = track / (2.0 * wheelbase)
    return np.arctan(t / (1.0 - k * t)), np.arctan(t / (1.0 + k * t))


def bicycle_from_wheels(left: float, right: float, wheelbase: float, track: float) -> float:
    """Inverse of :func:`ackermann`: the bicycle angle whose turn centre is the mean of the
    two wheels' (cot delta = mean of the wheels' cot)."""
    tl, tr = math.tan(left), math.tan(right)
    if abs(tl + tr) < 1e-12:
        return 0.0
    return math.atan(2.0 * tl * tr / (tl + tr)) if tl * tr > 0 else 0.5 * (left + right)


def steer_rate_headroom(vehicle: Vehicle) -> float:
    """The inner wheel's largest steer rate over the bicycle rate (dimensionless), reached at
    the steering limit: with t = tan(delta_max) and k = track / (2 wheelbase), d(delta_inner) /
    d(delta) = sin^2(delta_inner) / sin^2(delta) = (1 + t^2) / ((1 - k t)^2 + t^2).

    It rises with the steer angle, so no smaller angle needs more (1.29 for the paper car, 1.57
    for the Apollo kit)."""
    t = math.tan(vehicle.max_steer)
    k = vehicle.track_width / (2.0 * vehicle.wheelbase)
    return (1.0 + t * t) / ((1.0 - k * t) ** 2 + t * t)
