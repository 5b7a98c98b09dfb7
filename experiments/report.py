"""Markdown report: every number the paper reports beside the project's, with the reason for
each difference. Works on partial results (stages not yet run are listed as pending)."""

from __future__ import annotations

import re

from experiments.stages import LANES
from planner.plugin_loader import short

PAPER = {
    "quintic": [1.3407, 0.3752, -0.3587, 0.1399, -0.0183, 0.00078445],
    "sigmoid": [12.7444, -0.4156, 1.9219, -0.8286],
    "w1": 0.887, "J1": 3.105708, "sa_iteration": 30,
    "start_range": (8.01, 8.41),
    "np": 46, "nc": 9, "J2": 4.021, "np_iteration": 24,
    "table2": {46: (0.0072, 0.6119), 25: (0.0075, 0.6591), 35: (0.0074, 0.6344),
               45: (0.0072, 0.6192), 55: (0.0073, 0.6336)},
    "ld": -0.5,
    "mpc": {"max_lateral_error_m": 0.0072, "mean_lateral_error_m": 0.0043,
            "final_lateral_error_m": 0.0036, "max_steer_rad": 0.5173,
            "max_steer_error_rad": 0.0685, "mean_steer_error_rad": 0.0361,
            "final_steer_error_rad": -0.0035, "max_yaw_error_rad": 0.0339,
            "mean_yaw_error_rad": 0.0111, "final_yaw_rad": -0.0054},
    "pp": {"max_lateral_error_m": 0.0087, "mean_lateral_error_m": 0.0056,
           "final_lateral_error_m": 0.0045, "max_steer_rad": 0.5262,
           "max_steer_error_rad": 0.2002, "mean_steer_error_rad": 0.0596,
           "final_steer_error_rad": 0.0745, "max_yaw_error_rad": 0.0367,
           "mean_yaw_error_rad": 0.0291, "final_yaw_rad": -0.0059},
    "apollo_max_error_m": 0.057,
}


def _f(v, digits: int = 4) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e-3 and v != 0 else f"{v:.{digits}f}"
    return str(v)


def _table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    out += ["| " + " | ".join(_f(c) if not isinstance(c, str) else c for c in r) + " |"
            for r in rows]
    return out + [""]


def _range(d: dict) -> str:
    return f"{d['min']:.3f} ({d['binds_min']}) to {d['max']:.3f} m ({d['binds_max']})"


