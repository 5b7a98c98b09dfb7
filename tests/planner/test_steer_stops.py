"""Where the car steers standing still and what the planners make of it
(planner/geometry/steer_sweep.py in planner/search/exit_first.py and planner/planners.py): the stops
of arcs and of a plan's segments, their smallest clearance, a search result refused, exit-first
leaving out a word, a plan beside a wall made infeasible, and MuJoCo's own contacts against the
sweep's prediction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from tyre_walls import CAR, PAPER, POSE, wall_left

from parksuite.experiments.matrix import cell_scenario, d_values
from parksuite.models import Obstacle, ObstacleKind
from parksuite.planner import plan
from parksuite.planner.arcs import Arc, chain_end, sample_arcs
from parksuite.planner.geometry.overlap import overlaps
from parksuite.planner.geometry.steer_sweep import (
    arc_stops,
    segment_stops,
    stops_blocked,
    stops_clearance,
    sweep_clearance,
)
from parksuite.planner.path import Path
from parksuite.planner.planners import plan_of
from parksuite.planner.search.exit_first import ExitConfig, exit_first
from parksuite.planner.search.search import SearchConfig, SearchResult, SearchStop, steer_checked
from parksuite.planner.segments import Segment
from parksuite.sim.physics.mujoco_plant import MujocoPlant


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

    wall = wall_left(gap_m)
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


def test_a_plan_that_turns_a_tyre_into_a_wall_is_infeasible_and_says_so():
    """A raw plan of one short arc at lock from a pose 0.08 m beside a wall: the outline keeps
    its distance, the tyre turned to lock (0.10 m out, the ellipse) does not."""

    k_lock = math.tan(CAR.max_steer) / CAR.wheelbase
    res = SearchResult(SearchStop.FOUND, (Arc(1, k_lock, 0.01),), 1, 0.0)
    wall = wall_left(0.08)
    sc = dataclasses.replace(PAPER, extra_obstacles=(wall,), start_xy=POSE[:2],
                             start_yaw=POSE[2])
    plan = plan_of(sc, "search-raw", res, False, SearchConfig(), 0.005)
    assert plan.clearance.min_clearance_m > 0.07  # the body is clear
    assert plan.steer_clearance[0] < 0.0 and plan.steer_clearance[1] == "wall"
    assert not plan.feasible and "wall" in plan.reason and "tyre" in plan.reason
    far = dataclasses.replace(sc, extra_obstacles=(wall_left(0.30),))
    assert plan_of(far, "search-raw", res, False, SearchConfig(), 0.005).feasible


def test_the_stops_of_a_plans_segments_are_where_and_at_what_angle_they_start():
    """Segments whose curvature varies along them: each stop is at a segment's first pose,
    from the previous segment's last curvature's angle to its own first's."""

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

    wall = wall_left(0.12)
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
