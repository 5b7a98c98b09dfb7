"""Rare failure probabilities of a limit state in standard normal space: plain Monte Carlo,
subset simulation and cross-entropy importance sampling.

A limit state is a batch function ``g(U) -> G``: ``U`` an (n, d) array of standard normal
points, ``G`` their n margins; failure is ``G <= 0``. Each call is one batch (a level's or an
iteration's runs), so a caller can spread it over the campaign executors.

- :func:`monte_carlo`: p = mean(G <= 0), CoV sqrt((1 - p) / (n p)).
- :func:`subset_simulation` (Au and Beck, Probabilistic Engineering Mechanics 16, 2001): levels
  at the ``p0`` quantile of the margins, each next level sampled by Markov chains started from
  the previous level's failures, with the conditional-sampling proposal of Papaioannou et al.
  (Probabilistic Engineering Mechanics 41, 2015: u' = rho u + sqrt(1 - rho^2) z, which leaves
  the standard normal invariant, so a proposal is accepted iff it stays in the level). Its CoV
  is Au and Beck's, with each level's chain correlation factor gamma_j (their Eq. 29); written
  here rather than taken from OpenTURNS' ``SubsetSampling`` (1.27), whose reported CoV came out
  0.29 and 0.33 where the spread of 100 repetitions was 0.38 and 0.51 (p = 1e-4, 1e-5), with
  intervals covering p in 86-88 % of repetitions; this one's: 0.29 / 0.35 and 0.35 / 0.40,
  covering 89-93 %. Au and Beck's CoV still leaves out the correlation between levels, so it
  remains a little low. (The estimates agree with OpenTURNS'; a test checks that.)
- :func:`cross_entropy`: OpenTURNS' ``StandardSpaceCrossEntropyImportanceSampling`` (Rubinstein
  and Kroese's cross-entropy method with a Gaussian importance density in standard space), fed
  by the batch function.

Each estimate carries its CoV and a 95 % interval p exp(+-1.96 s), s^2 = ln(1 + CoV^2) (the
lognormal interval: a probability's estimate is skewed and positive), the runs used, every
evaluated point with its level (or iteration) and weight, and the most probable failure point:
the failing point of highest standard normal density (smallest norm).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from parksuite.models.deferred import Deferred

ot = Deferred("openturns")  # 0.3 s; only cross-entropy needs it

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

    @property
    def ci95(self) -> tuple[float, float]:
        """The 95 % interval (lognormal); with no failure, zero to the upper bound."""
        if self.p == 0 and self.zero_bound is not None:
            return (0.0, self.zero_bound)
        if not (self.p > 0 and math.isfinite(self.cov)):
            return (0.0, self.p if self.p > 0 else 0.0)
        s = math.sqrt(math.log1p(self.cov**2))
        return (self.p * math.exp(-Z95 * s), self.p * math.exp(Z95 * s))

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


def zero_bound(n: int) -> float:
    """The one-sided 95 % upper bound of a probability from ``n`` runs with no failure."""
    return 1.0 - 0.05 ** (1.0 / n)


def monte_carlo(g: LimitState, dim: int, n: int, rng: np.random.Generator) -> Estimate:
    """Plain Monte Carlo with ``n`` runs."""
    u = rng.standard_normal((n, dim))
    m = np.asarray(g(u), dtype=float)
    k = int((m <= 0).sum())
    p = k / n
    cov = math.sqrt((1 - p) / (n * p)) if k else math.inf
    return Estimate("mc", p, cov, n, (), u, m, np.zeros(n, dtype=int),
                    np.where(m <= 0, 1.0 / n, 0.0), zero_bound(n))


def _gamma(ind: np.ndarray, p: float) -> float:
    """Au and Beck's correlation factor of one level: ``ind`` the (chains, steps) indicators
    of the next event on the level's chains, ``p`` their mean."""
    nc, ns = ind.shape
    n = nc * ns
    r0 = p * (1 - p)
    if r0 <= 0:
        return 0.0
    gamma = 0.0
    for k in range(1, ns):
        rk = float((ind[:, :-k] * ind[:, k:]).sum()) / (n - k * nc) - p * p
        gamma += 2.0 * (1.0 - k / ns) * rk / r0
    return max(gamma, 0.0)


