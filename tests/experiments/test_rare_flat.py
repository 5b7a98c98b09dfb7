"""The rare-event estimators on margins shaped like a parking run's (flat_cases.py: a plateau
where another criterion binds, a ramp of a few centimetres, a jump to a deep failure), with
known p from 1e-3 to 1e-6; and the diagnostics that flag an interval not to be trusted.

Subset simulation, over 200 seeds per case: the 95 % interval holds p in at least 90 % of them
and an estimate is confidently wrong (not flagged, interval missing p) in at most 5 % (measured:
holds 91.5-100 %, confidently wrong 0-1.5 %; before levels were set below ties, it held in none,
with estimates 10^1 to 10^17 too small). Cross-entropy on the flat shapes never returns a
confident wrong number: it spends its budget, or is flagged."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from flat_cases import FLAT, PROBABILITIES, case
from scipy import stats

from parksuite.experiments.rare import diagnostics
from parksuite.experiments.rare.cross_entropy import cross_entropy
from parksuite.experiments.rare.estimate import BudgetSpent, clopper_pearson
from parksuite.experiments.rare.monte_carlo import monte_carlo
from parksuite.experiments.rare.subset import subset_simulation

SEEDS = 200
N = 1000


def _subset(shape: str, p: float, seed: int):
    dim, g = case(shape, p)
    return subset_simulation(g, dim, N, np.random.default_rng(seed), max_levels=19)


@pytest.mark.slow
@pytest.mark.parametrize("shape", [*FLAT, "nearly-flat-2d"])
def test_subset_intervals_hold_or_flag_on_flat_margins(shape):
    for p in PROBABILITIES:
        est = [_subset(shape, p, k) for k in range(SEEDS)]
        held = np.array([e.ci95[0] <= p <= e.ci95[1] for e in est])
        trusted = np.array([e.reliable for e in est])
        wrong = float(np.mean(trusted & ~held))
        assert wrong <= 0.05, (shape, p, wrong)
        if shape != "nearly-flat-2d":  # there, below 1e-4, every estimate is flagged
            assert held.mean() >= 0.90, (shape, p, held.mean())


def test_a_tied_plateau_sets_the_level_below_the_tie():
    """ramp-1d at p = 1e-4: of 1000 first-level runs about 3 lie on the ramp (P = 3.2e-3), the
    rest tie at the plateau: the first level holds just those, with probability k / n, and
    its chains start from them (so the estimate is flagged: few seeds)."""
    e = _subset("ramp-1d", 1e-4, 1)
    d = e.diagnostics.values
    j, tied = d["ties"][0]
    k = d["seeds"][0]
    assert j == 0 and tied > 900 and 1 <= k < 10
    on_ramp = int((e.margins[e.stage == 0] < 0.30).sum())
    assert k == on_ramp
    assert e.levels[0] < 0.30  # below the plateau
    assert not e.reliable and any("distinct runs" in r for r in e.diagnostics.unreliable)
    assert any("tie at the margin's quantile" in n for n in e.diagnostics.notes)


def test_a_plateau_with_nothing_below_stops_with_its_monte_carlo_bound():
    """jump-1d at p = 1e-6: no first-level run fails, all tie: the estimate stops at level 0,
    p = 0 and the bound is Monte Carlo's of 1000 runs, 1 - 0.05^(1/1000) = 2.99e-3."""
    e = _subset("jump-1d", 1e-6, 0)
    assert e.p == 0 and e.runs == N
    assert e.diagnostics.values["stuck_level"] == 0
    assert e.ci95 == (0.0, pytest.approx(1 - 0.05 ** (1 / N)))


def test_the_interval_is_drawn_from_the_fully_correlated_cov():
    """On the smooth linear case (p = 1e-4) the interval's log half-width is 1.96 s with
    s^2 = ln(1 + (sum of the levels' CoVs)^2), wider than the independent CoV's."""
    g = lambda u: 3.719 - u.sum(axis=1) / math.sqrt(2)  # noqa: E731
    e = subset_simulation(g, 2, N, np.random.default_rng(3))
    upper = e.diagnostics.values["cov_levels_correlated"]
    assert upper > e.cov
    s = math.sqrt(math.log(1 + upper**2))
    assert e.ci95[1] / e.p == pytest.approx(math.exp(stats.norm.ppf(0.975) * s), rel=1e-9)
    assert e.reliable


