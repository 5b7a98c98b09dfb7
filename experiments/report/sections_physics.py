"""Report sections of the physics runs: the paper scenario and the Apollo kit in MuJoCo,
friction, the verdicts of the nominal runs, and the third tracker."""

from __future__ import annotations

from parksuite.experiments.report.markdown import fmt, table
from parksuite.models.paper_numbers import PAPER


def _mujoco_table(r: dict, title: str, paper_note: str) -> list[str]:
    keys = ["status", "max_lateral_error_m", "mean_lateral_error_m", "final_position_error_m",
            "max_steer_error_rad", "max_yaw_error_rad", "final_yaw_rad", "min_clearance_m",
            "max_slip_angle_rad", "max_wheel_speed_slip", "max_wheel_steer_tracking_error_rad",
            "real_time_factor"]
    rows = [[k, fmt(r["mpc_kinematic"].get(k)), fmt(r["mpc"].get(k)), fmt(r["pp_kinematic"].get(k)),
             fmt(r["pp"].get(k))] for k in keys]
    return ([f"## {title}", ""]
            + table(["metric", "MPC kinematic", "MPC MuJoCo", "PP kinematic", "PP MuJoCo"],
                     rows) + [paper_note, ""])


def _video(r: dict) -> str:
    v = r.get("video")
    if not v:
        return ""
    return (f" Video `{v['path']}`: {v['frames']} frames at 640x480, {v.get('fps', 30):g} fps, "
            "run and rendered "
            f"in {v['wall_s']:.1f} s ({v['frames_per_s']:.1f} frames/s including the physics).")


def friction_section(r: dict, results: dict) -> list[str]:
    rows = [[fmt(x["friction"], 2), x["mpc"]["status"], fmt(x["mpc"]["max_lateral_error_m"]),
             fmt(x["mpc"]["max_slip_angle_rad"]), x["pp"]["status"],
             fmt(x["pp"]["max_lateral_error_m"])] for x in r["rows"]]
    return (["## MuJoCo robustness: tyre-road friction", ""]
            + table(["friction", "MPC status", "MPC max lat. error (m)", "MPC max slip (rad)",
                      "PP status", "PP max lat. error (m)"], rows)
            + ["Cornering at 1 m/s on a 6 m radius needs a friction of only about 0.02, but "
               "pulling away the PID saturates at full drive (3 m/s^2 on the rear wheels, "
               "which carry about 45 % of the weight) and no traction control is modelled: "
               "once the friction cannot carry that, the rear wheels spin, the car slides and "
               "the run ends in a collision, reported as such. Above that, friction does not "
               "change the results (no tyre saturates).", ""])


def verdicts_section(r: dict, results: dict) -> list[str]:
    lines = ["## Verdicts of the nominal runs (GB/T 41630-2022, ISO 16787)", "",
             "Every run is judged against the criteria of `models/criteria.py`; `status` says how "
             "the run ended, `verdict` whether it met the required criteria, `margin` the "
             "smallest normalised slack of those (negative: one failed). Criteria that a "
             "scenario does not require are still computed; they are listed as shown-failing.",
             ""]
    lines += table(["run", "scenario", "sim", "status", "verdict", "margin", "failed (required)",
                     "failing, not required"],
                    [[x["run"], x["scenario"], x["sim"], x["status"], x["verdict"], x["margin"],
                      ", ".join(x["failed"]) or "-", ", ".join(x["shown_failing"]) or "-"]
                     for x in r["rows"]])
    lines += [f"- {name}: {note}" for name, note in r["notes"].items() if note] + [""]
    return lines


def third_tracker_section(r: dict, results: dict) -> list[str]:
    lines = ["## A third tracker through the plugin interface: Stanley", "",
             f"`{r['spec']}`, loaded by its module path as any user's installed plugin "
             "would be: Stanley's front-axle law on forward segments (Thrun et al. 2006), the "
             "rear-wheel-feedback law in reverse (Paden et al. 2016; Stanley's law is unstable "
             "with the steered axle trailing, see the example's docstring). Not tuned to this "
             "scenario: its gains follow from the wheelbase alone. Same plan for all three "
             "trackers.", ""]
    rows = []
    for case, row in r.items():
        if case == "spec":
            continue
        for key, label in (("mpc", "MPC"), ("pp", "PP"), ("stanley", "Stanley")):
            d = row[key]
            rows.append([case, label, d["status"], d["verdict"], d["max_lateral_error_m"],
                         d["max_yaw_error_rad"], d["final_position_error_m"], d["duration_s"]])
    lines += table(["scenario/sim", "tracker", "status", "verdict", "max lat. err. (m)",
                     "max yaw err. (rad)", "final pos. err. (m)", "time (s)"], rows)
    return lines


def mujoco_section(r: dict, results: dict) -> list[str]:
    return _mujoco_table(r, "Physics: paper scenario in MuJoCo",
                         "The paper's simulation is kinematic only; MuJoCo adds tyre "
                         "contact, steering-servo dynamics and a drivetrain. Real-time "
                         "factors are for single headless runs, which this kind of machine's "
                         "speed drift moves by up to 1.6x (benchmarks/bench_mujoco.py "
                         "gives medians over interleaved rounds). Figure "
                         "`figures/mujoco_paper_mpc.png`." + _video(r))


def apollo_kit_section(r: dict, results: dict) -> list[str]:
    worst = max(r["mpc"]["max_lateral_error_m"], r["pp"]["max_lateral_error_m"])
    return _mujoco_table(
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
