"""Controller and planner plugins: loading (file, module, entry point), the example Stanley
tracker parking in both sims, fault isolation, and bad specs."""

from __future__ import annotations

import importlib.metadata
import json

import numpy as np
import pytest

from parksuite.control.plugin import PP, resolve_controller
from parksuite.experiments.cli import main
from parksuite.models import get_scenario
from parksuite.planner import PlannerError, plan
from parksuite.planner.plugin_loader import PluginSpecError
from parksuite.sim import Status, track
from parksuite.sim.request import TrackRequest

STANLEY = "examples/stanley.py:Stanley"
FAULTS = "tests/plugins/faults.py"
PLANNERS = "tests/plugins/planners.py"


def _fake_entry_points(monkeypatch, group: str, **eps: str) -> None:
    """Installed entry points of ``group`` as a package would register them."""
    import parksuite.planner.plugin_loader as loader

    fake = {n: importlib.metadata.EntryPoint(name=n, value=v, group=group)
            for n, v in eps.items()}
    real = loader.entry_points
    monkeypatch.setattr(loader, "entry_points", lambda g: fake if g == group else real(g))


def _same_run(a, b) -> None:
    assert a.status is b.status
    for key in ("x", "y", "yaw", "steer_cmd", "v_cmd", "lat_err"):
        assert np.array_equal(a.series[key], b.series[key]), key
    for key in ("max_lateral_error_m", "final_position_error_m", "duration_s"):
        assert a.metrics[key] == b.metrics[key], key


@pytest.mark.slow
def test_file_module_entry_point_and_class_give_the_same_numbers(monkeypatch):
    from examples.stanley import Stanley

    sc = get_scenario("paper")
    pr = plan(sc)
    direct = track(TrackRequest(sc, Stanley, plan_result=pr))
    assert direct.status is Status.OK
    _fake_entry_points(monkeypatch, "parksuite.controllers",
                       stanley="examples.stanley:Stanley", mypp="parksuite.control.plugin:PP")
    for spec in (STANLEY, "examples.stanley:Stanley", "stanley"):
        _same_run(track(TrackRequest(sc, spec, plan_result=pr)), direct)
    # the built-in pure pursuit goes through the same interface
    pp = track(TrackRequest(sc, PP, plan_result=pr))
    for spec in ("pp", "parksuite.control.plugin:PP", "mypp"):
        _same_run(track(TrackRequest(sc, spec, plan_result=pr)), pp)
    assert resolve_controller("stanley").source.startswith("entry point")


