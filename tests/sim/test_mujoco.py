"""MuJoCo: generated models, physics against the bicycle model, parking, failures, video."""

import math

import mujoco
import numpy as np
import pytest
from conftest import park_all

from parksuite.control import PID, split_longitudinal
from parksuite.models import builtin_names, get_scenario
from parksuite.models.ackermann import ackermann, ackermann_many, bicycle_from_wheels
from parksuite.models.mjcf.scene import model_dir, write_model
from parksuite.planner import plan
from parksuite.sim import Status, track
from parksuite.sim.physics.mujoco_plant import MujocoPlant, load_model
from parksuite.sim.request import TrackRequest

NAMED = [
    (mujoco.mjtObj.mjOBJ_BODY, "nbody", 1), (mujoco.mjtObj.mjOBJ_JOINT, "njnt", 0),
    (mujoco.mjtObj.mjOBJ_GEOM, "ngeom", 0), (mujoco.mjtObj.mjOBJ_SITE, "nsite", 0),
    (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu", 0), (mujoco.mjtObj.mjOBJ_CAMERA, "ncam", 0),
    (mujoco.mjtObj.mjOBJ_TENDON, "ntendon", 0), (mujoco.mjtObj.mjOBJ_SENSOR, "nsensor", 0),
    (mujoco.mjtObj.mjOBJ_MESH, "nmesh", 0), (mujoco.mjtObj.mjOBJ_MATERIAL, "nmat", 0),
    (mujoco.mjtObj.mjOBJ_LIGHT, "nlight", 0), (mujoco.mjtObj.mjOBJ_EXCLUDE, "nexclude", 0),
]
REQUIRED = {
    mujoco.mjtObj.mjOBJ_SITE: ["rear_axle"],
    mujoco.mjtObj.mjOBJ_ACTUATOR: ["steer_left", "steer_right", "drive"],
    mujoco.mjtObj.mjOBJ_JOINT: ["steer_left", "steer_right"],
    mujoco.mjtObj.mjOBJ_CAMERA: ["top", "chase"],
    mujoco.mjtObj.mjOBJ_GEOM: ["kerb", "car_behind", "car_ahead"],
}


@pytest.mark.mujoco
@pytest.mark.parametrize("name", builtin_names())
def test_model_compiles_names_everything_and_runs_randomly(name, tmp_path):
    m = mujoco.MjModel.from_xml_path(str(write_model(get_scenario(name), tmp_path)))
    for kind, count, first in NAMED:
        for i in range(first, getattr(m, count)):
            assert mujoco.mj_id2name(m, kind, i), (kind, i)
    for kind, names in REQUIRED.items():
        for n in names:
            assert mujoco.mj_name2id(m, kind, n) >= 0, n
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    for _ in range(50):  # 5 s in 0.1 s blocks of random controls
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d, nstep=50)
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos))


@pytest.mark.mujoco
@pytest.mark.parametrize("name", builtin_names())
def test_committed_models_are_current(name):
    folder = model_dir(name)
    from parksuite.models.mjcf.scene import car_xml, scene_xml, start_pose

    sc = get_scenario(name)
    assert (folder / "car.xml").read_text() == car_xml(sc.vehicle, pose=start_pose(sc))
    assert (folder / "scene.xml").read_text() == scene_xml(sc)
    mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))


def _obstacle_contacts(m, d) -> list[tuple[str, str]]:
    """Contacts (and penetrations) between the car and an obstacle."""
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(m.ngeom)]
    obstacles = {i for i, n in enumerate(names)
                 if n.startswith(("kerb", "car_behind", "car_ahead"))}
    out = []
    for c in d.contact[:d.ncon]:
        pair = {int(c.geom1), int(c.geom2)}
        if pair & obstacles and not pair <= obstacles:
            out.append(tuple(names[g] for g in pair))
    return out


