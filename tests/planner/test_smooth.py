"""The smoother on legs that run any way in the scene's frame (a scene's legs do, TPCAP's
through car parks): the quintic y(x) is fitted along the leg's own mean heading, so the path's
heading is the car's, whichever way the leg runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.planner.arcs import Arc, chain_end, sample_arcs
from parksuite.planner.search.smooth import smooth_segment

SC = get_scenario("paper")
FAR = (60.0, 40.0)  # m: far from the slot's obstacles


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize("yaw0, direction, kappa", [
    (math.pi, 1, 0.0),          # forward, facing -x (the flip this guards against)
    (math.pi - 0.3, 1, 0.05),   # forward along -x, turning
    (0.5 * math.pi, 1, -0.04),  # across the lane's axis: no y(x) in the scene's frame
    (2.2, -1, 0.06),            # reverse, facing up-left
    (0.1, 1, 0.03),             # along +x: the scene's frame, as before
])
def test_a_smoothed_leg_keeps_the_cars_heading_and_its_ends(yaw0, direction, kappa):
    start = (*FAR, yaw0)
    arcs = [Arc(direction, kappa, 2.0), Arc(direction, -kappa, 2.5)]
    path, how = smooth_segment(start, arcs, SC, SC.vehicle.kappa_limit, 0.05)
    assert how.startswith("quintic"), how
    end = chain_end(start, arcs)
    assert path.x[0] == pytest.approx(start[0], abs=1e-9)
    assert path.y[0] == pytest.approx(start[1], abs=1e-9)
    assert (path.x[-1], path.y[-1]) == pytest.approx(end[:2], abs=1e-6)
    assert abs(_wrap(path.yaw[0] - yaw0)) < 1e-6 and abs(_wrap(path.yaw[-1] - end[2])) < 1e-6
    # the heading is the car's: the way it moves (forward) or the opposite (reverse)
    motion = np.arctan2(np.diff(path.y), np.diff(path.x))
    car = motion if direction > 0 else motion + math.pi
    assert np.abs(_wrap(car - path.yaw[1:])).max() < 0.02
    # and the leg stays near the raw one (a quintic between the same poses and curvatures)
    raw = sample_arcs(start, arcs, 0.01)
    gap = np.hypot(path.x[:, None] - raw.x[None, ::10], path.y[:, None] - raw.y[None, ::10])
    assert gap.min(axis=0).max() < 0.05


def test_a_leg_that_turns_too_far_for_one_frame_says_so():
    start = (*FAR, 0.0)
    arcs = [Arc(1, 0.25, 2.0 * math.pi / 0.25 * 0.55)]  # 198 deg of one arc
    path, how = smooth_segment(start, arcs, SC, SC.vehicle.kappa_limit, 0.05)
    assert "heading turns more than 80 deg" in how
    assert (path.x[-1], path.y[-1]) == pytest.approx(chain_end(start, arcs)[:2], abs=1e-6)
