"""Atomic result files: a crash or a bad input never leaves a half-written file."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def json_safe(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, str):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def to_json(obj: Any) -> str:
    return json.dumps(json_safe(obj), indent=2, sort_keys=False)


def _atomic(path: str | Path, write: Callable[[str], None]) -> Path:
    """Run ``write(tmp)`` on a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    if isinstance(data, bytes):
        return _atomic(path, lambda tmp: Path(tmp).write_bytes(data))
    return _atomic(path, lambda tmp: Path(tmp).write_text(data, encoding="utf-8"))


def write_json(path: str | Path, obj: Any) -> Path:
    return write_atomic(path, to_json(obj) + "\n")


def save_figure(fig: Any, path: str | Path) -> Path:
    """Save a matplotlib figure atomically (format from the suffix), at its size: the plots lay
    their figures out first (``tight_layout``, legends beside the axes included), so a second
    layout pass to crop it (``bbox_inches="tight"``, a sixth of a figure's time) is left out."""
    return _atomic(path, lambda tmp: fig.savefig(tmp, dpi=120))
