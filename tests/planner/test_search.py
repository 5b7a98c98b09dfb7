"""The search planner (Hybrid A* + Reeds-Shepp shots), its smoother, the short-slot goal rule,
and the mirrored scene (the matrix: tests/experiments/test_matrix.py).

Independent references: the Reeds-Shepp pieces are integrated here by a fine Runge-Kutta
scheme (not the planner's exact arc formula); their length is compared with a dense sampled
search over forward-only CSC words (Dubins words, a subset of Reeds-Shepp's, so never
shorter); collisions are checked with the brute-force polygon reference.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from parksuite.experiments.cli import main
from parksuite.models import get_scenario
from parksuite.models.criteria import KERB_GAP_M
from parksuite.models.scenario_file import scenario_from_dict
from parksuite.planner.arcs import Arc, merge, reverse_arcs, split_by_direction
from parksuite.planner.geometry.footprint import clearance, clearance_bruteforce
from parksuite.planner.geometry.overlap import overlaps
from parksuite.planner.planners import plan_search, plan_with
from parksuite.planner.search.reeds_shepp import shortest
from parksuite.planner.search.search import SearchConfig, SearchStop, end_error, search
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import track

ISO_NO_KERB = {"base": "paper", "slot": {"length": 4.30 * 1.25, "depth": 1.84, "kerb": False}}


def rk4_end(pose, arcs, h=1e-3):
    """Integrate x' = d cos(yaw), y' = d sin(yaw), yaw' = d kappa over each piece (RK4)."""
    x, y, th = pose
    for a in arcs:
        n = max(1, int(math.ceil(a.length / h)))
        step = a.length / n

        def f(state, a=a):
            return np.array([a.direction * math.cos(state[2]), a.direction * math.sin(state[2]),
                             a.direction * a.kappa])

        s = np.array([x, y, th])
        for _ in range(n):
            k1 = f(s)
            k2 = f(s + 0.5 * step * k1)
            k3 = f(s + 0.5 * step * k2)
            k4 = f(s + step * k3)
            s = s + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x, y, th = s
    return x, y, th


def _csc_miss(t1, k1, k3, goal, radius):
    """Lateral miss and length of the straight of the forward word arc(k1, t1) S arc(k3)
    that ends at ``goal``, and the last arc's length."""
    xg, yg, thg = goal
    th1 = k1 * t1
    x1, y1 = math.sin(th1) / k1, (1 - math.cos(th1)) / k1
    t3 = ((thg - th1) / k3) % (2 * math.pi * radius)
    th3 = thg - k3 * t3  # the heading before the last arc (= th1 mod 2 pi)
    x3 = xg - (math.sin(thg) - math.sin(th3)) / k3
    y3 = yg + (math.cos(thg) - math.cos(th3)) / k3
    dx, dy = x3 - x1, y3 - y1
    return (-math.sin(th1) * dx + math.cos(th1) * dy, math.cos(th1) * dx + math.sin(th1) * dy,
            t3)


def dubins_csc_length(goal, radius, n=20000):
    """Shortest forward CSC word from the origin to ``goal`` by a dense scan of the first
    arc's length and bisection of the straight's lateral miss (independent of rsplan)."""
    best = math.inf
    k = 1.0 / radius
    ts = np.linspace(0.0, 2 * math.pi * radius, n, endpoint=False)
    for k1 in (k, -k):
        for k3 in (k, -k):
            lat = [_csc_miss(t, k1, k3, goal, radius)[0] for t in ts]
            for i in range(n - 1):
                if lat[i] == 0 or lat[i] * lat[i + 1] < 0:
                    lo, hi = ts[i], ts[i + 1]
                    for _ in range(60):
                        mid = 0.5 * (lo + hi)
                        if _csc_miss(lo, k1, k3, goal, radius)[0] \
                                * _csc_miss(mid, k1, k3, goal, radius)[0] <= 0:
                            hi = mid
                        else:
                            lo = mid
                    miss, u, t3 = _csc_miss(lo, k1, k3, goal, radius)
                    if u >= 0 and abs(miss) < 1e-6:
                        best = min(best, lo + u + t3)
    return best


RS_CASES = [((3.0, 1.0, 0.3), 4.0), ((-2.0, 0.5, 0.4), 4.0), ((0.0, 1.0, 0.0), 4.0),
            ((2.0, 2.0, 1.5), 4.0), ((5.0, -1.5, -0.2), 4.6), ((2.0, 0.0, 0.0), 4.0)]


