"""Benchmark: the headless MuJoCo closed loop of ``paper`` and off-screen rendering.

Prints the median real-time factor of the MPC and pure-pursuit loops in MuJoCo, against the
kinematic MPC loop (the baseline, run in the same process) and against the same simulated time
of physics alone, and the median frame rate of rendering 640x480 frames with the ``top`` camera
(render only, and render + H.264 encode).

The machines this runs on change speed by up to 1.6x from one second to the next, so the runs
are interleaved: each round runs every variant once, and the ratios are taken within a round.
"""

from __future__ import annotations

import statistics
import tempfile
import time

from parksuite.sim.physics import gl

gl.configure()

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402

from parksuite.models import get_scenario  # noqa: E402
from parksuite.planner import plan  # noqa: E402
from parksuite.sim import track  # noqa: E402
from parksuite.sim.physics.mujoco_plant import MujocoPlant  # noqa: E402
from parksuite.sim.physics.video import FPS, FRAME_SIZE  # noqa: E402
from parksuite.sim.request import TrackRequest  # noqa: E402

ROUNDS = 15


def _rtf(sc, pr, controller: str, sim: str, steps_s: list | None = None) -> float:
    """The run's real-time factor; ``steps_s`` gets the wall time its controller's steps
    took in all (the MPC's own per-step timing, s)."""
    t0 = time.perf_counter()
    res = track(TrackRequest(sc, controller, sim=sim, plan_result=pr))
    wall = time.perf_counter() - t0
    if steps_s is not None:
        steps_s.append(float(res.series["solve_ms"].sum()) / 1e3)
    return res.metrics["duration_s"] / wall if sim == "kinematic" else res.metrics[
        "real_time_factor"]


def _physics_rtf(sc, pr, duration_s: float) -> float:
    """Real-time factor of ``duration_s`` of physics alone (the run's, stepped in one call)."""
    plant = MujocoPlant(sc, pr, (*pr.start, 0.0))
    n = round(duration_s / plant.m.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(plant.m, plant.d, nstep=n)
    return duration_s / (time.perf_counter() - t0)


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
    duration = track(TrackRequest(sc, "mpc", sim="mujoco",
                                  plan_result=pr)).metrics["duration_s"]  # warm-up
    rounds = {"kin": [], "mpc": [], "pp": [], "phys": []}
    mpc_steps_s: list[float] = []
    for _ in range(ROUNDS):
        rounds["kin"].append(_rtf(sc, pr, "mpc", "kinematic"))
        rounds["mpc"].append(_rtf(sc, pr, "mpc", "mujoco", mpc_steps_s))
        rounds["pp"].append(_rtf(sc, pr, "pp", "mujoco"))
        rounds["phys"].append(_physics_rtf(sc, pr, duration))
    med = {k: statistics.median(v) for k, v in rounds.items()}
    ratio = lambda a, b: statistics.median(  # noqa: E731
        x / y for x, y in zip(rounds[a], rounds[b], strict=True))
    # the most the MPC loop could reach with everything but physics and the MPC's own steps
    # free: physics' wall time over that plus the run's MPC steps (same round)
    cap = statistics.median(
        (duration / phys) / (duration / phys + steps)
        for phys, steps in zip(rounds["phys"], mpc_steps_s, strict=True))
    fps_render, fps_total = _render_fps(sc, pr)
    print(f"closed loop on paper, medians of {ROUNDS} interleaved rounds (real-time factor = "
          "simulated s per wall s)")
    print(f"  kinematic + MPC (baseline) : {med['kin']:8.1f} x real time")
    print(f"  MuJoCo + MPC               : {med['mpc']:8.1f} x real time   (target >= 100 x); "
          f"{ratio('mpc', 'kin'):.2f} of the baseline; slowest round {min(rounds['mpc']):.1f} x, "
          f"fastest {max(rounds['mpc']):.1f} x")
    print(f"  MuJoCo + pure pursuit      : {med['pp']:8.1f} x real time")
    print(f"  physics alone ({duration:.2f} s at 2 ms steps): {med['phys']:8.1f} x real time; "
          f"MuJoCo + MPC runs at {ratio('mpc', 'phys'):.2f} of it, pure pursuit at "
          f"{ratio('pp', 'phys'):.2f}")
    print(f"  physics + the run's own MPC steps, the rest of the loop free: {cap:.2f} of physics "
          f"alone (the most any loop with this MPC step could reach)")
    print(f"rendering 640x480, top camera: {fps_render:.1f} frames/s render only, "
          f"{fps_total:.1f} frames/s with H.264 encoding   (target >= 20)")


if __name__ == "__main__":
    main()
