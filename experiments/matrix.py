"""The parking test matrix: slot length, depth, start gap and side of the road, for each car,
planner and controller; and the smallest slot each combination parks in.

Axes (``parksuite matrix``):

- slot length L + d, d in ``D_PAPER_M`` for cars of 4 to 6 m (2.7 m is the paper's slot; "iso"
  is ISO 16787's 0.25 L); for a smaller car (the Apollo kit) each d scaled by L / 4.30 m, the
  same ratios of the car's length;
- slot depth: ISO 16787's W + 0.2 m (``iso``) or the scenario's own (``own``);
- start gap to the parked row (the car's side to the neighbours' lane-side line): 0.5, 1.0 and
  1.5 m for the paper car, scaled by L / 4.30 m for a smaller one; the start x is the
  gear-changes issue's rule (``Scenario.family_start``: the rear end ``e1`` ahead of the slot's
  front line);
- side: ``right`` (the slot on the car's right) or ``left`` (the mirror image);
- kerb: the scenario's own, or with or without one (ISO 16787 tests both; without a kerb the
  lateral criterion measures to the neighbours' side line).

The goal is the scenario's rule for the slot (``Scenario.goal_source``): the margins where they
fit, else the kerb-gap rule; where the goal comes from the kerb-gap rule the kerb-gap criteria
are required. A cell passes when its verdict passes (every required criterion, which includes at
most 8 gear changes). ``smallest_passing_d_m`` per car, planner and controller is the smallest d
at which every cell of that d passes (null when none does).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import NotRequired, TypedDict

import numpy as np

from parksuite.experiments.campaign.records import RecordStatus
from parksuite.experiments.io import write_json
from parksuite.models import Scenario, load_scenario
from parksuite.models.criteria import MAX_GEAR_CHANGES
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.planners import plan_with
from parksuite.planner.search.exit_first import ExitConfig
from parksuite.planner.search.reversed_trials import reversed_trials
from parksuite.sim import VerdictLabel
from parksuite.sim.batch import BATCH_CARS
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import track_many

D_PAPER_M: tuple[float | str, ...] = (2.7, 1.5, "iso", 1.2, 1.0, 0.8, 0.7, 0.6, 0.5, 0.4)
GAPS_PAPER_M = (0.5, 1.0, 1.5)
ISO_DEPTH_EXTRA_M = 0.2  # ISO 16787: slot depth W + 0.2 m
ISO_LENGTH_SHARE = 0.25  # ISO 16787: slot length L + 0.25 L for 4 m < L < 6 m


def d_values(vehicle_length_m: float) -> list[tuple[str, float]]:
    """(label, d in m) of the slot-length axis for a car of this length."""
    small = vehicle_length_m < 4.0
    out = []
    for d in D_PAPER_M:
        if d == "iso":
            out.append(("iso", ISO_LENGTH_SHARE * vehicle_length_m))
        else:
            out.append((f"{d:g}", float(d) * (length_scale(vehicle_length_m) if small else 1.0)))
    return out


def gap_values(vehicle_length_m: float) -> list[float]:
    k = length_scale(vehicle_length_m) if vehicle_length_m < 4.0 else 1.0
    return [g * k for g in GAPS_PAPER_M]


KERBS = ("own", "with", "without")


class Cell(TypedDict):
    """One cell of the matrix: what to plan and track (crosses to the workers)."""

    index: int
    vehicle: str  # built-in name or TOML file
    d_label: str
    d_m: float  # slot length beyond the car's, m
    depth: str  # iso | own
    kerb: str  # of KERBS
    gap_m: float | None  # start gap to the parked row, m (None with own_start)
    side: str  # right | left
    planner: str
    controller: str
    sim: str
    seed: int
    own_start: NotRequired[bool]  # the built-in scenario as it is (the continuity cells)
    video: NotRequired[str]  # FILE.mp4 to render the run to


class CellRecord(Cell, total=False):
    """A cell's result (``matrix.json``): the cell, the geometry, the plan and the run."""

    planned: bool | None  # None: the cell raised or its worker was lost
    status: str  # a campaign RecordStatus value
    reason: str | None
    verdict: str  # a VerdictLabel value
    passed: bool
    gear_changes: float | None
    max_lateral_error_m: float | None
    trials_gear_changes: int | None  # the reversed-trials construction's (None: it cannot)
    trials_reason: str
    beyond_trials: bool  # the planner needs more than the construction, or finds nothing


