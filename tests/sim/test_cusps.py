"""Segments driven to their end: the steering set at standstill before a segment starts, a
creep floor that drives a 0.1 m segment to its end with every built-in tracker, and a stall
that ends the run with a status well before the timeout."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from empty_world import EmptyWorldPlant

from parksuite.control import Reference
from parksuite.control.plugin import MPC, PP
from parksuite.control.segments import SegmentedReference, SegmentSequencer
from parksuite.experiments.matrix import cell_scenario
from parksuite.models import get_scenario
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.arcs import Arc, sample_arcs
from parksuite.planner.planners import plan_with
from parksuite.sim import track
from parksuite.sim.batch import run_closed_loop
from parksuite.sim.cusps import CuspPolicy, SegmentGuard
from parksuite.sim.loop import LoopLimits, Status
from parksuite.sim.request import TrackRequest

SC = get_scenario("paper")
CAR = SC.vehicle
DT = 0.05  # s
POLICY = CuspPolicy().for_vehicle(CAR)
KAPPA = 0.8 * CAR.kappa_limit  # 1/m


class Plant(EmptyWorldPlant):
    """The kinematic plant in an empty world (``stuck``: it never moves)."""

    def __init__(self, start, stuck: bool = False, car=CAR) -> None:
        super().__init__(car, start)
        self.stuck = stuck

    def advance(self, steer_cmd, drive, brake, duration):
        self.p.advance(steer_cmd, 0.0 if self.stuck else drive, 1.0 if self.stuck else brake,
                       duration)


def _manoeuvre(middle_m: float, car=CAR):
    """Reverse 1.5 m on a left arc, forward ``middle_m`` on a right arc, reverse 1.5 m
    straight (lengths of the arcs scaled with the car): its references and where it ends."""
    k = length_scale(car.length)
    kappa = 0.8 * car.kappa_limit
    start = (5.0 * k, 0.0, 0.0)
    arcs = [Arc(-1, kappa, 1.5 * k), Arc(1, -kappa, middle_m), Arc(-1, 0.0, 1.5 * k)]
    refs, pose = [], start
    for a in arcs:
        path = sample_arcs(pose, [a], 0.005 * k)
        refs.append(Reference(path, 0.5 * k * a.direction, 0.5 * car.max_accel,
                              car.wheelbase))
        pose = (float(path.x[-1]), float(path.y[-1]), float(path.yaw[-1]))
    return start, refs, pose


def _trackers(kind: str, refs, car=CAR):
    cls = MPC if kind == "mpc" else PP
    return SegmentSequencer([cls(copy.copy(r), car, dt=DT) for r in refs])


@pytest.mark.parametrize("kind", ["mpc", "pp"])
@pytest.mark.parametrize("name, middle_m", [("paper", 0.1), ("apollo-kit", 0.03)])
def test_a_short_middle_segment_is_driven_to_its_end(kind, name, middle_m):
    car = get_scenario(name).vehicle
    policy = CuspPolicy().for_vehicle(car)
    start, refs, end = _manoeuvre(middle_m, car)
    ref = SegmentedReference(refs)
    limits = LoopLimits.for_vehicle(car)
    guard = SegmentGuard(policy, car.wheelbase, limits.stop_speed_m_s)
    res = run_closed_loop(Plant(start, car=car), _trackers(kind, refs, car), ref,
                          goal=end[:2], dt=DT, limits=limits, segment_guard=guard)
    assert res.status is Status.OK, res.reason
    seg = res.series["segment"]
    assert set(seg.tolist()) == {0.0, 1.0, 2.0}  # every segment driven
    # the middle one over its length, to within the stop distance and 1 cm (scaled)
    s1 = res.series["s"][seg == 1]
    assert s1.max() - s1.min() == pytest.approx(
        middle_m, abs=policy.stop_distance_m + 0.01 * length_scale(car.length))
    assert res.metrics["gear_changes"] == 3.0
    assert res.metrics["final_position_error_m"] < 0.05 * length_scale(car.length)


def test_the_steering_is_set_standing_still_before_a_curved_segment():
    start, refs, end = _manoeuvre(0.5)
    guard = SegmentGuard(POLICY, CAR.wheelbase, 0.02)
    res = run_closed_loop(Plant(start), _trackers("pp", refs), SegmentedReference(refs),
                          goal=end[:2], dt=DT, limits=LoopLimits.for_vehicle(CAR),
                          segment_guard=guard)
    s = res.series
    target = math.atan(CAR.wheelbase * KAPPA)  # the first arc's steer
    first_move = int(np.argmax(np.abs(s["v"]) > 0.02))
    assert abs(s["steer"][first_move] - target) <= POLICY.settle_rad + 1e-9
    assert res.metrics["standstill_steer_rad"] >= target - POLICY.settle_rad


def test_a_car_that_cannot_move_stalls_with_a_status():
    start, refs, end = _manoeuvre(0.5)
    guard = SegmentGuard(POLICY, CAR.wheelbase, 0.02)
    res = run_closed_loop(Plant(start, stuck=True), _trackers("mpc", refs),
                          SegmentedReference(refs), goal=end[:2], dt=DT,
                          limits=LoopLimits.for_vehicle(CAR), segment_guard=guard)
    assert res.status is Status.STALLED and "stood still" in res.reason
    # the steering settles (at most settle_max_s), then stall_s standing: far from the timeout
    t_end = float(res.series["t"][-1])
    assert POLICY.stall_s <= t_end <= POLICY.settle_max_s + POLICY.stall_s + 2 * DT


def test_the_guard_rules():
    g = SegmentGuard(POLICY, CAR.wheelbase, 0.02)
    assert g.speed(0.0, 1.0, -1) == -POLICY.creep_m_s  # floored in the segment's direction
    assert g.speed(-0.4, 1.0, -1) == -0.4  # faster already: unchanged
    assert g.speed(0.0, POLICY.stop_distance_m / 2, -1) == 0.0  # near the end: free to stop
    assert g.stalled(0.0, 0.0, 1.0) is None and g.stalled(POLICY.stall_s - 0.1, 0.0, 1.0) is None
    assert g.stalled(POLICY.stall_s, 0.0, 1.0)
    assert g.stalled(POLICY.stall_s + 1, 0.5, 1.0) is None  # moving again


def test_a_reference_slower_than_the_stop_speed_still_gets_the_car_there():
    """A segment whose speed profile tops out at 0.01 m/s (below the 0.02 m/s that counts as
    stopped): the creep floor drives it at 0.1 m/s; without the floor it would crawl past
    the timeout."""
    start = (5.0, 0.0, 0.0)
    path = sample_arcs(start, [Arc(-1, 0.0, 1.0)], 0.005)
    slow = Reference(path, -0.01, 0.5 * CAR.max_accel, CAR.wheelbase)
    ref = SegmentedReference([slow, copy.copy(slow)])
    ref.refs[1] = Reference(sample_arcs((4.0, 0.0, 0.0), [Arc(1, 0.0, 0.5)], 0.005), 0.01,
                            0.5 * CAR.max_accel, CAR.wheelbase)
    guard = SegmentGuard(POLICY, CAR.wheelbase, 0.02)
    res = run_closed_loop(Plant(start), SegmentSequencer([PP(copy.copy(r), CAR, dt=DT)
                                                          for r in ref.refs]),
                          ref, goal=(4.5, 0.0), dt=DT, limits=LoopLimits.for_vehicle(CAR),
                          segment_guard=guard, timeout=60.0)
    assert res.status is Status.OK, res.reason
    assert float(res.series["t"][-1]) < 30.0  # 1.5 m at about 0.1 m/s, plus the stops


@pytest.mark.slow
@pytest.mark.mujoco
@pytest.mark.parametrize("controller", ["mpc", "pp", "examples/stanley.py:Stanley"])
def test_every_tracker_parks_the_iso_slot_with_its_kerb(controller):
    """The paper car, ISO 16787 slot (L + 0.25 L, W + 0.2 m) with its 0.15 m kerb, the
    matrix's 1.0 m start gap: the search's plan, in MuJoCo, passes every required criterion
    (at most 8 gear changes among them)."""
    sc = cell_scenario(SC, 0.25 * CAR.length, "iso", 1.0, "right", "own")
    plan = plan_with(sc, "search")
    assert plan.feasible, plan.reason
    run = track(TrackRequest(sc, controller, sim="mujoco", plan_result=plan))
    assert run.verdict.passed, (run.status, run.reason, run.verdict.failed())
