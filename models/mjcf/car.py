"""MJCF builder of the car: ``car.xml`` and its body meshes from a :class:`Vehicle` (Menagerie
style; the scene around it is :mod:`parksuite.models.mjcf.scene`'s).

The car's body frame ``chassis`` has its origin at the rear-axle centre, at wheel-centre height;
x forward, y left, z up. Units: m, kg, s, rad (MuJoCo's defaults).

- Chassis: three collision boxes that together are the outline of paper Eq. (2) (length
  l_f + l + l_r, width W), each from its ground clearance in the vehicle table to
  ``BODY_HEIGHT``: ``rear_collision`` (rear bumper to rear axle), ``body_collision`` (between
  the axles) and ``front_collision`` (front axle to front bumper), so that a kerb lower than a
  bumper passes under it and still meets the tyres (the 2.5-D rule of
  :mod:`parksuite.planner.geometry.car_parts`); the mass sits at 55 % of the
  wheelbase and ``COM_HEIGHT`` above the ground, with the inertia of a solid box of the body's
  size; the visual body is a trimesh mesh (lower body and cabin).
- Wheels: ellipsoids with semi-axes (r, w / 2, r) and condim 3 (they track the bicycle model
  within 0.1 % of turn radius; cylinders scrub and run about 5x slower); solid-cylinder inertia.
- Front wheels hang from steering knuckles (hinges about z, joints ``steer_left`` and
  ``steer_right``); their servos integrate a commanded steer rate (``dyntype="integrator"``,
  ``ctrlrange`` = the per-wheel rate limit: the inner wheel's largest rate at the steering
  limit, :func:`steer_rate_headroom` times the bicycle rate, plus 5 %), so the wheel angle
  follows a ramp, never a step.
- Rear-wheel drive through a fixed tendon (an open differential: each rear wheel gets half of
  the ``drive`` torque); viscous brakes on all four wheels (torque = -ctrl k_b omega).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parksuite.models.ackermann import ackermann, steer_rate_headroom
from parksuite.models.deferred import Deferred
from parksuite.models.mjcf.text import numbers as _f
from parksuite.models.scenario import Vehicle

GROUND_CLEARANCE = 0.12  # m, paper-car scale; scaled by wheel radius for other cars
BODY_HEIGHT = 1.45  # m
COM_HEIGHT = 0.55  # m
WHEEL_MASS_SHARE = 0.012  # of the kerb mass, per wheel (18 kg for 1,500 kg)
KNUCKLE_MASS_SHARE = 0.002  # of the kerb mass, per knuckle
DRIVE_ACCEL = 3.0  # m/s^2 at full drive; sets the drive gear
BRAKE_DECEL = 6.0  # m/s^2 at full brake already at BRAKE_SPEED; sets the brake gain
BRAKE_SPEED = 0.1  # m/s (a viscous brake weakens as the car slows: make it bite early)
STEER_BANDWIDTH = 200.0  # rad/s, natural frequency of the critically damped steering servo
STEER_RATE_MARGIN = 0.05  # per-wheel servo rate limit above the inner wheel's largest need
FRICTION = 1.0  # tyre-road sliding friction coefficient

trimesh = Deferred("trimesh")  # only the car's meshes need it



@dataclass(frozen=True)
class CarGeometry:
    """Derived sizes of the car model (m, kg)."""

    vehicle: Vehicle

    @property
    def scale(self) -> float:
        return self.vehicle.wheel_radius / 0.31

    @property
    def body_bottom(self) -> float:
        return GROUND_CLEARANCE * self.scale - self.vehicle.wheel_radius

    @property
    def body_top(self) -> float:
        return BODY_HEIGHT * self.scale - self.vehicle.wheel_radius

    @property
    def wheel_mass(self) -> float:
        return WHEEL_MASS_SHARE * self.vehicle.mass

    @property
    def knuckle_mass(self) -> float:
        return KNUCKLE_MASS_SHARE * self.vehicle.mass

    @property
    def chassis_mass(self) -> float:
        return self.vehicle.mass - 4 * self.wheel_mass - 2 * self.knuckle_mass


def _box_inertia(m: float, lx: float, ly: float, lz: float) -> tuple[float, float, float]:
    return (m * (ly**2 + lz**2) / 12, m * (lx**2 + lz**2) / 12, m * (lx**2 + ly**2) / 12)


def _pose_attrs(pose: tuple[float, float, float], z: float) -> str:
    x, y, yaw = pose
    return (f'pos="{_f(x, y, z)}" quat="{_f(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))}"')


def key_qpos(pose: tuple[float, float, float], z: float) -> str:
    """A keyframe's qpos: the free joint at ``pose`` (rear axle, wheel-centre height), the
    steering and wheel hinges at 0 (``N_HINGES`` of them)."""
    x, y, yaw = pose
    return _f(x, y, z, math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2), *([0.0] * N_HINGES))


N_HINGES = 6  # two steering joints, four wheel spins: qpos of the car beyond its free joint


@dataclass(frozen=True)
class CarDynamics:
    """The car's masses, inertias and actuator gains as the MJCF writes them (SI units)."""

    chassis_mass: float  # kg
    chassis_inertia: tuple[float, float, float]  # kg m^2, about x, y, z
    wheel_mass: float  # kg
    wheel_axle_inertia: float  # about its axle, kg m^2
    wheel_other_inertia: float  # about the other two axes, kg m^2
    knuckle_inertia: float  # kg m^2, each axis
    armature: float  # the steering joint's armature, kg m^2
    steer_kp: float  # the steering servo's position gain, N m / rad
    steer_kv: float  # its velocity gain, N m s / rad
    steer_rate: float  # the servo's rate limit (its ctrlrange), rad/s
    steer_range: float  # the steering joint's range, rad
    drive_gear: float  # N m total at ctrl = 1
    brake_gain: float  # N m s / rad per wheel
    com: tuple[float, float]  # centre of mass x, z in the chassis frame, m