def cell_scenario(base: Scenario, d_m: float, depth: str, gap_m: float, side: str,
                  kerb: str = "own") -> Scenario:
    """The scenario of one cell: ``base`` with the slot L + d long, ``depth`` (``iso`` or
    ``own``), the start ``gap_m`` beyond the parked row, on ``side``, with the scenario's own
    kerb or ``with`` / ``without`` one (ISO 16787 tests both)."""
    v = base.vehicle
    slot = dataclasses.replace(
        base.slot, length=v.length + d_m,
        depth=v.width + ISO_DEPTH_EXTRA_M if depth == "iso" else base.slot.depth,
        kerb=base.slot.kerb if kerb == "own" else kerb == "with")
    sc = dataclasses.replace(base, slot=slot, start_xy=None, goal_xy=None, start_yaw=0.0,
                             side=side)
    x1 = sc.family_start[0]
    sc = dataclasses.replace(sc, start_xy=(x1, slot.depth + gap_m + v.width / 2))
    if sc.goal_source == "kerb_gap":
        sc = dataclasses.replace(sc, criteria=dataclasses.replace(sc.criteria, kerb_gap=True))
    return sc


@dataclass(frozen=True)
class MatrixSpec:
    """What ``parksuite matrix`` runs."""

    vehicles: tuple[str, ...] = ("paper",)  # built-in names or TOML files
    planners: tuple[str, ...] = ("paper", "search")
    controllers: tuple[str, ...] = ("mpc",)
    sim: str = "kinematic"
    depths: tuple[str, ...] = ("iso", "own")
    gaps: tuple[int, ...] = (0, 1, 2)  # indices into gap_values
    sides: tuple[str, ...] = ("right", "left")
    d_labels: tuple[str, ...] = ()  # empty: every d
    kerbs: tuple[str, ...] = ("own",)  # of KERBS
    seed: int = 0


def cells_of(spec: MatrixSpec) -> list[Cell]:
    """Every cell of the matrix, in a fixed order, with its index."""
    cells = []
    for veh in spec.vehicles:
        base = load_scenario(veh)
        length = base.vehicle.length
        gaps = gap_values(length)
        for label, d in d_values(length):
            if spec.d_labels and label not in spec.d_labels:
                continue
            for depth, kerb, gi, side, planner, ctrl in itertools.product(
                    spec.depths, spec.kerbs, spec.gaps, spec.sides, spec.planners,
                    spec.controllers):
                cells.append({
                    "index": len(cells), "vehicle": veh, "d_label": label, "d_m": d,
                    "depth": depth, "kerb": kerb, "gap_m": gaps[gi], "side": side,
                    "planner": planner, "controller": ctrl, "sim": spec.sim,
                    "seed": spec.seed})
    return cells


def geometry_batches(cells: list[Cell]) -> list[list[Cell]]:
    """The cells grouped by slot and start (every planner and controller of one geometry in
    one batch, so that ``search`` and ``search-raw`` share one search in the worker)."""
    groups: dict[tuple, list[dict]] = {}
    for c in cells:
        key = (c["vehicle"], c["d_label"], c["depth"], c["kerb"], c["gap_m"], c["side"])
        groups.setdefault(key, []).append(c)
    return list(groups.values())


def _steer_rate_peak(series: dict) -> float:
    t, st = series["t"], series["steer"]
    if t.size < 2:
        return math.nan
    return float(np.max(np.abs(np.diff(st)) / np.maximum(np.diff(t), 1e-9)))


@functools.lru_cache(maxsize=64)
def trials_count(geometry: Scenario) -> tuple[int | None, str]:
    """The reversed-trials construction's gear changes for one slot geometry (a scenario
    without its start: the cells of one d, depth and kerb share it), and why it cannot."""
    margin = ExitConfig().for_vehicle(geometry.vehicle.length).margin_m  # the planners' rule
    t = reversed_trials(geometry, margin_m=margin)
    return t.gear_changes, t.reason


def run_cell(cell: Cell, *, video: str | None = None, video_fps: float | None = None
             ) -> CellRecord:
    """Plan and track one cell: its record (JSON-safe)."""
    given = {k: v for k, v in (("video", video), ("video_fps", video_fps)) if v is not None}
    return run_cells([{**cell, **given}])[0]


