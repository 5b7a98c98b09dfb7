"""Work that ``validate``'s stages spread over every core: MuJoCo runs of the real-car stage in
chunks of seeds (with placeholders resolved once they finish), and the stops stage's cells."""

from __future__ import annotations

import dataclasses

import numpy as np

from models import get_scenario
from planner import plan
from sim import track


@dataclasses.dataclass(frozen=True)
class _Job:
    """A placeholder for the statistics of job ``index`` (filled in once all have run)."""

    index: int


def _resolve(tree, values: list):
    if isinstance(tree, _Job):
        return values[tree.index]
    if isinstance(tree, dict):
        return {k: _resolve(v, values) for k, v in tree.items()}
    return tree


def _job_runs(job: tuple) -> list[dict]:
    """One job's MuJoCo runs (in a worker process): scenario, profile, controller, seeds."""
    from experiments.campaign import _plan
    from sim.errors import profile_from_dict

    scenario, profile, ctrl, seeds, kw, plan_seed = job
    sc = get_scenario(scenario)
    pr = _plan(sc, plan_seed)
    errors = profile_from_dict({k: v for k, v in profile.items() if k != "name"},
                               name=profile["name"])
    return [track(sc, ctrl, sim="mujoco", plan_result=pr, errors=errors, seed=s,
                  **kw).to_dict() for s in seeds]


def _run_jobs(jobs: list[tuple], chunk: int = 6) -> list[list[dict]]:
    """Every job's runs, spread over the cores in chunks of seeds; in job and seed order."""
    from experiments.executors import LocalExecutor

    pieces = [(j, (sc, prof, ctrl, seeds[i:i + chunk], kw, ps))
              for j, (sc, prof, ctrl, seeds, kw, ps) in enumerate(jobs)
              for i in range(0, len(seeds), chunk)]
    done: dict[int, list[dict]] = {}
    with LocalExecutor() as ex:
        for res in ex.imap(_pieces, ([(k, piece)] for k, (_, piece) in enumerate(pieces)),
                           lost=_lost_piece):
            done.update(res)
    out: list[list[dict]] = [[] for _ in jobs]
    for k, (j, _) in enumerate(pieces):  # pieces are in seed order within a job
        out[j] += done[k]
    return out


def _pieces(batch: list[tuple[int, tuple]]) -> list[tuple[int, list[dict]]]:
    return [(k, _job_runs(piece)) for k, piece in batch]


def _stop_cells(batch: list[tuple]) -> list[dict]:
    """Plan and track (MPC, PP, MuJoCo) from each stop (x, y, gap, seed) of ``batch``."""
    from planner import PlannerError

    out = []
    for x, y, gap, seed in batch:
        sc = get_scenario("paper").with_start((x, y))
        cell: dict = {"x": x, "y": y, "gap_m": gap}
        try:
            pr = plan(sc, seed=seed)
        except PlannerError as exc:
            out.append({**cell, "feasible": False, "reason": str(exc)})
            continue
        cell.update(feasible=pr.feasible, reason=pr.reason, gear_changes_planned=pr.gear_changes,
                    segments=[s.direction for s in pr.path_segments],
                    manoeuvre=pr.approach.manoeuvre if pr.approach else "direct")
        if pr.feasible:
            for c in ("mpc", "pp"):
                res = track(sc, c, sim="mujoco", plan_result=pr, seed=seed)
                m, series = res.metrics, res.series
                cusp = None
                if "segment" in series:  # the error around the cusp: 1 s either side
                    k = int(np.argmax(series["segment"] > 0))
                    t = series["t"]
                    near = np.abs(t - t[k]) <= 1.0
                    cusp = float(np.abs(series["lat_err"][near]).max())
                cell[c] = {"verdict": res.verdict.to_dict()["verdict"], "status": res.status.value,
                           "gear_changes": m["gear_changes"],
                           "max_lateral_error_m": m["max_lateral_error_m"],
                           "standstill_steer_rad": m["standstill_steer_rad"],
                           "cusp_lateral_error_m": cusp,
                           "failed": [c_.name for c_ in res.verdict.criteria
                                      if c_.required and not c_.passed]}
        out.append(cell)
    return out


def _lost_piece(batch: list, reason: str):
    raise RuntimeError(f"a validation worker died: {reason}")
