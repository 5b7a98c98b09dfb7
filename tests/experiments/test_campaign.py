"""Campaigns: run i is the same whatever the worker count, a killed worker or an interrupted
campaign loses and duplicates nothing, replay equals the record, spec errors are one-line,
an all-zero spec is a plain track, the driver's memory stays flat, the intervals agree with
scipy, junit.xml lists the failures; the feasible-start map."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import tracemalloc
import xml.etree.ElementTree as ET

import pytest
from scipy import stats

from parksuite.experiments.campaign.driver import run_campaign
from parksuite.experiments.campaign.intervals import wilson
from parksuite.experiments.campaign.records import (
    RUNS_FILE,
    CampaignArgError,
    FolderError,
    read_records,
)
from parksuite.experiments.campaign.replay import compare_records, replay
from parksuite.experiments.campaign.spec import SpecError, spec_from_dict
from parksuite.experiments.cli import main
from parksuite.experiments.executors import LocalExecutor
from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import track
from parksuite.sim.request import TrackRequest

# a small noisy kinematic campaign on the Apollo kit, planned from the nominal start (the
# start-offset profile): some runs fail (a start pushed 0.2 m
# towards the kerb hits it), most pass
SMALL = {"name": "small", "scenario": "apollo-kit", "controllers": ["mpc", "pp"],
         "sim": "kinematic", "errors": "apollo-kit-start-offset", "seed": 7,
         "sampler": {"kind": "random", "n": 8},
         "params": {"start.y_m": {"dist": "uniform", "low": -0.25, "high": 0.1},
                    "errors.localisation.position_sigma_m": {"dist": "uniform", "low": 0.0,
                                                             "high": 0.03}}}


def _key(r):
    return (r["index"], r["controller"])


def _same(a: list[dict], b: list[dict]) -> None:
    """Equal record sets, timings and provenance aside."""
    da, db = {_key(r): r for r in a}, {_key(r): r for r in b}
    assert len(da) == len(a) and len(db) == len(b)  # no duplicates
    assert da.keys() == db.keys()
    for k in da:
        assert compare_records(da[k], db[k]) == [], k


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small campaign, uninterrupted, on one worker."""
    out = tmp_path_factory.mktemp("ref")
    spec = spec_from_dict(SMALL)
    with LocalExecutor(1) as ex:
        res = run_campaign(spec, out, executor=ex)
    return spec, out, read_records(out / RUNS_FILE), res


@pytest.mark.slow
def test_reference_campaign_has_every_run_once_and_both_verdicts(reference):
    spec, _, recs, res = reference
    assert len(recs) == 16 and len({_key(r) for r in recs}) == 16
    verdicts = {r["verdict"] for r in recs}
    assert verdicts == {"pass", "fail"}  # the space reaches past the criteria
    for r in recs:
        assert {"index", "seed", "controller", "params", "status", "verdict", "margin",
                "metrics", "criteria", "wall_s", "provenance"} <= r.keys()
        assert r["seed"] == spec.run_seed(r["index"])
    # MPC and PP ran on the same parameters and seed
    by = {_key(r): r for r in recs}
    for i in range(8):
        assert by[(i, "mpc")]["params"] == by[(i, "pp")]["params"]
    s = res.summary
    assert s["n"] == 8 and set(s["controllers"]) == {"mpc", "pp"}
    for c, d in s["controllers"].items():
        mine = [r for r in recs if r["controller"] == c]
        k = sum(r["verdict"] == "pass" for r in mine)
        assert d["runs"] == 8 and d["passed"] == k and d["success_rate"] == k / 8
        assert d["ci95"] == pytest.approx(list(wilson(k, 8)))
        failed = sum(1 for r in mine for cr in r["criteria"]
                     if cr["name"] == "final_position" and not cr["pass"])
        assert d["failed_criteria"].get("final_position", 0) == failed
        margins = [ce["margin"] if ce["margin"] is not None else -math.inf
                   for ce in d["counterexamples"]]
        assert margins == sorted(margins)  # worst first


@pytest.mark.slow
@pytest.mark.subprocess
def test_two_workers_give_the_same_records(reference, tmp_path):
    spec, _, recs, _ = reference
    with LocalExecutor(2) as ex:
        run_campaign(spec, tmp_path, executor=ex)
    _same(read_records(tmp_path / RUNS_FILE), recs)


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_killed_worker_loses_and_duplicates_nothing(reference, tmp_path):
    spec, _, recs, _ = reference
    killed = []
    with LocalExecutor(2) as ex:
        def kill_one(rec):
            if not killed:
                pid = ex.worker_pids()[0]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

        run_campaign(spec, tmp_path, executor=ex, on_record=kill_one)
    assert killed
    _same(read_records(tmp_path / RUNS_FILE), recs)


