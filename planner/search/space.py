"""The space the Hybrid A* search (:func:`parksuite.planner.search.search.search`) walks:
its nodes, where the rear axle may go, the footprint test of a batch of poses, the cells,
the heuristic, the analytic Reeds-Shepp shots and each node's children, for one scenario and
one search's settings."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parksuite.models import Box, Scenario
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.arcs import Arc, Pose, arc_end, arc_poses, cusp_runs
from parksuite.planner.geometry.overlap import KERNEL_SWITCH, kernels, overlaps, prepare
from parksuite.planner.search.grid_heuristic import GridHeuristic
from parksuite.planner.search.reeds_shepp import shortest, words

GRID_RESOLUTION_M = 0.2  # cell of the holonomic heuristic's grid (paper car, scaled), m
FIELD_RESOLUTION_M = 0.10  # cell of the distance field that clears poses (paper car, scaled), m
MAX_YAW_RAD = math.radians(80.0)  # |yaw| bound: parallel parking never faces across the lane


@dataclass
class Node:
    """A node of the search: the pose a piece reached, the piece, its cost so far (m)."""

    pose: Pose
    direction: int  # of the piece that reached it (0 at the root)
    kappa: float
    g: float
    parent: Node | None
    arc: Arc | None


def bounds(scenario: Scenario, start: Pose, goal: Pose) -> tuple[float, float, float, float]:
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


class SearchSpace:
    """One search's space: the exit problem, from the parking goal out to the start
    (``root`` the goal, ``target`` the start), on the footprint grown by ``cfg.margin_m``."""

    def __init__(self, scenario: Scenario, start: Pose, goal: Pose, cfg) -> None:
        self.cfg = cfg
        self.v = v = scenario.vehicle
        self.boxes: tuple[Box, ...] = scenario.obstacles()
        self.area = lo_x, hi_x, lo_y, hi_y = bounds(scenario, start, goal)
        self.area_arr = np.array(self.area, dtype=float)
        pad = v.length + cfg.margin_m  # a disc of the car's cover is at most this far away
        self.box_arr = prepare(v, self.boxes, ((lo_x - pad, hi_x + pad, lo_y - pad, hi_y + pad),
                                               FIELD_RESOLUTION_M * length_scale(v.length),
                                               cfg.margin_m))
        # parallel parking in a slot never faces across the lane; a scene may face anywhere
        self.max_yaw = MAX_YAW_RAD if scenario.layout == "slot" else math.inf
        self.kmax = cfg.steer_fraction * v.kappa_limit
        self.radius = 1.0 / self.kmax
        levels = np.linspace(-self.kmax, self.kmax, cfg.steer_levels)
        self.sample_step = 0.5 * cfg.xy_resolution_m
        self.n_sub = max(2, int(math.ceil(cfg.step_m / self.sample_step)) + 1)
        s_sub = np.linspace(0.0, cfg.step_m, self.n_sub)[1:]
        # (direction, curvature) of each child, its arc lengths and curvatures per substep
        self.children = [(d, float(k)) for d in (1, -1) for k in levels]
        self.sigma = np.array([d for d, _ in self.children], dtype=float)[:, None] \
            * s_sub[None, :]
        self.kap_col = np.array([k for _, k in self.children])[:, None]
        # each child's turn and chord per substep (the same for every node), rad and m
        self.dth = self.sigma * self.kap_col
        self.chord = self.sigma * np.sinc(self.dth / (2.0 * np.pi))
        self.root, self.target = goal, start
        self.grid = GridHeuristic(self.boxes, self.area, start[:2], 0.5 * v.width,
                                  GRID_RESOLUTION_M * length_scale(v.length))

    def free(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> bool:
        """Whether every pose lies in the area and clears the obstacles by the margin."""
        lo_x, hi_x, lo_y, hi_y = self.area
        if (x.min() < lo_x or x.max() > hi_x or y.min() < lo_y or y.max() > hi_y
                or np.abs(yaw).max() > self.max_yaw):
            return False
        return not overlaps(self.v, self.box_arr, x, y, yaw, self.cfg.margin_m).any()

    def key(self, p: Pose, d: int) -> tuple[int, int, int, int]:
        """The cell of pose ``p`` reached in direction ``d``."""
        cfg = self.cfg
        return (int(math.floor(p[0] / cfg.xy_resolution_m)),
                int(math.floor(p[1] / cfg.xy_resolution_m)),
                int(math.floor(p[2] / cfg.yaw_resolution_rad)), d)

    def heuristic(self, p: Pose) -> float:
        """Cost to go, m: the larger of the distance (or the turn at full lock) and the way
        around the obstacles where the grid has one, weighted."""
        t = self.target
        dyaw = abs((p[2] - t[2] + math.pi) % (2 * math.pi) - math.pi)
        h = max(math.hypot(p[0] - t[0], p[1] - t[1]), self.radius * dyaw)
        around = self.grid(p[0], p[1])  # around the obstacles, where the grid has a value
        return self.cfg.heuristic_weight * (max(h, around) if around < math.inf else h)

    def in_sight(self, p: Pose) -> bool:
        """Whether a shot from ``p`` is worth trying (the way around is not much longer than
        the straight line)."""
        if self.cfg.shot_detour == math.inf:
            return True
        straight = math.hypot(p[0] - self.target[0], p[1] - self.target[1])
        return self.grid(p[0], p[1]) <= self.cfg.shot_detour * straight + self.grid.res

    def shot(self, node: Node) -> list[Arc] | None:
        """The first collision-free Reeds-Shepp shot from ``node`` to the target, or None."""
        cfg = self.cfg
        for arcs in (words(node.pose, self.target, self.radius)[:cfg.shot_words]
                     if cfg.shot_words > 1 else [shortest(node.pose, self.target, self.radius)]):
            if arcs is not None and self.shot_ok(node, arcs):
                return arcs
        return None

    def shot_ok(self, node: Node, arcs: list[Arc]) -> bool:
        # every one-direction run that ends at a cusp (the node's own, if the shot turns back,
        # and the shot's inner ones) must be at least min_segment_m long
        runs = cusp_runs(arcs, node.direction, run_length(node) if node.direction else 0.0)
        if any(r < self.cfg.min_segment_m for r in runs):
            return False
        p = node.pose
        for a in arcs:
            m = max(2, int(math.ceil(a.length / self.sample_step)) + 1)
            xs, ys, ths = arc_poses(p, a, np.linspace(0.0, a.length, m))
            if not self.free(xs, ys, ths):
                return False
            p = arc_end(p, a)
        return True

    def shot_cost(self, node: Node, arcs: list[Arc]) -> float:
        """The cost of the path through ``node`` and then ``arcs``, m."""
        cfg, kmax = self.cfg, self.kmax
        g, d, k = node.g, node.direction, node.kappa
        for a in arcs:
            g += a.length * (1.0 + cfg.steer_cost * abs(a.kappa) / kmax)
            if d and a.direction != d:
                g += cfg.gear_cost_m
            g += cfg.steer_change_cost_m * abs(a.kappa - k) / (2 * kmax)
            d, k = a.direction, a.kappa
        return g

    def step_cost(self, node: Node, d: int, kappa: float) -> float:
        """The cost of ``node``'s child by one step in direction ``d`` at ``kappa``, m."""
        cfg = self.cfg
        g = node.g + cfg.step_m * (1.0 + cfg.steer_cost * abs(kappa) / self.kmax)
        if node.direction and d != node.direction:
            g += cfg.gear_cost_m
        if node.arc is not None:
            g += cfg.steer_change_cost_m * abs(kappa - node.kappa) / (2 * self.kmax)
        return g

    def free_children(self, node: Node) -> list[tuple[int, Pose]]:
        """(index into ``children``, end pose) of each child of ``node`` whose step stays in
        the area and clears the obstacles: every child at once, one overlap test."""
        lo_x, hi_x, lo_y, hi_y = self.area
        x0, y0, th0 = node.pose
        dth, chord = self.dth, self.chord
        mid = th0 + 0.5 * dth
        cxs, cys, cths = x0 + chord * np.cos(mid), y0 + chord * np.sin(mid), th0 + dth
        prep = self.box_arr
        if KERNEL_SWITCH.compiled() and not len(prep.boxes):
            field, cover, pairs = prep.field, prep.cover, prep.pairs
            ok = kernels.rows_free(cxs, cys, cths, np.cos(cths), np.sin(cths), self.area_arr,
                                   self.max_yaw, self.cfg.margin_m, cover.lon, cover.radius_m,
                                   field.lower, field.x0, field.y0, field.res, pairs.rects,
                                   pairs.pieces.vertices, pairs.pieces.normals,
                                   pairs.pieces.lo, pairs.pieces.hi, pairs.lo, pairs.hi,
                                   pairs.reach_m)
            return [(j, (float(cxs[j, -1]), float(cys[j, -1]), float(cths[j, -1])))
                    for j in np.flatnonzero(ok).tolist()]
        ok = ((cxs.min(axis=1) >= lo_x) & (cxs.max(axis=1) <= hi_x) & (cys.min(axis=1) >= lo_y)
              & (cys.max(axis=1) <= hi_y) & (np.abs(cths).max(axis=1) <= self.max_yaw))
        if ok.any():
            hit = overlaps(self.v, self.box_arr, cxs[ok].ravel(), cys[ok].ravel(),
                           cths[ok].ravel(), self.cfg.margin_m).reshape(-1, self.n_sub - 1)
            ok[np.flatnonzero(ok)[hit.any(axis=1)]] = False
        return [(j, (float(cxs[j, -1]), float(cys[j, -1]), float(cths[j, -1])))
                for j in np.flatnonzero(ok).tolist()]


def chain(node: Node) -> list[Arc]:
    arcs = []
    while node.arc is not None:
        arcs.append(node.arc)
        node = node.parent  # type: ignore[assignment]
    return arcs[::-1]


def run_length(node: Node) -> float:
    """Length of the one-direction run of pieces that ends at ``node``, m."""
    total, d = 0.0, node.direction
    while node.arc is not None and node.direction == d:
        total += node.arc.length
        node = node.parent  # type: ignore[assignment]
    return total