def _planner(r: dict) -> list[str]:
    p = r["plan"]
    lines = ["## Path planning (paper section 3)", ""]
    lines += _table(["item", "paper", "parksuite", "note"], [
        ["quintic from (8.15, 3.60), Eq. 11, a0..a5",
         ", ".join(f"{c:.6g}" for c in PAPER["quintic"]),
         ", ".join(f"{c:.6g}" for c in r["quintic_8.15"]), "fixed by the six constraints"],
        ["sigmoid from (8.05, 3.60), Eq. 14, b0..b3",
         ", ".join(f"{c:.4f}" for c in PAPER["sigmoid"]),
         ", ".join(f"{c:.4f}" for c in r["sigmoid_8.05"]), "4x4 Newton solve, geometric guess"],
        ["quintic breaks the limit (Fig. 5)", "(8.05, 3.60), (8.15, 3.70)",
         ", ".join(f"({k})" for k, v in r["fig5"].items() if v["breaks_limit"]),
         "limit tan(0.5546) / 2.6 = 0.2383 1/m"],
        ["w1 by SA (Fig. 8)", _f(PAPER["w1"], 3), f"{p['w1']:.4f} (exact {p['w1_exact']:.4f})",
         "J1 is flat near its minimum; see below"],
        ["J1 at the optimum", _f(PAPER["J1"], 6), f"{p['J1']:.6f} (exact {p['J1_exact']:.6f})",
         f"our J1 at the paper's w1 = 0.887 is {r['J1_at_paper_w1']:.6f}"],
        ["SA iteration of the best", str(PAPER["sa_iteration"]), str(p["sa_best_iteration"]),
         "seeded; depends on the random stream"],
        ["feasible start x (Figs. 10-11)", "8.01 to 8.41 m",
         _range(r["start_range"]["optimal_w1"]),
         f"w1 re-optimised per start; with w1 fixed at 0.887: "
         f"{r['start_range']['paper_w1_0.887']['min']:.3f} to "
         f"{r['start_range']['paper_w1_0.887']['max']:.3f} m"],
        ["hybrid from (8.05, 3.60): k start / goal / max (1/m)", "not given",
         f"{p['curves']['hybrid']['kappa_start']:.4f} / {p['curves']['hybrid']['kappa_goal']:.4f}"
         f" / {p['curves']['hybrid']['kappa_max']:.4f}", "below the 0.2383 limit"],
    ])
    lines += [
        "Why w1 differs: Eq. (16) evaluated on the paper's own curves has its minimum at "
        f"w1 = {p['w1_exact']:.3f} (J1 = {p['J1_exact']:.4f}); J1(0.887) = "
        f"{r['J1_at_paper_w1']:.4f} is within 0.1 % of it, so the paper's value is not pinned "
        "down by its own definition, and the paper's fitness 3.1057 is below the minimum of "
        "Eq. (16), so its J1 must differ in a detail the text does not give. We report the "
        "definition's minimiser and do not tune it toward 0.887.", "",
        "Why the lower start limit differs: it is where the hybrid's k_max reaches the limit, "
        f"and so moves with w1 ({r['start_range']['optimal_w1']['min']:.3f} m at the optimal "
        f"w1, {r['start_range']['paper_w1_0.887']['min']:.3f} m at the paper's 0.887); the "
        "upper limit is set by the front slot corner (paper 8.41 m, ours "
        f"{r['start_range']['optimal_w1']['max']:.3f} m).", "",
        "Figures: `figures/fig03_path.png`, `figures/fig04_06_09_curvature.png`, "
        "`figures/fig05_quintic_starts.png`, `figures/fig08_sa_w1.png`, "
        "`figures/fig10_11_start_range.png`.", ""]
    return lines


def _vehicle(r: dict) -> list[str]:
    lo, hi = r["wheelbase_interval_quintic_m"]
    lines = ["## Vehicle table (paper Table 3, missing: re-derived)", ""]
    lines += _table(["quantity", "derivation", "value", "chosen"], [
        ["wheelbase", "quintic 8.15 meets, 8.05 breaks tan(delta_max)/l",
         f"{lo:.3f} < l <= {hi:.3f} m", f"{r['chosen']['wheelbase']} m"],
        ["wheelbase", "hybrid lower start limit 8.01 m binds (optimal w1 / w1 = 0.887)",
         f"{r['wheelbase_from_hybrid_limit_8.01_optimal_w1_m']:.3f} / "
         f"{r['wheelbase_from_hybrid_limit_8.01_paper_w1_m']:.3f} m", ""],
        ["rear overhang", "goal x 1.20 - e1", f"{r['rear_overhang_m']:.3f} m",
         f"{r['chosen']['rear_overhang']} m"],
        ["width", "2 (Lp - e2 - goal y)", f"{r['width_m']:.3f} m", f"{r['chosen']['width']} m"],
        ["front overhang", "start 8.41 m just clears the front slot corner",
         f"{r['front_overhang_clearing_8.41_m']:.3f} m", f"{r['chosen']['front_overhang']} m"],
        ["start y", "Lp + e3 + W/2", f"{r['start_y_from_e3_m']:.3f} m", "paper uses 3.60 m"],
    ])
    lines += ["The paper's lower start limit of 8.01 m is consistent with the quintic interval "
              "only with the paper's own w1 = 0.887 (l = "
              f"{r['wheelbase_from_hybrid_limit_8.01_paper_w1_m']:.3f} m); with the optimal w1 of "
              "Eq. (16) the same limit would need a longer wheelbase than the quintic allows. "
              "SPEC's 2.6 m sits inside both constraints.", ""]
    return lines


