"""Subset simulation's parts against values worked by hand: Au and Beck's correlation factor, a
level's threshold where margins tie, a level's chains, and the estimate's bookkeeping (weights,
stages, bound, the CoV from its levels). Monte Carlo, the intervals and the diagnostics' rules:
test_rare_rules.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from parksuite.experiments.rare import subset as subset_module
from parksuite.experiments.rare.estimate import clopper_pearson, zero_bound
from parksuite.experiments.rare.monte_carlo import monte_carlo
from parksuite.experiments.rare.subset import _chains, _gamma, _threshold, subset_simulation

Z = float(stats.norm.ppf(0.975))


# ------------------------------------------------------------------ Au and Beck's gamma
def test_gamma_of_fully_correlated_chains_is_steps_less_one():
    """One chain all in, one all out (p = 1/2): every lag's R_k = R_0, so gamma = 2 sum
    (1 - k/4) = 2 (3/4 + 1/2 + 1/4) = 3 = ns - 1."""
    assert _gamma(np.array([[1, 1, 1, 1], [0, 0, 0, 0]]), 0.5) == pytest.approx(3.0)


def test_gamma_by_hand():
    """Three chains of four, the first in for three steps (p = 1/4, R_0 = 3/16): R_1 = 2/9 -
    1/16, R_2 = 1/6 - 1/16, R_3 = 0 - 1/16, so gamma = 2 (3/4 R_1 + 1/2 R_2 + 1/4 R_3) / R_0
    = 23/18 + 5/9 - 1/6 = 5/3."""
    ind = np.array([[1, 1, 1, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
    assert _gamma(ind, 0.25) == pytest.approx(5 / 3, rel=1e-12)


def test_gamma_is_zero_without_variance_and_never_negative():
    assert _gamma(np.ones((2, 3)), 1.0) == 0.0
    assert _gamma(np.zeros((2, 3)), 0.0) == 0.0
    # anticorrelated steps: the sum is negative (-1 here), the factor is clipped at 0
    assert _gamma(np.array([[1, 0, 1, 0], [0, 1, 0, 1]]), 0.5) == 0.0


# ------------------------------------------------------------------ a level's threshold
def test_threshold_without_ties_is_the_p0_quantile():
    m = np.array([0.5, 0.1, 0.3, 0.2, 0.4])
    b, k, tied = _threshold(m, np.arange(5), np.argsort(m, kind="stable"), 2)
    assert (b, k, tied) == (0.2, 2, 0)


def test_threshold_below_a_tie_across_the_quantile():
    """Margins 0.1, 0.2 then three runs tied at 0.3: the 3rd-smallest (nc = 3) is in the tie,
    which reaches past it; the level is 0.2 with the 2 runs below."""
    m = np.array([0.3, 0.1, 0.3, 0.2, 0.3, 0.9])
    b, k, tied = _threshold(m, np.arange(6), np.argsort(m, kind="stable"), 3)
    assert (b, k, tied) == (0.2, 2, 3)


def test_a_tie_that_ends_at_the_quantile_is_no_tie():
    """0.1 and two at 0.3 with nc = 3: the tie fills the level exactly (3 <= nc)."""
    m = np.array([0.3, 0.1, 0.3, 0.9])
    assert _threshold(m, np.arange(4), np.argsort(m, kind="stable"), 3) == (0.3, 3, 0)


def test_a_chains_repeats_are_one_run_not_a_tie():
    """Three states at 0.3 that are one run repeated (a chain that stayed) are not a tie."""
    m = np.array([0.3, 0.3, 0.3, 0.1])
    idx = np.array([7, 7, 7, 2])
    assert _threshold(m, idx, np.argsort(m, kind="stable"), 2) == (0.3, 2, 0)
    # two distinct runs tied there are
    idx2 = np.array([7, 8, 7, 2])
    assert _threshold(m, idx2, np.argsort(m, kind="stable"), 2) == (0.1, 1, 2)


def test_a_margin_exactly_the_tolerance_below_the_level_is_in_the_tie():
    """b = 2e-12 (the 2nd smallest) and 1e-12 exactly TIE below it: all four tie, none lies
    below, stuck."""
    m = np.array([1e-12, 2e-12, 2e-12, 2e-12])
    assert _threshold(m, np.arange(4), np.argsort(m, kind="stable"), 2) == (2e-12, 0, 4)


def test_nothing_below_the_tie_is_stuck():
    m = np.array([0.3, 0.3, 0.3, 0.5])
    b, k, tied = _threshold(m, np.arange(4), np.argsort(m, kind="stable"), 2)
    assert (k, tied) == (0, 3) and b == 0.3


def test_a_tie_at_or_below_zero_is_the_last_level():
    m = np.array([0.0, 0.0, 0.0, 0.5])
    assert _threshold(m, np.arange(4), np.argsort(m, kind="stable"), 2) == (0.0, 2, 0)


def test_margins_within_the_tolerance_tie():
    """Up to 1e-12 apart tie (the float rounding of runs that went alike), 1e-12 itself
    included (2e-12 - 1e-12 is exactly 1e-12 in binary); 1e-9 apart do not."""
    near = np.array([0.3, 0.3 + 4e-13, 0.3 - 4e-13, 0.1])
    assert _threshold(near, np.arange(4), np.argsort(near, kind="stable"), 2)[1:] == (1, 3)
    edge = np.array([1e-12, 2e-12, 2e-12, 0.5])
    assert _threshold(edge, np.arange(4), np.argsort(edge, kind="stable"), 1) == (1e-12, 0, 3)
    apart = np.array([0.3, 0.3 + 1e-9, 0.3 - 1e-9, 0.1])
    assert _threshold(apart, np.arange(4), np.argsort(apart, kind="stable"), 2)[2] == 0


# ------------------------------------------------------------------ a level's chains
def test_chains_keep_a_state_unless_the_proposal_stays_in_the_level():
    """g = u (1-D): a proposal is kept where it is <= b, equality included; the states are
    step-major, the first step the seeds; rows count on from n_points."""
    rng = np.random.default_rng(3)
    seeds = np.array([[0.0], [-1.0]])
    b = 0.0
    u, m, idx, (props, pms), accepted = _chains(lambda x: x[:, 0], seeds, seeds[:, 0],
                                                np.array([4, 9]), b, 3, 0.8,
                                                np.random.default_rng(3), 10)
    z1 = rng.standard_normal((2, 1))
    p1 = 0.8 * seeds + 0.6 * z1
    assert np.allclose(props[0], p1) and np.allclose(pms[0], p1[:, 0])
    ok1 = p1[:, 0] <= b
    s1 = np.where(ok1[:, None], p1, seeds)
    z2 = rng.standard_normal((2, 1))
    p2 = 0.8 * s1 + 0.6 * z2
    ok2 = p2[:, 0] <= b
    assert accepted == int(ok1.sum() + ok2.sum())
    assert u.shape == (6, 1) and np.allclose(u[:2], seeds) and np.allclose(u[2:4], s1)
    assert list(idx[:2]) == [4, 9]
    assert list(idx[2:4]) == [10 + c if ok1[c] else [4, 9][c] for c in range(2)]
    s2 = np.where(ok2[:, None], p2, s1)
    assert np.allclose(u[4:], s2)
    assert list(idx[4:]) == [12 + c if ok2[c] else idx[2 + c] for c in range(2)]
    assert np.allclose(m, u[:, 0])


def test_a_proposal_exactly_on_the_level_is_accepted():
    g = lambda x: np.zeros(len(x))  # noqa: E731 - every proposal's margin is the level
    _, _, idx, _, accepted = _chains(g, np.zeros((3, 2)), np.zeros(3), np.arange(3), 0.0, 2,
                                     0.8, np.random.default_rng(0), 3)
    assert accepted == 3 and list(idx[3:]) == [3, 4, 5]


# ------------------------------------------------------------------ the estimate's books
def _linear(beta):
    return lambda u: beta - u[:, 0]


def test_subset_bookkeeping_from_its_own_levels():
    """p = 1e-3 in 1-D, 100 runs per level: the estimate's p is the levels' k / n product
    times the last level's failing share; the CoV and the fully correlated CoV come from the
    levels' deltas sqrt((1 - p_j) / (p_j n) (1 + gamma_j)); the weights sum to p and sit on
    failures; each level's proposals are its stage; the acceptance is their share in the
    level below; the interval is lognormal of the correlated CoV."""
    n = 100
    e = subset_simulation(_linear(3.09), 1, n, np.random.default_rng(11))
    d = e.diagnostics.values
    levels = e.levels
    assert levels[-1] == 0.0 and all(a > b for a, b in zip(levels, levels[1:], strict=False))
    stages = int(e.stage.max())
    assert len(levels) == stages + 1 and e.runs == n + stages * (n - 10)
    assert (e.stage == 0).sum() == n and all((e.stage == j).sum() == 90
                                             for j in range(1, stages + 1))
    for j in range(1, stages + 1):
        share = float((e.margins[e.stage == j] <= levels[j - 1]).mean())
        assert d["acceptance"][j - 1] == pytest.approx(share, abs=1e-12)
    last = e.margins[e.stage == stages]
    assert e.p > 0 and e.weight.sum() == pytest.approx(e.p, rel=1e-12)
    assert (e.weight[e.margins > 0] == 0).all() and (e.weight[e.margins <= 0] > 0).all()
    pj = [k / n for k in d["seeds"]]
    fail_share = e.p / math.prod(pj)
    assert 0 < fail_share <= 1 and len(last) == 90
    deltas = [math.sqrt((1 - q) / (q * n) * (1 + gm))
              for q, gm in zip([*pj, fail_share], [0.0, *d["gamma"]], strict=True)]
    assert e.cov == pytest.approx(math.sqrt(sum(x * x for x in deltas)), rel=1e-9)
    assert d["cov_levels_correlated"] == pytest.approx(sum(deltas), rel=1e-9)
    s = math.sqrt(math.log1p(sum(deltas) ** 2))
    assert e.ci95 == (pytest.approx(e.p * math.exp(-Z * s)), pytest.approx(e.p * math.exp(Z * s)))
    assert e.method == "subset" and e.zero_bound == pytest.approx(
        math.prod(pj) * zero_bound(n))
    assert d["cov"] == e.cov


def test_subset_with_no_failure_gives_the_bound_of_its_last_level():
    """A failure far beyond 20 levels of p0 = 0.1 (beta 12): it stops at the default
    max_levels of 20, p = 0, and the bound is 0.1^20 times 1 - 0.05^(1/n)."""
    n = 50
    e = subset_simulation(_linear(12.0), 1, n, np.random.default_rng(0))
    assert e.p == 0 and len(e.levels) == 21 and e.runs == n + 20 * (n - 5)
    assert e.ci95 == (0.0, pytest.approx(0.1**20 * zero_bound(n), rel=1e-9, abs=0))
    assert e.zero_bound == pytest.approx(0.1**20 * zero_bound(n), rel=1e-9, abs=0)


def test_a_first_level_that_fails_enough_is_monte_carlo_with_its_exact_interval():
    e = subset_simulation(_linear(0.5), 1, 100, np.random.default_rng(2))
    k = int((e.margins <= 0).sum())
    assert e.runs == 100 and e.p == k / 100 and e.ci95 == clopper_pearson(k, 100)
    assert e.levels == (0.0,)


def test_a_margin_exactly_zero_is_a_failure():
    g = lambda u: np.where(u[:, 0] > 0, 0.0, 1.0)  # noqa: E731
    e = subset_simulation(g, 1, 10, np.random.default_rng(0))
    k = int((e.margins <= 0).sum())
    assert e.p == k / 10 > 0 and e.ci95 == clopper_pearson(k, 10)


def test_failures_exactly_at_zero_past_the_first_level():
    """max(0, 3.09 - u): every failure's margin is exactly 0 (p = 1e-3, two levels or more):
    they carry the weight and the lineages."""
    g = lambda u: np.maximum(0.0, 3.09 - u[:, 0])  # noqa: E731
    e = subset_simulation(g, 1, 100, np.random.default_rng(1))
    assert len(e.levels) >= 3 and e.p > 0
    assert e.weight.sum() == pytest.approx(e.p, rel=1e-12)
    failing = int((e.weight > 0).sum())
    assert 1 <= e.diagnostics.values["lineages"] <= failing


def test_margins_are_floats_and_stages_integers_whatever_g_returns():
    """A limit state that returns integers (0 fails, 1 passes), stopping at the first level;
    and Monte Carlo's."""
    g = lambda u: [int(x > 0.5) for x in u[:, 0]]  # noqa: E731
    e = subset_simulation(g, 1, 10, np.random.default_rng(0))
    assert e.margins.dtype == np.float64 and e.stage.dtype.kind == "i"
    mc = monte_carlo(g, 1, 10, np.random.default_rng(0))
    assert mc.margins.dtype == np.float64


