"""Multi-manoeuvre search planner: Hybrid A* with Reeds-Shepp shots (Dolgov, Thrun, Montemerlo
and Diebel, "Path planning for autonomous vehicles in unknown semi-structured environments",
IJRR 29(5), 2010), for slots too short for the paper's one-move curve.

The search runs over cells of (x, y, yaw, direction) on the car's own footprint check
(:func:`parksuite.planner.geometry.overlap.overlaps`, the outline grown by a clearance margin),
expanding each node by arcs of one step length at a few steering levels in both directions. Every
few expansions it tries an analytic Reeds-Shepp shot (:mod:`parksuite.planner.search.reeds_shepp`)
to the target; the first collision-free shot is a path; the search goes on for ``refine_expansions``
more (or until no open node can beat it) and returns the cheapest path it found. Costs: path length,
plus penalties for a change of direction (a gear change), for steering, and for a change of steering
between pieces.

It searches the way *out* of the slot: from the parking goal to the start, where the open lane
makes shots succeed early, then drives the result backwards
(:func:`parksuite.planner.arcs.reverse_arcs`): leaving a slot and entering it are the same path for
a car that can reverse. The result is a sequence of one-direction segments of arcs and straights
(piecewise-constant curvature, like every Hybrid A* path); :mod:`parksuite.planner.search.smooth`
gives the curvature-continuous variant.

Limits: a budget of expansions and of wall time; running out of either, or of reachable cells,
is a clear negative result (:class:`SearchStop`), never an exception.
"""

from __future__ import annotations

import dataclasses
import enum
import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np

from parksuite.models import Box, Scenario
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.arcs import Arc, Pose, arc_end, arc_poses, chain_end, cusp_runs, reverse_arcs
from parksuite.planner.geometry.overlap import overlaps, prepare
from parksuite.planner.search.grid_heuristic import GridHeuristic
from parksuite.planner.search.reeds_shepp import shortest, words

GRID_RESOLUTION_M = 0.2  # cell of the holonomic heuristic's grid (paper car, scaled), m
FIELD_RESOLUTION_M = 0.10  # cell of the distance field that clears poses (paper car, scaled), m
FINE_BELOW_M = 2.0  # paper-car slot free length below which the fine grid is used, m
MAX_YAW_RAD = math.radians(80.0)  # |yaw| bound: parallel parking never faces across the lane


class SearchStop(enum.Enum):
    """Why the search stopped."""

    FOUND = "found"
    EXPANSION_LIMIT = "expansion_limit"  # max_expansions nodes expanded
    TIME_LIMIT = "time_limit"  # max_time_s of wall time spent
    EXHAUSTED = "exhausted"  # no reachable cell is left to expand
    GOAL_BLOCKED = "goal_blocked"  # the car at the goal overlaps an obstacle
    START_BLOCKED = "start_blocked"  # the car at the start overlaps an obstacle
    STEER_BLOCKED = "steer_blocked"  # steering at standstill turns a tyre into an obstacle


