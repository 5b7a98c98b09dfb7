"""Work that validation stages spread over every core: MuJoCo runs of the real-car stage in
chunks of seeds (with placeholders resolved once they finish), and the stops stage's cells.
Each job is a typed, picklable record."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from parksuite.experiments.campaign.runner import cached_plan
from parksuite.experiments.executors import LocalExecutor
from parksuite.models import get_scenario
from parksuite.planner import PlannerError, plan
from parksuite.sim import track
from parksuite.sim.errors.profiles import profile_from_dict
from parksuite.sim.request import TrackRequest

SEED_CHUNK = 6  # seeds per unit of executor work


@dataclass(frozen=True)
class Job:
    """A placeholder for the statistics of job ``index`` (filled in once all have run)."""

    index: int


@dataclass(frozen=True)
class RealCarJob:
    """Runs of one scenario, profile and controller over ``seeds`` (MuJoCo unless ``sim``
    says otherwise)."""

    scenario: str
    profile: dict[str, Any]  # ErrorProfile.to_dict()
    controller: str
    seeds: tuple[int, ...]
    options: dict[str, Any] = field(default_factory=dict)  # track()'s keyword options
    plan_seed: int = 0
    sim: str = "mujoco"


@dataclass(frozen=True)
class StopJob:
    """One stop of the stops grid: the rear axle at (x, y), ``gap_m`` from the parked row."""

    x: float
    y: float
    gap_m: float
    seed: int


def resolve(tree, values: list):
    """``tree`` with each :class:`Job` replaced by ``values[job.index]``."""
    if isinstance(tree, Job):
        return values[tree.index]
    if isinstance(tree, dict):
        return {k: resolve(v, values) for k, v in tree.items()}
    if isinstance(tree, list):
        return [resolve(v, values) for v in tree]
    return tree


def job_runs(job: RealCarJob) -> list[dict]:
    """One job's runs (in a worker process), as ``RunResult.to_dict()``."""
    sc = get_scenario(job.scenario)
    pr = cached_plan(sc, job.plan_seed)
    errors = profile_from_dict({k: v for k, v in job.profile.items() if k != "name"},
                               name=job.profile["name"])
    return [track(TrackRequest(sc, job.controller, sim=job.sim, plan_result=pr, errors=errors,
                               seed=s,
                  **job.options)).to_dict() for s in job.seeds]


def run_jobs(jobs: list[RealCarJob], chunk: int = SEED_CHUNK) -> list[list[dict]]:
    """Every job's runs, spread over the cores in chunks of seeds; in job and seed order."""
    pieces = [(j, replace(job, seeds=job.seeds[i:i + chunk]))
              for j, job in enumerate(jobs) for i in range(0, len(job.seeds), chunk)]
    done: dict[int, list[dict]] = {}
    with LocalExecutor() as ex:
        for res in ex.imap(run_pieces, ([(k, piece)] for k, (_, piece) in enumerate(pieces)),
                           lost=lost_piece):
            done.update(res)
    out: list[list[dict]] = [[] for _ in jobs]
    for k, (j, _) in enumerate(pieces):  # pieces are in seed order within a job
        out[j] += done[k]
    return out


def run_pieces(batch: list[tuple[int, RealCarJob]]) -> list[tuple[int, list[dict]]]:
    """The executors' unit of work: numbered pieces of jobs."""
    return [(k, job_runs(piece)) for k, piece in batch]


def stop_cells(batch: list[StopJob]) -> list[dict]:
    """Plan and track (MPC, PP, MuJoCo) from each stop of ``batch``."""
    out = []
    for job in batch:
        sc = get_scenario("paper").with_start((job.x, job.y))
        cell: dict = {"x": job.x, "y": job.y, "gap_m": job.gap_m}
        try:
            pr = plan(sc, seed=job.seed)
        except PlannerError as exc:
            out.append({**cell, "feasible": False, "reason": str(exc)})
            continue
        cell.update(feasible=pr.feasible, reason=pr.reason, gear_changes_planned=pr.gear_changes,
                    segments=[s.direction for s in pr.path_segments],
                    manoeuvre=pr.approach.manoeuvre if pr.approach else "direct")
        if pr.feasible:
            for c in ("mpc", "pp"):
                cell[c] = _stop_run(sc, c, pr, job.seed)
        out.append(cell)
    return out


def _stop_run(sc, controller: str, pr, seed: int) -> dict:
    res = track(TrackRequest(sc, controller, sim="mujoco", plan_result=pr, seed=seed))
    m, series = res.metrics, res.series
    cusp = None
    if "segment" in series:  # the error around the cusp: 1 s either side
        k = int(np.argmax(series["segment"] > 0))
        t = series["t"]
        near = np.abs(t - t[k]) <= 1.0
        cusp = float(np.abs(series["lat_err"][near]).max())
    return {"verdict": res.verdict.label, "status": res.status.value,
            "gear_changes": m["gear_changes"], "max_lateral_error_m": m["max_lateral_error_m"],
            "standstill_steer_rad": m["standstill_steer_rad"], "cusp_lateral_error_m": cusp,
            "failed": res.verdict.failed()}


def lost_piece(batch: list, reason: str):
    raise RuntimeError(f"a validation worker died: {reason}")
