"""Cross-entropy importance sampling: OpenTURNS' ``StandardSpaceCrossEntropyImportanceSampling``
(Rubinstein and Kroese's cross-entropy method with a Gaussian importance density in standard
space), fed by the batch function, with a budget of runs and the diagnostics of
:func:`parksuite.experiments.rare.diagnostics.importance`.

Sound where the margin orders the runs all the way to the failure domain (smooth margins, one
failure mode). On a margin that is flat over most of the space and jumps at the failure
boundary (a parking run where another criterion binds until the car hits), its quantile levels
stall on ties or its density is fitted to the few runs the margin can tell apart: measured on
such analytic cases, it either spends its budget or its interval misses the truth. The
diagnostics flag both; subset simulation is the method for such margins.
"""

from __future__ import annotations

import math

import numpy as np

from parksuite.experiments.rare import diagnostics
from parksuite.experiments.rare.estimate import BudgetSpent, Estimate, LimitState
from parksuite.models.deferred import Deferred

ot = Deferred("openturns")  # 0.3 s; only cross-entropy needs it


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
    elite = max(1, math.ceil(quantile * n))  # the runs each iteration fits the density to
    levels = [float(np.sort(m)[elite - 1]) for m in mar]
    diag = diagnostics.importance(weight[tail], levels,
                                  [int((np.abs(m - q) <= diagnostics.TIE).sum())
                                   for m, q in zip(mar, levels, strict=True)],
                                  elite, n)
    return Estimate("ce", p, float(res.getCoefficientOfVariation()), int(points.shape[0]),
                    tuple(levels), points, margins, stage, weight, None, diag)
