"""The real-car stage: the Apollo kit in MuJoCo under ``apollo-kit-real`` (MPC and PP, with and
without latency compensation), the paper car under it scaled by length, and each error source
alone; seeds spread over every core (:mod:`experiments.validate.jobs`)."""

from __future__ import annotations

import dataclasses

import numpy as np

from experiments import plots
from experiments.paper import PAPER
from experiments.validate.context import StageContext
from experiments.validate.jobs import Job, RealCarJob, resolve, run_jobs
from models import get_scenario
from sim import VerdictLabel
from sim.errors import Actuation, Localisation, Odometry, StartErrors, load_profile

REAL_CAR_SEEDS = 30  # runs per controller under apollo-kit-real


SOURCE_SEEDS = 8  # runs per error source alone (MPC) in the breakdown


# ------------------------------------------------------------------ a real car's errors
def run_stats(runs: list[dict]) -> dict:
    true = np.array([r["max_lateral_error_m"] for r in runs])
    meas = np.array([r["measured_max_lateral_error_m"] for r in runs])
    verdicts = [r["verdict"] for r in runs]
    failed: dict[str, int] = {}
    for r in runs:
        for c in r["criteria"]:
            if c["required"] and not c["pass"]:
                failed[c["name"]] = failed.get(c["name"], 0) + 1
    return {"n": len(runs), "passed": verdicts.count(VerdictLabel.PASS), "failed_criteria": failed,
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


def stage_real_car(ctx: StageContext) -> dict:
    """The Apollo kit in MuJoCo under ``apollo-kit-real`` (MPC and PP, each with and without
    latency compensation), the paper car under the same profile scaled by length, and each error
    source alone."""
    n = max(6, REAL_CAR_SEEDS // 3) if ctx.quick else REAL_CAR_SEEDS
    seeds = range(ctx.seed, ctx.seed + n)
    kit = get_scenario("apollo-kit")
    prof = load_profile("apollo-kit-real")
    jobs: list[RealCarJob] = []  # run below, all together

    def job(scenario: str, profile, ctrl: str, seeds: range, **kw) -> Job:
        jobs.append(RealCarJob(scenario, profile.to_dict(), ctrl, tuple(seeds), kw,
                               ctx.seed))
        return Job(len(jobs) - 1)

    out: dict = {"profile": prof.to_dict(), "provenance": prof.provenance(),
                 "seeds": [seeds.start, seeds.stop - 1]}
    kit_runs = {"mpc": job("apollo-kit", prof, "mpc", seeds),
                "pp": job("apollo-kit", prof, "pp", seeds),
                "mpc_compensated": job("apollo-kit", prof, "mpc", seeds,
                                       compensate_latency=True),
                "pp_compensated": job("apollo-kit", prof, "pp", seeds,
                                      compensate_latency=True)}
    out["apollo_kit"] = kit_runs
    factor = ctx.paper.vehicle.length / kit.vehicle.length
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
    src_seeds = range(ctx.seed, ctx.seed + (4 if ctx.quick else SOURCE_SEEDS))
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
    out = resolve(out, [run_stats(runs) for runs in run_jobs(jobs)])
    kit_runs = out["apollo_kit"]
    plots.plot_histograms(
        {"MPC true": kit_runs["mpc"]["true_all"], "MPC measured":
         kit_runs["mpc"]["measured_all"], "PP true": kit_runs["pp"]["true_all"],
         "PP measured": kit_runs["pp"]["measured_all"]},
        PAPER["apollo_max_error_m"], "max lateral error (m)",
        f"Apollo kit in MuJoCo, apollo-kit-real, {n} seeds each",
        ctx.fig("real_car_apollo_kit.png"))
    return out
