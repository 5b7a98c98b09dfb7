"""Reading an input TOML file: one helper for scenarios, error profiles and campaign specs, so
each reports a missing, unreadable, non-UTF-8 or malformed file the same way."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from parksuite.models.scenario import ScenarioError


def read_toml(spec: str, key: str, *, what: str = "FILE.toml",
              error: type[ScenarioError] = ScenarioError) -> dict[str, Any]:
    """The table in the file ``spec``; a one-line ``error`` naming ``key`` when it is a folder,
    missing, unreadable, not UTF-8 or not valid TOML."""
    path = Path(spec)
    if path.is_dir():
        raise error(key, f"{spec!r} is a folder; give a {what}")
    if not path.is_file():
        raise error(key, f"file {spec!r} not found")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise error(key, f"{spec} is not valid TOML ({exc})") from None
    except OSError as exc:
        raise error(key, f"cannot read {spec} ({exc.strerror}); check its permissions") from None
