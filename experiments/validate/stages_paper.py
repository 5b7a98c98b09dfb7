"""Validation stages of the paper's own results: the planner (sec. 3, Figs. 3-11), the vehicle
table re-derived, tracking (sec. 4, Table 2, Figs. 12-16), the steer-rate sweep, Fig. 5's start
errors, and the third tracker through the plugin interface."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from parksuite.control.mpc import nc_for
from parksuite.experiments import plots
from parksuite.experiments.tuning import table2, tune_ld, tune_np
from parksuite.experiments.validate.context import StageContext
from parksuite.models import get_scenario
from parksuite.models.paper_numbers import (
    FIG5_STARTS,
    PAPER,
    PAPER_GOAL,
    PAPER_LD_M,
    PAPER_NP,
    PAPER_W1,
)
from parksuite.planner import Quintic, plan, sample_path, scan_start_range
from parksuite.planner.paper.curves import curvature, fit_curves
from parksuite.planner.paper.objective import J1Objective
from parksuite.planner.paper.start_range import start_check
from parksuite.sim import track
from parksuite.sim.request import TrackRequest

W_MAX_SWEEP = [0.5, 0.75, 1.0, 1.5, 2.0]  # rad/s


START_ERRORS = {"+x": (0.1, 0.0), "-x": (-0.1, 0.0), "+y": (0.0, 0.1), "-y": (0.0, -0.1)}  # m


# the third tracker, loaded only through the controller plugin interface (the repository's copy)
STANLEY = "parksuite.examples.stanley:Stanley"  # the example plugin, loaded as module:ATTR


TRACKER_KEYS = ("status", "verdict", "margin", "max_lateral_error_m", "mean_lateral_error_m",
                "max_yaw_error_rad", "max_steer_error_rad", "final_position_error_m",
                "final_yaw_rad", "duration_s")


# ------------------------------------------------------------------ planner (sec. 3)
def stage_planner(ctx: StageContext) -> dict:
    sc, pr = ctx.paper, ctx.paper_plan
    vehicle = sc.vehicle
    q815 = Quintic.fit((8.15, 3.60), PAPER_GOAL)
    fig5, curves5 = {}, {}
    for st in FIG5_STARTS:
        f = Quintic.fit(st, PAPER_GOAL)
        x = np.linspace(PAPER_GOAL[0], st[0], 4001)
        _, d1, d2 = f.derivs(x)
        k = curvature(d1, d2)
        fig5[f"{st[0]:.2f},{st[1]:.2f}"] = {
            "kappa_max": float(np.abs(k).max()),
            "breaks_limit": bool(np.abs(k).max() > vehicle.kappa_limit)}
        curves5[f"quintic from {st}"] = (x, k)
    plots.plot_curvatures(curves5, vehicle.kappa_limit, "Fig. 5: quintic from nearby starts",
                          ctx.fig("fig05_quintic_starts.png"))
    x = np.linspace(PAPER_GOAL[0], sc.start[0], 4001)
    curves = {name: (x, curvature(*c.derivs(x)[1:])) for name, c in (
        ("quintic f", pr.quintic), ("sigmoid g", pr.sigmoid), ("hybrid h", pr.hybrid))}
    plots.plot_curvatures(curves, vehicle.kappa_limit,
                          "Figs. 4, 6, 9: curvature from (8.05, 3.60)",
                          ctx.fig("fig04_06_09_curvature.png"))
    plots.plot_plan(pr, ctx.fig("fig03_path.png"))
    obj = J1Objective(pr.quintic, pr.sigmoid, sc.start[0], sc.goal[0])
    w_grid = np.linspace(0.0, 1.0, 501)
    j_grid = np.array([obj.exact(w) for w in w_grid])
    plots.plot_sa(list(pr.sa.history), w_grid, j_grid, pr.w1, PAPER_W1, PAPER["J1"],
                  ctx.fig("fig08_sa_w1.png"))
    ranges = {"optimal_w1": scan_start_range(sc).to_dict(),
              f"paper_w1_{PAPER_W1}": scan_start_range(sc, w1=PAPER_W1).to_dict()}
    r = ranges["optimal_w1"]
    ends = {}
    for x1 in (r["min"], r["max"]):
        _, hybrid, kmax, clr = start_check(sc, x1, 3.60)
        ends[f"start x = {x1:.3f} m"] = (sample_path(hybrid, x1, sc.goal[0]), kmax,
                                         clr.min_clearance_m)
    plots.plot_start_range(sc, ends, ctx.fig("fig10_11_start_range.png"))
    d = pr.to_dict()
    d.pop("sa_history")
    return {
        "quintic_8.15": list(q815.coeffs),
        "sigmoid_8.05": list(pr.sigmoid.b),
        "fig5": fig5,
        "plan": d,
        "J1_at_paper_w1": float(obj.exact(PAPER_W1)),
        "sa_history": list(pr.sa.history),
        "start_range": ranges,
    }


# ------------------------------------------------------------------ vehicle table
def stage_vehicle(ctx: StageContext) -> dict:
    """Re-derive the inferred vehicle (docs/method.md) from the paper's own thresholds."""
    sc = ctx.paper
    v = sc.vehicle
    tan_d = math.tan(v.max_steer)
    k815 = ctx.results["planner"]["fig5"]["8.15,3.60"]["kappa_max"]
    k805 = ctx.results["planner"]["fig5"]["8.05,3.60"]["kappa_max"]
    out = {"wheelbase_interval_quintic_m": [tan_d / k805, tan_d / k815]}
    for label, w1 in (("optimal_w1", None), ("paper_w1", PAPER_W1)):
        f, g = fit_curves((8.01, 3.60), PAPER_GOAL)
        obj = J1Objective(f, g, 8.01, PAPER_GOAL[0])
        w = obj.minimise_exact()[0] if w1 is None else w1
        out[f"wheelbase_from_hybrid_limit_8.01_{label}_m"] = tan_d / obj.kappa_max(w)
    out["rear_overhang_m"] = PAPER_GOAL[0] - sc.margins.e1
    out["width_m"] = 2.0 * (sc.slot.depth - sc.margins.e2 - PAPER_GOAL[1])
    # front overhang at which the start 8.41 m just clears the front slot corner
    lo, hi = 0.3, 1.5
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        car = dataclasses.replace(v, front_overhang=mid)
        res = plan(dataclasses.replace(sc, vehicle=car, start_xy=(8.41, 3.60)), approach=False,
                   seed=ctx.seed)
        lo, hi = (mid, hi) if res.collision_free else (lo, mid)
    out["front_overhang_clearing_8.41_m"] = lo
    out["start_y_from_e3_m"] = sc.slot.depth + sc.margins.e3 + out["width_m"] / 2
    out["chosen"] = {"wheelbase": v.wheelbase, "front_overhang": v.front_overhang,
                     "rear_overhang": v.rear_overhang, "width": v.width,
                     "length": v.length}
    return out


