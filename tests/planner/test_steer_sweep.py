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
from planner.steer_sweep import (
    arc_stops,
    steer_checked,
    stops_blocked,
    sweep_blocked,
    sweep_clearance,
)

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


def _octagon_reach(a: float) -> float:
    """How far the module's octagon (its docstring: the rectangle |x| <= r, |y| <= b cut by
    |x| / r + |y| / b <= sqrt 2) reaches sideways from its centre turned by ``a``: the most
    of x sin a + y cos a over its eight corners."""
    r, b, q = CAR.wheel_radius, CAR.wheel_width / 2, math.sqrt(2.0) - 1.0
    corners = [(sx * r, sy * q * b) for sx in (1, -1) for sy in (1, -1)]
    corners += [(sx * q * r, sy * b) for sx in (1, -1) for sy in (1, -1)]
    return max(x * math.sin(a) + y * math.cos(a) for x, y in corners)


SAMPLING_M = 0.005  # the most the module's sampling error may take off, m (docstring)


def _within_the_cover(got: float, gap: float, a: float) -> None:
    """``got`` between the octagon's reach less the sampling error and the ellipse's."""
    b = CAR.wheel_width / 2
    octagon = gap - (_octagon_reach(a) - b)
    assert octagon - SAMPLING_M <= got <= octagon + 1e-9
    assert got <= gap - (_ellipse_reach(a) - b) + 1e-9  # never more than the real tyre's


def test_the_track_puts_the_tyres_outer_edge_on_the_outline():
    # the premise of the hand values: the paper car's tyres are flush with its sides
    assert CAR.track_width / 2 + CAR.wheel_width / 2 == pytest.approx(CAR.width / 2)


@pytest.mark.parametrize("delta", [0.0, 0.2, 0.45, CAR.max_steer, -0.2])
def test_beside_a_wall_the_sweep_clearance_is_the_ellipses_within_the_cover(delta):
    gap = 0.25
    # the left wheel: the inner one turning left; turning right a little its rear corner leads
    a_left = ackermann(delta, CAR.wheelbase, CAR.track_width)[0]
    expected = gap - (_ellipse_reach(a_left) - CAR.wheel_width / 2)
    got, name = sweep_clearance(CAR, [_wall_left(gap)], POSE, 0.0, delta)
    assert name == "wall"
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9
    _within_the_cover(got, gap, a_left)


def test_turning_the_other_way_reaches_as_far_with_the_outer_wheel():
    # steering right, the left wheel is the outer one: its smaller angle reaches less far
    gap = 0.25
    a_left = ackermann(-CAR.max_steer, CAR.wheelbase, CAR.track_width)[0]
    assert abs(a_left) < CAR.max_steer
    expected = gap - (_ellipse_reach(a_left) - CAR.wheel_width / 2)
    got, _ = sweep_clearance(CAR, [_wall_left(gap)], POSE, 0.0, -CAR.max_steer)
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9
    _within_the_cover(got, gap, a_left)


def test_a_wall_the_straight_tyres_clear_is_touched_at_lock():
    # 0.1 m from the side: the body and the straight tyres keep 0.1 m, the turned tyre
    # reaches e(a) - b = 0.17 m out
    wall = _wall_left(0.10)
    assert sweep_clearance(CAR, [wall], POSE, 0.0, 0.0)[0] == pytest.approx(0.10, abs=1e-9)
    assert sweep_blocked(CAR, [wall], POSE, 0.0, 0.0) is None  # no margin unless asked
    assert sweep_blocked(CAR, [wall], POSE, 0.0, 0.0, 0.11) == "wall"
    # beyond the query's 1 m cut-off: nothing
    assert sweep_clearance(CAR, [_wall_left(1.5)], POSE, 0.0, 0.3) == (1.0, "none")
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
    # from the wheels straight (the default) the straight first arc needs no stop at the start
    assert arc_stops(CAR, POSE, arcs) == [(pytest.approx(first), 0.0, pytest.approx(delta)),
                                         stops[2]]
    assert stops[1][0] == pytest.approx(first) and stops[2][0] == pytest.approx(second)


