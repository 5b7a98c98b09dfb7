"""A campaign spec's failure probability through the campaign executors: the parameters'
distributions mapped from standard normal space, the graded margin as the limit state, the
same numbers on one worker or two, and the command's report."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.cli.commands import main
from parksuite.experiments.executors import LocalExecutor
from parksuite.experiments.rare.monte_carlo import monte_carlo
from parksuite.experiments.rare.sweep import RareSweep, estimate, summary

SPEC = {"name": "kit-offset", "scenario": "apollo-kit", "controllers": ["pp"],
        "sim": "kinematic", "errors": "ideal", "seed": 3,
        "params": {"start.y_m": {"dist": "normal", "mean": 0.0, "sigma": 0.03},
                   "errors.actuation.latency_s": {"dist": "truncnormal", "mean": 0.05,
                                                  "sigma": 0.05, "low": 0.0, "high": 1.0}}}


def test_points_map_through_each_distribution():
    with LocalExecutor(1) as ex:
        sweep = RareSweep(spec_from_dict(SPEC), "pp", ex)
        z = np.array([1.0, 0.0])
        v = sweep.values(z)
    assert v["start.y_m"] == pytest.approx(0.03)  # mean + 1 sigma
    # the truncated normal's median: its CDF at the value is one half
    t = stats.truncnorm((0.0 - 0.05) / 0.05, (1.0 - 0.05) / 0.05, loc=0.05, scale=0.05)
    assert t.cdf(v["errors.actuation.latency_s"]) == pytest.approx(0.5, abs=1e-9)


def test_a_lognormal_maps_through_its_median_and_log_sigma():
    spec = spec_from_dict({**SPEC, "params": {"errors.actuation.latency_s": {
        "dist": "lognormal", "median": 0.05, "log_sigma": 0.3}}})
    with LocalExecutor(1) as ex:
        sweep = RareSweep(spec, "pp", ex)
        # ln(value) = ln(0.05) + 0.3 z: z = 0 is the median, z = +-1 a factor e^0.3 either way
        assert sweep.values(np.array([0.0]))["errors.actuation.latency_s"] == \
            pytest.approx(0.05)
        assert sweep.values(np.array([1.0]))["errors.actuation.latency_s"] == \
            pytest.approx(0.05 * np.exp(0.3))
        assert sweep.values(np.array([-2.0]))["errors.actuation.latency_s"] == \
            pytest.approx(0.05 * np.exp(-0.6))


@pytest.mark.parametrize("table, field", [
    ({"dist": "lognormal", "median": 0.0, "log_sigma": 0.3}, "median"),
    ({"dist": "lognormal", "median": 0.05, "log_sigma": -0.1}, "log_sigma"),
])
def test_a_bad_lognormal_names_its_field(table, field):
    from parksuite.experiments.campaign.spec import SpecError
    with pytest.raises(SpecError) as err:
        spec_from_dict({**SPEC, "params": {"errors.actuation.latency_s": table}})
    assert field in str(err.value)


@pytest.mark.slow
@pytest.mark.subprocess
def test_the_estimate_is_the_same_on_one_worker_or_two():
    spec = spec_from_dict(SPEC)
    with LocalExecutor(1) as one:
        a, sa = estimate(spec, "pp", one, method="subset", level_size=50, budget=100)
    with LocalExecutor(2) as two:
        b, sb = estimate(spec, "pp", two, method="subset", level_size=50, budget=100)
    assert (a.p, a.cov, a.runs) == (b.p, b.cov, b.runs)
    assert [r["tracking_margin"] for r in sa.records] == [r["tracking_margin"]
                                                          for r in sb.records]
    s = summary(a, sa)
    assert s["runs"] == len(sa.records) and s["failures"] == sum(
        r["verdict"] != "pass" for r in sa.records)
    # the margin is graded: failures' margins spread, not one value
    margins = {round(r["tracking_margin"], 6) for r in sa.records}
    assert len(margins) > 10


@pytest.mark.slow
def test_the_command_reports_the_estimate(tmp_path, capsys):
    f = tmp_path / "spec.toml"
    f.write_text('name = "kit-offset"\nscenario = "apollo-kit"\ncontrollers = ["pp"]\n'
                 'sim = "kinematic"\nerrors = "ideal"\nseed = 3\n'
                 '[params."start.y_m"]\ndist = "normal"\nmean = 0.0\nsigma = 0.03\n')
    rc = main(["rare", "--spec", str(f), "--method", "mc", "--budget", "30", "--json",
               "--workers", "1"])
    out = json.loads(capsys.readouterr().out)
    assert rc in (0, 1)
    assert {"p", "cov", "ci95", "runs", "failures", "worst"} <= set(out)
    assert out["runs"] == 30


def test_bad_arguments_are_one_line(tmp_path, capsys):
    assert main(["rare", "--spec", str(tmp_path / "none.toml")]) == 2
    assert "--spec" in capsys.readouterr().err


def test_monte_carlo_stops_at_its_target_cov():
    """A limit state failing one point in five: CoV sqrt(0.8 / k) reaches 0.25 at k = 13
    failures, about 65 runs; in chunks of 10 it stops at the first chunk past that."""
    class Fake:
        dim = 1

        def __call__(self, u):
            return np.where(u[:, 0] > stats.norm.isf(0.2), -1.0, 1.0)
    rng = np.random.default_rng(0)
    est = monte_carlo(Fake(), 1, 10_000, rng, chunk=10, target_cov=0.25)
    k = int((est.margins <= 0).sum())
    assert np.sqrt((1 - k / est.runs) / k) <= 0.25
    assert est.runs <= 200 and est.runs % 10 == 0
    full = monte_carlo(Fake(), 1, est.runs, np.random.default_rng(0), chunk=10)
    assert (full.p, full.runs) == (est.p, est.runs)  # one stream: stopping changes nothing


def test_an_unknown_controller_is_bad_input(tmp_path, capsys):
    f = tmp_path / "spec.toml"
    f.write_text('scenario = "apollo-kit"\n[params."start.y_m"]\ndist = "normal"\n'
                 'mean = 0.0\nsigma = 0.03\n')
    assert main(["rare", "--spec", str(f), "--controller", "nope"]) == 2
    err = capsys.readouterr().err
    assert "--controller" in err and "Traceback" not in err and len(err.splitlines()) == 1