@pytest.mark.slow
@pytest.mark.subprocess
def test_interrupt_and_resume_equals_uninterrupted(reference, tmp_path):
    spec, _, recs, _ = reference

    def stop_after_five(rec, seen=[]):  # noqa: B006 - a counter across calls
        seen.append(rec)
        if len(seen) == 5:
            raise KeyboardInterrupt

    with LocalExecutor(2) as ex, pytest.raises(KeyboardInterrupt):
        run_campaign(spec, tmp_path, executor=ex, on_record=stop_after_five)
    partial = read_records(tmp_path / RUNS_FILE)
    assert 5 <= len(partial) < 16
    with open(tmp_path / RUNS_FILE, "ab") as fh:  # and a torn line, as a kill mid-write leaves
        fh.write(b'{"index": 3, "contr')
    with LocalExecutor(1) as ex:
        res = run_campaign(spec, tmp_path, executor=ex)
    assert res.ran == 16 - len(partial)
    _same(read_records(tmp_path / RUNS_FILE), recs)


@pytest.mark.slow
@pytest.mark.subprocess
def test_another_spec_in_the_folder_is_refused_unless_forced(reference, tmp_path):
    spec, out, _, _ = reference
    other = spec_from_dict({**SMALL, "seed": 8})
    with pytest.raises(FolderError, match="seed differs"):
        run_campaign(other, out)
    with LocalExecutor(1) as ex:
        res = run_campaign(other, tmp_path, executor=ex)
        again = run_campaign(other, tmp_path, executor=ex)  # same spec: nothing to redo
    assert res.ran == 16 and again.ran == 0


@pytest.mark.slow  # the reference campaign (5 s)
def test_replay_equals_the_record(reference):
    _, out, recs, _ = reference
    worst = min(recs, key=lambda r: r["margin"] if r["margin"] is not None else -1e9)
    stored, res, new = replay(out, worst["index"], worst["controller"])
    assert compare_records(stored, new) == []
    assert res.to_dict()["verdict"] == worst["verdict"]
    with pytest.raises(CampaignArgError, match="choose one") as err:
        replay(out, worst["index"])  # both controllers ran: say which
    assert err.value.argument == "controller"


@pytest.mark.slow
@pytest.mark.subprocess
def test_replay_cli_json_is_the_track_json(reference):
    _, out, recs, _ = reference
    r = recs[0]
    p = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "replay", str(out), "--run",
                        str(r["index"]), "--controller", r["controller"], "--json"],
                       capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["verdict"] == r["verdict"] and d["seed"] == r["seed"]
    assert d["max_lateral_error_m"] == r["metrics"]["max_lateral_error_m"]


@pytest.mark.slow
@pytest.mark.subprocess
def test_zero_error_spec_is_a_plain_track(tmp_path):
    spec = spec_from_dict({"scenario": "paper", "controllers": ["mpc"], "sim": "kinematic",
                           "sampler": {"n": 2},
                           "params": {"start.x_m": {"dist": "fixed", "value": 0.0},
                                      "errors.localisation.position_sigma_m": {
                                          "dist": "fixed", "value": 0.0}}})
    with LocalExecutor(1) as ex:
        run_campaign(spec, tmp_path, executor=ex)
    recs = read_records(tmp_path / RUNS_FILE)
    sc = get_scenario("paper")
    for r in recs:
        plain = track(TrackRequest(sc, "mpc", plan_result=plan(sc, seed=0), seed=r["seed"]))
        for k, v in plain.metrics.items():
            if k not in ("wall_s", "mpc_step_ms_median", "mpc_step_ms_p99"):
                assert r["metrics"][k] == v or (math.isnan(v) and r["metrics"][k] is None), k


