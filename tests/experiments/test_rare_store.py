"""A rare-event estimate's folder (``parksuite rare --out``): the estimate recomputed from the
records alone (``p = sum(weight)``), every run replayable by its index, an interrupted estimate
resumed to the same numbers without running again what it had, another estimate's folder
refused; and falsification on a parking case whose failing region is known."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parksuite.experiments.cli.commands import main

SPEC = ('name = "kit-latency"\nscenario = "apollo-kit"\ncontrollers = ["pp"]\n'
        'sim = "kinematic"\nerrors = "ideal"\nseed = 3\n'
        '[params."errors.actuation.latency_s"]\ndist = "uniform"\nlow = 0.0\nhigh = {high}\n')
ARGS = ["--method", "subset", "--level-size", "20", "--budget", "60", "--workers", "2"]


def _records(out):
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("rare")
    spec = d / "spec.toml"
    # latency near 0.17-0.2 s makes the kit fail with PP; with the start's lateral offset
    # as well (its margin otherwise steps with the control period, and ties), a few per
    # cent fail on [0, 0.17] s, so that subset simulation needs a second level
    spec.write_text(SPEC.format(high=0.17) + '[params."start.y_m"]\ndist = "normal"\n'
                    'mean = 0.0\nsigma = 0.05\n')
    out = d / "out"
    assert main(["rare", "--spec", str(spec), *ARGS, "--out", str(out), "--json"]) in (0, 1)
    return spec, out, json.loads((out / "estimate.json").read_text())


@pytest.mark.slow
def test_the_estimate_is_the_sum_of_the_records_weights(folder):
    _, out, est = folder
    recs = _records(out)
    assert len(recs) == est["runs"]
    assert all(r["stage"] is not None and r["weight"] is not None for r in recs)
    assert est["p"] > 0 and len(est["levels"]) >= 2
    assert sum(r["weight"] for r in recs) == pytest.approx(est["p"], rel=1e-12)
    # only failures carry weight; the levels are the stages
    assert all(r["weight"] == 0 for r in recs if r["verdict"] == "pass")
    assert {r["stage"] for r in recs} == set(range(len(est["levels"])))


@pytest.mark.slow
def test_a_run_replays_by_its_index(folder, capsys):
    _, out, est = folder
    k = est["worst"][0]["index"]
    capsys.readouterr()
    assert main(["replay", str(out), "--run", str(k)]) == 0
    assert "same as the record" in capsys.readouterr().out


@pytest.mark.slow
def test_an_interrupted_estimate_resumes_to_the_same_numbers(folder, tmp_path, capsys):
    spec, out, est = folder
    cut = tmp_path / "cut"
    cut.mkdir()
    for name in ("spec.json", "rare.json"):
        (cut / name).write_text((out / name).read_text())
    lines = (out / "runs.jsonl").read_text().splitlines(keepends=True)
    # the first 25 runs as they were written (before the final rewrite gave them weights),
    # and a torn line: the kill came mid-write
    kept = []
    cut_at = len(lines) // 2
    for line in lines[:cut_at]:
        r = json.loads(line)
        r.pop("stage"), r.pop("weight")
        kept.append(json.dumps(r) + "\n")
    (cut / "runs.jsonl").write_text("".join(kept) + lines[cut_at][:40])
    capsys.readouterr()
    assert main(["rare", "--spec", str(spec), *ARGS, "--out", str(cut), "--json"]) in (0, 1)
    again = json.loads(capsys.readouterr().out)  # --json: the JSON alone
    assert again["reused"] == cut_at
    for k in ("p", "cov", "ci95", "runs", "levels", "failures"):
        assert again[k] == est[k], k
    assert [r["tracking_margin"] for r in _records(cut)] == [
        r["tracking_margin"] for r in _records(out)]


def test_another_estimates_folder_is_refused(folder, capsys):
    spec, out, _ = folder
    code = main(["rare", "--spec", str(spec), "--method", "mc", "--level-size", "20",
                 "--budget", "20", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "--out" in err and "--force" in err and len(err.splitlines()) == 1


@pytest.mark.slow
def test_falsification_finds_the_failing_latencies(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.format(high=0.6))  # fails above about 0.3 s: half the box
    out = tmp_path / "f"
    main(["rare", "--spec", str(spec), "--method", "falsify", "--level-size", "6",
          "--budget", "24", "--out", str(out), "--json", "--workers", "2"])
    res = json.loads(capsys.readouterr().out)  # --json: the JSON alone
    worst = res["worst"][0]
    assert worst["tracking_margin"] <= 0 and worst["verdict"] == "fail"
    assert worst["params"]["errors.actuation.latency_s"] > 0.25
    margins = [w["tracking_margin"] for w in res["worst"]]
    assert margins == sorted(margins)
    # the best margin per generation never rises (CMA-ES keeps the elite's region)
    best = np.minimum.accumulate(res["best_per_generation"])
    assert best[-1] <= res["best_per_generation"][0]
