"""A test plant: the kinematic plant in an empty world (nothing to touch, no faults, no extra
series), for the loop's own tests (test_cusps.py, test_batch.py), which subclass its advance
and observe."""

from __future__ import annotations

from parksuite.control import Observation
from parksuite.models import Vehicle
from parksuite.sim.kinematic import KinematicPlant

CLEAR_M = 10.0  # the clearance the empty world reads, m


class EmptyWorldPlant:
    """:class:`parksuite.sim.kinematic.KinematicPlant` of ``car`` from ``start`` (x, y in m;
    yaw in rad) with the loop's plant interface and an obstacle ``CLEAR_M`` away."""

    extra_keys: tuple[str, ...] = ()

    def __init__(self, car: Vehicle, start) -> None:
        self.p = KinematicPlant(car, start)
        self.step_s = self.p.dt

    def swept(self):
        return CLEAR_M, False

    def observe(self) -> Observation:
        s = self.p.state
        return Observation(s.t, s.x, s.y, s.yaw, s.v, s.steer)

    def advance(self, steer_cmd, drive, brake, duration):
        self.p.advance(steer_cmd, drive, brake, duration)

    def clearance(self):
        return CLEAR_M, "nothing"

    def fault(self):
        return None

    def extra(self):
        return ()
