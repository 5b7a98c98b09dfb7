"""Fast footprint check against the brute-force polygon reference, and the start range."""

import numpy as np
import pytest

from parksuite.models import Box, Obstacle, get_scenario
from parksuite.models.scene import check_polygon
from parksuite.planner import (
    car_corners,
    clearance,
    clearance_bruteforce,
    plan,
    pose_clearance,
    scan_start_range,
)
from parksuite.planner.geometry.footprint import obstacle_clearance
from parksuite.planner.geometry.overlap import overlaps

V = get_scenario("paper").vehicle
BOX = Box("test", 0.0, 2.0, 0.0, 1.0)


def test_corners_match_eq_2():
    x, y, th = 3.0, 2.0, 0.3
    c = car_corners(V, x, y, th)[0]
    lf, l, lr, w = V.front_overhang, V.wheelbase, V.rear_overhang, V.width
    xa = x + (l + lf) * np.cos(th) - w * np.sin(th) / 2
    ya = y + (l + lf) * np.sin(th) + w * np.cos(th) / 2
    xc = x - lr * np.cos(th) + w * np.sin(th) / 2
    yc = y - lr * np.sin(th) - w * np.cos(th) / 2
    assert c[0] == pytest.approx([xa, ya])
    assert c[2] == pytest.approx([xc, yc])


@pytest.mark.slow
def test_random_poses_agree_with_bruteforce():
    rng = np.random.default_rng(7)
    n = 300
    x = rng.uniform(-5, 7, n)
    y = rng.uniform(-4, 5, n)
    th = rng.uniform(-np.pi, np.pi, n)
    fast = clearance(V, [BOX], x, y, th).per_pose_m
    for i in range(n):
        hit, dist = clearance_bruteforce(V, BOX, x[i], y[i], th[i])
        if hit:
            assert fast[i] < 0
        else:
            assert fast[i] >= -1e-12
            assert fast[i] == pytest.approx(dist, abs=5e-4)


@pytest.mark.slow
def test_single_pose_check_equals_the_vectorised_one_and_the_bruteforce():
    """pose_clearance (scalar) against clearance (vectorised) on random poses, overlapping
    and not, over several boxes; and against the brute force on a subset."""
    rng = np.random.default_rng(11)
    boxes = [*get_scenario("paper").obstacles(), BOX, Box("thin", 3.0, 3.05, -1.0, 2.0)]
    n_overlap = 0
    for i in range(1500):
        x, y, th = rng.uniform(-3, 10), rng.uniform(-3, 5), rng.uniform(-np.pi, np.pi)
        ref = clearance(V, boxes, [x], [y], [th])
        value, name = pose_clearance(V, boxes, x, y, th)
        assert value == pytest.approx(ref.min_clearance_m, abs=1e-12)
        assert name == ref.nearest_obstacle
        n_overlap += value < 0
        if i % 15 == 0:
            hit, dist = clearance_bruteforce(V, BOX, x, y, th, per_edge=4000)
            single, _ = pose_clearance(V, [BOX], x, y, th)
            assert hit == (single < 0)
            if not hit:
                assert single == pytest.approx(dist, abs=3e-3)
    assert 100 < n_overlap < 1400  # both branches exercised


@pytest.mark.parametrize("gap", [0.0, 1e-6, 0.05])
def test_touching_cases(gap):
    # car's rear bumper exactly `gap` beyond the box's right face, yaw 0
    x = BOX.xmax + V.rear_overhang + gap
    fast = clearance(V, [BOX], [x], [0.5], [0.0]).per_pose_m[0]
    hit, dist = clearance_bruteforce(V, BOX, x, 0.5, 0.0)
    assert not hit
    assert fast == pytest.approx(gap, abs=1e-9)
    assert dist == pytest.approx(gap, abs=1e-6)
    # a corner touching a box corner at 45 degrees
    th = np.pi / 4
    cx, cy = car_corners(V, 0.0, 0.0, th)[0, 1]  # rear-left corner at origin pose
    dx, dy = BOX.xmax + gap / np.sqrt(2) - cx, BOX.ymax + gap / np.sqrt(2) - cy
    # shift so the rear-left corner sits just beyond the box's top-right corner
    fast = clearance(V, [BOX], [dx], [dy], [th]).per_pose_m[0]
    hit, dist = clearance_bruteforce(V, BOX, dx, dy, th)
    assert hit == (fast < 0)


def test_overlap_detected_and_first_collision():
    x = np.array([BOX.xmax + V.rear_overhang + 0.2, BOX.xmax + V.rear_overhang - 0.1])
    clr = clearance(V, [BOX], x, [0.5, 0.5], [0.0, 0.0])
    assert clr.first_collision == 1
    assert clr.min_clearance_m == pytest.approx(-0.1, abs=1e-9)


