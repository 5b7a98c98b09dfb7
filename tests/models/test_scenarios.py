"""Scenarios: derivation of start/goal, TOML overrides, and every bad input (exit 2)."""

import dataclasses
import json
import subprocess
import sys

import pytest

from parksuite.experiments.cli import main
from parksuite.models import ScenarioError, builtin_names, get_scenario, load_scenario
from parksuite.models.scenario_file import scenario_from_dict


def test_derived_goal_of_paper_matches_paper():
    sc = dataclasses.replace(get_scenario("paper"), goal_xy=None)
    assert sc.goal == pytest.approx((1.20, 1.48), abs=0.01)


# the stops outside the window plan an approach too (seconds each): the slow lane
@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.slow) if n.endswith(("-far", "-behind")) else n
    for n in builtin_names()])
def test_builtins_are_valid(name):
    sc = load_scenario(name)
    v, s = sc.vehicle, sc.slot
    assert v.length <= s.length and v.width <= s.depth
    assert sc.start[1] > s.depth  # in the lane
    from parksuite.planner import plan

    pr = plan(sc)
    assert pr.feasible, pr.reason  # every built-in parks (through an approach where needed)
    assert (len(pr.path_segments) > 1) == name.endswith("-behind")


def test_apollo_kit_dimensions_and_derived_ends():
    sc = get_scenario("apollo-kit")
    assert sc.vehicle.length == pytest.approx(1.43)
    assert sc.vehicle.width == pytest.approx(0.89)
    assert (sc.slot.length, sc.slot.depth) == (3.0, 1.5)
    # goal rear end e1 from the slot's rear line, side e2 from the lane-side line
    assert sc.goal[0] - sc.vehicle.rear_overhang == pytest.approx(sc.margins.e1)
    assert sc.slot.depth - (sc.goal[1] + sc.vehicle.width / 2) == pytest.approx(sc.margins.e2)
    assert sc.start[1] - sc.vehicle.width / 2 - sc.slot.depth == pytest.approx(sc.margins.e3)


def test_max_vehicle_size():
    v = get_scenario("max-vehicle").vehicle
    assert (v.length, v.width) == pytest.approx((4.45, 1.84))


def test_toml_override(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('base = "paper"\nstart = [8.2, 3.6]\n[vehicle]\nwheelbase = 2.55\n')
    sc = load_scenario(str(f))
    assert sc.start == (8.2, 3.6) and sc.vehicle.wheelbase == 2.55
    assert sc.name == "mine"


BAD = [
    ({"base": "paper", "colour": 1}, "colour"),
    ({"base": "paper", "vehicle": {"wheel_base": 2.6}}, "vehicle.wheel_base"),
    ({"base": "paper", "vehicle": {"width": "wide"}}, "vehicle.width"),
    ({"base": "paper", "vehicle": {"width": -1.0}}, "vehicle.width"),
    ({"base": "paper", "vehicle": {"wheelbase": float("nan")}}, "vehicle.wheelbase"),
    ({"base": "paper", "slot": {"length": 4.0}}, "slot.length"),
    ({"base": "paper", "slot": {"depth": 1.5}}, "slot.depth"),
    ({"base": "paper", "start": [3.0, 1.0]}, "start"),
    ({"base": "paper", "start_yaw": float("nan")}, "start_yaw"),
    ({"base": "paper", "start": [8.0]}, "start"),
    ({"base": "paper", "speed": 1.0}, "speed"),
    ({"base": "nope"}, "scenario"),
    ({"start": [8.0, 3.6]}, "base"),
]


@pytest.mark.parametrize("data,field", BAD)
def test_bad_input_names_the_field(data, field):
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data)
    assert exc.value.field == field
    assert "\n" not in str(exc.value)


def _toml(d):
    out = []
    for k, v in d.items():
        if not isinstance(v, dict):
            out.append(f"{k} = {json.dumps(v) if not isinstance(v, float) or v == v else 'nan'}")
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(f"[{k}]")
            out += [f"{kk} = {json.dumps(vv) if vv == vv else 'nan'}" for kk, vv in v.items()]
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("data,field", BAD)
def test_cli_bad_input_exit_2(tmp_path, capsys, data, field):
    """In this process, through the command line's own entry (its exit code, its streams); the
    process itself: the test after this one."""
    f = tmp_path / "bad.toml"
    f.write_text(_toml(data))
    assert main(["plan", "--scenario", str(f)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in err


@pytest.mark.subprocess
def test_cli_bad_input_is_one_line_and_exit_2_as_a_process(tmp_path):
    data, field = BAD[0]
    f = tmp_path / "bad.toml"
    f.write_text(_toml(data))
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "plan", "--scenario", str(f)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in r.stderr


BAD_ARGV = [["plan", "--start", "8,x"], ["plan", "--nope"], ["plan", "--scenario", "missing.toml"],
            ["plan", "--seed", "a"]]


@pytest.mark.parametrize("argv", BAD_ARGV)
def test_cli_bad_arguments_exit_2(capsys, argv):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.subprocess
def test_cli_bad_arguments_exit_2_as_a_process():
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", *BAD_ARGV[0]],
                       capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow
@pytest.mark.subprocess
def test_cli_plan_json_and_exit_codes(tmp_path):
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "plan", "--json",
                        "--scan-start", "--plot", str(tmp_path / "p.png")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("scenario", "start", "goal", "quintic", "sigmoid", "w1", "J1", "w1_exact",
                "J1_exact", "sa_best_iteration", "curves", "kappa_limit", "curvature_ok",
                "min_clearance_m", "collision_free", "feasible", "reason", "path_length_m",
                "start_x_range"):
        assert key in d
    assert set(d["curves"]) == {"quintic", "sigmoid", "hybrid"}
    assert (tmp_path / "p.png").stat().st_size > 10_000
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "plan", "--json", "--start",
                        "7.6,3.6", "--single"], capture_output=True, text=True)
    assert r.returncode == 1
    d = json.loads(r.stdout)
    assert d["feasible"] is False and d["reason"].startswith("curvature")
    # without --single the planner adds the approach: forward to the window, then the curve
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "plan", "--json", "--start",
                        "7.6,3.6"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert [s["direction"] for s in d["segments"]] == ["forward", "reverse"]
    assert d["gear_changes"] == 1 and d["approach"]["manoeuvre"] == "forward"


@pytest.mark.slow
@pytest.mark.subprocess
def test_cli_deterministic_across_processes():
    outs = [subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "plan", "--json",
                            "--seed", "5"], capture_output=True, text=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1]


@pytest.mark.slow
@pytest.mark.subprocess
def test_cli_no_curve_is_a_negative_result():
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "plan", "--json", "--start",
                        "1.21,3.6", "--single"], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    d = json.loads(r.stdout)
    assert d["feasible"] is False and "residual" in d["reason"]
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "track",
                        "--start", "1.21,3.6", "--single"], capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr and "residual" in r.stderr
