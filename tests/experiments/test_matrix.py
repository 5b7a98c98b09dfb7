"""The parking test matrix: its axes, the smallest-passing rule, monotonicity in the slot
length, the command's JSON, and the same numbers in process and on workers."""

from __future__ import annotations

import json

import pytest

from parksuite.experiments.cli import main
from parksuite.experiments.matrix import (
    MatrixSpec,
    cell_scenario,
    cells_of,
    d_values,
    monotone_violations,
    run_matrix,
    smallest_passing,
)
from parksuite.models import load_scenario


def test_smallest_passing_rule():
    def cell(d, passed, gears=2):
        return {"vehicle": "paper", "planner": "search", "controller": "mpc", "d_m": d,
                "passed": passed, "gear_changes": gears}

    cells = [cell(1.0, True), cell(1.0, False), cell(1.2, True), cell(1.2, True),
             cell(0.8, True, gears=9), cell(2.7, True)]
    assert smallest_passing(cells) == {"paper/search/mpc": 1.2}
    assert smallest_passing([cell(1.0, False)]) == {"paper/search/mpc": None}


def test_matrix_axes():
    paper = d_values(4.30)
    assert dict(paper)["iso"] == pytest.approx(1.075) and dict(paper)["0.8"] == 0.8
    kit = dict(d_values(1.43))
    assert kit["0.8"] == pytest.approx(0.8 * 1.43 / 4.30)
    base = load_scenario("paper")
    sc = cell_scenario(base, 1.075, "iso", 1.0, "left", "without")
    assert sc.slot.length == pytest.approx(5.375) and sc.slot.depth == pytest.approx(1.84)
    assert sc.start[1] == pytest.approx(1.84 + 1.0 + base.vehicle.width / 2)
    assert sc.side == "left" and not sc.slot.kerb
    assert sc.criteria.kerb_gap  # the goal comes from the kerb-gap rule: it is required
    spec = MatrixSpec(planners=("paper", "search"), depths=("iso",), gaps=(1,),
                      sides=("right", "left"), d_labels=("2.7",))
    assert len(cells_of(spec)) == 4


@pytest.mark.slow
def test_matrix_cli_json(capsys, tmp_path):
    rc = main(["matrix", "--d", "2.7", "--depth", "iso", "--gap", "1.0", "--side", "right",
               "--planner", "paper,search", "--json", "--quiet", "--out", str(tmp_path)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert set(out) == {"cells", "smallest_passing_d_m", "monotone_violations"}
    assert out["smallest_passing_d_m"] == {"paper/paper/mpc": 2.7, "paper/search/mpc": 2.7}
    for c in out["cells"]:
        assert c["verdict"] == "pass" and c["planned_by"] == c["planner"]
        for key in ("criteria", "gear_changes", "time_to_park_s", "max_lateral_error_m",
                    "min_clearance_m"):
            assert c[key] is not None
    assert (tmp_path / "matrix.json").is_file()
    res = run_matrix(cells_of(MatrixSpec(planners=("paper",), depths=("iso",), gaps=(1,),
                                         sides=("right",), d_labels=("0.4",))))
    assert res["cells"][0]["status"] == "no_plan" and res["cells"][0]["reason"]


def test_monotone_violations_are_found_and_only_those():
    def cell(d, passed, gap=0.5):
        return {"vehicle": "paper", "planner": "search", "controller": "mpc", "depth": "iso",
                "kerb": "own", "gap_m": gap, "side": "right", "d_m": d, "passed": passed}
    ok = [cell(0.8, False), cell(1.2, True), cell(1.5, True), cell(2.7, True)]
    assert monotone_violations(ok) == []
    bad = [cell(0.8, True), cell(1.2, False), cell(1.5, True), cell(1.2, True, gap=1.0)]
    out = monotone_violations(bad)
    assert len(out) == 1 and "d 0.800 m passes, d 1.200 m fails" in out[0]


@pytest.mark.slow
@pytest.mark.mujoco
def test_the_matrix_is_monotone_in_the_slot_length():
    """The search in MuJoCo with MPC, paper car, the ISO depth with its kerb, one gap: if a
    slot length passes, every longer one of the same geometry passes."""
    res = run_matrix(cells_of(MatrixSpec(planners=("search",), depths=("iso",), gaps=(1,),
                                         sides=("right",), sim="mujoco",
                                         d_labels=("2.7", "1.5", "1.2", "iso"))))
    assert any(c["passed"] for c in res["cells"])
    assert res["monotone_violations"] == []


@pytest.mark.slow
@pytest.mark.subprocess
def test_matrix_is_the_same_in_process_and_on_workers():
    """Same cells, same numbers: here, and on a two-worker pool (timings aside)."""
    from parksuite.experiments.executors import LocalExecutor

    spec = MatrixSpec(planners=("search", "search-raw"), depths=("iso",), gaps=(1,),
                      sides=("right", "left"), d_labels=("2.7",), kerbs=("without",))
    here = run_matrix(cells_of(spec))
    with LocalExecutor(2) as ex:
        there = run_matrix(cells_of(spec), executor=ex)
    timing = {"wall_s", "plan_time_s"}
    for a, b in zip(here["cells"], there["cells"], strict=True):
        assert {k: v for k, v in a.items() if k not in timing} == \
            {k: v for k, v in b.items() if k not in timing}
    assert here["smallest_passing_d_m"] == there["smallest_passing_d_m"]
