"""A campaign spec's failure probability: its sampled parameters taken as a probability model
(each parameter's distribution, mapped from standard normal space by z -> Phi(z) -> the
parameter's inverse CDF), its runs' graded margin
(:attr:`parksuite.sim.verdict.Verdict.tracking_margin`) as the limit state, and an estimator of
:mod:`parksuite.experiments.rare` on top.

Each batch of points (a subset level's chain step, a cross-entropy iteration, a Monte Carlo
chunk) runs on the campaign executors as campaign tasks: a run's seed comes from its point's
last coordinate (:data:`NOISE`, see :class:`RareSweep`), so an estimate is deterministic per
root seed whatever the number of workers. A run with no plan or that raised has margin -1 (a
failure).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from parksuite.experiments.campaign.driver import batch_size
from parksuite.experiments.campaign.records import Task
from parksuite.experiments.campaign.runner import lost_batch, run_batch
from parksuite.experiments.campaign.spec import CampaignSpec
from parksuite.experiments.rare.cross_entropy import cross_entropy
from parksuite.experiments.rare.estimate import Estimate
from parksuite.experiments.rare.falsify import Falsification, falsify
from parksuite.experiments.rare.monte_carlo import monte_carlo
from parksuite.experiments.rare.subset import subset_simulation
from parksuite.models.deferred import Deferred

stats = Deferred("scipy.stats")  # 0.5 s at every command's start otherwise

METHODS = ("auto", "mc", "subset", "ce", "falsify")
# what ``auto`` runs: subset simulation, the one estimator whose interval held (or that flagged
# itself) on the flat-with-jump margins parking runs have (docs/campaigns.md, which method)
AUTO = "subset"
NO_MARGIN = -1.0  # the margin of a run with no plan, or that raised
NOISE = "run.noise_seed"  # the last coordinate: the run's own draws (its seed)
SEEDS = 2**32  # run seeds are u * SEEDS, u the noise coordinate's CDF value


class RareSweep:
    """The limit state of ``spec`` with one ``controller`` on ``executor``; it keeps every
    run's record (with the batch it came in and its point ``z``). ``previous`` (records by
    index, from an interrupted estimate's folder) are reused where their index, controller
    and point match instead of run again; ``on_batch`` gets each batch's new records (the
    folder appends them).

    The point has one coordinate per sampled parameter and a last one, :data:`NOISE`, for
    the run's own random draws (GNSS noise, per-seed actuation errors): the run's seed is
    floor(Phi(z_last) 2^32). So the margin is a function of the point alone, as the
    estimators assume; with the seed from the run's index instead, a failure that the noise
    causes is invisible to them (measured: the paper car with PP fails 3 of 200 campaign runs
    under the campaign stage's model, and subset simulation, moving the parameters alone,
    reported p < 5.8e-4)."""

    def __init__(self, spec: CampaignSpec, controller: str, executor, *,
                 previous: dict[int, dict] | None = None,
                 on_batch: Callable[[list[dict]], None] | None = None) -> None:
        self.spec, self.controller, self.executor = spec, controller, executor
        self.params = [p for p in spec.params if p.dist != "fixed"]
        self.fixed = {p.name: p.args["value"] for p in spec.params if p.dist == "fixed"}
        self.records: list[dict] = []
        self.batch = 0
        self.previous = previous or {}
        self.on_batch = on_batch
        self.reused = 0

    @property
    def dim(self) -> int:
        return len(self.params) + 1

    @property
    def names(self) -> list[str]:
        """The point's coordinates: the sampled parameters, then :data:`NOISE`."""
        return [p.name for p in self.params] + [NOISE]

    def values(self, z: np.ndarray) -> dict[str, float]:
        """The parameters at the standard normal point ``z`` (the noise coordinate aside)."""
        u = np.clip(stats.norm.cdf(np.asarray(z)[:len(self.params)]), 1e-15, 1 - 1e-15)
        return {**self.fixed, **{p.name: p.from_unit(float(ui))
                                 for p, ui in zip(self.params, u, strict=True)}}

    @staticmethod
    def seed_of(z: np.ndarray) -> int:
        """The run's seed from the noise coordinate (the point's last)."""
        u = float(stats.norm.cdf(np.asarray(z)[-1]))
        return min(int(u * SEEDS), SEEDS - 1)

    def _stored(self, index: int, z: np.ndarray) -> dict | None:
        r = self.previous.get(index)
        if (r is None or r.get("controller") != self.controller
                or not np.allclose(r.get("z", []), z, rtol=0.0, atol=1e-12)):
            return None
        return r

    def __call__(self, z: np.ndarray) -> np.ndarray:
        z = np.atleast_2d(z)
        k0 = len(self.records)
        stored = [self._stored(k0 + i, zi) for i, zi in enumerate(z)]
        tasks = [Task(index=k0 + i, seed=self.seed_of(zi), controller=self.controller,
                      params=self.values(zi))
                 for i, zi in enumerate(z) if stored[i] is None]
        size = batch_size(max(len(tasks), 1), self.executor.workers, self.spec.sim,
                          cars=self.executor.batch)
        chunks = [tasks[i:i + size] for i in range(0, len(tasks), size)]
        run = functools.partial(run_batch, self.spec.to_dict(), batch=self.executor.batch)
        new = [r for out in self.executor.imap(run, chunks, lost=lost_batch) for r in out]
        for r in new:
            r["batch"], r["z"] = self.batch, z[r["index"] - k0].tolist()
        if new and self.on_batch is not None:
            self.on_batch(new)
        by_index = {r["index"]: r for r in new}
        recs = [stored[i] if stored[i] is not None else by_index[k0 + i]
                for i in range(len(z))]
        self.reused += sum(r is not None for r in stored)
        self.batch += 1
        self.records += recs
        return np.array([r["tracking_margin"] if r.get("tracking_margin") is not None
                         else NO_MARGIN for r in recs], dtype=float)

    def annotate(self, est: Estimate) -> None:
        """Each record's ``stage`` and ``weight`` in ``est`` (whose points are this sweep's,
        in the order it ran them)."""
        for k, r in enumerate(self.records):
            r["stage"] = int(est.stage[k]) if est.stage is not None else None
            r["weight"] = float(est.weight[k]) if est.weight is not None else None


