"""Steering at standstill (planner/steer_sweep.py): the front tyres' sweep against walls and
posts whose answers follow from the tyre's ellipse by hand, the planners' refusal of a
manoeuvre whose standstill steering would touch, and MuJoCo's own contacts.

Hand values: a tyre of radius r and half-width b turned by a wheel angle a reaches
e(a) = sqrt((r sin a)^2 + (b cos a)^2) sideways from its centre (the ellipse; MuJoCo's tyre is
that ellipsoid), so beside a wall g from the outline's side (a tyre's outer edge is the side)
the sweep's clearance is at most g - (e(a) - b). The module's octagon covers the ellipse, so
it may report less, by at most 0.018 m at lock plus its sampling error (up to 0.005 m)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from models import Obstacle, ObstacleKind, get_scenario
from models.ackermann import ackermann
from planner.arcs import Arc, chain_end
from planner.exit_first import ExitConfig, exit_first
from planner.overlap import overlaps
from planner.search import SearchResult, SearchStop
from planner.steer_sweep import arc_stops, steer_checked, stops_blocked, sweep_clearance

PAPER = get_scenario("paper")
CAR = PAPER.vehicle
POSE = (10.0, 12.0, 0.0)  # rear axle, m and rad: the car faces +x, its left side at y = 12 + w/2
CONSERVATISM_M = 0.018 + 0.005  # the octagon's and the sampling's most (module docstring)


def _wall_left(gap_m: float) -> Obstacle:
    """A tall wall along the car's left side, ``gap_m`` from its outline, 2 m either side of
    the front axle."""
    y0 = POSE[1] + CAR.width / 2 + gap_m
    x = POSE[0] + CAR.wheelbase
    return Obstacle("wall", ((x - 2, y0), (x + 2, y0), (x + 2, y0 + 0.3), (x - 2, y0 + 0.3)),
                    2.0, ObstacleKind.WALL)


def _ellipse_reach(a: float) -> float:
    r, b = CAR.wheel_radius, CAR.wheel_width / 2
    return math.hypot(r * math.sin(a), b * math.cos(a))


def test_the_track_puts_the_tyres_outer_edge_on_the_outline():
    # the premise of the hand values: the paper car's tyres are flush with its sides
    assert CAR.track_width / 2 + CAR.wheel_width / 2 == pytest.approx(CAR.width / 2)


@pytest.mark.parametrize("delta", [0.0, 0.2, 0.45, CAR.max_steer])
def test_beside_a_wall_the_sweep_clearance_is_the_ellipses_within_the_cover(delta):
    gap = 0.25
    a_left = ackermann(delta, CAR.wheelbase, CAR.track_width)[0]  # the inner wheel, turning left
    expected = gap - (_ellipse_reach(a_left) - CAR.wheel_width / 2)
    got, name = sweep_clearance(CAR, [_wall_left(gap)], POSE, 0.0, delta)
    assert name == "wall"
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9


def test_turning_the_other_way_reaches_as_far_with_the_outer_wheel():
    # steering right, the left wheel is the outer one: its smaller angle reaches less far
    gap = 0.25
    a_left = ackermann(-CAR.max_steer, CAR.wheelbase, CAR.track_width)[0]
    assert abs(a_left) < CAR.max_steer
    expected = gap - (_ellipse_reach(a_left) - CAR.wheel_width / 2)
    got, _ = sweep_clearance(CAR, [_wall_left(gap)], POSE, 0.0, -CAR.max_steer)
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9


def test_a_wall_the_straight_tyres_clear_is_touched_at_lock():
    # 0.1 m from the side: the body and the straight tyres keep 0.1 m, the turned tyre
    # reaches e(a) - b = 0.17 m out
    wall = _wall_left(0.10)
    assert sweep_clearance(CAR, [wall], POSE, 0.0, 0.0)[0] == pytest.approx(0.10, abs=1e-9)
    assert sweep_clearance(CAR, [wall], POSE, 0.0, CAR.max_steer)[0] < 0.0
    assert stops_blocked(CAR, [wall], [(POSE, 0.0, CAR.max_steer)], 0.0) == (POSE, "wall")


def test_a_post_ahead_of_the_straight_tyre_is_met_midway_from_lock_to_lock():
    """A post 5 mm inside the straight tyre's front face: turned either way the face recedes
    (at the wheel angles of +-0.5 rad it reaches r cos a + 0.41 b sin a <= 0.29 m ahead of
    the centre), so only the samples between the sweep's ends meet it."""
    cx, cy = POSE[0] + CAR.wheelbase, POSE[1] + CAR.track_width / 2  # the left wheel centre
    x0 = cx + CAR.wheel_radius - 0.005
    post = Obstacle("post", ((x0, cy - 0.0025), (x0 + 0.005, cy - 0.0025),
                             (x0 + 0.005, cy + 0.0025), (x0, cy + 0.0025)), 2.0)
    assert sweep_clearance(CAR, [post], POSE, -0.5, 0.5)[0] < 0.0
    for end in (-0.5, 0.5):
        assert sweep_clearance(CAR, [post], POSE, end, end)[0] > 0.01