def _tracking(r: dict) -> list[str]:
    lines = ["## Tracking, kinematic loop (paper sections 4 and 5.1)", "",
             "Steer-rate limit w_max = 1.0 rad/s (the paper gives none), T = 0.05 s, "
             "reference speed 1 m/s reversing with a trapezoidal profile (0.5 m/s^2).", ""]
    if "tune_np" in r:
        tn, tl = r["tune_np"], r["tune_ld"]
        lines += _table(["item", "paper", "parksuite", "note"], [
            ["Np by SA (J2, Eq. 37)", f"{PAPER['np']} (Nc {PAPER['nc']})",
             f"{tn['best']} (Nc {tn['Nc']})", f"{tn['n_simulations']} distinct simulations"],
            ["J2 at the best", _f(PAPER["J2"], 3), _f(tn["fitness"], 4),
             "J2 = int |e| / 0.35 dt; the paper's 4.021 cannot come from mm errors over 10 s"],
            ["SA iteration of the best", str(PAPER["np_iteration"]), str(tn["best_iteration"]),
             ""],
            ["preview distance ld by SA (J3, Eq. 40)", _f(PAPER["ld"], 2), _f(tl["best"], 2),
             "J3 falls as |ld| shrinks until the loop goes unstable; see the note"],
        ])
        lines += ["Why Np and ld differ: in a noise-free kinematic loop the tracking error is "
                  "sub-millimetre for every Np in [25, 55] (Table 2 below), so J2 is flat and the "
                  "SA's pick carries no weight; for pure pursuit J3 = 10 E_tot + var(delta) keeps "
                  "falling as the preview shortens until the loop turns unstable, so the SA "
                  "lands next to that edge. The paper's -0.5 m is used for the comparisons "
                  "below, as in the paper.", ""]
    rows = []
    for t in r["table2"]:
        paper = PAPER["table2"].get(t["Np"], (None, None))
        rows.append([f"({t['Np']}, {t['Nc']})", _f(paper[0]), _f(t["max_lateral_error_m"]),
                     _f(paper[1]), _f(t["total_lateral_error_m"])])
    lines += ["Table 2 (max and total lateral error):", ""]
    lines += _table(["(Np, Nc)", "paper max (m)", "ours max (m)", "paper total (m)",
                     "ours total (m)"], rows)
    keys = list(PAPER["mpc"])
    rows = [[k, _f(PAPER["mpc"][k]), _f(r["mpc"][k]), _f(PAPER["pp"][k]), _f(r["pp"][k])]
            for k in keys]
    lines += ["MPC (Np 46, Nc 9) against pure pursuit (ld -0.5 m), Figs. 14-16:", ""]
    lines += _table(["metric", "paper MPC", "ours MPC", "paper PP", "ours PP"], rows)
    lines += [
        f"MPC step: median {r['mpc']['mpc_step_ms_median']:.3f} ms, p99 "
        f"{r['mpc']['mpc_step_ms_p99']:.3f} ms. Our errors are below the paper's: with the "
        "steer-rate limit at 1 rad/s and no sensor noise the kinematic loop tracks to "
        "sub-millimetre (the sweep below shows how the error grows as w_max falls). The "
        "steering-angle errors are dominated by the first samples, where the hybrid path "
        f"starts with non-zero curvature (k_start = {r['start_curvature']['kappa']:.3f} 1/m, "
        f"delta_ref = {r['start_curvature']['delta_ref_rad']:.3f} rad) and the car starts with "
        "straight wheels.", "",
        "Figures: `figures/fig12_np.png`, `figures/fig13_speed.png`, "
        "`figures/fig14a_mpc.png`, `figures/fig14b_pp.png`, `figures/fig15b_steer.png`, "
        "`figures/fig16a_lateral.png`, `figures/fig16b_steer_err.png`, "
        "`figures/fig16c_yaw.png`.", ""]
    return lines


def _steer_rate(r: dict) -> list[str]:
    rows = [[_f(x["w_max_rad_s"], 2), x["mpc"]["status"], _f(x["mpc"]["max_lateral_error_m"]),
             x["pp"]["status"], _f(x["pp"]["max_lateral_error_m"])] for x in r["rows"]]
    return (["## Sensitivity to the steer-rate limit w_max (kinematic)", ""]
            + _table(["w_max (rad/s)", "MPC status", "MPC max lat. error (m)", "PP status",
                      "PP max lat. error (m)"], rows)
            + ["Figure: `figures/sweep_w_max.png`.", ""])