def subset_simulation(g: LimitState, dim: int, n: int, rng: np.random.Generator, *,
                      p0: float = 0.1, rho: float = 0.8, max_levels: int = 20) -> Estimate:
    """Subset simulation with ``n`` runs per level, conditional probability ``p0`` and the
    proposal's correlation ``rho`` (0.8: of 0.5-0.9 and p0 0.1-0.2 the setting whose reported
    CoV and intervals came closest to the spread of repetitions on the analytic cases)."""
    nc = int(round(p0 * n))
    ns = n // nc
    if nc < 1 or nc * ns != n:
        raise ValueError(f"n: {n} runs per level must be a multiple of 1 / p0 = {1 / p0:g}")
    u = rng.standard_normal((n, dim))
    m = np.asarray(g(u), dtype=float)
    pts, mar, lev = [u], [m], [np.zeros(n, dtype=int)]
    idx = np.arange(n)  # each state's row among the evaluated points (a rejected move repeats)
    n_points = n
    p, var, levels = 1.0, 0.0, []
    weight, bound = None, None
    for j in range(max_levels + 1):
        order = np.argsort(m, kind="stable")
        b = float(m[order[nc - 1]])
        if b <= 0 or j == max_levels:  # the last level: the failures among its samples
            pj = float((m <= 0).mean())
            ind = (m <= 0).reshape(ns, nc).T if j else None
            gamma = _gamma(ind, pj) if ind is not None else 0.0
            var += (1 - pj) / (pj * n) * (1 + gamma) if pj > 0 else math.inf
            # p = p0^j * (failing states) / n: each failing state carries p0^j / n, so an
            # evaluated point's weight is that times the states it is
            weight = np.bincount(idx[m <= 0], minlength=n_points) * (p / n)
            bound = p * zero_bound(n)
            p *= pj
            levels.append(0.0)
            break
        ind = (m <= b).reshape(ns, nc).T if j else None
        gamma = _gamma(ind, p0) if ind is not None else 0.0
        var += (1 - p0) / (p0 * n) * (1 + gamma)
        p *= p0
        levels.append(b)
        # chains from the level's nc best points, ns states each (the seed is the first)
        cur_u, cur_m, cur_i = u[order[:nc]], m[order[:nc]], idx[order[:nc]]
        states_u, states_m, states_i = [cur_u], [cur_m], [cur_i]
        for _ in range(ns - 1):
            prop = rho * cur_u + math.sqrt(1 - rho * rho) * rng.standard_normal(cur_u.shape)
            pm = np.asarray(g(prop), dtype=float)
            ok = pm <= b
            cur_u = np.where(ok[:, None], prop, cur_u)
            cur_m = np.where(ok, pm, cur_m)
            cur_i = np.where(ok, n_points + np.arange(nc), cur_i)
            n_points += nc
            states_u.append(cur_u)
            states_m.append(cur_m)
            states_i.append(cur_i)
            pts.append(prop)
            mar.append(pm)
            lev.append(np.full(nc, j + 1))
        u = np.concatenate(states_u)  # step-major: row s * nc + c is chain c at step s
        m = np.concatenate(states_m)
        idx = np.concatenate(states_i)
    points, margins = np.concatenate(pts), np.concatenate(mar)
    return Estimate("subset", p, math.sqrt(var), int(points.shape[0]), tuple(levels), points,
                    margins, np.concatenate(lev), weight, bound)


class BudgetSpent(RuntimeError):
    """An estimator's next batch would take it past its budget of runs; it stopped there,
    without an estimate (the runs it made are kept)."""


def cross_entropy(g: LimitState, dim: int, n: int, seed: int, *,
                  quantile: float = 0.1, budget: int | None = None) -> Estimate:
    """OpenTURNS' standard-space cross-entropy importance sampling, ``n`` runs per iteration,
    seeded with ``seed``, within ``budget`` runs (:class:`BudgetSpent` where the iterations
    have not reached the failure domain by then)."""
    pts: list[np.ndarray] = []
    mar: list[np.ndarray] = []

    def over(k: int) -> bool:  # whether k more runs would pass the budget
        return budget is not None and sum(len(a) for a in pts) + k > budget

    def spent() -> BudgetSpent:
        return BudgetSpent(f"cross-entropy did not reach the failure domain within {budget} "
                           f"runs ({len(pts)} iterations of {n}); give a larger --budget, or "
                           "use subset simulation")

    def batch(x):
        u = np.asarray(x, dtype=float)
        if over(len(u)):
            raise spent()
        m = np.asarray(g(u), dtype=float)
        pts.append(u)
        mar.append(m)
        return m.reshape(-1, 1)
    ot.RandomGenerator.SetSeed(int(seed))  # OpenTURNS draws from its own global generator
    f = ot.PythonFunction(dim, 1, func_sample=batch)
    event = ot.ThresholdEvent(ot.CompositeRandomVector(f, ot.RandomVector(ot.Normal(dim))),
                              ot.LessOrEqual(), 0.0)
    algo = ot.StandardSpaceCrossEntropyImportanceSampling(event, quantile)
    algo.setMaximumOuterSampling(1)  # one block of n per iteration: one batch of runs
    algo.setBlockSize(n)
    try:
        algo.run()
    except Exception:  # OpenTURNS passes the function's exception on, wrapped or not
        if pts and over(n):
            raise spent() from None
        raise
    res = algo.getResult()
    points, margins = np.concatenate(pts), np.concatenate(mar)
    stage = np.concatenate([np.full(len(a), k) for k, a in enumerate(pts)])
    p = float(res.getProbabilityEstimate())
    # the weights of the last iteration's failures, phi(u) / q(u) / n (they sum to p)
    last = np.asarray(res.getAuxiliaryInputSample(), dtype=float)
    q = np.asarray(res.getAuxiliaryDistribution().computePDF(last), dtype=float).ravel()
    phi = np.exp(-0.5 * np.einsum("ij,ij->i", last, last)) / (2 * math.pi) ** (dim / 2)
    weight = np.zeros(points.shape[0])
    tail = slice(points.shape[0] - last.shape[0], None)
    weight[tail] = np.where(margins[tail] <= 0, phi / q, 0.0) / last.shape[0]
    return Estimate("ce", p, float(res.getCoefficientOfVariation()), int(points.shape[0]),
                    (), points, margins, stage, weight)
