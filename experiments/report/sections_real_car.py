"""The report's section on a real car's errors: the Apollo kit under ``apollo-kit-real``, where
the paper's 0.057 m falls, which source the error comes from, and how large each source would
have to be to reach it."""

from __future__ import annotations

from parksuite.experiments.report.markdown import fmt, table
from parksuite.models.deferred import Deferred
from parksuite.models.paper_numbers import PAPER

stats = Deferred("scipy.stats")  # 0.5 s at every command's start otherwise

# what the suite cannot model and a real run has: the candidates for a gap to the paper's figure
UNMODELLED = (
    "the kit's real steering servo (its rate limit, overshoot and compliance under load: the "
    "MJCF's steering is an ideal position servo)",
    "the paper's own vehicle parameters (wheelbase, steer limit, overhangs: not published, "
    "inferred in docs/method.md) and its MPC weights on the kit",
    "RTK float or degraded fixes and jumps near walls and parked cars (the profile has a "
    "Gauss-Markov wander, not outages)",
    "the antenna lever arm and the frame in which the kit's error was logged (the paper does "
    "not say against which reference its 0.057 m was measured)",
    "the real surface (friction, slope, kerb) of the test site",
)


def consistency_band(runs: int, dof: int = 3) -> tuple[float, float]:
    """The 95 % band of the mean NEES over ``runs`` independent runs of a consistent filter
    with ``dof`` degrees of freedom (chi-square with runs * dof degrees, divided by runs)."""
    lo, hi = stats.chi2.ppf([0.025, 0.975], runs * dof)
    return float(lo / runs), float(hi / runs)


def real_car_verdict(mpc: dict) -> tuple[str, float]:
    """``matches`` where the paper's figure lies within the 5th-95th percentile of the measured
    whole-run maxima, else ``differs``; and that percentile (%)."""
    pct = mpc["measured whole run"]["paper_percentile"]
    return ("matches" if 5.0 <= pct <= 95.0 else "differs"), pct


def real_car_section(r: dict, results: dict) -> list[str]:
    paper = PAPER["apollo_max_error_m"]
    lo, hi = r["seeds"]
    lines = ["## A real car's errors: the Apollo kit under `apollo-kit-real` (MuJoCo)", "",
             f"Seeds {lo}-{hi}, the same seeds in every row. The path is planned from where the "
             "car believes it stopped (its first fix), as the paper ran its kit. True: the "
             "plant's state against the path; measured: the car's own estimate (an EKF of "
             "fixes, odometry and steering that also estimates the steering offset) against "
             "the path, the only one a real test can report. Each run gives its maximum lateral "
             "error over the whole run and after the first metre travelled (so that an error at "
             "the start is not mistaken for tracking).", ""]
    lines += _sources(r["profile"], r.get("provenance", {}))
    rows_in = [*[(f"Apollo kit, {k}", v) for k, v in r["apollo_kit"].items()],
               (f"paper car (x{r['paper_scaled']['factor']:.2f}), mpc", r["paper_scaled"]["mpc"])]
    for label in ("whole run", "after 1 m"):
        rows = [[name, f"{d['passed']}/{d['n']}",
                 *[fmt(d[f'{k} {label}'][q]) for k in ("true", "measured")
                   for q in ("p50_m", "p95_m")],
                 *[f"{d[f'{k} {label}']['paper_percentile']:.0f} %"
                   for k in ("true", "measured")]] for name, d in rows_in]
        lines += [f"Max lateral error, {label}:", ""]
        lines += table(["runs", "pass", "true p50 (m)", "true p95 (m)", "measured p50 (m)",
                        "measured p95 (m)", f"runs below {paper} m, true",
                        f"runs below {paper} m, measured"], rows)
    lines += _nees(r)
    lines += _breakdown(r)
    lines += _sensitivity(r)
    lines += _answer(r)
    return lines


def _nees(r: dict) -> list[str]:
    band = consistency_band(r["apollo_kit"]["mpc"]["n"])
    rows = [[k, fmt(d["mean_nees"], 3)] for k, d in r["apollo_kit"].items()
            if d.get("mean_nees") is not None]
    return ([f"The estimator's consistency: mean NEES of (x, y, yaw) over the runs (3 for a "
             f"consistent filter; the 95 % band for {r['apollo_kit']['mpc']['n']} runs is "
             f"{band[0]:.2f}-{band[1]:.2f}).", ""]
            + table(["runs", "mean NEES"], rows)) if rows else []