def _start_errors(r: dict) -> list[str]:
    rows = [[k, f"({v['start'][0]:.2f}, {v['start'][1]:.2f})", v["feasible"],
             _f(v["kappa_max"]), v["status"], _f(v["max_lateral_error_m"])]
            for k, v in r.items()]
    return (["## Start positioning errors of 0.1 m (Fig. 5's question, hybrid path + MPC)", ""]
            + _table(["error", "start", "plan feasible", "k_max (1/m)", "MPC status",
                      "max lat. error (m)"], rows))


def _max_vehicle(r: dict) -> list[str]:
    return ["## Largest car (Fig. 17): 4.45 x 1.84 m", "",
            f"Plan: feasible {_f(r['plan']['feasible'])}, min clearance "
            f"{r['plan']['min_clearance_m']:.3f} m ({r['plan']['nearest_obstacle']}); kinematic "
            f"MPC {r['kinematic']['status']}, MuJoCo MPC {r['mujoco']['status']} (max lateral "
            f"error {r['mujoco']['max_lateral_error_m']:.4f} m); 0.1 m wider, the plan is "
            f"feasible: {_f(r['wider_by_0.1m_plan_feasible'])}. Paper: 4.45 x 1.84 m is the "
            "largest car that parks.", "", "Figure: `figures/fig17_max_vehicle.png`.", ""]


def _mujoco_table(r: dict, title: str, paper_note: str) -> list[str]:
    keys = ["status", "max_lateral_error_m", "mean_lateral_error_m", "final_position_error_m",
            "max_steer_error_rad", "max_yaw_error_rad", "final_yaw_rad", "min_clearance_m",
            "max_slip_angle_rad", "max_wheel_speed_slip", "max_wheel_steer_tracking_error_rad",
            "real_time_factor"]
    rows = [[k, _f(r["mpc_kinematic"].get(k)), _f(r["mpc"].get(k)), _f(r["pp_kinematic"].get(k)),
             _f(r["pp"].get(k))] for k in keys]
    return ([f"## {title}", ""]
            + _table(["metric", "MPC kinematic", "MPC MuJoCo", "PP kinematic", "PP MuJoCo"],
                     rows) + [paper_note, ""])


def _video(r: dict) -> str:
    v = r.get("video")
    if not v:
        return ""
    return (f" Video `{v['path']}`: {v['frames']} frames at 640x480, {v.get('fps', 30):g} fps, "
            "run and rendered "
            f"in {v['wall_s']:.1f} s ({v['frames_per_s']:.1f} frames/s including the physics).")


def _friction(r: dict) -> list[str]:
    rows = [[_f(x["friction"], 2), x["mpc"]["status"], _f(x["mpc"]["max_lateral_error_m"]),
             _f(x["mpc"]["max_slip_angle_rad"]), x["pp"]["status"],
             _f(x["pp"]["max_lateral_error_m"])] for x in r["rows"]]
    return (["## MuJoCo robustness: tyre-road friction", ""]
            + _table(["friction", "MPC status", "MPC max lat. error (m)", "MPC max slip (rad)",
                      "PP status", "PP max lat. error (m)"], rows)
            + ["Cornering at 1 m/s on a 6 m radius needs a friction of only about 0.02, but "
               "pulling away the PID saturates at full drive (3 m/s^2 on the rear wheels, "
               "which carry about 45 % of the weight) and no traction control is modelled: "
               "once the friction cannot carry that, the rear wheels spin, the car slides and "
               "the run ends in a collision, reported as such. Above that, friction does not "
               "change the results (no tyre saturates).", ""])


