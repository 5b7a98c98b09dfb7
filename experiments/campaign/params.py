"""The parameters a campaign may sample, the base scenario and profile of a spec, and how a run's
parameter values apply to them."""

from __future__ import annotations

import dataclasses
import functools
import json

from parksuite.models import Margins, Scenario, Slot, Vehicle, load_scenario, with_overrides
from parksuite.sim.errors.profiles import SECTIONS, ErrorProfile, load_profile, profile_from_dict

START_KEYS = ("x_m", "y_m", "yaw_rad")  # the start-pose offset: m, m, rad


def param_names() -> dict[str, str]:
    """Every parameter name a spec may sample, with what it is."""
    out = {}
    prof = ErrorProfile()
    for section in SECTIONS:
        if section == "estimator":
            continue
        for f in dataclasses.fields(getattr(prof, section)):
            out[f"errors.{section}.{f.name}"] = "error profile"
    for prefix, cls in (("vehicle", Vehicle), ("slot", Slot), ("margins", Margins)):
        for f in dataclasses.fields(cls):
            if f.type not in (bool, "bool"):
                out[f"{prefix}.{f.name}"] = "scenario"
    for k in START_KEYS:
        out[f"start.{k}"] = "start offset"
    return out


def apply_params(scenario: Scenario, profile: ErrorProfile, params: dict[str, float]
                 ) -> tuple[Scenario, ErrorProfile, tuple[float, float, float]]:
    """The scenario, error profile and start offset (m, m, rad) of a run's parameters;
    out-of-range values raise :class:`parksuite.models.ScenarioError` naming the parameter."""
    scen: dict[str, dict] = {}
    errs: dict[str, dict] = {}
    offset = dict.fromkeys(START_KEYS, 0.0)
    for name, value in params.items():
        head, _, rest = name.partition(".")
        if head == "errors":
            section, _, key = rest.partition(".")
            errs.setdefault(section, {})[key] = value
        elif head == "start":
            offset[rest] = float(value)
        else:
            scen.setdefault(head, {})[rest] = value
    if scen:
        scenario = with_overrides(scenario, scen)
    if errs:
        base = profile.to_dict()
        name = base.pop("name")
        for section, table in errs.items():
            base[section] = {**base[section], **table}
        profile = profile_from_dict(base, source="campaign parameters", name=name)
        profile = dataclasses.replace(profile, source="campaign parameters")
    return scenario, profile, (offset["x_m"], offset["y_m"], offset["yaw_rad"])


def base_profile(errors: str | dict):
    """The spec's base error profile: a name or file, or an inline table."""
    if isinstance(errors, dict):
        data = {k: v for k, v in errors.items() if k != "name"}
        return profile_from_dict(data, source="the spec's [errors] table",
                                 name=errors.get("name", "inline"))
    return load_profile(errors)


@functools.lru_cache(maxsize=8)
def _base_cached(scenario: str, errors_key: str) -> tuple[Scenario, ErrorProfile]:
    return load_scenario(scenario), base_profile(json.loads(errors_key))


def base_of(scenario: str, errors: str | dict) -> tuple[Scenario, ErrorProfile]:
    return _base_cached(scenario, json.dumps(errors, sort_keys=True))
