"""Benchmark: the headless MuJoCo closed loop of ``paper`` and off-screen rendering.

Prints the median real-time factor of the MPC and pure-pursuit loops in MuJoCo over several
runs, against the kinematic MPC loop (the baseline, run in the same process), the share of a
MuJoCo-MPC run spent in physics, and the median frame rate of rendering 640x480 frames with the
``top`` camera (render only, and render + H.264 encode).
"""

from __future__ import annotations

import statistics
import tempfile
import time

from sim import gl

gl.configure()

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402

from models import get_scenario  # noqa: E402
from planner import plan  # noqa: E402
from sim import track  # noqa: E402
from sim.mujoco_plant import FPS, FRAME_SIZE, MujocoPlant  # noqa: E402

REPEATS = 7


def _rtf(sc, pr, controller: str, sim: str) -> float:
    values = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res = track(sc, controller, sim=sim, plan_result=pr)
        wall = time.perf_counter() - t0
        values.append(res.metrics["duration_s"] / wall if sim == "kinematic"
                      else res.metrics["real_time_factor"])
    return statistics.median(values)


def _physics_share(sc, pr) -> float:
    """Median wall time of 9.65 s of physics alone (the paper run's duration), s."""
    times = []
    for _ in range(REPEATS):
        plant = MujocoPlant(sc, pr, (*pr.start, 0.0))
        n = round(9.65 / plant.m.opt.timestep)
        t0 = time.perf_counter()
        mujoco.mj_step(plant.m, plant.d, nstep=n)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _render_fps(sc, pr) -> tuple[float, float]:
    plant = MujocoPlant(sc, pr, (*pr.start, 0.0))
    renderer = mujoco.Renderer(plant.m, FRAME_SIZE[1], FRAME_SIZE[0])
    render, encode = [], []
    with tempfile.TemporaryDirectory() as tmp:
        writer = imageio.get_writer(f"{tmp}/b.mp4", fps=FPS, codec="libx264", quality=7,
                                    macro_block_size=8)
        for _ in range(60):
            mujoco.mj_step(plant.m, plant.d, nstep=17)
            t0 = time.perf_counter()
            renderer.update_scene(plant.d, camera="top")
            frame = renderer.render()
            t1 = time.perf_counter()
            writer.append_data(frame)
            t2 = time.perf_counter()
            render.append(t1 - t0)
            encode.append(t2 - t0)
        writer.close()
    renderer.close()
    return 1.0 / statistics.median(render), 1.0 / statistics.median(encode)


def main() -> None:
    sc = get_scenario("paper")
    pr = plan(sc)
    track(sc, "mpc", sim="mujoco", plan_result=pr)  # warm caches
    kin = _rtf(sc, pr, "mpc", "kinematic")
    mpc = _rtf(sc, pr, "mpc", "mujoco")
    pp = _rtf(sc, pr, "pp", "mujoco")
    physics = _physics_share(sc, pr)
    fps_render, fps_total = _render_fps(sc, pr)
    print(f"closed loop on paper, medians of {REPEATS} runs (real-time factor = simulated s "
          "per wall s)")
    print(f"  kinematic + MPC (baseline) : {kin:8.1f} x real time")
    print(f"  MuJoCo + MPC               : {mpc:8.1f} x real time   (target >= 100 x); "
          f"{mpc / kin:.2f} of the baseline")
    print(f"  MuJoCo + pure pursuit      : {pp:8.1f} x real time")
    print(f"  physics alone (9.65 s, 2 ms steps): {9.65 / physics:8.1f} x real time; MuJoCo + MPC "
          f"runs at {mpc / (9.65 / physics):.2f} of it")
    print(f"rendering 640x480, top camera: {fps_render:.1f} frames/s render only, "
          f"{fps_total:.1f} frames/s with H.264 encoding   (target >= 20)")


if __name__ == "__main__":
    main()
