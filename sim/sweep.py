"""Swept collision checking: how far the car's outline can move in one control period, so that a
plant checks every integration step only where an obstacle is that close."""

from __future__ import annotations

import math

from parksuite.models import Vehicle

SWEEP_PAD_M = 0.01  # added to the bound, m


def sweep_bound(vehicle: Vehicle, speed: float, duration: float, accel: float,
                reach_extra: float = 0.0) -> float:
    """An upper bound on how far any point of the car's outline moves in ``duration`` s from a
    speed ``speed`` (m/s) under at most ``accel`` m/s^2, m.

    The rear axle travels at most d = (|v| + a T) T; a point R from it (R the farthest outline
    corner, plus ``reach_extra`` m for parts beyond the outline such as a steered tyre) moves at
    most d (1 + R k_max) on arcs of curvature up to k_max = tan(delta_max) / l; plus
    ``SWEEP_PAD_M``.
    """
    reach = math.hypot(vehicle.wheelbase + vehicle.front_overhang,
                       vehicle.width / 2) + reach_extra
    travel = (abs(speed) + accel * duration) * duration
    return travel * (1.0 + reach * vehicle.kappa_limit) + SWEEP_PAD_M
