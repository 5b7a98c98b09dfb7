"""Input that lies or attacks, and faults around a run (issue 21, items 4-9, 13 and 14): each
ends as promised: a campaign that goes on with every other run correct, or a one-line error
with exit 2 before any folder is made. Never a traceback, never exit 0 with nothing."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import pytest

from parksuite.experiments.campaign.driver import run_campaign
from parksuite.experiments.campaign.records import RUNS_FILE, FolderError, read_records
from parksuite.experiments.campaign.replay import compare_records, replay
from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.cli import main
from parksuite.experiments.executors import LocalExecutor
from parksuite.models import get_scenario
from parksuite.models.mjcf.scene import write_model

SPEC = {"name": "h", "scenario": "apollo-kit", "controllers": ["mpc"], "sim": "kinematic",
        "seed": 5, "sampler": {"n": 4}}


def _cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc: int, err: str, needle: str) -> None:
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("parksuite: error: "), err
    assert needle in err, err


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished") / "c"
    with LocalExecutor(1) as ex:
        run_campaign(spec_from_dict(SPEC), out, executor=ex)
    return out


@pytest.fixture()
def campaign(finished, tmp_path):
    """A copy of the finished campaign's folder, for this test to damage."""
    shutil.copytree(finished, tmp_path / "c")
    return tmp_path / "c"


# --------------------------------------------------------------------------- item 4

@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
def test_a_bad_middle_line_is_reported_and_its_run_done_again(campaign, capsys):
    lines = (campaign / RUNS_FILE).read_text().splitlines(keepends=True)
    good = json.loads(lines[1])
    lines[1] = "{not json\n"
    (campaign / RUNS_FILE).write_text("".join(lines))
    rc, out, err = _cli(capsys, "sweep", "--spec", _spec_file(campaign), "--out",
                        str(campaign), "--json", "--quiet")
    assert "line 2: not JSON" in err and "done again" in err
    summary = json.loads(out)
    assert summary["done"] == 4 and rc == 0
    recs = read_records(campaign / RUNS_FILE)
    assert sorted(r["index"] for r in recs) == [0, 1, 2, 3]
    redone = next(r for r in recs if r["index"] == good["index"])
    assert compare_records(redone, good) == []  # the same run, done again


@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
def test_a_duplicated_line_counts_once(campaign):
    lines = (campaign / RUNS_FILE).read_text().splitlines(keepends=True)
    (campaign / RUNS_FILE).write_text("".join(lines + [lines[0]]))
    assert len(read_records(campaign / RUNS_FILE)) == 4
    res = run_campaign(spec_from_dict(SPEC), campaign, executor=LocalExecutor(1))
    assert res.ran == 0 and res.summary["done"] == 4
    assert any("recorded twice" in d for d in res.dropped)


@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
def test_a_bad_first_line_is_not_zero_runs(campaign):
    lines = (campaign / RUNS_FILE).read_text().splitlines(keepends=True)
    (campaign / RUNS_FILE).write_text("garbage\n" + "".join(lines[1:]))
    res = run_campaign(spec_from_dict(SPEC), campaign, executor=LocalExecutor(1))
    assert res.summary["done"] == 4 and res.ran == 1


