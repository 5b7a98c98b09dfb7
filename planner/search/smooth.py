"""Curvature-continuous variant of a search path: the paper's own quintic, one per segment.

A Hybrid A* path (:mod:`parksuite.planner.search.search`) is made of arcs and straights, so its
curvature jumps wherever two pieces meet and the tracker has to step its steering there. Each
segment (the path between two cusps, driven in one direction) is replaced by the quintic y(x) with
the segment's end poses and end curvatures as boundary conditions
(:class:`parksuite.planner.paper.approach.QuinticBC`, the curve family of the paper's Eq. (3) with
both ends' curvature free): the curvature is then a smooth function along the segment, and the
segment ends and starts as the raw one did, so the cusps and any steering at standstill are
unchanged.

Where one quintic breaks the curvature limit or comes too near an obstacle, the segment is
halved at the arc joint nearest its middle (the raw pose there, the mean of the two arcs'
curvatures) and each half gets its own quintic, C2 at the join, up to ``MAX_SPLITS`` halvings.
Each result is checked against the car's curvature limit and, with the search's margin, against
every obstacle. A segment of several arcs that fails at every depth gets its own arcs with
curvature ramps at their joints (:mod:`parksuite.planner.search.ramps`: the same geometry within
millimetres, continuous curvature), checked the same way; one that fails that too keeps its raw
shape, and the reason is returned.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from parksuite.models import Scenario
from parksuite.models.paper_numbers import length_scale
from parksuite.planner.arcs import Arc, Pose, chain_end, sample_arcs
from parksuite.planner.geometry.overlap import overlaps
from parksuite.planner.paper.approach import QuinticBC
from parksuite.planner.path import Path, sample_path
from parksuite.planner.search.ramps import ramped
from parksuite.planner.segments import Segment


def _slope_d2(yaw: float, kappa: float) -> tuple[float, float]:
    """y'(x) and y''(x) of a +x-facing curve at heading ``yaw`` with curvature ``kappa``."""
    d1 = math.tan(yaw)
    return d1, kappa * (1.0 + d1 * d1) ** 1.5


STEER_RATE_SHARE = 0.8  # of the car's steering-rate limit a smoothed segment may ask for
MAX_RAMP_BEND_M = 0.05  # largest start miss a ramped segment's bend may close (paper car), m
MAX_SPLITS = 3  # depth of the halving: a segment becomes at most 2**3 quintics


def _pieces(start: Pose, arcs: list[Arc]) -> list[tuple[float, Pose, float]]:
    """(arc length from the segment start m, pose, curvature 1/m) at the segment's start, at
    each joint between two arcs (the mean of their curvatures) and at its end."""
    out = [(0.0, start, arcs[0].kappa)]
    pose, s = start, 0.0
    for k, a in enumerate(arcs):
        pose, s = chain_end(pose, [a]), s + a.length
        nxt = arcs[k + 1].kappa if k + 1 < len(arcs) else a.kappa
        out.append((s, pose, 0.5 * (a.kappa + nxt) if k + 1 < len(arcs) else a.kappa))
    return out


def _knots(start: Pose, arcs: list[Arc], depth: int) -> list[tuple[Pose, float]]:
    """Break points of a piecewise quintic at halving ``depth``: the joint nearest each
    halving point of the arc length (or the raw pose there, inside an arc)."""
    total = sum(a.length for a in arcs)
    joints = _pieces(start, arcs)
    targets = [total * i / 2 ** depth for i in range(2 ** depth + 1)]
    knots: list[tuple[Pose, float]] = []
    for t in targets:
        s_j, pose_j, k_j = min(joints, key=lambda j: abs(j[0] - t))
        if abs(s_j - t) > 0.25 * total / 2 ** depth:  # no joint near: the raw pose inside an arc
            acc, pose = 0.0, start
            for a in arcs:
                if acc + a.length >= t:
                    pose_j = chain_end(pose, [Arc(a.direction, a.kappa, t - acc)])
                    k_j = a.kappa
                    break
                acc, pose = acc + a.length, chain_end(pose, [a])
        if not knots or abs(pose_j[0] - knots[-1][0][0]) > 1e-6:
            knots.append((pose_j, k_j))
    return knots


