"""The compiled collision kernels (planner/geometry/kernels.py) against what they replace: the
overlap test's numpy pass (answers equal to the bit, so the search finds the same path whichever
pass runs), the search's children against their numpy form, and the tyres' distance against
shapely's (GEOS, computed apart) to rounding.

Poses are drawn where the answers change: near the obstacles, and on the grown outline's edge
(a pose moved to just touch a piece), where a different order of arithmetic would show."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import shapely

from parksuite.models import Box, Obstacle, ObstacleKind, Scenario, get_scenario
from parksuite.models.scene import check_polygon
from parksuite.planner.geometry import kernels
from parksuite.planner.geometry.footprint import clearance
from parksuite.planner.geometry.overlap import (
    KERNEL_SWITCH,
    _overlaps_compiled,
    _overlaps_numpy,
    prepare,
)
from parksuite.planner.geometry.steer_sweep import _tyres_clearance, tyre_octagon
from parksuite.planner.search.search import SearchConfig
from parksuite.planner.search.space import Node, SearchSpace

CAR = get_scenario("paper").vehicle
BOUNDS = (-6.0, 6.0, -5.0, 5.0)  # m
ROUNDING_M = 1e-12  # the tyres' distance against shapely's


def _obstacles(rng: np.random.Generator, boxes: bool = False) -> list:
    """Random convex polygons, a concave V (several pieces), a low kerb (its parts rule) and,
    with ``boxes``, two boxes the whole outline touches."""
    out: list = []
    for i in range(6):
        cx, cy = rng.uniform(-4.5, 4.5), rng.uniform(-3.5, 3.5)
        r = rng.uniform(0.3, 1.2)
        ang = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(3, 8))))
        out.append(Obstacle(f"o{i}", check_polygon([(cx + r * math.cos(a), cy + r * math.sin(a))
                                                    for a in ang]), 1.0))
    out.append(Obstacle("v", check_polygon([(-5, -4), (-3, -4), (-3, -2), (-4, -3), (-5, -2)]),
                        1.0))
    out.append(Obstacle("kerb", check_polygon([(1, -4.8), (5, -4.8), (5, -4.5), (1, -4.5)]),
                        0.15, ObstacleKind.KERB))
    if boxes:
        out += [Box("b0", -1.0, 0.0, 3.0, 4.0), Box("b1", 2.0, -2.0, 3.0, -1.0)]
    return out


def _poses(rng: np.random.Generator, obs: list, n: int) -> tuple[np.ndarray, ...]:
    """Poses over the area, half of them slid along their heading's normal until the car's
    outline just touches an obstacle (bisection to 1e-13 m): the boundary cases."""
    x, y = rng.uniform(-7.0, 7.0, n), rng.uniform(-6.0, 6.0, n)
    yaw = rng.uniform(-math.pi, math.pi, n)
    plain = prepare(CAR, obs)
    half = n // 2
    lo, hi = np.zeros(half), np.full(half, 3.0)
    nx, ny = -np.sin(yaw[:half]), np.cos(yaw[:half])
    start = _overlaps_numpy(CAR, plain, x[:half], y[:half], yaw[:half], 0.0)
    for _ in range(45):  # the offset where the answer flips, from the start's answer
        mid = 0.5 * (lo + hi)
        flip = _overlaps_numpy(CAR, plain, x[:half] + mid * nx, y[:half] + mid * ny,
                               yaw[:half], 0.0) != start
        hi, lo = np.where(flip, mid, hi), np.where(flip, lo, mid)
    x[:half] += hi * nx
    y[:half] += hi * ny
    return x, y, yaw


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow),
                                  pytest.param(2, marks=pytest.mark.slow)])
@pytest.mark.parametrize("boxes", [False, True])
def test_the_compiled_overlap_test_gives_the_numpy_answers_to_the_bit(seed, boxes):
    rng = np.random.default_rng(seed)
    obs = _obstacles(rng, boxes)
    x, y, yaw = _poses(rng, obs, 3000)
    for margin in (0.0, 0.05):  # m
        for prep in (prepare(CAR, obs), prepare(CAR, obs, (BOUNDS, 0.07, margin))):
            want = _overlaps_numpy(CAR, prep, x, y, yaw, margin)
            got = _overlaps_compiled(CAR, prep, x, y, yaw, margin)
            assert 200 < want.sum() < len(x) - 200  # both answers are well represented
            np.testing.assert_array_equal(got, want)


def test_the_search_children_are_the_same_through_the_kernel(monkeypatch):
    rng = np.random.default_rng(4)
    obs = _obstacles(rng)
    start, goal = (0.0, 0.0, 0.0), (3.0, 1.0, 0.2)
    scenario = Scenario(name="kernels", vehicle=CAR, layout="scene", start_xy=start[:2],
                        start_yaw=start[2], goal_xy=goal[:2], goal_yaw=goal[2],
                        extra_obstacles=tuple(obs))
    space = SearchSpace(scenario, start, goal, SearchConfig().for_vehicle(CAR.length))
    nodes = [Node((float(a), float(b), float(c)), 1, 0.0, 0.0, None, None)
             for a, b, c in zip(rng.uniform(-6, 6, 800), rng.uniform(-4, 4, 800),
                                rng.uniform(-1.3, 1.3, 800), strict=True)]
    for max_yaw in (math.inf, 0.6):  # rad: a scene's and a slot's heading bound
        space.max_yaw = max_yaw
        monkeypatch.setattr(KERNEL_SWITCH, "compiled", lambda: False)
        want = [space.free_children(nd) for nd in nodes]
        monkeypatch.setattr(KERNEL_SWITCH, "compiled", lambda: True)
        got = [space.free_children(nd) for nd in nodes]
        assert got == want
    counts = [len(w) for w in want]
    assert min(counts) == 0 and max(counts) == len(space.children)  # blocked and free nodes
    assert sum(0 < c < len(space.children) for c in counts) > 20  # and nodes in between


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_the_tyres_distance_is_shapelys(seed):
    rng = np.random.default_rng(seed)
    obs = tuple(_obstacles(rng, boxes=True))
    n = 4000
    x, y = rng.uniform(-6.5, 6.5, n), rng.uniform(-5.5, 5.5, n)
    yaw = rng.uniform(-math.pi, math.pi, n)
    oc = tyre_octagon(CAR)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    ax, ay = x[:, None] + oc[:, 0] * c - oc[:, 1] * s, y[:, None] + oc[:, 0] * s + oc[:, 1] * c
    tyres = shapely.polygons(np.stack([ax, ay], axis=-1))
    polys = [shapely.Polygon(o.polygon) for o in obs]
    true = np.stack([shapely.distance(tyres, p) for p in polys])  # (obstacles, n), GEOS
    reach = 0.6  # m
    pieces = [(np.asarray(pc), k) for k, o in enumerate(obs) for pc in o.pieces]
    verts = np.zeros((len(pieces), max(len(v) for v, _ in pieces), 2))
    for j, (v, _) in enumerate(pieces):
        verts[j, :len(v)] = v
    dist, which = kernels.nearest_piece(
        ax, ay, verts, np.array([len(v) for v, _ in pieces]),
        np.array([v.min(0) for v, _ in pieces]), np.array([v.max(0) for v, _ in pieces]), reach)
    nearest = true.min(axis=0)
    within = nearest <= reach
    assert 500 < within.sum() < n - 500 and (nearest == 0).sum() > 100  # touching ones too
    np.testing.assert_allclose(dist[within], nearest[within], rtol=0, atol=ROUNDING_M)
    assert (dist[~within] == reach).all() and (which[~within] == -1).all()
    owner = np.array([k for _, k in pieces])[which[within]]
    clear_win = np.sort(true[:, within], axis=0)
    unique = clear_win[1] - clear_win[0] > 1e-9  # the nearest is not a tie
    np.testing.assert_array_equal(owner[unique], true[:, within].argmin(axis=0)[unique])
    # the tyre check's minimum and name: the least over every frame
    got, name = _tyres_clearance(CAR, obs, x, y, yaw, 0.0, 1.0)
    k = int(nearest.argmin())
    assert got == pytest.approx(nearest[k], abs=ROUNDING_M)
    assert name == obs[int(true[:, k].argmin())].name


def test_a_paper_plan_and_a_search_with_few_pair_tests_do_not_load_numba():
    code = ("import sys\n"
            "from parksuite.models import get_scenario\n"
            "from parksuite.planner import plan\n"
            "from parksuite.planner.search.search import search\n"
            "sc = get_scenario('paper')\n"
            "p = plan(sc)\n"
            "r = search(sc, (*sc.start, sc.start_yaw), (*sc.goal, sc.goal_yaw))\n"
            "print(p.feasible, r.found, 'numba' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["True", "True", "False"]


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_the_compiled_minima_are_the_full_checks_to_the_bit(seed, monkeypatch):
    # each obstacle's least clearance by the compiled branch and bound against every pose's
    # numpy clearance, among random polygons, a kerb and boxes, on poses touching them; and
    # the minima without the kernels (a process that has not loaded numba)
    rng = np.random.default_rng(seed)
    obs = _obstacles(rng, boxes=True)
    x, y, yaw = _poses(rng, obs, 2000)
    full = clearance(CAR, obs, x, y, yaw)
    fast = clearance(CAR, obs, x, y, yaw, per_pose=False)
    monkeypatch.setattr(KERNEL_SWITCH, "compiled", lambda: False)
    assert clearance(CAR, obs, x, y, yaw, per_pose=False) == fast
    assert fast.per_obstacle_m == full.per_obstacle_m
    assert fast.min_clearance_m == full.min_clearance_m < 0.0
    assert fast.nearest_obstacle == full.nearest_obstacle
    assert fast.first_collision == full.first_collision
    near = np.sort(full.per_pose_m)
    assert (np.abs(near) < 1e-9).sum() > 100  # the touching poses are among them