def car_dynamics(vehicle: Vehicle) -> CarDynamics:
    """:class:`CarDynamics` of ``vehicle``: the steering servo critically damped at
    ``STEER_BANDWIDTH`` (a ramp lags by kv / kp = 2 / bandwidth seconds), its rate limit the
    car's with ``STEER_RATE_MARGIN`` and the Ackermann headroom."""
    v, g = vehicle, CarGeometry(vehicle)
    r, w, wb = v.wheel_radius, v.wheel_width, v.wheelbase
    mw = g.wheel_mass
    iw_other = mw * (3 * r * r + w * w) / 12
    knuckle_i = g.knuckle_mass * (0.1 * g.scale) ** 2  # kg m^2, a 0.1 m radius of gyration
    armature = 0.5 * knuckle_i
    steer_inertia = knuckle_i + armature + iw_other  # about the kingpin, kg m^2
    return CarDynamics(
        chassis_mass=g.chassis_mass,
        chassis_inertia=_box_inertia(g.chassis_mass, v.length, v.width, BODY_HEIGHT * g.scale),
        wheel_mass=mw, wheel_axle_inertia=0.5 * mw * r * r, wheel_other_inertia=iw_other,
        knuckle_inertia=knuckle_i, armature=armature,
        steer_kp=steer_inertia * STEER_BANDWIDTH**2,
        steer_kv=2.0 * steer_inertia * STEER_BANDWIDTH,
        steer_rate=(1.0 + STEER_RATE_MARGIN) * steer_rate_headroom(v) * v.max_steer_rate,
        steer_range=ackermann(v.max_steer, wb, v.track_width)[0] + 0.05,
        drive_gear=v.mass * DRIVE_ACCEL * r,
        brake_gain=v.mass * BRAKE_DECEL * r * r / (4 * BRAKE_SPEED),
        com=(0.55 * wb, COM_HEIGHT * g.scale - r))


def _indent(text: str, n: int) -> str:
    return "\n".join(" " * n + line for line in text.splitlines())


def _wheel_xml(dyn: CarDynamics, name: str, pos: tuple[float, float, float]) -> str:
    io, ia = dyn.wheel_other_inertia, dyn.wheel_axle_inertia
    return (f'<body name="wheel_{name}" pos="{_f(*pos)}">\n'
            f'  <inertial pos="0 0 0" mass="{dyn.wheel_mass:.6g}" '
            f'diaginertia="{_f(io, ia, io)}"/>\n'
            f'  <joint name="wheel_{name}" class="wheel"/>\n'
            f'  <geom name="tyre_{name}" class="tyre"/>\n'
            f'  <geom name="rim_{name}" class="rim"/>\n'
            f'</body>')


