"""The feasible start range of the paper's curve (paper Figs. 10-11): one start checked on
curvature and obstacles (:func:`start_check`), classified (:func:`start_cell`), and the scan of
start x with the goal and start y fixed (:func:`scan_start_range`)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from parksuite.models import Scenario
from parksuite.planner.geometry.footprint import Clearance, clearance
from parksuite.planner.geometry.overlap import overlaps
from parksuite.planner.paper.curves import Hybrid, PlannerError, fit_curves
from parksuite.planner.paper.objective import J1Objective
from parksuite.planner.path import sample_path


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
    (:func:`parksuite.planner.geometry.overlap.overlaps`, which agrees with the clearance's sign),
    at about half the cost.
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