@dataclass(frozen=True)
class SearchConfig:
    """Settings of the search. Lengths are for the paper car (4.30 m) and scale with the car's
    length (:meth:`for_vehicle`); the rest are dimensionless or in radians.

    Attributes
    ----------
    xy_resolution_m : float
        Cell size in x and y, m.
    yaw_resolution_rad : float
        Cell size in yaw, rad.
    step_m : float
        Arc length of one expansion, m (longer than a cell's diagonal, so a child leaves its
        parent's cell).
    steer_fraction : float
        Planned curvature limit as a share of the car's tan(delta_max) / l: the rest is left
        to the tracker for corrections.
    steer_levels : int
        Steering levels per direction (odd: straight ahead included).
    margin_m : float
        Clearance kept from every obstacle, m (the outline is grown by it).
    gear_cost_m : float
        Cost of a change of direction, m of path.
    steer_cost : float
        Extra cost per m of path at full planned lock (linear in the steering).
    steer_change_cost_m : float
        Cost of a change of steering from full lock one way to the other between pieces, m.
    shot_every : int
        A Reeds-Shepp shot is tried every this many expansions (and at the first).
    refine_expansions : int
        Expansions spent after the first path looking for a cheaper one (the costs above,
        gear changes inside the shots included); the cheapest path found is returned. Off by
        default: on the matrix's short slots 1500 and 5000 more expansions found no path
        with fewer gear changes and doubled the planning time.
    min_segment_m : float
        Shortest segment between cusps that a shot may create, m.
    max_expansions : int
    max_time_s : float
        Wall-time budget of one search, s.
    shot_words : int
        Reeds-Shepp words a shot tries, shortest first (1: the shortest alone).
    heuristic_weight : float
        The heuristic's weight (weighted A*: above 1 the search expands towards the target
        first and its path may cost up to that factor more than the cheapest).
    shot_detour : float
        A shot is tried only where the way around the obstacles to the target (the grid
        heuristic) is at most this factor longer than the straight line, plus one grid cell
        (an obstacle in between makes the shot fail anyway); infinite: always.
    """

    xy_resolution_m: float = 0.10
    yaw_resolution_rad: float = math.radians(1.5)
    step_m: float = 0.20
    steer_fraction: float = 0.80
    steer_levels: int = 7
    margin_m: float = 0.05
    gear_cost_m: float = 5.0
    steer_cost: float = 0.2
    steer_change_cost_m: float = 0.5
    shot_every: int = 3
    refine_expansions: int = 0
    min_segment_m: float = 0.10
    max_expansions: int = 20000
    max_time_s: float = 3.0
    heuristic_weight: float = 1.0
    shot_words: int = 1
    shot_detour: float = math.inf

    def for_vehicle(self, car_length_m: float) -> SearchConfig:
        """The length settings scaled by the car's length over the paper car's."""
        k = length_scale(car_length_m)
        return SearchConfig(**{**vars(self), **{name: getattr(self, name) * k for name in (
            "xy_resolution_m", "step_m", "margin_m", "gear_cost_m", "steer_change_cost_m",
            "min_segment_m")}})

    def for_scenario(self, scenario: Scenario) -> SearchConfig:
        """:meth:`for_vehicle`, refined for a short slot (free length under ``FINE_BELOW_M``,
        scaled): half the step and cell, and a yaw cell of 0.6 deg, so that the small moves a
        short slot allows still leave their cell (measured: at 1.5 deg and 0.2 m the search
        exhausts the cells around the goal of the ISO slot without a way out)."""
        cfg = self.for_vehicle(scenario.vehicle.length)
        free = scenario.slot.length - scenario.vehicle.length
        if free >= FINE_BELOW_M * length_scale(scenario.vehicle.length):
            return cfg
        return dataclasses.replace(
            cfg, step_m=cfg.step_m / 2, xy_resolution_m=cfg.xy_resolution_m / 2,
            yaw_resolution_rad=min(cfg.yaw_resolution_rad, math.radians(0.6)))


@dataclass(frozen=True)
class SearchResult:
    """Outcome of :func:`search`: the parking manoeuvre's pieces from the start to the goal
    (empty unless ``stop`` is FOUND)."""

    stop: SearchStop
    arcs: tuple[Arc, ...]
    expansions: int
    time_s: float
    reason: str | None = None
    config: SearchConfig = field(default_factory=SearchConfig)
    cost: float = math.inf  # the path's cost (the costs of SearchConfig), m
    method: str = "hybrid-a*"  # what found it: hybrid-a*, exit-first, exit-first + hybrid-a*

    @property
    def found(self) -> bool:
        return self.stop is SearchStop.FOUND


@dataclass
class _Node:
    pose: Pose
    direction: int  # of the piece that reached it (0 at the root)
    kappa: float
    g: float
    parent: _Node | None
    arc: Arc | None


def _bounds(scenario: Scenario, start: Pose, goal: Pose) -> tuple[float, float, float, float]:
    """Where the rear axle may go: the slot, its neighbours and a strip of lane, m; for a
    scene (its frame turned to the goal's heading) two car lengths around start and goal."""
    v, s = scenario.vehicle, scenario.slot
    if scenario.layout == "scene":
        xs, ys = (start[0], goal[0]), (start[1], goal[1])
        return (min(xs) - 2 * v.length, max(xs) + 2 * v.length, min(ys) - 2 * v.length,
                max(ys) + 2 * v.length)
    lo_x = min(start[0], goal[0], 0.0) - v.length
    hi_x = max(start[0], goal[0], s.length) + v.length
    hi_y = max(start[1], goal[1], s.depth) + v.length
    return lo_x, hi_x, 0.0, hi_y