def test_the_stops_are_the_start_and_every_curvature_step():
    k = 0.2
    arcs = [Arc(1, 0.0, 1.0), Arc(1, k, 0.5), Arc(-1, -k, 0.5), Arc(-1, -k, 0.2)]
    stops = arc_stops(CAR, POSE, arcs, steer0=0.1)
    delta = math.atan(CAR.wheelbase * k)
    first = chain_end(POSE, arcs[:1])
    second = chain_end(POSE, arcs[:2])
    assert [s[1:] for s in stops] == [(0.1, 0.0), (0.0, pytest.approx(delta)),
                                     (pytest.approx(delta), pytest.approx(-delta))]
    assert stops[0][0] == POSE
    assert stops[1][0] == pytest.approx(first) and stops[2][0] == pytest.approx(second)


def test_the_search_result_whose_standstill_steering_touches_is_refused():
    k = math.tan(CAR.max_steer) / CAR.wheelbase
    arcs = (Arc(1, 0.0, 0.5), Arc(1, k, 0.5))  # a straight, then steer to lock at 0.5 m
    res = SearchResult(SearchStop.FOUND, arcs, 1, 0.0)
    stop_pose = chain_end(POSE, arcs[:1])
    wall = Obstacle("wall", ((stop_pose[0] + 1.0, POSE[1] + CAR.width / 2 + 0.05),
                             (stop_pose[0] + 4.0, POSE[1] + CAR.width / 2 + 0.05),
                             (stop_pose[0] + 4.0, POSE[1] + 2.0),
                             (stop_pose[0] + 1.0, POSE[1] + 2.0)), 2.0, ObstacleKind.WALL)
    sc = dataclasses.replace(PAPER, extra_obstacles=(wall,))
    refused = steer_checked(sc, POSE, res, 0.02)
    assert refused.stop is SearchStop.STEER_BLOCKED and not refused.arcs
    assert "wall" in refused.reason
    assert steer_checked(PAPER, POSE, res, 0.02) is res  # nothing beside the front axle


def test_exit_first_leaves_out_a_word_whose_standstill_steering_would_touch():
    """The paper car's ISO slot: a post put beside the front axle at one of its plan's stops,
    clear of the car's outline all along the plan, but within the turned tyre's reach. The
    planner then gives a manoeuvre whose every stop keeps the margin (the old one does not)."""
    from experiments.matrix import cell_scenario, d_values

    d = dict(d_values(CAR.length))["iso"]
    sc = cell_scenario(PAPER, d, "iso", 1.0, "right", "with").canonical
    cfg = ExitConfig().for_vehicle(CAR.length)
    start, goal = (*sc.start, sc.start_yaw), (*sc.goal, sc.goal_yaw)
    old = exit_first(sc, start, goal, cfg)
    assert old.found
    stops = arc_stops(CAR, start, old.arcs)
    poses = _path_poses(start, old.arcs)
    post = None
    for pose, d0, d1 in stops:
        if max(abs(d0), abs(d1)) < 0.4:
            continue
        for side in (1.0, -1.0):
            cand = _post_beside_front_axle(pose, side, 0.05)
            if not overlaps(CAR, [cand], *poses, cfg.margin_m).any():
                post = cand
                break
        if post is not None:
            break
    assert post is not None, "no stop with room for the post beside its front axle"
    assert stops_blocked(CAR, [post], stops, cfg.margin_m) is not None  # the old plan's stop
    with_post = dataclasses.replace(sc, extra_obstacles=(*sc.extra_obstacles, post))
    new = exit_first(with_post, start, goal, cfg)
    if new.found:
        assert stops_blocked(CAR, with_post.obstacles(), arc_stops(CAR, start, new.arcs),
                             cfg.margin_m) is None
        assert new.arcs != old.arcs
    else:
        assert new.stop is not SearchStop.FOUND


def _path_poses(start, arcs, ds: float = 0.02):
    from planner.arcs import sample_arcs

    p = sample_arcs(start, arcs, ds)
    return p.x, p.y, p.yaw


