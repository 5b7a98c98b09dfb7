"""Planner plugins run in a process of their own: a plugin that exits, crashes in native code,
never returns, returns non-finite poses, drives through an obstacle or edits the scenario ends
that plan with a one-line reason (a run: ``no_plan``), and the command or campaign goes on."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from parksuite.experiments.campaign.driver import run_campaign
from parksuite.experiments.campaign.records import RUNS_FILE, read_records
from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.cli import main
from parksuite.experiments.executors import LocalExecutor
from parksuite.models import get_scenario
from parksuite.planner import PlannerError
from parksuite.planner.planners import BUILTIN_PLANNERS, plan_with
from parksuite.planner.plugin import plan_plugin, resolve_planner

PLANNERS = str(Path(__file__).resolve().parents[1] / "plugins" / "planners.py")


@pytest.mark.parametrize(("attr", "says"), [
    ("ExitsHard", "its process ended (exit code 3) without an answer"),
    ("Crashes", "its process ended (signal SIGSEGV) without an answer"),
])
def test_a_planner_that_ends_its_process_is_no_path(attr, says):
    with pytest.raises(PlannerError, match=f"planner .*{attr}") as exc:
        plan_with(get_scenario("paper"), f"{PLANNERS}:{attr}")
    assert says in str(exc.value)


def test_a_planner_past_its_budget_is_stopped():
    ref = resolve_planner(f"{PLANNERS}:Loops", BUILTIN_PLANNERS)
    with pytest.raises(PlannerError, match="did not return within 0.5 s; its process was "
                       "stopped"):
        plan_plugin(ref, get_scenario("paper").canonical, budget_s=0.5)


def test_non_finite_poses_are_refused():
    with pytest.raises(PlannerError, match="finite Path samples"):
        plan_with(get_scenario("paper"), f"{PLANNERS}:NaNPoses")


def test_a_planner_cannot_move_the_goal_it_is_judged_against():
    sc = get_scenario("paper")
    res = plan_with(sc, f"{PLANNERS}:MovesTheGoal")
    assert not res.feasible and "ends" in res.reason
    assert res.goal == sc.goal  # the suite's own goal, not the plugin's


def test_the_command_reports_a_crashed_planner_and_exits_one(capsys):
    rc = main(["plan", "--planner", f"{PLANNERS}:Crashes", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and not out["feasible"] and "SIGSEGV" in out["reason"]


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_campaign_with_a_crashing_planner_goes_on(tmp_path):
    spec = spec_from_dict({"name": "crash", "scenario": "apollo-kit", "controllers": ["pp"],
                           "sim": "kinematic", "errors": "ideal", "seed": 1,
                           "planner": f"{PLANNERS}:Crashes",
                           "sampler": {"kind": "random", "n": 6},
                           "params": {"start.y_m": {"dist": "normal", "mean": 0.0,
                                                    "sigma": 0.01}}})
    with LocalExecutor(2) as ex:
        run_campaign(spec, tmp_path, executor=ex)
    recs = read_records(tmp_path / RUNS_FILE)
    assert len(recs) == 6
    assert all(r["status"] == "no_plan" and "SIGSEGV" in r["reason"] for r in recs)
