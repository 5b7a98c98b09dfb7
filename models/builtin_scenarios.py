"""The built-in scenarios: the paper car (and its stops outside the feasible window), the Apollo
kit, and the largest car of paper Fig. 17, by name."""

from __future__ import annotations

import dataclasses

from parksuite.models.criteria import CriteriaConfig
from parksuite.models.paper_numbers import length_scale
from parksuite.models.scenario import Margins, Scenario, ScenarioError, Slot, Vehicle


# The paper's goal (paper Fig. 2 margins) leaves the kerb-side tyres far from the kerb, so
# GB/T 41630-2022's kerb gap fails by the paper's own design: shown, not required.
def _kerb_note(vehicle: Vehicle, goal_y: float) -> str:
    gap = goal_y - vehicle.track_width / 2 - vehicle.wheel_width / 2  # kerb-side tyre edge, m
    return (f"kerb gap not required: the paper's goal margins (e2 from the slot's lane-side "
            f"line) put the kerb-side tyres {gap:.2f} m from the kerb, beyond GB/T "
            f"41630-2022's 0.35 m, by design")


def _paper() -> Scenario:
    return Scenario(name="paper", start_xy=(8.05, 3.60), goal_xy=(1.20, 1.48),
                    criteria=CriteriaConfig(kerb_gap=False, note=_kerb_note(Vehicle(), 1.48)))


def _apollo_kit() -> Scenario:
    # Apollo D-KIT (paper section 5.2): 1.43 m x 0.89 m. Wheelbase, overhangs and steer limit are
    # not published in the paper; these are this project's choices: a wheelbase of 0.85 m (59 % of
    # the length, the paper car's ratio is 60 %) and overhangs split 0.30 front / 0.28 rear; a
    # steer limit of 0.60 rad (34 deg), usual for small Ackermann platforms. Margins scale with the
    # slot depth (1.5 / 2.5 = 0.6) of the paper's 0.25 / 0.20 / 0.30 m.
    vehicle = Vehicle(
        wheelbase=0.85, front_overhang=0.30, rear_overhang=0.28, width=0.89,
        max_steer=0.60, max_steer_rate=1.5, wheel_radius=0.16, wheel_width=0.10,
        mass=300.0, max_accel=0.5,
        # assumed: bumpers 0.12 m and the floor 0.09 m above the ground, so the kit's 0.10 m
        # kerb passes under the bumpers and not under the floor or a tyre
        front_overhang_clearance_m=0.12, rear_overhang_clearance_m=0.12, body_clearance_m=0.09,
    )
    slot = Slot(length=3.0, depth=1.5, neighbour_length=1.43, neighbour_width=0.89,
                kerb_depth=0.10, kerb_height=0.10)
    sc = Scenario(name="apollo-kit", vehicle=vehicle, slot=slot,
                  margins=Margins(e1=0.15, e2=0.12, e3=0.18), speed=-0.5)
    return dataclasses.replace(sc, criteria=CriteriaConfig(
        kerb_gap=False, note=_kerb_note(vehicle, sc.goal[1])))


def _max_vehicle() -> Scenario:
    # Paper Fig. 17: the paper car stretched to 4.45 m x 1.84 m. Wheelbase and steer limit are
    # kept; the extra 0.15 m of length goes to the overhangs in proportion to their size.
    base = Vehicle()
    extra = 4.45 - base.length
    share = base.front_overhang / (base.front_overhang + base.rear_overhang)
    vehicle = dataclasses.replace(
        base, width=1.84,
        front_overhang=base.front_overhang + extra * share,
        rear_overhang=base.rear_overhang + extra * (1 - share),
    )
    return Scenario(name="max-vehicle", vehicle=vehicle, start_xy=(8.05, 3.60),
                    goal_xy=(1.20, 1.48),
                    criteria=CriteriaConfig(kerb_gap=False, note=_kerb_note(vehicle, 1.48)))


# Stops outside the paper's feasible start window (``parksuite plan --scan-start``: paper car
# 7.907-8.419 m at y = 3.60 m, Apollo kit 3.168-3.864 m at y = 2.125 m): the planner adds an
# approach. "far": 4 m past the window (scaled by length for the kit); "behind": the rear axle
# beside the middle of the car parked behind the slot, so the car must pull forward first.
FAR_PAST_WINDOW_M = 4.0  # paper car; x L / 4.30 m for another car


def _paper_far() -> Scenario:
    return dataclasses.replace(_paper(), name="paper-far",
                               start_xy=(8.419 + FAR_PAST_WINDOW_M, 3.60))


def _paper_behind() -> Scenario:
    sc = _paper()
    return dataclasses.replace(sc, name="paper-behind",
                               start_xy=(-sc.slot.neighbour_length / 2, 3.60))


def _apollo_kit_far() -> Scenario:
    sc = _apollo_kit()
    far = FAR_PAST_WINDOW_M * length_scale(sc.vehicle.length)
    return dataclasses.replace(sc, name="apollo-kit-far", start_xy=(3.864 + far, sc.start[1]))


def _apollo_kit_behind() -> Scenario:
    sc = _apollo_kit()
    return dataclasses.replace(sc, name="apollo-kit-behind",
                               start_xy=(-sc.slot.neighbour_length / 2, sc.start[1]))


BUILTINS = {"paper": _paper, "apollo-kit": _apollo_kit, "max-vehicle": _max_vehicle,
             "paper-far": _paper_far, "paper-behind": _paper_behind,
             "apollo-kit-far": _apollo_kit_far, "apollo-kit-behind": _apollo_kit_behind}


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in scenarios."""
    return tuple(BUILTINS)


def get_scenario(name: str) -> Scenario:
    """A built-in scenario by name."""
    try:
        return BUILTINS[name]()
    except KeyError:
        raise ScenarioError(
            "scenario", f"unknown scenario {name!r}; use one of {', '.join(BUILTINS)} "
            "or a path to a .toml file") from None


