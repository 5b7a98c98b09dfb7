"""Planning a parallel-parking path (paper section 3): fit f and g, blend them with the w1 found
by simulated annealing on J1 (Eq. 16), check curvature and obstacles, scan the feasible start x.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
from dataclasses import dataclass

import numpy as np

from models import Scenario
from models.criteria import gear_changes
from planner.annealing import AnnealResult, anneal
from planner.approach import ApproachInfo, plan_approach
from planner.curves import Hybrid, PlannerError, Quintic, Sigmoid
from planner.footprint import Clearance, clearance, overlaps
from planner.objective import CurveStats, J1Objective, curve_stats
from planner.path import Path, sample_path
from planner.segments import Segment


@dataclass(frozen=True)
class PlanResult:
    """Everything :func:`plan` found. ``reason`` is None when ``feasible``."""

    scenario: Scenario
    start: tuple[float, float]
    goal: tuple[float, float]
    quintic: Quintic
    sigmoid: Sigmoid
    hybrid: Hybrid
    sa: AnnealResult
    curves: dict[str, CurveStats]
    kappa_limit: float
    clearance: Clearance
    path: Path
    # a plan from wherever the car stopped (planner.approach): the whole manoeuvre
    start_yaw: float = 0.0  # the stop's heading, rad
    segments: tuple[Segment, ...] = ()  # empty: the paper's curve alone, ``path``
    approach: ApproachInfo | None = None
    approach_failure: str | None = None  # why no approach reaches the window

    @functools.cached_property
    def _exact(self) -> tuple[float, float]:
        # J1's global minimiser beside SA's: for the report, so a plan computes it only when
        # asked (a campaign's replans never are; the same numbers either way)
        obj = J1Objective(self.quintic, self.sigmoid, self.start[0], self.goal[0])
        return obj.minimise_exact()

    @property
    def w1_exact(self) -> float:
        """The exact minimiser of J1 on [0, 1] (dense scan, then bounded Brent)."""
        return self._exact[0]

    @property
    def J1_exact(self) -> float:  # noqa: N802 (the paper's symbol)
        """J1 at ``w1_exact``, with k_max refined off the grid."""
        return self._exact[1]

    @property
    def path_segments(self) -> tuple[Segment, ...]:
        """The manoeuvre's segments (the paper's curve alone: one reverse segment)."""
        return self.segments or (Segment(-1, self.path),)

    @property
    def gear_changes(self) -> int:
        """Gear changes of the manoeuvre, counted as GB/T 41630-2022 does."""
        return gear_changes([s.direction for s in self.path_segments])

    @property
    def planner(self) -> str:
        return "paper"

    @property
    def kappa_max(self) -> float:
        """Largest |curvature| of the paper's curve, 1/m."""
        return self.curves["hybrid"].kappa_max

    @property
    def w1(self) -> float:
        return self.hybrid.w1

    @property
    def J1(self) -> float:
        return self.sa.fun

    @property
    def curvature_ok(self) -> bool:
        return self.curves["hybrid"].kappa_max <= self.kappa_limit

    @property
    def collision_free(self) -> bool:
        return self.clearance.collision_free

    @property
    def feasible(self) -> bool:
        return self.curvature_ok and self.collision_free and self.approach_failure is None

    @property
    def reason(self) -> str | None:
        parts = [self.approach_failure] if self.approach_failure else []
        if not self.curvature_ok:
            k = self.curves["hybrid"].kappa_max
            parts.append(f"curvature: max |kappa| {k:.4f} 1/m exceeds the limit "
                         f"{self.kappa_limit:.4f} 1/m by {k - self.kappa_limit:.4f} 1/m")
        if not self.collision_free:
            i = self.clearance.first_collision
            parts.append(f"obstacle: the car overlaps {self.clearance.nearest_obstacle} by "
                         f"{-self.clearance.min_clearance_m:.3f} m, first at path sample {i} "
                         f"(s = {self.path.s[i]:.2f} m)")
        return "; ".join(parts) or None

    # serialisation, not the numerical core: `make mutate` leaves it alone
    # pragma: no mutate start
    def to_dict(self) -> dict:
        """The JSON shape of ``parksuite plan --json``."""
        return {
            "scenario": self.scenario.name,
            "planner": "paper",
            "start": list(self.start),
            "goal": list(self.goal),
            "quintic": list(self.quintic.coeffs),
            "sigmoid": list(self.sigmoid.b),
            "w1": self.w1,
            "J1": self.J1,
            "w1_exact": self.w1_exact,
            "J1_exact": self.J1_exact,
            "sa_best_iteration": self.sa.best_iteration,
            "sa_history": list(self.sa.history),
            "curves": {k: vars(v) for k, v in self.curves.items()},
            "kappa_limit": self.kappa_limit,
            "curvature_ok": self.curvature_ok,
            "min_clearance_m": self.clearance.min_clearance_m,
            "nearest_obstacle": self.clearance.nearest_obstacle,
            "clearance_per_obstacle_m": self.clearance.per_obstacle_m,
            "origin": list(self.scenario.origin), "frame_yaw": self.scenario.frame_yaw,
            "start_own_frame": list(self.scenario.in_own_frame(*self.start)),
            "goal_own_frame": list(self.scenario.in_own_frame(*self.goal)),
            "collision_free": self.collision_free,
            "feasible": self.feasible,
            "reason": self.reason,
            "path_length_m": self.path.length,
            "start_yaw": self.start_yaw,
            "gear_changes": self.gear_changes,
            "segments": [seg.to_dict() for seg in self.path_segments],
            "approach": self.approach.to_dict() if self.approach else None,
        }
    # pragma: no mutate end


