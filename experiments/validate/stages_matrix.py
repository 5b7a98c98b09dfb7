"""The parking test matrix stage (the main job's matrix) and the video of the ISO 16787 slot."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from parksuite.experiments.executors import LocalExecutor
from parksuite.experiments.matrix import (
    Cell,
    MatrixSpec,
    cells_of,
    monotone_violations,
    run_cell,
    run_matrix,
    smallest_passing,
    write_matrix,
)
from parksuite.experiments.plots import plot_matrix
from parksuite.experiments.validate.context import StageContext
from parksuite.models import load_scenario


def stage_matrix(ctx: StageContext) -> dict:
    """The parking test matrix (slot length L + d down to L + 0.4 m, ISO depth) for the
    paper car and the Apollo kit with the paper's planner and the search, raw and
    smoothed; the ISO slot without a kerb; and the continuity comparison."""

    with LocalExecutor() as ex:
        return validation_matrix(ctx.out / "matrix", ctx.fig("matrix_iso.png"),
                                 executor=ex, seed=ctx.seed, quick=ctx.quick)


def stage_iso_video(ctx: StageContext) -> dict:
    """The paper car parking in the ISO 16787 slot (no kerb), smoothed search, MPC, in
    MuJoCo, rendered (with ``video``; else the run alone)."""

    name = "iso_search_mpc.mp4"
    rec = run_cell(iso_cell(ctx.seed), video=str(ctx.out / name) if ctx.video else None,
                   video_fps=ctx.fps(long=True))
    return {"file": name if ctx.video else None, "kerb": rec["kerb"],
            "verdict": rec["verdict"], "gear_changes": rec["gear_changes"],
            "planned": rec.get("planned"), "slot_length_m": rec["slot_length_m"],
            "max_lateral_error_m": rec.get("max_lateral_error_m")}


VALIDATE_VEHICLES = ("paper", "apollo-kit")
VALIDATE_PLANNERS = ("paper", "search-raw", "search")
CONTINUITY_KEYS = ("verdict", "gear_changes", "time_to_park_s", "max_lateral_error_m",
                   "mean_lateral_error_m", "max_steer_rate_rad_s", "standstill_steer_rad",
                   "min_clearance_m")


def continuity_cells(seed: int = 0) -> list[Cell]:
    """What curvature continuity buys: each car's own long slot (the built-in scenario, where
    the paper's planner parks), from the same start, with the paper's curve, the raw search
    and the smoothed search, in MuJoCo with MPC. Cells with the shape of :func:`run_cell`."""
    out = []
    for veh in VALIDATE_VEHICLES:
        base = load_scenario(veh)
        d = base.slot.length - base.vehicle.length
        for planner in VALIDATE_PLANNERS:
            out.append({"index": len(out), "vehicle": veh, "d_label": "own", "d_m": d,
                        "depth": "own", "kerb": "own", "gap_m": None, "side": "right",
                        "planner": planner, "controller": "mpc", "sim": "mujoco",
                        "seed": seed, "own_start": True})
    return out


def iso_cell(seed: int = 0) -> Cell:
    """The paper car's ISO 16787 slot without a kerb, smoothed search, MPC, MuJoCo: the cell
    of the main job's video."""
    return cells_of(MatrixSpec(vehicles=("paper",), planners=("search",), sim="mujoco",
                               depths=("iso",), gaps=(0,), sides=("right",),
                               kerbs=("without",), d_labels=("iso",), seed=seed))[0]


def validation_matrix(out: Path, fig: Path, *, executor, seed: int = 0,
                      quick: bool = False) -> dict:
    """The main job's matrix: the paper car and the Apollo kit in MuJoCo with MPC, the ISO
    depth, the first start gap, the right side, every d (``quick``: 2.7, iso and 0.8), with the
    scenario's kerb; the paper car's ISO slot again without a kerb (ISO 16787 tests both); and
    the continuity comparison on each car's own slot. Writes ``matrix.json`` and the figure."""
    spec = MatrixSpec(vehicles=VALIDATE_VEHICLES, planners=VALIDATE_PLANNERS,
                      controllers=("mpc",), sim="mujoco", depths=("iso",), gaps=(0,),
                      sides=("right",), kerbs=("own",), seed=seed,
                      d_labels=("2.7", "iso", "0.8") if quick else ())
    cells = cells_of(spec)
    extra = cells_of(dataclasses.replace(spec, vehicles=("paper",), kerbs=("without",),
                                         d_labels=("iso",)))
    cont = continuity_cells(seed)
    todo = cells + extra + cont
    for k, c in enumerate(todo):
        c["index"] = k
    recs = run_matrix(todo, executor=executor)["cells"]  # in index order
    main = recs[:len(cells)]
    result = {"cells": main, "smallest_passing_d_m": smallest_passing(main),
              "monotone_violations": monotone_violations(main),
              "iso_without_kerb": recs[len(cells):len(cells) + len(extra)],
              "continuity": recs[len(cells) + len(extra):]}
    write_matrix(result, out)
    plot_matrix(main, fig)
    return result
