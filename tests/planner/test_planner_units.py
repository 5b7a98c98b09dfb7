"""The paper planner's result, the annealing's documented defaults and its acceptance rule, and
the footprint's batch and margin handling, each against a number derived on its own."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from parksuite.models import Box, get_scenario
from parksuite.planner import PlannerError, anneal, clearance, plan
from parksuite.planner.geometry.overlap import box_array, overlaps
from parksuite.planner.paper.curves import Quintic, Sigmoid, curvature
from parksuite.planner.paper.objective import J1Objective

SC = get_scenario("paper")


@pytest.fixture
def paper():
    # per test, not per module: mutmut maps a test to the functions it runs, and a shared
    # fixture's calls would be charged to the first test that asked for it only
    return plan(SC, approach=False)


def test_the_plan_carries_its_inputs_and_the_optimum_of_its_own_objective(paper):
    pr = paper
    assert pr.scenario is SC and pr.start == SC.start and pr.goal == SC.goal
    assert pr.quintic.coeffs == pytest.approx(Quintic.fit(SC.start, SC.goal).coeffs, abs=1e-12)
    assert pr.sigmoid.b == pytest.approx(Sigmoid.fit(SC.start, SC.goal).b, abs=1e-9)
    obj = J1Objective(pr.quintic, pr.sigmoid, SC.start[0], SC.goal[0])
    w_exact, j_exact = obj.minimise_exact()
    assert pr.w1_exact == pytest.approx(w_exact, abs=1e-9)
    assert pr.J1_exact == pytest.approx(j_exact, abs=1e-12)
    assert 0.0 <= pr.w1 <= 1.0 and abs(pr.w1 - w_exact) < 0.01  # SA lands next to it
    # the path runs from the start to the goal at the planner's 1 cm step
    p = pr.path
    assert (p.x[0], p.y[0]) == pytest.approx(SC.start, abs=1e-9)
    assert (p.x[-1], p.y[-1]) == pytest.approx(SC.goal, abs=1e-9)
    assert np.diff(p.s) == pytest.approx(np.full(p.s.size - 1, np.diff(p.s)[0]))
    assert 0.009 < np.diff(p.s)[0] <= 0.01


def test_the_path_step_follows_ds():
    p = plan(SC, approach=False, ds=0.05).path
    assert 0.045 < float(p.s[1] - p.s[0]) <= 0.05


def test_seeds_change_the_annealing_but_not_the_exact_optimum():
    a, b = plan(SC, approach=False, seed=0), plan(SC, approach=False, seed=3)
    assert a.sa.history != b.sa.history
    assert a.w1_exact == b.w1_exact


def test_curve_statistics_are_the_curvatures_at_the_ends_and_the_maximum(paper):
    """The quintic has zero curvature at both ends by construction; the hybrid's start and
    goal curvature are its own curvature at x1 and x2; the maximum is over the grid."""
    q = paper.curves["quintic"]
    assert q.kappa_start == pytest.approx(0.0, abs=1e-9)
    assert q.kappa_goal == pytest.approx(0.0, abs=1e-9)
    x = np.linspace(SC.goal[0], SC.start[0], 20001)
    for name, curve in (("quintic", paper.quintic), ("sigmoid", paper.sigmoid),
                        ("hybrid", paper.hybrid)):
        _, d1, d2 = curve.derivs(x)
        k = np.abs(curvature(d1, d2))
        st = paper.curves[name]
        assert st.kappa_start == pytest.approx(k[-1], abs=1e-9), name
        assert st.kappa_goal == pytest.approx(k[0], abs=1e-9), name
        assert st.kappa_max == pytest.approx(k.max(), rel=1e-3), name
    assert paper.curves["hybrid"].kappa_start > 0.01  # the blend does not start straight


@pytest.mark.parametrize("x1", [1.2, 1.1])
def test_a_start_at_or_behind_the_goal_is_refused(x1):
    sc = SC.with_start((x1, 3.60))
    with pytest.raises(PlannerError, match=f"start x = {x1:.3f} m lies behind the goal x = "
                                           f"{SC.goal[0]:.3f} m"):
        plan(sc, approach=False)


def test_a_start_just_ahead_of_the_goal_is_not_called_behind_it():
    sc = SC.with_start((1.3, 3.60))
    try:
        plan(sc, approach=False)
    except PlannerError as exc:
        assert "behind the goal" not in str(exc)


# ---------------------------------------------------------------------------- annealing

def test_annealing_defaults_are_table_1():
    """Seed 0, T0 = 100, alpha = 0.9, 50 steps of 50 trials (paper Table 1)."""
    def energy(x):
        return (x - 0.3) ** 2

    dflt = anneal(energy, (0.0, 1.0))
    table1 = anneal(energy, (0.0, 1.0), seed=0, t0=100.0, alpha=0.9, n_temperatures=50,
                    n_trials=50)
    assert dflt == table1 and dflt.n_evaluations == 1 + 50 * 50


def test_the_default_start_is_the_middle_of_any_interval():
    seen = []
    anneal(lambda x: seen.append(x) or 0.0, (2.0, 6.0), n_temperatures=1, n_trials=1)
    assert seen[0] == 4.0


def test_ties_do_not_move_the_best_point():
    """On a flat energy the start is never beaten: the best stays the start, found at
    iteration 0 (a tie is not an improvement)."""
    res = anneal(lambda x: 1.0, (0.0, 1.0), x0=0.2, n_temperatures=5, n_trials=10)
    assert (res.x, res.best_iteration) == (0.2, 0)


def test_uphill_moves_are_taken_at_a_high_temperature():
    """Two levels, 10 left of 0.5 and 11 right, T = 4: an uphill trial is accepted with
    probability exp(-1 / 4) = 0.78, so the walk spends about 44 % of its time on the high side
    and some 47 % of the trials fall there. A rule that refused uphill moves (or used a much
    smaller probability) would keep the walk low, with about 25 % of the trials high."""
    xs = []

    def energy(x):
        xs.append(x)
        return 10.0 if x < 0.5 else 11.0

    anneal(energy, (0.0, 1.0), seed=6, x0=0.25, t0=4.0, n_temperatures=1, n_trials=4000,
           min_step=1.0)
    high = np.mean(np.array(xs[1:]) >= 0.5)
    assert 0.40 < high < 0.55, high


def test_integer_nudges_go_both_ways():
    xs = []
    anneal(lambda x: xs.append(x) or 0.0, (0.0, 1000.0), seed=5, integer=True, x0=500,
           n_temperatures=3, n_trials=400, min_step=1e-6, alpha=1e-3)
    # the third step's width is 1e-6 of the range, under 1: each of its trials is a nudge of
    # +1 or -1 from the point before (every trial is accepted on a flat energy)
    steps = np.diff(xs[800:])
    assert set(np.unique(steps)) <= {-1.0, 1.0}
    assert 0.4 < np.mean(steps > 0) < 0.6


# ---------------------------------------------------------------------------- footprint

def test_overlap_depth_is_the_same_alone_and_in_a_batch():
    """A car pushed 0.1 m into a wall behind it overlaps by 0.1 m whether its pose is checked
    alone or among others (each pose's own axes)."""
    v = SC.vehicle
    wall = Box("wall", -5.0, -1.0, -3.0, 3.0)  # x < -1 m
    x0 = -1.0 + v.rear_overhang  # the rear bumper on the wall's face
    alone = clearance(v, [wall], np.array([x0 - 0.1]), np.array([0.0]), np.array([0.0]))
    batch = clearance(v, [wall], np.array([x0 + 1.0, x0 - 0.1, x0 + 2.0, x0 + 0.5]),
                      np.zeros(4), np.array([0.3, 0.0, -0.2, 0.1]))
    assert alone.per_pose_m[0] == pytest.approx(-0.1, abs=1e-9)
    assert batch.per_pose_m[1] == pytest.approx(-0.1, abs=1e-9)


def test_overlap_with_a_margin_and_with_box_rows():
    """0.03 m clear of the wall: free with no margin, overlapping with a 0.05 m margin; the
    same from the boxes and from their box_array rows."""
    v = SC.vehicle
    wall = Box("wall", -5.0, -1.0, -3.0, 3.0)
    x = np.array([-1.0 + v.rear_overhang + 0.03])
    zero = np.zeros(1)
    for obstacles in ([wall], box_array([wall])):
        assert not overlaps(v, obstacles, x, zero, zero)[0]
        assert overlaps(v, obstacles, x, zero, zero, margin=0.05)[0]
    # sideways too: 0.03 m beside a wall along the car's left side
    side = Box("side", -5.0, 10.0, v.width / 2 + 0.03, 3.0)
    assert not overlaps(v, [side], zero, zero, zero)[0]
    assert overlaps(v, [side], zero, zero, zero, margin=0.05)[0]
    wider = dataclasses.replace(v, width=v.width + 0.1)
    assert overlaps(wider, [side], zero, zero, zero)[0]
    assert math.isfinite(clearance(v, [side], zero, zero, zero).min_clearance_m)


# ---------------------------------------------------------------------------- curves and J1

def test_quintic_fit_with_an_end_at_x_zero():
    """The end conditions hold for an end at x = 0 too (the closed-form smoothstep)."""
    start, goal = (5.0, 2.0), (0.0, 0.5)
    q = Quintic.fit(start, goal)
    x = np.linspace(0.0, 5.0, 11)
    s = x / 5.0
    assert q.derivs(x)[0] == pytest.approx(0.5 + 1.5 * (10 * s**3 - 15 * s**4 + 6 * s**5),
                                           abs=1e-9)


def test_sigmoid_residual_and_jacobian_against_their_definitions():
    """The residual is (g(x1) - y1, g(x2) - y2, g'(x1), g'(x2)); the Jacobian is its
    derivative, checked column by column by central differences, away from the root."""
    start, goal = (8.05, 3.60), (1.20, 1.48)
    b = np.array([12.0, -0.4, 1.8, -0.8])
    g, d1, _ = Sigmoid(tuple(b)).derivs(np.array([start[0], goal[0]]))
    res = Sigmoid._residual(b, *start, *goal)
    assert res == pytest.approx([g[0] - 3.60, g[1] - 1.48, d1[0], d1[1]], abs=1e-12)
    jac = Sigmoid._jacobian(b, *start, *goal)
    for j in range(4):
        h = 1e-6 * max(1.0, abs(b[j]))
        e = np.zeros(4)
        e[j] = h
        num = (Sigmoid._residual(b + e, *start, *goal)
               - Sigmoid._residual(b - e, *start, *goal)) / (2 * h)
        assert jac[:, j] == pytest.approx(num, rel=1e-6, abs=1e-8), j


def test_j1_curvature_is_the_hybrids_and_its_maximum_is_refined_off_the_grid():
    f, g = Quintic.fit(SC.start, SC.goal), Sigmoid.fit(SC.start, SC.goal)
    obj = J1Objective(f, g, SC.start[0], SC.goal[0])
    from parksuite.planner.paper.curves import Hybrid

    for w in (0.0, 0.4, 0.887, 1.0):
        h = Hybrid(f, g, w)
        assert obj.kappa(w) == pytest.approx(h.curvature(obj.x), rel=1e-10, abs=1e-12)
        # the true maximum, from a fine grid around the coarse grid's peak
        i = int(np.argmax(np.abs(obj.kappa(w))))
        xf = np.linspace(obj.x[max(i - 1, 0)], obj.x[min(i + 1, obj.x.size - 1)], 200001)
        fine = float(np.abs(h.curvature(xf)).max())
        assert obj.kappa_max(w) == pytest.approx(fine, rel=1e-9), w
    # the refinement matters: at the optimum the grid alone is off by more than that
    w = 0.887
    assert abs(float(np.abs(obj.kappa(w)).max()) - obj.kappa_max(w)) > 1e-9 * obj.kappa_max(w)


def test_minimise_exact_reports_the_objective_it_minimised():
    f, g = Quintic.fit(SC.start, SC.goal), Sigmoid.fit(SC.start, SC.goal)
    obj = J1Objective(f, g, SC.start[0], SC.goal[0])
    w_e, j_e = obj.minimise_exact(True)
    w_g, j_g = obj.minimise_exact(False)
    assert j_e == pytest.approx(obj.exact(w_e), abs=1e-15)
    assert j_g == pytest.approx(obj(w_g), abs=1e-15)
    assert abs(w_e - w_g) < 0.004  # the cheaper minimiser's documented accuracy
    # the minimum is the minimum: no point of a fine scan is lower
    ws = np.linspace(0.0, 1.0, 2001)
    assert j_e <= min(obj.exact(w) for w in ws[::10]) + 1e-12


def test_the_fast_overlap_test_agrees_with_the_clearance_on_rotated_poses():
    """3000 random poses around a box, every heading: the separating-axis overlap test says
    overlap exactly where the clearance (distances and penetration, another computation) is
    negative, with and without a margin."""
    v = SC.vehicle
    box = Box("box", 2.0, 3.5, -0.6, 0.9)
    rng = np.random.default_rng(7)
    x, y = rng.uniform(-2.0, 7.5, 3000), rng.uniform(-4.0, 4.5, 3000)
    yaw = rng.uniform(-math.pi, math.pi, 3000)
    clr = clearance(v, [box], x, y, yaw).per_pose_m
    hit = overlaps(v, [box], x, y, yaw)
    assert 300 < hit.sum() < 2700  # both outcomes are well represented
    sure = np.abs(clr) > 1e-9
    assert np.array_equal(hit[sure], clr[sure] < 0)
    grown = overlaps(v, [box], x, y, yaw, margin=0.2)
    assert np.all(grown[hit]) and grown.sum() > hit.sum()


def test_a_fixed_blend_is_what_the_start_check_uses():
    """From 8.05 m the pure quintic (w1 = 1) breaks the curvature limit (paper Fig. 5); the
    optimal blend and the pure sigmoid do not."""
    from parksuite.planner.paper.start_range import start_feasibility

    assert start_feasibility(SC, 8.05, 3.60, w1=1.0) == "curvature"
    assert start_feasibility(SC, 8.05, 3.60) is None
    assert start_feasibility(SC, 8.05, 3.60, w1=0.0, exact=False) is None
