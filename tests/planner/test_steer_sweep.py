"""The front tyres turned (planner/geometry/steer_sweep.py): the sweep at standstill and the tyres
held at a steering angle, against walls and posts whose answers follow from the tyre's ellipse and
the module's octagon by hand; the planners' use of it is in test_steer_stops.py.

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
from tyre_walls import CAR, POSE, wall_left

from parksuite.models import Obstacle, ObstacleKind
from parksuite.models.ackermann import ackermann
from parksuite.planner.geometry.steer_sweep import (
    SWEEP_STEP_RAD,
    path_tyre_clearance,
    stops_blocked,
    sweep_blocked,
    sweep_clearance,
    tyre_octagon,
)
from parksuite.planner.path import Path

CONSERVATISM_M = 0.018 + 0.005  # the octagon's and the sampling's most (module docstring)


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
    got, name = sweep_clearance(CAR, [wall_left(gap)], POSE, 0.0, delta)
    assert name == "wall"
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9
    _within_the_cover(got, gap, a_left)


def test_turning_the_other_way_reaches_as_far_with_the_outer_wheel():
    # steering right, the left wheel is the outer one: its smaller angle reaches less far
    gap = 0.25
    a_left = ackermann(-CAR.max_steer, CAR.wheelbase, CAR.track_width)[0]
    assert abs(a_left) < CAR.max_steer
    expected = gap - (_ellipse_reach(a_left) - CAR.wheel_width / 2)
    got, _ = sweep_clearance(CAR, [wall_left(gap)], POSE, 0.0, -CAR.max_steer)
    assert expected - CONSERVATISM_M <= got <= expected + 1e-9
    _within_the_cover(got, gap, a_left)


def test_a_wall_the_straight_tyres_clear_is_touched_at_lock():
    # 0.1 m from the side: the body and the straight tyres keep 0.1 m, the turned tyre
    # reaches e(a) - b = 0.17 m out
    wall = wall_left(0.10)
    assert sweep_clearance(CAR, [wall], POSE, 0.0, 0.0)[0] == pytest.approx(0.10, abs=1e-9)
    assert sweep_blocked(CAR, [wall], POSE, 0.0, 0.0) is None  # no margin unless asked
    assert sweep_blocked(CAR, [wall], POSE, 0.0, 0.0, 0.11) == "wall"
    # beyond the query's 1 m cut-off: nothing
    assert sweep_clearance(CAR, [wall_left(1.5)], POSE, 0.0, 0.3) == (1.0, "none")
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


def test_a_path_held_at_lock_beside_a_wall_reaches_as_far_as_the_sweep_to_lock():
    """The moving check: every sampled pose's tyres turned to its curvature's angle. At a
    standing pose held at lock it is the sweep's end; beside a wall 0.25 m off, the ellipse's
    bound as above; with the wheels straight, the gap itself."""

    wall = wall_left(0.25)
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
    wall = wall_left(0.12)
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


def test_the_sampled_sweep_never_reports_more_than_the_swept_tyre_keeps():
    """A post just outside the circle the octagon's farthest corner traces, at a wheel angle
    halfway between two of the sweep's samples: the sweep's clearance is at most the one found
    by sampling 20 times finer (every point of the real sweep lies within the sampling error
    of some sample)."""


    d0, d1 = 0.0, 0.5
    n = int(math.ceil(abs(d1 - d0) / SWEEP_STEP_RAD)) + 1
    deltas = np.linspace(d0, d1, n)
    mid = 0.5 * (deltas[10] + deltas[11])
    a = ackermann(mid, CAR.wheelbase, CAR.track_width)[0]
    oct_ = tyre_octagon(CAR)
    k = int(np.argmax(np.hypot(oct_[:, 0], oct_[:, 1])))
    rho, phi = math.hypot(*oct_[k]), math.atan2(oct_[k][1], oct_[k][0])
    cx, cy = POSE[0] + CAR.wheelbase, POSE[1] + CAR.track_width / 2
    qx, qy = (cx + (rho + 0.0005) * math.cos(a + phi), cy + (rho + 0.0005) * math.sin(a + phi))
    ux, uy = math.cos(a + phi), math.sin(a + phi)  # the post's inner edge faces the centre
    vx, vy = -uy, ux
    pts = [(qx + p * ux + t * vx, qy + p * uy + t * vy)
           for p, t in ((0.0, -0.001), (0.002, -0.001), (0.002, 0.001), (0.0, 0.001))]
    post = Obstacle("post", tuple(pts), 2.0)
    coarse = sweep_clearance(CAR, [post], POSE, d0, d1)[0]
    fine_edges = np.linspace(d0, d1, 20 * (n - 1) + 1)
    fine = min(sweep_clearance(CAR, [post], POSE, lo, hi)[0]
               for lo, hi in zip(fine_edges[:-1], fine_edges[1:], strict=True))
    assert coarse <= fine + 1e-12
    assert fine < 0.002  # the post is where the corner passes


def test_a_post_met_only_between_two_sampled_angles_is_caught_by_the_growth():
    """One sampling step (two samples, 0 and SWEEP_STEP_RAD): a post just inside the circle
    the left tyre's farthest octagon vertex traces, at the step's middle angle. Neither
    sampled octagon touches it (each clears it by millimetres) while the turning tyre passes
    over it, so only the growth between samples can say it touches: without it the sweep
    reports the post clear. (A growth halved still catches this post, whose nearest sampled
    feature is an edge, not the vertex: the bound is loose by design there.)"""
    cx, cy = POSE[0] + CAR.wheelbase, POSE[1] + CAR.track_width / 2  # the left wheel centre
    octagon = tyre_octagon(CAR)
    radius = np.hypot(octagon[:, 0], octagon[:, 1])
    k = int(np.argmax(radius))  # the first of the farthest vertices (r, cut b)
    left0, _ = ackermann(0.0, CAR.wheelbase, CAR.track_width)
    left1, _ = ackermann(SWEEP_STEP_RAD, CAR.wheelbase, CAR.track_width)
    mid = math.atan2(octagon[k, 1], octagon[k, 0]) + 0.5 * (left0 + left1) + POSE[2]
    r = radius[k] - 1e-4  # just inside: the turning vertex passes over it
    px, py = cx + r * math.cos(mid), cy + r * math.sin(mid)
    h = 5e-5
    post = Obstacle("post", ((px - h, py - h), (px + h, py - h), (px + h, py + h),
                             (px - h, py + h)), 2.0)
    for a in (0.0, SWEEP_STEP_RAD):  # each sample alone: clear
        assert sweep_clearance(CAR, [post], POSE, a, a)[0] > 2e-4
    fine = min(sweep_clearance(CAR, [post], POSE, a, a)[0]
               for a in np.linspace(0.0, SWEEP_STEP_RAD, 201))
    assert fine <= 0.0  # the tyre does pass over it between the samples
    clr, name = sweep_clearance(CAR, [post], POSE, 0.0, SWEEP_STEP_RAD)
    assert clr <= 0.0 and name == "post"
    assert sweep_blocked(CAR, [post], POSE, 0.0, SWEEP_STEP_RAD) == "post"