def _breakdown(r: dict) -> list[str]:
    mpc = r["apollo_kit"]["mpc"]
    rows = [["the whole profile", f"{mpc['passed']}/{mpc['n']}",
             mpc["true whole run"]["p50_m"], mpc["measured whole run"]["p50_m"],
             mpc["measured after 1 m"]["p50_m"], "-"]]
    for k, d in r["breakdown"].items():
        rows.append([k, f"{d['passed']}/{d['n']}", d["true whole run"]["p50_m"],
                     d["measured whole run"]["p50_m"], d["measured after 1 m"]["p50_m"],
                     ", ".join(f"{c} {n}" for c, n in d["failed_criteria"].items()) or "-"])
    return (["Each group of sources alone (Apollo kit, MPC, MuJoCo, the same seeds as the "
             "whole profile's row); the last row is the start error this suite used to apply "
             "(planned from the nominal start, the car placed 0.05 m and 1 deg off it, 1 "
             "sigma), which the paper's procedure does not have:", ""]
            + table(["source alone", "pass", "true p50, whole run (m)",
                     "measured p50, whole run (m)", "measured p50, after 1 m (m)",
                     "failed criteria"], rows))


def _sensitivity(r: dict) -> list[str]:
    sens = r["sensitivity"]
    if not sens:
        return []
    multiples = [s["multiple"] for s in next(iter(sens.values()))["ladder"]]
    rows = []
    for k, d in sens.items():
        cells = [fmt(s["measured_p50_m"]) + (" (held)" if s["held_at_bound"] else "")
                 for s in d["ladder"]]
        m = d["multiple_for_paper"]
        rows.append([k, *cells, f"x{m:.1f}" if m is not None else f"beyond x{multiples[-1]:g}"])
    n = next(iter(sens.values()))["ladder"][0]["n"]
    return ([f"Sensitivity: each group alone, its magnitudes times a multiple (kinematic loop, "
             f"MPC, {n} seeds), the median measured whole-run error; the last column is the "
             f"multiple at which it reaches {PAPER['apollo_max_error_m']} m (interpolated in "
             "log-log between rungs; 'held' marks a value held at its bound: latencies 1 s, "
             "fractions 0.9):", ""]
            + table(["source", *[f"x{m:g} (m)" for m in multiples], "multiple for 0.057 m"],
                    rows))


def _answer(r: dict) -> list[str]:
    paper = PAPER["apollo_max_error_m"]
    mpc = r["apollo_kit"]["mpc"]
    verdict, pct = real_car_verdict(mpc)
    reach = {k: d["multiple_for_paper"] for k, d in r["sensitivity"].items()}
    at_one = [k for k, m in reach.items() if m is not None and m <= 1.0]
    nearest = min(((m, k) for k, m in reach.items() if m is not None), default=None)
    text = (f"Where the real kit's {paper} m falls: {pct:.0f} % of the MPC runs measure less "
            f"over the whole run ({mpc['measured after 1 m']['paper_percentile']:.0f} % after "
            f"the first metre; true {mpc['true whole run']['paper_percentile']:.0f} %). The "
            "paper's figure most likely is the whole-run maximum as the kit measured it: the "
            "paper reports one maximum of one run, logged by the kit's own localisation, and "
            "planned from where the car stood, so there was no start offset to exclude. ")
    if verdict == "matches":
        text += "It lies inside the measured distribution."
    else:
        text += ("It lies outside the measured distribution, so the summary says *differs*. "
                 + ("No group of sources reaches it at its documented or assumed magnitude"
                    if not at_one else f"{', '.join(at_one)} reach it alone")
                 + (f"; the nearest is {nearest[1]} at x{nearest[0]:.1f}" if nearest else "")
                 + ". Candidate causes the suite cannot model: " + "; ".join(UNMODELLED) + ".")
    return [text + " Figure `figures/real_car_apollo_kit.png`.", ""]


def _sources(profile: dict, provenance: dict) -> list[str]:
    """Each magnitude of the profile with its source or the reason it is assumed."""
    rows = []
    for key, entry in provenance.items():
        section, _, name = key.partition(".")
        value = profile[section][name]
        if entry["kind"] == "source":
            what = (f"{entry['document']}, {entry['section']}: {entry['figure']} "
                    f"({entry['derivation']})")
        else:
            what = entry.get("reason", "-")
        rows.append([key, f"{value:g}" if isinstance(value, float) else str(value),
                     entry["kind"], what])
    if not rows:
        return []
    n_doc = sum(r[2] == "source" for r in rows)
    return (["Where each magnitude comes from (`sim/errors/sources.py`): "
             f"{n_doc} of {len(rows)} rest on a document, the other {len(rows) - n_doc} are "
             "assumed (or unsourced), and a claim about the real car rests on those "
             "assumptions as much as on the documents.", ""]
            + table(["magnitude", "value", "kind", "source, or why assumed"], rows))
