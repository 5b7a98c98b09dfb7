"""Bad input on every command: each is one line on stderr naming the flag, exit 2, no
traceback, and nothing run. One table, one parameterised test."""

from __future__ import annotations

from pathlib import Path

import pytest

from parksuite.experiments.cli import main

UNWRITABLE = "/proc/parksuite-forbidden"  # /proc refuses new entries, even to root

# the example plugin by absolute path (each case runs in a temporary folder)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
STANLEY = f"{EXAMPLES / 'stanley.py'}:Stanley"
CASES = [
    # plan
    (["plan", "--seed", "-1"], "--seed"),
    (["plan", "--seed", "1.5"], "--seed"),
    (["plan", "--scenario", "nope"], "scenario"),
    (["plan", "--scenario", "/nonexistent/x.toml"], "scenario"),
    (["plan", "--scenario", "/tmp"], "scenario"),
    (["plan", "--start", "nan,3.6"], "start"),
    (["plan", "--start", "inf,3.6"], "start"),
    (["plan", "--start", "8.05"], "--start"),
    (["plan", "--start-yaw", "nan"], "start_yaw"),
    (["plan", "--plot", "/tmp"], "--plot"),
    (["plan", "--plot", f"{UNWRITABLE}/p.png"], "--plot"),
    (["plan", "--plot", "x.txt"], "--plot"),
    (["plan", "--planner", "nope"], "--planner"),
    (["plan", "--planner", "search", "--scan-start"], "--scan-start"),
    # track
    (["track", "--seed", "-1"], "--seed"),
    (["track", "--np", "0"], "--np"),
    (["track", "--np", "1000"], "--np"),
    (["track", "--np", "x"], "--np"),
    (["track", "--controller", "pp", "--ld", "0"], "--ld"),
    (["track", "--controller", "pp", "--ld", "nan"], "--ld"),
    (["track", "--controller", "pp", "--ld", "inf"], "--ld"),
    (["track", "--controller", "pp", "--ld", "5"], "--ld"),
    (["track", "--controller", "pp", "--ld", "-100"], "--ld"),
    (["track", "--video", "v.mp4"], "--video"),
    (["track", "--sim", "mujoco", "--video", "v.avi"], "--video"),
    (["track", "--sim", "mujoco", "--video", "/tmp"], "--video"),
    (["track", "--errors", "/nonexistent/e.toml"], "errors"),
    (["track", "--errors", "nope"], "errors"),
    (["track", "--plot", "/tmp"], "--plot"),
    # tune
    (["tune", "np", "--seed", "-3"], "--seed"),
    (["tune", "ld", "--seed", "-3"], "--seed"),
    (["tune", "np", "--errors", "/nonexistent/e.toml"], "errors"),
    # validate
    (["validate", "--out", UNWRITABLE], "--out"),
    (["validate", "--out", "/etc/hostname"], "--out"),
    (["validate", "--seed", "-1"], "--seed"),
    # sweep
    (["sweep", "--n", "0"], "--n"),
    (["sweep", "--seed", "-1"], "--seed"),
    (["sweep", "--spec", "/nonexistent/s.toml"], "--spec"),
    (["sweep", "--spec", "/tmp"], "--spec"),
    (["sweep", "--workers", "0"], "--workers"),
    (["sweep", "--batch", "0"], "--batch"),
    (["rare", "--spec", str(EXAMPLES / "campaign.toml"), "--batch", "-2"], "--batch"),
    (["sweep", "--videos", "-1"], "--videos"),
    (["sweep", "--out", UNWRITABLE], "--out"),
    (["sweep", "--address", "127.0.0.1:1"], "--address"),
    (["sweep", "--planner", "nope"], "--planner"),
    # replay
    (["replay", "/nonexistent/dir", "--run", "0"], "DIR"),
    (["replay", "/tmp", "--run", "-1"], "--run"),
    # map
    (["map", "--x", "1:2"], "--x"),
    (["map", "--x", "a:b:c"], "--x"),
    (["map", "--x", "1:2:0"], "--x"),
    (["map", "--y", "nan:2:3"], "--y"),
    (["map", "--seed", "-1"], "--seed"),
    (["map", "--out", UNWRITABLE], "--out"),
    (["map", "--workers", "0"], "--workers"),
    (["map", "--batch", "0"], "--batch"),
    # matrix
    (["matrix", "--planner", "nope"], "--planner"),
    (["matrix", "--d", "3"], "--d"),
    (["matrix", "--gap", "2"], "--gap"),
    (["matrix", "--seed", "-1"], "--seed"),
    (["matrix", "--vehicle", "/nonexistent/v.toml"], "scenario"),
    (["matrix", "--out", UNWRITABLE], "--out"),
    (["matrix", "--workers", "0"], "--workers"),
    (["matrix", "--batch", "0"], "--batch"),
    (["matrix", "--vehicle", "nope"], "scenario"),
    (["matrix", "--kerb", "nope"], "--kerb"),
    (["matrix", "--side", "up"], "--side"),
    # more of every kind: wrong types, huge values, bad choices
    (["track", "--np", "1.5"], "--np"),
    (["track", "--camera", "side"], "--camera"),
    (["track", "--controller", "lqr"], "--controller"),
    (["track", "--sim", "gazebo"], "--sim"),
    (["plan", "--start", "1e308,3.6"], "start"),
    (["plan", "--start-yaw", "inf"], "start_yaw"),
    (["sweep", "--n", "x"], "--n"),
    (["sweep", "--controller", "lqr"], "--controller"),
    (["sweep", "--executor", "dask"], "--executor"),
    (["map", "--yaw", "0:1:0"], "--yaw"),
    (["map", "--x", "1:2:1000001"], "--x"),
    (["tune", "np", "--errors", "nope"], "errors"),
    (["tune", "xy"], "parameter"),
    (["validate", "--only", "nope"], "--only"),
    (["validate", "--skip", "nope"], "--skip"),
    (["validate", "--only", "planner", "--skip", "vehicle"], "--only"),
    # view
    (["view", "--scenario", "/nonexistent/x.toml"], "scenario"),
    # plugins
    (["track", "--controller", "examples/stanley.py:Nope"], "--controller"),
    (["track", "--controller", STANLEY, "--ld", "-0.4"], "--ld"),
    (["track", "--option", "decay_wb"], "--option"),
    (["track", "--option", "2x=1"], "--option"),
    (["track", "--controller", STANLEY, "--option", "bogus=1"], "--option"),
    (["track", "--step-budget", "0"], "--step-budget"),
    (["track", "--step-budget", "nan"], "--step-budget"),
    (["track", "--planner", "examples/stanley.py:Stanley"], "--planner"),
    (["plan", "--planner", "/nonexistent/p.py:P"], "--planner"),
    (["tune", "np", "--planner", "nope"], "--planner"),
    (["sweep", "--planner", "paper,paper"], "--planner"),
    (["sweep", "--controller", "mpc,mpc"], "--controller"),
    (["matrix", "--controller", "examples/stanley.py:Nope"], "--controller"),
    (["map", "--controller", "lqr"], "--controller"),
    (["replay", "/tmp", "--run", "0", "--controller", "lqr"], "--controller"),
    (["plugins", "--all"], "--all"),
]


