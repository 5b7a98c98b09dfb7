"""The search planner's first try (planner/search/exit_first.py) against the reversed-trials
construction on the same slots, and the fast overlap test against the one it replaced.

The search may need up to 2 more gear changes than the construction: the construction turns at
full lock, the planner at 0.9 of it (the rest is the tracker's), so each of its moves turns the
car less, and one more pair of moves is sometimes needed (the paper car at L + 1.0 m: 7 against
5)."""

from __future__ import annotations

import numpy as np
import pytest

from parksuite.experiments.matrix import cell_scenario, d_values, trials_count
from parksuite.models import get_scenario
from parksuite.planner.geometry.convex import Pieces, overlap, rect_corners, rect_overlap
from parksuite.planner.planners import plan_with
from parksuite.planner.search.exit_first import ExitConfig

EXTRA_GEARS = 2  # the search's allowance over the construction (module docstring)


@pytest.mark.parametrize("name", ["paper", pytest.param("apollo-kit", marks=pytest.mark.slow)])
def test_the_search_needs_at_most_two_more_gear_changes_than_the_construction(name):
    base = get_scenario(name)
    small = base.vehicle.length < 4
    for label, d in d_values(base.vehicle.length):
        sc = cell_scenario(base, d, "iso", (0.33 if small else 1.0), "right", "with")
        count, _ = trials_count(sc.canonical)
        if count is None:  # the construction cannot get out: see the next test
            continue
        if count > ExitConfig().max_moves:  # more moves than the planner tries (the paper
            continue  # car at L + 0.4 m: 29); the matrix flags the cell (beyond_trials)
        plan = plan_with(sc, "search")
        assert plan.feasible, (label, plan.reason)
        assert plan.gear_changes <= count + EXTRA_GEARS, (label, plan.gear_changes, count)


def test_where_the_construction_cannot_rotate_the_planner_finds_nothing_quickly():
    base = get_scenario("apollo-kit")
    sc = cell_scenario(base, dict(d_values(base.vehicle.length))["0.6"], "iso", 0.33, "right",
                       "with")
    count, why = trials_count(sc.canonical)
    assert count is None and "cannot rotate" in why
    plan = plan_with(sc, "search")
    assert not plan.feasible and plan.search.time_s < 3.0


def test_the_fast_overlap_test_agrees_with_the_general_one():
    # 200 random convex pieces of 3 to 7 vertices, stacked (padded to 7) into one batch of
    # (pose, piece) pairs, against the general test one piece at a time
    rng = np.random.default_rng(0)
    rect = (-0.95, 3.35, -0.82, 0.82)  # the paper car's outline
    polys, xs, ys, yaws, idx = [], [], [], [], []
    for i in range(200):
        k = int(rng.integers(3, 8))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        r = rng.uniform(0.3, 2.0)
        polys.append(np.stack([r * np.cos(ang) + rng.uniform(-3, 3),
                               r * np.sin(ang) + rng.uniform(-3, 3)], axis=1))
        xs.append(rng.uniform(-5, 5, 40))
        ys.append(rng.uniform(-5, 5, 40))
        yaws.append(rng.uniform(-3, 3, 40))
        idx.append(np.full(40, i))
    m = 0.07
    x, y, yaw, pair = (np.concatenate(a) for a in (xs, ys, yaws, idx))
    fast = rect_overlap(np.tile(rect, (len(x), 1)), x, y, yaw, m,
                        Pieces.stack(polys).take(pair))
    slow = np.concatenate([overlap(rect_corners(rect, xs[i], ys[i], yaws[i], m), polys[i])
                           for i in range(200)])
    assert 0.1 < slow.mean() < 0.9  # both outcomes are tested
    assert (fast == slow).all()
