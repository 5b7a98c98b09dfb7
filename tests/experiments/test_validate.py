"""The validation run: stages, report, atomic partial results."""

import json
import re

import pytest

from parksuite.experiments.validate.context import QUICK_VIDEO_FPS
from parksuite.experiments.validate.registry import BY_NAME, STAGE_NAMES
from parksuite.experiments.validate.run import LaneJob, Validation, run_lane


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("val")
    Validation(out, quick=True, video=True).run()  # quick: every video at 2 frames/s
    return out


@pytest.mark.mujoco
@pytest.mark.slow
def test_report_and_results(quick):
    res = json.loads((quick / "results.json").read_text())
    for stage in ("planner", "vehicle", "tracking", "steer_rate", "start_errors",
                  "max_vehicle", "mujoco", "apollo_kit", "friction", "third_tracker"):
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
    # the third tracker, through the plugin interface, beside the stages' own MPC and PP runs
    tt = res["third_tracker"]
    for case in ("paper/kinematic", "paper/mujoco", "apollo-kit/kinematic", "apollo-kit/mujoco"):
        assert tt[case]["stanley"]["verdict"] == "pass", case
    assert tt["paper/kinematic"]["mpc"]["max_lateral_error_m"] == \
        res["tracking"]["mpc"]["max_lateral_error_m"]  # the same run, two stages
    assert tt["apollo-kit/mujoco"]["pp"]["max_lateral_error_m"] == \
        res["apollo_kit"]["pp"]["max_lateral_error_m"]
    assert "Stanley" in report and "parksuite.examples.stanley:Stanley" in report
    # the campaigns' gate (compare, PP against MPC) counts the runs the summaries count
    for name, camp in res["campaign"].items():
        gate, ctrls = camp["gate"]["verdict"], camp["controllers"]
        assert gate["n"] == ctrls["mpc"]["runs"] == ctrls["pp"]["runs"], name
        assert gate["base_rate"] == ctrls["mpc"]["success_rate"], name
        assert gate["new_rate"] == ctrls["pp"]["success_rate"], name
        assert gate["both"] + gate["pass_to_fail"] == ctrls["mpc"]["passed"], name
    assert "Gate, as `parksuite compare DIR --base mpc --new pp`" in report
    # figures named in prose stand alone: no "," or "." left between them as a paragraph
    assert not re.findall(r"^[ \t]*[,.;][ \t]*$", report, re.M)
    html = (quick / "report.html").read_text()
    assert not re.findall(r"<p>\s*[,.;]\s*</p>", html)
    assert res["vehicle"]["wheelbase_interval_quintic_m"][0] < 2.6
    assert 2.6 <= res["vehicle"]["wheelbase_interval_quintic_m"][1]


def _smoothstep(start, goal, x):
    """The quintic with zero slope and curvature at both ends in closed form:
    y = y2 + (y1 - y2) (10 s^3 - 15 s^4 + 6 s^5), s = (x - x2) / (x1 - x2); and y', y''."""
    (x1, y1), (x2, y2) = start, goal
    h, dy = x1 - x2, y1 - y2
    s = (x - x2) / h
    return (y2 + dy * (10 * s**3 - 15 * s**4 + 6 * s**5), dy / h * 30 * s**2 * (1 - s) ** 2,
            dy / h**2 * 60 * s * (1 - s) * (1 - 2 * s))


