"""Analytic limit states shaped like a parking run's margin, with known failure probability.

Over most of the space the margin is a constant, :data:`PLATEAU_M` (another criterion binds);
near the failure boundary it falls to :data:`EDGE_M` (a few centimetres) over one standard
deviation, and at the boundary it jumps to :data:`DEPTH_M` below zero (a deep collision). The
shapes, each at p from 1e-3 to 1e-6:

- ``jump-1d``: no ramp, the plateau then the jump (a pass/fail indicator), u1 >= beta fails;
- ``ramp-1d``: the plateau, the ramp, the jump, in one dimension;
- ``ramp-2d``: the same along (u1 + u2) / sqrt 2;
- ``series-2d``: two such modes, u1 >= beta or u2 >= beta, p = 1 - (1 - Phi(-beta))^2;
- ``nearly-flat-2d``: ``ramp-2d``'s shape along u1, with the plateau varying by 2 mm per
  standard deviation along u2 (the other criterion's slack moves a little with the inputs);
- ``other-binds-2d``: the same, varying by 5 cm per standard deviation (the other criterion
  moves a lot, in a direction the failure does not lie in).

The last two add the plateau's own failure, u2 <= -PLATEAU_M / slope (-150 and -6 standard
deviations: below 1e-9, under 0.1 % of p here).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

PLATEAU_M = 0.30  # the margin where another criterion binds, m
EDGE_M = 0.03  # the margin just before the boundary, m
DEPTH_M = 0.50  # how deep the failure is, m
RAMP_SD = 1.0  # the ramp's width, standard deviations
PROBABILITIES = (1e-3, 1e-4, 1e-5, 1e-6)
SHAPES = ("jump-1d", "ramp-1d", "ramp-2d", "series-2d", "nearly-flat-2d", "other-binds-2d")
FLAT = SHAPES[:4]  # flat plateaus: ties
SLOPES_M = {"nearly-flat-2d": 0.002, "other-binds-2d": 0.05}  # the plateau's slope, m per sd


def ramp_jump(t: np.ndarray, beta: float, width: float) -> np.ndarray:
    """The margin along ``t``: the plateau, falling to the edge over ``width`` below
    ``beta``, then -DEPTH_M from ``beta`` on."""
    if width > 0:
        m = np.minimum(PLATEAU_M, EDGE_M + (PLATEAU_M - EDGE_M) * (beta - t) / width)
    else:
        m = np.full_like(t, PLATEAU_M)
    return np.where(t >= beta, -DEPTH_M, m)


def case(shape: str, p: float):
    """``(dim, g)`` of a shape at failure probability ``p``."""
    if shape == "series-2d":
        beta = float(stats.norm.isf(1 - math.sqrt(1 - p)))
        return 2, lambda u: np.minimum(ramp_jump(u[:, 0], beta, RAMP_SD),
                                       ramp_jump(u[:, 1], beta, RAMP_SD))
    beta = float(stats.norm.isf(p))
    if shape == "jump-1d":
        return 1, lambda u: ramp_jump(u[:, 0], beta, 0.0)
    if shape == "ramp-1d":
        return 1, lambda u: ramp_jump(u[:, 0], beta, RAMP_SD)
    if shape == "ramp-2d":
        return 2, lambda u: ramp_jump(u.sum(axis=1) / math.sqrt(2), beta, RAMP_SD)
    slope = SLOPES_M[shape]
    return 2, lambda u: np.minimum(PLATEAU_M + slope * u[:, 1],
                                   ramp_jump(u[:, 0], beta, RAMP_SD))
