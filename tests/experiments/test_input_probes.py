"""Hostile input, round 3 (issue 36's probes on the new inputs): each gets a one-line error that
names the field with a short number, exit 2 and no traceback, or a correct result. A case file
that is not UTF-8, non-finite and huge headings, a scene with no obstacles, malformed polygon
vertices, and errors that named the wrong field or echoed a number of 300 digits."""

from __future__ import annotations

import math

import pytest

from parksuite.experiments.cli import main
from parksuite.models import get_scenario, scenario_from_dict
from parksuite.models.input_error import MAX_HEADING_RAD, ScenarioError, heading, short
from parksuite.planner.planners import plan_search

SCENE = """base = "paper"
layout = "scene"
start = {start}
start_yaw = {start_yaw}
goal = [-11.39, -14.75]
goal_yaw = {goal_yaw}
{obstacles}"""
WALL = '[[obstacles]]\npolygon = {polygon}\n'
TRIANGLE = "[[-16.8, -2.9], [19.0, -3.8], [18.5, -1.3]]"


def _scene(tmp_path, *, start="[-16.02, -13.51]", start_yaw="0.2", goal_yaw="0.3",
           polygon=TRIANGLE, obstacles=True):
    f = tmp_path / "scene.toml"
    f.write_text(SCENE.format(start=start, start_yaw=start_yaw, goal_yaw=goal_yaw,
                              obstacles=WALL.format(polygon=polygon) if obstacles else ""))
    return str(f)


def _one_line(capsys, argv, needle):
    rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 2, (out, err)
    assert err.count("\n") == 1 and err.startswith("parksuite: error: "), err
    assert needle in err, err
    assert "Traceback" not in err and len(err) < 200, err
    return err


def test_a_case_file_that_is_not_utf8_is_one_line(tmp_path, capsys):
    f = tmp_path / "Case1.csv"
    f.write_bytes(b"\xff\xfe\x00 1.0, 2.0")
    _one_line(capsys, ["import", "tpcap", str(f)], "tpcap: Case1.csv: byte 0 is not UTF-8")
    _one_line(capsys, ["plan", "--scenario", f"tpcap:{f}"], "is not UTF-8")


@pytest.mark.parametrize(("key", "value", "needle"), [
    ("goal_yaw", "inf", "goal_yaw: must be a finite number in rad, got inf"),
    ("goal_yaw", "nan", "goal_yaw: must be a finite number in rad, got nan"),  # not start_yaw
    ("start_yaw", "-inf", "start_yaw: must be a finite number in rad, got -inf"),
    ("start_yaw", "1e300", "start_yaw: must be a heading within +-1e+09 rad, got 1e+300"),
    ("start_yaw", "true", "start_yaw: must be a finite number in rad, got True"),
])
def test_bad_headings_name_their_own_field(tmp_path, capsys, key, value, needle):
    _one_line(capsys, ["plan", "--scenario", _scene(tmp_path, **{key: value})], needle)


@pytest.mark.parametrize(("start", "needle"), [
    ("[nan, -13.5]", "start[0]: must be finite, got nan"),  # the value given, not (nan, nan)
    ("[-16.0, inf]", "start[1]: must be finite, got inf"),
    ("[1e300, -13.5]", "start: (1e+300, -13.5) lies over 200 m from the goal"),  # not 301
    # digits, and as the file gives it, not re-centred
])
def test_bad_points_are_echoed_as_given_and_short(tmp_path, capsys, start, needle):
    _one_line(capsys, ["plan", "--scenario", _scene(tmp_path, start=start)], needle)


def test_a_huge_start_heading_on_the_command_line_is_refused_not_planned(capsys):
    _one_line(capsys, ["plan", "--planner", "search", "--start-yaw", "1e12"],
              "start_yaw: must be a heading within +-1e+09 rad, got 1e+12")