def _post_beside_front_axle(pose, side: float, gap_m: float) -> Obstacle:
    """A post 0.7 m long and 4 cm deep, ``gap_m`` beyond the outline's side (``side`` +1
    left, -1 right), centred on the front axle of the car at ``pose``: a turned tyre's
    farthest point lies up to r = 0.31 m ahead of or behind its centre."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    pts = []
    for lon, lat in ((-0.35, 0.0), (0.35, 0.0), (0.35, 0.04), (-0.35, 0.04)):
        lon, lat = CAR.wheelbase + lon, side * (CAR.width / 2 + gap_m + lat)
        pts.append((x + lon * c - lat * s, y + lon * s + lat * c))
    return Obstacle("post", tuple(pts if side > 0 else pts[::-1]), 2.0)


@pytest.mark.mujoco
@pytest.mark.parametrize("gap_m, touches", [
    (0.08, True),   # inside the ellipse's 0.100 m reach at lock: MuJoCo's tyre meets the wall
    (0.13, False),  # beyond the octagon's 0.117 m (and its sampling): the module says free
])
def test_in_mujoco_a_tyre_turned_at_standstill_meets_the_wall_the_sweep_predicts(gap_m, touches):
    """The car stands braked beside a wall and turns its wheels to the left lock: MuJoCo's
    contacts against the sweep's clearance at the pose where it stands."""
    from planner import plan
    from sim.mujoco_plant import MujocoPlant

    wall = _wall_left(gap_m)
    sc = dataclasses.replace(PAPER, extra_obstacles=(wall,))
    plant = MujocoPlant(sc, plan(PAPER), POSE)
    for _ in range(20):  # 1 s: the steering reaches lock (1 rad/s) and stays
        plant.clearance()  # as the loop does: arms the per-step contact latch
        plant.advance(CAR.max_steer, 0.0, 1.0, 0.05)
        if plant.fault() is not None:
            break
    obs = plant.observe()
    assert math.hypot(obs.x - POSE[0], obs.y - POSE[1]) < 0.01  # it stood where it was
    predicted, _ = sweep_clearance(CAR, [wall], (obs.x, obs.y, obs.yaw), 0.0, CAR.max_steer)
    assert (plant.collision is not None) is touches, plant.collision
    assert (predicted < 0.0) is touches
    if touches:
        assert plant.collision[:2] == ("tyre_fl", "wall")
    else:
        assert abs(obs.steer - CAR.max_steer) < 0.02  # it did reach lock


def test_a_path_held_at_lock_beside_a_wall_reaches_as_far_as_the_sweep_to_lock():
    """The moving check: every sampled pose's tyres turned to its curvature's angle. At a
    standing pose held at lock it is the sweep's end; beside a wall 0.25 m off, the ellipse's
    bound as above; with the wheels straight, the gap itself."""
    from planner.path import Path
    from planner.steer_sweep import path_tyre_clearance

    wall = _wall_left(0.25)
    k_lock = math.tan(CAR.max_steer) / CAR.wheelbase

    def held(kappa: float) -> Path:
        full = lambda v: np.full(5, float(v))  # noqa: E731
        return Path(x=full(POSE[0]), y=full(POSE[1]), yaw=full(POSE[2]), kappa=full(kappa),
                    s=full(0.0))

    a_left = ackermann(CAR.max_steer, CAR.wheelbase, CAR.track_width)[0]
    expected = 0.25 - (_ellipse_reach(a_left) - CAR.wheel_width / 2)
    got, name = path_tyre_clearance(CAR, [wall], held(k_lock))
    assert name == "wall" and expected - CONSERVATISM_M <= got <= expected + 1e-9
    assert path_tyre_clearance(CAR, [wall], held(0.0))[0] == pytest.approx(0.25, abs=1e-9)


def test_a_plan_that_turns_a_tyre_into_a_wall_is_infeasible_and_says_so():
    """A raw plan of one short arc at lock from a pose 0.08 m beside a wall: the outline keeps
    its distance, the tyre turned to lock (0.10 m out, the ellipse) does not."""
    from planner.planners import plan_of
    from planner.search import SearchConfig

    k_lock = math.tan(CAR.max_steer) / CAR.wheelbase
    res = SearchResult(SearchStop.FOUND, (Arc(1, k_lock, 0.01),), 1, 0.0)
    wall = _wall_left(0.08)
    sc = dataclasses.replace(PAPER, extra_obstacles=(wall,), start_xy=POSE[:2],
                             start_yaw=POSE[2])
    plan = plan_of(sc, "search-raw", res, False, SearchConfig(), 0.005)
    assert plan.clearance.min_clearance_m > 0.07  # the body is clear
    assert plan.steer_clearance[0] < 0.0 and plan.steer_clearance[1] == "wall"
    assert not plan.feasible and "wall" in plan.reason and "tyre" in plan.reason
    far = dataclasses.replace(sc, extra_obstacles=(_wall_left(0.30),))
    assert plan_of(far, "search-raw", res, False, SearchConfig(), 0.005).feasible
