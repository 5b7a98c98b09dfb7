"""Plugins that misbehave as an attacker's or a careless user's would: each costs only its own
run, which ends with a status and a reason naming the plugin and the step (issue 21, items 1-3,
10-12 and 15). The plugins are in tests/plugins/."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from parksuite.experiments.campaign.driver import run_campaign
from parksuite.experiments.campaign.records import RUNS_FILE, read_records
from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.executors import LocalExecutor
from parksuite.models import get_scenario, scenario_from_dict
from parksuite.planner import plan
from parksuite.planner.planners import plan_with
from parksuite.sim import Status, track
from parksuite.sim.errors.profiles import load_profile
from parksuite.sim.loop import MAX_SIM_S
from parksuite.sim.request import TrackRequest

FAULTS = "tests/plugins/faults.py"
PLANNERS = "tests/plugins/planners.py"


@pytest.fixture(scope="module")
def paper():
    sc = get_scenario("paper")
    return sc, plan(sc)


@pytest.mark.parametrize("plugin, what", [
    ("ExitAt5", "raised SystemExit in step() at step 5"),
    ("HardExitAt5", "its process ended (exit code 4) in step() at step 5"),
    ("SegfaultAt5", "its process ended (signal SIGSEGV) in step() at step 5"),
    ("InterruptAt5", "raised KeyboardInterrupt in step() at step 5"),
    ("BaseAt5", "raised BaseException in step() at step 5"),
    ("RaiseAt10", "raised RuntimeError in step() at step 10"),
])
def test_a_plugin_that_exits_or_crashes_ends_only_its_run(paper, plugin, what):
    sc, pr = paper
    res = track(TrackRequest(sc, f"{FAULTS}:{plugin}", plan_result=pr))
    assert res.status is Status.PLUGIN_ERROR
    assert plugin in res.reason and what in res.reason, res.reason
    after = track(TrackRequest(sc, "mpc", plan_result=pr))  # this process is unharmed
    assert after.status is Status.OK


@pytest.mark.parametrize("sim", ["kinematic", pytest.param("mujoco", marks=pytest.mark.mujoco)])
def test_a_fault_under_an_error_profile_is_a_status_not_a_traceback(paper, sim):
    """Item 1: the car sensed the step on which the plugin failed; the run still ends with
    the plugin's status (the sensed rows outnumbered the recorded ones and broke the loop)."""
    sc, pr = paper
    prof = load_profile("apollo-kit-real")
    res = track(TrackRequest(sc, f"{FAULTS}:RaiseAt10", sim=sim, plan_result=pr, errors=prof,
                             seed=1))
    assert res.status is Status.PLUGIN_ERROR and "step 10" in res.reason
    assert res.series["t"].size == res.series["m_lat_err"].size == 10
    mpc = track(TrackRequest(sc, "mpc", sim=sim, plan_result=pr, errors=prof, seed=1,
                             step_budget_s=1e-9))
    assert mpc.status is Status.PLUGIN_ERROR and "over the step budget" in mpc.reason


def test_a_plugin_that_edits_its_reference_changes_no_other_run(paper):
    """Item 3: the plugin shifts the path it was given by 1 m; the plan (shared by every run
    in the process, as the campaign's cache shares it) and the next MPC run are untouched."""
    sc, pr = paper
    before = [seg.path.y.copy() for seg in pr.path_segments]
    clean = track(TrackRequest(sc, "mpc", plan_result=pr))
    track(TrackRequest(sc, f"{FAULTS}:EditsItsReference",
                       plan_result=pr))  # edits its own copy only
    assert all(np.array_equal(b, seg.path.y) for b, seg in zip(before, pr.path_segments,
                                                               strict=True))
    again = track(TrackRequest(sc, "mpc", plan_result=pr))
    assert again.metrics["max_lateral_error_m"] == clean.metrics["max_lateral_error_m"]
    assert again.verdict.passed