def test_failures_from_few_lineages_are_flagged():
    """other-binds-2d at p = 1e-5: the levels follow the other criterion's slack, and most
    estimates' failures descend from fewer than 5 first-level runs: flagged."""
    flags = [_subset("other-binds-2d", 1e-5, k) for k in range(40)]
    few = [e for e in flags if 0 < e.diagnostics.values["lineages"] < diagnostics.FEW_LINEAGES]
    assert len(few) >= 20
    assert all(not e.reliable and any("descend from" in r for r in e.diagnostics.unreliable)
               for e in few)


def test_subset_rules_at_their_limits():
    ok = diagnostics.subset([0.05, 0.44], [1.0, 2.0], [10, 100], [], None, 0.3, 0.5, 1000, 5)
    assert ok.unreliable == ()
    low = diagnostics.subset([0.049], [1.0], [100], [], None, 0.3, 0.5, 1000, 50)
    assert low.unreliable and "level 1" in low.unreliable[0] and "4.9%" in low.unreliable[0]
    seeds = diagnostics.subset([0.4, 0.4], [1.0, 1.0], [100, 9], [], None, 0.3, 0.5, 1000, 50)
    assert len(seeds.unreliable) == 1 and seeds.unreliable[0].startswith("level 2")
    lin = diagnostics.subset([0.4], [1.0], [100], [], None, 0.3, 0.5, 1000, 4)
    assert len(lin.unreliable) == 1 and "4 of the first level's runs" in lin.unreliable[0]


def test_importance_weights_rules_by_hand():
    """ESS = (sum w)^2 / sum w^2; the largest share = max w / sum w."""
    w = [0.0] * 900 + [1.0] * 99 + [10.0]
    d = diagnostics.importance(w, [0.5, 0.2, -0.1], [1, 1, 1], 100, 1000)
    assert d.values["ess"] == pytest.approx(109**2 / (99 + 100))
    assert d.values["max_weight_share"] == pytest.approx(10 / 109)
    assert d.unreliable == ()
    heavy = diagnostics.importance([1.0] * 80 + [9.0], [-0.1], [1], 100, 1000)  # 10.1 %
    assert any("one run carries" in r for r in heavy.unreliable)
    few = diagnostics.importance([1.0] * 29, [-0.1], [1], 100, 1000)
    assert any("effective sample size is 29.0" in r for r in few.unreliable)


def test_importance_levels_that_tie_or_stall_are_flagged():
    w = [1.0] * 200
    tied = diagnostics.importance(w, [0.3, -0.2], [51, 1], 100, 1000)
    assert any("iteration 0: 51 of 1000 runs tie" in r for r in tied.unreliable)
    assert not diagnostics.importance(w, [0.3, -0.2], [50, 1], 100, 1000).unreliable
    stall = diagnostics.importance(w, [0.3, 0.3, -0.2], [1, 1, 1], 100, 1000)
    assert any("iteration 1: the quantile level did not advance" in r
               for r in stall.unreliable)


@pytest.mark.slow
@pytest.mark.parametrize("shape", FLAT)
def test_cross_entropy_on_flat_margins_spends_or_flags(shape):
    """Its quantile levels sit on the plateau's tie: it never reaches the failure domain
    within 20,000 runs, or what it returns is flagged; never a confident wrong number."""
    for p in (1e-3, 1e-5):
        dim, g = case(shape, p)
        for seed in range(8):
            try:
                e = cross_entropy(g, dim, N, seed, budget=20_000)
            except BudgetSpent:
                continue
            assert not e.reliable or e.ci95[0] <= p <= e.ci95[1], (shape, p, seed)