def _verdicts(r: dict) -> list[str]:
    lines = ["## Verdicts of the nominal runs (GB/T 41630-2022, ISO 16787)", "",
             "Every run is judged against the criteria of `models/criteria.py`; `status` says how "
             "the run ended, `verdict` whether it met the required criteria, `margin` the "
             "smallest normalised slack of those (negative: one failed). Criteria that a "
             "scenario does not require are still computed; they are listed as shown-failing.",
             ""]
    lines += _table(["run", "scenario", "sim", "status", "verdict", "margin", "failed (required)",
                     "failing, not required"],
                    [[x["run"], x["scenario"], x["sim"], x["status"], x["verdict"], x["margin"],
                      ", ".join(x["failed"]) or "-", ", ".join(x["shown_failing"]) or "-"]
                     for x in r["rows"]])
    lines += [f"- {name}: {note}" for name, note in r["notes"].items() if note] + [""]
    return lines


def _real_car(r: dict) -> list[str]:
    paper = PAPER["apollo_max_error_m"]
    lines = ["## A real car's errors: the Apollo kit under `apollo-kit-real` (MuJoCo)", "",
             f"Seeds {r['seeds'][0]}-{r['seeds'][1]}. The profile's magnitudes come from "
             "published specifications of the kit's class of RTK GNSS/INS, CAN chassis and "
             "steering actuator (README, Error profiles), never fitted to the paper's "
             f"{paper} m. True: the plant's state against the path; measured: the car's own "
             "estimate (EKF of fixes, odometry and steering) against the path, the only one a "
             "real test can report.", ""]
    rows = []
    for label, d in [*[(f"Apollo kit, {k}", v) for k, v in r["apollo_kit"].items()],
                     *[(f"paper car (x{r['paper_scaled']['factor']:.2f}), {k}",
                        r["paper_scaled"][k]) for k in ("mpc", "pp")]]:
        rows.append([label, f"{d['passed']}/{d['n']}", d["true_p50_m"], d["true_p95_m"],
                     d["measured_p50_m"], d["measured_p95_m"],
                     f"{d['paper_percentile_measured']:.0f} %",
                     ", ".join(f"{k} {v}" for k, v in d["failed_criteria"].items()) or "-"])
    lines += _table(["runs", "pass", "max lat. err. true p50 (m)", "true p95 (m)",
                     "measured p50 (m)", "measured p95 (m)",
                     f"share of runs below the paper's {paper} m", "failed criteria"], rows)
    lines += ["Each source alone (Apollo kit, MPC) and the localisation noise scaled "
              "(start error off):", ""]
    rows = [[k, f"{d['passed']}/{d['n']}", d["true_p50_m"], d["measured_p50_m"],
             ", ".join(f"{c} {n}" for c, n in d["failed_criteria"].items()) or "-"]
            for k, d in {**r["sources"], **{f"localisation sigma {k}": v for k, v in
                                            r["localisation_scaled"].items()}}.items()]
    lines += _table(["source", "pass", "true p50 (m)", "measured p50 (m)", "failed criteria"],
                    rows)
    mpc = r["apollo_kit"]["mpc"]
    m2 = r["localisation_scaled"]["x2"]["measured_p50_m"]
    m4 = r["localisation_scaled"]["x4"]["measured_p50_m"]
    slope = (m4 - m2) / 2.0  # measured p50 per unit of the multiplier, m
    need = 2.0 + (paper - m2) / slope if slope > 0 else float("nan")
    pct = mpc["paper_percentile_measured"]
    where = ("inside our distribution" if 5.0 <= pct <= 95.0 else
             "outside our distribution (beyond its " + ("95th" if pct > 95 else "5th")
             + " percentile)")
    src = r["sources"]
    start_p50, run_p50 = src["start"]["true_p50_m"], mpc["true_p50_m"]
    act, act_comp = src["actuation"], src["actuation, latency compensated"]
    lines += [f"Where the real kit's {paper} m falls: {pct:.0f} % of our MPC runs measure less "
              f"(true: {mpc['paper_percentile_true']:.0f} %), so it lies {where}. The start-"
              f"pose error alone gives a true median of {start_p50:.3f} m against "
              f"{run_p50:.3f} m for the whole profile (the max lateral error includes the "
              "error at t = 0, before any tracking). Without a start error the localisation "
              f"noise would have to be about {need:.0f} times the RTK specification (about "
              f"{need * r['profile']['localisation']['position_sigma_m']:.2f} m, 1 sigma; "
              "extrapolated linearly from the x2 and x4 rows) for a measured median of "
              f"{paper} m. Actuation alone: {act['passed']}/{act['n']} pass "
              f"({', '.join(act['statuses'])}); with latency compensation on: "
              f"{act_comp['passed']}/{act_comp['n']} ({', '.join(act_comp['statuses'])}). "
              "Figure `figures/real_car_apollo_kit.png`.", ""]
    return lines


