"""Vehicle, slot and scenario parameters, and the MJCF models built from them.

Everything physical is in SI units: metres, radians, seconds, kilograms.
"""

from models.scenario import (
    Box,
    Margins,
    Scenario,
    ScenarioError,
    Slot,
    Vehicle,
    builtin_names,
    get_scenario,
    load_scenario,
)

__all__ = [
    "Box",
    "Margins",
    "Scenario",
    "ScenarioError",
    "Slot",
    "Vehicle",
    "builtin_names",
    "get_scenario",
    "load_scenario",
]
