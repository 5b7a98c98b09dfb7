"""Videos for the browser: a WebM (VP8) copy beside each MP4, made with the ffmpeg that
``imageio-ffmpeg`` ships (the MP4s stay for download)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import imageio_ffmpeg


def webm_copies(out: Path, jobs: int | None = None) -> list[Path]:
    """A WebM (VP8) beside every MP4 in ``out`` that has none or an older one, ``jobs``
    encodings at a time (default: one per core; each ffmpeg encodes on one thread). An
    encoding that fails raises CalledProcessError once the others have ended; a copy is in
    place only when whole."""
    todo = []
    for mp4 in sorted(out.glob("*.mp4")):
        webm = mp4.with_suffix(".webm")
        if not (webm.is_file() and webm.stat().st_mtime >= mp4.stat().st_mtime):
            todo.append((mp4, webm))
    jobs = max(1, jobs or os.cpu_count() or 1)
    made: list[Path] = []
    failed: subprocess.CalledProcessError | None = None
    running: list[tuple[subprocess.Popen, Path, Path]] = []
    try:
        while todo or running:
            while todo and len(running) < jobs:
                mp4, webm = todo.pop(0)
                tmp = webm.with_name(f".{webm.stem}.partial.webm")
                cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-i",
                       str(mp4), "-c:v", "libvpx", "-b:v", "1M", "-deadline", "realtime",
                       "-cpu-used", "8", "-an", str(tmp)]
                running.append((subprocess.Popen(cmd), tmp, webm))
            proc, tmp, webm = running.pop(0)
            if proc.wait() != 0:
                failed = failed or subprocess.CalledProcessError(proc.returncode, proc.args)
                continue
            tmp.replace(webm)
            made.append(webm)
    finally:
        for proc, _, _ in running:  # interrupted: no encoder outlives the command
            proc.kill()
            proc.wait()
    if failed is not None:
        raise failed
    return made
