"""The feasible-start map (experiments/startmap.py): its cells agree with the planner's own
start check, and its outcomes at known starts."""

from __future__ import annotations

import json

import pytest

from parksuite.experiments.executors import LocalExecutor
from parksuite.models import get_scenario
from parksuite.planner import start_cell


@pytest.mark.slow
@pytest.mark.subprocess
def test_start_map_cells_agree_with_the_planner(tmp_path):
    from parksuite.experiments.startmap import Axis, start_map, write_map

    sc = get_scenario("paper")
    with LocalExecutor(2) as ex:
        m = start_map("paper", Axis(7.5, 9.0, 4), Axis(3.4, 4.2, 3), executor=ex)
    assert len(m["cells"]) == 12
    for c in m["cells"]:
        assert c["outcome"] == start_cell(sc.with_start((c["x"], c["y"])), c["x"],
                                          c["y"]).outcome
    assert {c["outcome"] for c in m["cells"]} >= {"feasible", "curvature", "collision"}
    paths = write_map(m, tmp_path)
    assert (tmp_path / "map.png").stat().st_size > 1000
    assert json.loads((tmp_path / "map.json").read_text())["counts"] == m["counts"]
    assert paths["json"].endswith("map.json")


@pytest.mark.subprocess
def test_start_map_inside_the_slot_is_invalid_and_the_nominal_start_feasible():
    from parksuite.experiments.executors import LocalExecutor as Local
    from parksuite.experiments.startmap import Axis, start_map

    with Local(1) as ex:
        m = start_map("paper", Axis(3.0, 8.05, 2), Axis(2.0, 3.6, 2), executor=ex)
    by = {(c["x"], c["y"]): c["outcome"] for c in m["cells"]}
    assert by[(3.0, 2.0)] == "invalid"
    assert by[(8.05, 3.6)] == "feasible"