def test_headings_are_wrapped_before_planning_and_plan_alike():
    """A heading 2 pi k away is the same heading: the scenario holds it wrapped into
    [-pi, pi) and the search plans the same manoeuvre (it hung at 1e9 rad)."""
    base = get_scenario("paper-behind")
    yaw = base.start_yaw
    for k in (1, -3, 10**6):
        sc = base.with_start(base.start, yaw + 2 * math.pi * k)
        assert -math.pi <= sc.start_yaw < math.pi
        assert sc.start_yaw == pytest.approx(yaw, abs=1e-9)
    near = base.with_start(base.start, yaw + 2 * math.pi * 10**6)
    a, b = plan_search(base), plan_search(near)
    assert a.feasible and b.feasible and a.gear_changes == b.gear_changes
    length = [sum(s.path.length for s in p.segments) for p in (a, b)]
    assert length[0] == pytest.approx(length[1], abs=1e-3)


def test_heading_keeps_values_in_range_bit_for_bit_and_bounds_the_rest():
    for v in (0.0, 1.0, -math.pi, math.pi, 3.0, -3.1):
        assert heading("h", v) == v  # a heading in [-pi, pi] is left as given
    assert heading("h", 3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert heading("h", MAX_HEADING_RAD) == pytest.approx(
        math.remainder(MAX_HEADING_RAD, 2 * math.pi), abs=1e-6)
    with pytest.raises(ScenarioError, match="h: must be a heading within"):
        heading("h", MAX_HEADING_RAD * 1.001)
    assert short(1e300) == "1e+300" and short(-13.51) == "-13.51"


def test_a_scene_with_no_obstacles_is_refused_up_front(tmp_path, capsys):
    _one_line(capsys, ["plan", "--planner", "search", "--scenario",
                       _scene(tmp_path, obstacles=False)],
              "obstacles: a scene (layout \"scene\") needs at least one obstacle")


@pytest.mark.parametrize(("polygon", "needle"), [
    ("[[0, 0], [4, 0], [4, 4, 9]]", "vertex 2 is [4, 4, 9]"),  # a third value
    ("[[0, 0], [true, false], [4, 4]]", "vertex 1 is [True, False]"),  # booleans, not (1, 0)
    ("[[0, 0], [4, 0], [4]]", "vertex 2 is [4]"),
    ("[[0, 0], [4, 0], [\"4\", 4]]", "vertex 2 is ['4', 4]"),
    ('"0 0 4 0 4 4"', "give the vertices as [[x, y], ...] in m"),
])
def test_malformed_polygon_vertices_are_refused(tmp_path, capsys, polygon, needle):
    err = _one_line(capsys, ["plan", "--scenario", _scene(tmp_path, polygon=polygon)], needle)
    assert "obstacles[0].polygon" in err


def test_a_well_formed_scene_still_reads():
    sc = scenario_from_dict({"base": "paper", "layout": "scene", "start": [-16.02, -13.51],
                             "start_yaw": 0.2, "goal": [-11.39, -14.75], "goal_yaw": 0.3,
                             "obstacles": [{"polygon": [[-16.8, -2.9], [19.0, -3.8],
                                                        [18.5, -1.3]]}]})
    assert len(sc.extra_obstacles) == 1
    assert sc.yaw_in_own_frame(sc.start_yaw) == pytest.approx(0.2, abs=1e-12)


def test_the_start_at_the_goal_is_an_empty_plan_that_says_so(tmp_path):
    """It was a 2.6 m plan with 3 gear changes: driving out and back in for nothing."""
    from parksuite.models import load_scenario
    f = tmp_path / "same.toml"
    f.write_text('base = "paper"\nlayout = "scene"\nstart = [-11.39, -14.75]\n'
                 'start_yaw = 0.3\ngoal = [-11.39, -14.7549]\ngoal_yaw = 0.305\n'
                 + WALL.format(polygon=TRIANGLE))
    p = plan_search(load_scenario(str(f)))
    assert not p.segments and not p.feasible
    assert "at_goal: the start is the goal (0.005 m, 0.005 rad away)" in p.reason
    far = f.read_text().replace("goal_yaw = 0.305", "goal_yaw = 0.32")  # 0.02 rad: not there
    f.write_text(far)
    assert plan_search(load_scenario(str(f))).search.stop.value != "at_goal"


def test_a_scenario_error_carries_its_field():
    err = ScenarioError("goal_yaw", "must be finite")
    assert err.field == "goal_yaw" and str(err) == "goal_yaw: must be finite"