@pytest.mark.slow
def test_paper_plan_feasible_and_start_range():
    sc = get_scenario("paper")
    res = plan(sc)
    assert res.feasible and res.reason is None
    rng = scan_start_range(sc)
    assert rng.binds_min == "curvature" and rng.binds_max == "obstacle"
    assert rng.min < 8.05 < rng.max
    # the ends really are ends: a step outside fails, a step inside passes
    from parksuite.planner.paper.start_range import start_feasibility

    assert start_feasibility(sc, rng.min - 2e-3, 3.6) == "curvature"
    assert start_feasibility(sc, rng.min + 1e-3, 3.6) is None
    assert start_feasibility(sc, rng.max + 2e-3, 3.6) == "obstacle"
    assert start_feasibility(sc, rng.max - 1e-3, 3.6) is None


@pytest.mark.slow
def test_max_vehicle_still_parks_and_a_bigger_one_does_not():
    import dataclasses

    sc = get_scenario("max-vehicle")
    assert plan(sc).feasible
    wider = dataclasses.replace(sc, vehicle=dataclasses.replace(sc.vehicle, width=2.10))
    res = plan(wider)
    assert not res.collision_free and "obstacle" in res.reason


@pytest.mark.parametrize("points", [
    [(5.0, 10.0), (9.0, 10.0), (9.0, 13.0), (5.0, 13.0)],
    [(5.0, 10.0), (9.0, 10.0), (9.0, 13.0), (7.0, 11.0), (5.0, 13.0)],  # a V
])
def test_vertices_repeated_as_in_tpcap_files_give_the_same_checks(points):
    # TPCAP lists every vertex three times: the polygon keeps them, its convex pieces drop the
    # repeats (a zero-length edge has no normal: its NaN axis once hid overlaps)
    car = get_scenario("paper").vehicle
    tripled, plain = (Obstacle("o", check_polygon(p), 1.0)
                      for p in ([q for q in points for _ in range(3)], points))
    assert len(tripled.polygon) == 3 * len(points)
    for piece in tripled.pieces:
        assert all(p != piece[i - 1] for i, p in enumerate(piece))
    x, y, yaw = np.array([6.0, 1.0, 4.0]), np.array([11.5, 11.5, 7.5]), np.array([0.3, 0.0, 0.0])
    got = clearance(car, [tripled], x, y, yaw)
    want = clearance(car, [plain], x, y, yaw)
    # distances agree; a penetration depth depends on how a concave polygon is cut
    np.testing.assert_allclose(got.per_pose_m[1:], want.per_pose_m[1:], atol=1e-12)
    assert got.per_pose_m[0] < 0.0 < got.per_pose_m[1]  # inside; behind it
    # below it, level: the gap from the car's left side to the edge y = 10 m
    assert got.per_pose_m[2] == pytest.approx(10.0 - 7.5 - car.width / 2, abs=1e-9)
    np.testing.assert_array_equal(overlaps(car, [tripled], x, y, yaw), [True, False, False])


@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
def test_the_minima_alone_are_the_full_checks_minima(name):
    # branch and bound over the poses (per_pose=False) against every pose computed: the same
    # minima to the bit, nearest obstacle and first collision, on the plan's path, on paths
    # pushed into the obstacles (overlaps) and on random poses among polygons and a kerb
    sc = get_scenario(name)
    car, obs = sc.vehicle, list(sc.obstacles())
    obs.append(Obstacle("v", check_polygon([(1.0, 3.0), (3.0, 3.0), (3.0, 4.0), (2.0, 3.5),
                                            (1.0, 4.0)]), 1.0))
    p = plan(sc).path
    rng = np.random.default_rng(5)
    cases = [(p.x, p.y, p.yaw), (p.x, p.y - 0.15, p.yaw), (p.x + 0.4, p.y, p.yaw + 0.1)]
    cases.append((rng.uniform(-2, 12, 3000), rng.uniform(-1, 6, 3000),
                  rng.uniform(-np.pi, np.pi, 3000)))
    firsts = []
    for x, y, yaw in cases:
        full = clearance(car, obs, x, y, yaw)
        fast = clearance(car, obs, x, y, yaw, per_pose=False)
        assert fast.per_pose_m is None
        assert fast.min_clearance_m == full.min_clearance_m
        assert fast.per_obstacle_m == full.per_obstacle_m
        assert fast.nearest_obstacle == full.nearest_obstacle
        assert fast.first_collision == full.first_collision
        firsts.append(full.first_collision)
    assert firsts[0] is None and any(f is not None for f in firsts[1:])


def test_the_minima_go_on_through_overlaps_whichever_comes_first():
    # a penetration depth has no bound: after a shallow overlap the branch and bound still
    # measures a deeper one, in either order
    box = Box("b", 0.0, 2.0, 0.0, 1.0, height_m=1.0)
    x, y, yaw = np.array([-3.25, -2.8]), np.array([0.5, 0.5]), np.array([0.0, 0.0])
    exact = obstacle_clearance(V, box, x, y, yaw)
    assert -0.2 < exact[0] < 0.0 and exact[1] < exact[0] - 0.3  # shallow, then deep
    for order in ([0, 1], [1, 0]):
        got = clearance(V, [box], x[order], y[order], yaw[order], per_pose=False)
        assert got.min_clearance_m == exact[1]
