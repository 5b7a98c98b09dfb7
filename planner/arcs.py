"""Constant-curvature pieces of a path (arcs and straights) and their exact integration.

A piece is driven in one direction (+1 forward, -1 reverse) over ``length`` m with curvature
``kappa`` = tan(delta) / l (1/m): the yaw changes by ``kappa`` per metre of *signed* travel, so
the same steering turns the car the same way whichever the direction (the convention of
:mod:`parksuite.planner.path`). Poses are (x m, y m, yaw rad) of the rear-axle centre.

Integration is exact: over a signed distance sigma the yaw turns by dtheta = kappa sigma and the
car moves along the chord 2 sin(dtheta / 2) / kappa = sigma sinc(dtheta / 2) at the mean heading
yaw + dtheta / 2, which is also well conditioned on a straight (kappa = 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parksuite.planner.path import Path

Pose = tuple[float, float, float]


@dataclass(frozen=True)
class Arc:
    """One constant-curvature piece."""

    direction: int  # +1 forward, -1 reverse
    kappa: float  # 1/m
    length: float  # m, > 0


def arc_end(pose: Pose, arc: Arc) -> Pose:
    """The pose after driving ``arc`` from ``pose``."""
    x, y, yaw = pose
    sigma = arc.direction * arc.length
    dth = arc.kappa * sigma
    half = 0.5 * dth
    chord = sigma * (math.sin(half) / half if abs(half) > 1e-12 else 1.0)
    mid = yaw + half
    return (x + chord * math.cos(mid), y + chord * math.sin(mid), yaw + dth)


def arc_poses(pose: Pose, arc: Arc, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses at distances ``s`` (m, 0 <= s <= length) along ``arc`` from ``pose``."""
    x, y, yaw = pose
    sigma = arc.direction * np.asarray(s, dtype=float)
    dth = arc.kappa * sigma
    chord = sigma * np.sinc(dth / (2.0 * np.pi))  # numpy's sinc is sin(pi u) / (pi u)
    mid = yaw + 0.5 * dth
    return x + chord * np.cos(mid), y + chord * np.sin(mid), yaw + dth


def chain_end(pose: Pose, arcs: Sequence[Arc]) -> Pose:
    for a in arcs:
        pose = arc_end(pose, a)
    return pose


def reverse_arcs(arcs: Sequence[Arc]) -> list[Arc]:
    """The same path driven backwards, from its end to its start: the pieces in reverse order,
    each in the other direction, with the same curvature (yaw per signed metre)."""
    return [Arc(-a.direction, a.kappa, a.length) for a in reversed(arcs)]


def merge(arcs: Sequence[Arc], tol: float = 1e-12) -> list[Arc]:
    """Join consecutive pieces of the same direction and curvature; drop empty ones."""
    out: list[Arc] = []
    for a in arcs:
        if a.length <= tol:
            continue
        if out and out[-1].direction == a.direction and abs(out[-1].kappa - a.kappa) <= tol:
            out[-1] = Arc(a.direction, a.kappa, out[-1].length + a.length)
        else:
            out.append(a)
    return out


def cusp_runs(arcs: Sequence[Arc], direction0: int = 0, length0: float = 0.0) -> list[float]:
    """Lengths (m) of the one-direction runs that end at a cusp when ``arcs`` follow a run of
    ``direction0`` (0: none) already ``length0`` long: that run's, if the arcs turn back, and
    every inner one (the last run, which ends where the arcs do, is not among them)."""
    runs, cur_d, cur = [], direction0, length0
    for a in arcs:
        if a.direction != cur_d and cur_d != 0:
            runs.append(cur)
            cur = 0.0
        cur_d = a.direction
        cur += a.length
    return runs


def split_by_direction(arcs: Sequence[Arc]) -> list[list[Arc]]:
    """The pieces grouped into runs of one direction (the segments between cusps)."""
    runs: list[list[Arc]] = []
    for a in merge(arcs):
        if runs and runs[-1][0].direction == a.direction:
            runs[-1].append(a)
        else:
            runs.append([a])
    return runs


def sample_arcs(pose: Pose, arcs: Sequence[Arc], ds: float = 0.01) -> Path:
    """Samples of one run of pieces (one direction) at a uniform arc-length step close to
    ``ds`` (m), in the order of travel; ``kappa`` is each sample's piece curvature (at a joint,
    the piece that starts there)."""
    total = sum(a.length for a in arcs)
    n = max(2, int(math.ceil(total / ds)) + 1)
    s = np.linspace(0.0, total, n)
    x, y, yaw, kappa = (np.empty(n) for _ in range(4))
    start, p = 0.0, pose
    for k, a in enumerate(arcs):
        end = start + a.length
        last = k == len(arcs) - 1
        mask = (s >= start) & ((s <= end) if last else (s < end))
        xs, ys, ths = arc_poses(p, a, s[mask] - start)
        x[mask], y[mask], yaw[mask], kappa[mask] = xs, ys, ths, a.kappa
        p, start = arc_end(p, a), end
    return Path(x=x, y=y, yaw=yaw, kappa=kappa, s=s)
