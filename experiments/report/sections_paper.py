"""Report sections of the paper's own results: planning, the vehicle table, kinematic tracking,
the steer-rate sweep, Fig. 5's start errors and the largest car."""

from __future__ import annotations

import math

from parksuite.experiments.report.markdown import fmt, range_text, table
from parksuite.models.paper_numbers import (
    PAPER,
    PAPER_CAR,
    PAPER_LD_M,
    PAPER_NC,
    PAPER_NP,
    PAPER_W1,
)


def planner_section(r: dict, results: dict) -> list[str]:
    p = r["plan"]
    limit = math.tan(PAPER_CAR["max_steer_rad"]) / PAPER_CAR["wheelbase_m"]  # 1/m
    lines = ["## Path planning (paper section 3)", ""]
    lines += table(["item", "paper", "parksuite", "note"], [
        ["quintic from (8.15, 3.60), Eq. 11, a0..a5",
         ", ".join(f"{c:.6g}" for c in PAPER["quintic"]),
         ", ".join(f"{c:.6g}" for c in r["quintic_8.15"]), "fixed by the six constraints"],
        ["sigmoid from (8.05, 3.60), Eq. 14, b0..b3",
         ", ".join(f"{c:.4f}" for c in PAPER["sigmoid"]),
         ", ".join(f"{c:.4f}" for c in r["sigmoid_8.05"]), "4x4 Newton solve, geometric guess"],
        ["quintic breaks the limit (Fig. 5)", "(8.05, 3.60), (8.15, 3.70)",
         ", ".join(f"({k})" for k, v in r["fig5"].items() if v["breaks_limit"]),
         f"limit tan({PAPER_CAR['max_steer_rad']}) / {PAPER_CAR['wheelbase_m']} = "
         f"{limit:.4f} 1/m"],
        ["w1 by SA (Fig. 8)", fmt(PAPER["w1"], 3), f"{p['w1']:.4f} (exact {p['w1_exact']:.4f})",
         "J1 is flat near its minimum; see below"],
        ["J1 at the optimum", fmt(PAPER["J1"], 6), f"{p['J1']:.6f} (exact {p['J1_exact']:.6f})",
         f"our J1 at the paper's w1 = {PAPER_W1} is {r['J1_at_paper_w1']:.6f}"],
        ["SA iteration of the best", str(PAPER["sa_iteration"]), str(p["sa_best_iteration"]),
         "seeded; depends on the random stream"],
        ["feasible start x (Figs. 10-11)", "8.01 to 8.41 m",
         range_text(r["start_range"]["optimal_w1"]),
         f"w1 re-optimised per start; with w1 fixed at {PAPER_W1}: "
         f"{r['start_range'][f'paper_w1_{PAPER_W1}']['min']:.3f} to "
         f"{r['start_range'][f'paper_w1_{PAPER_W1}']['max']:.3f} m"],
        ["hybrid from (8.05, 3.60): k start / goal / max (1/m)", "not given",
         f"{p['curves']['hybrid']['kappa_start']:.4f} / {p['curves']['hybrid']['kappa_goal']:.4f}"
         f" / {p['curves']['hybrid']['kappa_max']:.4f}", f"below the {limit:.4f} limit"],
    ])
    lines += [
        "Why w1 differs: Eq. (16) evaluated on the paper's own curves has its minimum at "
        f"w1 = {p['w1_exact']:.3f} (J1 = {p['J1_exact']:.4f}); J1({PAPER_W1}) = "
        f"{r['J1_at_paper_w1']:.4f} is within 0.1 % of it, so the paper's value is not pinned "
        "down by its own definition, and the paper's fitness 3.1057 is below the minimum of "
        "Eq. (16), so its J1 must differ in a detail the text does not give. We report the "
        f"definition's minimiser and do not tune it toward {PAPER_W1}.", "",
        "Why the lower start limit differs: it is where the hybrid's k_max reaches the limit, "
        f"and so moves with w1 ({r['start_range']['optimal_w1']['min']:.3f} m at the optimal "
        f"w1, {r['start_range'][f'paper_w1_{PAPER_W1}']['min']:.3f} m at the paper's "
        f"{PAPER_W1}); the "
        "upper limit is set by the front slot corner (paper 8.41 m, ours "
        f"{r['start_range']['optimal_w1']['max']:.3f} m).", "",
        "Figures: `figures/fig03_path.png`, `figures/fig04_06_09_curvature.png`, "
        "`figures/fig05_quintic_starts.png`, `figures/fig08_sa_w1.png`, "
        "`figures/fig10_11_start_range.png`.", ""]
    return lines


