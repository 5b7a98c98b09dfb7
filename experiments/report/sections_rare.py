"""Report sections of the rare-event stage: the failure probabilities beside the plain
campaign's rate, the subset levels' thresholds, and the falsification's worst case."""

from __future__ import annotations

from parksuite.experiments.report.markdown import table


def _campaign_rate(campaign: dict | None, name: str, controller: str) -> str:
    """The plain campaign's failure rate for the same car and controller, with its Wilson
    95 % interval, or why there is none."""
    cd = ((campaign or {}).get(name) or {}).get("controllers", {}).get(controller)
    if not cd:
        return "not run"
    lo, hi = cd["ci95"]  # of the success rate
    fails = cd["runs"] - cd["passed"]
    return (f"{fails}/{cd['runs']} = {100 * (1 - cd['success_rate']):.2f} % "
            f"[{100 * (1 - hi):.2f}, {100 * (1 - lo):.2f}]")


def _trust(d: dict | None) -> str:
    """The diagnostics' verdict on an estimate's interval, with the reasons where it is not
    to be trusted."""
    if d is None:
        return "-"
    if d["reliable"]:
        return "reliable" + "".join(f"; {n}" for n in d["notes"])
    return "UNRELIABLE: " + "; ".join(d["unreliable"])


def rare_section(r: dict, results: dict) -> list[str]:
    lines = ["## Rare failures: subset simulation and falsification (MuJoCo)", "",
             "The campaign stage's probability model (`apollo-kit-real`, for the paper car "
             "scaled by length; the actuation latency and the localisation noise uniform from "
             "zero to twice the profile's), mapped from standard normal space, with each run's "
             "own noise (its seed) a coordinate too; the limit state is each run's graded "
             "tracking margin. Subset simulation (Au and Beck 2001) with "
             f"{r['level_size']} runs per level and at most {r['max_levels']} levels past the "
             "first (a budget for `make run`); where no run failed, p is given as its one-sided "
             "95 % upper bound (zero failures in the last level's runs, times the levels' "
             "product). The plain campaign (200 Halton samples, same model) beside it. "
             "Records in `rare/` (`parksuite replay rare/FOLDER --run K`); a full-size "
             "estimate: `parksuite rare --spec SPEC.toml --method subset --level-size 500 "
             "--budget 5000 --out DIR` (docs/campaigns.md, rare failures).", ""]
    rows = []
    for key, e in r["estimates"].items():
        name, controller = key.split("/")
        lo, hi = e["ci95"]
        p_text = f"< {hi:.2g} (none failed)" if e["p"] == 0 else f"{e['p']:.3g}"
        rows.append([name, controller, e["method"], str(e["runs"]), p_text,
                     "-" if e["cov"] is None or e["cov"] == float("inf") else f"{e['cov']:.2f}",
                     f"[{lo:.3g}, {hi:.3g}]", str(e["failures"]),
                     ", ".join(f"{b:.4g}" for b in e["levels"]),
                     _campaign_rate(results.get("campaign"), name, controller),
                     _trust(e.get("diagnostics"))])
    lines += table(["car", "controller", "method", "runs", "p", "CoV", "95 % interval",
                    "failing runs", "level thresholds (margin)", "campaign's failure rate",
                    "diagnostics"], rows)
    lines += ["The 95 % interval is drawn from the CoV were the levels fully correlated (Au "
              "and Beck's bound; the CoV column takes them as independent). An estimate whose "
              "own runs show its interval cannot be trusted (chains that barely moved, few "
              "seeds or lineages) is marked UNRELIABLE with the reason (docs/campaigns.md, "
              "diagnostics).", ""]
    f = r.get("falsify")
    if f:
        w = f["worst"][0]
        lines += [f"Falsification (CMA-ES, {f['runs']} runs in {f['generations']} generations, "
                  f"{f['failures']} failing): best margin per generation "
                  + ", ".join(f"{m:.4g}" for m in f["best_per_generation"])
                  + f". Worst case: run {w['index']}, margin {w['tracking_margin']:.4g} "
                  f"({w['status']}, {w['verdict']}), "
                  + ", ".join(f"{k.rsplit('.', 1)[-1]} = {v:.4g}" for k, v in
                              w["params"].items()) + ".", ""]
    video = results.get("rare_video")
    if video and video.get("file"):
        lines += [f"Video of the worst case, replayed from its record: `{video['file']}` "
                  f"(verdict {video['verdict']}"
                  + ("" if video["same_as_record"] else ", DIFFERENT from the record") + ").",
                  ""]
    return lines
