"""MJCF builder: ``car.xml`` (:mod:`parksuite.models.mjcf.car`) and ``scene.xml`` from a
:class:`Scenario` (Menagerie style).

The car (its frame, chassis, wheels, steering and drive) is :mod:`parksuite.models.mjcf.car`'s; this
module places it in the scene: the ground, the slot's kerb and walls, the parked cars and any
polygon obstacles (:mod:`parksuite.models.mjcf.obstacles`), lights, cameras and the start keyframe,
and writes the model folder (:func:`write_model`). Units: m, kg, s, rad (MuJoCo's defaults).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from parksuite.models.mjcf.car import (  # noqa: F401 - the car's builder, re-exported
    BODY_HEIGHT,
    FRICTION,
    N_HINGES,
    CarGeometry,
    body_meshes,
    car_xml,
    key_qpos,
)
from parksuite.models.mjcf.obstacles import polygon_obstacles
from parksuite.models.mjcf.text import numbers as _f
from parksuite.models.mjcf.text import xml_text
from parksuite.models.scenario import Box, Scenario

# The ground plane's render grid, m (its third size: rendering only, no effect on contact).
# MuJoCo draws a plane as a grid of quads of this spacing, which pays off only under spot
# lights; under the scenes' directional sun and headlight a 2 m grid renders the same frames
# to the pixel as a 0.1 m one (top camera; one grey level at a few pixels of the chase view)
# in 0.3-0.5 of the time on Mesa llvmpipe.
GROUND_GRID_M = 2.0


def _obstacle(box: Box, height: float, material: str) -> str:
    cx, cy = (box.xmin + box.xmax) / 2, (box.ymin + box.ymax) / 2
    sx, sy = (box.xmax - box.xmin) / 2, (box.ymax - box.ymin) / 2
    return (f'    <geom name="{xml_text(box.name)}" class="obstacle" '
            f'pos="{_f(cx, cy, height / 2)}" size="{_f(sx, sy, height / 2)}" '
            f'material="{material}"/>')


def start_pose(scenario: Scenario) -> tuple[float, float, float]:
    """The scenario's start (rear axle, heading) in the world (mirrored on the left side)."""
    (x, y), m = scenario.start, scenario.mirror
    return (x, m * y, m * scenario.start_yaw)


def goal_pose(scenario: Scenario) -> tuple[float, float, float]:
    (x, y), m = scenario.goal, scenario.mirror
    return (x, m * y, m * scenario.goal_yaw)


def scene_xml(scenario: Scenario, car_file: str = "car.xml") -> str:
    """Ground, slot lines, kerb, parked cars and cameras around ``car_file``; keyframes
    ``start`` and ``goal`` with the car at the scenario's start and goal."""
    if scenario.layout == "scene":
        return _scene_layout_xml(scenario, car_file)
    s = scenario.slot
    m = scenario.mirror  # -1: the slot on the left, every y mirrored
    scale = scenario.vehicle.wheel_radius / 0.31
    boxes = {b.name: b for b in scenario.obstacles()}
    line_w = 0.08 * scale
    lines = []
    for name, (x0, y0, x1, y1) in {
        "line_rear": (0.0, 0.0, 0.0, s.depth),
        "line_front": (s.length, 0.0, s.length, s.depth),
        "line_lane": (-s.neighbour_length - 1.0, s.depth, s.length + s.neighbour_length + 1.0,
                      s.depth),
    }.items():
        cx, cy = (x0 + x1) / 2, m * (y0 + y1) / 2
        sx, sy = max(abs(x1 - x0) / 2, line_w / 2), max(abs(y1 - y0) / 2, line_w / 2)
        lines.append(f'    <geom name="{name}" class="marking" pos="{_f(cx, cy, 0.001)}" '
                     f'size="{_f(sx, sy, 0.001)}"/>')
    lane_y = m * (s.depth + 2.0 * scenario.vehicle.width + 1.0 * scale)
    lines.append(f'    <geom name="lane_centre" class="marking" '
                 f'pos="{_f(s.length / 2, lane_y, 0.001)}" '
                 f'size="{_f(s.length / 2 + s.neighbour_length, line_w / 2, 0.001)}" '
                 f'rgba="0.95 0.85 0.2 1"/>')
    parked_h = 1.0 * scale
    cabin = []
    for name in ("car_behind", "car_ahead"):
        b = boxes[name]
        cx, cy = (b.xmin + b.xmax) / 2, (b.ymin + b.ymax) / 2
        cabin.append(f'    <geom name="{name}_cabin" class="obstacle" '
                     f'pos="{_f(cx, cy, parked_h + 0.2 * scale)}" '
                     f'size="{_f(0.3 * (b.xmax - b.xmin), 0.45 * (b.ymax - b.ymin), 0.2 * scale)}"'
                     f' material="parked_glass"/>')
    extent = s.length + 2 * s.neighbour_length + 6.0
    # top camera: frames a strip ``view`` m wide around the slot (the start, the neighbours'
    # ends and the lane); 1.3 m of height per metre of width at MuJoCo's default 45 deg fovy
    view = s.length + 5.0 * scale
    cam_h = 1.3 * view
    label = xml_text(scenario.name)
    assets, polys = polygon_obstacles(scenario, 3.0 * BODY_HEIGHT)
    return (_head(label, car_file, (s.length / 2, m * s.depth), extent, assets) + f'''
  <worldbody>
    <light name="sun" pos="{_f(s.length / 2, m * s.depth, 20.0)}" dir="0.2 0.3 -1"
      directional="true" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <geom name="ground" type="plane" size="{_f(extent, extent, GROUND_GRID_M)}" material="asphalt"
      contype="1" conaffinity="1" condim="3" friction="{FRICTION} 0.005 0.0001"/>
{_obstacle(boxes["kerb"], s.kerb_height, "kerb") if "kerb" in boxes else ""}
{_obstacle(boxes["car_behind"], parked_h, "parked")}
{_obstacle(boxes["car_ahead"], parked_h, "parked")}
{chr(10).join(cabin)}
{chr(10).join(lines + polys)}
    <camera name="top" pos="{_f(s.length / 2 + 1.0 * scale, m * (s.depth + 0.4 * scale), cam_h)}"
      xyaxes="1 0 0 0 1 0"/>
  </worldbody>
''' + _keys(scenario))


