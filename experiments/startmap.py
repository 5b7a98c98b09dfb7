"""The feasible-start map: the planner's verdict (and, optionally, the closed loop's) over a grid
of start poses; the two-dimensional form of the paper's Figs. 10-11 (which scan start x at the
nominal y).

Each cell is a start (x, y) in the lane, and a start yaw offset: the planner's path always
leaves parallel to the kerb (its ends have zero slope), so the yaw only changes the tracked run
(the car starts turned by it). A cell's planner outcome is ``feasible``, ``curvature`` (the
hybrid path's peak curvature exceeds the car's), ``collision`` (the swept outline meets a
neighbour or the kerb), ``both``, ``no_curve`` (no sigmoid joins the ends) or ``invalid`` (the
start is not a legal start: inside the slot, or behind the goal). With tracking, each feasible
cell is also run in closed loop and judged (``pass`` / ``fail``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parksuite.experiments import plots
from parksuite.experiments.campaign.records import RecordStatus
from parksuite.experiments.executors import Executor, LocalExecutor
from parksuite.experiments.io import write_json
from parksuite.models import Scenario, ScenarioError, load_scenario
from parksuite.planner import PlannerError, StartOutcome, plan, start_cell
from parksuite.sim import VerdictLabel
from parksuite.sim.batch import BATCH_CARS
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import track_many

OUTCOMES = tuple(StartOutcome)
MAX_MAP_CELLS = 1_000_000  # cells a map may have (each a plan: 0.01-1 s)


@dataclass(frozen=True)
class Axis:
    """``A:B:N``: N evenly spaced values from A to B, ends included."""

    low: float
    high: float
    n: int

    @property
    def values(self) -> list[float]:
        return np.linspace(self.low, self.high, self.n).tolist() if self.n > 1 else [self.low]


def default_axes(sc: Scenario) -> tuple[Axis, Axis]:
    """The region of :func:`parksuite.planner.scan_start_range` in x, and the first two car widths
    of the lane beside the slot in y."""
    x_goal, length = sc.goal[0], sc.slot.length
    w, depth = sc.vehicle.width, sc.slot.depth
    return (Axis(x_goal + 0.5 * length, x_goal + 2.0 * length, 31),
            Axis(depth + 0.5 * w + 0.05 * w, depth + 2.0 * w, 13))


@dataclass(frozen=True)
class MapPoint:
    """One cell to evaluate: a start (x, y), m, and a start yaw offset, rad."""

    index: int
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class MapContext:
    """What every cell of one map shares."""

    scenario: str
    track: bool = False
    controller: str = "mpc"
    sim: str = "kinematic"
    seed: int = 0
    step_budget_s: float | None = None  # wall time a controller step may take, s


def map_batch(ctx: MapContext, cells: list[MapPoint], batch: int = BATCH_CARS) -> list[dict]:
    """Evaluate ``cells`` (a unit of executor work), ``batch`` cars stepping together
    (:func:`parksuite.sim.runner.track_many`)."""
    sc = _scenario(ctx.scenario)
    out, tracked = [], []
    for p in cells:
        idx, x, y, yaw = p.index, p.x, p.y, p.yaw
        cell = {"index": idx, "x": x, "y": y, "yaw": yaw}
        out.append(cell)
        try:
            at = sc.with_start((x, y))
        except ScenarioError as exc:
            cell.update(outcome=StartOutcome.INVALID, reason=str(exc))
            continue
        c = start_cell(at, x, y)
        cell.update(outcome=c.outcome, kappa_max=c.kappa_max, clearance_m=c.clearance_m)
        if ctx.track and c.outcome is StartOutcome.FEASIBLE:
            tracked.append((cell, at))

    def request(at: Scenario, yaw: float):  # planned as its car joins the batch
        return lambda: TrackRequest(at, ctx.controller, sim=ctx.sim,
                                    plan_result=plan(at, seed=ctx.seed), seed=ctx.seed,
                                    start_offset=(0.0, 0.0, yaw),
                                    step_budget_s=ctx.step_budget_s)

    for k, res in track_many([request(at, cell["yaw"]) for cell, at in tracked], batch=batch):
        cell = tracked[k][0]
        if isinstance(res, PlannerError):
            cell.update(verdict=VerdictLabel.FAIL, status=RecordStatus.NO_PLAN, reason=str(res))
        elif isinstance(res, Exception):
            raise res
        else:
            cell.update(verdict=res.verdict.label, status=res.status.value,
                        margin=res.verdict.margin)
    return out


@functools.lru_cache(maxsize=4)
def _scenario(spec: str) -> Scenario:
    return load_scenario(spec)


def _lost(cells: list[MapPoint], reason: str) -> list[dict]:
    return [{"index": c.index, "x": c.x, "y": c.y, "yaw": c.yaw,
             "outcome": StartOutcome.INVALID, "reason": reason} for c in cells]


def start_map(scenario: str, xs: Axis, ys: Axis, yaws: Axis | None = None, *,
              track: bool = False, controller: str = "mpc", sim: str = "kinematic",
              seed: int = 0, executor: Executor | None = None,
              step_budget_s: float | None = None,
              on_cells: Callable[[int], None] | None = None) -> dict:
    """The map as a dict: axes, and per cell its outcome (and verdict with ``track``);
    ``on_cells(n)`` after each batch of n cells (for progress)."""
    sc = load_scenario(scenario)
    n_cells = xs.n * ys.n * (yaws.n if yaws else 1)
    if n_cells > MAX_MAP_CELLS:
        raise ValueError(f"xs, ys, yaws: {n_cells:,} cells is over the limit of "
                         f"{MAX_MAP_CELLS:,}")
    yaw_vals = yaws.values if yaws else [0.0]
    cells = [MapPoint(k, x, y, yaw) for k, (yaw, y, x) in enumerate(
        (yaw, y, x) for yaw in yaw_vals for y in ys.values for x in xs.values)]
    ctx = MapContext(scenario, track, controller, sim, seed, step_budget_s)
    own = executor is None
    executor = executor or LocalExecutor()
    size = max(1, executor.batch, math.ceil(len(cells) / (4 * executor.workers)))
    try:
        results = []
        for batch in executor.imap(functools.partial(map_batch, ctx, batch=executor.batch),
                                   (cells[i:i + size] for i in range(0, len(cells), size)),
                                   lost=_lost):
            results += batch
            if on_cells:
                on_cells(len(batch))
    finally:
        if own:
            executor.close()
    results.sort(key=lambda r: r["index"])
    counts = {o: sum(r["outcome"] == o for r in results) for o in OUTCOMES}
    out = {"scenario": sc.name, "x": xs.values, "y": ys.values, "yaw": yaw_vals,
           "nominal_start": list(sc.start), "counts": counts, "cells": results}
    if track:
        tracked = [r for r in results if "verdict" in r]
        out["tracked"] = {"runs": len(tracked),
                          "passed": sum(r["verdict"] == VerdictLabel.PASS for r in tracked),
                          "controller": controller, "sim": sim}
    return out


def write_map(result: dict, out: str | Path) -> dict[str, str]:
    """``map.json`` and one heatmap PNG per yaw in the folder ``out``."""
    out = Path(out)
    paths = {"json": str(write_json(out / "map.json", result))}
    for j, yaw in enumerate(result["yaw"]):
        name = "map.png" if len(result["yaw"]) == 1 else f"map_yaw{j}.png"
        paths[f"png_{j}"] = str(plots.plot_start_map(result, yaw, out / name))
    return paths
