"""Tight slots with a kerb in MuJoCo (issue: park where the geometry allows): the paper car in
the ISO 16787 slot and in L + 0.8 m, the Apollo kit in the smallest slot the reversed-trials
construction leaves in 8 gear changes, and a TPCAP-format case; each with MPC, every required
criterion passing; and the margin rule the plans keep (the margin at least twice the largest
lateral tracking error on the in-slot moves).

Why the kit is not tested in its ISO slot (L + 0.25 L): under the margin rule the construction
itself needs 9 gear changes there (asserted below), so no planner is expected to do it in 8.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from parksuite.experiments.matrix import cell_scenario, d_values, trials_count
from parksuite.models import get_scenario
from parksuite.models.criteria import MAX_GEAR_CHANGES
from parksuite.models.paper_numbers import length_scale
from parksuite.models.tpcap import case_from_numbers, read_case
from parksuite.planner.planners import plan_with
from parksuite.planner.search.exit_first import ExitConfig
from parksuite.sim import track
from parksuite.sim.request import TrackRequest

DATA = Path(__file__).parent.parent / "data"


def _cell(name: str, label: str, gap_paper_m: float, side: str):
    base = get_scenario(name)
    d = dict(d_values(base.vehicle.length))[label]
    gap = gap_paper_m * (length_scale(base.vehicle.length) if base.vehicle.length < 4 else 1.0)
    return cell_scenario(base, d, "iso", gap, side, "with")


def _park(sc):
    plan = plan_with(sc, "search")
    assert plan.feasible, plan.reason
    res = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=plan, seed=0))
    return plan, res


def _in_slot_error(plan, res) -> float:
    """The largest lateral error on the one-arc moves after the first segment (the moves the
    construction makes inside the slot), m."""
    errs = [res.metrics[f"segment{k}_max_lateral_error_m"]
            for k, how in enumerate(plan.smoothing) if k > 0 and "stop-and-steer" not in how
            and f"segment{k}_max_lateral_error_m" in res.metrics]
    return max(errs)


@pytest.mark.mujoco
@pytest.mark.parametrize("name, label, gap, side", [
    ("paper", "iso", 0.5, "right"), ("paper", "iso", 1.5, "left"),
    ("paper", "0.8", 1.0, "right"), ("paper", "0.7", 1.5, "left"),
    ("apollo-kit", "1.5", 0.5, "right"), ("apollo-kit", "1.2", 1.5, "right"),
])
def test_tight_slot_with_a_kerb_parks_in_mujoco(name, label, gap, side):
    sc = _cell(name, label, gap, side)
    assert sc.slot.kerb and not sc.slot.kerb_is_wall  # the 2.5-D kerb
    plan, res = _park(sc)
    assert res.status.value == "ok", res.reason
    assert res.verdict.passed, res.verdict.failed()
    assert res.metrics["gear_changes"] <= MAX_GEAR_CHANGES
    assert res.metrics["gear_changes"] == plan.gear_changes  # no extra moves at the cusps
    margin = ExitConfig().for_vehicle(sc.vehicle.length).margin_m
    assert plan.clearance.min_clearance_m >= margin - 1e-9
    # the rule: the margin at least twice the tracking error on the in-slot moves
    assert 2.0 * _in_slot_error(plan, res) <= margin


def test_the_kit_iso_slot_is_beyond_the_construction_in_8():
    sc = _cell("apollo-kit", "iso", 1.0, "right")
    count, _ = trials_count(sc.canonical)
    assert count is not None and count > MAX_GEAR_CHANGES
    count_12, _ = trials_count(_cell("apollo-kit", "1.2", 1.0, "right").canonical)
    assert count_12 is not None and count_12 <= MAX_GEAR_CHANGES


@pytest.mark.mujoco
def test_a_tpcap_format_case_plans_and_parks():
    # tests/data/tpcap_parallel.csv: a 5.9 m slot (L + 1.21 m for TPCAP's 4.689 m car) between
    # two parked cars with a wall behind, the lane on the left, the start 6.8 m ahead and 3.3 m
    # out; the whole case turned by 30 deg and moved by (12, -4) m, so the import recentres it
    sc = read_case(DATA / "tpcap_parallel.csv")
    assert sc.layout == "scene" and sc.frame_yaw == pytest.approx(0.5235988, abs=1e-6)
    plan, res = _park(sc)
    assert plan.search.time_s < 3.0
    assert res.status.value == "ok", res.reason
    assert res.verdict.passed, res.verdict.failed()


def _box(x0: float, x1: float, y0: float, y1: float) -> list[float]:
    return [x0, y0, x1, y0, x1, y1, x0, y1]


def _case(start: tuple, boxes: list[list[float]], name: str):
    """A TPCAP-format case vector: start, goal (0, 0, 0), the obstacles as 4-vertex boxes."""
    v = [*start, 0.0, 0.0, 0.0, len(boxes), *[4] * len(boxes)]
    for b in boxes:
        v += b
    return case_from_numbers(v, name)


@pytest.mark.mujoco
def test_a_bay_open_at_its_rear_is_left_straight_back_and_parked_from_far():
    # TPCAP case 19's shape: a 3 m wide bay, walls on three sides, its open end behind the
    # car; the start 25 m away facing away from it, past a block. The trials (nose out) cannot
    # turn in the bay; the way out is a car length straight back (measured: the search alone
    # found no path in 60 s on case 19)
    sc = _case((-22.0, 12.0, 2.2), [
        _box(-1.0, 5.0, 1.5, 1.7), _box(-1.0, 5.0, -1.7, -1.5), _box(4.3, 4.6, -1.5, 1.5),
        _box(-14.0, -9.0, -2.0, 8.0)], "bay")
    plan, res = _park(sc)
    assert plan.search.method.startswith("exit-first + hybrid-a*") and plan.search.time_s < 3.0
    assert res.status.value == "ok", res.reason
    assert res.verdict.passed, res.verdict.failed()


def test_a_slot_open_only_away_from_the_start_is_left_on_that_side():
    # TPCAP case 20's shape: the start on the car's left, beyond a wall along the slot's left
    # side; the lane that leads out is on the right. The trials towards the start's side wedge
    # at once, those towards the other side get out
    sc = _case((0.0, 6.0, 0.0), [
        _box(-9.0, 9.0, 1.3, 1.5),  # the wall on the left, 0.33 m from the car
        _box(-6.0, -1.45, -1.0, 1.0), _box(4.7, 9.0, -1.0, 1.0)], "other-side")  # L + 1.46 m
    plan = plan_with(sc, "search")
    assert plan.feasible, plan.reason
    assert plan.search.method.startswith("exit-first") and plan.search.time_s < 3.0
    res = track(TrackRequest(sc, "mpc", plan_result=plan, seed=0))  # kinematic
    assert res.status.value == "ok", res.reason