def _quintics(knots: list[tuple[Pose, float]], ds: float) -> Path:
    """The C2 chain of quintics through ``knots``, resampled at one uniform arc-length step."""
    parts = []
    for (pa, ka), (pb, kb) in itertools.pairwise(knots):
        curve = QuinticBC.fit(pa[0], (pa[1], *_slope_d2(pa[2], ka)),
                              pb[0], (pb[1], *_slope_d2(pb[2], kb)))
        parts.append(sample_path(curve, pa[0], pb[0], ds=ds / 4))
    s_all, offset = [], 0.0
    for k, p in enumerate(parts):
        s_all.append(p.s[(1 if k else 0):] + offset)
        offset += p.length
    s_cat = np.concatenate(s_all)
    cat = {f: np.concatenate([getattr(p, f)[(1 if k else 0):] for k, p in enumerate(parts)])
           for f in ("x", "y", "yaw", "kappa")}
    n = max(2, int(math.ceil(offset / ds)) + 1)
    s = np.linspace(0.0, offset, n)
    return Path(**{f: np.interp(s, s_cat, v) for f, v in cat.items()}, s=s)


def steer_rate_needed(path: Path, scenario: Scenario) -> float:
    """The steering rate (rad/s) that following ``path`` at the scenario's reference speed
    takes: max |d atan(l kappa) / ds| |v_ref|."""
    if len(path) < 2:
        return 0.0
    delta = np.arctan(scenario.vehicle.wheelbase * path.kappa)
    return float(np.abs(np.diff(delta) / np.maximum(np.diff(path.s), 1e-12)).max()
                 * abs(scenario.speed))


def _refusal(path: Path, scenario: Scenario, kappa_limit: float, margin: float) -> str | None:
    """Why a smoothed segment cannot replace the raw one (cheapest check first), or None: its
    curvature over the limit, its steering faster than ``STEER_RATE_SHARE`` of the car's rate,
    or a pose within ``margin`` of an obstacle."""
    k = float(np.abs(path.kappa).max())
    if k > kappa_limit:
        return f"|kappa| {k:.4f} 1/m exceeds {kappa_limit:.4f} 1/m"
    rate = steer_rate_needed(path, scenario)
    if rate > STEER_RATE_SHARE * scenario.vehicle.max_steer_rate:
        return f"its steering would turn at {rate:.2f} rad/s at the reference speed"
    hit = overlaps(scenario.vehicle, scenario.obstacles(), path.x, path.y, path.yaw, margin)
    if hit.any():
        return f"within {margin:.3f} m of an obstacle at x = {path.x[int(np.argmax(hit))]:.2f} m"
    return None


MAX_FRAME_TURN_RAD = math.radians(80.0)  # heading off a quintic's x axis it may take, rad


def _frame_heading(raw: Path) -> float | None:
    """The heading of the x axis a segment's quintic y(x) is fitted along, rad: the frame's
    own (0) where the car's heading stays within ``MAX_FRAME_TURN_RAD`` of it (every slot of
    the canonical frame, and so the paper's own curves), else the mean of the segment's end
    headings (a scene's legs run any way: TPCAP case 19 drives 70 m through a car park);
    None where the heading strays too far from that too."""
    for theta in (0.0, math.atan2(math.sin(raw.yaw[0]) + math.sin(raw.yaw[-1]),
                                  math.cos(raw.yaw[0]) + math.cos(raw.yaw[-1]))):
        off = np.abs((raw.yaw - theta + math.pi) % (2.0 * math.pi) - math.pi)
        if float(off.max()) <= MAX_FRAME_TURN_RAD:
            return theta
    return None


def _turned(path: Path, origin: Pose, theta: float) -> Path:
    """``path``, given in a frame at ``origin``'s point turned by ``theta`` (rad), in the
    scene's frame."""
    c, s = math.cos(theta), math.sin(theta)
    return Path(x=origin[0] + c * path.x - s * path.y, y=origin[1] + s * path.x + c * path.y,
                yaw=path.yaw + theta, kappa=path.kappa, s=path.s)


