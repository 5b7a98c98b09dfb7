"""Validation stages in MuJoCo and on other cars: the largest car (Fig. 17), the paper scenario
and the Apollo kit in physics, tyre-road friction, and the verdicts of every nominal run."""

from __future__ import annotations

import dataclasses
import math
import time

from parksuite.experiments import plots
from parksuite.experiments.validate.context import StageContext
from parksuite.models import Scenario, get_scenario
from parksuite.planner import plan, scan_start_range
from parksuite.sim import track
from parksuite.sim.physics.mujoco_plant import load_model
from parksuite.sim.physics.video import FPS
from parksuite.sim.request import TrackRequest

FRICTION_SWEEP = [1.0, 0.3, 0.1, 0.05, 0.02]  # tyre-road sliding friction, dimensionless


def stage_max_vehicle(ctx: StageContext) -> dict:
    sc = get_scenario("max-vehicle")
    pr = plan(sc, seed=ctx.seed)
    plots.plot_plan(pr, ctx.fig("fig17_max_vehicle.png"))
    out = {"plan": {"feasible": pr.feasible, "min_clearance_m": pr.clearance.min_clearance_m,
                    "nearest_obstacle": pr.clearance.nearest_obstacle}}
    for sim in ("kinematic", "mujoco"):
        out[sim] = track(TrackRequest(sc, "mpc", sim=sim, plan_result=pr)).to_dict()
    wider = dataclasses.replace(sc, vehicle=dataclasses.replace(sc.vehicle, width=1.94))
    out["wider_by_0.1m_plan_feasible"] = plan(wider, seed=ctx.seed,
                                               approach=False).feasible
    return out


# ------------------------------------------------------------------ MuJoCo
def _mujoco_runs(ctx: StageContext, sc: Scenario, video_name: str | None) -> dict:
    pr = ctx.paper_plan if sc.name == "paper" else plan(sc, seed=ctx.seed)
    out = {}
    for ctrl in ("mpc", "pp"):
        res = track(TrackRequest(sc, ctrl, sim="mujoco", plan_result=pr))  # headless: honest RTF
        out[ctrl] = res.to_dict()
        out[f"{ctrl}_kinematic"] = track(TrackRequest(sc, ctrl, plan_result=pr)).to_dict()
        if ctrl == "mpc":
            plots.plot_tracking(res, sc, ctx.fig(f"mujoco_{sc.name}_mpc.png"))
    if video_name and ctx.video:
        t0 = time.perf_counter()
        res = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=pr,
                    plant_options={"video": str(ctx.out / video_name), "camera": "top",
                                   "video_fps": ctx.fps()}))
        wall = time.perf_counter() - t0

        fps = ctx.fps() or FPS
        frames = math.floor((res.series["t"][-1] + 0.05) * fps) + 1
        out["video"] = {"path": video_name, "frames": frames, "fps": fps, "wall_s": wall,
                        "frames_per_s": frames / wall, "status": res.status.value}
    return out


def stage_mujoco(ctx: StageContext) -> dict:
    return _mujoco_runs(ctx, ctx.paper, "paper_mpc_top.mp4")


def stage_apollo_kit(ctx: StageContext) -> dict:
    sc = get_scenario("apollo-kit")
    pr = plan(sc, seed=ctx.seed)
    out = {"plan": {k: v for k, v in pr.to_dict().items() if k != "sa_history"},
           "vehicle": dataclasses.asdict(sc.vehicle),
           "start_range": scan_start_range(sc).to_dict()}
    out.update(_mujoco_runs(ctx, sc, "apollo_kit_mpc_top.mp4"))
    return out


def stage_friction(ctx: StageContext) -> dict:
    """MuJoCo robustness: tyre-road friction."""

    sc, pr = ctx.paper, ctx.paper_plan
    rows = []
    for mu in FRICTION_SWEEP:
        m = load_model(sc)
        for g in range(m.ngeom):
            if m.geom_contype[g] & 1:  # tyres and ground
                m.geom_friction[g][0] = mu
        row = {"friction": mu}
        for ctrl in ("mpc", "pp"):
            d = track(TrackRequest(sc, ctrl, sim="mujoco", plan_result=pr,
                      plant_options={"model": m})).to_dict()
            row[ctrl] = {k: d[k] for k in ("status", "max_lateral_error_m",
                                           "final_position_error_m", "max_slip_angle_rad")}
        rows.append(row)
    return {"rows": rows}


# ------------------------------------------------------------------ verdicts
def stage_verdicts(ctx: StageContext) -> dict:
    """The verdict of every nominal (ideal) run the stages above made."""
    rows = []
    for stage, keys in (("tracking", ("mpc", "pp")), ("mujoco", ("mpc", "pp")),
                        ("apollo_kit", ("mpc", "pp", "mpc_kinematic", "pp_kinematic")),
                        ("max_vehicle", ("kinematic", "mujoco"))):
        for k in keys:
            d = ctx.results.get(stage, {}).get(k)
            if not d or "verdict" not in d:
                continue
            rows.append({"run": f"{stage}/{k}", "scenario": d["scenario"],
                         "controller": d["controller"], "sim": d["sim"],
                         "status": d["status"], "verdict": d["verdict"],
                         "margin": d["margin"],
                         "failed": [c["name"] for c in d["criteria"]
                                    if c["required"] and not c["pass"]],
                         "shown_failing": [c["name"] for c in d["criteria"]
                                           if not c["required"] and not c["pass"]]})
    notes = {n: get_scenario(n).criteria.note for n in ("paper", "apollo-kit",
                                                         "max-vehicle")}
    return {"rows": rows, "notes": notes}