def fit_curves(start: tuple[float, float], goal: tuple[float, float]) -> tuple[Quintic, Sigmoid]:
    """The quintic and sigmoid between ``start`` and ``goal``."""
    return Quintic.fit(start, goal), Sigmoid.fit(start, goal)


# the approach from any stop (the segments' planner): outside `make mutate`'s core
# pragma: no mutate start
def plan(scenario: Scenario, *, seed: int = 0, ds: float = 0.01,
         approach: bool = True) -> PlanResult:
    """Plan ``scenario``: the paper's hybrid curve with w1 from simulated annealing (Table 1)
    where the start is a feasible start of it (heading along the lane); from anywhere else
    (with ``approach``) the approach to a start in the feasible window first
    (:mod:`planner.approach`). Raises :class:`PlannerError` when no curve exists at all."""
    if scenario.layout != "slot" or scenario.goal_yaw != 0.0:
        raise PlannerError(
            "the paper's curve parks along the kerb of a slot (goal heading 0 in the slot's "
            f"frame); this scenario has layout {scenario.layout!r} and goal heading "
            f"{scenario.goal_yaw:+.3f} rad: use --planner search")
    x0, y0 = scenario.start
    yaw0 = scenario.start_yaw
    try:
        direct: PlanResult | None = _plan_curve(scenario, seed, ds)
    except PlannerError as exc:
        direct, why_direct = None, str(exc)
    if direct is not None and yaw0 == 0.0 and (direct.feasible or not approach):
        return direct
    if not approach:
        if direct is None:
            raise PlannerError(why_direct)
        return dataclasses.replace(direct, start_yaw=yaw0)
    family = dataclasses.replace(scenario, start_xy=None, start_yaw=0.0)
    yt = family.start[1]
    stop = (x0, y0, yaw0)
    try:
        window = _window(family)
    except PlannerError as exc:
        failure = f"no approach: the paper's curve has no feasible start at y = {yt:.3f} m ({exc})"
    else:
        def target_plan(xt: float) -> PlanResult:
            return _target_plan(family, xt, seed, ds)

        res = plan_approach(scenario, direct, stop, (window.min, window.max), target_plan)
        if not isinstance(res, str):
            segs, info = res
            return dataclasses.replace(target_plan(info.target[0]), scenario=scenario,
                                       start=(x0, y0), start_yaw=yaw0, segments=segs,
                                       approach=info)
        failure = (f"no approach from the stop ({x0:.3f}, {y0:.3f}) m, {yaw0:+.3f} rad to "
                   f"the window x {window.min:.3f}-{window.max:.3f} m at y = {yt:.3f} m: "
                   f"{res}")
    if direct is None:
        raise PlannerError(f"{why_direct}; {failure}")
    return dataclasses.replace(direct, start_yaw=yaw0, approach_failure=failure)


@functools.lru_cache(maxsize=16)
def _window(family: Scenario) -> StartRange:
    """The feasible start window of a scenario family (cached: a grid of stops shares it)."""
    return scan_start_range(family)


@functools.lru_cache(maxsize=256)
def _target_plan(family: Scenario, xt: float, seed: int, ds: float) -> PlanResult:
    return _plan_curve(family.with_start((xt, family.start[1])), seed, ds)
# pragma: no mutate end