def test_plugins_command_lists_builtins_and_entry_points(monkeypatch, capsys):
    _fake_entry_points(monkeypatch, "parksuite.controllers", stanley="examples.stanley:Stanley")
    assert main(["plugins", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = [d["name"] for d in out["controllers"]]
    assert names == ["mpc", "pp", "stanley"]
    assert [d["name"] for d in out["planners"]] == ["paper", "search", "search-raw", "auto",
                                                   "trials"]


@pytest.mark.parametrize("sim", ["kinematic", "mujoco"])
@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
def test_stanley_parks_with_verdict_pass(name, sim):
    res = track(TrackRequest(get_scenario(name), STANLEY, sim=sim))
    assert res.status is Status.OK, res.reason
    assert res.verdict.passed, [c for c in res.verdict.criteria if not c.passed]
    # within a few centimetres of the path throughout (10 mm-scale on the paper car)
    assert res.metrics["max_lateral_error_m"] < 0.03


@pytest.mark.slow
def test_stanley_tracks_forward_segments_too():
    """A plan with a forward segment (start behind the slot): the front-axle law in use."""
    res = track(TrackRequest(get_scenario("paper-behind"), STANLEY))
    assert res.status is Status.OK and res.verdict.passed
    assert res.metrics["gear_changes"] >= 1


@pytest.mark.parametrize(("cls", "status", "needles"), [
    ("RaiseAt10", Status.PLUGIN_ERROR, ("RuntimeError", "step 10", "boom at ten")),
    ("ReturnNaN", Status.DIVERGED, ("non-finite", "step 0")),
    ("ReturnInf", Status.DIVERGED, ("non-finite", "step 0")),
    ("ReturnNone", Status.PLUGIN_ERROR,
     ("returned NoneType", "step 0", "parksuite.control.Command")),
    ("ReturnTuple", Status.PLUGIN_ERROR, ("returned tuple", "step 0")),
    ("RaiseInInit", Status.PLUGIN_ERROR, ("ValueError", "when built", "cannot build")),
])
def test_a_failing_plugin_ends_its_run_with_a_status(cls, status, needles):
    spec = f"{FAULTS}:{cls}"
    res = track(TrackRequest(get_scenario("paper"), spec))
    assert res.status is status
    assert spec in res.reason and "\n" not in res.reason
    for n in needles:
        assert n in res.reason, (n, res.reason)
    assert not res.verdict.passed
    raised = cls.startswith("Raise")
    assert ("traceback" in res.info) is raised
    if raised:
        assert "Traceback" in res.info["traceback"]
    # the steps before the failure are recorded: 10 for the plugin that fails on step 10
    assert res.series["t"].size == {"RaiseAt10": 10, "RaiseInInit": 0}.get(cls, 0)


def test_the_step_budget_is_off_by_default_and_ends_a_slow_step():
    spec = f"{FAULTS}:Sleepy"  # sleeps 50 ms on step 3
    sc = get_scenario("paper")
    pr = plan(sc)
    assert track(TrackRequest(sc, spec, plan_result=pr)).status is Status.OK
    res = track(TrackRequest(sc, spec, plan_result=pr, step_budget_s=0.02))
    assert res.status is Status.PLUGIN_ERROR
    assert "step 3" in res.reason and "budget" in res.reason
    assert res.series["t"].size == 3


@pytest.mark.mujoco
def test_a_failing_plugin_in_mujoco_is_a_status_too():
    res = track(TrackRequest(get_scenario("apollo-kit"), f"{FAULTS}:RaiseAt10", sim="mujoco"))
    assert res.status is Status.PLUGIN_ERROR and "step 10" in res.reason


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_campaign_goes_on_past_a_failing_plugin(tmp_path):
    from parksuite.experiments.campaign.driver import run_campaign
    from parksuite.experiments.campaign.records import RUNS_FILE, read_records
    from parksuite.experiments.campaign.spec import spec_from_dict
    from parksuite.experiments.executors import LocalExecutor

    spec = spec_from_dict({"name": "faults", "scenario": "apollo-kit", "sim": "kinematic",
                           "controllers": [f"{FAULTS}:RaiseAt10", "pp"], "seed": 3,
                           "sampler": {"kind": "halton", "n": 3},
                           "params": {"start.y_m": {"dist": "uniform", "low": -0.05,
                                                    "high": 0.05}}})
    with LocalExecutor(1) as ex:
        res = run_campaign(spec, tmp_path, executor=ex)
    recs = read_records(tmp_path / RUNS_FILE)
    bad = [r for r in recs if r["controller"].endswith("RaiseAt10")]
    good = [r for r in recs if r["controller"] == "pp"]
    assert len(bad) == len(good) == 3
    assert all(r["status"] == "plugin_error" and "boom at ten" in r["traceback"] for r in bad)
    assert all(r["status"] == "ok" and r["verdict"] == "pass" for r in good)
    assert res.summary["controllers"]["pp"]["passed"] == 3


@pytest.mark.parametrize(("spec", "needle"), [
    ("examples/missing.py:Stanley", "no file"),
    ("examples/stanley.py:Nope", "no attribute Nope"),
    (f"{FAULTS}:not_a_class", "not a class"),
    (f"{FAULTS}:NoStep", "no step()"),
    (f"{FAULTS}:WrongInit", "cannot be called"),
    ("no_such_module:X", "cannot import"),
    ("lqr", "unknown"),
])
def test_a_bad_controller_spec_is_a_one_line_error(spec, needle, capsys):
    with pytest.raises(PluginSpecError, match=needle):
        resolve_controller(spec)
    for argv in (["track", "--controller", spec], ["sweep", "--controller", spec, "--n", "1"],
                 ["matrix", "--controller", spec]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "--controller" in err and needle in err, err
        assert "Traceback" not in err


def test_options_reach_the_plugin_and_unknown_ones_are_refused(capsys):
    sc = get_scenario("paper")
    pr = plan(sc)
    base = track(TrackRequest(sc, STANLEY, plan_result=pr))
    slower = track(TrackRequest(sc, STANLEY, plan_result=pr, controller_options={"decay_wb": 1.5}))
    assert slower.metrics["max_lateral_error_m"] != base.metrics["max_lateral_error_m"]
    with pytest.raises(ValueError, match="takes no foo"):
        track(TrackRequest(sc, STANLEY, plan_result=pr, controller_options={"foo": 1}))
    assert main(["track", "--controller", STANLEY, "--np", "30"]) == 2
    assert "--np" in capsys.readouterr().err


# ---------------------------------------------------------------------------------- planners

def test_a_planner_plugin_returning_the_papers_segments_tracks_the_same():
    sc = get_scenario("paper")
    ref = track(TrackRequest(sc, "mpc", planner="paper"))
    got = track(TrackRequest(sc, "mpc", planner=f"{PLANNERS}:PaperSegments"))
    _same_run(got, ref)
    assert got.info["planner"] == f"{PLANNERS}:PaperSegments"


def test_a_planner_plugin_on_the_left_is_mirrored():
    import dataclasses

    sc = dataclasses.replace(get_scenario("paper"), side="left")
    from parksuite.planner.planners import plan_with

    ours, theirs = plan_with(sc, "paper"), plan_with(sc, f"{PLANNERS}:PaperSegments")
    for a, b in zip(ours.path_segments, theirs.path_segments, strict=True):
        assert np.array_equal(a.path.y, b.path.y)
    assert theirs.feasible and theirs.path_segments[0].path.y[0] < 0


@pytest.mark.parametrize(("cls", "match"), [
    ("Raises", "raised RuntimeError"),
    ("ReturnsPath", "expected a non-empty list"),
])
def test_a_failing_planner_plugin_is_a_planner_error(cls, match):
    from parksuite.planner.planners import plan_with

    with pytest.raises(PlannerError, match=match):
        plan_with(get_scenario("paper"), f"{PLANNERS}:{cls}")


def test_a_planner_plugin_that_misses_the_start_is_infeasible_and_says_so():
    from parksuite.planner.planners import plan_with

    res = plan_with(get_scenario("paper"), f"{PLANNERS}:Shifted")
    assert not res.feasible and "starts 0.100 m" in res.reason


def test_the_docs_minimal_plugin_runs_as_written(tmp_path):
    """The plugins page's complete minimal example, copied out of the page, parks the paper
    car, and examples/short_preview.py holds the same code."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    text = (root / "docs" / "plugins.md").read_text()
    block = next(b.split("\n", 1)[1] for b in text.split("```python")[1:]
                 if "class ShortPreview" in b).split("```")[0]
    assert block in (root / "examples" / "short_preview.py").read_text()
    (tmp_path / "mine.py").write_text(block)
    res = track(TrackRequest(get_scenario("paper"), f"{tmp_path / 'mine.py'}:ShortPreview"))
    assert res.status is Status.OK and res.verdict.passed, res.reason
