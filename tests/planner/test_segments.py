"""Paths of several segments: the approach from wherever the car stopped, continuity at the
joints, collision-free outlines against the brute-force footprint test, gear changes counted by
hand, the car at rest at each cusp in both sims, and a property test over the stop region."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parksuite.models import get_scenario
from parksuite.models.criteria import gear_changes
from parksuite.planner import PlannerError, plan
from parksuite.planner.geometry.footprint import clearance_bruteforce
from parksuite.sim import track
from parksuite.sim.request import TrackRequest

PAPER = get_scenario("paper")
CAR = PAPER.vehicle


def _stop(x: float, gap: float, yaw: float = 0.0):
    """The paper scenario with the car stopped at rear-axle x, ``gap`` m from the parked row."""
    return PAPER.with_start((x, PAPER.slot.depth + gap + CAR.width / 2), yaw)


@pytest.fixture(scope="module")
def plans():
    return {name: plan(get_scenario(name)) for name in ("paper", "paper-far", "paper-behind")}


@pytest.mark.slow  # the module's plans fixture plans the approach (7 s)
def test_a_start_in_the_window_is_the_papers_one_segment(plans):
    pr = plans["paper"]
    assert len(pr.path_segments) == 1 and pr.approach is None
    seg = pr.path_segments[0]
    assert seg.direction == -1 and seg.path is pr.path  # the paper's curve itself
    assert pr.gear_changes == 1


@pytest.mark.slow  # the module's plans fixture plans the approach (7 s)
def test_past_the_window_is_one_reverse_segment(plans):
    pr = plans["paper-far"]
    assert pr.feasible and pr.approach.manoeuvre == "reverse"
    assert [s.direction for s in pr.path_segments] == [-1]
    assert pr.gear_changes == gear_changes([-1]) == 1  # by hand: the first reverse counts 1
    lo, hi = pr.approach.window
    assert lo <= pr.approach.target[0] <= hi
    assert pr.approach.target[0] == pytest.approx(0.5 * (lo + hi), abs=0.5 * (hi - lo) / 8 + 1e-9)


@pytest.mark.slow  # the module's plans fixture plans the approach (7 s)
def test_behind_the_window_is_forward_then_reverse(plans):
    pr = plans["paper-behind"]
    assert pr.feasible and pr.approach.manoeuvre == "forward"
    assert [s.direction for s in pr.path_segments] == [1, -1]
    # by hand: forward (no reverse yet: 0), then the change into reverse: 1
    assert pr.gear_changes == 1


@pytest.mark.slow  # the module's plans fixture plans the approach (7 s)
@pytest.mark.parametrize("name", ["paper-far", "paper-behind"])
def test_joints_are_continuous_and_curvature_within_a_segment(plans, name):
    pr = plans[name]
    segs = pr.path_segments
    for a, b in zip(segs, segs[1:], strict=False):  # cusps: position and heading continuous
        assert (a.path.x[-1], a.path.y[-1]) == pytest.approx((b.path.x[0], b.path.y[0]),
                                                             abs=1e-6)
        assert a.path.yaw[-1] == pytest.approx(b.path.yaw[0], abs=1e-6)
        assert a.path.kappa[-1] == pytest.approx(b.path.kappa[0], abs=1e-6)
    for seg in segs:
        p = seg.path
        ds = np.diff(p.s)
        assert ds.max() <= 0.0101 and (np.hypot(np.diff(p.x), np.diff(p.y)) <= 0.0102).all()
        assert np.abs(np.diff(p.yaw)).max() < 0.01  # heading moves < 0.01 rad per cm
        # curvature continuous: no jump beyond what 1 cm of the steepest change allows
        assert np.abs(np.diff(p.kappa)).max() < 0.01
        assert np.abs(p.kappa).max() <= CAR.kappa_limit + 1e-9
    assert segs[0].path.x[0] == pytest.approx(pr.start[0]) and \
        segs[-1].path.x[-1] == pytest.approx(pr.goal[0])


@pytest.mark.slow  # the module's plans fixture plans the approach (7 s)
@pytest.mark.parametrize("name", ["paper-far", "paper-behind"])
def test_outline_is_collision_free_by_brute_force(plans, name):
    pr = plans[name]
    sc = pr.scenario
    for seg in pr.path_segments:
        p = seg.path
        for i in range(0, len(p), 25):
            for box in sc.obstacles():
                overlaps, _ = clearance_bruteforce(CAR, box, float(p.x[i]), float(p.y[i]),
                                                   float(p.yaw[i]), per_edge=400)
                assert not overlaps, (name, i, box.name)


@pytest.mark.slow  # the module's plans fixture plans the approach (7 s)
@pytest.mark.mujoco
@pytest.mark.parametrize("sim", ["kinematic", "mujoco"])
@pytest.mark.parametrize("ctrl", ["mpc", "pp"])
def test_the_car_rests_at_the_cusp_and_parks(plans, sim, ctrl):
    sc, pr = get_scenario("paper-behind"), plans["paper-behind"]
    res = track(TrackRequest(sc, ctrl, sim=sim, plan_result=pr))
    assert res.status.value == "ok" and res.verdict.passed, res.reason
    s = res.series
    k = int(np.argmax(s["segment"] > 0))  # first step on the reverse segment
    assert k > 0
    # before the switch the car was at rest (the loop switches only below the stop speed)
    assert abs(s["v"][k]) < 0.02 * CAR.length / 4.30 + 1e-12
    # no driving in reverse before the cusp (MuJoCo's tyres let the car creep back a few cm/s
    # as the brake takes hold: below 0.05 m/s)
    assert s["v"][:k].min() > -0.05
    assert s["v"][k + 40] < 0  # and then it reverses
    near = np.abs(s["t"] - s["t"][k]) <= 1.0
    assert np.abs(s["lat_err"][near]).max() < 0.01  # bounded through the cusp
    assert res.metrics["gear_changes"] >= 1
    assert "segment1_max_lateral_error_m" in res.metrics


def test_dry_steering_is_measured():
    """The metric sums the steering travel while the car is still: a run that stands and
    steers scores the steering done, one that steers only while rolling scores zero."""
    from parksuite.sim.metrics import manoeuvre_metrics

    still = {"v": np.zeros(5), "v_cmd": np.zeros(5), "steer": np.array([0, .1, .2, .2, .1])}
    assert manoeuvre_metrics(still, 0.02)["standstill_steer_rad"] == pytest.approx(0.3)
    rolling = {"v": np.full(5, -0.5), "v_cmd": np.full(5, -0.5),
               "steer": np.array([0, .1, .2, .2, .1])}
    assert manoeuvre_metrics(rolling, 0.02)["standstill_steer_rad"] == 0.0
    fwd_rev = {"v": np.array([0.5, 0.5, 0.0, -0.5]), "v_cmd": np.array([0.5, 0.5, 0.0, -0.5]),
               "steer": np.zeros(4)}
    assert manoeuvre_metrics(fwd_rev, 0.02)["gear_changes"] == 1


@pytest.mark.slow
def test_no_approach_is_a_negative_result_naming_why():
    # stopped turned 30 deg towards the parked row, 0.5 m from it: no curvature-feasible way
    pr = plan(_stop(12.0, 0.5, -math.radians(30)))
    assert not pr.feasible and "no approach" in pr.reason


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x=st.floats(-PAPER.slot.neighbour_length / 2, PAPER.slot.length + 10.0),
       gap=st.floats(0.5, 1.5), yaw=st.floats(-math.radians(5), math.radians(5)))
def test_every_stop_plans_or_says_why(x, gap, yaw):
    try:
        pr = plan(_stop(x, gap, yaw))
    except PlannerError as exc:  # a negative result, with its reason
        assert str(exc)
        return
    if not pr.feasible:
        assert pr.reason
        return
    for seg in pr.path_segments:
        assert np.abs(seg.path.kappa).max() <= CAR.kappa_limit + 1e-9
    from parksuite.planner.geometry.footprint import clearance

    for seg in pr.path_segments:
        p = seg.path
        assert clearance(CAR, PAPER.obstacles(), p.x, p.y, p.yaw).collision_free