def _wheels_xml(vehicle: Vehicle, dyn: CarDynamics) -> str:
    """The rear wheels and the front knuckles with their wheels, indented into the chassis."""
    g, half_t, wb = CarGeometry(vehicle), vehicle.track_width / 2, vehicle.wheelbase
    ki = dyn.knuckle_inertia

    def knuckle(side: str, y: float, wname: str) -> str:
        inner = _wheel_xml(dyn, wname, (0.0, 0.0, 0.0)).replace("\n", "\n  ")
        return (f'<body name="knuckle_{side}" pos="{_f(wb, y, 0.0)}">\n'
                f'  <inertial pos="0 0 0" mass="{g.knuckle_mass:.6g}" '
                f'diaginertia="{_f(ki, ki, ki)}"/>\n'
                f'  <joint name="steer_{side}" class="steer"/>\n'
                f'  {inner}\n'
                f'</body>')

    return "\n".join([
        _indent(_wheel_xml(dyn, "rl", (0.0, half_t, 0.0)), 6),
        _indent(_wheel_xml(dyn, "rr", (0.0, -half_t, 0.0)), 6),
        _indent(knuckle("left", half_t, "fl"), 6),
        _indent(knuckle("right", -half_t, "fr"), 6),
    ])


def _sections_xml(vehicle: Vehicle) -> str:
    """The collision boxes of the rear overhang, the body and the front overhang, each from
    its own ground clearance up to the body's top."""
    v, g, r, wb = vehicle, CarGeometry(vehicle), vehicle.wheel_radius, vehicle.wheelbase
    return "\n".join(
        f'      <geom name="{n}" class="body_collision" '
        f'pos="{_f((a + b) / 2, 0.0, (c - r + g.body_top) / 2)}" '
        f'size="{_f((b - a) / 2, v.width / 2, (g.body_top - c + r) / 2)}"/>'
        for n, a, b, c in (("rear_collision", -v.rear_overhang, 0.0,
                            v.rear_overhang_clearance_m),
                           ("body_collision", 0.0, wb, v.body_clearance_m),
                           ("front_collision", wb, wb + v.front_overhang,
                            v.front_overhang_clearance_m)))


def _defaults_xml(vehicle: Vehicle, dyn: CarDynamics) -> str:
    """The car's default classes: collision boxes, visuals, wheels, tyres (their contact),
    rims, the steering joints and servos, the brakes."""
    r, w = vehicle.wheel_radius, vehicle.wheel_width
    kp, kv, rate, steer_range = dyn.steer_kp, dyn.steer_kv, dyn.steer_rate, dyn.steer_range
    armature, brake_gain = dyn.armature, dyn.brake_gain
    return f'''  <default>
    <default class="car">
      <geom contype="0" conaffinity="0"/>
      <default class="body_collision">
        <geom type="box" contype="2" conaffinity="0" group="3" rgba="0.8 0.2 0.2 0.3"/>
      </default>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0" damping="0.5" armature="0.05"/>
      </default>
      <default class="tyre">
        <geom type="ellipsoid" size="{_f(r, w / 2, r)}" contype="1" conaffinity="3" condim="3"
          friction="{FRICTION} 0.005 0.0001" material="rubber" mass="0"/>
      </default>
      <default class="rim">
        <geom type="cylinder" size="{_f(0.6 * r, w / 2 + 0.002)}" euler="1.5708 0 0"
          contype="0" conaffinity="0" group="2" material="alloy" mass="0"/>
      </default>
      <default class="steer">
        <joint type="hinge" axis="0 0 1" range="{_f(-steer_range, steer_range)}" limited="true"
          armature="{armature:.6g}"/>
      </default>
      <default class="steer_servo">
        <general dyntype="integrator" gaintype="fixed" gainprm="{kp:.6g}" biastype="affine"
          biasprm="{_f(0.0, -kp, -kv)}" ctrlrange="{_f(-rate, rate)}" actlimited="true"
          actrange="{_f(-steer_range, steer_range)}"/>
      </default>
      <default class="brake">
        <general gaintype="affine" gainprm="{_f(0.0, 0.0, -brake_gain)}" ctrlrange="0 1"/>
      </default>
'''