def _third_tracker(r: dict) -> list[str]:
    lines = ["## A third tracker through the plugin interface: Stanley", "",
             f"`{r['spec']}`, loaded by its file path as any user's plugin would be: Stanley's "
             "front-axle law on forward segments (Thrun et al. 2006), the rear-wheel-feedback "
             "law in reverse (Paden et al. 2016; Stanley's law is unstable with the steered "
             "axle trailing, see the example's docstring). Not tuned to this scenario: its "
             "gains follow from the wheelbase alone. Same plan for all three trackers.", ""]
    rows = []
    for case, row in r.items():
        if case == "spec":
            continue
        for key, label in (("mpc", "MPC"), ("pp", "PP"), ("stanley", "Stanley")):
            d = row[key]
            rows.append([case, label, d["status"], d["verdict"], d["max_lateral_error_m"],
                         d["max_yaw_error_rad"], d["final_position_error_m"], d["duration_s"]])
    lines += _table(["scenario/sim", "tracker", "status", "verdict", "max lat. err. (m)",
                     "max yaw err. (rad)", "final pos. err. (m)", "time (s)"], rows)
    return lines


def _campaign(r: dict) -> list[str]:
    lines = ["## Monte Carlo campaigns: MPC against PP, and the Stanley plugin (MuJoCo)", "",
             "Each scenario: parameter samples from a scrambled Halton sequence, each run once "
             "with MPC, once with PP and once with the Stanley plugin on the same sample and "
             "seed (paired). The base profile "
             "is `apollo-kit-real` (for the paper car scaled by length), start-pose scatter "
             "included; the actuation latency and the localisation noise are sampled "
             "uniformly from zero to twice the profile's. Success rates with Wilson 95 % "
             "intervals; the paired difference with the Agresti-Min interval and McNemar's "
             "exact p. Records, junit.xml and figures in `campaigns/`.", ""]
    rows = []
    for name, d in r.items():
        for c, cd in d["controllers"].items():
            lo, hi = cd["ci95"]
            m = cd["metrics"]["max_lateral_error_m"]
            rows.append([name, short(c), f"{cd['passed']}/{cd['runs']}",
                         f"{100 * cd['success_rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]",
                         m["p50"], m["p95"],
                         ", ".join(f"{k} {v}" for k, v in cd["failed_criteria"].items())
                         or "-"])
    lines += _table(["scenario", "controller", "pass", "success (95 % CI)",
                     "max lat. err. p50 (m)", "p95 (m)", "failed criteria"], rows)
    rows = []
    for name, d in r.items():
        pairs = d.get("paired_all") or ([d["paired"]] if d.get("paired") else [])
        for p in pairs:
            rows.append([name, f"{short(p['a'])} - {short(p['b'])}",
                         f"{100 * p['difference']:+.1f}",
                         f"[{100 * p['ci95'][0]:+.1f}, {100 * p['ci95'][1]:+.1f}]",
                         str(p["only_a"]), str(p["only_b"]), f"{p['mcnemar_p']:.3g}"])
    lines += _table(["scenario", "difference", "success points", "95 % CI",
                     "only first passed", "only second passed", "McNemar p"], rows)
    for name, d in r.items():
        ce = [(c, x) for c, cd in d["controllers"].items() for x in cd["counterexamples"][:3]]
        if not ce:
            continue
        lines += [f"Worst runs, {name} (counterexamples: parameters beside outcome):", ""]
        rows = [[short(c), str(x["index"]), x["status"], x["margin"] if x["margin"] is not None
                 else "-", ", ".join(x["failed"]) or "-",
                 ", ".join(f"{k.rsplit('.', 1)[-1]} {v:.4g}" for k, v in x["params"].items())]
                for c, x in ce]
        lines += _table(["controller", "run", "status", "margin", "failed", "parameters"], rows)
    return lines