# ------------------------------------------------------------------ tracking (sec. 4)
def stage_tracking(ctx: StageContext) -> dict:
    sc, pr = ctx.paper, ctx.paper_plan
    out: dict = {}
    if not ctx.quick:
        tn = tune_np(sc, seed=ctx.seed, plan_result=pr)
        tl = tune_ld(sc, seed=ctx.seed, plan_result=pr)
        out["tune_np"] = {**tn.to_dict(), "Nc": nc_for(int(tn.best))}
        out["tune_ld"] = tl.to_dict()
    out["table2"] = table2(sc, plan_result=pr)
    runs_np = {f"Np = {n}": track(TrackRequest(sc, "mpc", np_=n, plan_result=pr))
               for n in (25, 35, PAPER_NP, 55)}
    plots.plot_series(runs_np, "lat_err", "lateral error (mm)",
                      "Fig. 12: MPC lateral error for several Np", ctx.fig("fig12_np.png"),
                      scale=1e3)
    mpc = runs_np[f"Np = {PAPER_NP}"]
    pp = track(TrackRequest(sc, "pp", ld=PAPER_LD_M, plan_result=pr))
    runs = {f"MPC (Np {PAPER_NP})": mpc, f"PP (ld {PAPER_LD_M} m)": pp}
    plots.plot_series({"MPC": mpc}, "v", "speed (m/s)", "Fig. 13: PID speed tracking",
                      ctx.fig("fig13_speed.png"), reference=None)
    plots.plot_tracking(mpc, sc, ctx.fig("fig14a_mpc.png"))
    plots.plot_tracking(pp, sc, ctx.fig("fig14b_pp.png"))
    plots.plot_series(runs, "steer", "front-wheel angle (rad)", "Fig. 15b: front-wheel angle",
                      ctx.fig("fig15b_steer.png"), reference="steer_ref")
    plots.plot_series(runs, "lat_err", "lateral error (mm)", "Fig. 16a: lateral error",
                      ctx.fig("fig16a_lateral.png"), scale=1e3)
    plots.plot_series(runs, "steer_err", "front-wheel angle error (rad)",
                      "Fig. 16b: front-wheel angle error", ctx.fig("fig16b_steer_err.png"))
    plots.plot_series(runs, "yaw_err", "yaw error (rad)", "Fig. 16c: yaw error",
                      ctx.fig("fig16c_yaw.png"))
    out["mpc"] = mpc.to_dict()
    out["pp"] = pp.to_dict()
    # the path's curvature where the car starts, with its wheels straight
    k0 = pr.curves["hybrid"].kappa_start
    out["start_curvature"] = {"kappa": k0,
                              "delta_ref_rad": math.atan(sc.vehicle.wheelbase * k0)}
    if not ctx.quick:
        out["mpc_tuned"] = track(TrackRequest(sc, "mpc", np_=int(out["tune_np"]["best"]),
                                 plan_result=pr)).to_dict()
        out["pp_tuned"] = track(TrackRequest(sc, "pp", ld=out["tune_ld"]["best"],
                                plan_result=pr)).to_dict()
    return out


