"""Progress goes to stderr only (a bar on a terminal, plain lines otherwise, nothing with
--quiet); stdout's JSON parses whatever stderr is."""

from __future__ import annotations

import io
import json
import sys

import pytest

from parksuite.experiments.cli import main
from parksuite.experiments.progress import Progress


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plain_lines_count_and_end():
    s = io.StringIO()
    with Progress("matrix", 3, unit="cell", stream=s) as p:
        for _ in range(3):
            p.update()
    lines = s.getvalue().splitlines()
    assert lines[0].startswith("parksuite: matrix: 1/3 cells") and "left" in lines[0]
    assert lines[-1].startswith("parksuite: matrix: 3/3 cells")  # the last always shows


def test_terminal_gets_a_bar_and_quiet_gets_nothing():
    t = Tty()
    with Progress("campaign", 5, stream=t) as p:
        p.update(5)
    assert "5/5" in t.getvalue() and "\r" in t.getvalue()  # tqdm redraws the line
    q = Tty()
    with Progress("campaign", 5, stream=q, quiet=True) as p:
        p.message("stage x ...")
        p.update(5)
    assert q.getvalue() == ""


ARGV = ["matrix", "--d", "2.7", "--depth", "iso", "--gap", "1.0", "--side", "right",
        "--planner", "paper", "--json"]


@pytest.mark.slow
@pytest.mark.parametrize("tty", [False, True])
def test_json_on_stdout_parses_whatever_stderr_is(tty, capsys, monkeypatch, tmp_path):
    err = Tty() if tty else io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    rc = main([*ARGV, "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0
    assert json.loads(out)["smallest_passing_d_m"] == {"paper/paper/mpc": 2.7}
    assert "matrix" in err.getvalue() and "1/1" in err.getvalue()


@pytest.mark.slow
def test_quiet_silences_progress(capsys, tmp_path):
    assert main([*ARGV, "--quiet", "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    assert err == ""


def test_plain_mode_ends_with_the_final_count_without_a_total():
    s = io.StringIO()
    with Progress("tune ld", unit="simulation", stream=s) as p:
        for _ in range(7):
            p.update()
    lines = s.getvalue().splitlines()
    assert lines[0].startswith("parksuite: tune ld: 1 simulations")
    assert lines[-1].startswith("parksuite: tune ld: 7 simulations") and len(lines) == 2
