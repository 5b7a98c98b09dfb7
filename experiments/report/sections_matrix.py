"""The report's section on short slots: the test matrix, the ISO slot with and without a kerb,
and what curvature continuity buys (the paper's curve against the search, same car and start)."""

from __future__ import annotations

from parksuite.experiments.report.markdown import table


def _cell_text(c: dict) -> str:
    if not c.get("planned"):
        return "no path"
    gears = c.get("gear_changes")
    lat = c.get("max_lateral_error_m")
    return (f"{c['verdict']}, {gears:.0f} gears, {1000 * lat:.1f} mm" if gears is not None
            and lat is not None else f"{c['verdict']} ({c['status']})")


def _why(c: dict) -> str:
    if not c.get("planned"):
        reason = c.get("reason") or ""
        if reason.startswith("no approach"):
            return "no feasible start for the paper's curve"
        return reason.split(" (")[0].split(": every")[0][:60]
    failed = [x["name"] for x in c.get("criteria", []) if x["required"] and not x["pass"]]
    return ", ".join(failed) if failed else ""


def matrix_section(r: dict, results: dict) -> list[str]:
    video = results.get("iso_video")
    cells = r["cells"]
    vehicles = list(dict.fromkeys(c["vehicle"] for c in cells))
    planners = list(dict.fromkeys(c["planner"] for c in cells))
    first = cells[0]
    lines = ["## Short slots: the parking test matrix (MuJoCo, MPC)", "",
             f"Slot length L + d, depth W + 0.2 m (ISO 16787), start {first['gap_m']:g} m from "
             "the parked row (scaled by L / 4.30 m for the kit), slot on the right, the "
             "scenario's kerb. For the Apollo kit each d is scaled by L / 4.30 m (the same "
             "ratio of its length); `iso` is ISO 16787's L + 0.25 L. Where the margins would put "
             "the car against the kerb or outside the slot, the goal comes from the kerb-gap "
             "criterion (tyres 0.05-0.35 m from the kerb, car centred in the depth), and the "
             "kerb-gap criteria are then required. Planners: the paper's curve (with its "
             "approach), the search (Hybrid A* with Reeds-Shepp shots) raw, and the search "
             "smoothed (a C2 chain of quintics per segment, raw where that fails).", ""]
    for veh in vehicles:
        rows = []
        mine = [c for c in cells if c["vehicle"] == veh]
        for label in dict.fromkeys(c["d_label"] for c in mine):
            row_cells = {c["planner"]: c for c in mine if c["d_label"] == label}
            c0 = next(iter(row_cells.values()))
            trials = c0.get("trials_gear_changes")
            flagged = [p for p in planners if p in row_cells
                       and row_cells[p].get("beyond_trials")]
            rows.append([label, f"{c0['d_m']:.3f}", f"{c0['slot_length_m']:.3f}",
                         "cannot" if trials is None else f"{trials}"]
                        + [_cell_text(row_cells[p]) + (" (!)" if p in flagged else "")
                           for p in planners if p in row_cells]
                        + ["; ".join(f"{p}: {_why(row_cells[p])}" for p in planners
                                     if p in row_cells and _why(row_cells[p]))[:160]])
        lines += [f"**{veh}** (verdict, gear changes, max lateral error; the reversed-trials "
                  "construction's gear changes for the same car, slot and kerb rule, a "
                  "feasible count, not a lower bound; (!) a planner that needs more than it or "
                  "finds nothing where it succeeds):", ""]
        lines += table(["d", "d (m)", "slot (m)", "reversed trials", *planners,
                        "failing criteria / why no path"], rows)
    sp = r["smallest_passing_d_m"]
    lines += ["Smallest d at which every cell passes (every required criterion, at most 8 "
              "gear changes):", ""]
    lines += table(["car / planner / controller", "smallest passing d (m)"],
                    [[k, "none" if v is None else f"{v:.3f}"] for k, v in sp.items()])
    bad = r.get("monotone_violations")
    if bad is not None:
        lines += [("Monotone in the slot length: every longer slot of a geometry that passes "
                   "also passes." if not bad else "Not monotone in the slot length (a longer "
                   "slot fails where a shorter one passes): " + "; ".join(bad[:6])
                   + (f"; and {len(bad) - 6} more" if len(bad) > 6 else "") + "."), ""]
    iso = r.get("iso_without_kerb") or []
    if iso:
        lines += ["**The ISO slot without a kerb** (ISO 16787 tests both; the lateral criterion "
                  "then measures to the neighbours' side line):", ""]
        lines += table(["car", "planner", "result", "failing criteria / why"],
                        [[c["vehicle"], c["planner"], _cell_text(c), _why(c) or "-"]
                         for c in iso])
        with_kerb = [c for c in cells if c["d_label"] == "iso" and c["vehicle"] == "paper"
                     and c["planner"] == "search"]
        if with_kerb:
            lines += [f"With the kerb the paper car's ISO cell is: {_cell_text(with_kerb[0])}"
                      + (f" ({_why(with_kerb[0])})" if _why(with_kerb[0]) else "") + ". The "
                      "kerb is 0.15 m high: under the 2.5-D rule the bumpers (0.20 / 0.25 m) "
                      "pass over it and the body between the axles (0.14 m) and the tyres do "
                      "not (the planner's check and the MJCF car alike).", ""]
    lines += ["![gear changes and tracking error against d](figures/matrix_iso.png)", ""]
    if video and video.get("file"):
        gears = video.get("gear_changes")
        lines += [f"Video: [`{video['file']}`]({video['file']}) (paper car, ISO slot "
                  f"{video['kerb']} kerb, smoothed search, MPC: {video['verdict']}"
                  + (f", {gears:.0f} gear changes" if gears is not None else "") + ").", ""]
    lines += _continuity(r.get("continuity") or [])
    return lines


