"""Subset simulation (Au and Beck, Probabilistic Engineering Mechanics 16, 2001): levels at the
``p0`` quantile of the margins, each next level sampled by Markov chains started from the
previous level's runs below it, with the conditional-sampling proposal of Papaioannou et al.
(Probabilistic Engineering Mechanics 41, 2015: u' = rho u + sqrt(1 - rho^2) z, which leaves the
standard normal invariant, so a proposal is accepted iff it stays in the level). Its CoV is Au
and Beck's, with each level's chain correlation factor gamma_j (their Eq. 29); written here
rather than taken from OpenTURNS' ``SubsetSampling`` (1.27), whose reported CoV came out 0.29
and 0.33 where the spread of 100 repetitions was 0.38 and 0.51 (p = 1e-4, 1e-5), with intervals
covering p in 86-88 % of repetitions; this one's: 0.29 / 0.35 and 0.35 / 0.40, covering
89-93 %. Au and Beck's CoV leaves out the correlation between levels, so it remains a little
low; the diagnostics give the fully correlated bound beside it. (The estimates agree with
OpenTURNS'; a test checks that.) OpenTURNS' also takes a tied quantile as a level of
probability p0, which a flat margin defeats (see :func:`subset_simulation`).
"""

from __future__ import annotations

import math

import numpy as np

from parksuite.experiments.rare import diagnostics
from parksuite.experiments.rare.diagnostics import TIE
from parksuite.experiments.rare.estimate import (
    Estimate,
    LimitState,
    clopper_pearson,
    lognormal_interval,
    zero_bound,
)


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
    CoV and intervals came closest to the spread of repetitions on the analytic cases).

    Where margins tie across the ``p0`` quantile (a margin that is flat over part of the
    space: another criterion binds there), the level is set just below the tie, so that it
    holds only the k < p0 n runs strictly below it, and its conditional probability is k / n
    (its chains start from those k runs in turn); with no run below the tie the estimate
    stops there, "stuck", with that level's Monte Carlo answer. (Taking the tied quantile as
    the level with probability p0 counts a flat region as p0 of itself, level after level:
    measured, estimates 10^4 to 10^17 times too small with tight intervals.)"""
    if not 0 < p0 <= 0.5:
        raise ValueError(f"p0: the levels' conditional probability must be in (0, 0.5], got "
                         f"{p0}")
    nc = int(round(p0 * n))
    ns = n // nc if nc >= 1 else 0
    if nc < 1 or nc * ns != n:
        raise ValueError(f"n: {n} runs per level must be a multiple of 1 / p0 = {1 / p0:g}")
    u = rng.standard_normal((n, dim))
    m = np.asarray(g(u), dtype=float)
    pts, mar, lev = [u], [m], [np.zeros(n, dtype=int)]
    idx = np.arange(n)  # each state's row among the evaluated points (a rejected move repeats)
    root = np.arange(n)  # each state's ancestor among the first level's runs
    p, levels, deltas = 1.0, [], []
    acceptance, gammas, seeded, ties = [], [], [], []
    stuck = None
    for j in range(max_levels + 1):
        order = np.argsort(m, kind="stable")
        b, k, tied = _threshold(m, idx, order, nc)
        if tied:
            ties.append((j, tied))
            stuck = j if k == 0 else None
        last = b <= 0 or stuck is not None or j == max_levels
        pk = float((m <= 0).mean()) if last else k / n
        ind = (m <= (0.0 if last else b)).reshape(ns, nc).T if j else None
        gamma = _gamma(ind, pk) if ind is not None else 0.0
        gammas.append(gamma)
        deltas.append(math.sqrt((1 - pk) / (pk * n) * (1 + gamma)) if pk > 0 else math.inf)
        if last:
            break
        p *= pk
        levels.append(b)
        # nc chains of ns states each, started from the level's k best runs in turn (the
        # seed is a chain's first state)
        seeds = order[np.arange(nc) % k]
        seeded.append(k)
        root = np.tile(root[seeds], ns)
        u, m, idx, prop, accepted = _chains(g, u[seeds], m[seeds], idx[seeds], b, ns, rho,
                                            rng, sum(len(a) for a in mar))
        pts += prop[0]
        mar += prop[1]
        lev += [np.full(nc, j + 1)] * (ns - 1)
        acceptance.append(accepted / (nc * (ns - 1)))  # ns >= 2: p0 <= 0.5
    points, margins = np.concatenate(pts), np.concatenate(mar)
    # p = p0^j * (failing states) / n: each failing state carries p0^j / n, so an evaluated
    # point's weight is that times the states it is
    weight = np.bincount(idx[m <= 0], minlength=len(points)) * (p / n)
    bound = p * zero_bound(n)
    p *= pk
    levels.append(0.0)
    cov = math.sqrt(sum(d * d for d in deltas))
    diag = diagnostics.subset(acceptance, gammas[1:], seeded, ties, stuck, cov,
                              float(sum(deltas)), n, np.unique(root[m <= 0]).size)
    if len(levels) == 1:  # no level passed: plain Monte Carlo of the first n runs
        interval = clopper_pearson(int((m <= 0).sum()), n)
    else:
        interval = (0.0, bound) if p == 0 else lognormal_interval(p, float(sum(deltas)))
    return Estimate("subset", p, cov, len(points), tuple(levels), points, margins,
                    np.concatenate(lev), weight, bound, diag, interval)


def _threshold(m: np.ndarray, idx: np.ndarray, order: np.ndarray,
               nc: int) -> tuple[float, int, int]:
    """A level's threshold b, the states at or below it k, and the distinct runs tied at the
    p0 quantile (within :data:`TIE`) where they straddle it (else 0): then b is set just below
    the tie (k is 0, stuck, where no state lies below it)."""
    b = float(m[order[nc - 1]])
    at = np.abs(m - b) <= TIE
    tied = np.unique(idx[at]).size  # distinct runs (a chain's repeated states are one)
    below = int((m < b - TIE).sum())
    if b <= 0 or tied < 2 or below + int(at.sum()) <= nc:
        return b, nc, 0
    return (float(m[order[below - 1]]) if below else b), below, tied


def _chains(g: LimitState, u: np.ndarray, m: np.ndarray, idx: np.ndarray, b: float, ns: int,
            rho: float, rng: np.random.Generator, n_points: int):
    """``ns`` states of the chains seeded at ``u`` (margins ``m``, rows ``idx``) in the level
    ``m <= b``: the states (step-major: row s * nc + c is chain c at step s), their margins and
    rows, the proposals and their margins (one batch per step), and the proposals accepted."""
    nc = len(u)
    states = [(u, m, idx)]
    proposals: tuple[list, list] = ([], [])
    accepted = 0
    for _ in range(ns - 1):
        prop = rho * u + math.sqrt(1 - rho * rho) * rng.standard_normal(u.shape)
        pm = np.asarray(g(prop), dtype=float)
        ok = pm <= b
        accepted += int(ok.sum())
        u = np.where(ok[:, None], prop, u)
        m = np.where(ok, pm, m)
        idx = np.where(ok, n_points + np.arange(nc), idx)
        n_points += nc
        states.append((u, m, idx))
        proposals[0].append(prop)
        proposals[1].append(pm)
    u, m, idx = (np.concatenate(a) for a in zip(*states, strict=True))
    return u, m, idx, proposals, accepted
