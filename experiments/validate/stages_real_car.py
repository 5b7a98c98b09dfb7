"""The real-car stage: the Apollo kit under ``apollo-kit-real`` (MPC and PP in MuJoCo, the
paper car under it scaled by length), each group of error sources alone on the same seeds, and
each group's sensitivity: the multiple of its magnitudes at which the median measured error
reaches the paper's 0.057 m. Seeds spread over every core
(:mod:`parksuite.experiments.validate.jobs`)."""

from __future__ import annotations

import math

import numpy as np

from parksuite.experiments import plots
from parksuite.experiments.validate.context import StageContext
from parksuite.experiments.validate.jobs import Job, RealCarJob, resolve, run_jobs
from parksuite.models import get_scenario
from parksuite.models.paper_numbers import PAPER
from parksuite.sim import VerdictLabel
from parksuite.sim.errors.profiles import ErrorProfile, load_profile

REAL_CAR_SEEDS = 30  # runs per row under apollo-kit-real (every row the same seeds)
SENSITIVITY_SEEDS = 8  # runs per multiple in the sensitivity ladder (kinematic loop)
QUICK_SEEDS = 4  # --quick: runs per row
QUICK_GROUPS = ("GNSS white noise", "actuation latency", "steering offset")  # --quick ladder
MULTIPLES = (1.0, 4.0, 16.0, 64.0)  # of each group's documented or assumed magnitudes
# the profile's error sources in groups, each group's magnitudes (section.key)
GROUPS: dict[str, tuple[str, ...]] = {
    "GNSS white noise": ("localisation.position_sigma_m",),
    "GNSS wander": ("localisation.wander_sigma_m",),
    "GNSS heading": ("localisation.heading_sigma_rad",),
    "GNSS bias walk": ("localisation.bias_walk_m_per_sqrt_s",),
    "GNSS latency": ("localisation.latency_s",),
    "wheel speed noise, resolution": ("odometry.speed_sigma_m_s", "odometry.speed_step_m_s"),
    "rolling radius": ("odometry.wheel_radius_error",),
    "steering report resolution": ("odometry.steer_step_rad",),
    "steering command resolution": ("actuation.steer_command_step_rad",),
    "actuation latency": ("actuation.latency_s",),
    "steering offset": ("actuation.steer_offset_rad",),
    "steering deadband, backlash": ("actuation.steer_deadband_rad",
                                    "actuation.steer_backlash_rad"),
    "drive, brake gains": ("actuation.drive_gain_error", "actuation.brake_gain_error"),
}
# the breakdown's coarser groups (MuJoCo, every seed of the whole profile's row)
BREAKDOWN: dict[str, tuple[str, ...]] = {
    "GNSS (white, wander, heading, bias walk, latency)": tuple(
        k for g in list(GROUPS)[:5] for k in GROUPS[g]),
    "odometry (wheel speed, rolling radius, steering report)": tuple(
        k for g in list(GROUPS)[5:8] for k in GROUPS[g]),
    "steering command resolution": GROUPS["steering command resolution"],
    "actuation latency": GROUPS["actuation latency"],
    "steering offset, deadband, backlash; drive, brake gains": tuple(
        k for g in list(GROUPS)[10:] for k in GROUPS[g]),
}
START_OFFSET = "start offset, nominal plan (apollo-kit-start-offset)"
METRICS = {"whole run": "max_lateral_error_m", "after 1 m": "max_lateral_error_after_1m_m"}


# ------------------------------------------------------------------ a real car's errors
def _percentile_of(values: np.ndarray, x: float) -> float:
    """The share of ``values`` below ``x``, %."""
    return float((values < x).mean() * 100.0)


def run_stats(runs: list[dict]) -> dict:
    """Pass count, failed criteria and, per metric (whole run, after the first metre), the true
    and measured p50 / p95 / max and where the paper's 0.057 m falls among the runs."""
    paper = PAPER["apollo_max_error_m"]
    failed: dict[str, int] = {}
    for r in runs:
        for c in r["criteria"]:
            if c["required"] and not c["pass"]:
                failed[c["name"]] = failed.get(c["name"], 0) + 1
    out: dict = {"n": len(runs),
                 "passed": sum(r["verdict"] == VerdictLabel.PASS for r in runs),
                 "failed_criteria": failed, "statuses": sorted({r["status"] for r in runs}),
                 "seeds": [r["seed"] for r in runs],
                 "mean_nees": float(np.nanmean([r.get("mean_nees", math.nan) for r in runs]))
                 if any("mean_nees" in r for r in runs) else None,
                 "final_position_p95_m": float(np.percentile(
                     [r["final_position_error_m"] for r in runs], 95))}
    for label, key in METRICS.items():
        for kind, prefix in (("true", ""), ("measured", "measured_")):
            v = np.array([r[prefix + key] for r in runs], dtype=float)
            v = v[np.isfinite(v)]
            out[f"{kind} {label}"] = (
                {"p50_m": float(np.median(v)), "p95_m": float(np.percentile(v, 95)),
                 "max_m": float(v.max()), "paper_percentile": _percentile_of(v, paper),
                 "all": v.tolist()} if v.size else None)
    return out


