"""Benchmark: simulated annealing on w1 with Table 1 settings (2,500 J1 evaluations).

Prints the median of several runs, and the ratio against a naive baseline run in the same
process that recomputes f and g derivatives inside every J1 evaluation.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from parksuite.models import get_scenario
from parksuite.planner import anneal
from parksuite.planner.paper.curves import Hybrid, fit_curves
from parksuite.planner.paper.objective import N_GRID, W2, W3, J1Objective


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    sc = get_scenario("paper")
    start, goal = sc.start, sc.goal
    f, g = fit_curves(start, goal)
    obj = J1Objective(f, g, start[0], goal[0])
    xs = np.linspace(goal[0], start[0], N_GRID)

    def naive_j1(w1: float) -> float:
        k = np.abs(Hybrid(f, g, w1).curvature(xs))
        return W2 * (k[0] + k[-1]) + W3 * k.max()

    fast = _median_time(lambda: anneal(obj, (0.0, 1.0), seed=0), repeats=7)
    naive = _median_time(lambda: anneal(naive_j1, (0.0, 1.0), seed=0), repeats=3)
    res = anneal(obj, (0.0, 1.0), seed=0)
    print(f"SA on w1, Table 1 ({res.n_evaluations} J1 evaluations on {N_GRID} x samples)")
    print(f"  precomputed derivatives : median {fast * 1e3:8.1f} ms   (target <= 300 ms)")
    print(f"  naive (re-derive f, g)  : median {naive * 1e3:8.1f} ms")
    print(f"  speed-up                : {naive / fast:8.2f} x")
    print(f"  result w1 = {res.x:.4f}, J1 = {res.fun:.6f}")


if __name__ == "__main__":
    main()
