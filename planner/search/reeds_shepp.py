"""Reeds-Shepp shortest paths (Reeds and Shepp, "Optimal paths for a car that goes both
forwards and backwards", Pacific J. Math. 145(2), 1990), from the ``rsplan`` package.

:func:`shortest` asks ``rsplan`` for the shortest word between two poses at a turning radius and
returns it as :class:`parksuite.planner.arcs.Arc` pieces, integrated by this project's own exact arc
formula; a word whose end misses the goal by more than ``END_TOL_M`` / ``END_TOL_RAD`` (a library
fault) is refused, so a shot is either exact or absent.
"""

from __future__ import annotations

import math

from rsplan import planner as rs

from parksuite.planner.arcs import Arc, Pose, chain_end, merge

END_TOL_M = 1e-3  # end position mismatch refused, m
END_TOL_RAD = 1e-3  # end heading mismatch refused, rad
_KAPPA_SIGN = {"left": 1.0, "right": -1.0, "straight": 0.0}


def _arcs_of(path, start: Pose, goal: Pose, radius: float) -> list[Arc] | None:
    """One ``rsplan`` word as pieces, None if its end misses ``goal`` (a library fault)."""
    arcs = merge([Arc(int(seg.direction), _KAPPA_SIGN[seg.type] / radius, abs(float(seg.length)))
                  for seg in path.segments])
    x, y, yaw = chain_end(start, arcs)
    dyaw = (yaw - goal[2] + math.pi) % (2 * math.pi) - math.pi
    if math.hypot(x - goal[0], y - goal[1]) > END_TOL_M or abs(dyaw) > END_TOL_RAD:
        return None
    return arcs


def shortest(start: Pose, goal: Pose, radius: float) -> list[Arc] | None:
    """The shortest Reeds-Shepp path from ``start`` to ``goal`` with turning radius ``radius``
    (m), or None if the library gives none that reaches the goal."""
    try:
        path = rs.path(tuple(map(float, start)), tuple(map(float, goal)), float(radius), 0.0,
                       0.1, length_tolerance=0.0)
    except (IndexError, ValueError, ZeroDivisionError):  # no word found
        return None
    return _arcs_of(path, start, goal, radius)


def words(start: Pose, goal: Pose, radius: float) -> list[list[Arc]]:
    """Every Reeds-Shepp word from ``start`` to ``goal`` at ``radius`` (m) that reaches it,
    shortest first (the library's candidate set, before it picks one): where the shortest
    collides, a longer word may not."""
    try:
        found = rs._solve_path(tuple(map(float, start)), tuple(map(float, goal)),  # noqa: SLF001
                               float(radius), 10.0 * radius)
    except (IndexError, ValueError, ZeroDivisionError):
        return []
    out = [a for a in (_arcs_of(p, start, goal, radius) for p in found) if a]
    return sorted(out, key=length)


def length(arcs: list[Arc]) -> float:
    return sum(a.length for a in arcs)