@pytest.mark.mujoco
@pytest.mark.parametrize("name", builtin_names())
def test_committed_scenes_start_clear_of_every_obstacle(name):
    """Opened as committed (the default pose) and at the start and goal keyframes, the car
    touches no obstacle; the default pose is the start keyframe, at the scenario's start."""
    sc = get_scenario(name)
    m = mujoco.MjModel.from_xml_path(str(model_dir(name) / "scene.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert _obstacle_contacts(m, d) == []
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "rear_axle")
    assert d.site_xpos[site][:2] == pytest.approx(sc.start, abs=1e-5)  # MJCF's 6 digits
    start = d.qpos.copy()
    for key, (x, y) in (("start", sc.start), ("goal", sc.goal)):
        mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, key))
        mujoco.mj_forward(m, d)
        assert _obstacle_contacts(m, d) == [], key
        assert d.site_xpos[site][:2] == pytest.approx((x, y), abs=1e-5), key
        if key == "start":
            assert d.qpos == pytest.approx(start, abs=1e-6)


@pytest.mark.mujoco
def test_the_old_origin_spawn_would_touch():
    """The check above can fail: the car at the origin (the scenes' old default) straddles
    the kerb at the slot's rear line."""
    sc = get_scenario("paper")
    m = mujoco.MjModel.from_xml_path(str(model_dir("paper") / "scene.xml"))
    d = mujoco.MjData(m)
    d.qpos[:7] = (0.0, 0.0, sc.vehicle.wheel_radius, 1.0, 0.0, 0.0, 0.0)
    mujoco.mj_forward(m, d)
    assert any("kerb" in pair for pair in _obstacle_contacts(m, d))


@pytest.mark.mujoco
def test_cached_models_are_independent_copies(tmp_path):
    sc = get_scenario("paper")
    a, b = load_model(sc), load_model(sc)
    a.opt.timestep = 0.01
    a.actuator_gainprm[0][0] = 1.0
    assert b.opt.timestep == load_model(sc).opt.timestep == 0.002
    assert b.actuator_gainprm[0][0] == load_model(sc).actuator_gainprm[0][0] != 1.0
    # the cached compile equals a fresh one from the written files
    fresh = load_model(sc, tmp_path)
    assert fresh.nq == b.nq and fresh.ngeom == b.ngeom
    assert np.array_equal(fresh.geom_size, b.geom_size)
    assert np.array_equal(fresh.body_mass, b.body_mass)


@pytest.mark.mujoco
@pytest.mark.parametrize("delta", [-0.5, -0.2, 0.0, 0.3, 0.55])
def test_ackermann_roundtrip(delta):
    left, right = ackermann(delta, 2.6, 1.435)
    assert bicycle_from_wheels(left, right, 2.6, 1.435) == pytest.approx(delta, abs=1e-12)
    if delta > 0:
        assert left > delta > right  # the inner (left) wheel turns more


def test_the_array_form_of_ackermann_is_the_scalar_one():
    deltas = np.linspace(-0.6, 0.6, 25)
    left, right = ackermann_many(deltas, 2.6, 1.435)
    for d, lw, rw in zip(deltas.tolist(), left.tolist(), right.tolist(), strict=True):
        assert (lw, rw) == pytest.approx(ackermann(d, 2.6, 1.435), abs=1e-15)


@pytest.mark.mujoco
def test_turn_radius_and_speed_match_the_bicycle_model():
    sc = get_scenario("paper")
    plant = MujocoPlant(sc, plan(sc), (20.0, 20.0, 0.0))
    pid = PID()
    pts, speeds = [], []
    for _ in range(400):
        o = plant.observe()
        drive, brake = split_longitudinal(pid.step(-1.0, o.v, 0.05), o.v)
        plant.advance(0.4, drive, brake, 0.05)
        if o.t > 8.0:
            pts.append((o.x, o.y))
            speeds.append(o.v)
    assert plant.fault() is None
    p = np.array(pts)
    a = np.c_[2 * p, np.ones(len(p))]
    c = np.linalg.lstsq(a, (p**2).sum(1), rcond=None)[0]
    radius = math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2)
    expected = sc.vehicle.wheelbase / math.tan(0.4)
    assert radius == pytest.approx(expected, rel=0.01)
    assert np.abs(np.array(speeds) + 1.0).max() < 0.02


