"""Off-screen video of a MuJoCo run: frames rendered at ``FPS`` while the plant steps, with the
planned path and the driven trace drawn into the scene, written to MP4 (H.264) atomically."""

from __future__ import annotations

import os
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from tqdm import tqdm

from parksuite.sim.physics import gl

gl.check()  # before MuJoCo reads MUJOCO_GL at import

import mujoco  # noqa: E402

from parksuite.planner import PlanResult  # noqa: E402

FRAME_SIZE = (640, 480)  # px, width x height
FPS = 20  # frames per second of simulated time (rendering on the CPU costs ~10-20 ms a frame)
# The planned path and the driven trace are drawn as chains of capsules, and on the CPU
# renderer each drawn geom costs ~0.15 ms a frame whatever its size: a plan is drawn through
# points no more than PLAN_TURN_RAD of heading and PLAN_STEP_M of travel apart (the chord then
# lies within about PLAN_STEP_M * PLAN_TURN_RAD / 8 = 7.5 mm of the path), the trace in at
# most TRACE_SEGMENTS pieces.
PLAN_TURN_RAD = 0.06  # rad
PLAN_STEP_M = 1.0  # m
TRACE_SEGMENTS = 50


def drawn_points(yaw: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Indices of the path samples (heading ``yaw`` rad, travel ``s`` m) a drawing goes
    through: the first, then each one at least ``PLAN_TURN_RAD`` of heading or ``PLAN_STEP_M``
    of travel past the last kept, and the last."""
    keep = [0]
    yaw_l, s_l = yaw.tolist(), s.tolist()
    for i in range(1, len(yaw_l) - 1):
        turn = abs((yaw_l[i] - yaw_l[keep[-1]] + np.pi) % (2 * np.pi) - np.pi)
        if turn >= PLAN_TURN_RAD or s_l[i] - s_l[keep[-1]] >= PLAN_STEP_M:
            keep.append(i)
    if len(yaw_l) > 1:
        keep.append(len(yaw_l) - 1)
    return np.array(keep)


class Video:
    """Off-screen MP4 of the run, with the planned path and the driven trace drawn."""

    def __init__(self, plant, path: str, camera: str, plan_result: PlanResult,
                 progress: bool, fps: float | None = None) -> None:
        self.fps = fps or FPS
        self.plant, self.path, self.camera = plant, str(path), camera
        try:
            self.renderer = mujoco.Renderer(plant.m, FRAME_SIZE[1], FRAME_SIZE[0],
                                            max_geom=20000)
        except Exception as exc:  # noqa: BLE001 - any GL failure becomes one clear error
            raise gl.renderer_error(exc) from None
        Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        self._tmp = str(Path(self.path).with_name(f".{Path(self.path).stem}.partial.mp4"))
        self.writer = imageio.get_writer(self._tmp, fps=self.fps, codec="libx264", quality=7,
                                         macro_block_size=8)
        z = 0.02
        pts = []
        for seg in plan_result.path_segments:  # every segment of the manoeuvre
            p = seg.path
            keep = drawn_points(p.yaw, p.s)
            pts.append(np.stack([p.x[keep], p.y[keep], np.full(keep.size, z)], axis=1))
        self.plan_pts = np.concatenate(pts)
        self.trace: list[np.ndarray] = []
        self.next_frame = plant.d.time
        self.frames = 0
        self.bar = None
        if progress:
            self.bar = tqdm(desc="rendering", unit="frame", leave=False)
        self._grab()

    def step(self, n: int, latch: bool = False) -> None:
        """``n`` physics steps, grabbing frames on the way; with ``latch``, one at a time with
        the plant's contact latch after each."""
        m, d, h = self.plant.m, self.plant.d, self.plant.step_s
        end = d.time + n * h - 1e-9
        while d.time < end:
            # up to the next frame, never past the period (end is a hair before its last step)
            k = max(1, min(round((self.next_frame - d.time) / h), round((end - d.time) / h)))
            if latch and self.plant.collision is None:
                for _ in range(k):
                    mujoco.mj_step(m, d)
                    self.plant.latch_contact()
            else:
                mujoco.mj_step(m, d, nstep=k)
            if d.time >= self.next_frame - 1e-9:
                self._grab()

    def _line(self, scn, a: np.ndarray, b: np.ndarray, rgba, width: float) -> None:
        if scn.ngeom >= scn.maxgeom:
            return
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, width, a, b)
        scn.ngeom += 1

    def _grab(self) -> None:
        d = self.plant.d
        pos = self.plant.rear_axle_pos
        self.trace.append(np.array([pos[0], pos[1], 0.03]))
        self.renderer.update_scene(d, camera=self.camera)
        scn = self.renderer.scene
        # line width: 0.02 m for the full-size car's 0.31 m wheels, scaled with the wheel
        w = 0.02 * self.plant.vehicle.wheel_radius / 0.31
        for a, b in zip(self.plan_pts[:-1], self.plan_pts[1:], strict=True):
            self._line(scn, a, b, (0.1, 0.4, 1.0, 1.0), w)
        tr = self.trace[:: max(1, len(self.trace) // TRACE_SEGMENTS)] + [self.trace[-1]]
        for a, b in zip(tr[:-1], tr[1:], strict=True):
            if np.linalg.norm(b - a) > 1e-6:
                self._line(scn, a, b, (1.0, 0.55, 0.0, 1.0), 1.5 * w)
        self.writer.append_data(self.renderer.render())
        self.frames += 1
        self.next_frame += 1.0 / self.fps
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> str:
        self.writer.close()
        self.renderer.close()
        if self.bar is not None:
            self.bar.close()
        os.replace(self._tmp, self.path)
        return self.path
