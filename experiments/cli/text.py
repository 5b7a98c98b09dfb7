"""The commands' text summaries (what they print without ``--json``), in one place."""

from __future__ import annotations

import math

from parksuite.experiments.matrix import MAX_GEAR_CHANGES, combo_key
from parksuite.planner import StartOutcome
from parksuite.planner.plugin_loader import short


def plan_summary(d: dict) -> str:
    c = d["curves"]
    lines = [
        f"scenario {d['scenario']}: start ({d['start'][0]:.3f}, {d['start'][1]:.3f}) m -> "
        f"goal ({d['goal'][0]:.3f}, {d['goal'][1]:.3f}) m",
        "quintic  a0..a5 = " + ", ".join(f"{a:.6g}" for a in d["quintic"]),
        "sigmoid  b0..b3 = " + ", ".join(f"{b:.4f}" for b in d["sigmoid"]),
        f"w1 (SA) = {d['w1']:.4f}, J1 = {d['J1']:.6f} at iteration {d['sa_best_iteration']}; "
        f"exact minimiser w1 = {d['w1_exact']:.4f}, J1 = {d['J1_exact']:.6f}",
        "curvature |k| start / goal / max (1/m):",
    ]
    for name in ("quintic", "sigmoid", "hybrid"):
        s = c[name]
        lines.append(f"  {name:8s} {s['kappa_start']:.4f} / {s['kappa_goal']:.4f} / "
                     f"{s['kappa_max']:.4f}")
    lines.append(f"curvature limit {d['kappa_limit']:.4f} 1/m: "
                 f"{'ok' if d['curvature_ok'] else 'EXCEEDED'}")
    lines.append(f"min clearance {d['min_clearance_m']:.3f} m ({d['nearest_obstacle']}): "
                 f"{'collision free' if d['collision_free'] else 'COLLISION'}")
    lines.append(f"path length {d['path_length_m']:.3f} m; feasible: {d['feasible']}"
                 + (f" ({d['reason']})" if d["reason"] else ""))
    if "start_x_range" in d:
        r = d["start_x_range"]
        lines.append(f"feasible start x: {r['min']:.3f} m ({r['binds_min']}) to "
                     f"{r['max']:.3f} m ({r['binds_max']}) at y = {r['start_y']:.3f} m"
                     if "min" in r else f"feasible start x: none ({r['reason']})")
    if "plot" in d:
        lines.append(f"plot: {d['plot']}")
    return "\n".join(lines) + "\n"


def search_summary(d: dict) -> str:
    """A segmented plan as text: the search's, or a planner plugin's (no search to report)."""
    se = d.get("search")
    lines = [
        f"scenario {d['scenario']}: start ({d['start'][0]:.3f}, {d['start'][1]:.3f}) m, "
        f"{d['start_yaw']:+.3f} rad -> goal ({d['goal'][0]:.3f}, {d['goal'][1]:.3f}) m "
        f"(goal from {d['goal_source']})",
        f"planner {d['planner']}: {se['stop']} after {se['expansions']} expansions in "
        f"{se['time_s']:.2f} s" if se else f"planner {d['planner']} (a plugin)",
    ]
    if d["segments"]:
        lines.append(f"{len(d['segments'])} segments, {d['gear_changes']} gear changes, "
                     f"path length {d['path_length_m']:.3f} m, max |kappa| "
                     f"{d['kappa_max']:.4f} of {d['kappa_limit']:.4f} 1/m, min clearance "
                     f"{d['min_clearance_m']:.3f} m ({d['nearest_obstacle']})")
        hows = d.get("smoothing") or [""] * len(d["segments"])
        for k, (seg, how) in enumerate(zip(d["segments"], hows, strict=True)):
            lines.append(f"  {k + 1:2d} {seg['direction']:8s} {seg['length_m']:6.3f} m  {how}")
    lines.append(f"feasible: {d['feasible']}" + (f" ({d['reason']})" if d["reason"] else ""))
    if "plot" in d:
        lines.append(f"plot: {d['plot']}")
    return "\n".join(lines) + "\n"


def criteria_table(criteria: list[dict]) -> list[str]:
    """The verdict's criteria as aligned text rows."""
    rows = [f"  {'criterion':16s} {'actual':>10s} {'limit':>15s} {'unit':6s} result"]
    for c in criteria:
        lim = c["limit"]
        lim_s = f"[{lim[0]:.3g}, {lim[1]:.3g}]" if isinstance(lim, list) else f"{lim:.4g}"
        res = ("pass" if c["pass"] else "FAIL") + ("" if c["required"] else " (not required)")
        rows.append(f"  {c['name']:16s} {c['actual']:10.4g} {lim_s:>15s} {c['unit']:6s} {res}")
    return rows


