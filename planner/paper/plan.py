"""Planning a parallel-parking path (paper section 3): fit f and g, blend them with the w1 found
by simulated annealing on J1 (Eq. 16), check curvature and obstacles, scan the feasible start x.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

from parksuite.models import Scenario
from parksuite.models.criteria import gear_changes
from parksuite.planner.geometry.footprint import Clearance, clearance
from parksuite.planner.paper.annealing import AnnealResult
from parksuite.planner.paper.approach import ApproachInfo, plan_approach
from parksuite.planner.paper.curves import Hybrid, PlannerError, Quintic, Sigmoid, fit_curves
from parksuite.planner.paper.objective import CurveStats, J1Objective, curve_stats
from parksuite.planner.paper.start_range import StartRange, scan_start_range
from parksuite.planner.path import Path, sample_path
from parksuite.planner.segments import Segment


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
    # a plan from wherever the car stopped (parksuite.planner.paper.approach): the whole manoeuvre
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


# the approach from any stop (the segments' planner): outside `make mutate`'s core
# pragma: no mutate start
def plan(scenario: Scenario, *, seed: int = 0, ds: float = 0.01,
         approach: bool = True) -> PlanResult:
    """Plan ``scenario``: the paper's hybrid curve with w1 from simulated annealing (Table 1)
    where the start is a feasible start of it (heading along the lane); from anywhere else
    (with ``approach``) the approach to a start in the feasible window first
    (:mod:`parksuite.planner.paper.approach`). Raises :class:`PlannerError` when no curve exists at
    all."""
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
    sa = obj.anneal((0.0, 1.0), seed=seed)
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