def _plan_curve(scenario: Scenario, seed: int, ds: float) -> PlanResult:
    """The paper's curve from the scenario's start (its heading along the lane)."""
    start, goal = scenario.start, scenario.goal
    if start[0] <= goal[0]:
        raise PlannerError(f"the start x = {start[0]:.3f} m lies behind the goal x = "
                           f"{goal[0]:.3f} m: the paper's reverse curve cannot start there")
    f, g = fit_curves(start, goal)
    obj = J1Objective(f, g, start[0], goal[0])
    sa = anneal(obj, (0.0, 1.0), seed=seed)
    hybrid = Hybrid(f, g, sa.x)
    curves = {
        "quintic": curve_stats(obj.f1, obj.f2),
        "sigmoid": curve_stats(obj.g1, obj.g2),
        "hybrid": obj.stats(sa.x),
    }
    path = sample_path(hybrid, start[0], goal[0], ds=ds)
    clr = clearance(scenario.vehicle, scenario.obstacles(), path.x, path.y, path.yaw,
                    per_pose=False)
    return PlanResult(scenario, start, goal, f, g, hybrid, sa, curves,
                      scenario.vehicle.kappa_limit, clr, path)


@dataclass(frozen=True)
class StartRange:
    """Feasible start x (m) with goal and start y fixed, and what binds at each end."""

    min: float
    max: float
    binds_min: str  # "curvature", "obstacle", "sigmoid" (no curve) or "scan_bound"
    binds_max: str
    start_y: float
    resolution_m: float

    # serialisation, not the numerical core: `make mutate` leaves it alone
    # pragma: no mutate start
    def to_dict(self) -> dict:
        return {"min": self.min, "max": self.max, "binds_min": self.binds_min,
                "binds_max": self.binds_max, "start_y": self.start_y,
                "resolution_m": self.resolution_m}
    # pragma: no mutate end


def start_check(scenario: Scenario, x1: float, y1: float, w1: float | None = None, *,
                always_clearance: bool = True, exact: bool = True
                ) -> tuple[str | None, Hybrid | None, float, Clearance | None]:
    """Check one start: (failing constraint or None, hybrid, k_max, clearance).

    The blend is ``w1`` if given, else that start's optimal w1 (exact minimiser of J1). Same
    grids as :func:`plan` (J1 on ``N_GRID`` points, the path at 1 cm). Without
    ``always_clearance`` only the verdict is computed (clearance None): a start that fails on
    curvature is not checked for obstacles, and the obstacle check is the overlap test
    (:func:`planner.footprint.overlaps`, which agrees with the clearance's sign), at about
    half the cost.
    """
    goal = scenario.goal
    if not x1 > goal[0]:  # the reversing curve runs from the start back to the goal's x
        return "sigmoid", None, math.nan, None
    try:
        f, g = fit_curves((x1, y1), goal)
    except PlannerError:
        return "sigmoid", None, math.nan, None
    obj = J1Objective(f, g, x1, goal[0])
    if w1 is None:
        w1, _ = obj.minimise_exact(exact)
    hybrid = Hybrid(f, g, w1)
    kmax = obj.kappa_max(w1)
    if kmax > scenario.vehicle.kappa_limit and not always_clearance:
        return "curvature", hybrid, kmax, None
    path = sample_path(hybrid, x1, goal[0])
    if not always_clearance:  # the verdict only: the separating-axis overlap test
        hit = overlaps(scenario.vehicle, scenario.obstacles(), path.x, path.y, path.yaw).any()
        return ("obstacle" if hit else None), hybrid, kmax, None
    clr = clearance(scenario.vehicle, scenario.obstacles(), path.x, path.y, path.yaw,
                    per_pose=False)
    if kmax > scenario.vehicle.kappa_limit:
        return "curvature", hybrid, kmax, clr
    return (None if clr.collision_free else "obstacle"), hybrid, kmax, clr


class StartOutcome(enum.StrEnum):
    """What the planner says of one start (a cell of the feasible-start map)."""

    FEASIBLE = "feasible"
    CURVATURE = "curvature"  # the hybrid path's peak curvature exceeds the car's
    COLLISION = "collision"  # the swept outline meets an obstacle
    BOTH = "both"  # curvature and collision
    NO_CURVE = "no_curve"  # no sigmoid joins the ends
    INVALID = "invalid"  # not a legal start (inside the slot, behind the goal): set by callers