@pytest.mark.parametrize(("goal", "radius"), RS_CASES)
def test_reeds_shepp_shot_reaches_goal_and_is_short(goal, radius):
    arcs = shortest((0.0, 0.0, 0.0), goal, radius)
    assert arcs is not None
    x, y, th = rk4_end((0.0, 0.0, 0.0), arcs)
    assert math.hypot(x - goal[0], y - goal[1]) < 0.01  # 1 cm
    assert abs((th - goal[2] + math.pi) % (2 * math.pi) - math.pi) < math.radians(1.0)
    assert all(abs(a.kappa) <= 1.0 / radius + 1e-12 for a in arcs)
    length = sum(a.length for a in arcs)
    assert length <= dubins_csc_length(goal, radius) + 1e-3


def test_reeds_shepp_straight_is_exact():
    arcs = shortest((1.0, 2.0, 0.0), (3.5, 2.0, 0.0), 4.0)
    assert len(arcs) == 1 and arcs[0].kappa == 0.0 and arcs[0].length == pytest.approx(2.5)


def test_reversed_arcs_retrace_the_path():
    arcs = [Arc(1, 0.2, 1.0), Arc(-1, -0.1, 0.5), Arc(-1, -0.1, 0.3), Arc(1, 0.0, 0.4)]
    end = rk4_end((0.0, 0.0, 0.1), arcs)
    back = rk4_end(end, reverse_arcs(arcs))
    assert np.allclose(back, (0.0, 0.0, 0.1), atol=1e-9)
    assert [len(r) for r in split_by_direction(arcs)] == [1, 1, 1]
    assert merge(arcs)[1].length == pytest.approx(0.8)


@pytest.mark.slow
def test_overlaps_agrees_with_bruteforce():
    # the reference checks the whole outline against each box: the kerb as a wall (the 2.5-D
    # rule has its own tests, tests/planner/test_kerb_25d.py)
    sc = get_scenario("paper")
    sc = dataclasses.replace(sc, slot=dataclasses.replace(sc.slot, kerb_is_wall=True))
    rng = np.random.default_rng(3)
    v = sc.vehicle
    n_hit = 0
    for _ in range(300):
        x, y, th = rng.uniform(-1, 9), rng.uniform(-0.5, 4.0), rng.uniform(-0.8, 0.8)
        fast = bool(overlaps(v, sc.obstacles(), [x], [y], [th])[0])
        ref = any(clearance_bruteforce(v, b, x, y, th)[0] for b in sc.obstacles())
        assert fast == ref, (x, y, th)
        n_hit += ref
        # grown by a margin: overlaps exactly where the outline comes within it
        m = 0.05
        grown = bool(overlaps(v, sc.obstacles(), [x], [y], [th], m)[0])
        d = min(clearance_bruteforce(v, b, x, y, th)[1] for b in sc.obstacles())
        if abs(d - m) > 2e-3:  # away from the boundary, within the reference's sampling
            assert grown == (ref or d < m)
    assert 30 < n_hit < 270  # the sample covers both outcomes


@pytest.fixture(scope="module")
def iso_plan():
    sc = scenario_from_dict(ISO_NO_KERB)
    return sc, plan_search(sc), plan_search(sc, smoothed=False)


@pytest.mark.slow
def test_search_path_is_feasible_under_independent_checks(iso_plan):
    sc, smooth, raw = iso_plan
    for p in (smooth, raw):
        assert p.feasible, p.reason
        assert p.search.stop is SearchStop.FOUND
        assert 1 <= p.gear_changes <= 8
        first, last = p.segments[0].path, p.segments[-1].path
        assert (first.x[0], first.y[0], first.yaw[0]) == pytest.approx(
            (*sc.start, sc.start_yaw), abs=1e-9)
        assert math.hypot(last.x[-1] - sc.goal[0], last.y[-1] - sc.goal[1]) < 0.01
        assert abs(last.yaw[-1]) < math.radians(1.0)
        for a, b, how in zip(p.segments[:-1], p.segments[1:], p.smoothing[1:], strict=True):
            # joined at the cusps, or at a stop-and-steer point in one direction
            assert a.direction != b.direction or "stop-and-steer" in how
            assert math.hypot(a.path.x[-1] - b.path.x[0], a.path.y[-1] - b.path.y[0]) < 1e-6
        for seg in p.segments:
            path = seg.path
            assert np.abs(path.kappa).max() <= sc.vehicle.kappa_limit + 1e-9
            # the yaw the samples carry is the heading of the chord between them
            dx, dy = np.diff(path.x), np.diff(path.y)
            chord = np.arctan2(seg.direction * dy, seg.direction * dx)
            mid = 0.5 * (path.yaw[1:] + path.yaw[:-1])
            assert np.abs(chord - mid).max() < 1e-3
            for i in range(0, len(path), 5):
                for box in sc.obstacles():
                    hit, _ = clearance_bruteforce(sc.vehicle, box, path.x[i], path.y[i],
                                                  path.yaw[i])
                    assert not hit


