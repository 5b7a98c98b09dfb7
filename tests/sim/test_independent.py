"""Checks against independent derivations (groundwork of the mutation-testing issue): each
pins behaviour that an end-to-end tolerance leaves loose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.control.mpc import linearise
from parksuite.models import builtin_names, get_scenario
from parksuite.models.ackermann import ackermann, bicycle_from_wheels
from parksuite.planner import scan_start_range
from parksuite.planner.paper.start_range import start_feasibility
from parksuite.sim.loop import LoopLimits
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import track

L, DT = 2.6, 0.05


def euler_step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The bicycle model of Eq. (1), one explicit Euler step of DT s."""
    v, delta = u
    return x + DT * np.array([v * math.cos(x[2]), v * math.sin(x[2]), v * math.tan(delta) / L])


@pytest.mark.parametrize(("yaw", "v", "delta"), [(0.3, -1.0, 0.45), (-0.7, 0.8, -0.3),
                                                 (1.2, -0.4, 0.05)])
def test_discrete_jacobians_column_by_column(yaw, v, delta):
    """A_k and B_k against central differences of the Euler step, each column on its own (a
    wrong yaw-row entry cannot hide under another row's larger terms)."""
    x0, u0 = np.array([1.0, 2.0, yaw]), np.array([v, delta])
    _, ak, bk = linearise(x0, u0, L, DT)
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        col = (euler_step(x0 + e, u0) - euler_step(x0 - e, u0)) / (2 * h)
        assert ak[:, j] == pytest.approx(col, abs=1e-8), f"A_k column {j}"
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        col = (euler_step(x0, u0 + e) - euler_step(x0, u0 - e)) / (2 * h)
        assert bk[:, j] == pytest.approx(col, abs=1e-8), f"B_k column {j}"


@pytest.mark.parametrize("delta", [0.05, 0.3, 0.5546, -0.2, -0.55])
@pytest.mark.parametrize(("wheelbase", "track"), [(2.6, 1.435), (0.85, 0.79)])
def test_ackermann_axes_meet_on_the_rear_axle_line(delta, wheelbase, track):
    """Each front wheel's axis (perpendicular to its heading through its centre) crosses the
    rear axle line at the bicycle's turn centre, l / tan(delta) to the side."""
    left, right = ackermann(delta, wheelbase, track)
    centre = wheelbase / math.tan(delta)
    for angle, y_wheel in ((left, track / 2), (right, -track / 2)):
        # the axis through (l, y_wheel) with direction (-sin a, cos a) meets x = 0 at:
        y_at_rear = y_wheel + wheelbase * math.cos(angle) / math.sin(angle)
        assert y_at_rear == pytest.approx(centre, rel=1e-9, abs=1e-9)
    assert abs(left) > abs(right) if delta > 0 else abs(right) > abs(left)  # inner wheel more


@pytest.mark.parametrize(("left", "right", "delta"), [
    (0.0, 0.0, 0.0),      # straight
    (0.1, 0.0, 0.05),     # one wheel straight: no common turn centre, the mean
    (0.1, -0.05, 0.025),  # the wheels disagree in sign (toe, a fault): the mean
    (-0.05, 0.1, 0.025),
])
def test_bicycle_angle_of_wheels_without_a_common_centre_is_their_mean(left, right, delta):
    assert bicycle_from_wheels(left, right, 2.6, 1.435) == pytest.approx(delta, abs=1e-15)


@pytest.mark.parametrize("delta", [0.2, -0.4])
def test_bicycle_angle_of_ackermann_wheels_is_the_turn_centres(delta):
    """Wheels set by the Ackermann rule come back to the bicycle angle whose turn centre
    l / tan(delta) they share, computed here from the left wheel alone."""
    wb, track = 2.6, 1.435
    left, right = ackermann(delta, wb, track)
    centre = track / 2 + wb / math.tan(left)  # where the left axis meets the rear axle line
    assert bicycle_from_wheels(left, right, wb, track) == pytest.approx(
        math.atan(wb / centre), abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
def test_start_range_ends_are_feasible_and_just_beyond_are_not(name):
    sc = get_scenario(name)
    r = scan_start_range(sc)
    y = r.start_y
    assert start_feasibility(sc, r.min, y) is None
    assert start_feasibility(sc, r.max, y) is None
    step = r.resolution_m
    assert start_feasibility(sc, r.min - 2 * step, y) == r.binds_min
    assert start_feasibility(sc, r.max + 2 * step, y) == r.binds_max


@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_names())
@pytest.mark.parametrize("controller", ["mpc", "pp"])
def test_every_ok_run_has_stopped_at_the_end(name, controller):
    sc = get_scenario(name)
    res = track(TrackRequest(sc, controller))
    if res.status.value == "ok":
        stop = LoopLimits.for_vehicle(sc.vehicle).stop_speed_m_s
        assert abs(res.series["v"][-1]) < stop


def test_annealing_cools_and_settles_on_a_known_energy():
    """E(x) = 1000 x on [0, 1], Table 1's schedule (T0 100, alpha 0.9, 50 x 50 trials). Each
    proposal is centred on the chain's current point, so the proposals show where the chain
    is. Hot at first (T = 100, width 1.0): proposals spread over much of [0, 1]. Cold at the end
    (T = 0.57, width 0.01): an uphill step of 0.01 costs dE = 10, accepted with probability
    exp(-10 / 0.57) ~ 2e-8, so the chain sits at x ~ 0 and every proposal of the last five
    temperature steps lies within a few widths of it."""
    from parksuite.planner import anneal

    calls: list[float] = []

    def energy(x: float) -> float:
        calls.append(x)
        return 1000.0 * x

    res = anneal(energy, (0.0, 1.0), seed=3)
    first, last = np.array(calls[1:51]), np.array(calls[-250:])
    assert first.max() - first.min() > 0.3  # the first step (width 1.0) explores widely
    assert last.max() < 0.05  # late uphill moves are (almost) never accepted
    assert res.x < 0.01 and res.n_evaluations == 2501