def _continuity(cont: list[dict]) -> list[str]:
    """What curvature continuity buys: the paper's curve against the search, raw and smoothed."""
    lines: list[str] = []
    if cont:
        lines += ["### What curvature continuity buys", "",
                  "Each car's own slot (the built-in scenario, where the paper's planner "
                  "parks), the same start, MuJoCo, MPC: the paper's curvature-continuous curve "
                  "against the search's arcs and straights (curvature steps) and its smoothed "
                  "variant.", ""]
        rows = [[c["vehicle"], c["planner"], c["verdict"],
                 "-" if c.get("gear_changes") is None else f"{c['gear_changes']:.0f}",
                 c.get("time_to_park_s"),
                 None if c.get("max_lateral_error_m") is None
                 else 1000 * c["max_lateral_error_m"],
                 None if c.get("mean_lateral_error_m") is None
                 else 1000 * c["mean_lateral_error_m"],
                 c.get("max_steer_rate_rad_s"), c.get("standstill_steer_rad")] for c in cont]
        lines += table(["car", "planner", "verdict", "gear changes", "time (s)",
                         "max lat. err. (mm)", "mean lat. err. (mm)", "peak steer rate (rad/s)",
                         "steering at standstill (rad)"], rows)
        for veh in dict.fromkeys(c["vehicle"] for c in cont):
            by = {c["planner"]: c for c in cont if c["vehicle"] == veh and c.get("planned")}
            if {"paper", "search-raw"} <= set(by):
                p, s = by["paper"]["max_lateral_error_m"], by["search-raw"]["max_lateral_error_m"]
                sm = by.get("search", {}).get("max_lateral_error_m")
                verb = "smaller" if p < s else "larger"
                lines.append(
                    f"- {veh}: the paper's curve is tracked with a {verb} max lateral error "
                    f"than the raw search path ({1000 * p:.1f} against {1000 * s:.1f} mm, "
                    f"{s / p:.2f}x)" + (f"; smoothing brings the search to {1000 * sm:.1f} mm"
                                        if sm is not None else "") + ".")
        lines.append("")
    return lines
