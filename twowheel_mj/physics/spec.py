"""The vehicle's MjSpec: ``models/scene.xml`` loaded and a `VehicleParams` written into it.

No MJCF is built from strings: the one model file is edited through ``mujoco.MjSpec``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from twowheel_mj.physics.chassis import box_inertia, chassis_plate
from twowheel_mj.physics.names import (
    CASTER_GEOM,
    CASTER_ZONE_SITE,
    CHASSIS_BODY,
    CHASSIS_GEOM,
    LEFT_MOTOR,
    LEFT_WHEEL_BODY,
    LEFT_WHEEL_GEOM,
    LEFT_WHEEL_VISUAL,
    LEFT_ZONE_SITE,
    RIGHT_MOTOR,
    RIGHT_WHEEL_BODY,
    RIGHT_WHEEL_GEOM,
    RIGHT_WHEEL_VISUAL,
    RIGHT_ZONE_SITE,
)
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.utils.resources import models_dir

__all__ = ["CASTER_DMIN", "TOUCH_ZONE_SCALE", "make_model", "make_spec", "scene_path"]

# Touch-sensor zones are spheres this many wheel (caster) radii across the body's centre: they
# hold the contact points of any collision shape (a cylinder's rim edges lie within 1.1 r).
TOUCH_ZONE_SCALE = 1.25

CASTER_DMIN = 0.5
"""The caster contact's impedance at zero penetration (solimp dmin; the wheels keep 0.99).

With dmin = 0.99 the impedance is nearly the same at every depth, so the contact's force does not
fade as its penetration shrinks: under the pitching torque of an acceleration the caster was
pushed out until its distance crossed zero while it still carried 650 N, the contact vanished,
the chassis fell for one step and landed 60 um deep at three times the load, every 18 ms (the
caster unloaded in 7% of the steps, the normal forces' sum off m g by 47%). From 0.5 the
impedance rises to dmax over the solimp width, the force tapers to zero with the depth, and the
sum stays within 1.1% of m g on the same ramp (docs/contact_model.md). The caster is frictionless,
so its softness moves no wheel: the rolling radius, and every no-slip result, stay the wheels'."""

_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}
_GEOM_TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
}


def scene_path() -> str:
    """Path of ``models/scene.xml`` (vehicle plus floor, light and cameras)."""
    return str(models_dir() / "scene.xml")


def make_spec(params: VehicleParams | None = None) -> mujoco.MjSpec:
    """Loads ``models/scene.xml`` and writes ``params`` into the spec.

    Args:
        params: The variant; ``None`` means ``VehicleParams()`` (the paper's vehicle).

    Returns:
        An uncompiled ``mujoco.MjSpec`` of the scene with the vehicle.
    """
    p = VehicleParams() if params is None else params
    spec = mujoco.MjSpec.from_file(scene_path())

    spec.option.timestep = p.timestep
    spec.option.integrator = _INTEGRATORS[p.integrator]
    spec.option.cone = _CONES[p.cone]
    spec.option.impratio = p.impratio

    r = p.wheel_radius
    chassis = spec.body(CHASSIS_BODY)
    chassis.pos = [0.0, 0.0, r]
    chassis.mass = p.chassis_mass
    chassis.ipos = [p.com_offset, 0.0, p.com_height - r]
    plate_centre, plate_size = chassis_plate(p)
    chassis.inertia = box_inertia(p.chassis_mass, plate_size)
    plate = spec.geom(CHASSIS_GEOM)
    plate.pos = plate_centre
    plate.size = plate_size / 2

    # mjsGeom.solimp has 5 entries: (dmin, dmax, width, midpoint, power); keep MuJoCo's 0.5, 2.
    solimp = [*p.solimp, 0.5, 2.0]
    caster = spec.geom(CASTER_GEOM)
    caster.pos = [p.caster_offset, 0.0, p.caster_radius - r]
    caster.size = [p.caster_radius, 0.0, 0.0]
    caster.solref = p.solref
    caster.solimp = [CASTER_DMIN, *solimp[1:]]
    caster_zone = spec.site(CASTER_ZONE_SITE)
    caster_zone.pos = caster.pos
    caster_zone.size = [TOUCH_ZONE_SCALE * p.caster_radius, 0.0, 0.0]

    for body_name, side, visual_name, geom_name, zone_name, scale in (
        (LEFT_WHEEL_BODY, 1.0, LEFT_WHEEL_VISUAL, LEFT_WHEEL_GEOM, LEFT_ZONE_SITE,
         p.left_wheel_radius_scale),
        (RIGHT_WHEEL_BODY, -1.0, RIGHT_WHEEL_VISUAL, RIGHT_WHEEL_GEOM, RIGHT_ZONE_SITE,
         p.right_wheel_radius_scale),
    ):  # fmt: skip
        # A mis-built wheel (scale != 1) keeps its contact on the floor: its centre moves by
        # r_i - r, so the chassis stays level at the nominal axle height r.
        r_i = r * scale
        disc = p.wheel_mass * np.array(
            [(3 * r_i * r_i + p.wheel_width**2) / 12, r_i * r_i / 2,
             (3 * r_i * r_i + p.wheel_width**2) / 12]
        )  # fmt: skip
        wheel = spec.body(body_name)
        wheel.pos = [0.0, side * p.half_width, r_i - r]
        wheel.mass = p.wheel_mass
        wheel.inertia = disc
        spec.geom(visual_name).size = [r_i, p.wheel_width / 2, 0.0]
        spec.site(zone_name).size = [TOUCH_ZONE_SCALE * r_i, 0.0, 0.0]
        geom = spec.geom(geom_name)
        geom.type = _GEOM_TYPES[p.wheel_geom]
        geom.size = {
            "sphere": [r_i, 0.0, 0.0],
            "ellipsoid": [r_i, r_i, p.wheel_width / 2],
            "cylinder": [r_i, p.wheel_width / 2, 0.0],
        }[p.wheel_geom]
        geom.friction = [p.friction, geom.friction[1], geom.friction[2]]
        geom.solref = p.solref
        geom.solimp = solimp

    for name in (LEFT_MOTOR, RIGHT_MOTOR):
        act = spec.actuator(name)
        # A velocity servo: force = kv * ctrl - kv * qvel (gainprm[0] = kv, biasprm[2] = -kv).
        kv, torque = p.servo_gain, p.servo_torque_limit
        act.gainprm[0] = kv
        act.biasprm[2] = -kv
        act.forcerange = [-torque, torque]
        act.ctrlrange = [-p.max_wheel_speed, p.max_wheel_speed]
    return spec


def make_model(params: VehicleParams | None = None, *, textures: bool = True) -> mujoco.MjModel:
    """Compiles :func:`make_spec` (``None`` means the paper's vehicle).

    Args:
        params: The variant.
        textures: False leaves out the scene's textures (the sky and the floor's checker, 5 MB
            of texels that MuJoCo generates at compile time): for models that are stepped and
            never drawn, such as a sweep's. Textures are visual only: no physics quantity reads
            them, so the trajectories are the same bit for bit (``tests/test_sweep.py``); the
            compile takes 1.2 ms instead of 31 ms, and a copy of the model 0.6 ms instead of
            4.8 ms (measured on the 2-core CPU, ``python benchmarks/sweep_speed.py`` says where
            the sweep spends it).

    Returns:
        The compiled ``mujoco.MjModel``.
    """
    spec = make_spec(params)
    if not textures:
        for texture in list(spec.textures):
            spec.delete(texture)
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
    return spec.compile()
