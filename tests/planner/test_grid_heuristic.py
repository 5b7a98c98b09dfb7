"""The holonomic heuristic's grid (planner/search/grid_heuristic.py) against distances worked out by
hand: open ground (the straight line, within the 8-connected grid's 8 % excess), a wall to go
around (the two legs past its end), a gap narrower than the disc (no value behind it)."""

from __future__ import annotations

import math

import pytest

from parksuite.models.scene import Obstacle, ObstacleKind
from parksuite.planner.search.grid_heuristic import GridHeuristic

RES = 0.1  # m


def _wall(x0, x1, y0, y1):
    return Obstacle("wall", ((x0, y0), (x1, y0), (x1, y1), (x0, y1)), 2.0, ObstacleKind.WALL)


def test_open_ground_is_the_straight_line():
    g = GridHeuristic([], (0, 20, 0, 20), (2.0, 2.0), 0.5, RES)
    d = g(14.0, 11.0)
    exact = math.hypot(12.0, 9.0)
    assert exact - 2 * RES <= d <= exact * (1 + 0.0824) + 2 * RES  # octile excess <= 8.24 %


def test_a_wall_is_gone_around():
    # a wall across x = 10 from y = 0 to 15: from (5, 5) to (15, 5) the way is over its end,
    # kept 0.5 m clear: two legs to (10, 15.5)
    g = GridHeuristic([_wall(9.9, 10.1, 0, 15)], (0, 20, 0, 20), (5.0, 5.0), 0.5, RES)
    legs = 2 * math.hypot(4.9, 10.5) + 0.2  # over the 0.2 m thick end
    d = g(15.0, 5.0)
    assert legs - 2 * RES <= d <= legs * 1.0824 + 4 * RES
    assert d > 10.0 + 5.0  # far more than the straight line


def test_a_gap_narrower_than_the_disc_blocks():
    # two walls leave a 0.6 m gap; a disc of 0.5 m radius needs 1.0 m: no way to the far side
    walls = [_wall(9.9, 10.1, 0, 9.7), _wall(9.9, 10.1, 10.3, 20)]
    g = GridHeuristic(walls, (0, 20, 0, 20), (5.0, 10.0), 0.5, RES)
    assert g(15.0, 10.0) == math.inf
    assert g(5.0, 12.0) == pytest.approx(2.0, abs=2 * RES)