def track_summary(d: dict) -> str:
    head = (f"{d['controller']} on {d['scenario']} ({d['sim']}, errors {d['errors']}): "
            f"{d['status']}" + (f" ({d['reason']})" if d.get("reason") else ""))
    lines = [head, f"verdict {d['verdict'].upper()} (margin {d['margin']:+.3f})"]
    lines += criteria_table(d["criteria"])
    for key, val in d.items():
        if key in ("controller", "sim", "scenario", "status", "reason", "verdict", "margin",
                   "criteria", "errors") or val is None:
            continue
        lines.append(f"  {key:30s} {val:.6g}" if isinstance(val, float) else
                     f"  {key:30s} {val}")
    return "\n".join(lines) + "\n"


def campaign_summary(summary: dict) -> str:
    """The summary as a few human lines."""
    lines = [f"campaign {summary['name']}: {summary['done']} runs of {summary['n']} samples x "
             f"{len(summary['controllers'])} controller(s), {summary['sim']}, errors "
             f"{summary['errors']}" + (f" (stopped: {summary['stopped']})"
                                       if summary["stopped"] else "")]
    for c, d in summary["controllers"].items():
        c = short(c)
        if not d["runs"]:
            lines.append(f"  {c}: no runs")
            continue
        lo, hi = d["ci95"]
        line = (f"  {c}: {d['passed']}/{d['runs']} pass, success {100 * d['success_rate']:.1f} % "
                f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)")
        if "failure_rate_upper95" in d:
            line += f"; failure rate < {100 * d['failure_rate_upper95']:.2f} % (95 %)"
        lines.append(line)
        if d["failed_criteria"]:
            lines.append("    failed: " + ", ".join(f"{k} {v}" for k, v in
                                                    d["failed_criteria"].items()))
        m = d["metrics"]["max_lateral_error_m"]
        if m["p50"] is not None:
            lines.append(f"    max lateral error p50 {m['p50']:.4f} m, p95 {m['p95']:.4f} m, "
                         f"max {m['max']:.4f} m")
        for ce in d["counterexamples"][:3]:
            params = ", ".join(f"{k} {v:.4g}" for k, v in ce["params"].items())
            lines.append(f"    worst: run {ce['index']} ({ce['status']}, "
                         f"{', '.join(ce['failed']) or '-'}) {params}")
    for p in summary.get("paired_all") or ([summary["paired"]] if "paired" in summary else []):
        a, b = short(p["a"]), short(p["b"])
        lines.append(f"  paired {a} - {b}: {100 * p['difference']:+.1f} points "
                     f"(95 % CI {100 * p['ci95'][0]:+.1f} to {100 * p['ci95'][1]:+.1f}); "
                     f"only {a} passed {p['only_a']}, only {b} {p['only_b']}, "
                     f"McNemar p = {p['mcnemar_p']:.3g}")
    return "\n".join(lines) + "\n"


def map_text(result: dict) -> str:
    c = result["counts"]
    lines = [f"start map of {result['scenario']}: {len(result['cells'])} cells, "
             + ", ".join(f"{k} {v}" for k, v in c.items() if v)]
    feas = [r for r in result["cells"] if r["outcome"] == StartOutcome.FEASIBLE]
    if feas:
        xs = [r["x"] for r in feas]
        ys = [r["y"] for r in feas]
        lines.append(f"  feasible starts span x {min(xs):.3f}-{max(xs):.3f} m, "
                     f"y {min(ys):.3f}-{max(ys):.3f} m")
    if "tracked" in result:
        t = result["tracked"]
        lines.append(f"  tracked ({t['controller']}, {t['sim']}): {t['passed']}/{t['runs']} "
                     "feasible cells pass")
    return "\n".join(lines) + "\n"


def _fmt(v, spec: str) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def matrix_text(result: dict) -> str:
    """One line per cell and the smallest passing d per combination."""
    lines = [f"{'vehicle/planner/controller':32s} {'d':>5s} {'slot m':>6s} {'depth':5s} "
             f"{'kerb':7s} "
             f"{'gap':>4s} {'side':5s} {'planned':10s} {'verdict':7s} {'gears':>5s} "
             f"{'t s':>5s} {'lat mm':>6s} {'clr mm':>6s}"]
    for c in result["cells"]:
        lat = c.get("max_lateral_error_m")
        clr = c.get("min_clearance_m")
        lines.append(
            f"{combo_key(c):32s} {c['d_label']:>5s} {c.get('slot_length_m', math.nan):6.3f} "
            f"{c['depth']:5s} {c['kerb']:7s} {_fmt(c['gap_m'], '4.2f'):>4s} {c['side']:5s} "
            f"{(c.get('planned_by') or 'none') if c.get('planned') else 'no path':10s} "
            f"{c['verdict']:7s} {_fmt(c.get('gear_changes'), '5.0f'):>5s} "
            f"{_fmt(c.get('time_to_park_s'), '5.1f'):>5s} "
            f"{_fmt(None if lat is None else 1000 * lat, '6.1f'):>6s} "
            f"{_fmt(None if clr is None else 1000 * clr, '6.1f'):>6s}")
    lines.append("smallest passing d (every cell of that d passes, at most "
                 f"{MAX_GEAR_CHANGES} gear changes):")
    for key, d in result["smallest_passing_d_m"].items():
        lines.append(f"  {key:32s} {'none' if d is None else f'{d:.3f} m'}")
    return "\n".join(lines) + "\n"