@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
@pytest.mark.subprocess
def test_a_second_sweep_into_a_locked_folder_is_refused(campaign):
    """Another process holds the folder's lock (as a running sweep does)."""
    holder = subprocess.Popen([sys.executable, "-c", (
        "import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDWR); "
        "fcntl.lockf(fd, fcntl.LOCK_EX); print('held', flush=True); time.sleep(60)"),
        str(campaign / ".lock")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(FolderError, match="another sweep"):
            run_campaign(spec_from_dict(SPEC), campaign)
    finally:
        holder.kill()
        holder.wait()
    assert run_campaign(spec_from_dict(SPEC), campaign, executor=LocalExecutor(1)).ran == 0


@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
def test_records_without_their_spec_are_not_adopted(campaign):
    (campaign / "spec.json").unlink()
    other = spec_from_dict({**SPEC, "seed": 6})
    with pytest.raises(FolderError, match="no spec.json"):
        run_campaign(other, campaign)


@pytest.mark.slow
def test_an_input_file_changed_between_interrupt_and_resume_is_refused(tmp_path):
    scen = tmp_path / "s.toml"
    scen.write_text('base = "apollo-kit"\n')
    spec = spec_from_dict({**SPEC, "scenario": str(scen), "sampler": {"n": 2}})
    run_campaign(spec, tmp_path / "c", executor=LocalExecutor(1))
    scen.write_text('base = "apollo-kit"\nspeed = -0.4\n')
    with pytest.raises(FolderError, match="another version of"):
        run_campaign(spec_from_dict({**SPEC, "scenario": str(scen), "sampler": {"n": 2}}),
                     tmp_path / "c")
    res = run_campaign(spec_from_dict({**SPEC, "scenario": str(scen), "sampler": {"n": 2}}),
                       tmp_path / "c", force=True, executor=LocalExecutor(1))
    assert res.ran == 2


def _spec_file(folder: Path) -> str:
    f = folder.parent / "spec.toml"
    f.write_text('name = "h"\nscenario = "apollo-kit"\ncontrollers = ["mpc"]\n'
                 'sim = "kinematic"\nseed = 5\n[sampler]\nn = 4\n')
    return str(f)


# --------------------------------------------------------------------------- item 5

@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("address, needle", [("127.0.0.1:1", "nothing answers"),
                                             ("not-a-host:xx", "expected HOST:PORT")])
def test_an_unreachable_ray_address_fails_at_once_with_one_line(tmp_path, address, needle):
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "sweep", "--executor", "ray",
                        "--address", address, "--n", "1", "--out", str(tmp_path / "c")],
                       capture_output=True, text=True, check=False, timeout=60)
    assert time.monotonic() - t0 < 30.0
    _one_line_error(p.returncode, p.stderr, needle)
    assert not (tmp_path / "c").exists()


# --------------------------------------------------------------------------- item 6

def _kill_on_seven(batch: list[int]) -> list[int]:
    if 7 in batch:
        os._exit(9)  # the run that kills its worker
    time.sleep(0.05)
    return batch


@pytest.mark.subprocess
def test_a_worker_death_is_charged_only_to_the_batch_that_caused_it():
    lost: list[list[int]] = []
    with LocalExecutor(2) as ex:
        results = [r for res in ex.imap(_kill_on_seven, ([i] for i in range(12)),
                                         lost=lambda b, why: lost.append(b) or [])
                   for r in res]
    assert lost == [[7]]
    assert sorted(results) == [i for i in range(12) if i != 7]


# --------------------------------------------------------------------------- item 7

def test_a_symlinked_output_folder_is_refused(tmp_path, capsys):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    rc, _, err = _cli(capsys, "sweep", "--n", "1", "--out", str(tmp_path / "link"))
    _one_line_error(rc, err, "symbolic link")
    assert not list(real.iterdir())


