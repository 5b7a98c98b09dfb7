"""``report.md``: every number the paper reports beside the project's, with the reason for each
difference: each stage's section (the registry's ``Stage.section``), in the registry's order.
Works on partial results: sections whose stage has not run are listed as pending."""

from __future__ import annotations

from parksuite.experiments.report.markdown import inline_media
from parksuite.experiments.validate.registry import STAGES


def render_report(results: dict, *, laned: int = 0) -> str:
    """The report for whatever stages ``results`` holds (``laned``: how many stages ran side by
    side in the two lanes, for the stage-time line)."""
    lines = ["# parksuite validation report", "",
             "Paper: \"Parallel Parking Path Planning and Tracking Control Based on Simulated "
             "Annealing Algorithm\"; method as restated in docs/method.md. Every figure the "
             "paper reports is beside ours; where they differ the reason is given. Seed "
             f"{results.get('seed')}" + (" (quick run: no SA tuning of Np and ld)"
                                         if results.get("quick") else "") + ".", ""]
    reported = [s for s in STAGES if s.section]
    for stage in reported:
        if stage.name in results:
            lines += stage.render(results[stage.name], results)
    pending = [s.name for s in reported if s.name not in results]
    if pending:
        lines += [f"Pending stages: {', '.join(pending)}.", ""]
    if results.get("stages"):
        lines += ["Stage times (s): " + ", ".join(f"{k} {v}" for k, v in
                                                  results["stages"].items())
                  + (f"; total wall time {results['wall_s']} s (the first "
                     f"{laned} stages run in two lanes side by side)"
                     if "wall_s" in results else ""), ""]
    return inline_media("\n".join(lines) + "\n")
