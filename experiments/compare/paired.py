"""Paired statistics for two versions run on the same inputs: did the new one get worse?

Two campaigns of one spec meet the same cars, errors and starts run by run (each run's inputs
come from the root seed and its index), so each run is a pair: (base passed, new passed). The
runs where both agree say nothing about a difference; the discordant ones do.

- :func:`mcnemar`: McNemar's exact test on the discordant runs: of b + c runs that changed,
  ``c`` went from pass to fail; under "no difference" c ~ Binomial(b + c, 1/2). The one-sided p
  is P(C >= c), the chance of at least this many regressions if nothing changed.
- :func:`paired_difference`: the difference of the pass rates (new - base) = (b - c) / n with
  Newcombe's score interval for paired proportions (his method 10: Wilson intervals of each
  rate, combined with the pairs' phi correlation; Statistics in Medicine 17, 1998).
- :func:`median_shift`: the paired shift of a margin (new - base per run): its median, a
  percentile bootstrap interval (seeded, so the same inputs give the same interval), and the
  Wilcoxon signed-rank p of "no shift" (scipy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parksuite.experiments.campaign.intervals import wilson
from parksuite.models.deferred import Deferred

stats = Deferred("scipy.stats")  # 0.5 s at every command's start otherwise

BOOTSTRAP = 2000  # resamples of the median shift
SEED = 0x5EED  # the bootstrap's seed


@dataclass(frozen=True)
class Paired:
    """Pass/fail of n runs in both versions: ``both`` passed, ``fixed`` (fail -> pass, b),
    ``broke`` (pass -> fail, c), ``neither`` passed."""

    both: int
    fixed: int
    broke: int
    neither: int

    @property
    def n(self) -> int:
        return self.both + self.fixed + self.broke + self.neither

    @property
    def base_passed(self) -> int:
        return self.both + self.broke

    @property
    def new_passed(self) -> int:
        return self.both + self.fixed


def mcnemar(fixed: int, broke: int) -> tuple[float, float]:
    """(one-sided p that the new version is not worse, two-sided p) of McNemar's exact test
    with ``fixed`` fail -> pass and ``broke`` pass -> fail runs."""
    m = fixed + broke
    if m == 0:
        return 1.0, 1.0
    one = float(stats.binom.sf(broke - 1, m, 0.5))  # P(C >= broke)
    two = min(1.0, 2.0 * float(stats.binom.cdf(min(fixed, broke), m, 0.5)))
    return one, two


def paired_difference(p: Paired, confidence: float = 0.95) -> tuple[float, tuple[float, float]]:
    """new - base pass rate and Newcombe's interval (method 10) at ``confidence``."""
    n = p.n
    if n == 0:
        return 0.0, (-1.0, 1.0)
    a, b, c, d = p.both, p.fixed, p.broke, p.neither
    p1, p2 = (a + c) / n, (a + b) / n  # base, new
    l1, u1 = wilson(a + c, n, confidence)
    l2, u2 = wilson(a + b, n, confidence)
    diff = p2 - p1
    # phi, the correlation of the two outcomes over the pairs (0 where a margin is empty)
    den = (a + b) * (c + d) * (a + c) * (b + d)
    phi = (a * d - b * c) / math.sqrt(den) if den > 0 else 0.0
    dl = math.sqrt(max((p2 - l2) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1) ** 2, 0.0))
    du = math.sqrt(max((u2 - p2) ** 2 - 2 * phi * (u2 - p2) * (p1 - l1) + (p1 - l1) ** 2, 0.0))
    return diff, (max(-1.0, diff - dl), min(1.0, diff + du))


@dataclass(frozen=True)
class Shift:
    """The paired shift of a margin, new - base: median and bootstrap interval, and the
    Wilcoxon p of no shift (1 where every pair is equal)."""

    median: float
    ci95: tuple[float, float]
    wilcoxon_p: float
    n: int


def median_shift(base: np.ndarray, new: np.ndarray) -> Shift:
    """The shift of ``new`` against ``base`` (equal-length arrays of the same runs)."""
    d = np.asarray(new, dtype=float) - np.asarray(base, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return Shift(math.nan, (math.nan, math.nan), 1.0, 0)
    rng = np.random.default_rng(SEED)
    boots = np.median(d[rng.integers(0, d.size, (BOOTSTRAP, d.size))], axis=1)
    lo, hi = np.percentile(boots, [2.5, 97.5])
    p = 1.0 if not np.any(d != 0) else float(stats.wilcoxon(d).pvalue)
    return Shift(float(np.median(d)), (float(lo), float(hi)), p, int(d.size))