def stage_third_tracker(ctx: StageContext) -> dict:
    """The example plugin ``examples/stanley.py:Stanley`` beside MPC and PP: the paper
    scenario and the Apollo kit, kinematic and MuJoCo, the same plan for all three."""
    out: dict = {"spec": "examples/stanley.py:Stanley"}
    for name in ("paper", "apollo-kit"):
        sc = get_scenario(name)
        pr = ctx.paper_plan if name == "paper" else plan(sc, seed=ctx.seed)
        for sim in ("kinematic", "mujoco"):
            row = {}
            for key, ctrl in (("mpc", "mpc"), ("pp", "pp"), ("stanley", STANLEY)):
                d = track(TrackRequest(sc, ctrl, sim=sim, plan_result=pr)).to_dict()
                row[key] = {k: d.get(k) for k in TRACKER_KEYS}
            out[f"{name}/{sim}"] = row
    return out


def stage_steer_rate(ctx: StageContext) -> dict:
    """Sensitivity of the kinematic loop to the front-wheel rate limit w_max."""
    sc, pr = ctx.paper, ctx.paper_plan
    rows = []
    for w in W_MAX_SWEEP:
        car = dataclasses.replace(sc.vehicle, max_steer_rate=w)
        scw = dataclasses.replace(sc, vehicle=car)
        row = {"w_max_rad_s": w}
        for ctrl in ("mpc", "pp"):
            d = track(TrackRequest(scw, ctrl, plan_result=pr)).to_dict()
            row[ctrl] = {"status": d["status"], "max_lateral_error_m":
                         d["max_lateral_error_m"], "max_steer_error_rad":
                         d["max_steer_error_rad"]}
        rows.append(row)
    plots.plot_sweep(W_MAX_SWEEP, {c.upper(): [r[c]["max_lateral_error_m"] * 1e3
                                               for r in rows] for c in ("mpc", "pp")},
                     "w_max (rad/s)", "max lateral error (mm)",
                     "sensitivity to the steer-rate limit", ctx.fig("sweep_w_max.png"),
                     logy=True)
    return {"rows": rows}


def stage_start_errors(ctx: StageContext) -> dict:
    """Fig. 5's positioning errors (0.1 m each way) planned and tracked (MPC, kinematic)."""
    sc = ctx.paper
    rows = {}
    for label, (dx, dy) in START_ERRORS.items():
        s2 = sc.with_start((sc.start[0] + dx, sc.start[1] + dy))
        pr = plan(s2, seed=ctx.seed, approach=False)
        d = track(TrackRequest(s2, "mpc", plan_result=pr)).to_dict()
        rows[label] = {"start": list(s2.start), "feasible": pr.feasible,
                       "reason": pr.reason, "w1": pr.w1,
                       "kappa_max": pr.curves["hybrid"].kappa_max,
                       "status": d["status"],
                       "max_lateral_error_m": d["max_lateral_error_m"],
                       "final_position_error_m": d["final_position_error_m"]}
    return rows