def _jobs(ctx: StageContext):
    jobs: list[RealCarJob] = []

    def job(scenario: str, profile: ErrorProfile, ctrl: str, seeds: range,
            sim: str = "mujoco", **kw) -> Job:
        jobs.append(RealCarJob(scenario, profile.to_dict(), ctrl, tuple(seeds), kw,
                               ctx.seed, sim))
        return Job(len(jobs) - 1)
    return jobs, job


def stage_real_car(ctx: StageContext) -> dict:
    """The Apollo kit under ``apollo-kit-real`` (MPC, PP, MPC with latency compensation; the
    paper car under the profile scaled by length), each group of sources alone on the same
    seeds, and the sensitivity ladder."""
    n = QUICK_SEEDS if ctx.quick else REAL_CAR_SEEDS
    seeds = range(ctx.seed, ctx.seed + n)
    kit = get_scenario("apollo-kit")
    prof = load_profile("apollo-kit-real")
    jobs, job = _jobs(ctx)
    out: dict = {"profile": prof.to_dict(), "provenance": prof.provenance(),
                 "seeds": [seeds.start, seeds.stop - 1]}
    out["apollo_kit"] = {"mpc": job("apollo-kit", prof, "mpc", seeds),
                         "pp": job("apollo-kit", prof, "pp", seeds),
                         "mpc_compensated": job("apollo-kit", prof, "mpc", seeds,
                                                compensate_latency=True)}
    factor = ctx.paper.vehicle.length / kit.vehicle.length
    scaled = prof.scaled(factor, name="apollo-kit-real scaled to the paper car")
    out["paper_scaled"] = {"factor": factor, "mpc": job("paper", scaled, "mpc", seeds)}
    # each group alone (MPC, MuJoCo, the same seeds as the whole profile's row)
    breakdown = {label: job("apollo-kit", prof.isolated(keys, name=label)[0], "mpc", seeds)
                 for label, keys in BREAKDOWN.items()}
    offset = load_profile("apollo-kit-start-offset")
    breakdown[START_OFFSET] = job("apollo-kit", offset.isolated(
        ("start.x_sigma_m", "start.y_sigma_m", "start.yaw_sigma_rad"), name=START_OFFSET)[0],
        "mpc", seeds)
    out["breakdown"] = breakdown
    out["sensitivity"] = _sensitivity_jobs(ctx, prof, job)
    out = resolve(out, [run_stats(runs) for runs in run_jobs(jobs)])
    out["sensitivity"] = {label: _crossing(rows) for label, rows in out["sensitivity"].items()}
    mpc, pp = out["apollo_kit"]["mpc"], out["apollo_kit"]["pp"]
    plots.plot_histograms(
        {f"{c} {k}": d[f"{k} whole run"]["all"] for c, d in (("MPC", mpc), ("PP", pp))
         for k in ("true", "measured")},
        PAPER["apollo_max_error_m"], "max lateral error (m)",
        f"Apollo kit in MuJoCo, apollo-kit-real, {n} seeds each",
        ctx.fig("real_car_apollo_kit.png"))
    return out


def _sensitivity_jobs(ctx: StageContext, prof: ErrorProfile, job) -> dict:
    """Per group, a ladder of multiples (kinematic loop, MPC, the same seeds throughout)."""
    seeds = range(ctx.seed, ctx.seed + (2 if ctx.quick else SENSITIVITY_SEEDS))
    multiples = (MULTIPLES[0], MULTIPLES[-1]) if ctx.quick else MULTIPLES
    out: dict = {}
    for label, keys in GROUPS.items():
        if ctx.quick and label not in QUICK_GROUPS:
            continue
        rows = []
        for m in multiples:
            p, held = prof.isolated(keys, m, name=f"{label} x{m:g}")
            rows.append({"multiple": m, "held_at_bound": held,
                         "stats": job("apollo-kit", p, "mpc", seeds, sim="kinematic")})
        out[label] = rows
    return out


def _crossing(rows: list[dict]) -> dict:
    """Where the median measured whole-run error crosses the paper's figure along the ladder:
    the multiple, interpolated in log-log between the two rungs around it (None if no rung of
    the ladder reaches it)."""
    paper = PAPER["apollo_max_error_m"]
    ladder = [(r["multiple"], r["stats"]["measured whole run"]["p50_m"]
               if r["stats"]["measured whole run"] else math.nan, r["held_at_bound"],
               r["stats"]["passed"], r["stats"]["n"]) for r in rows]
    crossing = None
    for (m0, e0, *_), (m1, e1, *_) in zip(ladder, ladder[1:], strict=False):
        if e0 >= paper:
            crossing = m0
            break
        if e1 >= paper and e0 > 0:
            t = (math.log(paper) - math.log(e0)) / (math.log(e1) - math.log(e0))
            crossing = math.exp(math.log(m0) + t * (math.log(m1) - math.log(m0)))
            break
    if crossing is None and ladder and ladder[0][1] >= paper:
        crossing = ladder[0][0]
    return {"ladder": [{"multiple": m, "measured_p50_m": e, "held_at_bound": h,
                        "passed": p, "n": n} for m, e, h, p, n in ladder],
            "multiple_for_paper": crossing}
