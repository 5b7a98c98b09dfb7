"""Parking from wherever the car stopped: an approach along the lane to a start inside the
paper's feasible window, then the paper's hybrid curve.

The paper's single reverse curve parks only from a window of start x about half a metre long
(``scan_start_range``) at the start y of its family (``Scenario.family_start``). From a stop
elsewhere the planner adds the approach, a quintic y(x) from the stop (its heading, straight
wheels) to a target start in the window that ends with the hybrid curve's own heading and
curvature there, so the path is curvature-continuous through the target (and a cusp there needs
no steering at standstill). The manoeuvres tried, fewest gear changes first:

- ``direct``: the stop is itself a feasible start (heading along the lane): the paper's curve
  alone, one segment;
- ``reverse``: reverse along the lane to the target and on into the slot, one segment;
- ``forward``: drive forward to the target, stop, reverse into the slot (two segments);
- ``forward-reverse``: drive forward past the window, stop, reverse to the target and on into
  the slot (two segments), for a stop too close to the window for a reverse approach.

Target rule: the centre of the window, then points towards its ends in turn. The centre is the
start farthest from both constraints that bound the window (curvature on one side, the
neighbour on the other), so a car that stops at the target up to half a window off still has a
feasible curve. Each approach is checked for curvature (|kappa| <= the car's limit) and for the
swept outline against the neighbours and the kerb.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from parksuite.models import Scenario
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.geometry.footprint import clearance
from parksuite.planner.path import sample_path
from parksuite.planner.segments import Segment

TARGETS = 9  # candidate starts across the window, tried centre first
FORWARD_RUNS_M = (2.0, 3.5, 5.0, 7.0)  # forward-reverse: how far past the window, x L / 4.30


@dataclass(frozen=True)
class QuinticBC:
    """y(x) quintic with given value, slope and second derivative at both ends, in the local
    coordinate u = x - x0 (well conditioned far from the origin)."""

    x0: float
    coeffs: tuple[float, ...]

    @classmethod
    def fit(cls, xa: float, ya: tuple[float, float, float], xb: float,
            yb: tuple[float, float, float]) -> QuinticBC:
        rows, rhs = [], []
        for x, (y, d1, d2) in ((0.0, ya), (xb - xa, yb)):
            rows.append([x**i for i in range(6)])
            rows.append([0.0] + [i * x ** (i - 1) for i in range(1, 6)])
            rows.append([0.0, 0.0] + [i * (i - 1) * x ** (i - 2) for i in range(2, 6)])
            rhs += [y, d1, d2]
        a = np.linalg.solve(np.array(rows), np.array(rhs))
        return cls(xa, tuple(float(c) for c in a))

    def derivs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, u = self.coeffs, np.asarray(x, dtype=float) - self.x0
        pv = np.polynomial.polynomial.polyval
        return (pv(u, a), pv(u, [i * a[i] for i in range(1, 6)]),
                pv(u, [i * (i - 1) * a[i] for i in range(2, 6)]))


@dataclass(frozen=True)
class Piecewise:
    """Curves on adjacent x intervals: ``pieces`` of (x_low, x_high, curve)."""

    pieces: tuple[tuple[float, float, object], ...]

    def derivs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        out = [np.zeros_like(x) for _ in range(3)]
        for k, (lo, hi, curve) in enumerate(self.pieces):
            last = k == len(self.pieces) - 1
            mask = (x >= lo) & ((x <= hi) if last else (x < hi))
            if mask.any():
                for o, v in zip(out, curve.derivs(x[mask]), strict=True):
                    o[mask] = v
        return out[0], out[1], out[2]


@dataclass(frozen=True)
class ApproachInfo:
    """How the approach was chosen (``plan --json``: ``approach``)."""

    manoeuvre: str
    stop: tuple[float, float, float]  # x, y (m), yaw (rad)
    target: tuple[float, float]  # the start in the window, m
    window: tuple[float, float]  # feasible start x at the target y, m
    rule: str
    tried: tuple[str, ...]  # why earlier manoeuvres / targets failed

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def _check(scenario: Scenario, curve, xa: float, xb: float) -> tuple[str | None, object]:
    """Sample ``curve`` from xa to xb: (why it fails or None, path)."""
    path = sample_path(curve, xa, xb)
    v = scenario.vehicle
    kmax = float(np.abs(path.kappa).max())
    if kmax > v.kappa_limit:
        return f"curvature {kmax:.3f} 1/m above {v.kappa_limit:.3f}", path
    clr = clearance(v, scenario.obstacles(), path.x, path.y, path.yaw, per_pose=False)
    if not clr.collision_free:
        return (f"the outline meets {clr.nearest_obstacle} "
                f"({clr.min_clearance_m:.3f} m)"), path
    return None, path


def plan_approach(scenario: Scenario, hybrid_plan, stop: tuple[float, float, float],
                  window: tuple[float, float], targets_plans) -> tuple[tuple[Segment, ...],
                                                                      ApproachInfo] | str:
    """Segments from ``stop`` through a target start to the goal, or why there are none.

    ``targets_plans(x)`` gives the paper's plan from the target (x, family y); ``window`` is the
    feasible start x range there."""
    x0, y0, yaw0 = stop
    lo, hi = window
    centre = 0.5 * (lo + hi)
    cand = sorted(np.linspace(lo, hi, TARGETS).tolist(), key=lambda x: (abs(x - centre), x))
    scale = length_scale(scenario.vehicle.length)
    tried: list[str] = []
    rule = (f"centre of the feasible start window [{lo:.3f}, {hi:.3f}] m, then towards its ends: "
            "the start farthest from both bounding constraints")
    start_bc = (y0, math.tan(yaw0), 0.0)
    for manoeuvre in ("reverse", "forward", "forward-reverse"):
        for xt in cand:
            pr = targets_plans(xt)
            if not pr.feasible:
                tried.append(f"{manoeuvre} to x {xt:.3f}: paper curve {pr.reason}")
                continue
            h = pr.hybrid
            yt, d1, d2 = (float(v[0]) for v in h.derivs(np.array([xt])))
            end_bc = (yt, d1, d2)
            x_goal = pr.goal[0]
            if manoeuvre == "reverse":
                if x0 <= xt + 0.05 * scale:
                    tried.append(f"reverse to x {xt:.3f}: the stop is not ahead of it")
                    continue
                app = QuinticBC.fit(x0, start_bc, xt, end_bc)
                why, _ = _check(scenario, app, x0, xt)
                if why:
                    tried.append(f"reverse to x {xt:.3f}: {why}")
                    continue
                curve = Piecewise(((x_goal, xt, h), (xt, x0, app)))
                segs = (Segment(-1, sample_path(curve, x0, x_goal)),)
            elif manoeuvre == "forward":
                if x0 >= xt - 0.05 * scale:
                    tried.append(f"forward to x {xt:.3f}: the stop is not behind it")
                    continue
                app = QuinticBC.fit(x0, start_bc, xt, end_bc)
                why, fwd = _check(scenario, app, x0, xt)
                if why:
                    tried.append(f"forward to x {xt:.3f}: {why}")
                    continue
                segs = (Segment(+1, fwd), Segment(-1, pr.path))
            else:
                segs = None
                for run in FORWARD_RUNS_M:
                    xp = max(x0, xt) + run * scale
                    fwd_curve = QuinticBC.fit(x0, start_bc, xp, (y0, 0.0, 0.0))
                    why, fwd = _check(scenario, fwd_curve, x0, xp)
                    if why:
                        tried.append(f"forward-reverse via x {xp:.3f}: forward {why}")
                        continue
                    back = QuinticBC.fit(xp, (y0, 0.0, 0.0), xt, end_bc)
                    why, _ = _check(scenario, back, xp, xt)
                    if why:
                        tried.append(f"forward-reverse via x {xp:.3f}: reverse {why}")
                        continue
                    curve = Piecewise(((x_goal, xt, h), (xt, xp, back)))
                    segs = (Segment(+1, fwd), Segment(-1, sample_path(curve, xp, x_goal)))
                    break
                if segs is None:
                    continue
            whole = segs[-1].path
            clr = clearance(scenario.vehicle, scenario.obstacles(), whole.x, whole.y, whole.yaw,
                            per_pose=False)
            if not clr.collision_free:
                tried.append(f"{manoeuvre} to x {xt:.3f}: the joined path meets "
                             f"{clr.nearest_obstacle}")
                continue
            if float(np.abs(whole.kappa).max()) > scenario.vehicle.kappa_limit:
                tried.append(f"{manoeuvre} to x {xt:.3f}: the joined path's curvature")
                continue
            return segs, ApproachInfo(manoeuvre, (x0, y0, yaw0), (xt, yt), (lo, hi), rule,
                                      tuple(tried[-6:]))
    return "; ".join(dict.fromkeys(t.split(": ", 1)[1] for t in tried[-4:])) or "no target"
