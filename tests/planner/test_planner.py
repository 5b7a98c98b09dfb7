"""Planner: boundary conditions, the paper's printed coefficients, curvature limit, SA."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parksuite.models import get_scenario
from parksuite.planner import Hybrid, Quintic, Sigmoid, plan, sample_path
from parksuite.planner.paper.curves import fit_curves
from parksuite.planner.paper.objective import J1Objective

GOAL = (1.20, 1.48)
PAPER_STARTS = [(8.05, 3.60), (8.15, 3.60), (8.15, 3.70), (8.25, 3.60), (8.15, 3.50)]


def _check_ends(curve, start, goal, second: bool) -> None:
    y, d1, d2 = curve.derivs(np.array([start[0], goal[0]]))
    assert y == pytest.approx([start[1], goal[1]], abs=1e-9)
    assert d1 == pytest.approx([0.0, 0.0], abs=1e-9)
    if second:
        assert d2 == pytest.approx([0.0, 0.0], abs=1e-9)


@pytest.mark.parametrize("start", PAPER_STARTS)
def test_boundary_conditions_paper_starts(start):
    f, g = fit_curves(start, GOAL)
    _check_ends(f, start, GOAL, second=True)
    _check_ends(g, start, GOAL, second=False)
    _check_ends(Hybrid(f, g, 0.8), start, GOAL, second=False)


@settings(max_examples=60, deadline=None)
@given(x1=st.floats(7.9, 8.7), y1=st.floats(3.4, 3.8), w1=st.floats(0.0, 1.0))
def test_boundary_conditions_property(x1, y1, w1):
    f, g = fit_curves((x1, y1), GOAL)
    _check_ends(f, (x1, y1), GOAL, second=True)
    _check_ends(g, (x1, y1), GOAL, second=False)
    _check_ends(Hybrid(f, g, w1), (x1, y1), GOAL, second=False)


def test_quintic_matches_eq_11():
    # Eq. (11): 0.00078445 x^5 - 0.0183 x^4 + 0.1399 x^3 - 0.3587 x^2 + 0.3752 x + 1.3407
    a = Quintic.fit((8.15, 3.60), GOAL).coeffs
    printed = [1.3407, 0.3752, -0.3587, 0.1399, -0.0183, 0.00078445]
    digits = [4, 4, 4, 4, 4, 8]
    for got, want, d in zip(a, printed, digits, strict=True):
        assert round(got, d) == pytest.approx(want, abs=10 ** -(d + 3))


def test_sigmoid_matches_eq_14():
    b = Sigmoid.fit((8.05, 3.60), GOAL).b
    assert [round(v, 4) for v in b] == [12.7444, -0.4156, 1.9219, -0.8286]


def test_sigmoid_guess_uses_geometry_only():
    # The initial guess must itself nearly satisfy the constraints (it is a root of the
    # symmetric sub-problem), for the paper and for a kit-sized geometry.
    for start, goal in (((8.05, 3.60), GOAL), ((3.43, 2.125), (0.43, 0.935))):
        guess = Sigmoid.initial_guess(start, goal)
        res = Sigmoid._residual(guess, *start, *goal)
        assert np.abs(res).max() < 0.05


def test_sigmoid_converges_for_apollo_kit():
    sc = get_scenario("apollo-kit")
    g = Sigmoid.fit(sc.start, sc.goal)
    _check_ends(g, sc.start, sc.goal, second=False)


def test_curvature_formula_against_circle():
    # Upper half of a circle of radius 2: y = sqrt(4 - x^2) has curvature -1/2 everywhere.
    class Circle:
        def derivs(self, x):
            r = np.sqrt(4 - x * x)
            return r, -x / r, -4 / r**3

    _, d1, d2 = Circle().derivs(np.linspace(-1.5, 1.5, 7))
    from parksuite.planner import curvature

    assert curvature(d1, d2) == pytest.approx(-0.5, abs=1e-12)


@pytest.mark.parametrize("start,breaks", [
    ((8.05, 3.60), True), ((8.15, 3.70), True),  # Fig. 5: these break the limit
    ((8.15, 3.60), False), ((8.25, 3.60), False), ((8.15, 3.50), False),
])
def test_fig5_quintic_curvature_limit(start, breaks):
    vehicle = get_scenario("paper").vehicle
    f = Quintic.fit(start, GOAL)
    x = np.linspace(GOAL[0], start[0], 20001)
    _, d1, d2 = f.derivs(x)
    kmax = np.max(np.abs(d2 / (1 + d1 * d1) ** 1.5))
    assert bool(kmax > vehicle.kappa_limit) == breaks


def test_limit_is_tan_delta_over_l():
    v = get_scenario("paper").vehicle
    assert v.kappa_limit == pytest.approx(math.tan(0.5546) / 2.6, rel=1e-12)


def test_sa_deterministic_and_close_to_exact():
    sc = get_scenario("paper")
    a, b = plan(sc, seed=3), plan(sc, seed=3)
    assert a.w1 == b.w1 and a.J1 == b.J1 and a.sa.history == b.sa.history
    assert abs(a.J1 - a.J1_exact) < 1e-3
    # the history is a best-so-far curve
    assert all(x >= y for x, y in zip(a.sa.history, a.sa.history[1:], strict=False))


@pytest.mark.slow
def test_exact_minimiser_beats_a_dense_scan():
    f, g = fit_curves((8.05, 3.60), GOAL)
    obj = J1Objective(f, g, 8.05, GOAL[0])
    w, j = obj.minimise_exact()
    scan = min(obj.exact(x) for x in np.linspace(0, 1, 2001))
    assert j <= scan + 1e-9


@pytest.mark.parametrize("w1", [0.0, 0.3, 0.887, 1.0])
def test_hybrid_blend_values_derivatives_and_ends(w1):
    """Eq. (15)'s blend, its derivatives checked against central differences of its own values
    (not the derivative formulas), and the ends the paper requires: through P1 and P2 with
    zero slope at both (both curves have them, so every blend does)."""
    f, g = fit_curves((8.05, 3.60), GOAL)
    h = Hybrid(f, g, w1)
    x = np.linspace(1.3, 7.95, 41)
    y, d1, d2 = h.derivs(x)
    assert y == pytest.approx(w1 * f.derivs(x)[0] + (1 - w1) * g.derivs(x)[0], abs=1e-12)
    e = 1e-4
    yp, ym = h.derivs(x + e)[0], h.derivs(x - e)[0]
    assert d1 == pytest.approx((yp - ym) / (2 * e), abs=1e-6)
    assert d2 == pytest.approx((yp - 2 * y + ym) / (e * e), abs=1e-4)
    ends_y, ends_d1, _ = h.derivs(np.array([8.05, GOAL[0]]))
    assert ends_y == pytest.approx([3.60, GOAL[1]], abs=1e-9)
    assert ends_d1 == pytest.approx([0.0, 0.0], abs=1e-9)


def test_path_samples_by_arc_length():
    f, g = fit_curves((8.05, 3.60), GOAL)
    p = sample_path(Hybrid(f, g, 0.8), 8.05, 1.2, ds=0.01)
    seg = np.hypot(np.diff(p.x), np.diff(p.y))
    assert seg == pytest.approx(np.diff(p.s), rel=1e-4)
    assert (p.x[0], p.y[0]) == pytest.approx((8.05, 3.60))
    assert (p.x[-1], p.y[-1]) == pytest.approx(GOAL)
    # yaw is the tangent of y(x): finite-difference check of the analytic one
    assert np.arctan(np.diff(p.y) / np.diff(p.x)) == pytest.approx(
        0.5 * (p.yaw[1:] + p.yaw[:-1]), abs=1e-4)


@pytest.mark.parametrize("start", [(8.05, 3.60), (6.0, 3.0), (9.5, 4.1), (3.0, 2.2)])
def test_sigmoid_initial_guess_already_solves_the_end_conditions(start):
    """The geometric guess (centred between the ends, its steepness the root of the sum
    condition) satisfies all four conditions of Eq. (13) itself: position at both ends, zero
    slope at both; the fit's Newton only polishes it."""
    from parksuite.planner.paper.curves import Sigmoid

    goal = (1.20, 1.48)
    b = Sigmoid.initial_guess(start, goal)
    res = Sigmoid._residual(b, *start, *goal)
    assert np.abs(res).max() < 1e-9, res
    fit = Sigmoid.fit(start, goal)
    assert np.allclose(fit.b, b, rtol=1e-6, atol=1e-9)