def test_sampled_values_follow_the_distributions():
    spec = spec_from_dict({"sampler": {"kind": "random", "n": 400}, "params": {
        "slot.length": {"dist": "uniform", "low": 6.5, "high": 7.5},
        "errors.start.y_sigma_m": {"dist": "truncnormal", "mean": 0.05, "sigma": 0.05,
                                   "low": 0.0, "high": 0.1},
        "vehicle.mass": {"dist": "choice", "values": [1200, 1500]}}})
    s = spec.samples()
    length = [p["slot.length"] for p in s]
    assert 6.5 <= min(length) and max(length) <= 7.5
    assert stats.kstest(length, stats.uniform(6.5, 1.0).cdf).pvalue > 0.01
    sig = [p["errors.start.y_sigma_m"] for p in s]
    assert 0.0 <= min(sig) and max(sig) <= 0.1
    assert {p["vehicle.mass"] for p in s} == {1200.0, 1500.0}
    # run i's parameters do not depend on the others: sample(i) alone gives the same
    assert spec.sample(123) == s[123]


def test_halton_and_grid():
    halton = spec_from_dict({"sampler": {"kind": "halton", "n": 16}, "params": {
        "start.x_m": {"dist": "uniform", "low": 0.0, "high": 1.0}}})
    xs = sorted(p["start.x_m"] for p in halton.samples())
    # a low-discrepancy sequence: one point in each sixteenth
    assert [int(16 * x) for x in xs] == list(range(16))
    assert halton.sample(5) == halton.samples()[5]
    grid = spec_from_dict({"sampler": {"kind": "grid"}, "params": {
        "start.x_m": {"dist": "uniform", "low": -0.1, "high": 0.1, "levels": 3},
        "start.y_m": {"dist": "choice", "values": [0.0, 0.05]}}})
    pts = grid.samples()
    assert grid.runs == 6 and len(pts) == 6
    assert {(p["start.x_m"], p["start.y_m"]) for p in pts} == {
        (x, y) for x in (-0.1, 0.0, 0.1) for y in (0.0, 0.05)}


@pytest.mark.parametrize("data, field", [
    ({"sampler": {"kind": "random", "m": 3}}, "sampler.m"),
    ({"params": {"errors.localisation.position_sigma_m": {
        "dist": "normal", "mean": 0.0, "sigma": -0.1}}}, "sigma"),
    ({"params": {"start.x_m": {"dist": "uniform", "low": 0.2, "high": 0.1}}}, "low"),
    ({"params": {"start.x_m": {"dist": "uniform", "low": float("nan"), "high": 0.1}}}, "low"),
    ({"params": {"vehicle.wingspan": {"dist": "fixed", "value": 1.0}}}, "vehicle.wingspan"),
    ({"params": {"errors.localisation.position_sigma_m": {
        "dist": "uniform", "low": -0.1, "high": 0.1}}}, "position_sigma_m"),
    ({"controllers": ["mpc", "stanley"]}, "controllers"),
    ({"colour": "red"}, "colour"),
])
def test_spec_errors_name_the_field(data, field):
    with pytest.raises(SpecError, match=field.replace(".", r"\.")):
        spec_from_dict(data)


BAD_SPECS = [
    ('colour = "red"\n', "colour"),
    ('[params."start.x_m"]\ndist = "uniform"\nlow = 0.2\nhigh = 0.1\n', "low"),
    ('[params."start.x_m"]\ndist = "normal"\nmean = 0.0\nsigma = nan\n', "sigma"),
    ('[params."slot.colour"]\ndist = "fixed"\nvalue = 1.0\n', "slot.colour"),
]


@pytest.mark.parametrize("text, field", BAD_SPECS)
def test_cli_spec_errors(tmp_path, capsys, text, field):
    """Through the command line's entry in this process; as a process: the test below."""
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["sweep", "--spec", str(f), "--out", str(tmp_path / "c")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and field in err and "Traceback" not in err
    assert not (tmp_path / "c" / RUNS_FILE).exists()


@pytest.mark.subprocess
def test_a_spec_error_is_one_line_and_exit_2_as_a_process(tmp_path):
    text, field = BAD_SPECS[0]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    p = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "sweep", "--spec", str(f),
                        "--out", str(tmp_path / "c")], capture_output=True, text=True,
                       check=False)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and field in p.stderr and "Traceback" not in p.stderr


