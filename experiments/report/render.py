"""``report.md``: every number the paper reports beside the project's, with the reason for each
difference, one section per stage result in :data:`SECTIONS` (report order). Works on partial
results: sections whose stage has not run are listed as pending."""

from __future__ import annotations

from collections.abc import Callable

from parksuite.experiments.report import (
    sections_campaign,
    sections_matrix,
    sections_paper,
    sections_physics,
    sections_rare,
    sections_real_car,
)
from parksuite.experiments.report.markdown import inline_media

Section = Callable[[dict, dict], list[str]]  # (the stage's result, all results) -> lines

SECTIONS: tuple[tuple[str, Section], ...] = (
    ("planner", lambda r, _: sections_paper.planner_section(r)),
    ("vehicle", lambda r, _: sections_paper.vehicle_section(r)),
    ("tracking", lambda r, _: sections_paper.tracking_section(r)),
    ("steer_rate", lambda r, _: sections_paper.steer_rate_section(r)),
    ("start_errors", lambda r, _: sections_paper.start_errors_section(r)),
    ("max_vehicle", lambda r, _: sections_paper.max_vehicle_section(r)),
    ("mujoco", lambda r, _: sections_physics.mujoco_section(r)),
    ("apollo_kit", lambda r, _: sections_physics.apollo_kit_section(r)),
    ("third_tracker", lambda r, _: sections_physics.third_tracker_section(r)),
    ("friction", lambda r, _: sections_physics.friction_section(r)),
    ("verdicts", lambda r, _: sections_physics.verdicts_section(r)),
    ("real_car", lambda r, _: sections_real_car.real_car_section(r)),
    ("campaign", lambda r, _: sections_campaign.campaign_section(r)),
    ("rare", sections_rare.rare_section),
    ("start_map", lambda r, _: sections_campaign.start_map_section(r)),
    ("stops", lambda r, _: sections_campaign.stops_section(r)),
    ("matrix", lambda r, results: sections_matrix.matrix_section(r, results.get("iso_video"))),
)


def render_report(results: dict, *, laned: int = 0) -> str:
    """The report for whatever stages ``results`` holds (``laned``: how many stages ran side by
    side in the two lanes, for the stage-time line)."""
    lines = ["# parksuite validation report", "",
             "Paper: \"Parallel Parking Path Planning and Tracking Control Based on Simulated "
             "Annealing Algorithm\"; method as distilled in SPEC.md. Every figure the paper "
             "reports is beside ours; where they differ the reason is given. Seed "
             f"{results.get('seed')}" + (" (quick run: no SA tuning of Np and ld)"
                                         if results.get("quick") else "") + ".", ""]
    for key, section in SECTIONS:
        if key in results:
            lines += section(results[key], results)
    pending = [k for k, _ in SECTIONS if k not in results]
    if pending:
        lines += [f"Pending stages: {', '.join(pending)}.", ""]
    if results.get("stages"):
        lines += ["Stage times (s): " + ", ".join(f"{k} {v}" for k, v in
                                                  results["stages"].items())
                  + (f"; total wall time {results['wall_s']} s (the first "
                     f"{laned} stages run in two lanes side by side)"
                     if "wall_s" in results else ""), ""]
    return inline_media("\n".join(lines) + "\n")
