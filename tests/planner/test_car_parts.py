"""The 2.5-D rule at its boundaries (planner/geometry/car_parts.py): an obstacle of height h
touches every part whose ground clearance is at or below h, the whole outline once h reaches
the highest clearance, and always the four tyres. Heights are put exactly at, just below and
between the clearances, where a mutant of a comparison or of the max would show."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parksuite.models import Box, Vehicle
from parksuite.planner.geometry.car_parts import outline, parts_touching, tyres
from parksuite.planner.geometry.overlap import overlaps

# clearances all different, so that each section is told apart: rear 0.25, body 0.14, front 0.20
CAR = Vehicle()
EPS = 1e-9


def _sections(v: Vehicle, parts) -> set[str]:
    """Which body sections ``parts`` holds (by their longitudinal extent), or {"outline"}."""
    names = {(-v.rear_overhang, 0.0): "rear", (0.0, v.wheelbase): "body",
             (v.wheelbase, v.wheelbase + v.front_overhang): "front"}
    out = set()
    for p in parts:
        if p == outline(v):
            out.add("outline")
        elif p not in tyres(v):
            out.add(names[p[:2]])
    return out


@pytest.mark.parametrize(("height", "expected"), [
    (0.0, set()),
    (0.14 - EPS, set()),  # just below the body's clearance: the tyres alone
    (0.14, {"body"}),  # at a clearance: touched ("at or below h")
    (0.17, {"body"}),  # between the body's and the front's
    (0.20, {"body", "front"}),
    (0.22, {"body", "front"}),  # between a section's clearance and the highest
    (0.25 - EPS, {"body", "front"}),
    (0.25, {"outline"}),  # the highest clearance: the whole outline
    (2.0, {"outline"}),
])
def test_the_parts_an_obstacle_touches_at_each_boundary(height, expected):
    assert CAR.rear_overhang_clearance_m == 0.25 and CAR.body_clearance_m == 0.14 \
        and CAR.front_overhang_clearance_m == 0.20
    parts = parts_touching(CAR, height)
    assert _sections(CAR, parts) == expected
    if "outline" not in expected:  # below the highest clearance the tyres are always there
        assert set(tyres(CAR)) <= set(parts)
    else:
        assert parts == (outline(CAR),)


def test_the_outline_threshold_is_the_highest_clearance_whichever_section_has_it():
    """With the body highest (0.30), an obstacle of 0.27 reaches the two overhangs but not
    the body, and only 0.30 makes it the whole outline: the threshold follows the max."""
    v = dataclasses.replace(CAR, rear_overhang_clearance_m=0.2,
                            front_overhang_clearance_m=0.26, body_clearance_m=0.30)
    assert _sections(v, parts_touching(v, 0.27)) == {"rear", "front"}
    assert _sections(v, parts_touching(v, 0.30 - EPS)) == {"rear", "front"}
    assert parts_touching(v, 0.30) == (outline(v),)
    assert _sections(v, parts_touching(v, 0.2)) == {"rear"}


def _post(x: float, y: float, height: float) -> Box:
    return Box("post", x - 0.05, x + 0.05, y - 0.05, y + 0.05, height)


@pytest.mark.parametrize(("lon", "clearance_of"), [
    (-0.5, "rear_overhang_clearance_m"), (1.3, "body_clearance_m"),
    (3.0, "front_overhang_clearance_m")])
def test_a_post_under_a_section_is_hit_exactly_from_that_sections_clearance(lon, clearance_of):
    """A small post under one section, off the tyres' lines: the overlap test hits it at the
    section's clearance and misses it just below, as the rule says."""
    c = getattr(CAR, clearance_of)
    zero = np.zeros(1)
    for height, hit in ((c - 1e-6, False), (c, True)):
        b = _post(lon, 0.0, height)
        assert bool(overlaps(CAR, (b,), zero, zero, zero, 0.0)[0]) is hit, (lon, height)


def test_the_outline_and_the_tyres_by_hand():
    """The paper car's rectangles from its table (not from the functions under test): outline
    l_r 0.95 behind the rear axle to l + l_f = 3.35 m ahead, +-W/2 = 0.82 m; tyres 2 r = 0.62
    m long about each axle, 0.205 m wide about +-t/2, t = W - w = 1.435 m."""
    assert outline(CAR) == pytest.approx((-0.95, 3.35, -0.82, 0.82))
    half_t, half_w = 1.435 / 2, 0.205 / 2
    want = [(axle - 0.31, axle + 0.31, side * half_t - half_w, side * half_t + half_w)
            for axle in (0.0, 2.6) for side in (-1.0, 1.0)]
    got = tyres(CAR)
    assert len(got) == 4
    for g, w in zip(got, want, strict=True):
        assert g == pytest.approx(w)


@pytest.mark.parametrize(("lon", "lat", "hit"), [
    (0.0, 1.435 / 2, True),  # under the rear left tyre's centre
    (2.6, -1.435 / 2, True),  # under the front right tyre
    (0.0, 1.435 / 2 - 0.1025 - 0.06, False),  # just inside the tyre's inner edge: no tyre
    (0.31 + 0.06, 1.435 / 2, False),  # just ahead of the rear tyre
])
def test_a_low_post_touches_the_tyres_alone(lon, lat, hit):
    """A 1 cm post (below every body clearance) collides only where a tyre stands; the post
    is 0.1 m wide, so 0.06 m from its centre to a tyre's edge clears it by 0.01 m."""
    zero = np.zeros(1)
    b = _post(lon, lat, 0.01)
    assert bool(overlaps(CAR, (b,), zero, zero, zero, 0.0)[0]) is hit
