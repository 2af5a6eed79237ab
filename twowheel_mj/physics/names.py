"""The vehicle's names in the MJCF, and `VehicleIndex`: those names resolved to ids once."""

from __future__ import annotations

import dataclasses

import mujoco

__all__ = [
    "AXLE_SITE",
    "CASTER_GEOM",
    "CHASSIS_BODY",
    "FLOOR_GEOM",
    "LEFT_MOTOR",
    "LEFT_WHEEL_GEOM",
    "LEFT_WHEEL_JOINT",
    "RIGHT_MOTOR",
    "RIGHT_WHEEL_GEOM",
    "RIGHT_WHEEL_JOINT",
    "ROOT_JOINT",
    "SENSORS",
    "VehicleIndex",
    "id_of",
]

# Names in models/twowheel.xml and models/scene.xml, kept in one place.
CHASSIS_BODY = "chassis"
ROOT_JOINT = "root"
LEFT_WHEEL_BODY = "left_wheel"
RIGHT_WHEEL_BODY = "right_wheel"
LEFT_WHEEL_JOINT = "left_wheel_joint"
RIGHT_WHEEL_JOINT = "right_wheel_joint"
LEFT_MOTOR = "left_wheel_motor"
RIGHT_MOTOR = "right_wheel_motor"
LEFT_WHEEL_GEOM = "left_wheel_collision"
RIGHT_WHEEL_GEOM = "right_wheel_collision"
LEFT_WHEEL_VISUAL = "left_wheel_visual"
RIGHT_WHEEL_VISUAL = "right_wheel_visual"
CASTER_GEOM = "caster"
CHASSIS_GEOM = "chassis_plate"
FLOOR_GEOM = "floor"
AXLE_SITE = "axle_mid"
LEFT_ZONE_SITE = "left_wheel_contact_zone"
RIGHT_ZONE_SITE = "right_wheel_contact_zone"
CASTER_ZONE_SITE = "caster_contact_zone"

# Sensor names in models/twowheel.xml, in the order they are read.
SENSORS = {
    "axle_pos": 3,
    "axle_quat": 4,
    "axle_linvel": 3,
    "axle_angvel": 3,
    "vehicle_com": 3,
    "left_wheel_pos": 3,
    "right_wheel_pos": 3,
    "left_wheel_angle": 1,
    "right_wheel_angle": 1,
    "left_wheel_speed": 1,
    "right_wheel_speed": 1,
    "left_wheel_touch": 1,
    "right_wheel_touch": 1,
    "caster_touch": 1,
    "left_motor_torque": 1,
    "right_motor_torque": 1,
    "left_wheel_contact": 3,
    "right_wheel_contact": 3,
}


def id_of(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        kind = obj.name.removeprefix("mjOBJ_").lower()
        raise ValueError(
            f"model has no {kind} named {name!r}; "
            "build it with twowheel_mj.physics.vehicle.make_model()"
        )
    return i


@dataclasses.dataclass(frozen=True)
class VehicleIndex:
    """Ids and state addresses of the vehicle's elements, resolved once by name.

    Attributes:
        chassis_body: Body id of the chassis.
        root_qpos_adr: qpos address of the free joint (x, y, z, qw, qx, qy, qz follow).
        root_qvel_adr: qvel address of the free joint (linear world velocity, then angular).
        left_wheel_qpos_adr: qpos address of the left wheel hinge (rad).
        right_wheel_qpos_adr: qpos address of the right wheel hinge (rad).
        left_wheel_qvel_adr: qvel address of the left wheel hinge (rad/s).
        right_wheel_qvel_adr: qvel address of the right wheel hinge (rad/s).
        left_motor: Actuator id of the left wheel servo (ctrl in rad/s).
        right_motor: Actuator id of the right wheel servo (ctrl in rad/s).
        left_wheel_geom: Geom id of the left wheel's collision geom.
        right_wheel_geom: Geom id of the right wheel's collision geom.
        caster_geom: Geom id of the caster.
        floor_geom: Geom id of the floor.
        axle_site: Site id of the axle midpoint (the kinematic point P).
    """

    chassis_body: int
    root_qpos_adr: int
    root_qvel_adr: int
    left_wheel_qpos_adr: int
    right_wheel_qpos_adr: int
    left_wheel_qvel_adr: int
    right_wheel_qvel_adr: int
    left_motor: int
    right_motor: int
    left_wheel_geom: int
    right_wheel_geom: int
    caster_geom: int
    floor_geom: int
    axle_site: int

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> VehicleIndex:
        """Resolves every name in ``model``.

        Args:
            model: A model compiled from :func:`make_spec`.

        Returns:
            The index.

        Raises:
            ValueError: A name is missing from the model.
        """
        obj = mujoco.mjtObj
        root = id_of(model, obj.mjOBJ_JOINT, ROOT_JOINT)
        left_j = id_of(model, obj.mjOBJ_JOINT, LEFT_WHEEL_JOINT)
        right_j = id_of(model, obj.mjOBJ_JOINT, RIGHT_WHEEL_JOINT)
        return cls(
            chassis_body=id_of(model, obj.mjOBJ_BODY, CHASSIS_BODY),
            root_qpos_adr=int(model.jnt_qposadr[root]),
            root_qvel_adr=int(model.jnt_dofadr[root]),
            left_wheel_qpos_adr=int(model.jnt_qposadr[left_j]),
            right_wheel_qpos_adr=int(model.jnt_qposadr[right_j]),
            left_wheel_qvel_adr=int(model.jnt_dofadr[left_j]),
            right_wheel_qvel_adr=int(model.jnt_dofadr[right_j]),
            left_motor=id_of(model, obj.mjOBJ_ACTUATOR, LEFT_MOTOR),
            right_motor=id_of(model, obj.mjOBJ_ACTUATOR, RIGHT_MOTOR),
            left_wheel_geom=id_of(model, obj.mjOBJ_GEOM, LEFT_WHEEL_GEOM),
            right_wheel_geom=id_of(model, obj.mjOBJ_GEOM, RIGHT_WHEEL_GEOM),
            caster_geom=id_of(model, obj.mjOBJ_GEOM, CASTER_GEOM),
            floor_geom=id_of(model, obj.mjOBJ_GEOM, FLOOR_GEOM),
            axle_site=id_of(model, obj.mjOBJ_SITE, AXLE_SITE),
        )
