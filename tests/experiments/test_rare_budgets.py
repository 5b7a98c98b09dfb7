"""Every rare-event budget is a hard limit (issue 36): no method makes more runs than
``--budget``; a first level or iteration that would overrun is refused up front, a later
one that would is not run, and an option a method ignores is refused for it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parksuite.experiments.cli import main
from parksuite.experiments.rare.cross_entropy import cross_entropy
from parksuite.experiments.rare.estimate import BudgetSpent
from parksuite.experiments.rare.sweep import subset_levels

SPEC = """name = "kit"
scenario = "apollo-kit"
controllers = ["pp"]
sim = "kinematic"
seed = 0
[params."errors.actuation.latency_s"]
dist = "truncnormal"
mean = 0.08
sigma = 0.05
low = 0.0
high = 1.0
"""


@pytest.fixture()
def spec(tmp_path):
    f = tmp_path / "spec.toml"
    f.write_text(SPEC)
    return str(f)


def _rare(capsys, spec, *argv):
    rc = main(["rare", "--spec", spec, "--workers", "1", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_subset_levels_fit_the_budget():
    # the first level costs n, each later one n - n p0 (its seeds are already run)
    assert subset_levels(140, 50) == 2 and subset_levels(139, 50) == 1
    assert subset_levels(50, 50) == 0 and subset_levels(5000, 500) == 10
    for budget in range(100, 3000, 37):
        k = subset_levels(budget, 100)
        assert 100 + k * 90 <= budget < 100 + (k + 1) * 90
    with pytest.raises(ValueError, match="less than one level"):
        subset_levels(49, 50)


@pytest.mark.parametrize(("argv", "needle"), [
    (["--method", "subset", "--level-size", "50", "--budget", "10"],
     "--budget: 10 runs is less than one level (--level-size 50)"),
    (["--method", "ce", "--level-size", "50", "--budget", "10"],
     "--budget: 10 runs is less than one iteration (--level-size 50)"),
    (["--method", "mc", "--budget", "100000000"], "--budget: at most 10,000,000 runs"),
    (["--method", "subset", "--target-cov", "0.3"],
     "--target-cov: only Monte Carlo (--method mc) stops on a CoV; subset would ignore it"),
    (["--method", "ce", "--target-cov", "0.3"], "ce would ignore it"),
])
def test_budgets_and_ignored_options_are_refused_up_front(capsys, spec, tmp_path, argv,
                                                          needle):
    rc, _, err = _rare(capsys, spec, *argv, "--out", str(tmp_path / "o"))
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "o" / "runs.jsonl").exists()


@pytest.mark.slow
def test_subset_simulation_stays_within_its_budget(capsys, spec):
    rc, out, err = _rare(capsys, spec, "--method", "subset", "--level-size", "20",
                         "--budget", "55", "--json")  # one level past the first: 20 + 18
    assert rc == 0, err
    assert json.loads(out)["runs"] <= 55


def test_cross_entropy_stops_at_its_budget_without_an_estimate():
    """A limit state that never fails keeps cross-entropy's quantile from reaching 0: it
    stops before the batch that would pass the budget, having run at most the budget."""
    seen = []

    def never_fails(u):
        seen.append(len(u))
        return np.ones(len(u))

    with pytest.raises(BudgetSpent, match="within 250 runs"):
        cross_entropy(never_fails, 2, 100, 0, budget=250)
    assert sum(seen) <= 250 and seen == [100, 100]


@pytest.mark.slow
def test_cross_entropy_over_its_budget_is_one_line_and_keeps_its_runs(capsys, spec, tmp_path):
    rc, _, err = _rare(capsys, spec, "--method", "ce", "--level-size", "100", "--budget",
                       "150", "--out", str(tmp_path / "ce"))
    assert rc == 2 and err.count("\n") == 1, err
    assert "cross-entropy did not reach the failure domain within 150 runs" in err
    records = (tmp_path / "ce" / "runs.jsonl").read_text().splitlines()
    assert 0 < len(records) <= 150


@pytest.mark.slow
def test_a_rare_resume_reports_each_dropped_line_and_names_the_file(capsys, spec, tmp_path):
    """A bad middle line and a torn last line are each said once, as one plain sentence with
    the file's name; the estimate is the uninterrupted one's (the runs are done again)."""
    out = tmp_path / "r"
    argv = ["--method", "subset", "--level-size", "20", "--budget", "40", "--json",
            "--out", str(out)]
    rc, first, _ = _rare(capsys, spec, *argv)
    assert rc == 0
    runs = out / "runs.jsonl"
    lines = runs.read_text().splitlines(True)
    lines[3] = "garbage\n"
    runs.write_text("".join(lines) + '{"index": 5, "con')
    rc, again, err = _rare(capsys, spec, *argv)
    assert rc == 0, err
    said = [e for e in err.splitlines() if "dropped" in e]
    assert said == [f"parksuite: {runs} line 4: not JSON (Expecting value); dropped, its run "
                    "is done again",
                    f"parksuite: {runs} line {len(lines) + 1}: torn (the write was cut off); "
                    "dropped, its run is done again"]
    assert json.loads(again)["p"] == json.loads(first)["p"]


def test_a_refused_folder_says_how_to_start_it_over_once(capsys, spec, tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "rare.json").write_text("{}")
    (out / "spec.json").write_text("{}")
    rc, _, err = _rare(capsys, spec, "--method", "subset", "--level-size", "20", "--budget",
                       "40", "--out", str(out))
    assert rc == 2 and err.count("\n") == 1, err
    assert "holds an estimate of another campaign spec" in err
    assert err.count("force") == 1 and "give another --out, or --force to start it over" in err
