"""Falsification: the worst cases of a limit state, found by minimising its margin over a box
with CMA-ES (N. Hansen's ``cma`` package: Hansen and Ostermeier, Evolutionary Computation 9(2),
2001).

The search runs in the unit cube (each parameter's CDF value), so the box is each parameter's
support, cut at ``UNIT_EDGE`` and ``1 - UNIT_EDGE`` for an unbounded distribution; the limit
state is called once per generation with the whole population (one batch of runs on the
campaign executors). It stops when ``budget`` evaluations are spent (or CMA-ES converges) and
returns every evaluated point with its margin and generation: the worst cases are the smallest
margins.

Why CMA-ES: the margin is a black box, cheap to evaluate in batches and without gradients; a
generation is a natural batch for the executors (Bayesian optimisation asks for one point at a
time, which would leave the workers idle), it needs no tuning beyond a start and a step, and the
package is well kept. It finds one minimum per run; the runs it makes on the way are the other
bad cases. (The cross-entropy sampler that VerifAI also offers is the importance density this
suite's ``ce`` estimator already fits.)

Written apart from the simulator link (VerifAI's falsifier/simulator split): ``g`` is any batch
function of unit-cube points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from parksuite.models.deferred import Deferred

cma = Deferred("cma")

UNIT_EDGE = 1e-6  # the unit cube's margin: a normal parameter's box is +-4.75 sd
SIGMA0 = 0.3  # CMA-ES's initial step, in unit-cube coordinates


@dataclass(frozen=True)
class Falsification:
    """Every evaluated point (unit cube, (n, d)), its margin and generation; ``stop`` says why
    the search ended."""

    points: np.ndarray
    margins: np.ndarray
    stage: np.ndarray
    stop: str

    @property
    def runs(self) -> int:
        return int(self.margins.size)

    @property
    def best(self) -> int:
        """Row of the smallest margin."""
        return int(np.argmin(self.margins))

    def worst(self, k: int) -> np.ndarray:
        """Rows of the ``k`` smallest margins, smallest first."""
        return np.argsort(self.margins, kind="stable")[:k]


def falsify(g: Callable[[np.ndarray], np.ndarray], dim: int, budget: int, seed: int, *,
            popsize: int | None = None) -> Falsification:
    """Minimise ``g`` (a batch function of unit-cube points, (n, dim) -> (n,)) with CMA-ES from
    the cube's centre within ``budget`` evaluations, seeded with ``seed``."""
    if dim < 1:
        raise ValueError("dim: at least one parameter to search")
    pad = dim == 1  # cma needs two dimensions: a dummy second one, ignored by g
    n = dim + pad
    pop = popsize or 4 + int(3 * math.log(n))
    es = cma.CMAEvolutionStrategy(
        [0.5] * n, SIGMA0, {"bounds": [UNIT_EDGE, 1 - UNIT_EDGE], "popsize": pop,
                            "seed": int(seed) % (2**32 - 1) + 1, "verbose": -9,
                            "maxfevals": budget, "tolfun": 1e-9})
    pts, mar, gen = [], [], []
    k = 0
    while not es.stop() and sum(len(m) for m in mar) + pop <= budget:
        xs = es.ask()
        x = np.clip(np.array(xs, dtype=float), UNIT_EDGE, 1 - UNIT_EDGE)
        m = np.asarray(g(x[:, :dim]), dtype=float)
        es.tell(xs, m.tolist())
        pts.append(x[:, :dim])
        mar.append(m)
        gen.append(np.full(len(m), k))
        k += 1
    stop = ", ".join(es.stop()) or f"budget of {budget} runs"
    if not pts:
        raise ValueError(f"budget: {budget} runs is less than one generation ({pop})")
    return Falsification(np.concatenate(pts), np.concatenate(mar), np.concatenate(gen), stop)