def test_the_search_result_whose_standstill_steering_touches_is_refused():
    k = math.tan(CAR.max_steer) / CAR.wheelbase
    arcs = (Arc(1, 0.0, 0.5), Arc(1, k, 0.5))  # a straight, then steer to lock at 0.5 m
    res = SearchResult(SearchStop.FOUND, arcs, 1, 0.0, cost=1.0)
    stop_pose = chain_end(POSE, arcs[:1])
    wall = Obstacle("wall", ((stop_pose[0] + 1.0, POSE[1] + CAR.width / 2 + 0.05),
                             (stop_pose[0] + 4.0, POSE[1] + CAR.width / 2 + 0.05),
                             (stop_pose[0] + 4.0, POSE[1] + 2.0),
                             (stop_pose[0] + 1.0, POSE[1] + 2.0)), 2.0, ObstacleKind.WALL)
    sc = dataclasses.replace(PAPER, extra_obstacles=(wall,))
    refused = steer_checked(sc, POSE, res, 0.02)
    assert refused.stop is SearchStop.STEER_BLOCKED and refused.arcs == ()
    assert refused.cost == math.inf and not refused.found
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
    assert got == pytest.approx(0.25 - (_octagon_reach(a_left) - CAR.wheel_width / 2),
                                abs=1e-9)  # no sampling: held, not swept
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


def _rotated(obstacle: Obstacle, theta: float, about) -> Obstacle:
    cx, cy = about
    c, s = math.cos(theta), math.sin(theta)
    pts = tuple((cx + (x - cx) * c - (y - cy) * s, cy + (x - cx) * s + (y - cy) * c)
                for x, y in obstacle.polygon)
    return dataclasses.replace(obstacle, polygon=pts)


@pytest.mark.parametrize("theta", [0.7, -2.3])
def test_the_sweep_turns_with_the_car(theta):
    """The car and its wall turned together about a point: the same clearances (a rigid
    motion), for a sweep and for a pose held at a steering angle."""
    wall = _wall_left(0.12)
    about = (3.0, -1.0)
    c, s = math.cos(theta), math.sin(theta)
    x, y = POSE[0] - about[0], POSE[1] - about[1]
    pose = (about[0] + x * c - y * s, about[1] + x * s + y * c, POSE[2] + theta)
    turned = _rotated(wall, theta, about)
    for d0, d1 in ((0.0, CAR.max_steer), (-0.3, 0.4), (0.25, 0.25)):
        base = sweep_clearance(CAR, [wall], POSE, d0, d1)[0]
        assert sweep_clearance(CAR, [turned], pose, d0, d1)[0] == pytest.approx(base, abs=1e-9)


@pytest.mark.parametrize("delta", [-CAR.max_steer, CAR.max_steer, -0.2, 0.2])
def test_the_right_tyre_reaches_by_its_own_ackermann_angle(delta):
    """A wall along the right side: turning right the right wheel is the inner one (the larger
    angle), turning left the outer one; a little either way its corners on the right lead."""
    gap = 0.25
    y0 = POSE[1] - CAR.width / 2 - gap
    x = POSE[0] + CAR.wheelbase
    wall = Obstacle("wall", ((x - 2, y0 - 0.3), (x + 2, y0 - 0.3), (x + 2, y0), (x - 2, y0)),
                    2.0, ObstacleKind.WALL)
    a_right = ackermann(delta, CAR.wheelbase, CAR.track_width)[1]
    if abs(delta) == CAR.max_steer:
        assert (abs(a_right) > CAR.max_steer) is (delta < 0)
    expected = gap - (_ellipse_reach(a_right) - CAR.wheel_width / 2)
    got, _ = sweep_clearance(CAR, [wall], POSE, 0.0, delta)
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9
    _within_the_cover(got, gap, a_right)  # the octagon is symmetric about its centre


def test_turning_left_swings_the_front_of_the_tyre_left_not_right():
    """A post 0.4 rad to the left of the left tyre's heading, just inside the reach of its
    front face: met turning left, not turning right (a tyre turned the wrong way would meet it
    turning right)."""
    cx, cy = POSE[0] + CAR.wheelbase, POSE[1] + CAR.track_width / 2
    rho = CAR.wheel_radius - 0.01
    qx, qy = cx + rho * math.cos(0.4), cy + rho * math.sin(0.4)
    post = Obstacle("post", ((qx - 0.002, qy - 0.002), (qx + 0.002, qy - 0.002),
                             (qx + 0.002, qy + 0.002), (qx - 0.002, qy + 0.002)), 2.0)
    assert sweep_clearance(CAR, [post], POSE, 0.0, 0.45)[0] < 0.0
    assert sweep_clearance(CAR, [post], POSE, 0.0, -0.45)[0] > 0.02