@pytest.mark.slow
@pytest.mark.subprocess
def test_cli_sweep_json_names(tmp_path):
    p = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "sweep", "--scenario",
                        "apollo-kit", "--controller", "both", "--n", "3", "--workers", "1",
                        "--out", str(tmp_path), "--json"], capture_output=True, text=True,
                       check=False)
    assert p.returncode in (0, 1), p.stderr
    s = json.loads(p.stdout)
    assert s["n"] == 3
    for c in ("mpc", "pp"):
        d = s["controllers"][c]
        assert {"runs", "passed", "success_rate", "ci95", "failed_criteria", "metrics"} <= d.keys()
        assert set(d["metrics"]["max_lateral_error_m"]) >= {"p50", "p95", "max"}
    lines = (tmp_path / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 6
    assert p.returncode == (0 if all(json.loads(ln)["verdict"] == "pass" for ln in lines) else 1)


@pytest.mark.slow  # the reference campaign (5 s)
def test_junit_lists_every_run_and_the_failed_criteria(reference):
    spec, out, recs, _ = reference
    root = ET.parse(out / "junit.xml").getroot()
    cases = root.findall(".//testcase")
    assert len(cases) == len(recs)
    fails = [c for c in cases if c.find("failure") is not None]
    assert len(fails) == sum(r["verdict"] != "pass" for r in recs)
    bad = next(r for r in recs if r["verdict"] != "pass" and r["criteria"])
    crit = next(c for c in bad["criteria"] if c["required"] and not c["pass"])
    case = next(c for c in cases if c.get("name") == f"run {bad['index']} seed {bad['seed']}"
                and c.get("classname").endswith(bad["controller"]))
    text = case.find("failure").text
    assert crit["name"] in text and f"{crit['actual']:.4g}" in text


@pytest.mark.slow
@pytest.mark.subprocess
def test_driver_memory_is_flat_over_200_runs(tmp_path):
    # the driver's memory is the subject, not the runs': 200 alike runs of the ideal kit
    # (one plan, cached in each worker: 0.02 s a run, where sampled real-car runs plan anew
    # at 0.26 s), each record about 4 kB, twice the growth allowed per run below
    spec = spec_from_dict({"scenario": "apollo-kit", "controllers": ["pp"], "seed": 3,
                           "sampler": {"n": 200}})
    marks = []

    def mark(rec, n=[0]):  # noqa: B006 - a counter across calls
        n[0] += 1
        if n[0] in (50, 200):
            marks.append(tracemalloc.get_traced_memory()[0])

    with LocalExecutor(2) as ex:
        ex.start()  # workers forked before tracing starts: only the driver is traced
        tracemalloc.start()
        try:
            run_campaign(spec, tmp_path, executor=ex, on_record=mark)
        finally:
            tracemalloc.stop()
    growth_per_run = (marks[1] - marks[0]) / 150
    assert growth_per_run < 2_000  # bytes per run (a kept record is about 6 kB)


@pytest.mark.slow
@pytest.mark.subprocess
def test_stop_after_k_failures(tmp_path):
    spec = spec_from_dict({**SMALL, "sampler": {"n": 40},
                           "params": {"start.y_m": {"dist": "fixed", "value": -0.3}},
                           "stop": {"max_failures": 3}})
    with LocalExecutor(1) as ex:
        res = run_campaign(spec, tmp_path, executor=ex)
    recs = read_records(tmp_path / RUNS_FILE)
    assert res.stopped == "3 failures reached" and res.summary["stopped"] == res.stopped
    assert 3 <= sum(r["verdict"] != "pass" for r in recs) and len(recs) < 80
    # the stop is at a batch boundary: at most the batches in flight finish after it
    assert len(recs) <= 3 + 2 * 16


def test_a_run_that_raises_is_a_failed_record_not_a_crash():
    from parksuite.experiments.campaign.runner import run_batch

    spec = spec_from_dict(SMALL)
    good = {"index": 0, "seed": spec.run_seed(0), "controller": "pp", "params": {}}
    bad = {**good, "index": 1, "controller": "stanley"}
    recs = run_batch(spec.to_dict(), [bad, good])
    assert recs[0]["status"] == "error" and recs[0]["verdict"] == "fail"
    assert "stanley" in recs[0]["reason"]
    assert recs[1]["status"] != "error" and recs[1]["criteria"]  # the next run still ran


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("argv", [["sweep", "--n", "1", "--out", "/proc/forbidden"],
                                  ["map", "--x", "8:8.1:2", "--y", "3.6", "--out",
                                   "/proc/forbidden"]])
def test_an_unwritable_out_folder_is_a_one_line_error(argv):
    p = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        *argv], capture_output=True,
                       text=True, check=False)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.count("\n") == 1 and "--out" in p.stderr
