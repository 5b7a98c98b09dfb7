"""The reference path handed to trackers: the planned curve sampled by arc length.

Samples run in the direction of travel, from the start P1 to the goal P2; ``s`` is the distance
travelled (m, from 0). The car reverses with yaw = atan(h'(x)) (it faces +x); the curvature
``kappa`` is that of y(x), so the reference front-wheel angle is delta_ref = atan(l kappa).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parksuite.planner.paper.curves import Hybrid, curvature


@dataclass(frozen=True)
class Path:
    """Arc-length samples of a planned path (arrays of equal length)."""

    x: np.ndarray  # m
    y: np.ndarray  # m
    yaw: np.ndarray  # rad
    kappa: np.ndarray  # 1/m, curvature of y(x)
    s: np.ndarray  # m, distance travelled from the start

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def __len__(self) -> int:
        return self.s.size


def sample_path(curve: Hybrid, x_start: float, x_goal: float, ds: float = 0.01) -> Path:
    """Sample ``curve`` from ``x_start`` to ``x_goal`` at arc-length step ``ds`` (m)."""
    n_fine = max(2000, int(abs(x_start - x_goal) / ds) * 8)
    xf = np.linspace(x_start, x_goal, n_fine)
    _, d1, _ = curve.derivs(xf)
    speed = np.sqrt(1.0 + d1 * d1)  # |d(arc)/dx|
    sf = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.abs(np.diff(xf)))])
    n = max(2, int(np.ceil(sf[-1] / ds)) + 1)
    s = np.linspace(0.0, sf[-1], n)
    x = np.interp(s, sf, xf)
    y, d1, d2 = curve.derivs(x)
    return Path(x=x, y=y, yaw=np.arctan(d1), kappa=curvature(d1, d2), s=s)
