"""The compiled vehicle: `Vehicle` (model, ids, geometry), `Geometry` read back, pose helpers.

``models/scene.xml`` (which includes ``models/twowheel.xml``) is the one model file. A
`twowheel_mj.physics.params.VehicleParams` describes a variant; `twowheel_mj.physics.spec.make_spec`
loads the scene as an ``MjSpec`` and writes the parameters into it. After compiling, code reads
ids through `twowheel_mj.physics.names.VehicleIndex` and the physical geometry through
:func:`read_geometry`, so the compiled model is the single source of truth.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from twowheel_mj.physics.names import (
    LEFT_WHEEL_BODY,
    RIGHT_WHEEL_BODY,
    SENSORS,
    VehicleIndex,
    id_of,
)
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.spec import make_model

__all__ = [
    "Geometry",
    "Vehicle",
    "place",
    "read_geometry",
    "upright_of",
    "yaw_of",
    "yaw_of_floats",
]


@dataclasses.dataclass(frozen=True)
class Geometry:
    """The vehicle's geometry as compiled (read back from ``mjModel``, SI units).

    Attributes:
        half_width: L, half the distance between the wheel centres (m).
        wheel_radius: Nominal wheel radius (m): the axle height the chassis is built at, which
            the controller uses (ctrl = V / wheel_radius). Equal to both wheels' collision
            radius unless a wheel is mis-built (``VehicleParams.*_wheel_radius_scale``).
        caster_offset: x of the caster centre relative to the axle midpoint (m, + forward).
        com_offset: x of the whole vehicle's centre of mass relative to the axle midpoint (m).
        com_height: Height of the whole vehicle's centre of mass above the ground (m).
        total_mass: Mass of chassis and wheels (kg).
        caster_share: f_c, fraction of the weight on the caster (statics).
        friction: Wheel-floor sliding friction coefficient.
        gravity: Magnitude of gravity (m/s^2).
        max_wheel_speed: Control limit of the wheel servos (rad/s).
        left_wheel_radius: Built (rolling) radius of the left wheel's collision geom (m).
        right_wheel_radius: Built radius of the right wheel (m).
    """

    half_width: float
    wheel_radius: float
    caster_offset: float
    com_offset: float
    com_height: float
    total_mass: float
    caster_share: float
    friction: float
    gravity: float
    max_wheel_speed: float
    left_wheel_radius: float = math.nan
    right_wheel_radius: float = math.nan

    @property
    def lateral_accel_limit(self) -> float:
        """mu g (1 - f_c): the lateral acceleration the driven wheels can hold (m/s^2)."""
        return self.friction * self.gravity * (1.0 - self.caster_share)


def read_geometry(model: mujoco.MjModel) -> Geometry:
    """Reads the vehicle's geometry back from a compiled model.

    Args:
        model: A model compiled from :func:`make_spec`.

    Returns:
        The geometry.

    Raises:
        ValueError: A name is missing.
    """
    ix = VehicleIndex.from_model(model)
    obj = mujoco.mjtObj
    left_b = id_of(model, obj.mjOBJ_BODY, LEFT_WHEEL_BODY)
    right_b = id_of(model, obj.mjOBJ_BODY, RIGHT_WHEEL_BODY)
    # Nominal radius = axle height of the chassis (make_spec builds it at wheel_radius); the
    # built radii may differ from it (mis-built wheels for odometry calibration).
    radius = float(model.body_pos[ix.chassis_body, 2])
    ylw, yrw = float(model.body_pos[left_b, 1]), float(model.body_pos[right_b, 1])
    chassis_z = float(model.body_pos[ix.chassis_body, 2])
    m_c = float(model.body_mass[ix.chassis_body])
    m_w = float(model.body_mass[left_b] + model.body_mass[right_b])
    total = m_c + m_w
    ipos = model.body_ipos[ix.chassis_body]
    com_x = m_c * float(ipos[0]) / total
    com_z = chassis_z + m_c * float(ipos[2]) / total
    caster_x = float(model.geom_pos[ix.caster_geom, 0])
    ctrl_max = float(
        min(model.actuator_ctrlrange[ix.left_motor, 1], model.actuator_ctrlrange[ix.right_motor, 1])
    )
    return Geometry(
        half_width=(ylw - yrw) / 2,
        wheel_radius=radius,
        caster_offset=caster_x,
        com_offset=com_x,
        com_height=com_z,
        total_mass=total,
        caster_share=com_x / caster_x,
        friction=float(model.geom_friction[ix.left_wheel_geom, 0]),
        gravity=float(np.linalg.norm(model.opt.gravity)),
        max_wheel_speed=ctrl_max,
        left_wheel_radius=float(model.geom_size[ix.left_wheel_geom, 0]),
        right_wheel_radius=float(model.geom_size[ix.right_wheel_geom, 0]),
    )


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """A compiled vehicle model with its names resolved and its geometry read back.

    Build once (`Vehicle.build`) and reuse for many runs: compiling costs more than a short run.

    Attributes:
      model: the compiled `mujoco.MjModel` (scene + vehicle).
      index: ids and addresses of the vehicle's elements.
      geometry: L, wheel radius, masses... as compiled (the single source of truth).
      params: the parameters it was built from.
    """

    model: mujoco.MjModel
    index: VehicleIndex
    geometry: Geometry
    params: VehicleParams

    @classmethod
    def build(cls, params: VehicleParams | None = None, *, textures: bool = True) -> Vehicle:
        """Compile the vehicle of ``params`` (None: the paper's) in the scene; ``textures``
        False leaves out the scene's textures for a model that is never drawn (`make_model`)."""
        params = VehicleParams() if params is None else params
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a VehicleParams, got {type(params).__name__}")
        model = make_model(params, textures=textures)
        return cls(model, VehicleIndex.from_model(model), read_geometry(model), params)

    def sensor_slices(self) -> dict[str, slice]:
        """Where each named sensor sits in ``data.sensordata``."""
        slices = {}
        for name, dim in SENSORS.items():
            sensor = self.model.sensor(name)
            if int(sensor.dim[0]) != dim:
                raise ValueError(f"sensor {name!r} has dim {sensor.dim[0]}, expected {dim}")
            slices[name] = slice(int(sensor.adr[0]), int(sensor.adr[0]) + dim)
        return slices


def yaw_of(quat: np.ndarray) -> np.ndarray:
    """Heading (rad, in (-pi, pi]) of unit quaternions (w, x, y, z), shape (..., 4) -> (...)."""
    w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_of_floats(w: float, x: float, y: float, z: float) -> float:
    """`yaw_of` of one quaternion given as Python floats (rad): the same operations, the same
    number bit for bit (``math.atan2`` and numpy's agree here), for the readings taken once per
    physics step or control period, where numpy's per-call cost would dominate."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def upright_of(quat: np.ndarray) -> np.ndarray:
    """z component of the body's up axis for quaternions (w, x, y, z): 1 level, 0 on its side."""
    return 1.0 - 2.0 * (quat[..., 1] ** 2 + quat[..., 2] ** 2)


def place(qpos: np.ndarray, root: int, pose0: tuple[float, float, float]) -> None:
    """Put P at ``pose0`` (x m, y m, theta rad) in a free joint's qpos starting at ``root``."""
    x0, y0, theta0 = pose0
    qpos[root : root + 2] = (x0, y0)
    qpos[root + 3 : root + 7] = (math.cos(theta0 / 2), 0.0, 0.0, math.sin(theta0 / 2))
