"""The rare-event estimators against limit states whose answer is known (standard normal space,
2 dimensions): linear with beta = 3.719 (p = 1e-4) and 4.265 (p = 1e-5), and a series system
of two linear modes. Over 100 repetitions each: the mean estimate within 10 % of p, the reported
CoV within 30 % of the spread of the estimates, and the 95 % interval covering p."""

from __future__ import annotations

import math

import numpy as np
import openturns as ot
import pytest
from scipy import stats

from parksuite.experiments.rare.cross_entropy import cross_entropy
from parksuite.experiments.rare.monte_carlo import monte_carlo
from parksuite.experiments.rare.subset import subset_simulation

REPS = 100
SUBSET_REPS = 400  # subset simulation is cheap on these: the coverage to +-1.5 %
N = 1000  # runs per level or iteration


def linear(beta: float):
    return lambda u: beta - u.sum(axis=1) / math.sqrt(u.shape[1])


def series(beta: float):
    return lambda u: np.minimum(beta - u[:, 0], beta - u[:, 1])


CASES = {  # name: (limit state, exact p)
    "linear p=1e-4": (linear(3.719), float(stats.norm.sf(3.719))),
    "linear p=1e-5": (linear(4.265), float(stats.norm.sf(4.265))),
    "series of two": (series(3.5), float(1 - (1 - stats.norm.sf(3.5)) ** 2)),
}


def _check(estimates, p: float, coverage: float) -> None:
    est = np.array([e.p for e in estimates])
    cov = np.array([e.cov for e in estimates])
    spread = est.std(ddof=1) / est.mean()
    covered = np.mean([e.ci95[0] <= p <= e.ci95[1] for e in estimates])
    assert abs(est.mean() / p - 1) <= 0.10, est.mean() / p
    assert abs(cov.mean() - spread) <= 0.30 * spread, (cov.mean(), spread)
    assert covered >= coverage, covered


@pytest.mark.parametrize("case", CASES)
def test_subset_simulation(case):
    """Over 400 repetitions (0.6 s each case): coverage 0.900, 0.910 and 0.918, the reported
    CoV 0.84-0.88 of the spread. The margin over 90 % is thin: Au and Beck's CoV leaves out the
    correlation between levels, so the intervals run a little narrow."""
    g, p = CASES[case]
    _check([subset_simulation(g, 2, N, np.random.default_rng(k)) for k in range(SUBSET_REPS)],
           p, coverage=0.90)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_cross_entropy(case):
    g, p = CASES[case]
    _check([cross_entropy(g, 2, N, k) for k in range(REPS)], p, coverage=0.90)


def test_subset_agrees_with_openturns():
    """The same estimator as OpenTURNS' SubsetSampling (its mean over 100 repetitions within
    10 % of ours), on the linear case at p = 1e-4."""
    g, p = CASES["linear p=1e-4"]
    ours = np.mean([subset_simulation(g, 2, N, np.random.default_rng(k)).p
                    for k in range(REPS)])
    theirs = []
    for k in range(REPS):
        ot.RandomGenerator.SetSeed(k)
        f = ot.SymbolicFunction(["u1", "u2"], ["3.719 - (u1 + u2) / sqrt(2)"])
        event = ot.ThresholdEvent(ot.CompositeRandomVector(f, ot.RandomVector(ot.Normal(2))),
                                  ot.LessOrEqual(), 0.0)
        algo = ot.SubsetSampling(event)
        algo.setMaximumOuterSampling(N)
        algo.setConditionalProbability(0.1)
        algo.run()
        theirs.append(algo.getResult().getProbabilityEstimate())
    assert ours == pytest.approx(np.mean(theirs), rel=0.10)
    assert ours == pytest.approx(p, rel=0.10)


def test_far_fewer_runs_than_monte_carlo_and_the_design_point():
    """At p = 1e-4 plain Monte Carlo needs 1 / (p CoV^2) = 111,111 runs for a CoV of 0.3; the
    subset simulation reaches it with the runs it used scaled by (its CoV / 0.3)^2. Its most
    probable failure point lies near the design point beta (1, 1) / sqrt 2."""
    g, p = CASES["linear p=1e-4"]
    e = subset_simulation(g, 2, N, np.random.default_rng(0))
    runs_for_03 = e.runs * (e.cov / 0.3) ** 2
    assert 1.0 / (p * 0.3**2) / runs_for_03 >= 15.0
    mpp = e.most_probable_failure
    assert np.linalg.norm(mpp) == pytest.approx(3.719, abs=0.25)
    assert abs(mpp[0] - mpp[1]) < 0.5


def test_monte_carlo_on_a_common_event():
    g = linear(float(stats.norm.isf(0.02)))
    e = monte_carlo(g, 2, 20000, np.random.default_rng(1))
    assert e.p == pytest.approx(0.02, rel=0.1)
    assert e.ci95[0] <= 0.02 <= e.ci95[1]
    assert e.weight.sum() == pytest.approx(e.p)


def test_estimates_are_deterministic_per_seed():
    g, _ = CASES["series of two"]
    a = subset_simulation(g, 2, N, np.random.default_rng(5))
    b = subset_simulation(g, 2, N, np.random.default_rng(5))
    assert (a.p, a.cov, a.runs) == (b.p, b.cov, b.runs)
    c, d = cross_entropy(g, 2, N, 5), cross_entropy(g, 2, N, 5)
    assert (c.p, c.cov, c.runs) == (d.p, d.cov, d.runs)
