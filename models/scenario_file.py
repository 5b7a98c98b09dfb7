"""Scenarios from TOML files (a ``base`` built-in plus overrides), and the same overrides
applied to a scenario in code (campaign parameters)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from parksuite.models.builtin_scenarios import BUILTINS, get_scenario
from parksuite.models.criteria import CriteriaError, criteria_from_dict
from parksuite.models.fields import NAME_RE, flag, heading, name, number, point
from parksuite.models.scenario import (
    Margins,
    Scenario,
    ScenarioError,
    Slot,
    Vehicle,
    validate,
)
from parksuite.models.scene import (
    DEFAULT_HEIGHT_M,
    Obstacle,
    ObstacleKind,
    PolygonError,
    check_polygon,
)
from parksuite.models.toml_file import read_toml
from parksuite.models.tpcap import read_case

_TOP_KEYS = {"base", "name", "start", "start_yaw", "goal", "goal_yaw", "speed", "vehicle",
             "slot", "margins", "criteria", "side", "layout", "obstacles"}
_OBSTACLE_KEYS = {"name", "kind", "height_m", "polygon"}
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


def obstacles_from_list(items: Any) -> tuple[Obstacle, ...]:
    """``[[obstacles]]`` tables: each a ``polygon`` ([[x, y], ...] m), with an optional
    ``name``, ``kind`` (car, wall, kerb, obstacle) and ``height_m`` (m; the kind's default)."""
    if not isinstance(items, list):
        raise ScenarioError("obstacles", "must be an array of tables [[obstacles]]")
    out = []
    for k, item in enumerate(items):
        where = f"obstacles[{k}]"
        if not isinstance(item, dict):
            raise ScenarioError(where, "must be a table with a polygon = [[x, y], ...]")
        bad = set(item) - _OBSTACLE_KEYS
        if bad:
            raise ScenarioError(f"{where}.{sorted(bad)[0]}", f"unknown key; allowed: "
                                f"{', '.join(sorted(_OBSTACLE_KEYS))}")
        if "polygon" not in item:
            raise ScenarioError(f"{where}.polygon", "missing; give [[x, y], ...] in m")
        try:
            poly = check_polygon(item["polygon"])
        except PolygonError as exc:
            raise ScenarioError(f"{where}.polygon", str(exc)) from None
        kinds = {k.value for k in ObstacleKind}
        kind = item.get("kind", "obstacle")
        if kind not in kinds:
            raise ScenarioError(f"{where}.kind", f"unknown kind {kind!r}; use one of "
                                f"{', '.join(sorted(kinds))}")
        kind = ObstacleKind(kind)
        height = number(f"{where}.height_m", item.get("height_m", DEFAULT_HEIGHT_M[kind]),
                        positive=True)
        out.append(Obstacle(name(f"{where}.name", item.get("name", f"obstacle_{k}")), poly,
                            height, kind))
    names = [o.name for o in out]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup:
        raise ScenarioError("obstacles", f"two obstacles are named {dup!r}; give each its own")
    return tuple(out)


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
        changes["start_yaw"] = heading("start_yaw", data["start_yaw"])
    if "side" in data:
        changes["side"] = data["side"]
    if "goal_yaw" in data:
        changes["goal_yaw"] = heading("goal_yaw", data["goal_yaw"])
    if "layout" in data:
        changes["layout"] = data["layout"]
    if "obstacles" in data:
        changes["obstacles"] = obstacles_from_list(data["obstacles"])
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
    changes["extra_obstacles"] = changes.pop("obstacles", sc.extra_obstacles)
    return validate(dataclasses.replace(sc, **changes).recentred())


def scenario_toml(sc: Scenario) -> str:
    """A scene scenario as a TOML file that :func:`load_scenario` reads back to it: the car
    over the paper's, the poses and every polygon in the scenario's own frame."""
    def num(v: float) -> str:
        return repr(float(v))

    def pt(x: float, y: float) -> str:
        ox, oy = sc.in_own_frame(x, y)
        return f"[{num(ox)}, {num(oy)}]"
    lines = [f"# {sc.name}: written by parksuite import", 'base = "paper"',
             f'name = "{sc.name}"', f'layout = "{sc.layout}"', f"start = {pt(*sc.start)}",
             f"start_yaw = {num(sc.yaw_in_own_frame(sc.start_yaw))}",
             f"goal = {pt(*sc.goal)}", f"goal_yaw = {num(sc.yaw_in_own_frame(sc.goal_yaw))}",
             "", "[vehicle]"]
    lines += [f"{f.name} = {num(getattr(sc.vehicle, f.name))}"
              for f in dataclasses.fields(Vehicle)]
    for ob in sc.extra_obstacles:
        lines += ["", "[[obstacles]]", f'name = "{ob.name}"', f'kind = "{ob.kind.value}"',
                  f"height_m = {num(ob.height_m)}",
                  "polygon = [" + ", ".join(pt(*p) for p in ob.polygon) + "]"]
    return "\n".join(lines) + "\n"


def load_scenario(spec: str) -> Scenario:
    """A built-in name, a path to a TOML scenario file, or ``tpcap:CASE.csv`` (a TPCAP case
    file, :mod:`parksuite.models.tpcap`)."""
    if spec in BUILTINS:
        return validate(get_scenario(spec))
    if spec.startswith("tpcap:"):
        return read_case(spec.removeprefix("tpcap:"))
    path = Path(spec)
    if path.suffix != ".toml":
        get_scenario(spec)  # raises the 'unknown scenario' error
    return scenario_from_dict(read_toml(spec, "scenario"), source=str(path))
