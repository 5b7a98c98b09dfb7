"""Videos for the browser: a WebM (VP8) copy beside each MP4, made with the ffmpeg that
``imageio-ffmpeg`` ships (the MP4s stay for download)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import imageio_ffmpeg


def webm_copies(out: Path) -> list[Path]:
    """A WebM (VP8) beside every MP4 in ``out`` that has none or an older one, one at a time
    (two encodings side by side took five times as long on this project's 2-core machine). An
    encoding that fails raises CalledProcessError once the others are made; a copy is in
    place only when whole."""
    made: list[Path] = []
    failed: subprocess.CalledProcessError | None = None
    for mp4 in sorted(out.glob("*.mp4")):
        webm = mp4.with_suffix(".webm")
        if webm.is_file() and webm.stat().st_mtime >= mp4.stat().st_mtime:
            continue
        tmp = webm.with_name(f".{webm.stem}.partial.webm")
        cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-i", str(mp4),
               "-c:v", "libvpx", "-b:v", "1M", "-deadline", "realtime", "-cpu-used", "8", "-an",
               str(tmp)]
        try:
            subprocess.run(cmd, check=True)
        except subprocess.CalledProcessError as exc:
            failed = failed or exc
            tmp.unlink(missing_ok=True)
            continue
        tmp.replace(webm)
        made.append(webm)
    if failed is not None:
        raise failed
    return made