def test_gamma_is_given_each_levels_own_indicators(monkeypatch):
    """Each call's indicators average to the probability it is given: an intermediate level's
    k / n (its threshold state included: m <= b), the last level's failing share (m <= 0)."""
    calls = []

    def spy(ind, p):
        calls.append((ind.copy(), p))
        return _gamma(ind, p)
    monkeypatch.setattr(subset_module, "_gamma", spy)
    e = subset_simulation(_linear(3.09), 1, 100, np.random.default_rng(2))
    assert len(calls) == len(e.levels) - 1 >= 2
    for ind, p in calls:
        assert ind.mean() == pytest.approx(p, abs=1e-12)
    assert calls[-1][1] == pytest.approx(e.p / math.prod(k / 100 for k in
                                                         e.diagnostics.values["seeds"]))


def test_p0_outside_its_range_is_refused():
    for p0 in (0.0, 0.6, 1.0):
        with pytest.raises(ValueError, match=r"^p0: the levels' conditional probability must be "
                           r"in \(0, 0.5\]"):
            subset_simulation(_linear(3.0), 1, 10, np.random.default_rng(0), p0=p0)
    e = subset_simulation(_linear(2.0), 1, 10, np.random.default_rng(0), p0=0.5)
    assert all(0 <= a <= 1 for a in e.diagnostics.values["acceptance"])  # ns = 2: one move


def test_a_level_size_that_p0_does_not_divide_is_refused():
    with pytest.raises(ValueError, match=r"^n: 25 runs per level must be a multiple of 1 / p0 "
                       r"= 10$"):
        subset_simulation(_linear(3.0), 1, 25, np.random.default_rng(0))
    with pytest.raises(ValueError, match="multiple of 1 / p0 = 10"):
        subset_simulation(_linear(3.0), 1, 4, np.random.default_rng(0))


def test_diagnostics_of_a_run_stuck_past_the_first_level():
    """A ramp to a plateau past the first level: the chains' states all tie there."""
    def g(u):  # falls to a plateau of 0.3 from u = 1.6 on (P = 0.055: inside the 1st level)
        return np.maximum(0.3, 1.9 - u[:, 0])
    e = subset_simulation(g, 1, 100, np.random.default_rng(4))
    d = e.diagnostics
    assert d.values["stuck_level"] == 1 and e.p == 0
    assert any(" of 100 runs tie at the margin's quantile" in n for n in d.notes)
    assert any(r.startswith("level 1: every state of its chains ties on a plateau")
               for r in d.unreliable)
    assert any(n.startswith("level 1: no run lies below the tie") for n in d.notes)
