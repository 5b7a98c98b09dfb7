"""The report's WebM copies: one beside every MP4; an MP4 with a
fresh copy is left alone; a broken MP4 is an error once the others are done, with no partial
file left in its place."""

from __future__ import annotations

import os
import subprocess

import imageio.v2 as imageio
import numpy as np
import pytest

from parksuite.experiments.report.media import webm_copies


def _mp4(path, frames: int, shade: int) -> None:
    with imageio.get_writer(path, fps=5, codec="libx264", macro_block_size=8) as w:
        for k in range(frames):
            w.append_data(np.full((48, 64, 3), (shade + 10 * k) % 256, dtype=np.uint8))


def test_every_mp4_gets_its_webm_and_a_fresh_one_is_kept(tmp_path):
    for i, n in enumerate((3, 5, 4)):
        _mp4(tmp_path / f"v{i}.mp4", n, 40 * i)
    made = webm_copies(tmp_path)
    assert sorted(p.name for p in made) == ["v0.webm", "v1.webm", "v2.webm"]
    for i, n in enumerate((3, 5, 4)):
        assert len(imageio.mimread(tmp_path / f"v{i}.webm")) == n
    assert webm_copies(tmp_path) == []  # every copy is newer than its MP4
    os.utime(tmp_path / "v1.mp4")  # an MP4 rewritten after its copy: made again
    st = (tmp_path / "v1.webm").stat().st_mtime
    os.utime(tmp_path / "v1.webm", (st - 10, st - 10))
    assert [p.name for p in webm_copies(tmp_path)] == ["v1.webm"]


def test_a_broken_mp4_fails_after_the_others_and_leaves_no_webm(tmp_path):
    _mp4(tmp_path / "a.mp4", 3, 0)
    (tmp_path / "b.mp4").write_bytes(b"not a video")
    _mp4(tmp_path / "c.mp4", 3, 99)
    with pytest.raises(subprocess.CalledProcessError):
        webm_copies(tmp_path)
    assert (tmp_path / "a.webm").is_file() and (tmp_path / "c.webm").is_file()
    assert not (tmp_path / "b.webm").exists()
