"""Rendering a run must not change it: a MuJoCo campaign run replayed with a video is the
same as its record (it was not: the video path stepped one physics step more per control
period, and seeded the plant's settling perturbation from the run's seed where the run without
a video used the plant's default)."""

from __future__ import annotations

import pytest

from parksuite.experiments.campaign.driver import run_campaign
from parksuite.experiments.campaign.records import RUNS_FILE, read_records
from parksuite.experiments.campaign.replay import compare_records, replay
from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.experiments.executors import LocalExecutor


@pytest.mark.mujoco
@pytest.mark.slow
def test_a_replay_with_a_video_is_the_record(tmp_path):
    spec = spec_from_dict({"name": "v", "scenario": "apollo-kit", "controllers": ["pp"],
                           "sim": "mujoco", "errors": "apollo-kit-real", "seed": 5,
                           "sampler": {"n": 1}})
    with LocalExecutor(1) as ex:
        run_campaign(spec, tmp_path / "c", executor=ex)
    rec = read_records(tmp_path / "c" / RUNS_FILE)[0]
    assert rec["seed"] != 0  # the plant's seed matters: a run seeded 0 would hide the bug
    stored, res, new = replay(tmp_path / "c", rec["index"], video=str(tmp_path / "v.mp4"))
    assert compare_records(stored, new) == []
    assert (tmp_path / "v.mp4").stat().st_size > 0


@pytest.mark.mujoco
@pytest.mark.slow
def test_a_video_at_any_frame_rate_leaves_the_run_as_it_is(tmp_path):
    # 8 frames per s of simulated time: frames fall inside control periods (0.05 s), where
    # stepping to the next frame must not run past the period's end
    from parksuite.models import get_scenario
    from parksuite.planner import plan
    from parksuite.sim import track
    from parksuite.sim.request import TrackRequest

    sc = get_scenario("apollo-kit")
    pr = plan(sc)
    plain = track(TrackRequest(sc, "pp", sim="mujoco", plan_result=pr))
    shot = track(TrackRequest(sc, "pp", sim="mujoco", plan_result=pr,
                 plant_options={"video": str(tmp_path / "v.mp4"), "video_fps": 8.0}))
    for k in ("x", "y", "yaw", "v", "steer"):
        assert (plain.series[k] == shot.series[k]).all(), k
