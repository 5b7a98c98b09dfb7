"""Figures in the style of the paper's: scene, path, curvature, tracking errors.

matplotlib is imported on the first figure (:class:`parksuite.models.deferred.Deferred`), with the
Agg backend (off-screen): every ``parksuite`` command would otherwise pay for it at start."""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from parksuite.experiments.io import save_figure
from parksuite.models import Scenario
from parksuite.models.deferred import Deferred
from parksuite.planner import PlanResult, StartOutcome, car_corners
from parksuite.sim import VerdictLabel


def _agg() -> None:
    importlib.import_module("matplotlib").use("Agg")


plt = Deferred("matplotlib.pyplot", before=_agg)
patches = Deferred("matplotlib.patches", before=_agg)
colors = Deferred("matplotlib.colors", before=_agg)


def _finish(fig, path: str | Path) -> Path:
    fig.tight_layout()
    out = save_figure(fig, path)
    plt.close(fig)
    return out


KIND_COLOURS = {"car": "tab:blue", "wall": "tab:brown", "kerb": "0.7",
                "obstacle": "tab:orange"}  # top views and the MJCF's materials alike


def draw_scene(ax, scenario: Scenario) -> None:
    """Slot lines (for a slot layout) and every obstacle's polygon, coloured by its kind
    (paper Fig. 2 for the built-ins)."""
    if scenario.layout == "slot":
        s = scenario.slot
        ax.plot([0, 0, s.length, s.length], [s.depth, 0, 0, s.depth], color="0.3", lw=1.5)
    seen = set()
    for ob in scenario.obstacles():
        kind = ob.kind.value
        ax.add_patch(patches.Polygon(ob.polygon, closed=True, alpha=0.6,
                                     color=KIND_COLOURS[kind],
                                     label=None if kind in seen else kind))
        seen.add(kind)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_outlines(ax, scenario: Scenario, x, y, yaw, every: int, color: str) -> None:
    corners = car_corners(scenario.vehicle, np.asarray(x)[::every], np.asarray(y)[::every],
                          np.asarray(yaw)[::every])
    for c in corners:
        ax.add_patch(patches.Polygon(c, closed=True, fill=False, ec=color, lw=0.5, alpha=0.6))