def test_smoothing_makes_curvature_continuous_where_it_applies(iso_plan):
    _, smooth, raw = iso_plan
    assert any(h.startswith("quintic") for h in smooth.smoothing)
    for seg, how in zip(smooth.segments, smooth.smoothing, strict=True):
        jump = np.abs(np.diff(seg.path.kappa)).max()
        if how.startswith(("quintic", "ramps")):
            assert jump < 0.01  # 1/m per 1 cm sample: continuous
        else:
            assert how.startswith("raw")
    # a run cut for stop-and-steer is several segments of one direction: the runs (between
    # cusps) have the raw segments' ends
    runs: list[list] = []
    for seg in smooth.segments:
        if runs and runs[-1][-1].direction == seg.direction:
            runs[-1].append(seg)
        else:
            runs.append([seg])
    assert len(runs) == len(raw.segments)
    for run, rseg in zip(runs, raw.segments, strict=True):
        ends_x = (run[0].path.x[0], run[-1].path.x[-1])
        ends_y = (run[0].path.y[0], run[-1].path.y[-1])
        assert ends_x == pytest.approx(tuple(rseg.path.x[[0, -1]]), abs=1e-6)
        assert ends_y == pytest.approx(tuple(rseg.path.y[[0, -1]]), abs=1e-6)
    raw_jumps = max(np.abs(np.diff(s.path.kappa)).max() for s in raw.segments)
    assert raw_jumps > 0.05  # the raw path does jump


@pytest.mark.mujoco
def test_iso_slot_parks_in_mujoco(iso_plan):
    sc, smooth, _ = iso_plan
    res = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=smooth))
    assert res.status.value == "ok", res.reason
    assert res.verdict.passed, res.verdict.failed()
    assert res.metrics["gear_changes"] <= 8


def test_search_negative_results_are_quick_and_clear():
    sc = scenario_from_dict(ISO_NO_KERB)
    v = sc.vehicle
    start, goal = (*sc.start, 0.0), (*sc.goal, 0.0)
    tiny = dataclasses.replace(sc, slot=dataclasses.replace(sc.slot, length=v.length + 0.05))
    res = search(tiny, (*tiny.start, 0.0), (*tiny.goal, 0.0))
    assert not res.found and res.stop is SearchStop.GOAL_BLOCKED and "goal" in res.reason
    boxed = search(sc, (sc.slot.length + 1.0, sc.slot.depth - 0.5, 0.0), goal)
    assert boxed.stop is SearchStop.START_BLOCKED
    cfg = SearchConfig().for_scenario(sc)
    few = search(sc, start, goal, dataclasses.replace(cfg, max_expansions=5))
    assert few.stop is SearchStop.EXPANSION_LIMIT and few.expansions == 5
    quick = search(sc, start, goal, dataclasses.replace(cfg, max_time_s=0.01))
    assert quick.stop is SearchStop.TIME_LIMIT and quick.time_s < 0.5
    # a slot the car fits in but cannot turn into: every reachable cell, then no
    short = dataclasses.replace(sc, slot=dataclasses.replace(sc.slot, length=v.length + 0.12))
    res = search(short, (*short.start, 0.0), (*short.goal, 0.0),
                 dataclasses.replace(SearchConfig().for_scenario(short), max_time_s=20.0))
    assert not res.found and res.reason
    plan = plan_search(short)
    assert not plan.feasible and plan.reason.startswith("search:")
    with pytest.raises(Exception, match="search"):
        track(TrackRequest(short, "mpc", plan_result=plan))


@pytest.mark.slow
def test_refinement_never_returns_a_costlier_path():
    sc = scenario_from_dict(ISO_NO_KERB)
    cfg = SearchConfig().for_scenario(sc)
    start, goal = (*sc.start, 0.0), (*sc.goal, 0.0)
    first = search(sc, start, goal, cfg)
    refined = search(sc, start, goal, dataclasses.replace(cfg, refine_expansions=300))
    assert refined.found and refined.expansions >= first.expansions
    for r in (first, refined):
        assert end_error(start, r.arcs, goal)[0] < 1e-6

    assert refined.cost <= first.cost  # the first path stays a candidate


def test_short_slot_goal_comes_from_the_kerb_gap_rule():
    sc = scenario_from_dict({"base": "paper", "slot": {"length": 5.375, "depth": 1.84}})
    assert sc.goal_source == "kerb_gap"
    v = sc.vehicle
    tyre_gap = sc.goal[1] - v.track_width / 2 - v.wheel_width / 2
    assert KERB_GAP_M[0] <= tyre_gap <= KERB_GAP_M[1]
    assert sc.goal[1] + v.width / 2 <= sc.slot.depth  # inside the slot's depth
    assert sc.goal[0] + v.wheelbase + v.front_overhang <= sc.slot.length
    assert get_scenario("apollo-kit").goal_source == "margins"  # unchanged where it fits
    assert get_scenario("paper").goal_source == "given"


