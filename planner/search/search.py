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

from parksuite.models import Scenario
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.arcs import Arc, Pose, chain_end, reverse_arcs
from parksuite.planner.geometry.steer_sweep import arc_stops, stops_blocked
from parksuite.planner.search.space import Node, SearchSpace, chain

FINE_BELOW_M = 2.0  # paper-car slot free length below which the fine grid is used, m


class SearchStop(enum.Enum):
    """Why the search stopped."""

    FOUND = "found"
    EXPANSION_LIMIT = "expansion_limit"  # max_expansions nodes expanded
    TIME_LIMIT = "time_limit"  # max_time_s of wall time spent
    EXHAUSTED = "exhausted"  # no reachable cell is left to expand
    GOAL_BLOCKED = "goal_blocked"  # the car at the goal overlaps an obstacle
    START_BLOCKED = "start_blocked"  # the car at the start overlaps an obstacle
    STEER_BLOCKED = "steer_blocked"  # steering at standstill turns a tyre into an obstacle
    AT_GOAL = "at_goal"  # the start is the goal: nothing to plan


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


AT_GOAL_M, AT_GOAL_RAD = 0.01, 0.01  # a start this close to the goal is the goal (m, rad)


def at_goal(start: Pose, goal: Pose, cfg: SearchConfig) -> SearchResult | None:
    """An empty result that says why, where ``start`` is the goal to within ``AT_GOAL_M`` and
    ``AT_GOAL_RAD`` (a manoeuvre there would drive out and back in for nothing); else None."""
    dxy, dyaw = end_error(start, (), goal)
    if dxy > AT_GOAL_M or dyaw > AT_GOAL_RAD:
        return None
    return SearchResult(SearchStop.AT_GOAL, (), 0, 0.0,
                        f"the start is the goal ({dxy:.3f} m, {dyaw:.3f} rad away): nothing to "
                        "plan", cfg, 0.0)


def search(scenario: Scenario, start: Pose, goal: Pose,
           config: SearchConfig | None = None) -> SearchResult:
    """A collision-free manoeuvre from ``start`` to ``goal`` (rear-axle poses, canonical frame:
    the kerb at y = 0, the lane at y > depth) for the scenario's car and obstacles."""
    cfg = config or SearchConfig().for_scenario(scenario)
    t0 = time.perf_counter()
    space = SearchSpace(scenario, start, goal, cfg)

    def done(stop: SearchStop, n: int, why: str | None, arcs: tuple[Arc, ...] = (),
             cost: float = math.inf) -> SearchResult:
        return SearchResult(stop, arcs, n, time.perf_counter() - t0, why, cfg, cost)

    for label, pose, stop in (("goal", goal, SearchStop.GOAL_BLOCKED),
                              ("start", start, SearchStop.START_BLOCKED)):
        if not space.free(*(np.array([c]) for c in pose)):
            return done(stop, 0, f"the car at the {label} ({pose[0]:.3f}, {pose[1]:.3f}) m, "
                        f"{pose[2]:+.3f} rad is within {cfg.margin_m:.3f} m of an obstacle or "
                        f"outside the search area")
    root = space.root
    best_g: dict[tuple[int, int, int, int], float] = {space.key(root, 0): 0.0}
    tie = 0
    open_heap: list[tuple[float, int, Node]] = [
        (space.heuristic(root), tie, Node(root, 0, 0.0, 0.0, None, None))]
    closed: set[tuple[int, int, int, int]] = set()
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
        k = space.key(node.pose, node.direction)
        if k in closed:
            continue
        closed.add(k)
        if expansions % cfg.shot_every == 0 and space.in_sight(node.pose):
            arcs = space.shot(node)
            if arcs is not None:
                cost = space.shot_cost(node, arcs)
                if best is None:
                    stop_at = min(cfg.max_expansions, expansions + cfg.refine_expansions)
                if best is None or cost < best[0]:
                    best = (cost, chain(node) + arcs)
        expansions += 1
        for j, pose in space.free_children(node):
            d, kappa = space.children[j]
            ck = space.key(pose, d)
            if ck in closed:
                continue
            g = space.step_cost(node, d, kappa)
            if g >= best_g.get(ck, math.inf):
                continue
            best_g[ck] = g
            tie += 1
            heapq.heappush(open_heap, (g + space.heuristic(pose), tie,
                                       Node(pose, d, float(kappa), g, node,
                                             Arc(d, kappa, cfg.step_m))))
    if best is not None:
        return done(SearchStop.FOUND, expansions, None, tuple(reverse_arcs(best[1])), best[0])
    return done(SearchStop.EXHAUSTED, expansions,
                f"every reachable cell was expanded ({expansions}) without a path")


def end_error(start: Pose, arcs: tuple[Arc, ...], goal: Pose) -> tuple[float, float]:
    """Position (m) and heading (rad) by which ``arcs`` driven from ``start`` miss ``goal``."""
    x, y, yaw = chain_end(start, arcs)
    return (math.hypot(x - goal[0], y - goal[1]),
            abs((yaw - goal[2] + math.pi) % (2 * math.pi) - math.pi))


def steer_checked(scenario: Scenario, start: Pose, res: SearchResult,
                  margin_m: float) -> SearchResult:
    """``res``, or where its manoeuvre's steering at standstill turns a front tyre within
    ``margin_m`` (m) of an obstacle (:mod:`parksuite.planner.geometry.steer_sweep`), a result
    without arcs that says where."""
    if not res.found:
        return res
    v = scenario.vehicle
    blocked = stops_blocked(v, scenario.obstacles(), arc_stops(v, start, res.arcs), margin_m)
    if blocked is None:
        return res
    (x, y, _), name = blocked
    return dataclasses.replace(
        res, stop=SearchStop.STEER_BLOCKED, arcs=(), cost=math.inf,
        reason=f"steering at standstill at ({x:.2f}, {y:.2f}) turns a front tyre within "
               f"{margin_m:.3f} m of {name}")