def test_no_write_goes_through_a_link_inside_the_folder(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    out = tmp_path / "c"
    out.mkdir()
    (out / RUNS_FILE).symlink_to(victim)
    with pytest.raises(FolderError, match="symbolic link"):
        run_campaign(spec_from_dict(SPEC), out)
    assert victim.read_text() == "keep me\n"


# --------------------------------------------------------------------------- item 8

@pytest.mark.parametrize("name", ["../../x", 'x" /><option gravity="0 0 0"/><x a="', "a b"])
def test_a_scenario_name_that_is_not_plain_is_refused(tmp_path, capsys, name):
    f = tmp_path / "s.toml"
    f.write_text(f"base = \"paper\"\nname = {json.dumps(name)}\n")
    rc, _, err = _cli(capsys, "view", "--scenario", str(f), "--out", str(tmp_path / "v"))
    _one_line_error(rc, err, "name:")
    assert not (tmp_path / "v").exists()


@pytest.mark.mujoco
def test_a_name_given_in_code_is_escaped_in_the_mjcf(tmp_path):
    import dataclasses

    sc = dataclasses.replace(get_scenario("paper"), name='q" /><option gravity="0 0 0"/><x a="')
    scene = write_model(sc, tmp_path)
    m = mujoco.MjModel.from_xml_path(str(scene))
    assert m.opt.gravity[2] == pytest.approx(-9.81)


# --------------------------------------------------------------------------- item 9

@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
def test_replay_loads_only_the_campaigns_own_controllers(campaign, tmp_path):
    lines = (campaign / RUNS_FILE).read_text().splitlines()
    rec = json.loads(lines[0])
    evil = tmp_path / "evil.py"
    evil.write_text("raise SystemExit('imported!')\n")
    rec["controller"] = f"{evil}:X"
    (campaign / RUNS_FILE).write_text(json.dumps(rec) + "\n")
    with pytest.raises(Exception, match="no record of run|not trusted"):
        replay(campaign, rec["index"], f"{evil}:X")


# --------------------------------------------------------------------------- item 13

@pytest.mark.parametrize("argv, needle", [
    (["sweep", "--n", "1000000000"], "over the limit"),
    (["map", "--x", "0:1:500", "--y", "0:1:500", "--yaw", "0:1:500"], "over the limit"),
])
def test_sizes_are_bounded_before_anything_is_allocated(tmp_path, capsys, argv, needle):
    rc, _, err = _cli(capsys, *argv, "--out", str(tmp_path / "o"))
    _one_line_error(rc, err, needle)
    assert not (tmp_path / "o").exists()


def test_a_scenario_file_that_is_not_utf8_is_one_line(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_bytes(b'base = "paper"\nname = "\xff\xfe"\n')
    rc, _, err = _cli(capsys, "plan", "--scenario", str(f))
    _one_line_error(rc, err, "not valid TOML")


def test_an_absurd_error_magnitude_is_one_line(tmp_path, capsys):
    f = tmp_path / "e.toml"
    f.write_text("[localisation]\nposition_sigma_m = 1e300\n")
    rc, _, err = _cli(capsys, "track", "--errors", str(f))
    _one_line_error(rc, err, "localisation.position_sigma_m")


@pytest.mark.slow  # a finished campaign to damage (2.5 s once, then a copy)
def test_replay_video_of_a_kinematic_campaign_is_one_line(campaign, capsys, tmp_path):
    rc, _, err = _cli(capsys, "replay", str(campaign), "--run", "0", "--video",
                      str(tmp_path / "v.mp4"))
    _one_line_error(rc, err, "--video")


# --------------------------------------------------------------------------- item 14

@pytest.mark.slow
@pytest.mark.subprocess
def test_killing_the_driver_takes_its_workers_with_it(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "parksuite.experiments.cli", "sweep", "--n", "400",
                          "--scenario", "apollo-kit", "--workers", "2", "--out",
                          str(tmp_path / "c"), "--quiet"], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    workers: list[int] = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.5)
        out = subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True, text=True)
        workers = [int(x) for x in out.stdout.split()]
    assert workers, "no workers started"
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.2)
        alive = [w for w in workers if Path(f"/proc/{w}").exists()
                 and "Z" not in Path(f"/proc/{w}/stat").read_text().split()[2]]
    assert not alive, f"workers {alive} outlived the driver"


def test_a_video_path_that_cannot_be_written_is_refused_before_planning(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder\n")
    rc, out, err = _cli(capsys, "track", "--sim", "mujoco", "--video", str(blocker / "v.mp4"))
    _one_line_error(rc, err, "--video")
    assert out == ""


def test_a_full_disk_is_one_line(tmp_path, capsys, monkeypatch):
    import errno

    from parksuite.experiments.cli import map as map_cmd

    def full(*args, **kw):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "o" / "map.json"))

    monkeypatch.setattr(map_cmd, "write_map", full)
    rc, _, err = _cli(capsys, "map", "--x", "8.0:8.2:2", "--y", "3.6", "--out",
                      str(tmp_path / "o"), "--quiet")
    _one_line_error(rc, err, "No space left on device")
