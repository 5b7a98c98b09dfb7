"""The parking test matrix stage and the video of the ISO 16787 slot."""

from __future__ import annotations

from parksuite.experiments.executors import LocalExecutor
from parksuite.experiments.matrix import iso_cell, run_cell, validation_matrix
from parksuite.experiments.validate.context import StageContext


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
