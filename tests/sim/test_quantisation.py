"""The devkit's bus resolutions: steering commands and steering and speed reports rounded to
their steps; the sensor subtracts this car's own (drawn) steering offset; and a profile's
sources isolated one group at a time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.control import Observation
from parksuite.models import get_scenario
from parksuite.sim.errors.actuators import Actuators, quantise
from parksuite.sim.errors.profiles import (
    Actuation,
    ErrorProfile,
    Localisation,
    Odometry,
    load_profile,
)
from parksuite.sim.errors.sensors import Sensing

DEG = math.pi / 180.0  # rad per degree


class _Plant:
    step_s = 0.002  # s

    def __init__(self) -> None:
        self.steers: list[float] = []

    def advance(self, steer, drive, brake, duration):
        self.steers.append(steer)


@pytest.mark.parametrize("value, step, expected", [
    (0.3 * DEG, DEG, 0.0), (0.6 * DEG, DEG, DEG), (-1.4 * DEG, DEG, -DEG),
    (0.123, 0.0, 0.123), (0.0104, 0.001, 0.010)])
def test_quantise_rounds_to_the_nearest_step(value, step, expected):
    assert quantise(value, step) == pytest.approx(expected, abs=1e-15)


def test_the_steering_command_reaches_the_wheels_in_whole_steps():
    plant = _Plant()
    act = Actuators(plant, Actuation(steer_command_step_rad=DEG))
    for k, cmd in enumerate((0.4 * DEG, 0.6 * DEG, 2.49 * DEG, -0.51 * DEG)):
        act.apply(0.05 * k, cmd, 0.0, 0.0, 0.05)
    assert plant.steers == pytest.approx([0.0, DEG, 2 * DEG, -DEG], abs=1e-15)


def _sensing(odometry: Odometry, actuation: Actuation | None = None) -> Sensing:
    prof = ErrorProfile(localisation=Localisation(position_sigma_m=0.01), odometry=odometry,
                        actuation=Actuation(steer_offset_rad=0.01, per_seed=True))
    return Sensing(prof, np.random.default_rng(0), vehicle=get_scenario("paper").vehicle,
                   dt=0.05, actuation=actuation)


def test_the_reports_are_rounded_and_the_offset_is_this_cars():
    car = Actuation(steer_offset_rad=0.004)  # drawn for this seed: not the profile's range
    s = _sensing(Odometry(speed_step_m_s=0.001, steer_step_rad=DEG), car)
    seen = s.observe(Observation(0.0, 1.0, 2.0, 0.0, 0.12345, 0.1))
    assert seen.v == pytest.approx(0.123, abs=1e-12)
    assert seen.steer == pytest.approx(quantise(0.1 - 0.004, DEG), abs=1e-15)
    # the filter knows the tolerance (uniform in +-0.01 rad: sigma 0.01 / sqrt 3), not the draw
    assert s.noise.steer_offset_sigma_rad == pytest.approx(0.01 / math.sqrt(3.0))


def test_isolating_keeps_one_group_scaled_and_holds_values_at_their_bounds():
    prof = load_profile("apollo-kit-real")
    alone, held = prof.isolated(("localisation.wander_sigma_m",), 4.0)
    assert alone.magnitudes() == ["localisation.wander_sigma_m", "localisation.wander_tau_s"]
    assert alone.localisation.wander_sigma_m == pytest.approx(4 * 0.0087)
    assert alone.localisation.wander_tau_s == prof.localisation.wander_tau_s and not held
    assert alone.start.replan and alone.actuation.per_seed  # settings, not errors, kept
    late, held = prof.isolated(("actuation.latency_s", "actuation.drive_gain_error"), 64.0)
    assert late.actuation.latency_s == 1.0 and late.actuation.drive_gain_error == -0.9 and held
