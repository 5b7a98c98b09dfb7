"""The report's summary of claims: each paper figure against ours (``matches`` within
``MATCH_REL``, else ``differs`` with the reason), and each pass/fail result of the standards'
criteria."""

from __future__ import annotations

from parksuite.experiments.report.sections_real_car import real_car_verdict
from parksuite.models.paper_numbers import PAPER
from parksuite.planner.plugin_loader import short
from parksuite.sim import VerdictLabel

MATCH_REL = 0.05  # a figure within 5 % of the paper's "matches" (the page states the rule)


def _rel(ours: float | None, paper: float) -> str:
    if ours is None:
        return "differs"
    return "matches" if abs(ours - paper) <= MATCH_REL * abs(paper) else "differs"


def _assumed_note(provenance: dict) -> str:
    """How much of the real-car claim rests on assumed magnitudes (named as such)."""
    if not provenance:
        return ""
    assumed = [k for k, v in provenance.items() if v["kind"] != "source"]
    return (f"; {len(assumed)} of {len(provenance)} of the profile's magnitudes are assumed, "
            "not sourced (see the real-car section): the comparison rests on assumed inputs "
            "as much as on documented ones")


def _real_car_claim(results: dict) -> list[tuple[str, str, str, str, str]]:
    """The Apollo kit's real 0.057 m against the measured distribution under
    ``apollo-kit-real``."""
    out: list[tuple[str, str, str, str, str]] = []
    rc = results.get("real_car", {}).get("apollo_kit", {}).get("mpc")
    if rc and rc.get("measured whole run"):
        verdict, pct = real_car_verdict(rc)
        m = rc["measured whole run"]
        out.append(("Apollo kit max tracking error, real car (sec. 5.2), m",
                    f"{PAPER['apollo_max_error_m']:.3f}",
                    f"measured p50 {m['p50_m']:.3f}, p95 {m['p95_m']:.3f} "
                    f"({pct:.0f} % of runs below the paper's)", verdict,
                    "within the 5th-95th percentile of the measured whole-run maxima under "
                    "apollo-kit-real counts as matching"
                    + ("" if verdict == "matches" else "; candidate causes the suite cannot "
                       "model are in the real-car section")
                    + _assumed_note(results["real_car"].get("provenance", {}))))
    return out


def claims(results: dict) -> list[tuple[str, str, str, str, str]]:
    """(claim, paper, ours, verdict, note) for the summary: each paper figure against ours
    (``matches`` within ``MATCH_REL``, else ``differs`` with the report's reason), and each
    pass/fail result of the standards' criteria."""
    out: list[tuple[str, str, str, str, str]] = []
    pl = results.get("planner", {}).get("plan")
    if pl:
        out.append(("SA blend weight w1 (Table 1)", f"{PAPER['w1']:.3f}", f"{pl['w1']:.3f}",
                    _rel(pl["w1"], PAPER["w1"]), "the vehicle table is inferred (docs/method.md)"))
    rng = results.get("planner", {}).get("start_range", {}).get("optimal_w1")
    if rng:
        lo, hi = PAPER["start_range"]
        ok = abs(rng["min"] - lo) <= 0.05 and abs(rng["max"] - hi) <= 0.05
        out.append(("feasible start x (Figs. 10-11), m", f"{lo:.2f}-{hi:.2f}",
                    f"{rng['min']:.3f}-{rng['max']:.3f}", "matches" if ok else "differs",
                    "within 0.05 m counts as matching; ends bound by curvature and the car ahead"))
    tr = results.get("tracking", {})
    for ctrl in ("mpc", "pp"):
        if ctrl in tr and "max_lateral_error_m" in tr[ctrl]:
            ours, paper = tr[ctrl]["max_lateral_error_m"], PAPER[ctrl]["max_lateral_error_m"]
            out.append((f"{ctrl.upper()} max lateral error, kinematic (Fig. 16a), m",
                        f"{paper:.4f}", f"{ours:.4f}", _rel(ours, paper),
                        "see the tracking section"))
    out += _real_car_claim(results)
    rows = results.get("verdicts", {}).get("rows", [])
    if rows:
        n_pass = sum(r["verdict"] == VerdictLabel.PASS for r in rows)
        out.append(("built-in nominal runs against GB/T 41630-2022", "-",
                    f"{n_pass}/{len(rows)} pass", "pass" if n_pass == len(rows) else "fail",
                    "kerb gap shown, not required, for the paper's goal margins"))
    for name, camp in results.get("campaign", {}).items():
        for ctrl, d in camp.get("controllers", {}).items():
            lo, hi = d.get("ci95") or (float("nan"), float("nan"))
            label = short(ctrl) if ":" in ctrl else ctrl.upper()
            out.append((f"campaign {name}, {label} (MuJoCo, apollo-kit-real style)", "-",
                        f"{d['passed']}/{d['runs']} pass ({100 * d['success_rate']:.1f} %, "
                        f"95 % {d.get('ci95_method', 'interval')} {100 * lo:.1f}-"
                        f"{100 * hi:.1f} %)", "rate",
                        "a success rate under sampled errors, not a single verdict; the "
                        "failures are in the campaign section"))
    tt = results.get("third_tracker", {})
    for case in ("paper/mujoco", "apollo-kit/mujoco"):
        if case in tt:
            d = {k: tt[case][k] for k in ("mpc", "pp", "stanley")}
            out.append((f"Stanley plugin, {case} (max lateral error, m)", "-",
                        f"{d['stanley']['max_lateral_error_m']:.4f} (MPC "
                        f"{d['mpc']['max_lateral_error_m']:.4f}, PP "
                        f"{d['pp']['max_lateral_error_m']:.4f})", d["stanley"]["verdict"],
                        "a tracker loaded through the plugin interface, untuned"))
    st = results.get("stops")
    if st:
        for ctrl in ("mpc", "pp"):
            if ctrl in st:
                d = st[ctrl]
                out.append((f"parking from {d['stops']} stops, {ctrl.upper()} (MuJoCo)", "-",
                            f"{d['passed']}/{d['stops']} pass", "pass" if d["passed"]
                            == d["stops"] else "fail", "the paper parks from one window only"))
    mx = results.get("matrix")
    if mx:
        for key, d in mx["smallest_passing_d_m"].items():
            tested = ("3.0 m slot only (L + 1.57 m)" if key.startswith("apollo-kit")
                      else "7.0 m slot only (L + 2.7 m)")
            out.append((f"smallest slot L + d that parks: {key}", tested,
                        "none" if d is None else f"d = {d:.3f} m",
                        "pass" if d is not None else "fail",
                        "ISO 16787 depth, with the scenario's kerb (matrix section)"))
        for c in mx.get("iso_without_kerb", []):
            gears = c.get("gear_changes")
            out.append((f"ISO 16787 slot without a kerb: {c['vehicle']}, {c['planner']}", "-",
                        c["verdict"], c["verdict"],
                        f"{gears:.0f} gear changes" if gears is not None else "no path"))
    return out