def test_the_stops_of_a_plans_segments_are_where_and_at_what_angle_they_start():
    """Segments whose curvature varies along them: each stop is at a segment's first pose,
    from the previous segment's last curvature's angle to its own first's."""
    from planner.path import Path
    from planner.segments import Segment
    from planner.steer_sweep import segment_stops

    def seg(direction, x0, k0, k1):
        n = 4
        return Segment(direction, Path(x=x0 + np.arange(n) * 0.1, y=2.0 + x0 + np.arange(n),
                                       yaw=0.1 * np.arange(n) + x0,
                                       kappa=np.linspace(k0, k1, n), s=np.arange(n) * 0.1))

    segs = [seg(-1, 1.0, 0.05, 0.2), seg(1, 3.0, -0.2, -0.1), seg(1, 5.0, -0.1, 0.0)]
    angle = lambda k: math.atan(CAR.wheelbase * k)  # noqa: E731
    stops = segment_stops(CAR, segs)
    assert stops == [((1.0, 3.0, 1.0), 0.0, pytest.approx(angle(0.05))),
                     ((3.0, 5.0, 3.0), pytest.approx(angle(0.2)), pytest.approx(angle(-0.2)))]
    # the third starts at the second's last angle: no stop there
    assert segment_stops(CAR, segs, steer0=angle(0.05))[0][0] == (3.0, 5.0, 3.0)


def test_the_stops_clearance_is_the_smallest_over_the_stops_with_its_pose():
    from planner.steer_sweep import stops_clearance

    wall = _wall_left(0.12)
    far = (POSE[0] - 10.0, POSE[1], POSE[2])  # the wall out of reach behind
    stops = [(far, 0.0, CAR.max_steer), (POSE, 0.0, 0.2), (POSE, 0.2, CAR.max_steer)]
    clr, name, where = stops_clearance(CAR, [wall], stops)
    assert name == "wall" and where == POSE
    assert clr == pytest.approx(sweep_clearance(CAR, [wall], POSE, 0.2, CAR.max_steer)[0])
    assert clr < sweep_clearance(CAR, [wall], POSE, 0.0, 0.2)[0]
    assert stops_clearance(CAR, [wall], stops[:1]) == (1.0, "none", None)
    # a margin the sweep to lock does not keep, and one it does
    reach = sweep_clearance(CAR, [wall], POSE, 0.2, CAR.max_steer)[0]
    assert stops_blocked(CAR, [wall], stops, reach + 0.005) == (POSE, "wall")
    assert stops_blocked(CAR, [wall], stops, reach - 0.005) is None


def test_the_sampled_sweep_never_reports_more_than_the_swept_tyre_keeps():
    """A post just outside the circle the octagon's farthest corner traces, at a wheel angle
    halfway between two of the sweep's samples: the sweep's clearance is at most the one found
    by sampling 20 times finer (every point of the real sweep lies within the sampling error
    of some sample)."""
    import numpy as np_

    from planner.steer_sweep import SWEEP_STEP_RAD, tyre_octagon

    d0, d1 = 0.0, 0.5
    n = int(math.ceil(abs(d1 - d0) / SWEEP_STEP_RAD)) + 1
    deltas = np_.linspace(d0, d1, n)
    mid = 0.5 * (deltas[10] + deltas[11])
    a = ackermann(mid, CAR.wheelbase, CAR.track_width)[0]
    oct_ = tyre_octagon(CAR)
    k = int(np_.argmax(np_.hypot(oct_[:, 0], oct_[:, 1])))
    rho, phi = math.hypot(*oct_[k]), math.atan2(oct_[k][1], oct_[k][0])
    cx, cy = POSE[0] + CAR.wheelbase, POSE[1] + CAR.track_width / 2
    qx, qy = (cx + (rho + 0.0005) * math.cos(a + phi), cy + (rho + 0.0005) * math.sin(a + phi))
    ux, uy = math.cos(a + phi), math.sin(a + phi)  # the post's inner edge faces the centre
    vx, vy = -uy, ux
    pts = [(qx + p * ux + t * vx, qy + p * uy + t * vy)
           for p, t in ((0.0, -0.001), (0.002, -0.001), (0.002, 0.001), (0.0, 0.001))]
    post = Obstacle("post", tuple(pts), 2.0)
    coarse = sweep_clearance(CAR, [post], POSE, d0, d1)[0]
    fine_edges = np_.linspace(d0, d1, 20 * (n - 1) + 1)
    fine = min(sweep_clearance(CAR, [post], POSE, lo, hi)[0]
               for lo, hi in zip(fine_edges[:-1], fine_edges[1:], strict=True))
    assert coarse <= fine + 1e-12
    assert fine < 0.002  # the post is where the corner passes