@pytest.fixture(scope="module")
def parked():
    return park_all("mujoco")


# Physics adds tyre compliance, steering-servo lag and a real drivetrain: the tolerances are a
# few times what the method achieves here (mm-level), well inside the paper's real-vehicle
# 0.057 m.
MUJOCO_TOL = {"max_lateral_error_m": 0.02, "final_position_error_m": 0.03}


@pytest.mark.mujoco
@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
@pytest.mark.parametrize("ctrl", ["mpc", "pp"])
def test_parks_in_mujoco(parked, name, ctrl):
    sc, res = parked[name, ctrl]
    assert res.status is Status.OK, res.reason
    assert res.info["collision_geoms"] is None
    m = res.metrics
    assert m["min_clearance_m"] > 0
    for key, tol in MUJOCO_TOL.items():
        assert m[key] < tol, (key, m[key])
    x, y = res.series["x"][-1], res.series["y"][-1]
    v = sc.vehicle
    assert 0 < x - v.rear_overhang and x + v.wheelbase + v.front_overhang < sc.slot.length
    assert 0 < y - v.width / 2 and y + v.width / 2 < sc.slot.depth
    for key in ("max_slip_angle_rad", "max_wheel_speed_slip", "real_time_factor"):
        assert math.isfinite(m[key])
    assert m["max_wheel_steer_tracking_error_rad"] < 0.05


@pytest.mark.mujoco
def test_mujoco_matches_kinematic_closely(parked):
    sc, res = parked["paper", "mpc"]
    kin = track(TrackRequest(sc, "mpc"))
    assert abs(res.metrics["max_lateral_error_m"] - kin.metrics["max_lateral_error_m"]) < 0.01


@pytest.mark.mujoco
def test_obstacle_on_the_path_is_a_collision():
    sc = get_scenario("paper")
    m = load_model(sc)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "car_behind")
    m.geom_pos[g][:2] = (3.0, 2.3)  # into the slot, across the path
    pr = plan(sc)
    res = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=pr, plant_options={"model": m}))
    assert res.status is Status.COLLISION
    assert "car_behind" in res.reason
    assert res.info["collision_geoms"][1] == "car_behind"


@pytest.mark.mujoco
def test_a_contact_between_control_instants_is_latched():
    """A 4 mm post just inside the circle the body's outer front corner sweeps at full lock:
    the corner grazes it for a few physics steps between two 50 ms control instants, which
    see no contact; the per-step latch records it."""
    sc = get_scenario("paper")
    car, pr, start, dt, n = sc.vehicle, plan(sc), (8.0, 12.0, 0.0), 0.05, 60

    def body_corner(plant):  # the front section's front right corner, world x, y
        g = mujoco.mj_name2id(plant.m, mujoco.mjtObj.mjOBJ_GEOM, "front_collision")
        sx, sy, _ = plant.m.geom_size[g]
        return (plant.d.geom_xpos[g] + plant.d.geom_xmat[g].reshape(3, 3)
                @ np.array([sx, -sy, 0.0]))[:2]

    def drive(plant, on_instant):
        for k in range(n):
            on_instant(k)
            plant.observe()
            plant.clearance()
            plant.advance(car.max_steer, 0.3, 0.0, dt)

    free = MujocoPlant(sc, pr, start)
    corners = []
    drive(free, lambda k: corners.append(body_corner(free)))
    (ax, ay), (bx, by), (cx, cy) = corners[50:53]  # circle through three instants
    den = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay)
          + (cx**2 + cy**2) * (ay - by)) / den
    uy = ((ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx)
          + (cx**2 + cy**2) * (bx - ax)) / den
    rho = math.hypot(ax - ux, ay - uy) - 0.001  # 1 mm inside the swept circle
    phi = 0.5 * (math.atan2(by - uy, bx - ux) + math.atan2(cy - uy, cx - ux))
    px, py = ux + rho * math.cos(phi), uy + rho * math.sin(phi)
    m = load_model(sc)
    post = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "car_ahead_cabin")
    m.geom_pos[post], m.geom_size[post] = (px, py, 0.5), (0.002, 0.002, 0.5)
    plant = MujocoPlant(sc, pr, start, model=m)
    plant._by_obstacle = [((px - 0.002, px + 0.002, py - 0.002, py + 0.002) if o == post
                           else box, o, geoms) for box, o, geoms in plant._by_obstacle]
    at_instants = []
    drive(plant, lambda k: at_instants.append(
        post in plant.d.contact.geom.ravel().tolist()))
    assert not any(at_instants)  # the control instants never see it
    assert plant.collision is not None and plant.collision[1] == "car_ahead"  # its cabin
    assert 51 * dt < plant.collision[2] < 52 * dt
    assert plant.fault()[0] is Status.COLLISION


