"""The 2.5-D rule: an obstacle lower than a part's ground clearance does not touch that part.
A bumper over a 0.15 m kerb is clear, a tyre on it is a collision, a wall collides with every
part: in the footprint checks (vectorised, per pose, the search's overlap test) and in MuJoCo
alike."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from parksuite.models import Obstacle, ObstacleKind, get_scenario
from parksuite.planner import plan
from parksuite.planner.geometry.footprint import clearance, pose_clearance
from parksuite.planner.geometry.overlap import overlaps
from parksuite.sim.physics.mujoco_plant import MujocoPlant

CAR = get_scenario("paper").vehicle  # bumpers 0.20 / 0.25 m, body 0.14 m, tyres r 0.31 m
KERB_H = 0.15  # m


def _strip(x0: float, x1: float, height: float, kind=ObstacleKind.KERB) -> Obstacle:
    """A strip across the car's path at y in [10, 14] m."""
    return Obstacle("strip", ((x0, 10.0), (x1, 10.0), (x1, 14.0), (x0, 14.0)), height, kind)


def _checks(ob: Obstacle, x: float) -> tuple[float, float, bool]:
    """The car at (x, 12, 0): vectorised clearance, per-pose clearance, overlap."""
    c = clearance(CAR, [ob], np.array([x]), np.array([12.0]), np.array([0.0]))
    p, _ = pose_clearance(CAR, [ob], x, 12.0, 0.0)
    o = bool(overlaps(CAR, [ob], np.array([x]), np.array([12.0]), np.array([0.0]))[0])
    return c.min_clearance_m, p, o


@pytest.mark.parametrize("x, clear", [
    (7.5, True),   # the strip [6.7, 6.9] under the rear overhang (bumper at 6.55), tyres ahead
    (7.1, False),  # the rear tyres (x 6.79-7.41) on the strip
])
def test_the_rear_bumper_passes_over_a_low_kerb_the_tyres_do_not(x, clear):
    kerb = _strip(6.7, 6.9, KERB_H)
    vec, one, hit = _checks(kerb, x)
    assert vec == pytest.approx(one, abs=1e-9)
    assert (vec > 0) is clear and hit is not clear


def test_a_wall_of_the_same_footprint_collides_with_the_bumper():
    wall = _strip(6.7, 6.9, 2.0, ObstacleKind.WALL)
    vec, one, hit = _checks(wall, 7.5)
    assert vec < 0 and one < 0 and hit
    # the strip lies wholly under the bumper (6.55 m): the smallest separating-axis overlap is
    # the strip's own width along x, 0.2 m
    assert vec == pytest.approx(-0.2, abs=1e-9)


def test_the_kerb_rule_is_the_clearance_not_the_kind():
    # a block as low as the kerb is passed over too; a kerb taller than the rear bumper is not
    assert _checks(_strip(6.7, 6.9, KERB_H, ObstacleKind.OBSTACLE), 7.5)[0] > 0
    assert _checks(_strip(6.7, 6.9, 0.26), 7.5)[0] < 0


@pytest.mark.mujoco
def test_in_mujoco_the_bumper_passes_over_and_a_tyre_meets_the_kerb():
    """Reversing straight onto a 0.15 m strip: no contact while the rear overhang is over it,
    then the first contact is a rear tyre's."""
    sc = get_scenario("paper")
    sc = dataclasses.replace(sc, extra_obstacles=(_strip(6.5, 6.8, KERB_H),))
    plant = MujocoPlant(sc, plan(get_scenario("paper")), (8.0, 12.0, 0.0))
    over_seen = False
    for _ in range(200):
        plant.clearance()  # as the loop does: arms the per-step contact latch near obstacles
        plant.advance(0.0, -0.15, 0.0, 0.05)
        plant.fault()
        x = plant.observe().x
        if x - CAR.rear_overhang < 6.5 and x - CAR.wheel_radius > 6.8:
            over_seen = True
            assert plant.collision is None, plant.collision  # bumper over the strip
        if plant.collision is not None:
            break
    assert over_seen
    assert plant.collision is not None and plant.collision[0] in ("tyre_rl", "tyre_rr")
    assert plant.collision[1] == "strip"
    g = mujoco.mj_name2id(plant.m, mujoco.mjtObj.mjOBJ_GEOM, "strip")
    assert plant.m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH  # a polygon, extruded