@pytest.mark.parametrize(("argv", "flag"), CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_is_one_line_naming_the_flag(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # any file a run might write lands here
    rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    assert err.count("\n") == 1 and err.startswith("parksuite: error: "), err
    assert flag in err, err
    assert "Traceback" not in err and out == ""
    assert not list(tmp_path.iterdir())  # nothing was run


@pytest.mark.slow
def test_scan_start_json_is_one_object_when_no_start_is_feasible(capsys, tmp_path):
    import json

    f = tmp_path / "short.toml"
    f.write_text('base = "paper"\nstart = [8.05, 3.60]\n[slot]\nlength = 5.0\n')
    assert main(["plan", "--scenario", str(f), "--scan-start", "--json"]) == 1
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert d["feasible"] is False and "start range" in d["reason"]
    r = d["start_x_range"]
    assert r["feasible"] is False and r["reason"]
    lo, hi = r["scanned_x"]  # half a slot to two slots past the goal
    assert (lo, hi) == (pytest.approx(1.2 + 2.5), pytest.approx(1.2 + 10.0))
    assert err == ""


def test_seed_is_a_non_negative_integer():
    import argparse

    from parksuite.experiments.cli.common import seed as _seed

    assert _seed("0") == 0 and _seed("17") == 17
    for bad in ("-1", "1.5", "x", "", "1e3"):
        with pytest.raises(argparse.ArgumentTypeError, match="non-negative integer"):
            _seed(bad)
