"""The prepared single-pose check (parksuite.planner.geometry.pose_check) against the vectorised
clearance on polygon obstacles, and its naming of ties."""

import numpy as np
import pytest

from parksuite.models import Box, get_scenario
from parksuite.models.tpcap import read_case
from parksuite.planner import PoseCheck, clearance

TPCAP = read_case("tests/data/tpcap_parallel.csv")


def test_polygon_obstacles_agree_with_the_vectorised_check():
    """Random poses over a TPCAP case (polygon obstacles, several convex pieces), many of them
    overlapping: the same value (to 1e-12 m) and the same nearest obstacle."""
    obstacles, v = TPCAP.obstacles(), TPCAP.vehicle
    lo = np.min([o.bounds for o in obstacles], axis=0)
    hi = np.max([o.bounds for o in obstacles], axis=0)
    check = PoseCheck(v, obstacles)
    rng = np.random.default_rng(3)
    n_overlap = 0
    for _ in range(400):
        x, y = rng.uniform(lo[0] - 2, hi[1] + 2), rng.uniform(lo[2] - 2, hi[3] + 2)
        th = rng.uniform(-np.pi, np.pi)
        ref = clearance(v, obstacles, [x], [y], [th])
        value, name = check(x, y, th)
        assert value == pytest.approx(ref.min_clearance_m, abs=1e-12)
        assert name == ref.nearest_obstacle
        n_overlap += value < 0
    assert 40 < n_overlap < 360  # both branches exercised


def test_a_tie_names_the_first_obstacle_in_the_given_order():
    """Two boxes equally near on either side of the car, one beside its middle and one beside
    its rear (so their bounds differ and the check meets them in another order than given):
    the first given is named, as a check in the given order names it."""
    v = get_scenario("paper").vehicle
    edge = v.width / 2 + 0.25  # the boxes' near faces, m from the car's axis
    mid = 0.5 * (v.wheelbase + v.front_overhang - v.rear_overhang)
    beside = Box("beside", mid - 0.5, mid + 0.5, edge, edge + 1.0)
    rear = Box("rear", -v.rear_overhang, -v.rear_overhang + 0.5, -edge - 1.0, -edge)
    for boxes in ((beside, rear), (rear, beside)):
        value, name = PoseCheck(v, boxes)(0.0, 0.0, 0.0)
        assert value == pytest.approx(0.25, abs=1e-12)
        assert name == boxes[0].name


def test_no_obstacles_is_infinitely_clear():
    assert PoseCheck(get_scenario("paper").vehicle, ())(0.0, 0.0, 0.0) == (np.inf, "")
