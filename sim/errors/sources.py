"""Where each error magnitude comes from: a document (its section, the figure it states and how
the value was derived from it) or, where none exists, an assumption with its reason.

A profile's magnitudes are judged one by one: every non-default magnitude of a built-in
profile has an entry here (``tests/sim/test_error_sources.py`` checks it); a user's profile
file may give its own in a ``[sources]`` table, keyed by ``section.key``::

    [sources."localisation.position_sigma_m"]
    document = "Receiver X product sheet, rev. 3"
    section = "Position accuracy"
    figure = "RTK 1 cm + 1 ppm RMS horizontal"
    derivation = "1 cm RMS horizontal taken per axis"

    [sources."actuation.steer_offset_rad"]
    assumed = "no measurement of the car's wheel alignment"

and whatever it leaves out is reported ``unsourced`` (in ``track --json`` and the report). No
magnitude here was chosen by looking at the paper's 0.057 m.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Source:
    """A magnitude taken from a document."""

    document: str
    section: str
    figure: str  # what the document states
    derivation: str  # how the value follows from it

    def to_dict(self) -> dict[str, str]:
        return {"kind": "source", "document": self.document, "section": self.section,
                "figure": self.figure, "derivation": self.derivation}


@dataclass(frozen=True)
class Assumed:
    """A magnitude without a source, and why it is what it is."""

    reason: str

    def to_dict(self) -> dict[str, str]:
        return {"kind": "assumed", "reason": self.reason}


UNSOURCED = {"kind": "unsourced"}

_PWRPAK = "NovAtel PwrPak7D-E1 product sheet (the reference GNSS/INS of Apollo's hardware list)"
_DKIT_GUIDE = ("Apollo D-kit hardware integration guide (ApolloAuto/apollo docs, section "
               "'GPS导航设备安装': the kit's unit is a Starneto Newton-M2)")
_NO_M2_FIGURE = ("the kit's own unit, a Starneto Newton-M2 (" + _DKIT_GUIDE + "), has no "
                 "accuracy figure in any document this project could reach; ")
_DEVKIT_CAN = "Apollo devkit chassis CAN code (ApolloAuto/apollo, modules/canbus_vehicle/devkit)"
_DEVKIT_PARAM = "Apollo dev_kit vehicle_param.pb.txt (modules/calibration/data/dev_kit)"

APOLLO_KIT_REAL = {
    "localisation.position_sigma_m": Assumed(
        _NO_M2_FIGURE + "the RTK figure of its class (PwrPak7D sheet: 1 cm + 1 ppm RMS "
        "horizontal) stands in; its 1 cm RMS is split, by assumption, into 0.5 cm white and "
        "0.87 cm wander (localisation.wander_sigma_m), whose sum is 1 cm RMS"),
    "localisation.wander_sigma_m": Assumed(
        "the correlated share of the stand-in 1 cm RMS (see localisation.position_sigma_m): "
        "multipath beside walls and parked cars wanders over seconds; the split is assumed"),
    "localisation.wander_tau_s": Assumed(
        "10 s: multipath at walking pace decorrelates over seconds to tens of seconds; no "
        "document gives the kit's figure"),
    "localisation.heading_sigma_rad": Assumed(
        _NO_M2_FIGURE + "0.25 deg: the stand-in's dual-antenna heading spec scaled to a "
        "0.8 m antenna baseline that no document gives (the review's reading of the sheet's "
        "rule; the inverse-baseline rule gives 0.2 deg, the larger is kept)"),
    "localisation.bias_walk_m_per_sqrt_s": Assumed(
        "the RTK solution's slow drift: no document states a random-walk intensity"),
    "localisation.latency_s": Assumed(
        _NO_M2_FIGURE + "the stand-in's 'data latency under 20 ms' (PwrPak7D sheet) taken "
        "as the latency"),
    "odometry.speed_sigma_m_s": Assumed(
        "wheel speed noise: no document states one (the CAN resolution, 0.001 m/s, is "
        "odometry.speed_step_m_s and is not a noise); 0.01 m/s assumed"),
    "odometry.speed_step_m_s": Source(
        _DEVKIT_CAN, "protocol/vcu_report_505 (Vehicle_Speed)",
        "'physical_unit': 'm/s', 'precision': 0.001",
        "the report's resolution: each speed reading rounded to 0.001 m/s"),
    "odometry.steer_step_rad": Source(
        _DEVKIT_CAN + " and " + _DEVKIT_PARAM,
        "protocol/steering_report_502 (steer_angle_actual); steer_ratio",
        "'physical_unit': 'deg', 'precision': 1.0, type int; steer_ratio: 1",
        "whole degrees of road-wheel angle (a steer ratio of 1): readings rounded to "
        "1 deg = 0.01745 rad (an older version of the file gives 0.1 deg)"),
    "odometry.wheel_radius_error": Assumed("1 % effective rolling radius (tyre wear, pressure)"),
    "actuation.steer_command_step_rad": Source(
        _DEVKIT_CAN + " and " + _DEVKIT_PARAM,
        "protocol/steering_command_102 (Steer_ANGLE_Target); steer_ratio",
        "'physical_unit': 'deg', 'precision': 1.0, type int; steer_ratio: 1",
        "commands rounded to whole degrees of road-wheel angle, 0.01745 rad (an older "
        "version of the file gives 0.1 deg)"),
    "actuation.latency_s": Assumed(
        "one 100 Hz CAN cycle (10 ms) plus an EPS response that no document states"),
    "actuation.steer_offset_rad": Assumed(
        "no measurement of the kit's wheel alignment; each seed draws its own, uniform in "
        "+-0.5 deg"),
    "actuation.steer_deadband_rad": Assumed(
        "no measurement of the kit's steering; each seed draws uniform in [0, 0.1 deg]"),
    "actuation.steer_backlash_rad": Assumed(
        "no measurement of the kit's steering; each seed draws uniform in [0, 0.25 deg]"),
    "actuation.drive_gain_error": Assumed(
        "no calibration data for the kit's throttle map; each seed draws uniform in +-5 %"),
    "actuation.brake_gain_error": Assumed(
        "no calibration data for the kit's brake map; each seed draws uniform in +-5 %"),
}

APOLLO_KIT_START_OFFSET = {
    **APOLLO_KIT_REAL,
    "start.x_sigma_m": Assumed(
        "no source: the stop scatter this suite used to apply against a path planned from the "
        "nominal start; the paper planned from where the car stood"),
    "start.y_sigma_m": Assumed("as start.x_sigma_m"),
    "start.yaw_sigma_rad": Assumed("as start.x_sigma_m"),
}

BUILTIN_SOURCES: dict[str, dict[str, Source | Assumed]] = {
    "ideal": {},
    "apollo-kit-real": APOLLO_KIT_REAL,
    "apollo-kit-start-offset": APOLLO_KIT_START_OFFSET,
}
