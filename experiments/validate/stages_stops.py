"""Parking from wherever the car stopped: the stops grid (MuJoCo, MPC and PP) and the video of
the stop beside the car behind the slot."""

from __future__ import annotations

import numpy as np

from parksuite.experiments import plots
from parksuite.experiments.executors import LocalExecutor
from parksuite.experiments.validate.context import StageContext
from parksuite.experiments.validate.jobs import StopJob, lost_piece, stop_cells
from parksuite.models import get_scenario
from parksuite.planner import scan_start_range
from parksuite.sim import VerdictLabel, track
from parksuite.sim.request import TrackRequest

STOP_XS = 12  # stop positions along the lane per lateral gap in the stops stage


def stage_stops(ctx: StageContext) -> dict:
    """Parking from wherever the car stopped: a grid of stops along the lane (rear axle
    from beside the middle of the car behind the slot to 10 m past the slot, lateral gaps
    of 0.5, 1.0 and 1.5 m between the car's side and the parked row), each planned (with
    the approach where needed) and tracked with MPC and PP in MuJoCo."""

    sc = ctx.paper
    xs = np.linspace(-sc.slot.neighbour_length / 2, sc.slot.length + 10.0,
                     4 if ctx.quick else STOP_XS).tolist()
    gaps = [0.5, 1.0, 1.5]
    jobs = [StopJob(x, sc.slot.depth + g + sc.vehicle.width / 2, g, ctx.seed)
            for g in gaps for x in xs]
    with LocalExecutor() as ex:
        cells = [c for res in ex.imap(stop_cells, ([j] for j in jobs), lost=lost_piece)
                 for c in res]
    cells.sort(key=lambda c: (c["gap_m"], c["x"]))
    window = scan_start_range(sc)
    out: dict = {"x": xs, "gaps_m": gaps, "cells": cells,
                 "window": [window.min, window.max], "window_y": window.start_y}
    for c in ("mpc", "pp"):
        runs = [cell[c] for cell in cells if c in cell]
        out[c] = {"planned": sum(cell["feasible"] for cell in cells), "stops": len(cells),
                  "passed": sum(r["verdict"] == VerdictLabel.PASS for r in runs),
                  "max_lateral_error_p50_m": float(np.median(
                      [r["max_lateral_error_m"] for r in runs])) if runs else None,
                  "max_lateral_error_max_m": max((r["max_lateral_error_m"] for r in runs),
                                                 default=None),
                  "cusp_lateral_error_max_m": max(
                      (r["cusp_lateral_error_m"] for r in runs
                       if r["cusp_lateral_error_m"] is not None), default=None),
                  "standstill_steer_max_rad": max(
                      (r["standstill_steer_rad"] for r in runs), default=None)}
    plots.plot_stop_map(out, ctx.fig("stops_paper.png"))
    if ctx.results.get("behind_video"):
        out["video"] = ctx.results["behind_video"]
    return out


def stage_behind_video(ctx: StageContext) -> dict:
    """``paper-behind`` (stopped beside the car behind the slot) parked with MPC in MuJoCo
    and rendered (the stops section's video; run in a lane, see :attr:`LANES`)."""
    if not ctx.video:
        return {}
    name = "paper_behind_mpc.mp4"
    res = track(TrackRequest(get_scenario("paper-behind"), "mpc", sim="mujoco", seed=ctx.seed,
                plant_options={"video": str(ctx.out / name),
                               "video_fps": ctx.fps(long=True)}))
    return {"file": name, "verdict": res.verdict.label,
            "gear_changes": res.metrics["gear_changes"]}