def test_a_loop_that_never_returns_is_stopped_by_the_step_budget(paper):
    """Item 12: the plugin spins for ever on its step 5; a 0.5 s budget ends the run."""
    sc, pr = paper
    t0 = time.monotonic()
    res = track(TrackRequest(sc, f"{FAULTS}:LoopForever", plan_result=pr, step_budget_s=0.5))
    assert time.monotonic() - t0 < 10.0
    assert res.status is Status.PLUGIN_ERROR and "within its wall budget" in res.reason
    assert "step 5" in res.reason


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("plugin", ["Chatty", "ExitAt5", "HardExitAt5"])
def test_track_json_parses_and_exits_1_whatever_the_plugin_does(plugin):
    """Items 2 and 11: exit 1 (a negative result) with one JSON object on stdout, never exit 0
    with nothing, whatever the plugin prints or however it ends."""
    p = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "track", "--json",
                        "--controller", f"{FAULTS}:{plugin}"], capture_output=True, text=True,
                       check=False, timeout=120)
    out = json.loads(p.stdout)
    if plugin == "Chatty":  # it parks; its prints went to stderr
        assert p.returncode == 0 and out["status"] == "ok"
        assert "chatty plugin says hello" in p.stderr
    else:
        assert p.returncode == 1 and out["status"] == "plugin_error", p.stderr


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_campaign_goes_on_past_plugins_that_exit_hang_or_crash(tmp_path):
    spec = spec_from_dict({
        "name": "hostile", "scenario": "paper", "sim": "kinematic", "seed": 3,
        "controllers": ["mpc", f"{FAULTS}:HardExitAt5", f"{FAULTS}:LoopForever",
                        f"{FAULTS}:SegfaultAt5"],
        "sampler": {"n": 2}, "stop": {"step_budget_s": 0.5}})
    with LocalExecutor(2) as ex:
        res = run_campaign(spec, tmp_path, executor=ex)
    recs = read_records(tmp_path / RUNS_FILE)
    assert len(recs) == 8
    by = {}
    for r in recs:
        by.setdefault(r["controller"].rpartition(":")[2], set()).add(r["status"])
    assert by["mpc"] == {"ok"}
    assert by["HardExitAt5"] == by["LoopForever"] == by["SegfaultAt5"] == {"plugin_error"}
    assert res.summary["controllers"]["mpc"]["passed"] == 2


def test_a_planner_plugins_path_is_checked_between_its_samples():
    """Item 10: the path's two end poses are each clear; the line between them runs through
    the car parked ahead of the slot, at the built-ins' 1 cm spacing the check sees it."""
    res = plan_with(get_scenario("paper"), f"{PLANNERS}:OnlyTheEnds")
    assert not res.feasible and "car_ahead" in res.reason
    ends = res.path_segments[0].path
    assert ends.x.size == 2


@pytest.mark.slow
def test_a_planner_plugin_that_exits_is_no_path_not_the_end(capsys):
    from parksuite.experiments.cli import main

    rc = main(["plan", "--planner", f"{PLANNERS}:Exits", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and not out["feasible"] and "raised SystemExit" in out["reason"]


def test_a_planner_plugins_own_keyboard_interrupt_is_its_failure(capsys):
    """A KeyboardInterrupt the plugin raises itself, with no interrupt sent to the process,
    is the planner's fault: no path, with the reason; the command goes on."""
    from parksuite.experiments.cli import main

    rc = main(["plan", "--planner", f"{PLANNERS}:Interrupts", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and not out["feasible"]
    assert "raised KeyboardInterrupt" in out["reason"]


@pytest.mark.subprocess
def test_a_real_interrupt_while_a_planner_plugin_plans_still_ends_the_command():
    """A SIGINT that reaches the process while the plugin plans is the user's Ctrl-C: the
    plan ends with KeyboardInterrupt within a second, not after the plugin's 5 s. Run in a
    process of its own with Python's own SIGINT handler and one thread (a test runner's
    worker may ignore SIGINT, or take it on another thread)."""
    script = ("import signal, time\n"
              # as an interactive process has it (a test runner may start us ignoring SIGINT)
              "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
              "from parksuite.models import get_scenario\n"
              "from parksuite.planner.planners import plan_with\n"
              "t0 = time.monotonic()\n"
              "try:\n"
              f"    plan_with(get_scenario('paper'), {PLANNERS + ':InterruptedByTheUser'!r})\n"
              "    print('planned')\n"
              "except KeyboardInterrupt:\n"
              "    print('interrupted', round(time.monotonic() - t0, 2))\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=60, check=False)
    assert run.returncode == 0, run.stderr[-3000:]  # the child's traceback, should it fail
    out = run.stdout.split()
    assert out[0] == "interrupted" and float(out[1]) < 4.0, out


@pytest.mark.slow
def test_every_run_has_a_simulated_time_cap():
    """Item 15: an acceleration limit of 1e-300 m/s^2 makes the speed profile last for ever;
    the run ends as a timeout at the cap."""
    sc = scenario_from_dict({"base": "paper", "vehicle": {"max_accel": 1e-300}})
    res = track(TrackRequest(sc, "mpc"))
    assert res.status is Status.TIMEOUT
    assert MAX_SIM_S - 0.1 <= res.series["t"][-1] <= MAX_SIM_S + 0.1


def test_the_faults_file_is_where_the_tests_say():
    assert Path(FAULTS).is_file() and Path(PLANNERS).is_file()
