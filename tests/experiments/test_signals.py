"""SIGINT and SIGTERM end ``rare`` and ``sweep`` within a few seconds, with 1 and 2 workers
(every pair of those factors met), at several moments (while the command starts, while its
first batch runs, once records are on disk; each signal at two of them, every moment met): exit
130, one line ``parksuite: interrupted`` and no traceback, no process left behind, and every
record written stays whole (each line of ``runs.jsonl`` parses), ready for a resume (the resume
itself: test_campaign.py, test_rare_store.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

GRACE_S = 5.0  # the most a command may take to end after the signal
SPEC = ('name = "kit-signals"\nscenario = "apollo-kit"\ncontrollers = ["pp"]\n'
        'sim = "kinematic"\nerrors = "ideal"\nseed = 3\n'
        '[params."start.y_m"]\ndist = "normal"\nmean = 0.0\nsigma = 0.05\n')
COMMANDS = {
    "rare": ["rare", "--method", "mc", "--level-size", "20", "--budget", "400"],
    "sweep": ["sweep", "--n", "150", "--quiet"],
}
MOMENTS = {signal.SIGINT: ("first batch", "records on disk"),  # each signal at two moments,
           signal.SIGTERM: ("starting", "records on disk")}  # the three all met


def _records(out: Path) -> list[dict]:
    f = out / "runs.jsonl"
    return [json.loads(x) for x in f.read_text().splitlines()] if f.exists() else []


def _children(pid: int) -> list[int]:
    """The process's descendants still alive (from /proc)."""
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                kids += [int(d.name), *_children(int(d.name))]
    return kids


def _start(command: str, spec: Path, out: Path, workers: int) -> subprocess.Popen:
    args = [*COMMANDS[command], "--spec", str(spec), "--out", str(out), "--workers",
            str(workers)]
    return subprocess.Popen([sys.executable, "-m", "parksuite.experiments.cli", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONWARNINGS": "ignore"})


def _wait_for(moment: str, proc: subprocess.Popen, out: Path) -> None:
    if moment == "starting":
        time.sleep(0.3)  # still importing
        return
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if moment == "first batch" and (out / "spec.json").exists():
            return
        if moment == "records on disk" and len(_records(out)) >= 3:
            return
        time.sleep(0.05)
    raise AssertionError(f"{moment!r} never came")


# (signal, command, workers): every pair of any two of the three factors met once (a covering
# array of strength 2: 4 cases, not the 8 of every combination)
CASES = [(signal.SIGINT, "rare", 1), (signal.SIGINT, "sweep", 2),
         (signal.SIGTERM, "rare", 2), (signal.SIGTERM, "sweep", 1)]


def test_the_cases_meet_every_pair_of_factors():
    for i, j in ((0, 1), (0, 2), (1, 2)):
        levels = ([signal.SIGINT, signal.SIGTERM], list(COMMANDS), [1, 2])
        want = {(a, b) for a in levels[i] for b in levels[j]}
        assert {(c[i], c[j]) for c in CASES} == want, (i, j)


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize(("signum", "command", "workers"), CASES,
                         ids=[f"{s.name[3:]}-{c}-{w}" for s, c, w in CASES])
def test_a_signal_ends_the_command_and_keeps_what_finished(tmp_path, command, workers, signum):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    for moment in MOMENTS[signum]:
        out = tmp_path / moment.replace(" ", "-")
        proc = _start(command, spec, out, workers)
        _wait_for(moment, proc, out)
        kids = _children(proc.pid)
        proc.send_signal(signum)
        t0 = time.monotonic()
        try:
            _, err = proc.communicate(timeout=GRACE_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise AssertionError(f"{command} --workers {workers} still running "
                                 f"{GRACE_S} s after the signal ({moment})") from None
        took = time.monotonic() - t0
        assert "Traceback" not in err, (moment, err)
        if moment == "starting" and proc.returncode != 130:  # ended before the handlers
            assert proc.returncode in (-signum, 128 + signum), (moment, proc.returncode, err)
            continue
        assert proc.returncode == 130, (moment, proc.returncode, err)
        assert err.strip().splitlines()[-1] == "parksuite: interrupted", (moment, err)
        time.sleep(0.2)  # the workers are joined or killed before the command exits
        assert not [k for k in kids if Path(f"/proc/{k}").exists()
                    and "zombie" not in Path(f"/proc/{k}/status").read_text().lower()], moment
        kept = _records(out)  # every line parses: what finished is whole
        if moment == "records on disk":
            assert len(kept) >= 3, took