def _planned_cell(cell: Cell) -> tuple[dict, TrackRequest | None, float]:
    """A cell planned: its record so far, the request to track it (None where nothing was
    planned: the record is whole) and the time it started (s, ``perf_counter``)."""
    t0 = time.perf_counter()
    base = load_scenario(cell["vehicle"])
    sc = base if cell.get("own_start") else cell_scenario(
        base, cell["d_m"], cell["depth"], cell["gap_m"], cell["side"], cell["kerb"])
    out = {**{k: v for k, v in cell.items() if k != "video_fps"},  # an argument, not a field
           "vehicle_length_m": sc.vehicle.length,
           "slot_length_m": sc.slot.length, "slot_depth_m": sc.slot.depth,
           "has_kerb": sc.slot.kerb, "start": list(sc.start), "goal": list(sc.goal),
           "goal_source": sc.goal_source}
    if sc.layout == "slot":  # the count a planner is measured against (feasible, not a bound)
        out["trials_gear_changes"], out["trials_reason"] = trials_count(
            dataclasses.replace(sc.canonical, start_xy=None, start_yaw=0.0))
    tp = time.perf_counter()
    try:
        plan = plan_with(sc, cell["planner"], seed=cell["seed"])
    except Exception as exc:  # noqa: BLE001 - no plan is a result
        plan, why = None, f"{type(exc).__name__}: {exc}"
    out["plan_time_s"] = time.perf_counter() - tp
    if plan is None or not plan.path_segments or not plan.feasible:
        reason = why if plan is None else plan.reason
        out.update(planned=False, planned_by=None if plan is None else plan.planner,
                   status=RecordStatus.NO_PLAN, reason=reason, verdict=VerdictLabel.FAIL,
                   passed=False,
                   criteria=[], gear_changes=None, time_to_park_s=None,
                   max_lateral_error_m=None, mean_lateral_error_m=None,
                   min_clearance_m=None, wall_s=time.perf_counter() - t0,
                   beyond_trials=out.get("trials_gear_changes") is not None)
        if plan is not None and hasattr(plan, "search"):
            out["expansions"] = plan.search.expansions
        return out, None, t0
    out.update(planned=True, planned_by=plan.planner, plan_gear_changes=plan.gear_changes,
               plan_kappa_max=plan.kappa_max,
               smoothing=list(getattr(plan, "smoothing", ())) or None,
               expansions=plan.search.expansions if hasattr(plan, "search") else None)
    video = cell.get("video")
    # the plant's seed as without a video
    options = {"video": video, "video_fps": cell.get("video_fps")} if video else None
    return out, TrackRequest(sc, cell["controller"], sim=cell["sim"], plan_result=plan,
                             seed=cell["seed"], plant_options=options), t0


def _tracked_cell(out: dict, plan, res, t0: float) -> CellRecord:
    """The record of a planned cell from its plan and its run's result."""
    m = res.metrics
    v = res.verdict
    out.update(
        status=res.status.value, reason=res.reason, verdict=v.label, passed=v.passed,
        margin=v.margin, criteria=[c.to_dict() for c in v.criteria],
        gear_changes=m.get("gear_changes"), time_to_park_s=m.get("duration_s"),
        max_lateral_error_m=m.get("max_lateral_error_m"),
        mean_lateral_error_m=m.get("mean_lateral_error_m"),
        min_clearance_m=m.get("min_clearance_swept_m"),
        max_steer_rate_rad_s=_steer_rate_peak(res.series),
        standstill_steer_rad=m.get("standstill_steer_rad"),
        video=res.info.get("video"), wall_s=time.perf_counter() - t0)
    # flagged: the planner needs more moves than the construction, or nothing where it works
    trials = out.get("trials_gear_changes")
    out["beyond_trials"] = trials is not None and (plan.gear_changes or 0) > trials
    return out


