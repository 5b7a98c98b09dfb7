"""Validation stage: rare failure probabilities beside the plain campaign's rate, and the worst
case found by falsification, with its video (``rare_video``, run last).

The probability model is the campaign stage's
(:mod:`parksuite.experiments.validate.stages_campaign`): ``apollo-kit-real`` (for the paper car
scaled by length), the actuation latency and the localisation noise uniform from zero to twice the
profile's, in MuJoCo. Subset simulation estimates the Apollo kit's failure probability with MPC and
the paper car's with pure pursuit (``LEVEL_SIZE`` runs per level, at most ``MAX_LEVELS`` levels past
the first); CMA-ES then searches the kit's box for its worst case within ``FALSIFY_RUNS`` runs, and
that run is replayed with a video. The budgets fit ``make run``; docs/campaigns.md gives the
full-size command.
"""

from __future__ import annotations

from pathlib import Path

from parksuite.experiments.campaign.replay import replay
from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.executors import LocalExecutor
from parksuite.experiments.rare import store as rare_store
from parksuite.experiments.validate.context import StageContext
from parksuite.experiments.validate.stages_campaign import real_model
from parksuite.sim.physics.video import FPS

LEVEL_SIZE = 50  # runs per subset level (quick: 10, a smoke test: one seed per level)
MAX_LEVELS = 2  # levels past the first (quick: 1)
FALSIFY_RUNS = 24  # CMA-ES runs, 6 per generation (quick: 12)
CASES = (("apollo-kit", "mpc"), ("paper", "pp"))


def spec_of(name: str, controller: str, seed: int) -> dict:
    """The campaign stage's probability model for ``name``, with one controller."""
    return {"name": f"{name}-rare", **real_model(name, seed), "controllers": [controller]}


def _run(out: Path, spec, controller: str, executor, **kw) -> dict:
    settings = {"controller": controller, **kw}
    return rare_store.estimate_in(out, spec, controller, executor, settings, force=True,
                                  **kw)[2]


def stage_rare(ctx: StageContext) -> dict:
    """Subset simulation for each case of ``CASES``, falsification of the first."""
    level = 10 if ctx.quick else LEVEL_SIZE
    levels = 1 if ctx.quick else MAX_LEVELS
    falsify_runs = 12 if ctx.quick else FALSIFY_RUNS
    out: dict = {"level_size": level, "max_levels": levels, "estimates": {}}
    executor = LocalExecutor()
    try:
        for name, controller in CASES:
            spec = spec_from_dict(spec_of(name, controller, ctx.seed))
            folder = Path("rare") / f"{name}-{controller}"
            res = _run(ctx.out / folder, spec, controller, executor, method="subset",
                       level_size=level, budget=level * (levels + 1))
            out["estimates"][f"{name}/{controller}"] = {"folder": str(folder), **res}
        name, controller = CASES[0]
        spec = spec_from_dict(spec_of(name, controller, ctx.seed))
        folder = Path("rare") / f"{name}-{controller}-falsify"
        res = _run(ctx.out / folder, spec, controller, executor, method="falsify",
                   level_size=6, budget=falsify_runs)
        out["falsify"] = {"folder": str(folder), **res}
    finally:
        executor.close()
    return out


def stage_rare_video(ctx: StageContext) -> dict:
    """The falsification's worst case replayed from its record in MuJoCo, rendered (with
    ``video``; else replayed alone). Last: a process that has rendered must not fork a pool."""
    fal = ctx.results["rare"]["falsify"]
    worst = fal["worst"][0]
    name = f"rare_worst_{CASES[0][0]}.mp4"
    video = ctx.out / name if ctx.video else None
    stored, run, _ = replay(ctx.out / fal["folder"], worst["index"],
                            video=str(video) if video else None, video_fps=ctx.fps())
    return {"index": worst["index"], "params": worst["params"],
            "tracking_margin": worst["tracking_margin"], "verdict": run.verdict.label,
            "same_as_record": run.verdict.label == stored["verdict"],
            "file": name if video else None, "fps": ctx.fps() or FPS,
            "duration_s": run.metrics["duration_s"]}