def estimate(spec: CampaignSpec, controller: str, executor, *, method: str = "subset",
             level_size: int = 500, budget: int = 5000, seed: int | None = None,
             target_cov: float | None = None, previous: dict[int, dict] | None = None,
             on_batch: Callable[[list[dict]], None] | None = None
             ) -> tuple[Estimate | Falsification, RareSweep]:
    """The failure probability of ``spec`` with ``controller`` by ``method``: Monte Carlo of
    at most ``budget`` runs in chunks of ``level_size`` (stopping once its CoV is at most
    ``target_cov``), or subset simulation / cross-entropy with ``level_size`` runs per level
    or iteration (subset: at most ``budget`` runs in all); or (``falsify``) the worst cases by
    CMA-ES within ``budget`` runs, ``level_size`` per generation. Every record gets its stage
    and weight (:meth:`RareSweep.annotate`)."""
    sweep = RareSweep(spec, controller, executor, previous=previous, on_batch=on_batch)
    if sweep.dim == 0:
        raise ValueError("params: the spec samples no parameter; give at least one a "
                         "distribution")
    root = spec.seed if seed is None else seed
    rng = np.random.default_rng(np.random.SeedSequence([root, 0x5A5E]))
    method = AUTO if method == "auto" else method
    if method == "mc":
        est = monte_carlo(sweep, sweep.dim, budget, rng, chunk=level_size,
                          target_cov=target_cov)
    elif method == "subset":
        est = subset_simulation(sweep, sweep.dim, level_size, rng,
                                max_levels=subset_levels(budget, level_size))
    elif method == "ce":
        est = cross_entropy(sweep, sweep.dim, level_size, root, budget=budget)
    elif method == "falsify":
        res = falsify(lambda u: sweep(stats.norm.ppf(u)), sweep.dim, budget, root,
                      popsize=level_size)
        for r, k in zip(sweep.records, res.stage, strict=True):
            r["stage"], r["weight"] = int(k), None
        return res, sweep
    else:
        raise ValueError(f"method: {method!r}; use one of {', '.join(METHODS)}")
    sweep.annotate(est)
    return est, sweep


def subset_levels(budget: int, n: int, p0: float = 0.1) -> int:
    """How many levels past the first subset simulation may take within ``budget`` runs: the
    first level costs ``n`` runs, each later one ``n`` less its ``p0 n`` seeds (already run)."""
    if budget < n:
        raise ValueError(f"budget: {budget} runs is less than one level of {n}")
    return int((budget - n) // (n - round(p0 * n)))


def summary(est: Estimate | Falsification, sweep: RareSweep, top: int = 10) -> dict:
    """The estimate as the command prints it: p, CoV, interval, runs; the failures (worst
    base density first: the most probable); the most probable failure point's parameters;
    and each parameter's importance factor alpha_i^2 = (z*_i / |z*|)^2 at it (FORM's: the
    share of the design point's distance each parameter carries). For a falsification: the
    ``top`` smallest margins (the worst cases), each with its run index for ``replay``."""
    recs = sweep.records

    def row(r: dict) -> dict:
        return {"index": r["index"], "batch": r["batch"], "stage": r.get("stage"),
                "params": r["params"], "tracking_margin": r.get("tracking_margin"),
                "status": r["status"], "verdict": r["verdict"]}
    if isinstance(est, Falsification):
        worst = [recs[int(k)] for k in est.worst(top)]
        return {"method": "falsify", "runs": est.runs, "reused": sweep.reused,
                "stop": est.stop, "failures": sum(r["verdict"] != "pass" for r in recs),
                "generations": int(est.stage.max()) + 1,
                "best_per_generation": [float(est.margins[est.stage == g].min())
                                        for g in range(int(est.stage.max()) + 1)],
                "worst": [row(r) for r in worst]}
    fails = [r for r in recs if r["verdict"] != "pass"]
    fails.sort(key=lambda r: float(np.dot(r["z"], r["z"])))
    mpp = est.most_probable_failure
    out = {"method": est.method, "p": est.p, "cov": est.cov, "ci95": list(est.ci95),
           "reliable": est.reliable, "runs": est.runs, "reused": sweep.reused,
           "levels": list(est.levels), "failures": len(fails),
           "diagnostics": est.diagnostics.to_dict(), "worst": [row(r) for r in fails[:top]]}
    if mpp is not None:
        norm = float(np.linalg.norm(mpp))
        out["most_probable_failure"] = {
            "params": {**sweep.values(mpp), NOISE: sweep.seed_of(mpp)}, "z": mpp.tolist(),
            "beta": norm,
            "importance": {name: float((zi / norm) ** 2) if norm > 0 else math.nan
                           for name, zi in zip(sweep.names, mpp, strict=True)}}
    return out