@pytest.mark.slow
def test_mirror_gives_the_same_run_kinematic():
    for sc, planner in ((get_scenario("paper"), "paper"),
                        (scenario_from_dict(ISO_NO_KERB), "search")):
        a = track(TrackRequest(sc, "mpc", planner=planner))
        b = track(TrackRequest(dataclasses.replace(sc, side="left"), "mpc", planner=planner))
        assert b.info["start_pose"][1] == pytest.approx(-a.info["start_pose"][1])
        assert a.verdict.passed and b.verdict.passed
        for key, val in a.metrics.items():
            if key == "wall_s" or "_ms_" in key:
                continue
            assert abs(abs(val) - abs(b.metrics[key])) < 1e-6, key
        # the mirrored car really drives on the other side
        assert np.allclose(a.series["y"], -b.series["y"], atol=1e-6)


@pytest.mark.slow
@pytest.mark.mujoco
def test_mirror_gives_the_same_run_in_mujoco(iso_plan):
    sc, smooth, _ = iso_plan
    left = dataclasses.replace(sc, side="left")
    a = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=smooth))
    b = track(TrackRequest(left, "mpc", sim="mujoco", plan_result=plan_with(left, "search")))
    assert b.verdict.passed
    for key, tol in (("max_lateral_error_m", 1e-3), ("final_position_error_m", 1e-3),
                     ("min_clearance_swept_m", 1e-3), ("duration_s", 0.11)):
        assert abs(a.metrics[key] - b.metrics[key]) < tol, key
    assert b.series["y"].max() < 0  # the whole run on the left


def test_mirrored_scene_geometry():
    sc = dataclasses.replace(get_scenario("paper"), side="left")
    boxes = {b.name: b for b in sc.obstacles()}
    assert boxes["kerb"].ymin == 0.0 and boxes["car_ahead"].ymax < 0
    from parksuite.models.mjcf.scene import scene_xml

    xml = scene_xml(sc)
    assert 'name="line_lane" class="marking" pos="3.5 -2.5 ' in xml
    assert 'name="kerb" class="obstacle" pos="3.5 0.075 ' in xml  # beyond y = 0


@pytest.mark.slow
def test_plan_cli_search_json(capsys, tmp_path):
    f = tmp_path / "iso.toml"
    f.write_text('base = "paper"\n[slot]\nlength = 5.375\ndepth = 1.84\nkerb = false\n')
    assert main(["plan", "--scenario", str(f), "--planner", "search", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["planner"] == "search" and d["goal_source"] == "kerb_gap"
    dirs = [s["direction"] for s in d["segments"]]
    runs = 1 + sum(a != b for a, b in zip(dirs, dirs[1:], strict=False))
    assert d["gear_changes"] == runs  # starts in reverse: every run between cusps counts
    assert d["search"]["time_s"] > 0
    # found by leaving the slot first (no expansions) or by the search (some)
    assert (d["search"]["method"] == "exit-first") == (d["search"]["expansions"] == 0)
    assert main(["plan", "--scenario", "paper", "--planner", "auto", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["planner"] == "paper"
    assert main(["plan", "--planner", "nope"]) == 2


def test_planners_by_name_are_consistent():
    sc = get_scenario("paper")
    assert plan_with(sc, "paper").planner == "paper"
    auto = plan_with(sc, "auto")
    assert auto.planner == "paper" and auto.feasible
    with pytest.raises(ValueError, match="planner"):
        plan_with(sc, "nope")
    p = plan_with(sc, "search")
    clr = clearance(sc.vehicle, sc.obstacles(), p.segments[0].path.x, p.segments[0].path.y,
                    p.segments[0].path.yaw)
    assert clr.collision_free and p.clearance.min_clearance_m >= 0.05 - 1e-9


def test_run_changes_gear_only_at_the_plans_cusps(iso_plan):
    """Kinematic loop: the run's gear changes are the plan's; the car never backs up against
    the last segment to correct an overshoot at the goal."""
    sc, smooth, _ = iso_plan
    res = track(TrackRequest(sc, "mpc", plan_result=smooth))
    assert res.verdict.passed
    assert res.metrics["gear_changes"] == smooth.gear_changes
    v_cmd = res.series["v_cmd"]
    tail = res.series["s"] >= sum(s.length for s in smooth.segments) - 0.01
    assert (v_cmd[tail] * smooth.segments[-1].direction >= 0).all()
