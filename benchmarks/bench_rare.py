"""Benchmark: how many runs the rare-event estimators need, against plain Monte Carlo, and a
parking case where subset simulation is checked against a plain Monte Carlo of 5,000 runs.

1. Analytic (standard normal space, 2 dimensions, linear limit state with beta = 3.719,
   p = 1e-4): subset simulation and cross-entropy, ``REPS`` repetitions at each level size;
   the runs each needs for a CoV of 0.3, from its empirical CoV (CoV scales as 1 / sqrt(runs)),
   against plain Monte Carlo's 1 / (p 0.3^2) = 111,111; the ratio (target: at least 20x).
2. Parking (this is the cross-check the issue asks for, as a benchmark: about 15 minutes on
   two cores): the Apollo kit with pure pursuit, the kinematic loop, the actuation latency
   truncated-normal (mean 0.08 s, sd 0.05 s, at least 0): a failure probability near 1e-2
   (the kit fails above about 0.196 s: p was 0.115 with mean 0.10 s and sd 0.08 s). Subset
   simulation and cross-entropy (200 runs per level or iteration) beside plain Monte Carlo of
   ``--mc-runs`` runs, all on the local pool: the estimates, their 95 % intervals, whether
   they overlap, the runs and the wall time, and the runs each needs for a CoV of 0.3.

    python benchmarks/bench_rare.py [--mc-runs 5000] [--skip-parking] [--workers N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy import stats

from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.executors import LocalExecutor
from parksuite.experiments.rare.cross_entropy import cross_entropy
from parksuite.experiments.rare.subset import subset_simulation
from parksuite.experiments.rare.sweep import estimate

REPS = 50
BETA = 3.719
TARGET_COV = 0.3
PARKING = {"name": "kit-latency-rare", "scenario": "apollo-kit", "controllers": ["pp"],
           "sim": "kinematic", "errors": "ideal", "seed": 11,
           "params": {"errors.actuation.latency_s": {"dist": "truncnormal", "mean": 0.08,
                                                     "sigma": 0.05, "low": 0.0,
                                                     "high": 1.0}}}


def analytic() -> None:
    p = float(stats.norm.sf(BETA))
    mc_runs = 1.0 / (p * TARGET_COV**2)
    print(f"analytic, linear beta = {BETA} (p = {p:.3g}): plain Monte Carlo needs "
          f"{mc_runs:,.0f} runs for CoV {TARGET_COV}")

    def g(u):
        return BETA - u.sum(axis=1) / math.sqrt(u.shape[1])

    for name, run in (("subset", lambda n, k: subset_simulation(g, 2, n,
                                                                 np.random.default_rng(k))),
                      ("ce", lambda n, k: cross_entropy(g, 2, n, k))):
        for n in (500, 1000):
            est = [run(n, k) for k in range(REPS)]
            ps = np.array([e.p for e in est])
            runs = float(np.mean([e.runs for e in est]))
            cov = ps.std(ddof=1) / ps.mean()
            need = runs * (cov / TARGET_COV) ** 2
            print(f"  {name:6s} {n:5d} per level: mean p {ps.mean():.3g}, empirical CoV "
                  f"{cov:.2f} from {runs:,.0f} runs; {need:,.0f} runs for CoV {TARGET_COV}: "
                  f"{mc_runs / need:.0f}x fewer than Monte Carlo")


def parking(mc_runs: int, workers: int | None) -> None:
    spec = spec_from_dict(PARKING)
    print(f"parking: {PARKING['scenario']}, {PARKING['controllers'][0]}, latency "
          "truncnormal(0.08, 0.05) s, kinematic")
    with LocalExecutor(workers) as ex:
        t0 = time.perf_counter()
        sub, _ = estimate(spec, "pp", ex, method="subset", level_size=200, budget=1000)
        t_sub = time.perf_counter() - t0
        t0 = time.perf_counter()
        ce, _ = estimate(spec, "pp", ex, method="ce", level_size=200)
        t_ce = time.perf_counter() - t0
        t0 = time.perf_counter()
        mc, _ = estimate(spec, "pp", ex, method="mc", level_size=500, budget=mc_runs)
        t_mc = time.perf_counter() - t0
        w = ex.workers
    for e, t in ((sub, t_sub), (ce, t_ce), (mc, t_mc)):
        lo, hi = e.ci95
        need = e.runs * (e.cov / TARGET_COV) ** 2 if math.isfinite(e.cov) else math.inf
        print(f"  {e.method:6s}: p = {e.p:.4g}, CoV {e.cov:.3f}, 95 % [{lo:.4g}, {hi:.4g}], "
              f"{e.runs} runs in {t:.0f} s on {w} workers ({e.runs / t:.1f} runs/s); "
              f"{need:,.0f} runs for CoV {TARGET_COV}")
    for e in (sub, ce):
        overlap = e.ci95[0] <= mc.ci95[1] and mc.ci95[0] <= e.ci95[1]
        print(f"  {e.method} against Monte Carlo: intervals overlap: {overlap}; ratio "
              f"{e.p / mc.p:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mc-runs", type=int, default=5000)
    ap.add_argument("--skip-parking", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    analytic()
    if not args.skip_parking:
        parking(args.mc_runs, args.workers)


if __name__ == "__main__":
    main()
