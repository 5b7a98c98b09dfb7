"""Plain Monte Carlo: p = k / n from k failures in n runs, CoV sqrt((1 - p) / (n p)), the exact
binomial 95 % interval (Clopper-Pearson; with no failure, the one-sided bound
1 - 0.05^(1 / n)). It needs nothing but independent runs; with few failures it is wide."""

from __future__ import annotations

import math

import numpy as np

from parksuite.experiments.rare.diagnostics import Diagnostics
from parksuite.experiments.rare.estimate import (
    Estimate,
    LimitState,
    clopper_pearson,
    zero_bound,
)

FEW_FAILURES = 10  # below this many, the CoV's own estimate is rough (noted, not flagged)


def monte_carlo(g: LimitState, dim: int, budget: int, rng: np.random.Generator, *,
                chunk: int | None = None, target_cov: float | None = None) -> Estimate:
    """Plain Monte Carlo of at most ``budget`` runs, in batches of ``chunk`` (all at once by
    default), stopping once the CoV is at most ``target_cov``. The batches' points are one
    stream, so the estimate at n runs is the same whether it stopped there or went on."""
    chunk = budget if chunk is None else chunk
    u_all, m_all = [], []
    n = 0
    while n < budget:
        k = min(chunk, budget - n)
        u = rng.standard_normal((k, dim))
        u_all.append(u)
        m_all.append(np.asarray(g(u), dtype=float))
        n += k
        fails = int(sum((m <= 0).sum() for m in m_all))
        if target_cov is not None and fails and math.sqrt((1 - fails / n) / fails) <= \
                target_cov:
            break
    u, m = np.concatenate(u_all), np.concatenate(m_all)
    k = int((m <= 0).sum())
    p = k / n
    notes = () if k >= FEW_FAILURES or k == 0 else (
        f"{k} failures: the CoV is itself estimated from them and rough below "
        f"{FEW_FAILURES}",)
    return Estimate("mc", p, math.sqrt((1 - p) / (n * p)) if k else math.inf, n, (), u, m,
                    np.concatenate([np.full(len(a), i) for i, a in enumerate(u_all)]),
                    np.where(m <= 0, 1.0 / n, 0.0), zero_bound(n),
                    Diagnostics({"failures": k}, (), notes), clopper_pearson(k, n))
