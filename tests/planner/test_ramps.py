"""Curvature ramps (planner/search/ramps.py) on a hand-made word: the ramped segment keeps both end
poses of the raw arcs exactly, its curvature is continuous and never beyond the arcs', its
steering rate at the reference speed is within the car's limit, and it stays within the bound
of the raw arcs' geometry (the ramp's own O(dk w^2 / 24) plus the bend)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.planner.arcs import Arc, chain_end, sample_arcs
from parksuite.planner.search.ramps import RAMP_FACTOR, ramp_lengths, ramped

CAR = get_scenario("paper").vehicle
K = 0.9 * CAR.kappa_limit  # 1/m
START = (1.0, 2.0, 0.1)


@pytest.mark.parametrize("direction", [1, -1])
def test_a_ramped_s_curve_keeps_its_ends_and_is_continuous(direction):
    arcs = [Arc(direction, K, 2.0), Arc(direction, 0.0, 1.0), Arc(direction, -K, 2.0)]
    path, bend = ramped(START, arcs, CAR, 1.0, ds=0.01)
    end = chain_end(START, arcs)
    assert (path.x[0], path.y[0], path.yaw[0]) == pytest.approx(START, abs=1e-9)
    assert (path.x[-1], path.y[-1], path.yaw[-1]) == pytest.approx(end, abs=1e-9)
    assert np.abs(np.diff(path.kappa)).max() < 0.01  # per 1 cm sample: no step
    total = sum(a.length for a in arcs)
    # the arcs' curvature plus the bend's (a smoothstep's second derivative is at most 6 / L^2)
    assert np.abs(path.kappa).max() <= K + 6.0 * bend / total ** 2 + 1e-4
    delta = np.arctan(CAR.wheelbase * path.kappa)
    assert np.abs(np.diff(delta) / np.diff(path.s)).max() * 1.0 <= CAR.max_steer_rate
    # the ramp length: RAMP_FACTOR times the distance the steering needs at its rate
    want = RAMP_FACTOR * math.atan(CAR.wheelbase * K) / CAR.max_steer_rate
    assert ramp_lengths(arcs, CAR, 1.0) == pytest.approx([want, want])
    # near the raw geometry: each ramp moves the end by at most dk w^2 / 24 (dk = K here)
    raw = sample_arcs(START, arcs, ds=0.01)
    dev = np.hypot(path.x - raw.x, path.y - raw.y).max()
    assert bend <= 2 * K * want ** 2 / 24 + 1e-3
    assert dev <= 2 * bend + 1e-3


def test_a_ramp_is_clipped_to_the_shorter_arc():
    arcs = [Arc(1, K, 0.3), Arc(1, -K, 2.0)]
    assert ramp_lengths(arcs, CAR, 1.0) == [pytest.approx(0.3)]