def _start_map(r: dict) -> list[str]:
    c = r["counts"]
    scan = r["scan_at_nominal_y"]
    lines = ["## Feasible-start map: paper scenario (Figs. 10-11 in two dimensions)", "",
             f"{r['cells']} starts on a {r['x'][2]} x {r['y'][2]} grid, x {r['x'][0]:.2f}-"
             f"{r['x'][1]:.2f} m, y {r['y'][0]:.2f}-{r['y'][1]:.2f} m, each with its own "
             "optimal w1: " + ", ".join(f"{k} {v}" for k, v in c.items() if v) + "."]
    if r["feasible_x"]:
        lines[-1] += (f" Feasible starts span x {r['feasible_x'][0]:.2f}-"
                      f"{r['feasible_x'][1]:.2f} m and y {r['feasible_y'][0]:.2f}-"
                      f"{r['feasible_y'][1]:.2f} m.")
        rows = r["feasible_rows"]
        if len(rows) >= 2:
            lo, hi = rows[0], rows[-1]
            lines[-1] += (f" In the lowest row with a feasible start (y = {lo['y']:.2f} m) they "
                          f"lie at x {lo['x_min']:.2f}-{lo['x_max']:.2f} m, in the highest "
                          f"(y = {hi['y']:.2f} m) at x {hi['x_min']:.2f}-{hi['x_max']:.2f} m.")
    lines += ["", f"At the nominal y = {scan['start_y']} m the 1-D scan gives x {_range(scan)} "
              f"(paper: {PAPER['start_range'][0]} to {PAPER['start_range'][1]} m). Figure "
              "`figures/start_map_paper.png`; cells in `start_map/map.json`.", ""]
    return lines


def _stops(r: dict) -> list[str]:
    n = len(r["cells"])
    planned = sum(c["feasible"] for c in r["cells"])
    w = r["window"]
    lines = ["## Parking from wherever the car stopped (paper car, MuJoCo)", "",
             f"{n} stops: rear axle x {r['x'][0]:.2f} to {r['x'][-1]:.2f} m, lateral gaps "
             f"{', '.join(f'{g:g}' for g in r['gaps_m'])} m to the parked row. The paper's "
             f"single curve parks only from x {w[0]:.3f}-{w[1]:.3f} m at y = "
             f"{r['window_y']:.2f} m; with the approach "
             f"(`planner/approach.py`) {planned} of {n} plan.", ""]
    rows = [[c, f"{d['passed']}/{d['stops']}", d["max_lateral_error_p50_m"],
             d["max_lateral_error_max_m"], d["cusp_lateral_error_max_m"] if
             d["cusp_lateral_error_max_m"] is not None else "-",
             d["standstill_steer_max_rad"]] for c, d in ((k, r[k]) for k in ("mpc", "pp"))]
    lines += _table(["controller", "pass", "max lat. err. p50 (m)", "worst (m)",
                     "worst within 1 s of a cusp (m)", "steering at standstill, worst (rad)"],
                    rows)
    fails = [c for c in r["cells"] if not c["feasible"]]
    if fails:
        lines += ["No plan: " + "; ".join(f"x {c['x']:.2f}, gap {c['gap_m']:g} m "
                                          f"({(c['reason'] or '')[:90]})" for c in fails[:4]),
                  ""]
    lines += ["Figure `figures/stops_paper.png`" + (f"; video `{r['video']['file']}` "
                                                    f"(paper-behind, MPC: {r['video']['verdict']},"
                                                    f" {r['video']['gear_changes']:.0f} gear "
                                                    "changes)" if "video" in r else "") + ".", ""]
    return lines


