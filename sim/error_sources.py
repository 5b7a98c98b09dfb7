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
_NOT_THE_KITS = ("; the kit's own navigation unit (Apollo's D-kit documents name a Starneto "
                 "Newton-M2) is not the one whose figures are used")

APOLLO_KIT_REAL = {
    "localisation.position_sigma_m": Source(
        _PWRPAK, "Position accuracy", "RTK: 1 cm + 1 ppm RMS, horizontal",
        "1 cm RMS horizontal taken as 1 sigma per axis (the ppm term is negligible within a "
        "few km of the base)" + _NOT_THE_KITS),
    "localisation.heading_sigma_rad": Assumed(
        "the dual-antenna heading spec (0.08 deg at a 2 m baseline, PwrPak7D sheet) scaled to "
        "a 0.8 m baseline that no document gives; by the sheet's own inverse rule it would be "
        "0.2 deg, used as 0.0035 rad"),
    "localisation.bias_walk_m_per_sqrt_s": Assumed(
        "the RTK solution's slow drift: no document states a random-walk intensity"),
    "localisation.latency_s": Source(
        _PWRPAK, "Data latency", "under 20 ms", "the bound taken as the latency"),
    "odometry.speed_sigma_m_s": Assumed(
        "wheel speed noise: Apollo's devkit CAN code reports speed at 0.001 m/s resolution, "
        "and a resolution is not a noise; 0.01 m/s is kept as an assumed 1 sigma"),
    "odometry.wheel_radius_error": Assumed("1 % effective rolling radius (tyre wear, pressure)"),
    "actuation.latency_s": Assumed(
        "one 100 Hz CAN cycle (10 ms) plus an EPS response that no document states"),
    "actuation.steer_offset_rad": Assumed("no measurement of the kit's wheel alignment"),
    "actuation.steer_deadband_rad": Assumed("no measurement of the kit's steering"),
    "actuation.steer_backlash_rad": Assumed("no measurement of the kit's steering"),
    "actuation.drive_gain_error": Assumed("no calibration data for the kit's throttle map"),
    "actuation.brake_gain_error": Assumed("no calibration data for the kit's brake map"),
    "start.x_sigma_m": Assumed(
        "no source; the paper planned from where the car stood, so its run likely had none"),
    "start.y_sigma_m": Assumed("as start.x_sigma_m"),
    "start.yaw_sigma_rad": Assumed("as start.x_sigma_m"),
}

BUILTIN_SOURCES: dict[str, dict[str, Source | Assumed]] = {
    "ideal": {},
    "apollo-kit-real": APOLLO_KIT_REAL,
}