def smooth_segment(start: Pose, arcs: list[Arc], scenario: Scenario, kappa_limit: float,
                   margin: float, ds: float = 0.01) -> tuple[Path, str]:
    """One raw segment as a C2 chain of quintics (one, else halved up to ``MAX_SPLITS``
    times), or the raw samples; and what was used (``quintic xN`` or ``raw: <why>``)."""
    raw = sample_arcs(start, arcs, ds)
    theta = _frame_heading(raw)
    # the segment in a frame turned by theta about its start (the scene's own where theta = 0)
    local = start if not theta else (0.0, 0.0, start[2] - theta)
    end = chain_end(local, arcs)
    if theta is None:
        why = f"its heading turns more than {math.degrees(MAX_FRAME_TURN_RAD):.0f} deg " \
              "from its mean: no y(x) quintic"
    elif abs(end[0]) < 1e-6:
        return raw, "raw: the segment has no extent along the lane"
    else:
        why = ""
        for depth in range(MAX_SPLITS + 1):
            knots = _knots(local, arcs, depth)
            path = _quintics(knots, ds)
            path = _turned(path, start, theta) if theta else path
            why = _refusal(path, scenario, kappa_limit, margin) or ""
            if not why:
                return path, f"quintic x{len(knots) - 1}"
    if len(arcs) > 1:  # the arcs themselves with curvature ramps at their joints
        path, bend = ramped(start, arcs, scenario.vehicle, scenario.speed, ds)
        if bend > MAX_RAMP_BEND_M * length_scale(scenario.vehicle.length):
            why += f"; ramped, its start {1000 * bend:.1f} mm off before the bend"
        elif refused := _refusal(path, scenario, kappa_limit, margin):
            why += f"; ramped, {refused}"
        else:
            return path, f"ramps x{len(arcs) - 1} (bent {1000 * bend:.1f} mm)"
    return raw, f"raw: with {2 ** MAX_SPLITS} quintics, {why}"


STOP_STEER_STEP_RAD = 0.2  # a joint's steering step above which a raw run stops there, rad


def _split_at_steps(arcs: list[Arc], wheelbase: float) -> list[list[Arc]]:
    """``arcs`` cut at every joint whose steering step exceeds ``STOP_STEER_STEP_RAD``."""
    out = [[arcs[0]]]
    for a, b in itertools.pairwise(arcs):
        step = abs(math.atan(wheelbase * b.kappa) - math.atan(wheelbase * a.kappa))
        if step > STOP_STEER_STEP_RAD:
            out.append([b])
        else:
            out[-1].append(b)
    return out


def smooth(start: Pose, runs: list[list[Arc]], scenario: Scenario, kappa_limit: float,
           margin: float, ds: float = 0.01) -> tuple[tuple[Segment, ...], tuple[str, ...]]:
    """Every segment smoothed where it can be: (segments, what each one used). A run that
    stays raw is cut where its steering steps by more than ``STOP_STEER_STEP_RAD``: the car
    stops there and steers at standstill, as at a cusp, in the same gear (a stop is not a gear
    change), and each part is smoothed on its own."""
    segs, used, pose = [], [], start
    for arcs in runs:
        path, how = smooth_segment(pose, arcs, scenario, kappa_limit, margin, ds)
        parts = _split_at_steps(arcs, scenario.vehicle.wheelbase) if how.startswith("raw") \
            else [arcs]
        if len(parts) == 1:
            segs.append(Segment(arcs[0].direction, path))
            used.append(how)
        else:
            for part in parts:
                path, how = smooth_segment(pose, part, scenario, kappa_limit, margin, ds)
                segs.append(Segment(part[0].direction, path))
                used.append(f"{how}; stop-and-steer part")
                pose = chain_end(pose, part)
            continue
        pose = chain_end(pose, arcs)
    return tuple(segs), tuple(used)
