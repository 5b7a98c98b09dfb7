"""Bad input, said in one line: :class:`ScenarioError` (the field and the fix), numbers in
messages at a readable length, and headings checked and wrapped before anything plans."""

from __future__ import annotations

import math


class ScenarioError(ValueError):
    """Bad scenario input. ``str(err)`` is one line naming the field and the fix."""

    def __init__(self, field_name: str, message: str) -> None:
        self.field = field_name
        super().__init__(f"{field_name}: {message}")


MAX_HEADING_RAD = 1e9  # |heading| beyond this carries no digits of an angle (float spacing)


def short(value: float) -> str:
    """``value`` for a message: at most 6 significant digits (1e+300, not 301 of them)."""
    return f"{value:.6g}"


def heading(key: str, value: object, *, error: type[ScenarioError] = ScenarioError) -> float:
    """``value`` as a heading in rad, wrapped into [-pi, pi) where it lies outside [-pi, pi]
    (headings 2 pi k apart are the same heading and plan alike)."""
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value):
        raise error(key, f"must be a finite number in rad, got {value!r}")
    value = float(value)
    if abs(value) > MAX_HEADING_RAD:
        raise error(key, f"must be a heading within +-{short(MAX_HEADING_RAD)} rad, got "
                    f"{short(value)}")
    if abs(value) > math.pi:
        value = (value + math.pi) % (2.0 * math.pi) - math.pi
    return value