def vehicle_section(r: dict, results: dict) -> list[str]:
    lo, hi = r["wheelbase_interval_quintic_m"]
    lines = ["## Vehicle table (paper Table 3, missing: re-derived)", ""]
    lines += table(["quantity", "derivation", "value", "chosen"], [
        ["wheelbase", "quintic 8.15 meets, 8.05 breaks tan(delta_max)/l",
         f"{lo:.3f} < l <= {hi:.3f} m", f"{r['chosen']['wheelbase']} m"],
        ["wheelbase", f"hybrid lower start limit {PAPER['start_range'][0]} m binds "
         f"(optimal w1 / w1 = {PAPER_W1})",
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
              f"only with the paper's own w1 = {PAPER_W1} (l = "
              f"{r['wheelbase_from_hybrid_limit_8.01_paper_w1_m']:.3f} m); with the optimal w1 of "
              "Eq. (16) the same limit would need a longer wheelbase than the quintic allows. "
              f"The chosen {PAPER_CAR['wheelbase_m']} m (docs/method.md) sits inside both "
              "constraints.", ""]
    return lines


def tracking_section(r: dict, results: dict) -> list[str]:
    lines = ["## Tracking, kinematic loop (paper sections 4 and 5.1)", "",
             "Steer-rate limit w_max = 1.0 rad/s (the paper gives none), T = 0.05 s, "
             "reference speed 1 m/s reversing with a trapezoidal profile (0.5 m/s^2).", ""]
    if "tune_np" in r:
        tn, tl = r["tune_np"], r["tune_ld"]
        lines += table(["item", "paper", "parksuite", "note"], [
            ["Np by SA (J2, Eq. 37)", f"{PAPER['np']} (Nc {PAPER['nc']})",
             f"{tn['best']} (Nc {tn['Nc']})", f"{tn['n_simulations']} distinct simulations"],
            ["J2 at the best", fmt(PAPER["J2"], 3), fmt(tn["fitness"], 4),
             "J2 = int |e| / 0.35 dt; the paper's 4.021 cannot come from mm errors over 10 s"],
            ["SA iteration of the best", str(PAPER["np_iteration"]), str(tn["best_iteration"]),
             ""],
            ["preview distance ld by SA (J3, Eq. 40)", fmt(PAPER["ld"], 2), fmt(tl["best"], 2),
             "J3 falls as |ld| shrinks until the loop goes unstable; see the note"],
        ])
        lines += ["Why Np and ld differ: in a noise-free kinematic loop the tracking error is "
                  "sub-millimetre for every Np in [25, 55] (Table 2 below), so J2 is flat and the "
                  "SA's pick carries no weight; for pure pursuit J3 = 10 E_tot + var(delta) keeps "
                  "falling as the preview shortens until the loop turns unstable, so the SA "
                  f"lands next to that edge. The paper's {PAPER_LD_M} m is used for the "
                  "comparisons below, as in the paper.", ""]
    rows = []
    for t in r["table2"]:
        paper = PAPER["table2"].get(t["Np"], (None, None))
        rows.append([f"({t['Np']}, {t['Nc']})", fmt(paper[0]), fmt(t["max_lateral_error_m"]),
                     fmt(paper[1]), fmt(t["total_lateral_error_m"])])
    lines += ["Table 2 (max and total lateral error):", ""]
    lines += table(["(Np, Nc)", "paper max (m)", "ours max (m)", "paper total (m)",
                     "ours total (m)"], rows)
    keys = list(PAPER["mpc"])
    rows = [[k, fmt(PAPER["mpc"][k]), fmt(r["mpc"][k]), fmt(PAPER["pp"][k]), fmt(r["pp"][k])]
            for k in keys]
    lines += [f"MPC (Np {PAPER_NP}, Nc {PAPER_NC}) against pure pursuit (ld {PAPER_LD_M} m), "
              "Figs. 14-16:", ""]
    lines += table(["metric", "paper MPC", "ours MPC", "paper PP", "ours PP"], rows)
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


def steer_rate_section(r: dict, results: dict) -> list[str]:
    rows = [[fmt(x["w_max_rad_s"], 2), x["mpc"]["status"], fmt(x["mpc"]["max_lateral_error_m"]),
             x["pp"]["status"], fmt(x["pp"]["max_lateral_error_m"])] for x in r["rows"]]
    return (["## Sensitivity to the steer-rate limit w_max (kinematic)", ""]
            + table(["w_max (rad/s)", "MPC status", "MPC max lat. error (m)", "PP status",
                      "PP max lat. error (m)"], rows)
            + ["Figure: `figures/sweep_w_max.png`.", ""])


def start_errors_section(r: dict, results: dict) -> list[str]:
    rows = [[k, f"({v['start'][0]:.2f}, {v['start'][1]:.2f})", v["feasible"],
             fmt(v["kappa_max"]), v["status"], fmt(v["max_lateral_error_m"])]
            for k, v in r.items()]
    return (["## Start positioning errors of 0.1 m (Fig. 5's question, hybrid path + MPC)", ""]
            + table(["error", "start", "plan feasible", "k_max (1/m)", "MPC status",
                      "max lat. error (m)"], rows))


def max_vehicle_section(r: dict, results: dict) -> list[str]:
    return ["## Largest car (Fig. 17): 4.45 x 1.84 m", "",
            f"Plan: feasible {fmt(r['plan']['feasible'])}, min clearance "
            f"{r['plan']['min_clearance_m']:.3f} m ({r['plan']['nearest_obstacle']}); kinematic "
            f"MPC {r['kinematic']['status']}, MuJoCo MPC {r['mujoco']['status']} (max lateral "
            f"error {r['mujoco']['max_lateral_error_m']:.4f} m); 0.1 m wider, the plan is "
            f"feasible: {fmt(r['wider_by_0.1m_plan_feasible'])}. Paper: 4.45 x 1.84 m is the "
            "largest car that parks.", "", "Figure: `figures/fig17_max_vehicle.png`.", ""]
