"""The car's parts in plan view and their ground clearances: the 2.5-D collision rule.

An obstacle of height h collides with a part of the car whose ground clearance is at or below
h. The parts, as rectangles in the car frame (longitudinal from the rear axle, lateral from the
centre line, m): the rear overhang (rear bumper to rear axle), the body between the axles, the
front overhang (front axle to front bumper), each the car's full width, and the four tyres
(clearance 0: every obstacle touches them). Together the three body sections are the outline of
paper Eq. (2), so an obstacle at least as tall as every clearance (a wall, a parked car) is
checked against the whole outline, as before the rule.
"""

from __future__ import annotations

import functools

from parksuite.models import Vehicle

Rect = tuple[float, float, float, float]  # (lon0, lon1, lat0, lat1) in the car frame, m


def outline(vehicle: Vehicle) -> Rect:
    """The whole outline of paper Eq. (2)."""
    half = vehicle.width / 2.0
    return (-vehicle.rear_overhang, vehicle.wheelbase + vehicle.front_overhang, -half, half)


def tyres(vehicle: Vehicle) -> tuple[Rect, ...]:
    """The four tyres' footprints (wheel diameter long, tyre width wide) at the axles."""
    r, w, t = vehicle.wheel_radius, vehicle.wheel_width, vehicle.track_width / 2.0
    return tuple((axle - r, axle + r, side * t - w / 2, side * t + w / 2)
                 for axle in (0.0, vehicle.wheelbase) for side in (-1.0, 1.0))


@functools.lru_cache(maxsize=256)  # the per-step pose check asks for the same few
def parts_touching(vehicle: Vehicle, height_m: float) -> tuple[Rect, ...]:
    """The parts an obstacle of ``height_m`` (m) can touch: the whole outline where it is at
    least as tall as every clearance, otherwise the tyres and the sections it reaches."""
    v = vehicle
    cr, cb, cf = (v.rear_overhang_clearance_m, v.body_clearance_m,
                  v.front_overhang_clearance_m)
    if height_m >= max(cr, cb, cf):
        return (outline(v),)
    half = v.width / 2.0
    sections = [(-v.rear_overhang, 0.0, cr), (0.0, v.wheelbase, cb),
                (v.wheelbase, v.wheelbase + v.front_overhang, cf)]
    reached = [(a, b, -half, half) for a, b, c in sections if height_m >= c]
    return (*reached, *tyres(v))
