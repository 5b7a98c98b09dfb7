"""Value checks shared by every input file (scenarios, error profiles, campaign specs): each
raises :class:`parksuite.models.ScenarioError` (or the subclass given) naming the field and the
fix."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from typing import Any

from parksuite.models.input_error import ScenarioError, heading, short  # noqa: F401


def number(key: str, value: Any, *, finite: bool = False, positive: bool = False,
           nonneg: bool = False, error: type[ScenarioError] = ScenarioError) -> float:
    """``value`` as a float: a number (not a bool); optionally finite, > 0 or >= 0."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise error(key, f"must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if (finite or positive or nonneg) and not math.isfinite(value):
        raise error(key, f"must be finite, got {short(value)}")
    if positive and value <= 0:
        raise error(key, f"must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise error(key, f"must be >= 0, got {value!r}")
    return value


def integer(key: str, value: Any, *, low: int = 0,
            error: type[ScenarioError] = ScenarioError) -> int:
    """``value`` as an int >= ``low`` (not a bool, not a float)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise error(key, f"must be an integer >= {low}, got {value!r}")
    return value


def flag(key: str, value: Any, *, error: type[ScenarioError] = ScenarioError) -> bool:
    """``value``, which must be true or false."""
    if not isinstance(value, bool):
        raise error(key, f"must be true or false, got {value!r}")
    return value


def text(key: str, value: Any, *, error: type[ScenarioError] = ScenarioError) -> str:
    """``value``, which must be a string."""
    if not isinstance(value, str):
        raise error(key, f"must be a string, got {value!r}")
    return value


NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def name(key: str, value: Any, *, error: type[ScenarioError] = ScenarioError) -> str:
    """A name that becomes part of file paths and of the MJCF: 1-64 letters, digits, ``.``,
    ``_`` or ``-``, starting with a letter or digit (no ``/``, quote or space to escape)."""
    value = text(key, value, error=error)
    if not NAME_RE.fullmatch(value):
        raise error(key, f"{value!r} is not a plain name; use 1-64 letters, digits, '.', '_' "
                    "or '-', starting with a letter or digit")
    return value


def point(key: str, value: Any, *, error: type[ScenarioError] = ScenarioError
          ) -> tuple[float, float]:
    """``[x, y]`` in metres."""
    if not isinstance(value, list) or len(value) != 2:
        raise error(key, f"must be a list [x, y] in metres, got {value!r}")
    return (number(f"{key}[0]", value[0], finite=True, error=error),
            number(f"{key}[1]", value[1], finite=True, error=error))


def table(key: str, value: Any, *, error: type[ScenarioError] = ScenarioError) -> dict:
    """``value``, which must be a TOML table."""
    if not isinstance(value, dict):
        raise error(key, f"must be a table [{key}], got {value!r}")
    return value


def known_keys(key: str, data: dict, allowed: Iterable[str], *, where: str = "",
               error: type[ScenarioError] = ScenarioError) -> None:
    """Refuse the first key of ``data`` (sorted) that is not in ``allowed``."""
    allowed = set(allowed)
    bad = sorted(set(data) - allowed)
    if bad:
        raise error(f"{key}.{bad[0]}" if key else bad[0],
                    f"unknown key{' in ' + where if where else ''}; allowed: "
                    f"{', '.join(sorted(allowed))}")
