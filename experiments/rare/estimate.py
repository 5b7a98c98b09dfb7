"""A failure probability's estimate, as every estimator of this package returns it.

A limit state is a batch function ``g(U) -> G``: ``U`` an (n, d) array of standard normal
points, ``G`` their n margins; failure is ``G <= 0``. Each call is one batch (a level's or an
iteration's runs), so a caller can spread it over the campaign executors.

Each estimate carries its CoV and a 95 % interval: plain Monte Carlo's exact binomial one
(Clopper-Pearson), otherwise p exp(+-1.96 s), s^2 = ln(1 + CoV^2) (the lognormal interval: a
probability's estimate is skewed and positive; subset simulation's from its CoV were its levels
fully correlated, Au and Beck's upper bound, so that it does not run narrow), the runs used, every
evaluated point with its level (or iteration) and weight, the most probable failure point (the
failing point of highest standard normal density: smallest norm), and its
:class:`~parksuite.experiments.rare.diagnostics.Diagnostics`: whether its own runs say the
interval can be trusted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from parksuite.experiments.rare.diagnostics import Diagnostics
from parksuite.models.deferred import Deferred

stats = Deferred("scipy.stats")  # 0.5 s at every command's start otherwise

LimitState = Callable[[np.ndarray], np.ndarray]
Z95 = 1.959963984540054  # the normal 97.5 % quantile


@dataclass(frozen=True)
class Estimate:
    """A failure probability estimate."""

    method: str
    p: float
    cov: float
    runs: int
    levels: tuple[float, ...] = ()  # subset thresholds, or CE's quantile per iteration
    points: np.ndarray | None = None  # every evaluated point, (runs, d)
    margins: np.ndarray | None = None  # their margins, (runs,)
    stage: np.ndarray | None = None  # each point's level (subset) or iteration (CE)
    # each point's weight in the estimate, p = sum(weight): Monte Carlo 1 / n per failure;
    # subset simulation p0^(levels - 1) / n per failing state of the last level (a point
    # that a chain stayed at counts once per stay); cross-entropy phi(u) / q(u) / n per
    # failure of the last iteration, q its Gaussian importance density
    weight: np.ndarray | None = None
    # where no run failed: the one-sided 95 % upper bound, 1 - 0.05^(1/n) of the last stage's
    # n runs (Clopper-Pearson at zero), times the levels' product for subset simulation
    zero_bound: float | None = None
    diagnostics: Diagnostics = Diagnostics()
    # the estimator's own 95 % interval, where it is not the lognormal one of ``cov``: plain
    # Monte Carlo's exact (Clopper-Pearson); subset simulation's from the CoV of fully
    # correlated levels
    interval: tuple[float, float] | None = None

    @property
    def reliable(self) -> bool:
        """Whether the diagnostics found nothing that makes the interval untrustworthy."""
        return not self.diagnostics.unreliable

    @property
    def ci95(self) -> tuple[float, float]:
        """The 95 % interval: the estimator's own where it gives one (``interval``), else
        lognormal from the CoV; with no failure, zero to the upper bound."""
        if self.interval is not None:
            return self.interval
        if self.p == 0 and self.zero_bound is not None:
            return (0.0, self.zero_bound)
        return lognormal_interval(self.p, self.cov)

    @property
    def most_probable_failure(self) -> np.ndarray | None:
        """The failing point of highest standard normal density (smallest norm)."""
        if self.points is None or self.margins is None:
            return None
        fail = self.margins <= 0
        if not fail.any():
            return None
        pts = self.points[fail]
        return pts[np.argmin(np.einsum("ij,ij->i", pts, pts))]


def lognormal_interval(p: float, cov: float) -> tuple[float, float]:
    """The 95 % interval p exp(+-1.96 s), s^2 = ln(1 + CoV^2); (0, p) without a finite CoV."""
    if not (p > 0 and math.isfinite(cov)):
        return (0.0, p if p > 0 else 0.0)
    s = math.sqrt(math.log1p(cov**2))
    return (p * math.exp(-Z95 * s), p * math.exp(Z95 * s))


def clopper_pearson(k: int, n: int) -> tuple[float, float]:
    """The exact two-sided 95 % interval of a probability from ``k`` failures in ``n`` runs;
    with none, the one-sided bound (:func:`zero_bound`)."""
    if k == 0:
        return (0.0, zero_bound(n))
    lo = float(stats.beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(0.975, k + 1, n - k))
    return (lo, hi)


def zero_bound(n: int) -> float:
    """The one-sided 95 % upper bound of a probability from ``n`` runs with no failure."""
    return 1.0 - 0.05 ** (1.0 / n)


class BudgetSpent(RuntimeError):
    """An estimator's next batch would take it past its budget of runs; it stopped there,
    without an estimate (the runs it made are kept)."""
