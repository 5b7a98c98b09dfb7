"""A baseline revision checked out into a temporary git worktree, for the benchmarks that time
today's code beside an older one in the same run (`bench_search.py`, `bench_campaign.py`)."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@contextlib.contextmanager
def checkout(rev: str, who: str) -> Iterator[Path | None]:
    """The worktree of ``rev`` while the block runs, removed after; None (and a line on
    stderr naming ``who``) where git cannot check it out."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "baseline"
        try:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                            rev], check=True, capture_output=True)
        except (subprocess.CalledProcessError, FileNotFoundError) as exc:
            sys.stderr.write(f"{who}: no baseline {rev} ({exc}); timing this tree only\n")
            yield None
            return
        try:
            yield tree
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], capture_output=True)