@dataclass(frozen=True)
class StartCell:
    """Both constraints at one start (a cell of the feasible-start map)."""

    curve: bool  # False: no sigmoid through the two ends (the start is too close to the goal)
    curvature_ok: bool
    collision_free: bool
    kappa_max: float  # 1/m (nan without a curve)
    clearance_m: float  # smallest outline distance to an obstacle along the path, m

    @property
    def outcome(self) -> StartOutcome:
        """feasible, curvature, collision, both (curvature and collision) or no_curve."""
        if not self.curve:
            return StartOutcome.NO_CURVE
        if self.curvature_ok and self.collision_free:
            return StartOutcome.FEASIBLE
        if not self.curvature_ok and not self.collision_free:
            return StartOutcome.BOTH
        return StartOutcome.CURVATURE if not self.curvature_ok else StartOutcome.COLLISION


def start_cell(scenario: Scenario, x1: float, y1: float, w1: float | None = None) -> StartCell:
    """Curvature and collision checks of the start (x1, y1), each whatever the other says."""
    _, hybrid, kmax, clr = start_check(scenario, x1, y1, w1)
    if hybrid is None:
        return StartCell(False, False, False, math.nan, math.nan)
    return StartCell(True, bool(kmax <= scenario.vehicle.kappa_limit), clr.collision_free,
                     float(kmax), float(clr.min_clearance_m))


def start_feasibility(scenario: Scenario, x1: float, y1: float,
                      w1: float | None = None, exact: bool = True) -> str | None:
    """None when the start (x1, y1) gives a feasible hybrid path; otherwise the failing
    constraint (see :func:`start_check`)."""
    return start_check(scenario, x1, y1, w1, always_clearance=False, exact=exact)[0]


def scan_bounds(scenario: Scenario) -> tuple[float, float]:
    """The start x that :func:`scan_start_range` scans, m: half a slot to two slots ahead of
    the goal."""
    x_goal, length = scenario.goal[0], scenario.slot.length
    return x_goal + 0.5 * length, x_goal + 2.0 * length


def scan_start_range(scenario: Scenario, *, resolution: float = 1e-3,
                     w1: float | None = None) -> StartRange:
    """Interval of start x where curvature and obstacle constraints hold (paper Figs. 10-11).

    Each start uses its own optimal w1 unless ``w1`` fixes the blend for all of them.
    A coarse scan finds the feasible run containing the scenario's start (or the longest one);
    bisection then locates each end to ``resolution`` m.
    """
    x_nom, y1 = scenario.start
    length = scenario.slot.length
    lo_bound, hi_bound = scan_bounds(scenario)
    xs = np.arange(lo_bound, hi_bound + 1e-12, length / 100.0)
    # the coarse scan only finds the feasible runs: its blend is the cheaper minimiser of J1
    # (on the grid, after a coarser scan: within 0.004 of the exact w1 over 300 random starts),
    # which can misjudge only a start at a constraint's edge; the ends are then bisected with
    # the exact minimiser, as every start of plan() is
    status = [start_feasibility(scenario, float(x), y1, w1, exact=False) for x in xs]
    ok = np.array([s is None for s in status])
    if not ok.any():
        raise PlannerError(f"no feasible start x in [{lo_bound:.2f}, {hi_bound:.2f}] m at "
                           f"y = {y1:.3f} m")
    runs, i = [], 0
    while i < ok.size:
        if ok[i]:
            j = i
            while j + 1 < ok.size and ok[j + 1]:
                j += 1
            runs.append((i, j))
            i = j + 1
        else:
            i += 1
    containing = [r for r in runs if xs[r[0]] <= x_nom <= xs[r[1]]]
    i0, i1 = containing[0] if containing else max(runs, key=lambda r: r[1] - r[0])

    def edge(inside: float, outside: float) -> tuple[float, str]:
        why = start_feasibility(scenario, outside, y1, w1)
        while abs(outside - inside) > resolution / 2:
            mid = 0.5 * (inside + outside)
            res = start_feasibility(scenario, mid, y1, w1)
            if res is None:
                inside = mid
            else:
                outside, why = mid, res
        return inside, why

    if i0 == 0:
        x_min, b_min = float(xs[0]), "scan_bound"
    else:
        x_min, b_min = edge(float(xs[i0]), float(xs[i0 - 1]))
    if i1 == ok.size - 1:
        x_max, b_max = float(xs[-1]), "scan_bound"
    else:
        x_max, b_max = edge(float(xs[i1]), float(xs[i1 + 1]))
    # snap inward onto the resolution grid: both ends stay feasible
    if b_min != "scan_bound":
        x_min = math.ceil(x_min / resolution - 1e-9) * resolution
    if b_max != "scan_bound":
        x_max = math.floor(x_max / resolution + 1e-9) * resolution
    return StartRange(round(x_min, 9), round(x_max, 9), b_min, b_max, y1, resolution)
