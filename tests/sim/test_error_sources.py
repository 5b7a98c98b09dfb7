"""Every magnitude of every built-in error profile has a source or a stated assumption; a user's
profile may give its own in [sources], and what it leaves out is reported unsourced."""

from __future__ import annotations

import pytest

from parksuite.models import ScenarioError, get_scenario
from parksuite.sim import track
from parksuite.sim.errors.profiles import builtin_profiles, load_profile, profile_from_dict
from parksuite.sim.errors.sources import BUILTIN_SOURCES, Assumed, Source
from parksuite.sim.request import TrackRequest


@pytest.mark.parametrize("name", builtin_profiles())
def test_every_builtin_magnitude_is_sourced_or_assumed(name):
    prof = load_profile(name)
    prov = prof.provenance()
    assert set(prov) == set(prof.magnitudes())
    assert not prof.unsourced(), prof.unsourced()
    for key, entry in prov.items():
        assert entry["kind"] in ("source", "assumed"), key
        if entry["kind"] == "source":
            assert all(entry[f] for f in ("document", "section", "figure", "derivation")), key
        else:
            assert len(entry["reason"]) > 10, key
    # no entry for a magnitude the profile does not have (a stale entry)
    assert set(BUILTIN_SOURCES[name]) <= set(prof.magnitudes())


def test_a_users_profile_without_sources_is_reported_unsourced(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[localisation]\nposition_sigma_m = 0.02\n[actuation]\nlatency_s = 0.1\n'
                 '[sources."actuation.latency_s"]\nassumed = "a guess for a slow actuator"\n')
    prof = load_profile(str(f))
    assert prof.unsourced() == ["localisation.position_sigma_m"]
    assert prof.provenance()["actuation.latency_s"] == {
        "kind": "assumed", "reason": "a guess for a slow actuator"}
    d = track(TrackRequest(get_scenario("paper"), "pp", errors=prof)).to_dict()
    assert d["errors_unsourced"] == ["localisation.position_sigma_m"]


def test_sources_survive_the_profiles_dict_round_trip():
    prof = load_profile("apollo-kit-start-offset")
    again = profile_from_dict({k: v for k, v in prof.to_dict().items() if k != "name"},
                              name=prof.name)
    assert dict(again.sources) == dict(prof.sources)
    assert again.start == prof.start
    assert isinstance(dict(again.sources)["start.x_sigma_m"], Assumed)
    assert isinstance(dict(again.sources)["odometry.steer_step_rad"], Source)


@pytest.mark.parametrize("table, field", [
    ({"nope.x": {"assumed": "r"}}, "sources.nope.x"),
    ({"localisation.position_sigma_m": {"document": "d"}}, "sources.localisation"),
    ({"localisation.position_sigma_m": "just text"}, "sources.localisation"),
])
def test_a_bad_sources_table_names_the_field(table, field):
    with pytest.raises(ScenarioError, match=field):
        profile_from_dict({"sources": table})