def _head(label: str, car_file: str, centre: tuple[float, float], extent: float,
          assets: list[str]) -> str:
    """The scene's header: the car, options, visual settings, assets and defaults."""
    return f'''<mujoco model="{label} parking scene">
  <!-- Generated by parksuite.models.mjcf.scene for scenario "{label}"; see models/README.md. -->
  <include file="{car_file}"/>

  <!-- midphase off: with a handful of geoms the bounding-volume pass costs more than it saves
       (measured 15-25 % of a step); collisions are unchanged -->
  <option timestep="0.002" integrator="implicitfast" cone="elliptic">
    <flag midphase="disable"/>
  </option>

  <statistic center="{_f(centre[0], centre[1], 0.0)}" extent="{extent:.6g}"/>

  <visual>
    <!-- Off-screen rendering runs on the CPU (Mesa llvmpipe): no shadows, reflections or
         multisampling, which cost 2-5x the frame rate there; the ground's render grid is
         coarse (GROUND_GRID_M). -->
    <headlight diffuse="0.7 0.7 0.7" ambient="0.45 0.45 0.45" specular="0 0 0"/>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="0" offsamples="0"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.95 1"
      width="256" height="256"/>
    <texture name="asphalt" type="2d" builtin="checker" rgb1="0.32 0.32 0.34"
      rgb2="0.3 0.3 0.32" width="256" height="256"/>
    <material name="asphalt" texture="asphalt" texrepeat="40 40"/>
    <material name="kerb" rgba="0.7 0.7 0.68 1"/>
    <material name="parked" rgba="0.2 0.35 0.7 1" specular="0.5"/>
    <material name="parked_glass" rgba="0.15 0.2 0.25 1"/>
    <material name="wall" rgba="0.55 0.45 0.35 1"/>
    <material name="block" rgba="0.85 0.55 0.15 1"/>
{chr(10).join(assets)}
  </asset>

  <default>
    <default class="obstacle">
      <geom type="box" contype="2" conaffinity="2" material="parked"/>
    </default>
    <default class="marking">
      <geom type="box" contype="0" conaffinity="0" rgba="0.95 0.95 0.95 1"/>
    </default>
  </default>
'''


def _keys(scenario: Scenario) -> str:
    r = scenario.vehicle.wheel_radius
    return f'''
  <keyframe>
    <key name="start" qpos="{key_qpos(start_pose(scenario), r)}"/>
    <key name="goal" qpos="{key_qpos(goal_pose(scenario), r)}"/>
  </keyframe>
</mujoco>
'''


def _scene_layout_xml(scenario: Scenario, car_file: str) -> str:
    """A scene without the slot builder (layout ``scene``): its polygons, the ground around
    them and a top camera over all of them, start and goal."""
    pts = [p for ob in scenario.obstacles() for p in ob.polygon]
    pts += [scenario.start, scenario.goal]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    view = max(max(xs) - min(xs), max(ys) - min(ys)) + 4.0
    extent = view + 10.0
    assets, polys = polygon_obstacles(scenario, 3.0 * BODY_HEIGHT)
    label = xml_text(scenario.name)
    return (_head(label, car_file, (cx, cy), extent, assets) + f'''
  <worldbody>
    <light name="sun" pos="{_f(cx, cy, 20.0)}" dir="0.2 0.3 -1"
      directional="true" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <geom name="ground" type="plane" pos="{_f(cx, cy, 0.0)}"
      size="{_f(extent, extent, GROUND_GRID_M)}" material="asphalt" contype="1" conaffinity="1"
      condim="3"
      friction="{FRICTION} 0.005 0.0001"/>
{chr(10).join(polys)}
    <camera name="top" pos="{_f(cx, cy, 1.3 * view)}" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
''' + _keys(scenario))


def write_model(scenario: Scenario, folder: str | Path) -> Path:
    """Write ``car.xml``, ``scene.xml`` and the body meshes for ``scenario`` into ``folder``.

    Returns the path of ``scene.xml``. Files are replaced atomically.
    """
    folder = Path(folder)
    (folder / "assets").mkdir(parents=True, exist_ok=True)

    def put(path: Path, data: str) -> None:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        with os.fdopen(fd, "w") as fh:
            fh.write(data)
        os.replace(tmp, path)

    lower, cabin = body_meshes(scenario.vehicle)
    put(folder / "assets" / "body.obj", lower.export(file_type="obj"))
    put(folder / "assets" / "cabin.obj", cabin.export(file_type="obj"))
    put(folder / "car.xml", car_xml(scenario.vehicle, pose=start_pose(scenario)))
    put(folder / "scene.xml", scene_xml(scenario))
    return folder / "scene.xml"


def model_dir(name: str) -> Path:
    """Folder of a built-in scenario's generated model under ``models/``."""
    return Path(__file__).resolve().parent.parent / name.replace("-", "_")