def car_xml(vehicle: Vehicle, mesh_file: str = "assets/body.obj",
            cabin_file: str = "assets/cabin.obj",
            pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> str:
    """The car as an MJCF fragment (``<mujoco model="car">`` with its own defaults), its rear
    axle at ``pose`` (x m, y m, yaw rad): where it spawns when the scene is opened."""
    v, g, dyn = vehicle, CarGeometry(vehicle), car_dynamics(vehicle)
    r, wb = v.wheel_radius, v.wheelbase
    (com_x, com_z), (ixx, iyy, izz) = dyn.com, dyn.chassis_inertia
    sections, bodies, defaults = _sections_xml(v), _wheels_xml(v, dyn), _defaults_xml(v, dyn)
    excludes = "\n".join(
        f'    <exclude name="exclude_chassis_{b}" body1="chassis" body2="{b}"/>'
        for b in ("wheel_rl", "wheel_rr", "knuckle_left", "knuckle_right", "wheel_fl",
                  "wheel_fr"))
    brakes = "\n".join(
        f'    <general name="brake_{n}" class="brake" joint="wheel_{n}"/>'
        for n in ("fl", "fr", "rl", "rr"))
    mc, drive_gear = dyn.chassis_mass, dyn.drive_gear
    return f'''<mujoco model="car">
  <!-- Generated by parksuite.models.mjcf.car from the scenario's Vehicle; see models/README.md. -->
  <compiler angle="radian" meshdir="."/>

  <asset>
    <mesh name="body" file="{mesh_file}"/>
    <mesh name="cabin" file="{cabin_file}"/>
    <material name="paint" rgba="0.75 0.1 0.1 1" specular="0.6" shininess="0.6"/>
    <material name="glass" rgba="0.15 0.2 0.25 0.9" specular="0.9" shininess="0.9"/>
    <material name="rubber" rgba="0.08 0.08 0.08 1"/>
    <material name="alloy" rgba="0.7 0.7 0.72 1" specular="0.8"/>
  </asset>

{defaults}    </default>
  </default>

  <worldbody>
    <body name="chassis" childclass="car" {_pose_attrs(pose, r)}>
      <freejoint name="root"/>
      <inertial pos="{_f(com_x, 0.0, com_z)}" mass="{mc:.6g}"
        diaginertia="{_f(ixx, iyy, izz)}"/>
      <site name="rear_axle" pos="0 0 0" size="0.05" rgba="1 1 0 1"/>
{sections}
      <geom name="body_visual" class="visual" mesh="body" material="paint"/>
      <geom name="cabin_visual" class="visual" mesh="cabin" material="glass"/>
      <camera name="chase" mode="targetbody" target="chassis"
        pos="{_f(wb + 6.0 * g.scale, 3.5 * g.scale, 3.5 * g.scale)}"/>
{bodies}
    </body>
  </worldbody>

  <contact>
{excludes}
  </contact>

  <tendon>
    <fixed name="rear_differential">
      <joint joint="wheel_rl" coef="0.5"/>
      <joint joint="wheel_rr" coef="0.5"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="steer_left" class="steer_servo" joint="steer_left"/>
    <general name="steer_right" class="steer_servo" joint="steer_right"/>
    <motor name="drive" tendon="rear_differential" gear="{drive_gear:.6g}" ctrlrange="-1 1"/>
{brakes}
  </actuator>

  <sensor>
    <framepos name="rear_axle_pos" objtype="site" objname="rear_axle"/>
    <velocimeter name="rear_axle_vel" site="rear_axle"/>
    <jointpos name="steer_left_pos" joint="steer_left"/>
    <jointpos name="steer_right_pos" joint="steer_right"/>
  </sensor>
</mujoco>
'''


# --------------------------------------------------------------------------- meshes

def body_meshes(vehicle: Vehicle):
    """(lower body, cabin) as trimesh meshes in the chassis frame."""
    v, g = vehicle, CarGeometry(vehicle)
    front, rear = v.wheelbase + v.front_overhang, -v.rear_overhang
    hw = v.width / 2
    z0, z1 = g.body_bottom + 0.02 * g.scale, g.body_bottom + 0.62 * g.scale
    chamfer = 0.12 * g.scale
    pts = []
    for x in (rear, front):
        inset = chamfer if x == front else 0.5 * chamfer
        xi = x - inset if x == front else x + inset
        for y in (-hw, hw):
            pts += [(x, y * 0.96, z0 + chamfer), (xi, y, z0), (x, y * 0.96, z1 - chamfer),
                    (xi, y * 0.98, z1)]
    lower = trimesh.convex.convex_hull(np.array(pts))
    c0, c1 = rear + 0.30 * v.length, rear + 0.72 * v.length
    top = g.body_top
    cab = []
    for y in (-hw * 0.9, hw * 0.9):
        cab += [(c0, y, z1), (c1, y, z1)]
    for y in (-hw * 0.78, hw * 0.78):
        cab += [(c0 + 0.12 * v.length, y, top), (c1 - 0.18 * v.length, y, top)]
    cabin = trimesh.convex.convex_hull(np.array(cab))
    return lower, cabin
