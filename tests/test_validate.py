"""The validation run: stages, report, atomic partial results."""

import json

import pytest

from experiments.validate import Validation


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("val")
    Validation(out, quick=True, video=False).run()
    return out


def test_report_and_results(quick):
    res = json.loads((quick / "results.json").read_text())
    for stage in ("planner", "vehicle", "tracking", "steer_rate", "start_errors",
                  "max_vehicle", "mujoco", "apollo_kit", "friction"):
        assert stage in res and stage in res["stages"]
    report = (quick / "report.md").read_text()
    assert "Pending stages" not in report
    for needle in ("Eq. 11", "Table 2", "Apollo kit", "0.057", "w_max", "friction"):
        assert needle in report
    # the figures the report names exist
    for name in ("fig03_path.png", "fig05_quintic_starts.png", "fig08_sa_w1.png",
                 "fig10_11_start_range.png", "fig12_np.png", "fig16a_lateral.png",
                 "fig17_max_vehicle.png", "sweep_w_max.png"):
        assert (quick / "figures" / name).stat().st_size > 5000, name
    # numbers in the report come from the results
    assert f"{res['planner']['plan']['w1']:.4f}" in report
    assert res["apollo_kit"]["mpc"]["status"] == "ok"
    assert res["vehicle"]["wheelbase_interval_quintic_m"][0] < 2.6
    assert 2.6 <= res["vehicle"]["wheelbase_interval_quintic_m"][1]


def test_interrupted_run_keeps_finished_stages(tmp_path, monkeypatch):
    val = Validation(tmp_path, quick=True, video=False)

    def boom(self):
        raise RuntimeError("stopped")

    # on the class: the lanes run in forked worker processes
    monkeypatch.setattr(Validation, "stage_tracking", boom)
    with pytest.raises(RuntimeError, match="stage tracking"):
        val.run()
    res = json.loads((tmp_path / "results.json").read_text())
    assert "planner" in res and "vehicle" in res and "tracking" not in res
    assert "mujoco" in res  # the other lane finished and is kept
    assert "Pending stages: tracking" in (tmp_path / "report.md").read_text()
    assert not list(tmp_path.glob(".results.json*"))


def test_only_reruns_just_those_stages_and_keeps_the_rest(quick, tmp_path, monkeypatch):
    import shutil

    out = tmp_path / "val"
    shutil.copytree(quick, out)
    before = json.loads((out / "results.json").read_text())

    def boom(self):
        raise AssertionError("a stage outside --only ran")

    for name in ("planner", "vehicle", "mujoco", "campaign", "matrix"):
        monkeypatch.setattr(Validation, f"stage_{name}", boom)
    Validation(out, quick=True, video=False, stages=["steer_rate", "start_map"]).run()
    after = json.loads((out / "results.json").read_text())
    assert set(after) >= set(before) - {"wall_s"}
    for key in before:
        if key not in ("steer_rate", "start_map", "stages", "wall_s"):
            assert after[key] == before[key], key
    assert after["steer_rate"]["rows"] == before["steer_rate"]["rows"]  # same seed, same numbers
    assert "Pending stages" not in (out / "report.md").read_text()
    with pytest.raises(ValueError, match="seed"):
        Validation(out, seed=5, quick=True, video=False, stages=["steer_rate"])
    with pytest.raises(ValueError, match="reads the results of planner"):
        Validation(tmp_path / "empty", quick=True, video=False, stages=["vehicle"])