@pytest.mark.slow
def test_planner_stage_numbers_match_the_closed_form_quintic(quick):
    """Fig. 5's curvatures and the 8.15 m quintic's coefficients against the closed-form
    quintic (not the code's 6x6 solve), and each start's verdict against the car's own limit
    tan(delta_max) / l from the vehicle table."""
    import math

    import numpy as np

    from parksuite.models import get_scenario
    from parksuite.models.paper_numbers import FIG5_STARTS, PAPER_GOAL

    res = json.loads((quick / "results.json").read_text())["planner"]
    x = np.linspace(PAPER_GOAL[0], 8.15, 57)
    y_code = np.polynomial.polynomial.polyval(x, res["quintic_8.15"])
    assert y_code == pytest.approx(_smoothstep((8.15, 3.60), PAPER_GOAL, x)[0], abs=1e-9)
    v = get_scenario("paper").vehicle
    limit = math.tan(v.max_steer) / v.wheelbase  # 1/m
    for st in FIG5_STARTS:
        xs = np.linspace(PAPER_GOAL[0], st[0], 200001)
        _, d1, d2 = _smoothstep(st, PAPER_GOAL, xs)
        kappa = float(np.max(np.abs(d2) / (1 + d1**2) ** 1.5))
        row = res["fig5"][f"{st[0]:.2f},{st[1]:.2f}"]
        assert row["kappa_max"] == pytest.approx(kappa, rel=1e-5), st
        assert row["breaks_limit"] == (kappa > limit), st
    # the paper's finding (sec. 2.1): from 8.05 m the quintic breaks the limit, from 8.15 m not
    assert res["fig5"]["8.05,3.60"]["breaks_limit"]
    assert not res["fig5"]["8.15,3.60"]["breaks_limit"]


@pytest.mark.slow
def test_front_overhang_threshold_is_where_the_start_stops_clearing(quick):
    """The vehicle stage's bisection result is a real boundary: 1 mm shorter, the 8.41 m start
    plans collision-free; 1 mm longer, it does not."""
    import dataclasses

    from parksuite.models import get_scenario
    from parksuite.planner import plan

    lo = json.loads((quick / "results.json").read_text())["vehicle"][
        "front_overhang_clearing_8.41_m"]
    sc = get_scenario("paper")
    for delta, free in ((-1e-3, True), (1e-3, False)):
        car = dataclasses.replace(sc.vehicle, front_overhang=lo + delta)
        res = plan(dataclasses.replace(sc, vehicle=car, start_xy=(8.41, 3.60)), approach=False)
        assert res.collision_free is free, delta


