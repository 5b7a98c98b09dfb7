"""Confidence intervals for success rates, and the paired comparison of two controllers.

- :func:`wilson`: the Wilson score interval of a binomial proportion (Wilson 1927), the default:
  good coverage at small n and near 0 or 1, never outside [0, 1].
- :func:`clopper_pearson`: the exact interval (Clopper and Pearson 1934), from the beta
  quantiles; conservative. With zero failures in n runs its lower end for the success rate is
  ``(alpha / 2) ** (1 / n)``, so the failure rate is below ``1 - (alpha / 2) ** (1 / n)``.
- :func:`paired_difference`: two controllers run on the same sampled parameters: the difference
  of their success rates from the discordant pairs, with the Agresti-Min interval (the Wald
  interval for paired proportions after adding 1/2 to each of the four cells, Agresti and Min
  2005: it keeps its coverage with few or no discordant pairs, where the plain Wald interval
  collapses to a point) and McNemar's exact test (a binomial test on the discordant pairs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parksuite.models.deferred import Deferred

stats = Deferred("scipy.stats")  # 0.5 s at every command's start otherwise



def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of the proportion ``k / n``."""
    if n <= 0:
        return (0.0, 1.0)
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of the proportion ``k / n``."""
    if n <= 0:
        return (0.0, 1.0)
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return (lo, hi)


def failure_upper_bound(n: int, confidence: float = 0.95) -> float:
    """With zero failures in ``n`` runs: the exact upper confidence bound on the failure rate
    (the two-sided interval's end, as :func:`clopper_pearson`)."""
    return 1.0 - ((1.0 - confidence) / 2) ** (1.0 / n) if n > 0 else 1.0


@dataclass(frozen=True)
class PairedDifference:
    """A minus B on paired runs. ``only_a``: runs A passed and B failed; ``only_b`` the other
    way; the rest agree."""

    pairs: int
    both_pass: int
    only_a: int
    only_b: int
    both_fail: int
    difference: float  # success rate of A minus that of B
    ci95: tuple[float, float]
    mcnemar_p: float  # exact two-sided p of "no difference"

    def to_dict(self) -> dict:
        return {"pairs": self.pairs, "both_pass": self.both_pass, "only_a": self.only_a,
                "only_b": self.only_b, "both_fail": self.both_fail,
                "difference": self.difference, "ci95": list(self.ci95),
                "mcnemar_p": self.mcnemar_p}


def paired_difference(a: list[bool], b: list[bool], confidence: float = 0.95
                      ) -> PairedDifference:
    """Success of A against B on the same runs (``a[i]``, ``b[i]`` of run i)."""
    n = len(a)
    if n != len(b):
        raise ValueError("a and b must pair up")
    both = sum(x and y for x, y in zip(a, b, strict=True))
    oa = sum(x and not y for x, y in zip(a, b, strict=True))
    ob = sum(y and not x for x, y in zip(a, b, strict=True))
    if n == 0:
        return PairedDifference(0, 0, 0, 0, 0, 0.0, (-1.0, 1.0), 1.0)
    d = (oa - ob) / n
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    b, c, m = oa + 0.5, ob + 0.5, n + 2.0  # Agresti-Min: 1/2 added to each cell
    da = (b - c) / m
    se = math.sqrt(max((b + c) - (b - c) ** 2 / m, 0.0)) / m
    p = float(stats.binomtest(oa, oa + ob).pvalue) if oa + ob else 1.0
    return PairedDifference(n, both, oa, ob, n - both - oa - ob, d,
                            (max(-1.0, da - z * se), min(1.0, da + z * se)), p)
