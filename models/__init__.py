"""Vehicle, slot and scenario parameters, and the MJCF models built from them.

Everything physical is in SI units: metres, radians, seconds, kilograms.
"""

from parksuite.models.builtin_scenarios import builtin_names, get_scenario
from parksuite.models.scenario import Box, Margins, Scenario, ScenarioError, Slot, Vehicle
from parksuite.models.scenario_file import load_scenario, scenario_from_dict, with_overrides
from parksuite.models.scene import Obstacle, ObstacleKind

__all__ = [
    "Box",
    "Margins",
    "Obstacle",
    "ObstacleKind",
    "Scenario",
    "ScenarioError",
    "Slot",
    "Vehicle",
    "builtin_names",
    "get_scenario",
    "load_scenario",
    "scenario_from_dict",
    "with_overrides",
]