def _md_table(text: str, title: str) -> list[list[str]]:
    """The body rows of the first markdown table after the line ``title``."""
    lines = text.split("\n")
    i = lines.index(title) + 1
    while not lines[i].startswith("|"):
        i += 1
    rows = []
    for line in lines[i + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


@pytest.mark.slow
def test_table2_in_the_report_is_what_the_runs_measured(quick):
    """Report Table 2 read back from report.md equals the results to the printed digits, and
    its (46, 9) row is the tracking stage's own MPC run (two code paths, one run)."""
    res = json.loads((quick / "results.json").read_text())["tracking"]
    rows = _md_table((quick / "report.md").read_text(),
                     "Table 2 (max and total lateral error):")
    assert [r[0] for r in rows] == [f"({t['Np']}, {t['Nc']})" for t in res["table2"]]
    for r, t in zip(rows, res["table2"], strict=True):
        assert float(r[2]) == pytest.approx(t["max_lateral_error_m"], rel=5e-4, abs=5e-5)
        assert float(r[4]) == pytest.approx(t["total_lateral_error_m"], rel=5e-4, abs=5e-5)
    row46 = next(t for t in res["table2"] if t["Np"] == 46)
    assert row46["max_lateral_error_m"] == res["mpc"]["max_lateral_error_m"]
    assert row46["total_lateral_error_m"] == res["mpc"]["total_lateral_error_m"]


@pytest.mark.slow
@pytest.mark.mujoco
def test_videos_hold_the_frames_the_runs_lasted(quick):
    """Each top-view video decodes to the frame count the results give, which is the run's
    simulated time at the video's frame rate (one frame per 1 / fps s, the first at t = 0)."""
    import math

    import imageio.v3 as iio

    res = json.loads((quick / "results.json").read_text())
    for stage in ("mujoco", "apollo_kit"):
        vid = res[stage]["video"]
        assert vid["status"] == "ok"
        frames = iio.imread(quick / vid["path"], index=None).shape[0]
        assert frames == vid["frames"], stage
        duration = res[stage]["mpc"]["duration_s"] + 0.05  # the last period is simulated too
        assert abs(frames - (math.floor(duration * vid["fps"]) + 1)) <= 1, stage
    # the rare-event case's replay renders at the quick run's rate as well
    rare = res["rare_video"]
    assert rare["fps"] == QUICK_VIDEO_FPS
    frames = iio.imread(quick / rare["file"], index=None).shape[0]
    assert abs(frames - (math.floor((rare["duration_s"] + 0.05) * rare["fps"]) + 1)) <= 1


@pytest.mark.slow
def test_apollo_kit_is_the_briefs_car(quick):
    """The scaled scenario is the Apollo kit of the brief: a 1.43 x 0.89 m car."""
    kit = json.loads((quick / "results.json").read_text())["apollo_kit"]["vehicle"]
    length = kit["rear_overhang"] + kit["wheelbase"] + kit["front_overhang"]
    assert length == pytest.approx(1.43, abs=1e-9)
    assert kit["width"] == pytest.approx(0.89, abs=1e-9)


def _boom(ctx):
    raise RuntimeError("stopped")


class _Broken:
    """A registry entry whose stage raises (in this process)."""

    def __init__(self, stage) -> None:
        self.name, self.lane, self.needs, self.impl = stage.name, stage.lane, stage.needs, "-"

    run = staticmethod(_boom)


def _break(monkeypatch, name: str) -> None:
    monkeypatch.setitem(BY_NAME, name, _Broken(BY_NAME[name]))


@pytest.mark.parametrize("name", STAGE_NAMES)
def test_every_stage_is_registered_with_a_function_and_known_dependencies(name):
    stage = BY_NAME[name]
    assert callable(stage.run) and stage.run.__name__ == f"stage_{name}"
    assert stage.section is None or stage.render.__name__ == f"{name}_section"
    assert stage.lane in (0, 1, None)
    assert all(STAGE_NAMES.index(d) < STAGE_NAMES.index(name) for d in stage.needs)


@pytest.mark.slow
def test_a_failing_lane_stage_keeps_the_stages_before_it(tmp_path, monkeypatch):
    """A lane (run here, in-process) ends at its failing stage and returns what it finished."""
    _break(monkeypatch, "vehicle")
    out = run_lane([LaneJob(str(tmp_path), 0, True, False, ("planner", "vehicle", "tracking"))])
    assert [r.stage for r in out] == ["planner", "vehicle"]
    assert out[0].result is not None and out[1].result is None and "stopped" in out[1].error


@pytest.mark.slow
def test_interrupted_run_keeps_finished_stages(tmp_path, monkeypatch):
    # a stage the driver runs itself fails (the lanes are spawned processes, which a
    # patch here does not reach): every stage before it is saved, the rest are pending
    _break(monkeypatch, "real_car")
    val = Validation(tmp_path, quick=True, video=False,
                     stages=["planner", "vehicle", "steer_rate", "real_car", "start_map"])
    with pytest.raises(RuntimeError, match="stopped"):
        val.run()
    res = json.loads((tmp_path / "results.json").read_text())
    assert {"planner", "vehicle", "steer_rate"} <= set(res)
    assert "real_car" not in res and "start_map" not in res
    assert "real_car" in (tmp_path / "report.md").read_text().split("Pending stages:")[1]
    assert not list(tmp_path.glob(".results.json*"))


@pytest.mark.slow
def test_only_reruns_just_those_stages_and_keeps_the_rest(quick, tmp_path, monkeypatch):
    import shutil

    out = tmp_path / "val"
    shutil.copytree(quick, out)
    before = json.loads((out / "results.json").read_text())
    fig_mtime = (out / "figures" / "fig03_path.png").stat().st_mtime_ns  # planner's figure

    for name in ("campaign", "matrix", "stops"):  # stages the driver runs itself
        _break(monkeypatch, name)
    Validation(out, quick=True, video=False, stages=["steer_rate", "start_map"]).run()
    after = json.loads((out / "results.json").read_text())
    assert (out / "figures" / "fig03_path.png").stat().st_mtime_ns == fig_mtime  # not rerun
    for name in before["stages"]:
        if name not in ("steer_rate", "start_map"):
            assert after["stages"][name] == before["stages"][name], name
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


@pytest.mark.slow
@pytest.mark.browser
def test_report_html_opens_in_a_real_browser(quick):
    """report.html of the quick run in headless Chromium (Debian's chromium and
    chromium-driver, which .ci/run installs): no console errors, every image loaded, every
    video with metadata, a full-page screenshot that is not blank (kept in test-artifacts/)."""
    import os
    import shutil
    import time
    from pathlib import Path

    import imageio.v3 as iio
    import numpy as np

    chromium, driver_path = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver_path):
        pytest.skip("needs chromium and chromedriver on PATH (apt: chromium chromium-driver)")
    from selenium import webdriver

    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1280,900"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    drv = webdriver.Chrome(options=opts, service=webdriver.ChromeService(driver_path))
    try:
        t0 = time.perf_counter()
        drv.get((quick / "report.html").as_uri())
        drv.set_script_timeout(60)
        widths = drv.execute_async_script("""
            const done = arguments[arguments.length - 1];
            Promise.all(Array.from(document.images).map(i => i.complete ? 0 :
                new Promise(r => { i.onload = r; i.onerror = r; })))
              .then(() => done(Array.from(document.images).map(i => i.naturalWidth)));""")
        durations = drv.execute_async_script("""
            const done = arguments[arguments.length - 1];
            const vs = Array.from(document.querySelectorAll('video'));
            Promise.all(vs.map(v => v.readyState >= 1 ? 0 : new Promise(r => {
                v.addEventListener('loadedmetadata', r); v.addEventListener('error', r);
                v.load(); })))
              .then(() => done(vs.map(v => v.duration)));""")
        load_s = time.perf_counter() - t0
        assert len(widths) >= 15 and min(widths) > 0, widths
        assert len(durations) == 5 and all(d and np.isfinite(d) and d > 0 for d in durations), \
            durations
        severe = [e for e in drv.get_log("browser") if e["level"] == "SEVERE"]
        assert not severe, severe
        height = drv.execute_script("return document.documentElement.scrollHeight")
        drv.set_window_size(1280, min(int(height), 30000))
        png = drv.get_screenshot_as_png()
    finally:
        drv.quit()
    art = Path(os.environ.get("PARKSUITE_ARTIFACTS", "test-artifacts"))
    art.mkdir(parents=True, exist_ok=True)
    (art / "report.png").write_bytes(png)
    (art / "report_load_s.txt").write_text(f"{load_s:.3f}\n")
    img = iio.imread(png)
    assert img.shape[0] > 2000 and img.std() > 10  # a long page with content, not blank


def test_figures_named_in_prose_become_images_without_separators():
    from parksuite.experiments.report.markdown import inline_media
    out = inline_media("Figures: `figures/a.png`, `figures/b-1.png` and `figures/c.svg`.\nNext.")
    assert out.count("![") == 3 and "(figures/b-1.png)" in out
    paragraphs = [p.strip() for p in out.split("\n\n") if p.strip()]
    assert paragraphs == ["Figures:", "![a](figures/a.png)", "![b-1](figures/b-1.png)",
                          "![c](figures/c.svg)", "Next."]
    # a figure inside a sentence keeps the words around it
    assert inline_media("see `figures/a.png` here").split() == ["see", "![a](figures/a.png)",
                                                                  "here"]
