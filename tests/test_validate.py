"""The validation run: stages, report, atomic partial results."""

import json

import pytest

from experiments.validate import Validation


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("val")
    Validation(out, quick=True, video=True).run()  # quick: every video at 5 frames/s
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


def _boom(self):
    raise RuntimeError("stopped")


def test_a_failing_lane_stage_keeps_the_stages_before_it(tmp_path, monkeypatch):
    """A lane (run here, in-process) ends at its failing stage and returns what it finished."""
    from experiments.validate import _lane

    monkeypatch.setattr(Validation, "stage_vehicle", _boom)
    out = _lane([(str(tmp_path), 0, True, False, ("planner", "vehicle", "tracking"))])
    assert [name for name, *_ in out] == ["planner", "vehicle"]
    assert out[0][1] is not None and out[1][1] is None and "stopped" in out[1][2]


def test_interrupted_run_keeps_finished_stages(tmp_path, monkeypatch):
    # a stage the driver runs itself fails (the lanes are spawned processes, which a
    # patch here does not reach): every stage before it is saved, the rest are pending
    monkeypatch.setattr(Validation, "stage_real_car", _boom)
    val = Validation(tmp_path, quick=True, video=False,
                     stages=["planner", "vehicle", "steer_rate", "real_car", "start_map"])
    with pytest.raises(RuntimeError, match="stopped"):
        val.run()
    res = json.loads((tmp_path / "results.json").read_text())
    assert {"planner", "vehicle", "steer_rate"} <= set(res)
    assert "real_car" not in res and "start_map" not in res
    assert "real_car" in (tmp_path / "report.md").read_text().split("Pending stages:")[1]
    assert not list(tmp_path.glob(".results.json*"))


def test_only_reruns_just_those_stages_and_keeps_the_rest(quick, tmp_path, monkeypatch):
    import shutil

    out = tmp_path / "val"
    shutil.copytree(quick, out)
    before = json.loads((out / "results.json").read_text())
    fig_mtime = (out / "figures" / "fig03_path.png").stat().st_mtime_ns  # planner's figure

    for name in ("campaign", "matrix", "stops"):  # stages the driver runs itself
        monkeypatch.setattr(Validation, f"stage_{name}", _boom)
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
        assert len(durations) == 4 and all(d and np.isfinite(d) and d > 0 for d in durations), \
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
