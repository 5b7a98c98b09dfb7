"""Curvature ramps at the joints of a segment's arcs: a continuous-curvature variant of a
piecewise-constant-curvature segment that keeps its geometry within millimetres.

A Reeds-Shepp word or a search path steps its curvature where two arcs meet; a car cannot step
its steering in motion, and a tracker that lags the step by the steering's travel time leaves
the path where the word was checked against the obstacles (measured in MuJoCo with MPC: 0.042 m
of lateral error at a full-lock to full-lock joint, paper car, 1 m/s). Each step of curvature
``dk`` at a joint becomes a linear ramp (a clothoid piece) centred on the joint, as long as the
car travels while its wheels turn through the step at the steering-rate limit, times
``RAMP_FACTOR``:

    length = RAMP_FACTOR * |atan(l k_b) - atan(l k_a)| / steer_rate * |v_ref|

clipped to the shorter neighbouring arc (a clipped ramp keeps a smaller step). A symmetric
ramp keeps the heading gained over the segment and moves the end by O(dk length^2 / 24); the
path keeps the raw segment's end poses exactly (below).

Cited: T. Fraichard and A. Scheuer, "From Reeds and Shepp's to continuous-curvature paths",
IEEE Trans. Robotics 20(6), 2004 (clothoid transitions between a word's arcs).

The poses are integrated from the segment's end backwards, so that it ends where the raw one
does; the start's miss is then spread along the segment by a smoothstep bend, so that it also
starts exactly at the raw start with the raw heading (the bend's size is returned; its effect
on curvature is O(6 offset / length^2), included in ``kappa``).
"""

from __future__ import annotations

import math

import numpy as np

from parksuite.models import Vehicle
from parksuite.planner.arcs import Arc, Pose, chain_end
from parksuite.planner.path import Path

RAMP_FACTOR = 1.2  # ramp length over the distance the steering needs at its rate limit


def ramp_lengths(arcs: list[Arc], vehicle: Vehicle, speed_m_s: float) -> list[float]:
    """The ramp length at each joint of ``arcs`` (m)."""
    out = []
    for a, b in zip(arcs, arcs[1:], strict=False):
        ddelta = abs(math.atan(vehicle.wheelbase * b.kappa)
                     - math.atan(vehicle.wheelbase * a.kappa))
        want = RAMP_FACTOR * ddelta / vehicle.max_steer_rate * abs(speed_m_s)
        out.append(min(want, a.length, b.length))
    return out


def ramped(start: Pose, arcs: list[Arc], vehicle: Vehicle, speed_m_s: float,
           ds: float = 0.01) -> tuple[Path, float]:
    """One segment's arcs (one direction) with ramped joints, sampled at about ``ds`` (m) in
    the order of travel, ending at the raw segment's end; and how far its start is from
    ``start`` (m)."""
    direction = arcs[0].direction
    total = sum(a.length for a in arcs)
    n = max(2, int(math.ceil(total / ds)) + 1)
    s = np.linspace(0.0, total, n)
    edges = np.cumsum([0.0, *(a.length for a in arcs)])
    kappa = np.array([a.kappa for a in arcs])[np.clip(
        np.searchsorted(edges, s, side="right") - 1, 0, len(arcs) - 1)].astype(float)
    for j, width in enumerate(ramp_lengths(arcs, vehicle, speed_m_s)):
        if width <= 0:
            continue
        s_j = edges[j + 1]
        k_a, k_b = arcs[j].kappa, arcs[j + 1].kappa
        inside = np.abs(s - s_j) < width / 2
        kappa[inside] = k_a + (k_b - k_a) * (s[inside] - (s_j - width / 2)) / width
    # integrate from the end backwards: heading and position by exact arcs between samples
    end = chain_end(start, arcs)
    x, y, yaw = (np.empty(n) for _ in range(3))
    x[-1], y[-1], yaw[-1] = end
    k_mid = 0.5 * (kappa[1:] + kappa[:-1])
    step = np.diff(s)
    for i in range(n - 2, -1, -1):
        sigma = -direction * step[i]  # driving back along the segment
        dth = k_mid[i] * sigma
        chord = sigma * (math.sin(dth / 2) / (dth / 2) if abs(dth) > 1e-12 else 1.0)
        mid = yaw[i + 1] + dth / 2
        x[i] = x[i + 1] + chord * math.cos(mid)
        y[i] = y[i + 1] + chord * math.sin(mid)
        yaw[i] = yaw[i + 1] + dth
    # the start misses ``start`` by e: bend the curve by -e w(s), w falling from 1 to 0 as a
    # smoothstep (zero slope at both ends), so both ends and both end headings are the raw
    # segment's; heading and curvature are those of the bent curve
    ex, ey = x[0] - start[0], y[0] - start[1]
    offset = math.hypot(ex, ey)
    u = s / total
    w = 1.0 - u * u * (3.0 - 2.0 * u)
    dw = -6.0 * u * (1.0 - u) / total  # dw/ds
    x, y = x - ex * w, y - ey * w
    # d(position)/ds along travel: direction * heading + the bend's slope
    tx = direction * np.cos(yaw) - ex * dw
    ty = direction * np.sin(yaw) - ey * dw
    yaw = np.unwrap(np.arctan2(direction * ty, direction * tx))
    yaw += round((float(yaw[-1]) - end[2]) / (2 * math.pi)) * -2 * math.pi
    kappa = direction * np.gradient(yaw, s)
    yaw += (start[2] - yaw[0]) * (1.0 - u) + (end[2] - yaw[-1]) * u  # integration drift, ~1e-6
    return Path(x=x, y=y, yaw=yaw, kappa=kappa, s=s), offset