@pytest.mark.mujoco
@pytest.mark.parametrize("options", [{"timestep": 0.5}])
def test_instability_is_diverged_not_an_exception(options):
    sc = get_scenario("paper")
    res = track(TrackRequest(sc, "mpc", sim="mujoco", plant_options=options))
    assert res.status is Status.DIVERGED


@pytest.mark.mujoco
@pytest.mark.parametrize("where", ["qvel", "drive"])
def test_a_non_finite_value_is_diverged(where):
    sc = get_scenario("paper")
    pr = plan(sc)
    plant = MujocoPlant(sc, pr, (*pr.start, 0.0))
    assert plant.fault() is None
    if where == "qvel":
        plant.d.qvel[0] = np.nan
    plant.advance(0.0, np.nan if where == "drive" else 0.0, 0.0, 0.05)
    status, reason = plant.fault()
    assert status is Status.DIVERGED
    assert ("BADQVEL" if where == "qvel" else "BADCTRL") in reason


@pytest.mark.mujoco
def test_absurd_gains_diverge():
    sc = get_scenario("paper")
    m = load_model(sc)
    for n in ("steer_left", "steer_right"):
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
        m.actuator_gainprm[a][0] = 1e12
        m.actuator_biasprm[a][1] = -1e12
    res = track(TrackRequest(sc, "mpc", sim="mujoco", plant_options={"model": m}))
    assert res.status is Status.DIVERGED


@pytest.mark.mujoco
def test_same_seed_same_qpos_sequence():
    sc = get_scenario("apollo-kit")
    pr = plan(sc)
    a = track(TrackRequest(sc, "pp", sim="mujoco", plan_result=pr, seed=3)).info["plant"].qpos_log
    b = track(TrackRequest(sc, "pp", sim="mujoco", plan_result=pr, seed=3)).info["plant"].qpos_log
    assert len(a) == len(b) > 100
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.mujoco
@pytest.mark.slow
def test_video_decodes_with_expected_frames(tmp_path):
    import imageio.v3 as iio

    sc = get_scenario("apollo-kit")
    out = tmp_path / "kit.mp4"
    res = track(TrackRequest(sc, "pp", sim="mujoco", plant_options={"video": str(out),
                                                                    "camera": "chase"}))
    assert res.status is Status.OK
    assert res.info["video"] == str(out)
    frames = iio.imread(out, index=None)
    duration = res.series["t"][-1] + 0.05  # the last control period is simulated too
    assert frames.shape[1:] == (480, 640, 3)
    from parksuite.sim.physics.video import FPS

    assert abs(frames.shape[0] - (math.floor(duration * FPS) + 1)) <= 2
    # not blank: each frame has contrast, and the car moves between first and last
    assert min(f.std() for f in frames[::20]) > 10
    assert np.abs(frames[0].astype(float) - frames[-1].astype(float)).mean() > 1
    assert not list(tmp_path.glob(".*partial*"))


@pytest.mark.mujoco
@pytest.mark.slow
@pytest.mark.subprocess
def test_bad_gl_backend_is_one_line_error(tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, "MUJOCO_GL": "bogus"}
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "track", "--sim", "mujoco",
                        "--video", str(tmp_path / "v.mp4")], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "MUJOCO_GL" in r.stderr
    assert "Traceback" not in r.stderr