def render_report(results: dict) -> str:
    """The report for whatever stages ``results`` holds."""
    lines = ["# parksuite validation report", "",
             "Paper: \"Parallel Parking Path Planning and Tracking Control Based on Simulated "
             "Annealing Algorithm\"; method as distilled in SPEC.md. Every figure the paper "
             "reports is beside ours; where they differ the reason is given. Seed "
             f"{results.get('seed')}" + (" (quick run: no SA tuning of Np and ld)"
                                         if results.get("quick") else "") + ".", ""]
    sections = [("planner", _planner), ("vehicle", _vehicle), ("tracking", _tracking),
                ("steer_rate", _steer_rate), ("start_errors", _start_errors),
                ("max_vehicle", _max_vehicle)]
    for key, fn in sections:
        if key in results:
            lines += fn(results[key])
    if "mujoco" in results:
        lines += _mujoco_table(results["mujoco"], "Physics: paper scenario in MuJoCo",
                               "The paper's simulation is kinematic only; MuJoCo adds tyre "
                               "contact, steering-servo dynamics and a drivetrain. Real-time "
                               "factors are for single headless runs, which this kind of machine's "
                               "speed drift moves by up to 1.6x (benchmarks/bench_mujoco.py "
                               "gives medians over interleaved rounds). Figure "
                               "`figures/mujoco_paper_mpc.png`." + _video(results["mujoco"]))
    if "apollo_kit" in results:
        r = results["apollo_kit"]
        worst = max(r["mpc"]["max_lateral_error_m"], r["pp"]["max_lateral_error_m"])
        lines += _mujoco_table(
            r, "Apollo kit (1.43 x 0.89 m car, 3.0 x 1.5 m slot) in MuJoCo",
            f"Paper (real vehicle): max tracking error {PAPER['apollo_max_error_m']} m. Ours in "
            f"MuJoCo: MPC {r['mpc']['max_lateral_error_m']:.4f} m, PP "
            f"{r['pp']['max_lateral_error_m']:.4f} m (worst {worst:.4f} m). A simulated kit "
            "has no localisation noise, actuator delay or uneven ground, which the real "
            "test had. Planned start ("
            f"{r['plan']['start'][0]:.3f}, {r['plan']['start'][1]:.3f}) m, goal "
            f"({r['plan']['goal'][0]:.3f}, {r['plan']['goal'][1]:.3f}) m, both derived from the "
            f"margins; feasible start x {r['start_range']['min']:.3f} to "
            f"{r['start_range']['max']:.3f} m." + _video(r))
    from experiments.report_matrix import matrix_section

    later = {"third_tracker": _third_tracker, "friction": _friction, "verdicts": _verdicts,
             "real_car": _real_car,
             "campaign": _campaign, "start_map": _start_map, "stops": _stops,
             "matrix": lambda r: matrix_section(r, results.get("iso_video"))}
    for key, fn in later.items():
        if key in results:
            lines += fn(results[key])
    pending = [k for k, _ in sections if k not in results] + [
        k for k in ("mujoco", "apollo_kit", *later) if k not in results]
    if pending:
        lines += [f"Pending stages: {', '.join(pending)}.", ""]
    if results.get("stages"):
        lines += ["Stage times (s): " + ", ".join(f"{k} {v}" for k, v in
                                                  results["stages"].items())
                  + (f"; total wall time {results['wall_s']} s (the first "
                     f"{len(LANES[0]) + len(LANES[1])} stages run in two lanes side by side)"
                     if "wall_s" in results else ""), ""]
    return _inline_media("\n".join(lines) + "\n")


_FIG = re.compile(r"`(figures/([\w.-]+)\.(?:png|svg))`")
_MP4 = re.compile(r"(?<!\[)`([\w.-]+\.mp4)`")


def _inline_media(text: str) -> str:
    """Figures named by path become Markdown images, videos links: the report reads with its
    figures on a code host (and ``report_html`` turns the links into players)."""
    text = _FIG.sub(lambda m: f"\n\n![{m.group(2)}]({m.group(1)})\n\n", text)
    return _MP4.sub(lambda m: f"[`{m.group(1)}`]({m.group(1)})", text)