def run_cells(cells: list[Cell], batch: int = BATCH_CARS) -> list[CellRecord]:
    """Run ``cells`` in this process (the executors' unit of work), ``batch`` cars stepping
    together (:func:`parksuite.sim.runner.track_many`); a cell that raises is a failed record
    with the reason."""
    out: list[CellRecord | None] = [None] * len(cells)
    planned: list[tuple[int, dict, TrackRequest, float]] = []

    def requests():  # each cell planned as its car joins the batch
        for i, cell in enumerate(cells):
            try:
                rec, rq, t0 = _planned_cell(cell)
            except Exception as exc:  # noqa: BLE001 - a crashing cell is data
                out[i] = _failed_cell(cell, exc)
                continue
            if rq is None:
                out[i] = rec
                continue
            planned.append((i, rec, rq, t0))
            yield rq

    for k, res in track_many(requests(), batch=batch):
        i, rec, rq, t0 = planned[k]
        if isinstance(res, Exception):
            out[i] = _failed_cell(cells[i], res)
            continue
        try:
            out[i] = _tracked_cell(rec, rq.plan_result, res, t0)
        except Exception as exc:  # noqa: BLE001 - a crashing cell is data
            out[i] = _failed_cell(cells[i], exc)
    return out  # type: ignore[return-value]


def _failed_cell(cell: Cell, exc: Exception) -> CellRecord:
    return {**cell, "planned": None, "status": RecordStatus.ERROR, "passed": False,
            "verdict": VerdictLabel.FAIL, "reason": f"{type(exc).__name__}: {exc}",
            "criteria": []}


def lost_cells(cells: list[Cell], reason: str) -> list[CellRecord]:
    return [{**c, "planned": None, "status": RecordStatus.LOST, "passed": False,
             "verdict": VerdictLabel.FAIL,
             "reason": reason, "criteria": []} for c in cells]


def combo_key(cell: dict) -> str:
    """``VEHICLE/PLANNER/CONTROLLER`` (a vehicle file by its stem)."""
    veh = cell["vehicle"]
    veh = Path(veh).stem if veh.endswith(".toml") else veh
    return f"{veh}/{cell['planner']}/{cell['controller']}"


def smallest_passing(cells: Iterable[dict]) -> dict[str, float | None]:
    """Per car/planner/controller: the smallest d at which every cell passes, m (or None)."""
    by: dict[str, dict[float, list[bool]]] = {}
    for c in cells:
        by.setdefault(combo_key(c), {}).setdefault(round(c["d_m"], 9), []).append(
            bool(c["passed"]) and (c.get("gear_changes") or 0) <= MAX_GEAR_CHANGES)
    out: dict[str, float | None] = {}
    for key, per_d in by.items():
        ok = [d for d, passes in per_d.items() if all(passes)]
        out[key] = min(ok) if ok else None
    return out


def monotone_violations(cells: Iterable[dict]) -> list[str]:
    """Where a longer slot of the same geometry (car, planner, controller, depth, kerb, gap,
    side) fails although a shorter one passes: each as one line."""
    groups: dict[tuple, list[dict]] = {}
    for c in cells:
        key = (c["vehicle"], c["planner"], c["controller"], c["depth"], c["kerb"],
               c["gap_m"], c["side"])
        groups.setdefault(key, []).append(c)
    out = []
    for key, cs in groups.items():
        cs = sorted(cs, key=lambda c: c["d_m"])
        for i, short in enumerate(cs):
            if not short["passed"]:
                continue
            for long in cs[i + 1:]:
                if not long["passed"]:
                    out.append(f"{'/'.join(map(str, key))}: d {short['d_m']:.3f} m passes, "
                               f"d {long['d_m']:.3f} m fails")
    return out


def run_matrix(cells: list[Cell], *, executor=None,
               on_cell: Callable[[dict], None] | None = None, batch: int = BATCH_CARS) -> dict:
    """Every cell (on ``executor``, its workers stepping ``executor.batch`` cars together;
    else here, ``batch`` together), in index order:
    ``{cells, smallest_passing_d_m, monotone_violations}``."""
    records: list[dict] = []
    if executor is None:
        for group in geometry_batches(cells):
            for rec in run_cells(group, batch):
                records.append(rec)
                if on_cell:
                    on_cell(rec)
    else:
        run = functools.partial(run_cells, batch=executor.batch)
        for batch in executor.imap(run, geometry_batches(cells), lost=lost_cells):
            for rec in batch:
                records.append(rec)
                if on_cell:
                    on_cell(rec)
    records.sort(key=lambda r: r["index"])
    return {"cells": records, "smallest_passing_d_m": smallest_passing(records),
            "monotone_violations": monotone_violations(records)}


def write_matrix(result: dict, out: str | Path) -> Path:
    """``matrix.json`` in ``out``, written atomically."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return write_json(out / "matrix.json", result)
