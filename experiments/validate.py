"""The full validation run (``parksuite validate``, ``make run``): every figure and table of the
paper reproduced beside the paper's numbers, the vehicle table re-derived, the Apollo-kit
scenario in MuJoCo, robustness sweeps, and a Markdown report.

Stages run in order; after each one ``results.json`` is rewritten atomically, so an interrupted
run keeps what it finished. Figures go to ``figures/`` beside it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from experiments import plots
from experiments.io import write_atomic, write_json
from experiments.report import PAPER, render_report
from experiments.stages import AFTER, LANES, NEEDS, STAGES, select_stages
from experiments.tuning import table2, tune_ld, tune_np
from experiments.validate_jobs import _Job, _lost_piece, _resolve, _run_jobs, _stop_cells
from models import Scenario, get_scenario
from planner import Quintic, plan, sample_path, scan_start_range
from planner.curves import curvature
from planner.plan import J1Objective, fit_curves, start_check
from sim import track
from sim.errors import Actuation, Localisation, Odometry, StartErrors, load_profile

PAPER_GOAL = (1.20, 1.48)  # m
FIG5_STARTS = [(8.05, 3.60), (8.15, 3.60), (8.15, 3.70), (8.25, 3.60), (8.15, 3.50)]  # m
W_MAX_SWEEP = [0.5, 0.75, 1.0, 1.5, 2.0]  # rad/s
START_ERRORS = {"+x": (0.1, 0.0), "-x": (-0.1, 0.0), "+y": (0.0, 0.1), "-y": (0.0, -0.1)}  # m
FRICTION_SWEEP = [1.0, 0.3, 0.1, 0.05, 0.02]  # tyre-road sliding friction, dimensionless
PAPER_W1 = PAPER["w1"]
REAL_CAR_SEEDS = 30  # runs per controller under apollo-kit-real
CAMPAIGN_RUNS = 200  # parameter samples per scenario in the campaign stage (each controller)
# the third tracker, loaded only through the controller plugin interface (the repository's copy)
STANLEY = str(Path(__file__).resolve().parent.parent / "examples" / "stanley.py") + ":Stanley"
TRACKER_KEYS = ("status", "verdict", "margin", "max_lateral_error_m", "mean_lateral_error_m",
                "max_yaw_error_rad", "max_steer_error_rad", "final_position_error_m",
                "final_yaw_rad", "duration_s")
SOURCE_SEEDS = 8  # runs per error source alone (MPC) in the breakdown
STOP_XS = 12  # stop positions along the lane per lateral gap in the stops stage
QUICK_VIDEO_FPS = 5.0  # frames/s of every video of a quick run (a smoke test of the videos)
VIDEO_FPS_LONG = 10.0  # frames/s of the videos of manoeuvres with cusps (18-25 s of simulated
#                        time; a frame costs ~40 ms to render on the CPU)


def _lane(batch: list[tuple]) -> list[tuple[str, dict | None, float | str]]:
    """Run one lane of stages in this (worker) process, for :meth:`Validation.run`. A stage
    that raises ends the lane: its entry is (name, None, the error), the stages before it are
    kept."""
    out: list[tuple[str, dict | None, float | str]] = []
    for folder, seed, quick, video, names in batch:
        val = Validation(folder, seed=seed, quick=quick, video=video)
        for name in names:
            try:
                out += val.run_stages((name,))
            except Exception as exc:  # noqa: BLE001 - reported by the driver after saving
                out.append((name, None, f"{type(exc).__name__}: {exc}"))
                break
    return out


class Validation:
    """Runs the stages and keeps their results."""

    def __init__(self, out: str | Path, *, seed: int = 0, quick: bool = False,
                 video: bool = True, log: Callable[[str], None] | None = None,
                 stages: Iterable[str] | None = None,
                 on_stages_done: Callable[[int], None] | None = None) -> None:
        self.out = Path(out)
        self.on_stages_done = on_stages_done or (lambda n: None)
        self.fig_dir = self.out / "figures"
        self.seed, self.quick, self.video = seed, quick, video
        self.log = log or (lambda msg: None)
        self.results: dict = {"seed": seed, "quick": quick, "stages": {}}
        self.selected = tuple(STAGES) if stages is None else select_stages(stages)
        if self.selected != tuple(STAGES):
            self._keep_previous()
        self.paper = get_scenario("paper")
        self.paper_plan = plan(self.paper, seed=seed)

    def fig(self, name: str) -> Path:
        return self.fig_dir / name

    LANES, AFTER = LANES, AFTER  # the schedule (experiments.stages), for callers' reference


    def _keep_previous(self) -> None:
        """A run of some stages keeps the other stages' results from ``out`` (same seed and
        mode), and needs the results of the stages it reads."""
        path = self.out / "results.json"
        if path.is_file():
            prev = json.loads(path.read_text(encoding="utf-8"))
            if (prev.get("seed"), prev.get("quick")) != (self.seed, self.quick):
                raise ValueError(
                    f"--only/--skip: {path} holds a run with seed {prev.get('seed')}"
                    f"{' (quick)' if prev.get('quick') else ''}; use the same --seed and "
                    "--quick, or run every stage")
            for key, val in prev.items():
                if key not in ("seed", "quick", "wall_s") and key not in self.selected:
                    self.results[key] = val
            self.results["stages"] = {k: v for k, v in prev.get("stages", {}).items()
                                      if k not in self.selected}
        for stage in self.selected:
            missing = [d for d in NEEDS.get(stage, ()) if d not in self.selected
                       and d not in self.results]
            if missing:
                raise ValueError(f"--only/--skip: stage {stage} reads the results of "
                                 f"{', '.join(missing)}; add {missing[0]} or run it first")

    def run_stages(self, names: tuple[str, ...]) -> list[tuple[str, dict, float]]:
        """Run the named stages here, in order: (name, result, seconds) each."""
        out = []
        for name in names:
            t0 = time.perf_counter()
            self.results[name] = getattr(self, f"stage_{name}")()
            out.append((name, self.results[name], round(time.perf_counter() - t0, 2)))
        return out

    def run(self) -> dict:
        from experiments.executors import LocalExecutor

        t0 = time.perf_counter()
        lanes = [tuple(n for n in lane if n in self.selected) for lane in self.LANES]
        lanes = [lane for lane in lanes if lane]
        done: dict[str, tuple[dict, float]] = {}
        errors = []
        if lanes:
            self.log("stages " + " | ".join(", ".join(lane) for lane in lanes)
                     + (" (side by side)" if len(lanes) > 1 else "") + " ...")
        # spawned, not forked: the lanes render, and this process may have rendered already
        with LocalExecutor(workers=max(1, len(lanes)), start_method="spawn") as ex:
            for batch in ex.imap(_lane, ([(str(self.out), self.seed, self.quick, self.video,
                                           lane)] for lane in lanes), lost=_lost_piece):
                for name, res, secs in batch:
                    if res is None:
                        errors.append(f"stage {name}: {secs}")
                    else:
                        done[name] = (res, secs)  # type: ignore[assignment]
        for lane in self.LANES:
            for name in lane:
                if name in done:
                    self.results[name], self.results["stages"][name] = done[name]
        self.save()  # what finished is kept, whatever failed
        self.on_stages_done(len(done))
        if errors:
            raise RuntimeError("; ".join(errors))
        for name in (n for n in self.AFTER if n in self.selected):
            self.log(f"stage {name} ...")
            (_, _, secs), = self.run_stages((name,))
            self.results["stages"][name] = secs
            self.save()
            self.on_stages_done(1)
        self.results["wall_s"] = round(time.perf_counter() - t0, 2)
        if self.video:
            from experiments.report_html import webm_copies

            webm_copies(self.out)  # the browser plays WebM; the MP4s stay for download
        self.save()
        return self.results

    def save(self) -> None:
        from experiments.report_html import render_html

        write_json(self.out / "results.json", self.results)
        md = render_report(self.results)
        write_atomic(self.out / "report.md", md)
        write_atomic(self.out / "report.html", render_html(self.results, md))

    def fps(self, long: bool = False) -> float | None:
        """Frames per second of a video: ``QUICK_VIDEO_FPS`` in a quick run, else
        ``VIDEO_FPS_LONG`` for a manoeuvre with cusps and the default otherwise."""
        return QUICK_VIDEO_FPS if self.quick else (VIDEO_FPS_LONG if long else None)

    # ------------------------------------------------------------------ planner (sec. 3)
    def stage_planner(self) -> dict:
        sc, pr = self.paper, self.paper_plan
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
                              self.fig("fig05_quintic_starts.png"))
        x = np.linspace(PAPER_GOAL[0], sc.start[0], 4001)
        curves = {name: (x, curvature(*c.derivs(x)[1:])) for name, c in (
            ("quintic f", pr.quintic), ("sigmoid g", pr.sigmoid), ("hybrid h", pr.hybrid))}
        plots.plot_curvatures(curves, vehicle.kappa_limit,
                              "Figs. 4, 6, 9: curvature from (8.05, 3.60)",
                              self.fig("fig04_06_09_curvature.png"))
        plots.plot_plan(pr, self.fig("fig03_path.png"))
        obj = J1Objective(pr.quintic, pr.sigmoid, sc.start[0], sc.goal[0])
        w_grid = np.linspace(0.0, 1.0, 501)
        j_grid = np.array([obj.exact(w) for w in w_grid])
        plots.plot_sa(list(pr.sa.history), w_grid, j_grid, pr.w1, PAPER_W1, PAPER["J1"],
                      self.fig("fig08_sa_w1.png"))
        ranges = {"optimal_w1": scan_start_range(sc).to_dict(),
                  "paper_w1_0.887": scan_start_range(sc, w1=PAPER_W1).to_dict()}
        r = ranges["optimal_w1"]
        ends = {}
        for x1 in (r["min"], r["max"]):
            _, hybrid, kmax, clr = start_check(sc, x1, 3.60)
            ends[f"start x = {x1:.3f} m"] = (sample_path(hybrid, x1, sc.goal[0]), kmax,
                                             clr.min_clearance_m)
        plots.plot_start_range(sc, ends, self.fig("fig10_11_start_range.png"))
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
    def stage_vehicle(self) -> dict:
        """Re-derive SPEC's inferred vehicle from the paper's own thresholds."""
        sc = self.paper
        v = sc.vehicle
        tan_d = math.tan(v.max_steer)
        k815 = self.results["planner"]["fig5"]["8.15,3.60"]["kappa_max"]
        k805 = self.results["planner"]["fig5"]["8.05,3.60"]["kappa_max"]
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
                       seed=self.seed)
            lo, hi = (mid, hi) if res.collision_free else (lo, mid)
        out["front_overhang_clearing_8.41_m"] = lo
        out["start_y_from_e3_m"] = sc.slot.depth + sc.margins.e3 + out["width_m"] / 2
        out["chosen"] = {"wheelbase": v.wheelbase, "front_overhang": v.front_overhang,
                         "rear_overhang": v.rear_overhang, "width": v.width,
                         "length": v.length}
        return out

    # ------------------------------------------------------------------ tracking (sec. 4)
    def stage_tracking(self) -> dict:
        sc, pr = self.paper, self.paper_plan
        out: dict = {}
        if not self.quick:
            tn = tune_np(sc, seed=self.seed, plan_result=pr)
            tl = tune_ld(sc, seed=self.seed, plan_result=pr)
            out["tune_np"] = {**tn.to_dict(), "Nc": max(1, round(0.2 * tn.best))}
            out["tune_ld"] = tl.to_dict()
        out["table2"] = table2(sc, plan_result=pr)
        runs_np = {f"Np = {n}": track(sc, "mpc", np_=n, plan_result=pr) for n in (25, 35, 46, 55)}
        plots.plot_series(runs_np, "lat_err", "lateral error (mm)",
                          "Fig. 12: MPC lateral error for several Np", self.fig("fig12_np.png"),
                          scale=1e3)
        mpc = runs_np["Np = 46"]
        pp = track(sc, "pp", ld=-0.5, plan_result=pr)
        runs = {"MPC (Np 46)": mpc, "PP (ld -0.5 m)": pp}
        plots.plot_series({"MPC": mpc}, "v", "speed (m/s)", "Fig. 13: PID speed tracking",
                          self.fig("fig13_speed.png"), reference=None)
        plots.plot_tracking(mpc, sc, self.fig("fig14a_mpc.png"))
        plots.plot_tracking(pp, sc, self.fig("fig14b_pp.png"))
        plots.plot_series(runs, "steer", "front-wheel angle (rad)", "Fig. 15b: front-wheel angle",
                          self.fig("fig15b_steer.png"), reference="steer_ref")
        plots.plot_series(runs, "lat_err", "lateral error (mm)", "Fig. 16a: lateral error",
                          self.fig("fig16a_lateral.png"), scale=1e3)
        plots.plot_series(runs, "steer_err", "front-wheel angle error (rad)",
                          "Fig. 16b: front-wheel angle error", self.fig("fig16b_steer_err.png"))
        plots.plot_series(runs, "yaw_err", "yaw error (rad)", "Fig. 16c: yaw error",
                          self.fig("fig16c_yaw.png"))
        out["mpc"] = mpc.to_dict()
        out["pp"] = pp.to_dict()
        # the path's curvature where the car starts, with its wheels straight
        k0 = pr.curves["hybrid"].kappa_start
        out["start_curvature"] = {"kappa": k0,
                                  "delta_ref_rad": math.atan(sc.vehicle.wheelbase * k0)}
        if not self.quick:
            out["mpc_tuned"] = track(sc, "mpc", np_=int(out["tune_np"]["best"]),
                                     plan_result=pr).to_dict()
            out["pp_tuned"] = track(sc, "pp", ld=out["tune_ld"]["best"],
                                    plan_result=pr).to_dict()
        return out

    def stage_third_tracker(self) -> dict:
        """The example plugin ``examples/stanley.py:Stanley`` beside MPC and PP: the paper
        scenario and the Apollo kit, kinematic and MuJoCo, the same plan for all three."""
        out: dict = {"spec": "examples/stanley.py:Stanley"}
        for name in ("paper", "apollo-kit"):
            sc = get_scenario(name)
            pr = self.paper_plan if name == "paper" else plan(sc, seed=self.seed)
            for sim in ("kinematic", "mujoco"):
                row = {}
                for key, ctrl in (("mpc", "mpc"), ("pp", "pp"), ("stanley", STANLEY)):
                    d = track(sc, ctrl, sim=sim, plan_result=pr).to_dict()
                    row[key] = {k: d.get(k) for k in TRACKER_KEYS}
                out[f"{name}/{sim}"] = row
        return out

    def stage_steer_rate(self) -> dict:
        """Sensitivity of the kinematic loop to the front-wheel rate limit w_max."""
        sc, pr = self.paper, self.paper_plan
        rows = []
        for w in W_MAX_SWEEP:
            car = dataclasses.replace(sc.vehicle, max_steer_rate=w)
            scw = dataclasses.replace(sc, vehicle=car)
            row = {"w_max_rad_s": w}
            for ctrl in ("mpc", "pp"):
                d = track(scw, ctrl, plan_result=pr).to_dict()
                row[ctrl] = {"status": d["status"], "max_lateral_error_m":
                             d["max_lateral_error_m"], "max_steer_error_rad":
                             d["max_steer_error_rad"]}
            rows.append(row)
        plots.plot_sweep(W_MAX_SWEEP, {c.upper(): [r[c]["max_lateral_error_m"] * 1e3
                                                   for r in rows] for c in ("mpc", "pp")},
                         "w_max (rad/s)", "max lateral error (mm)",
                         "sensitivity to the steer-rate limit", self.fig("sweep_w_max.png"),
                         logy=True)
        return {"rows": rows}

    def stage_start_errors(self) -> dict:
        """Fig. 5's positioning errors (0.1 m each way) planned and tracked (MPC, kinematic)."""
        sc = self.paper
        rows = {}
        for label, (dx, dy) in START_ERRORS.items():
            s2 = sc.with_start((sc.start[0] + dx, sc.start[1] + dy))
            pr = plan(s2, seed=self.seed, approach=False)
            d = track(s2, "mpc", plan_result=pr).to_dict()
            rows[label] = {"start": list(s2.start), "feasible": pr.feasible,
                           "reason": pr.reason, "w1": pr.w1,
                           "kappa_max": pr.curves["hybrid"].kappa_max,
                           "status": d["status"],
                           "max_lateral_error_m": d["max_lateral_error_m"],
                           "final_position_error_m": d["final_position_error_m"]}
        return rows

    def stage_max_vehicle(self) -> dict:
        sc = get_scenario("max-vehicle")
        pr = plan(sc, seed=self.seed)
        plots.plot_plan(pr, self.fig("fig17_max_vehicle.png"))
        out = {"plan": {"feasible": pr.feasible, "min_clearance_m": pr.clearance.min_clearance_m,
                        "nearest_obstacle": pr.clearance.nearest_obstacle}}
        for sim in ("kinematic", "mujoco"):
            out[sim] = track(sc, "mpc", sim=sim, plan_result=pr).to_dict()
        wider = dataclasses.replace(sc, vehicle=dataclasses.replace(sc.vehicle, width=1.94))
        out["wider_by_0.1m_plan_feasible"] = plan(wider, seed=self.seed,
                                                   approach=False).feasible
        return out

    # ------------------------------------------------------------------ MuJoCo
    def _mujoco_runs(self, sc: Scenario, video_name: str | None) -> dict:
        pr = self.paper_plan if sc.name == "paper" else plan(sc, seed=self.seed)
        out = {}
        for ctrl in ("mpc", "pp"):
            res = track(sc, ctrl, sim="mujoco", plan_result=pr)  # headless: honest RTF
            out[ctrl] = res.to_dict()
            out[f"{ctrl}_kinematic"] = track(sc, ctrl, plan_result=pr).to_dict()
            if ctrl == "mpc":
                plots.plot_tracking(res, sc, self.fig(f"mujoco_{sc.name}_mpc.png"))
        if video_name and self.video:
            t0 = time.perf_counter()
            res = track(sc, "mpc", sim="mujoco", plan_result=pr,
                        plant_options={"video": str(self.out / video_name), "camera": "top",
                                       "video_fps": self.fps()})
            wall = time.perf_counter() - t0
            from sim.video import FPS

            fps = self.fps() or FPS
            frames = math.floor((res.series["t"][-1] + 0.05) * fps) + 1
            out["video"] = {"path": video_name, "frames": frames, "fps": fps, "wall_s": wall,
                            "frames_per_s": frames / wall, "status": res.status.value}
        return out

    def stage_mujoco(self) -> dict:
        return self._mujoco_runs(self.paper, "paper_mpc_top.mp4")

    def stage_apollo_kit(self) -> dict:
        sc = get_scenario("apollo-kit")
        pr = plan(sc, seed=self.seed)
        out = {"plan": {k: v for k, v in pr.to_dict().items() if k != "sa_history"},
               "vehicle": dataclasses.asdict(sc.vehicle),
               "start_range": scan_start_range(sc).to_dict()}
        out.update(self._mujoco_runs(sc, "apollo_kit_mpc_top.mp4"))
        return out

    def stage_friction(self) -> dict:
        """MuJoCo robustness: tyre-road friction."""
        from sim.mujoco_plant import load_model

        sc, pr = self.paper, self.paper_plan
        rows = []
        for mu in FRICTION_SWEEP:
            m = load_model(sc)
            for g in range(m.ngeom):
                if m.geom_contype[g] & 1:  # tyres and ground
                    m.geom_friction[g][0] = mu
            row = {"friction": mu}
            for ctrl in ("mpc", "pp"):
                d = track(sc, ctrl, sim="mujoco", plan_result=pr,
                          plant_options={"model": m}).to_dict()
                row[ctrl] = {k: d[k] for k in ("status", "max_lateral_error_m",
                                               "final_position_error_m", "max_slip_angle_rad")}
            rows.append(row)
        return {"rows": rows}

    # ------------------------------------------------------------------ verdicts
    def stage_verdicts(self) -> dict:
        """The verdict of every nominal (ideal) run the stages above made."""
        rows = []
        for stage, keys in (("tracking", ("mpc", "pp")), ("mujoco", ("mpc", "pp")),
                            ("apollo_kit", ("mpc", "pp", "mpc_kinematic", "pp_kinematic")),
                            ("max_vehicle", ("kinematic", "mujoco"))):
            for k in keys:
                d = self.results.get(stage, {}).get(k)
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

    # ------------------------------------------------------------------ a real car's errors
    @staticmethod
    def _stats(runs: list[dict]) -> dict:
        true = np.array([r["max_lateral_error_m"] for r in runs])
        meas = np.array([r["measured_max_lateral_error_m"] for r in runs])
        verdicts = [r["verdict"] for r in runs]
        failed: dict[str, int] = {}
        for r in runs:
            for c in r["criteria"]:
                if c["required"] and not c["pass"]:
                    failed[c["name"]] = failed.get(c["name"], 0) + 1
        return {"n": len(runs), "passed": verdicts.count("pass"), "failed_criteria": failed,
                "statuses": sorted({r["status"] for r in runs}),
                "true_p50_m": float(np.median(true)), "true_p95_m": float(np.percentile(true, 95)),
                "measured_p50_m": float(np.median(meas)),
                "measured_p95_m": float(np.percentile(meas, 95)),
                "true_max_m": float(true.max()), "measured_max_m": float(meas.max()),
                "final_position_p95_m": float(np.percentile(
                    [r["final_position_error_m"] for r in runs], 95)),
                "paper_percentile_true": float((true < PAPER["apollo_max_error_m"]).mean() * 100),
                "paper_percentile_measured": float(
                    (meas < PAPER["apollo_max_error_m"]).mean() * 100),
                "true_all": true.tolist(), "measured_all": meas.tolist()}

    def stage_campaign(self) -> dict:
        """Monte Carlo campaigns in MuJoCo, MPC against PP on the same samples: the Apollo kit
        under ``apollo-kit-real`` and the paper car under it scaled by length, each with its
        start-pose scatter, and the actuation latency and the localisation noise sampled up to
        twice the profile's."""
        from experiments.campaign import run_campaign
        from experiments.executors import LocalExecutor
        from experiments.spec import spec_from_dict

        n = 40 if self.quick else CAMPAIGN_RUNS
        prof = load_profile("apollo-kit-real")
        kit = get_scenario("apollo-kit")
        factor = self.paper.vehicle.length / kit.vehicle.length
        out: dict = {}
        executor = LocalExecutor()
        try:
            for name, profile in (("apollo-kit", prof),
                                  ("paper", prof.scaled(factor, name="apollo-kit-real scaled "
                                                        "to the paper car"))):
                loc, act = profile.localisation, profile.actuation
                spec = spec_from_dict({
                    "name": f"{name}-real", "scenario": name,
                    "controllers": ["mpc", "pp", STANLEY],
                    "sim": "mujoco", "errors": profile.to_dict(), "seed": self.seed,
                    "sampler": {"kind": "halton", "n": n},
                    "params": {
                        "errors.actuation.latency_s": {
                            "dist": "uniform", "low": 0.0, "high": 2 * act.latency_s},
                        "errors.localisation.position_sigma_m": {
                            "dist": "uniform", "low": 0.0, "high": 2 * loc.position_sigma_m}}})
                res = run_campaign(spec, self.out / "campaigns" / name, executor=executor,
                                   force=True)
                out[name] = {"folder": str(Path("campaigns") / name),
                             "workers": executor.workers, **res.summary}
        finally:
            executor.close()
        return out

    def stage_start_map(self) -> dict:
        """The paper scenario's feasible starts over x and y (the 2-D form of Figs. 10-11),
        beside the 1-D scan at the nominal y."""
        from experiments.executors import LocalExecutor
        from experiments.startmap import Axis, default_axes, start_map, write_map

        dx, dy = default_axes(self.paper)
        xs = Axis(dx.low, dx.high, 16 if self.quick else 25)
        ys = Axis(dy.low, dy.high, 7 if self.quick else 11)
        executor = LocalExecutor()
        try:
            result = start_map("paper", xs, ys, executor=executor, seed=self.seed)
        finally:
            executor.close()
        write_map(result, self.out / "start_map")
        plots.plot_start_map(result, 0.0, self.fig("start_map_paper.png"))
        at_y = [c for c in result["cells"] if abs(c["y"] - self.paper.start[1]) < 1e-9]
        feas = [c for c in result["cells"] if c["outcome"] == "feasible"]
        return {"counts": result["counts"], "x": [xs.low, xs.high, xs.n],
                "y": [ys.low, ys.high, ys.n], "cells": len(result["cells"]),
                "feasible_x": [min(c["x"] for c in feas), max(c["x"] for c in feas)]
                if feas else None,
                "feasible_y": [min(c["y"] for c in feas), max(c["y"] for c in feas)]
                if feas else None,
                "feasible_rows": [
                    {"y": y, "x_min": min(c["x"] for c in feas if c["y"] == y),
                     "x_max": max(c["x"] for c in feas if c["y"] == y)}
                    for y in sorted({c["y"] for c in feas})],
                "scan_at_nominal_y": scan_start_range(self.paper).to_dict(),
                "nominal_y_on_grid": bool(at_y)}

    def stage_stops(self) -> dict:
        """Parking from wherever the car stopped: a grid of stops along the lane (rear axle
        from beside the middle of the car behind the slot to 10 m past the slot, lateral gaps
        of 0.5, 1.0 and 1.5 m between the car's side and the parked row), each planned (with
        the approach where needed) and tracked with MPC and PP in MuJoCo."""
        from experiments.executors import LocalExecutor

        sc = self.paper
        xs = np.linspace(-sc.slot.neighbour_length / 2, sc.slot.length + 10.0,
                         6 if self.quick else STOP_XS).tolist()
        gaps = [0.5, 1.0, 1.5]
        jobs = [(x, sc.slot.depth + g + sc.vehicle.width / 2, g, self.seed)
                for g in gaps for x in xs]
        with LocalExecutor() as ex:
            cells = [c for res in ex.imap(_stop_cells, ([j] for j in jobs), lost=_lost_piece)
                     for c in res]
        cells.sort(key=lambda c: (c["gap_m"], c["x"]))
        window = scan_start_range(sc)
        out: dict = {"x": xs, "gaps_m": gaps, "cells": cells,
                     "window": [window.min, window.max], "window_y": window.start_y}
        for c in ("mpc", "pp"):
            runs = [cell[c] for cell in cells if c in cell]
            out[c] = {"planned": sum(cell["feasible"] for cell in cells), "stops": len(cells),
                      "passed": sum(r["verdict"] == "pass" for r in runs),
                      "max_lateral_error_p50_m": float(np.median(
                          [r["max_lateral_error_m"] for r in runs])) if runs else None,
                      "max_lateral_error_max_m": max((r["max_lateral_error_m"] for r in runs),
                                                     default=None),
                      "cusp_lateral_error_max_m": max(
                          (r["cusp_lateral_error_m"] for r in runs
                           if r["cusp_lateral_error_m"] is not None), default=None),
                      "standstill_steer_max_rad": max(
                          (r["standstill_steer_rad"] for r in runs), default=None)}
        plots.plot_stop_map(out, self.fig("stops_paper.png"))
        if self.results.get("behind_video"):
            out["video"] = self.results["behind_video"]
        return out

    def stage_behind_video(self) -> dict:
        """``paper-behind`` (stopped beside the car behind the slot) parked with MPC in MuJoCo
        and rendered (the stops section's video; run in a lane, see :attr:`LANES`)."""
        if not self.video:
            return {}
        name = "paper_behind_mpc.mp4"
        res = track(get_scenario("paper-behind"), "mpc", sim="mujoco", seed=self.seed,
                    plant_options={"video": str(self.out / name),
                                   "video_fps": self.fps(long=True)})
        return {"file": name, "verdict": res.verdict.to_dict()["verdict"],
                "gear_changes": res.metrics["gear_changes"]}

    def stage_matrix(self) -> dict:
        """The parking test matrix (slot length L + d down to L + 0.4 m, ISO depth) for the
        paper car and the Apollo kit with the paper's planner and the search, raw and
        smoothed; the ISO slot without a kerb; and the continuity comparison."""
        from experiments.executors import LocalExecutor
        from experiments.matrix import validation_matrix

        with LocalExecutor() as ex:
            return validation_matrix(self.out / "matrix", self.fig("matrix_iso.png"),
                                     executor=ex, seed=self.seed, quick=self.quick)

    def stage_iso_video(self) -> dict:
        """The paper car parking in the ISO 16787 slot (no kerb), smoothed search, MPC, in
        MuJoCo, rendered (with ``video``; else the run alone)."""
        from experiments.matrix import iso_cell, run_cell

        name = "iso_search_mpc.mp4"
        rec = run_cell(iso_cell(self.seed), video=str(self.out / name) if self.video else None,
                       video_fps=self.fps(long=True))
        return {"file": name if self.video else None, "kerb": rec["kerb"],
                "verdict": rec["verdict"], "gear_changes": rec["gear_changes"],
                "planned": rec.get("planned"), "slot_length_m": rec["slot_length_m"],
                "max_lateral_error_m": rec.get("max_lateral_error_m")}

    def stage_real_car(self) -> dict:
        """The Apollo kit in MuJoCo under ``apollo-kit-real`` (MPC and PP, each with and without
        latency compensation), the paper car under the same profile scaled by length, and each error
        source alone."""
        n = max(6, REAL_CAR_SEEDS // 3) if self.quick else REAL_CAR_SEEDS
        seeds = range(self.seed, self.seed + n)
        kit = get_scenario("apollo-kit")
        prof = load_profile("apollo-kit-real")
        jobs: list[tuple] = []  # (scenario, profile, controller, seeds, options): run below

        def job(scenario: str, profile, ctrl: str, seeds: range, **kw) -> _Job:
            jobs.append((scenario, profile.to_dict(), ctrl, list(seeds), kw, self.seed))
            return _Job(len(jobs) - 1)

        out: dict = {"profile": prof.to_dict(), "seeds": [seeds.start, seeds.stop - 1]}
        kit_runs = {"mpc": job("apollo-kit", prof, "mpc", seeds),
                    "pp": job("apollo-kit", prof, "pp", seeds),
                    "mpc_compensated": job("apollo-kit", prof, "mpc", seeds,
                                           compensate_latency=True),
                    "pp_compensated": job("apollo-kit", prof, "pp", seeds,
                                          compensate_latency=True)}
        out["apollo_kit"] = kit_runs
        factor = self.paper.vehicle.length / kit.vehicle.length
        scaled = prof.scaled(factor, name="apollo-kit-real scaled to the paper car")
        out["paper_scaled"] = {"factor": factor,
                               "mpc": job("paper", scaled, "mpc", seeds),
                               "pp": job("paper", scaled, "pp", seeds)}
        # each source alone (MPC, Apollo kit): which one the kit's error comes from
        only = lambda **keep: dataclasses.replace(  # noqa: E731 - prof with the rest zeroed
            prof, **{"localisation": Localisation(), "odometry": Odometry(),
                     "actuation": Actuation(), "start": StartErrors(), **keep})
        alone = {"start": only(start=prof.start),
                 "localisation+odometry": only(localisation=prof.localisation,
                                               odometry=prof.odometry),
                 "actuation": only(actuation=prof.actuation)}
        src_seeds = range(self.seed, self.seed + (4 if self.quick else SOURCE_SEEDS))
        out["sources"] = {k: job("apollo-kit", p, "mpc", src_seeds) for k, p in alone.items()}
        out["sources"]["actuation, latency compensated"] = job(
            "apollo-kit", alone["actuation"], "mpc", src_seeds, compensate_latency=True)
        # how large the localisation noise would have to be for a 0.057 m median (as measured)
        need = {}
        for mult in (2.0, 4.0):
            loc = dataclasses.replace(
                prof.localisation, position_sigma_m=prof.localisation.position_sigma_m * mult)
            p = dataclasses.replace(prof, localisation=loc, start=StartErrors())
            need[f"x{mult:g}"] = job("apollo-kit", p, "mpc", src_seeds)
        out["localisation_scaled"] = need
        out = _resolve(out, [self._stats(runs) for runs in _run_jobs(jobs)])
        kit_runs = out["apollo_kit"]
        plots.plot_histograms(
            {"MPC true": kit_runs["mpc"]["true_all"], "MPC measured":
             kit_runs["mpc"]["measured_all"], "PP true": kit_runs["pp"]["true_all"],
             "PP measured": kit_runs["pp"]["measured_all"]},
            PAPER["apollo_max_error_m"], "max lateral error (m)",
            f"Apollo kit in MuJoCo, apollo-kit-real, {n} seeds each",
            self.fig("real_car_apollo_kit.png"))
        return out