def search(scenario: Scenario, start: Pose, goal: Pose,
           config: SearchConfig | None = None) -> SearchResult:
    """A collision-free manoeuvre from ``start`` to ``goal`` (rear-axle poses, canonical frame:
    the kerb at y = 0, the lane at y > depth) for the scenario's car and obstacles."""
    cfg = config or SearchConfig().for_scenario(scenario)
    t0 = time.perf_counter()
    v = scenario.vehicle
    boxes: tuple[Box, ...] = scenario.obstacles()
    lo_x, hi_x, lo_y, hi_y = _bounds(scenario, start, goal)
    pad = v.length + cfg.margin_m  # a disc of the car's cover is at most this far from the axle
    box_arr = prepare(v, boxes, ((lo_x - pad, hi_x + pad, lo_y - pad, hi_y + pad),
                                 FIELD_RESOLUTION_M * length_scale(v.length), cfg.margin_m))
    # parallel parking in a slot never faces across the lane; a scene's start may face anywhere
    max_yaw = MAX_YAW_RAD if scenario.layout == "slot" else math.inf

    def free(x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> bool:
        if (x.min() < lo_x or x.max() > hi_x or y.min() < lo_y or y.max() > hi_y
                or np.abs(yaw).max() > max_yaw):
            return False
        return not overlaps(v, box_arr, x, y, yaw, cfg.margin_m).any()

    def done(stop: SearchStop, n: int, why: str | None, arcs: tuple[Arc, ...] = (),
             cost: float = math.inf) -> SearchResult:
        return SearchResult(stop, arcs, n, time.perf_counter() - t0, why, cfg, cost)

    for label, pose, stop in (("goal", goal, SearchStop.GOAL_BLOCKED),
                              ("start", start, SearchStop.START_BLOCKED)):
        if not free(*(np.array([c]) for c in pose)):
            return done(stop, 0, f"the car at the {label} ({pose[0]:.3f}, {pose[1]:.3f}) m, "
                        f"{pose[2]:+.3f} rad is within {cfg.margin_m:.3f} m of an obstacle or "
                        f"outside the search area")
    kmax = cfg.steer_fraction * v.kappa_limit
    radius = 1.0 / kmax
    levels = np.linspace(-kmax, kmax, cfg.steer_levels)
    sample_step = 0.5 * cfg.xy_resolution_m
    n_sub = max(2, int(math.ceil(cfg.step_m / sample_step)) + 1)
    s_sub = np.linspace(0.0, cfg.step_m, n_sub)[1:]
    children = [(d, float(k)) for d in (1, -1) for k in levels]  # (direction, curvature)
    sigma = np.array([d for d, _ in children], dtype=float)[:, None] * s_sub[None, :]
    kap_col = np.array([k for _, k in children])[:, None]
    # the exit problem: from the goal out to the start
    root, target = goal, start

    def key(p: Pose, d: int) -> tuple[int, int, int, int]:
        return (int(math.floor(p[0] / cfg.xy_resolution_m)),
                int(math.floor(p[1] / cfg.xy_resolution_m)),
                int(math.floor(p[2] / cfg.yaw_resolution_rad)), d)

    grid = GridHeuristic(boxes, (lo_x, hi_x, lo_y, hi_y), target[:2], 0.5 * v.width,
                         GRID_RESOLUTION_M * length_scale(v.length))

    def heuristic(p: Pose) -> float:
        dyaw = abs((p[2] - target[2] + math.pi) % (2 * math.pi) - math.pi)
        h = max(math.hypot(p[0] - target[0], p[1] - target[1]), radius * dyaw)
        around = grid(p[0], p[1])  # around the obstacles, where the grid has a value
        return cfg.heuristic_weight * (max(h, around) if around < math.inf else h)

    def in_sight(p: Pose) -> bool:
        if cfg.shot_detour == math.inf:
            return True
        straight = math.hypot(p[0] - target[0], p[1] - target[1])
        return grid(p[0], p[1]) <= cfg.shot_detour * straight + grid.res

    def shot(node: _Node) -> list[Arc] | None:
        for arcs in (words(node.pose, target, radius)[:cfg.shot_words] if cfg.shot_words > 1
                     else [shortest(node.pose, target, radius)]):
            if arcs is not None and shot_ok(node, arcs):
                return arcs
        return None

    def shot_ok(node: _Node, arcs: list[Arc]) -> bool:
        # every one-direction run that ends at a cusp (the node's own, if the shot turns back,
        # and the shot's inner ones) must be at least min_segment_m long
        runs = cusp_runs(arcs, node.direction, _run_length(node) if node.direction else 0.0)
        if any(r < cfg.min_segment_m for r in runs):
            return False
        p = node.pose
        for a in arcs:
            m = max(2, int(math.ceil(a.length / sample_step)) + 1)
            xs, ys, ths = arc_poses(p, a, np.linspace(0.0, a.length, m))
            if not free(xs, ys, ths):
                return False
            p = arc_end(p, a)
        return True

    start_node = _Node(root, 0, 0.0, 0.0, None, None)
    best_g: dict[tuple[int, int, int, int], float] = {key(root, 0): 0.0}
    tie = 0
    open_heap: list[tuple[float, int, _Node]] = [(heuristic(root), tie, start_node)]
    closed: set[tuple[int, int, int, int]] = set()
    def shot_cost(node: _Node, arcs: list[Arc]) -> float:
        g, d, k = node.g, node.direction, node.kappa
        for a in arcs:
            g += a.length * (1.0 + cfg.steer_cost * abs(a.kappa) / kmax)
            if d and a.direction != d:
                g += cfg.gear_cost_m
            g += cfg.steer_change_cost_m * abs(a.kappa - k) / (2 * kmax)
            d, k = a.direction, a.kappa
        return g

    best: tuple[float, list[Arc]] | None = None
    stop_at = cfg.max_expansions
    expansions = 0
    while open_heap:
        if best is not None and (expansions >= stop_at or open_heap[0][0] >= best[0]
                                 or time.perf_counter() - t0 > cfg.max_time_s):
            break
        if expansions >= cfg.max_expansions:
            return done(SearchStop.EXPANSION_LIMIT, expansions,
                        f"no path within {cfg.max_expansions} expansions")
        if time.perf_counter() - t0 > cfg.max_time_s:
            return done(SearchStop.TIME_LIMIT, expansions,
                        f"no path within {cfg.max_time_s:g} s of search")
        _, _, node = heapq.heappop(open_heap)
        k = key(node.pose, node.direction)
        if k in closed:
            continue
        closed.add(k)
        if expansions % cfg.shot_every == 0 and in_sight(node.pose):
            arcs = shot(node)
            if arcs is not None:
                cost = shot_cost(node, arcs)
                if best is None:
                    stop_at = min(cfg.max_expansions, expansions + cfg.refine_expansions)
                if best is None or cost < best[0]:
                    best = (cost, _chain(node) + arcs)
        expansions += 1
        # every child of the node at once: poses (children, substeps), one overlap test
        x0, y0, th0 = node.pose
        dth = sigma * kap_col
        chord = sigma * np.sinc(dth / (2.0 * np.pi))
        mid = th0 + 0.5 * dth
        cxs, cys, cths = x0 + chord * np.cos(mid), y0 + chord * np.sin(mid), th0 + dth
        ok = ((cxs.min(axis=1) >= lo_x) & (cxs.max(axis=1) <= hi_x) & (cys.min(axis=1) >= lo_y)
              & (cys.max(axis=1) <= hi_y) & (np.abs(cths).max(axis=1) <= max_yaw))
        if ok.any():
            hit = overlaps(v, box_arr, cxs[ok].ravel(), cys[ok].ravel(), cths[ok].ravel(),
                           cfg.margin_m).reshape(-1, n_sub - 1).any(axis=1)
            ok[np.flatnonzero(ok)[hit]] = False
        for j in np.flatnonzero(ok).tolist():
            d, kappa = children[j]
            arc = Arc(d, kappa, cfg.step_m)
            pose = (float(cxs[j, -1]), float(cys[j, -1]), float(cths[j, -1]))
            ck = key(pose, d)
            if ck in closed:
                continue
            g = node.g + cfg.step_m * (1.0 + cfg.steer_cost * abs(kappa) / kmax)
            if node.direction and d != node.direction:
                g += cfg.gear_cost_m
            if node.arc is not None:
                g += cfg.steer_change_cost_m * abs(kappa - node.kappa) / (2 * kmax)
            if g >= best_g.get(ck, math.inf):
                continue
            best_g[ck] = g
            tie += 1
            heapq.heappush(open_heap, (g + heuristic(pose), tie,
                                       _Node(pose, d, float(kappa), g, node, arc)))
    if best is not None:
        return done(SearchStop.FOUND, expansions, None, tuple(reverse_arcs(best[1])), best[0])
    return done(SearchStop.EXHAUSTED, expansions,
                f"every reachable cell was expanded ({expansions}) without a path")


def _chain(node: _Node) -> list[Arc]:
    arcs = []
    while node.arc is not None:
        arcs.append(node.arc)
        node = node.parent  # type: ignore[assignment]
    return arcs[::-1]


def _run_length(node: _Node) -> float:
    """Length of the one-direction run of pieces that ends at ``node``, m."""
    total, d = 0.0, node.direction
    while node.arc is not None and node.direction == d:
        total += node.arc.length
        node = node.parent  # type: ignore[assignment]
    return total


def end_error(start: Pose, arcs: tuple[Arc, ...], goal: Pose) -> tuple[float, float]:
    """Position (m) and heading (rad) by which ``arcs`` driven from ``start`` miss ``goal``."""
    x, y, yaw = chain_end(start, arcs)
    return (math.hypot(x - goal[0], y - goal[1]),
            abs((yaw - goal[2] + math.pi) % (2 * math.pi) - math.pi))