def test_cross_entropy_reports_its_diagnostics_on_a_smooth_case():
    g = lambda u: 3.719 - u.sum(axis=1) / math.sqrt(2)  # noqa: E731
    e = cross_entropy(g, 2, N, 0)
    d = e.diagnostics.values
    last = e.weight[e.stage == e.stage.max()]
    assert d["ess"] == pytest.approx(last.sum() ** 2 / (last**2).sum())
    assert d["ess"] > diagnostics.LOW_ESS and e.reliable
    assert d["quantiles"][-1] <= 0 < d["quantiles"][0]
    assert list(e.levels) == d["quantiles"]


@pytest.mark.parametrize(("k", "n"), [(1, 1000), (4, 1000), (37, 500), (500, 500)])
def test_monte_carlo_interval_is_clopper_pearson(k, n):
    ref = stats.binomtest(k, n).proportion_ci(0.95, method="exact")
    lo, hi = clopper_pearson(k, n)
    assert (lo, hi) == (pytest.approx(ref.low, rel=1e-9), pytest.approx(ref.high, rel=1e-9))


def test_monte_carlo_estimate_carries_the_exact_interval():
    g = lambda u: np.where(u[:, 0] > 2.0, -1.0, 1.0)  # noqa: E731
    e = monte_carlo(g, 1, 2000, np.random.default_rng(0))
    k = int((e.margins <= 0).sum())
    assert e.ci95 == clopper_pearson(k, 2000) and e.diagnostics.values["failures"] == k


def test_the_command_says_unreliable_beside_the_number(tmp_path, capsys, monkeypatch):
    """``parksuite rare`` prints each reason on its own UNRELIABLE line after the estimate,
    and its JSON carries ``reliable`` and the diagnostics (an estimate of ramp-1d at 1e-4,
    flagged for its few seeds, stands in for a parking run's)."""
    from parksuite.experiments.cli import rare as cli_rare
    from parksuite.experiments.cli.commands import main

    flagged = _subset("ramp-1d", 1e-4, 1)
    assert not flagged.reliable

    class Sweep:
        records: list = []
        reused = 0

    monkeypatch.setattr(cli_rare, "estimate", lambda *a, **k: (flagged, Sweep()))
    monkeypatch.setattr(cli_rare, "summary", lambda est, sweep: {
        "method": est.method, "p": est.p, "cov": est.cov, "ci95": list(est.ci95),
        "reliable": est.reliable, "failures": 1, "diagnostics": est.diagnostics.to_dict()})
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "apollo-kit"\n[params."start.y_m"]\ndist = "normal"\n'
                    'mean = 0.0\nsigma = 0.03\n')
    main(["rare", "--spec", str(spec), "--workers", "1"])
    lines = capsys.readouterr().out.splitlines()
    assert "subset" in lines[0]
    bad = [x for x in lines if x.startswith("UNRELIABLE: ")]
    assert [x.removeprefix("UNRELIABLE: ") for x in bad] == list(
        flagged.diagnostics.unreliable)
    assert lines.index(bad[0]) == 1
    main(["rare", "--spec", str(spec), "--workers", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["reliable"] is False
    assert out["diagnostics"]["unreliable"] == list(flagged.diagnostics.unreliable)


def test_the_report_marks_an_unreliable_estimate_with_its_reasons():
    from parksuite.experiments.report.sections_rare import rare_section

    flagged = _subset("ramp-1d", 1e-4, 1)
    trusted = _subset("ramp-1d", 1e-3, 0)
    assert trusted.reliable and not flagged.reliable

    def entry(e):
        return {"method": "subset", "runs": e.runs, "p": e.p, "cov": e.cov,
                "ci95": list(e.ci95), "failures": 1, "levels": list(e.levels),
                "diagnostics": e.diagnostics.to_dict()}
    r = {"level_size": N, "max_levels": 19,
         "estimates": {"kit/pp": entry(flagged), "paper/mpc": entry(trusted)}}
    rows = [x for x in rare_section(r, {}) if x.startswith("| kit") or x.startswith("| paper")]
    kit, paper = rows
    assert kit.rstrip(" |").endswith("UNRELIABLE: " + "; ".join(flagged.diagnostics.unreliable))
    assert "| reliable" in paper and "UNRELIABLE" not in paper