def plot_plan(result: PlanResult, path: str | Path) -> Path:
    """Path and outline (Figs. 3/10/11) and curvature of f, g and h (Figs. 4/6/9); for a
    search plan (:class:`parksuite.planner.planners.SearchPlan`) the curvature along the path."""
    sc = result.scenario
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 8))
    draw_scene(ax1, sc)
    segs = result.path_segments
    paper = result.planner == "paper"
    styles = {1: ("tab:green", "--", "forward"), -1: ("tab:blue", "-", "reverse")}
    for k, seg in enumerate(segs):
        p = seg.path
        colour, ls, word = styles[seg.direction]
        draw_outlines(ax1, sc, p.x, p.y, p.yaw, max(1, len(p) // 25), colour)
        label = (f"hybrid path, w1 = {result.w1:.3f}" if len(segs) == 1 and paper else
                 f"segment {k + 1}: {word}, {seg.length:.2f} m")
        ax1.plot(p.x, p.y, color=colour, ls=ls, lw=1.5, label=label)
        if k < len(segs) - 1:
            ax1.plot(p.x[-1], p.y[-1], "kv", ms=8, label="cusp (stop, change gear)"
                     if k == 0 else None)
    ax1.plot(*result.start, "go", label="start P1" if len(segs) == 1 else "stop (start)")
    ax1.plot(*result.goal, "rs", label="goal P2")
    xs_all = np.concatenate([seg.path.x for seg in segs])
    ax1.set_xlim(min(-1.5, float(xs_all.min()) - 1.0),
                 max(sc.slot.length + 3.5, float(xs_all.max()) + 1.0))
    ax1.set_ylim(-0.5, sc.slot.depth + 3.0)
    ax1.legend(loc="upper left", fontsize=8)
    ax1.set_title(f"{sc.name}, planner {result.planner}: {result.gear_changes} gear changes, "
                  f"min clearance {result.clearance.min_clearance_m:.3f} m")
    if not paper:  # a search path: curvature along the distance travelled, per segment
        offset = 0.0
        for k, seg in enumerate(segs):
            colour, ls, _ = styles[seg.direction]
            ax2.plot(offset + seg.path.s, seg.path.kappa, color=colour, ls=ls,
                     label=f"segment {k + 1}" if k < 8 else None)
            offset += seg.length
        for sign in (1, -1):
            ax2.axhline(sign * result.kappa_limit, color="r", ls="--",
                        label="limit tan(delta_max)/l" if sign > 0 else None)
        ax2.set_xlabel("distance travelled (m)")
        ax2.set_ylabel("curvature (1/m)")
        ax2.legend(fontsize=8)
        return _finish(fig, path)
    xs = np.linspace(result.goal[0], (result.approach.target[0] if result.approach
                                      else result.start[0]), 1000)
    for name, curve in (("quintic f", result.quintic), ("sigmoid g", result.sigmoid),
                        ("hybrid h", result.hybrid)):
        _, d1, d2 = curve.derivs(xs)
        ax2.plot(xs, np.abs(d2 / (1 + d1**2) ** 1.5), label=name)
    ax2.axhline(result.kappa_limit, color="r", ls="--", label="limit tan(delta_max)/l")
    ax2.set_xlabel("x (m)")
    ax2.set_ylabel("|curvature| (1/m)")
    ax2.legend(fontsize=8)
    return _finish(fig, path)


def plot_tracking(result, scenario: Scenario, path: str | Path) -> Path:
    """Trace over the scene (Fig. 14), steer, yaw and lateral error (Figs. 15-16)."""
    s = result.series
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes[0, 0]
    draw_scene(ax, scenario)
    draw_outlines(ax, scenario, s["x"], s["y"], s["yaw"], max(1, len(s["t"]) // 20),
                  "tab:orange")
    ax.plot(s["x"], s["y"], "-", color="tab:orange", label="driven")
    ax.set_xlim(-1.0, scenario.slot.length + 3.0)
    ax.set_title(f"{result.info.get('controller')} ({result.info.get('sim')}): "
                 f"{result.status.value}")
    t = s["t"]
    axes[0, 1].plot(t, s["steer_ref"], "k--", label="reference")
    axes[0, 1].plot(t, s["steer"], label="actual")
    axes[0, 1].set_ylabel("front-wheel angle (rad)")
    axes[0, 1].legend(fontsize=8)
    axes[1, 0].plot(t, s["lat_err"] * 1e3)
    axes[1, 0].set_ylabel("lateral error (mm)")
    axes[1, 1].plot(t, s["yaw_err"])
    axes[1, 1].set_ylabel("yaw error (rad)")
    for a in (axes[0, 1], axes[1, 0], axes[1, 1]):
        a.set_xlabel("t (s)")
        a.grid(alpha=0.3)
    return _finish(fig, path)


def plot_curvatures(curves: dict[str, tuple[np.ndarray, np.ndarray]], limit: float,
                    title: str, path: str | Path) -> Path:
    """|curvature| against x for several curves, with the limit (Figs. 4, 5, 6, 9)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, (x, k) in curves.items():
        ax.plot(x, np.abs(k), label=label)
    ax.axhline(limit, color="r", ls="--", label=f"limit {limit:.4f} 1/m")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("|curvature| (1/m)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_sa(history: list[float], w_grid: np.ndarray, j_grid: np.ndarray, w1: float,
            w1_paper: float, j_paper: float, path: str | Path) -> Path:
    """SA best-so-far history (Fig. 8) and the J1(w1) landscape."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(np.arange(1, len(history) + 1), history, "o-", ms=3)
    a.set_xlabel("iteration (temperature step)")
    a.set_ylabel("best J1")
    a.set_title("simulated annealing on w1 (Fig. 8)")
    b.plot(w_grid, j_grid)
    b.plot([w1], [np.interp(w1, w_grid, j_grid)], "go", label=f"ours w1 = {w1:.3f}")
    b.plot([w1_paper], [np.interp(w1_paper, w_grid, j_grid)], "rs",
           label=f"paper w1 = {w1_paper} (its J1 {j_paper})")
    b.set_ylim(min(j_grid) - 0.05, min(j_grid) + 0.6)
    b.set_xlabel("w1")
    b.set_ylabel("J1 (Eq. 16)")
    b.legend(fontsize=8)
    return _finish(fig, path)


def plot_start_range(scenario: Scenario, ends: dict[str, tuple], path: str | Path) -> Path:
    """Car outlines along the paths from the ends of the feasible start range (Figs. 10-11).

    ``ends`` maps a label to (sampled path, k_max 1/m, clearance m).
    """
    fig, axes = plt.subplots(1, len(ends), figsize=(6 * len(ends), 4))
    for ax, (label, (p, kmax, clr)) in zip(np.atleast_1d(axes), ends.items(), strict=True):
        draw_scene(ax, scenario)
        draw_outlines(ax, scenario, p.x, p.y, p.yaw, max(1, len(p) // 25), "tab:blue")
        ax.plot(p.x, p.y, "b-")
        ax.set_xlim(-1.0, scenario.slot.length + 3.0)
        ax.set_ylim(-0.5, scenario.slot.depth + 3.0)
        ax.set_title(f"{label}: k_max {kmax:.4f} 1/m (limit {scenario.vehicle.kappa_limit:.4f}),"
                     f" clearance {clr:.3f} m", fontsize=9)
    return _finish(fig, path)


def plot_series(runs: dict[str, object], key: str, ylabel: str, title: str, path: str | Path,
                scale: float = 1.0, reference: str | None = None) -> Path:
    """One time series of several runs (Figs. 12, 13, 15, 16)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, res in runs.items():
        s = res.series
        ax.plot(s["t"], s[key] * scale, label=label)
    if reference:
        first = next(iter(runs.values())).series
        ax.plot(first["t"], first[reference] * scale, "k--", label="reference")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_sweep(x: list[float], ys: dict[str, list[float]], xlabel: str, ylabel: str,
               title: str, path: str | Path, logy: bool = False) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, y in ys.items():
        ax.plot(x, y, "o-", label=label)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_histograms(samples: dict[str, list[float]], marker: float | None, xlabel: str,
                    title: str, path: str | Path) -> Path:
    """Overlaid histograms of ``samples``, with a vertical line at ``marker`` (the paper's
    value) unless it is None."""
    fig, ax = plt.subplots(figsize=(7, 4))
    values = [abs(v) for vs in samples.values() for v in vs] + ([marker] if marker else [])
    lo = min(0.0, min((v for vs in samples.values() for v in vs), default=0.0))
    bins = np.linspace(lo, 1.05 * max(values, default=1.0) or 1.0, 31)
    for label, vs in samples.items():
        ax.hist(vs, bins=bins, alpha=0.5, label=label)
    if marker is not None:
        ax.axvline(marker, color="k", ls="--", label=f"paper, real kit ({marker} m)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("runs")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_by_parameter(by_ctrl: dict[str, dict[str, list[dict]]], path: str | Path) -> Path:
    """Success rate (top row) and median margin (bottom row) against each sampled parameter's
    binned value, one line per controller."""
    names = list(next(iter(by_ctrl.values())).keys())
    fig, axes = plt.subplots(2, len(names), figsize=(3.6 * len(names), 5.5), squeeze=False)
    for j, name in enumerate(names):
        for ctrl, table in by_ctrl.items():
            rows = table[name]
            mid = [(r["low"] + r["high"]) / 2 for r in rows]
            axes[0][j].plot(mid, [r["success_rate"] for r in rows], "o-", label=ctrl)
            axes[1][j].plot(mid, [r["margin_median"] if r["margin_median"] is not None
                                  else np.nan for r in rows], "o-", label=ctrl)
        axes[0][j].set_ylim(-0.05, 1.05)
        axes[0][j].set_title(name, fontsize=8)
        axes[1][j].set_xlabel("value (bin centre)")
        axes[1][j].axhline(0.0, color="k", lw=0.5)
    axes[0][0].set_ylabel("success rate")
    axes[1][0].set_ylabel("median margin")
    axes[0][0].legend(fontsize=8)
    return _finish(fig, path)


_MAP_COLOURS = {StartOutcome.FEASIBLE: "tab:green", StartOutcome.CURVATURE: "tab:orange",
                StartOutcome.COLLISION: "tab:red", StartOutcome.BOTH: "tab:purple",
                StartOutcome.NO_CURVE: "0.55", StartOutcome.INVALID: "0.85"}


def plot_start_map(result: dict, yaw: float, path: str | Path) -> Path:
    """The feasible-start map at one start yaw: a cell per start, coloured by the planner's
    outcome; with tracking, a cross marks a feasible start whose closed-loop run failed."""
    xs, ys = np.array(result["x"]), np.array(result["y"])
    names = list(_MAP_COLOURS)
    grid = np.full((ys.size, xs.size), np.nan)
    cells = [c for c in result["cells"] if c["yaw"] == yaw]
    for c in cells:
        i, j = int(np.argmin(np.abs(ys - c["y"]))), int(np.argmin(np.abs(xs - c["x"])))
        grid[i, j] = names.index(c["outcome"])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    dx = (xs[1] - xs[0]) / 2 if xs.size > 1 else 0.05
    dy = (ys[1] - ys[0]) / 2 if ys.size > 1 else 0.05
    ax.imshow(grid, origin="lower", aspect="auto", interpolation="nearest",
              cmap=colors.ListedColormap([_MAP_COLOURS[n] for n in names]), vmin=-0.5,
              vmax=len(names) - 0.5, extent=(xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy))
    failed = [c for c in cells if c.get("verdict") == VerdictLabel.FAIL]
    if failed:
        ax.plot([c["x"] for c in failed], [c["y"] for c in failed], "kx", ms=5,
                label="tracked: verdict fail")
    ax.plot(*result["nominal_start"], "w*", ms=12, mec="k", label="nominal start")
    ax.set_xlabel("start x (m)")
    ax.set_ylabel("start y (m)")
    ax.set_title(f"{result['scenario']}: feasible starts (yaw {yaw:+.3f} rad)")
    handles = [patches.Patch(color=_MAP_COLOURS[n], label=n) for n in names
               if result["counts"].get(n)]
    ax.legend(handles=handles + ax.get_legend_handles_labels()[0], fontsize=7,
              loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _finish(fig, path)


def plot_stop_map(result: dict, path: str | Path) -> Path:
    """Where the car can stop and still park: each stop (x, lateral gap) marked by its plan's
    manoeuvre and its MPC / PP verdicts in MuJoCo; the paper's feasible window shaded."""
    fig, ax = plt.subplots(figsize=(9, 3.8))
    marks = {"direct": "o", "reverse": "<", "forward": ">", "forward-reverse": "D"}
    for c in result["cells"]:
        if not c["feasible"]:
            ax.plot(c["x"], c["gap_m"], "kx", ms=8)
            continue
        for dy, ctrl in ((0.06, "mpc"), (-0.06, "pp")):
            ok = c.get(ctrl, {}).get("verdict") == VerdictLabel.PASS
            ax.plot(c["x"], c["gap_m"] + dy, marks[c["manoeuvre"]],
                    color="tab:green" if ok else "tab:red", ms=7)
    ax.axvspan(*result["window"], color="tab:blue", alpha=0.2,
               label=f"paper's window at y = {result['window_y']:.2f} m")
    for name, m in marks.items():
        ax.plot([], [], m, color="0.4", label=name)
    ax.plot([], [], "kx", label="no plan")
    ax.set_xlabel("stop x, rear axle (m)")
    ax.set_ylabel("gap to the parked row (m)")
    ax.set_title("stops that park (upper mark MPC, lower PP; green pass, red fail), MuJoCo")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _finish(fig, path)


def plot_matrix(cells: list[dict], path: str | Path) -> Path:
    """Gear changes and max tracking error against the slot's free length d, per car and
    planner (filled marks pass, open ones fail; a cross at the bottom: no plan)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    styles = {"paper": ("tab:blue", "o"), "search-raw": ("tab:orange", "s"),
              "search": ("tab:green", "^")}
    combos = sorted({(c["vehicle"], c["planner"]) for c in cells})
    for veh, planner in combos:
        colour, mark = styles.get(planner, ("0.3", "d"))
        ls = "-" if veh == "paper" else "--"
        rows = sorted((c for c in cells if (c["vehicle"], c["planner"]) == (veh, planner)),
                      key=lambda c: c["d_m"] / c["vehicle_length_m"])
        ratio = [c["d_m"] / c["vehicle_length_m"] for c in rows]
        for ax, key, scale in ((ax1, "gear_changes", 1.0), (ax2, "max_lateral_error_m", 1e3)):
            ys = [np.nan if c.get(key) is None else c[key] * scale for c in rows]
            ax.plot(ratio, ys, ls=ls, color=colour, lw=1, label=f"{veh}, {planner}")
            for r, y, c in zip(ratio, ys, rows, strict=True):
                if c.get("planned"):
                    ax.plot(r, y, mark, color=colour, mfc=colour if c["passed"] else "white")
                elif key == "gear_changes":
                    ax.plot(r, 0, "x", color=colour)
    ax1.axhline(8, color="r", ls=":", label="GB/T 41630-2022 limit (8)")
    ax1.set_ylabel("gear changes")
    ax2.set_ylabel("max lateral error (mm)")
    ax2.set_xlabel("slot free length d / car length L (slot = L + d)")
    ax1.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax1.set_title("test matrix in MuJoCo, MPC (filled: pass, open: fail, x: no plan)")
    return _finish(fig, path)
