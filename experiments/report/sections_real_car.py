"""The report's section on a real car's errors: the Apollo kit under ``apollo-kit-real``."""

from __future__ import annotations

from experiments.paper import PAPER
from experiments.report.markdown import table


def real_car_section(r: dict) -> list[str]:
    paper = PAPER["apollo_max_error_m"]
    lines = ["## A real car's errors: the Apollo kit under `apollo-kit-real` (MuJoCo)", "",
             f"Seeds {r['seeds'][0]}-{r['seeds'][1]}. The profile's magnitudes come from "
             "published specifications of the kit's class of RTK GNSS/INS, CAN chassis and "
             "steering actuator (README, Error profiles), never fitted to the paper's "
             f"{paper} m. True: the plant's state against the path; measured: the car's own "
             "estimate (EKF of fixes, odometry and steering) against the path, the only one a "
             "real test can report.", ""]
    lines += _sources(r["profile"], r.get("provenance", {}))
    rows = []
    for label, d in [*[(f"Apollo kit, {k}", v) for k, v in r["apollo_kit"].items()],
                     *[(f"paper car (x{r['paper_scaled']['factor']:.2f}), {k}",
                        r["paper_scaled"][k]) for k in ("mpc", "pp")]]:
        rows.append([label, f"{d['passed']}/{d['n']}", d["true_p50_m"], d["true_p95_m"],
                     d["measured_p50_m"], d["measured_p95_m"],
                     f"{d['paper_percentile_measured']:.0f} %",
                     ", ".join(f"{k} {v}" for k, v in d["failed_criteria"].items()) or "-"])
    lines += table(["runs", "pass", "max lat. err. true p50 (m)", "true p95 (m)",
                     "measured p50 (m)", "measured p95 (m)",
                     f"share of runs below the paper's {paper} m", "failed criteria"], rows)
    lines += ["Each source alone (Apollo kit, MPC) and the localisation noise scaled "
              "(start error off):", ""]
    rows = [[k, f"{d['passed']}/{d['n']}", d["true_p50_m"], d["measured_p50_m"],
             ", ".join(f"{c} {n}" for c, n in d["failed_criteria"].items()) or "-"]
            for k, d in {**r["sources"], **{f"localisation sigma {k}": v for k, v in
                                            r["localisation_scaled"].items()}}.items()]
    lines += table(["source", "pass", "true p50 (m)", "measured p50 (m)", "failed criteria"],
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
    return (["Where each magnitude comes from (`sim/error_sources.py`): "
             f"{n_doc} of {len(rows)} rest on a document, the other {len(rows) - n_doc} are "
             "assumed (or unsourced), and a claim about the real car rests on those "
             "assumptions as much as on the documents.", ""]
            + table(["magnitude", "value", "kind", "source, or why assumed"], rows))
