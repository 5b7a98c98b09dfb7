"""Plain Monte Carlo's numbers, the intervals, and the diagnostics' rules at their limits with
weights of a rare event's size, against values worked by hand (subset simulation's parts:
test_rare_units.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from parksuite.experiments.rare import diagnostics
from parksuite.experiments.rare.estimate import clopper_pearson, lognormal_interval, zero_bound
from parksuite.experiments.rare.monte_carlo import FEW_FAILURES, monte_carlo

Z = float(stats.norm.ppf(0.975))


# ------------------------------------------------------------------ plain Monte Carlo
def test_monte_carlo_by_hand():
    """The same stream drawn here: k failures (a margin of exactly 0 is one), p = k / n, CoV
    sqrt((1 - p) / (n p)), weight 1 / n on each failure, the exact interval, one stage."""
    n = 400
    u = np.random.default_rng(5).standard_normal((n, 1))
    g = lambda x: np.where(x[:, 0] > 1.5, -1.0, np.where(x[:, 0] < -2.5, 0.0, 1.0))  # noqa
    k = int(((u[:, 0] > 1.5) | (u[:, 0] < -2.5)).sum())
    e = monte_carlo(g, 1, n, np.random.default_rng(5))
    assert e.method == "mc" and e.runs == n and np.array_equal(e.points, u)
    assert e.p == k / n and e.cov == pytest.approx(math.sqrt((1 - k / n) / k))
    assert e.weight.sum() == pytest.approx(k / n) and set(e.weight) == {0.0, 1.0 / n}
    assert (e.stage == 0).all() and e.zero_bound == zero_bound(n)
    assert e.ci95 == clopper_pearson(k, n) and e.diagnostics.values["failures"] == k
    assert e.levels == () and e.diagnostics.unreliable == ()


def test_monte_carlo_in_chunks_is_one_stream_and_the_budget_binds():
    g = lambda x: 1.0 - x[:, 0]  # noqa: E731
    whole = monte_carlo(g, 2, 25, np.random.default_rng(1))
    parts = monte_carlo(g, 2, 25, np.random.default_rng(1), chunk=10)
    assert parts.runs == 25 and np.array_equal(parts.points, whole.points)
    assert list(np.bincount(parts.stage)) == [10, 10, 5] and parts.p == whole.p


def test_monte_carlo_counts_a_zero_margin_as_a_failure_when_it_stops():
    """Chunks of ten: 2 zero margins (failures) then 5; the passes' margins are 0.5. CoV after
    the first chunk sqrt(0.8 / 2) = 0.63, after the second sqrt(0.65 / 7) = 0.30: a target of
    0.5 stops at 20 runs."""
    class Chunks:
        calls = 0

        def __call__(self, u):
            fails = (2, 5)[min(self.calls, 1)] if self.calls < 2 else 0
            self.calls += 1
            return np.array([0.0] * fails + [0.5] * (len(u) - fails))
    e = monte_carlo(Chunks(), 1, 1000, np.random.default_rng(0), chunk=10, target_cov=0.5)
    assert e.runs == 20 and e.p == 7 / 20


def test_monte_carlo_stops_at_a_cov_equal_to_its_target():
    """Five of the first ten fail: CoV sqrt((1 - 1/2) / 5) = sqrt(0.1); a target of exactly
    that stops after ten."""
    class Half:
        def __call__(self, u):
            return np.array([-1.0] * 5 + [1.0] * 5)[: len(u)] if len(u) == 10 else \
                np.ones(len(u))
    e = monte_carlo(Half(), 1, 1000, np.random.default_rng(0), chunk=10,
                    target_cov=math.sqrt((1 - 5 / 10) / 5))
    assert e is not None and e.runs == 10 and e.p == 0.5


@pytest.mark.parametrize(("k", "noted"), [(0, False), (1, True), (FEW_FAILURES - 1, True),
                                          (FEW_FAILURES, False)])
def test_monte_carlo_notes_few_failures(k, noted):
    g = lambda x: np.where(np.arange(len(x)) < k, -1.0, 1.0)  # noqa: E731
    e = monte_carlo(g, 1, 100, np.random.default_rng(0))
    assert e.diagnostics.values["failures"] == k
    assert bool(e.diagnostics.notes) is noted
    if noted:
        assert e.diagnostics.notes[0].startswith(f"{k} failures: the CoV is itself estimated")
    assert e.diagnostics.unreliable == () and e.reliable
    if k == 0:
        assert e.cov == math.inf and e.ci95 == (0.0, zero_bound(100))


# ------------------------------------------------------------------ the intervals
def test_lognormal_interval_by_hand():
    p, cov = 1e-4, 0.5
    s = math.sqrt(math.log(1 + 0.25))
    assert lognormal_interval(p, cov) == (pytest.approx(p * math.exp(-Z * s)),
                                          pytest.approx(p * math.exp(Z * s)))
    assert lognormal_interval(1e-4, math.inf) == (0.0, 1e-4)
    assert lognormal_interval(0.0, 0.3) == (0.0, 0.0)
    assert lognormal_interval(0.5, math.inf) == (0.0, 0.5)


def test_zero_bound_and_clopper_pearson_at_zero():
    assert zero_bound(100) == pytest.approx(1 - 0.05 ** 0.01)
    assert clopper_pearson(0, 100) == (0.0, zero_bound(100))
    assert clopper_pearson(100, 100)[1] == 1.0


# ------------------------------------------------------------------ the diagnostics' rules
RARE = 2.0**-20  # a rare event's weight (a power of two: the sums below are exact)


def test_importance_rules_at_their_limits_with_rare_weights():
    ess_30 = [RARE] * 30  # 30 equal weights: ESS exactly 30, not below it
    d = diagnostics.importance(ess_30, [0.2, -0.1], [1, 1], 100, 1000)
    assert d.values["ess"] == pytest.approx(30.0) and d.unreliable == ()
    assert d.values["max_weight_share"] == pytest.approx(1 / 30)
    low = diagnostics.importance([RARE] * 29, [-0.1], [1], 100, 1000)
    assert len(low.unreliable) == 1 and "effective sample size is 29.0" in low.unreliable[0]
    ten = diagnostics.importance([RARE] * 9 + [RARE * 1.0], [-0.1], [1], 100, 1000)
    assert ten.values["max_weight_share"] == pytest.approx(0.1)
    assert not any("carries" in r for r in ten.unreliable)  # 10 % exactly: not over
    heavy = diagnostics.importance([RARE] * 40 + [RARE * 5], [-0.1], [1], 100, 1000)
    assert any(r == "one run carries 11% of p (above 10%)" for r in heavy.unreliable)


def test_importance_with_no_failure_flags_nothing_of_the_weights():
    d = diagnostics.importance([0.0] * 50, [0.3, 0.2], [1, 1], 100, 1000)
    assert d.values["ess"] == 0.0 and math.isnan(d.values["max_weight_share"])
    assert d.unreliable == ()


def test_importance_ties_and_stalls_at_their_limits():
    w = [RARE] * 100
    at_zero = diagnostics.importance(w, [0.0], [100], 100, 1000)  # the failure level ties
    assert at_zero.unreliable == ()
    stall = diagnostics.importance(w, [0.4, 0.3, 0.3, -0.2], [1] * 4, 100, 1000)
    assert stall.unreliable == ("iteration 2: the quantile level did not advance (0.3 to 0.3)",)
    back = diagnostics.importance(w, [0.4, 0.5, -0.2], [1] * 3, 100, 1000)
    assert back.unreliable == ("iteration 1: the quantile level did not advance (0.4 to 0.5)",)
    zero_then = diagnostics.importance(w, [0.0, 0.0], [1, 1], 100, 1000)
    assert zero_then.unreliable == ()
    assert d_note(stall).startswith("cross-entropy's interval holds only where the margin")


def d_note(d: diagnostics.Diagnostics) -> str:
    assert len(d.notes) == 1
    return d.notes[0]


def test_subset_rules_with_no_failure_and_the_dict():
    none = diagnostics.subset([0.4], [1.0], [100], [], None, 0.3, 0.5, 1000, 0)
    assert none.unreliable == () and none.notes == ()
    stuck0 = diagnostics.subset([], [], [], [(0, 900)], 0, math.inf, math.inf, 1000, 0)
    assert stuck0.unreliable == ()
    assert stuck0.notes == ("level 0: 900 of 1000 runs tie at the margin's quantile (a flat "
                            "margin); the level was set below the tie",
                            "level 0: no run lies below the tie, so the estimate stops there "
                            "with that level's Monte Carlo answer")
    out = diagnostics.subset([0.049], [1.0], [100], [], None, 0.3, 0.5, 1000, 50).to_dict()
    assert out["reliable"] is False and len(out["unreliable"]) == 1
    assert out["acceptance"] == [0.049] and out["lineages"] == 50
    assert diagnostics.Diagnostics().to_dict() == {"reliable": True, "unreliable": [],
                                                   "notes": []}
