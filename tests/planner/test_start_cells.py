"""One start's checks (the cells of the feasible-start map, the ends of the start range)
against each constraint computed on its own: the car's curvature limit tan(delta_max) / l and
the outline's clearance along the sampled path."""

from __future__ import annotations

import math

import pytest

from parksuite.models import get_scenario
from parksuite.planner import clearance, sample_path
from parksuite.planner.paper.curves import Hybrid, fit_curves
from parksuite.planner.paper.objective import J1Objective
from parksuite.planner.paper.start_range import (
    scan_bounds,
    start_cell,
    start_check,
    start_feasibility,
)

SC = get_scenario("paper")
LIMIT = math.tan(SC.vehicle.max_steer) / SC.vehicle.wheelbase  # 1/m


def _own(x1: float, y1: float, w1: float | None = None):
    """(k_max, min clearance) of the start's hybrid path, built here step by step."""
    f, g = fit_curves((x1, y1), SC.goal)
    obj = J1Objective(f, g, x1, SC.goal[0])
    w = obj.minimise_exact()[0] if w1 is None else w1
    path = sample_path(Hybrid(f, g, w), x1, SC.goal[0])
    clr = clearance(SC.vehicle, SC.obstacles(), path.x, path.y, path.yaw)
    return obj.kappa_max(w), clr.min_clearance_m


@pytest.mark.parametrize(("x1", "outcome"), [(8.05, "feasible"), (7.2, "curvature"),
                                             (8.8, "collision"), (1.5, "both"),
                                             (1.21, "no_curve"), (1.2, "no_curve"),
                                             (0.5, "no_curve")])
@pytest.mark.filterwarnings("ignore:overflow encountered in exp:RuntimeWarning")
def test_a_cell_is_each_constraint_on_its_own(x1, outcome):
    cell = start_cell(SC, x1, 3.60)
    assert cell.outcome == outcome
    if outcome == "no_curve":
        assert (cell.curve, cell.curvature_ok, cell.collision_free) == (False, False, False)
        assert math.isnan(cell.kappa_max) and math.isnan(cell.clearance_m)
        assert start_feasibility(SC, x1, 3.60) == "sigmoid"
        return
    kmax, clr = _own(x1, 3.60)
    assert cell.curve
    assert cell.kappa_max == pytest.approx(kmax, rel=1e-12)
    assert cell.clearance_m == pytest.approx(clr, abs=1e-12)
    assert cell.curvature_ok == (kmax <= LIMIT)
    assert cell.collision_free == (clr > 0)
    # the quick verdict agrees with the full check
    verdict = start_feasibility(SC, x1, 3.60)
    assert verdict == {"feasible": None, "curvature": "curvature", "both": "curvature",
                       "collision": "obstacle"}[outcome]
    why, hybrid, k, full = start_check(SC, x1, 3.60)
    assert why == verdict and k == pytest.approx(kmax, rel=1e-12)
    assert full.min_clearance_m == pytest.approx(clr, abs=1e-12)
    assert hybrid.w1 == pytest.approx(
        J1Objective(*fit_curves((x1, 3.60), SC.goal), x1, SC.goal[0]).minimise_exact()[0])


def test_a_given_blend_is_used_as_given():
    for w1 in (0.2, 0.887):
        kmax, clr = _own(8.05, 3.60, w1)
        cell = start_cell(SC, 8.05, 3.60, w1)
        assert cell.kappa_max == pytest.approx(kmax, rel=1e-12)
        assert cell.clearance_m == pytest.approx(clr, abs=1e-12)
        assert start_check(SC, 8.05, 3.60, w1)[1].w1 == w1


def test_quick_check_skips_the_clearance_only_where_curvature_fails():
    why, hybrid, kmax, clr = start_check(SC, 7.2, 3.60, always_clearance=False)
    assert why == "curvature" and clr is None and kmax > LIMIT
    why, _, _, clr = start_check(SC, 8.8, 3.60, always_clearance=False)
    assert why == "obstacle" and clr is None


def test_scan_bounds_are_half_a_slot_to_two_slots_ahead_of_the_goal():
    lo, hi = scan_bounds(SC)
    assert (lo, hi) == pytest.approx((SC.goal[0] + 0.5 * SC.slot.length,
                                      SC.goal[0] + 2.0 * SC.slot.length))
