"""Scenarios from TOML files (a ``base`` built-in plus overrides), and the same overrides
applied to a scenario in code (campaign parameters)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from models.builtin_scenarios import BUILTINS, get_scenario
from models.criteria import CriteriaError, criteria_from_dict
from models.fields import NAME_RE, flag, name, number, point
from models.scenario import Margins, Scenario, ScenarioError, Slot, Vehicle, validate
from models.toml_file import read_toml

_TOP_KEYS = {"base", "name", "start", "start_yaw", "goal", "speed", "vehicle", "slot",
             "margins", "criteria", "side"}
_SECTIONS = {"vehicle": Vehicle, "slot": Slot, "margins": Margins}


def _section_changes(sc: Scenario, data: dict[str, Any]) -> dict[str, Any]:
    """The vehicle, slot and margins tables of ``data`` applied to ``sc``'s records."""
    changes: dict[str, Any] = {}
    for section, cls in _SECTIONS.items():
        if section not in data:
            continue
        table = data[section]
        if not isinstance(table, dict):
            raise ScenarioError(section, f"must be a table [{section}], got {table!r}")
        allowed = {f.name for f in dataclasses.fields(cls)}
        bad = set(table) - allowed
        if bad:
            key = sorted(bad)[0]
            raise ScenarioError(f"{section}.{key}", f"unknown key; allowed: "
                                f"{', '.join(sorted(allowed))}")
        kinds = {f.name: f.type for f in dataclasses.fields(cls)}
        values = {k: flag(f"{section}.{k}", val) if kinds[k] in (bool, "bool")
                  else number(f"{section}.{k}", val) for k, val in table.items()}
        changes[section] = dataclasses.replace(getattr(sc, section), **values)
    return changes


def with_overrides(sc: Scenario, data: dict[str, Any]) -> Scenario:
    """``sc`` with ``{"vehicle": {...}, "slot": {...}, "margins": {...}}`` applied, validated;
    a changed car or slot re-derives the start and goal (as in a TOML file)."""
    bad = set(data) - set(_SECTIONS)
    if bad:
        key = sorted(bad)[0]
        raise ScenarioError(key, f"unknown section; allowed: {', '.join(sorted(_SECTIONS))}")
    changes = _section_changes(sc, data)
    if changes:
        changes.update(start_xy=None, goal_xy=None)
    return validate(dataclasses.replace(sc, **changes))


def scenario_from_dict(data: dict[str, Any], source: str = "<dict>") -> Scenario:
    """Build a scenario from the TOML shape: a ``base`` built-in plus overrides."""
    unknown = set(data) - _TOP_KEYS
    if unknown:
        key = sorted(unknown)[0]
        raise ScenarioError(key, f"unknown key in {source}; allowed: "
                            f"{', '.join(sorted(_TOP_KEYS))}")
    if "base" not in data:
        raise ScenarioError("base", f"missing in {source}; add base = \"paper\" (or "
                            f"{', '.join(BUILTINS)})")
    if not isinstance(data["base"], str):
        raise ScenarioError("base", f"must be a string, got {data['base']!r}")
    sc = get_scenario(data["base"])
    changes: dict[str, Any] = _section_changes(sc, data)
    if "name" in data:
        changes["name"] = name("name", data["name"])
    else:
        stem = Path(source).stem if source != "<dict>" else sc.name
        changes["name"] = stem if NAME_RE.fullmatch(stem) else "scenario"
    if "speed" in data:
        changes["speed"] = number("speed", data["speed"])
    if "start_yaw" in data:
        changes["start_yaw"] = number("start_yaw", data["start_yaw"])
    if "side" in data:
        changes["side"] = data["side"]
    if "criteria" in data:
        try:
            changes["criteria"] = criteria_from_dict(data["criteria"], source, sc.criteria)
        except CriteriaError as exc:
            key, _, msg = str(exc).partition(": ")
            raise ScenarioError(key, msg) from None
    # A changed car or slot re-derives start/goal unless the file gives them.
    geometry_changed = any(k in data for k in _SECTIONS)
    changes["start_xy"] = point("start", data["start"]) if "start" in data else (
        None if geometry_changed else sc.start_xy)
    changes["goal_xy"] = point("goal", data["goal"]) if "goal" in data else (
        None if geometry_changed else sc.goal_xy)
    return validate(dataclasses.replace(sc, **changes))


def load_scenario(spec: str) -> Scenario:
    """A built-in name, or a path to a TOML scenario file."""
    if spec in BUILTINS:
        return validate(get_scenario(spec))
    path = Path(spec)
    if path.suffix != ".toml":
        get_scenario(spec)  # raises the 'unknown scenario' error
    return scenario_from_dict(read_toml(spec, "scenario"), source=str(path))
