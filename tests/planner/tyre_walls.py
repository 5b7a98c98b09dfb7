"""The scene of the tyre-sweep tests (test_steer_sweep.py, test_steer_stops.py): the paper car at
a fixed pose and a wall along its left side."""

from __future__ import annotations

from parksuite.models import Obstacle, ObstacleKind, get_scenario

PAPER = get_scenario("paper")
CAR = PAPER.vehicle
POSE = (10.0, 12.0, 0.0)  # rear axle, m and rad: the car faces +x, its left side at y = 12 + w/2


def wall_left(gap_m: float) -> Obstacle:
    """A tall wall along the car's left side, ``gap_m`` from its outline, 2 m either side of
    the front axle."""
    y0 = POSE[1] + CAR.width / 2 + gap_m
    x = POSE[0] + CAR.wheelbase
    return Obstacle("wall", ((x - 2, y0), (x + 2, y0), (x + 2, y0 + 0.3), (x - 2, y0 + 0.3)),
                    2.0, ObstacleKind.WALL)
