"""The MuJoCo model of Liaw et al.'s two-wheel vehicle: parameters, spec editing, name lookup.

``models/scene.xml`` (which includes ``models/twowheel.xml``) is the one model file. A
:class:`VehicleParams` describes a variant; :func:`make_spec` loads the scene as an ``MjSpec`` and
writes the parameters into it (no MJCF is built from strings). After compiling, code reads ids
through :class:`VehicleIndex` and the physical geometry through :func:`read_geometry`, so the
compiled model is the single source of truth.

The paper gives only the half track width L = 1.8 m. Every other number is this project's choice;
the reasons are in the field docs below and the measurements behind the contact settings are in
``docs/contact_model.md`` (produced by ``benchmarks/contact_study.py``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Literal

import mujoco
import numpy as np

from twowheel_mj.utils.inputs import (
    choice,
    finite_number,
    is_number,
    positive,
    read_json_file,
    require,
)
from twowheel_mj.utils.resources import models_dir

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
    "Geometry",
    "Vehicle",
    "VehicleIndex",
    "VehicleParams",
    "make_model",
    "make_spec",
    "place",
    "read_geometry",
    "scene_path",
    "upright_of",
    "yaw_of",
]

GRAVITY = 9.81
"""Magnitude of gravity in ``models/scene.xml`` (m/s^2), for the derived servo numbers."""

SERVO_SHARE = 0.2
"""Derived servo gain kv as a share of J_eff / timestep (see `VehicleParams.servo_gain`)."""

RAMP_CLAMP_SHARE = 0.2
"""Most of the torque limit one ramp step may move the servo's force estimate by."""

TRACTION_SHARE = 0.5
"""Derived torque limit as a share of the wheel's static traction torque mu_0 N_w r."""

DESIGN_FRICTION = 1.0
"""mu_0, the friction a derived motor is sized for: rubber on a dry floor."""

ACCEL_SHARE = 0.5
"""Derived acceleration limit as a share of what torque and friction allow (`accel_limit`)."""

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
# Touch-sensor zones are spheres this many wheel (caster) radii across the body's centre: they
# hold the contact points of any collision shape (a cylinder's rim edges lie within 1.1 r).
TOUCH_ZONE_SCALE = 1.25

WheelGeom = Literal["sphere", "ellipsoid", "cylinder"]
Cone = Literal["elliptic", "pyramidal"]
Integrator = Literal["Euler", "RK4", "implicit", "implicitfast"]
CasterKind = Literal["ball"]

_WHEEL_GEOMS = ("sphere", "ellipsoid", "cylinder")
_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
_CASTER_KINDS = ("ball",)
_GEOM_TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
}
# Largest timestep accepted: contact with a 4 ms time constant needs steps of 2 ms or less.
_MAX_TIMESTEP = 0.01
# Smallest: 1 us is 2000 steps per default step; a second then costs ~5 s of CPU, and below it
# any program's step count explodes (1e-300 s would ask for 1e300 steps).
_MIN_TIMESTEP = 1e-6
# Largest friction coefficient: rubber on dry concrete is ~1, racing tyres ~1.7; a mu of 1e308
# made the contact solver diverge.
_MAX_FRICTION = 10.0


PRESETS = ("paper", "indoor", "plain_servo")
"""The named vehicles (`VehicleParams.paper`, `indoor`, `plain_servo`)."""


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Physical and numerical parameters of the vehicle model (SI units).

    The defaults are the paper's vehicle (:meth:`paper`). The paper fixes only ``half_width``;
    every other default is chosen so that a car-sized vehicle with that track follows the
    kinematic model (eqs 5-7) within the accuracy measured in ``docs/contact_model.md``.

    Attributes:
        half_width: L, distance from the axle midpoint P to each wheel centre (m). 1.8 m: the
            paper's simulations.
        wheel_radius: Wheel rolling radius (m). 0.35 m: a passenger-car wheel, to match a car-sized
            3.6 m track; 5 m/s is then 14.3 rad/s.
        wheel_width: Wheel (tyre) width (m), visual and cylinder/ellipsoid collision. 0.2 m: a car
            tyre.
        chassis_mass: Chassis mass (kg). 200 kg: a light electric cart.
        wheel_mass: Mass of each wheel (kg), a solid disc. 10 kg: a small car wheel.
        com_offset: x of the chassis centre of mass relative to the axle midpoint (m, + forward).
            -0.4 m: behind the axle, towards the caster, so the caster carries a positive share of
            the weight (about a quarter) and the driven wheels most of it.
        com_height: Height of the chassis centre of mass above the ground (m). 0.5 m: low enough
            that the fastest paper turn (about 3.5 m/s^2) cannot tip the vehicle.
        caster_offset: x of the caster contact relative to the axle midpoint (m, + forward).
            -1.5 m: a trailing caster with a 1.5 m wheelbase.
        caster_radius: Radius of the ball caster (m). 0.1 m: small beside the wheel.
        caster_kind: ``"ball"``: a frictionless sphere (condim 1, priority 1), so it carries
            weight and no tangential force. A swivel caster is not modelled: it adds a trail
            transient that a frictionless ball does not have.
        friction: Wheel-floor sliding friction coefficient mu. 1.0: rubber on dry concrete.
        cone: Friction cone. ``"elliptic"``: the friction limit is the same in every direction;
            MuJoCo's default pyramid makes it depend on the heading.
        impratio: Ratio of frictional to normal constraint impedance. 10: harder friction than
            normal contact, so that frictional creep stays negligible; 100 measured no better and
            35% slower, 1 slightly worse (docs/contact_model.md).
        wheel_geom: Wheel collision shape. ``"sphere"``: a single contact under the axle. A
            cylinder touches a plane at both rim edges and scrubs when turning.
        actuator_kv: Velocity-servo gain (N m s/rad). None (default): derived, see `servo_gain`.
            A steady turn needs wheel torque (the centripetal force acts at the centre of mass,
            behind the axle), and a velocity servo gives it only through a speed error
            torque / kv: the path errors fall as 1/kv (kv = 200 gave 3.7% yaw-rate error on the
            paper vehicle, 2e4 gives 0.04%). Too stiff a servo for a light vehicle makes it hop.
        torque_limit: Motor torque limit (N m). None (default): derived, see
            `servo_torque_limit`: half of what the wheel's traction can pass, so a start at the
            limit does not spin the wheels.
        servo_feedforward: True (default): the wheel servos add the steady load torque of the
            commanded motion to their command, ctrl + r F / kv (`twowheel_mj.physics.stepping.
            ServoFeedforward`), as a motor controller with a load model does, so a steady turn
            needs no speed error; False: a plain velocity servo, whose compliance
            r^2 d m V_P / (2 L^2 kv) bends every turn (docs/slip_study.md).
        max_accel: Default acceleration limit of each wheel's contact point (m/s^2) for the
            ramp motion profile (`twowheel_mj.analytic.profiles`). None (default): derived, see
            `accel_limit`.
        max_wheel_speed: Control limit (rad/s). 30: 10.5 m/s at r = 0.35 m, twice the paper's
            largest wheel speed.
        timestep: Simulation timestep (s). 0.002: the MuJoCo default; contact time constant
            ``solref[0]`` must be at least twice this.
        integrator: ``"implicitfast"``: the servo damping kv is integrated implicitly.
        solref: Contact (time constant s, damping ratio). (0.004, 1): the stiffest contact a 2 ms
            step allows; keeps penetration, which shortens the rolling radius, tiny.
        solimp: Contact impedance (dmin, dmax, width m). (0.99, 0.995, 0.0005): near-hard contact
            that reaches full impedance within 0.5 mm of penetration.
        left_wheel_radius_scale: Built left wheel radius over ``wheel_radius`` (in [0.5, 2]). 1.0:
            a correctly built wheel. Anything else simulates a mis-built (or worn, or unevenly
            inflated) wheel for odometry calibration (docs/odometry_calibration.md); the
            controller and `read_geometry`'s ``wheel_radius`` stay nominal.
        right_wheel_radius_scale: The same for the right wheel. 1.0.
    """

    half_width: float = 1.8
    wheel_radius: float = 0.35
    wheel_width: float = 0.2
    chassis_mass: float = 200.0
    wheel_mass: float = 10.0
    com_offset: float = -0.4
    com_height: float = 0.5
    caster_offset: float = -1.5
    caster_radius: float = 0.1
    caster_kind: CasterKind = "ball"
    friction: float = 1.0
    cone: Cone = "elliptic"
    impratio: float = 10.0
    wheel_geom: WheelGeom = "sphere"
    actuator_kv: float | None = None
    torque_limit: float | None = None
    max_accel: float | None = None
    servo_feedforward: bool = True
    max_wheel_speed: float = 30.0
    timestep: float = 0.002
    integrator: Integrator = "implicitfast"
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float] = (0.99, 0.995, 0.0005)
    left_wheel_radius_scale: float = 1.0
    right_wheel_radius_scale: float = 1.0

    def __post_init__(self) -> None:
        """Checks every field.

        Raises:
            ValueError: One line naming the field, the value and what was expected.
        """
        positive("half_width", self.half_width, "m")
        positive("wheel_radius", self.wheel_radius, "m")
        positive("wheel_width", self.wheel_width, "m")
        require(
            self.wheel_width < 2 * self.half_width,
            "wheel_width",
            self.wheel_width,
            f"< 2 * half_width = {2 * self.half_width} m (the wheels would overlap)",
        )
        positive("chassis_mass", self.chassis_mass, "kg")
        positive("wheel_mass", self.wheel_mass, "kg")
        positive("com_height", self.com_height, "m")
        require(
            is_number(self.caster_offset) and self.caster_offset != 0,
            "caster_offset",
            self.caster_offset,
            "a finite nonzero number (m, + ahead of the axle)",
        )
        positive("caster_radius", self.caster_radius, "m")
        require(
            self.caster_radius <= self.wheel_radius,
            "caster_radius",
            self.caster_radius,
            f"<= wheel_radius = {self.wheel_radius} m",
        )
        require(
            is_number(self.com_offset) and 0 < self.com_offset / self.caster_offset < 1,
            "com_offset",
            self.com_offset,
            f"strictly between the axle (0) and the caster ({self.caster_offset}) m",
        )
        choice("caster_kind", self.caster_kind, _CASTER_KINDS)
        require(
            isinstance(self.servo_feedforward, bool),
            "servo_feedforward",
            self.servo_feedforward,
            "True or False",
        )
        finite_number("friction", self.friction, minimum=0, maximum=_MAX_FRICTION, strict=True)
        choice("cone", self.cone, tuple(_CONES))
        finite_number("impratio", self.impratio, minimum=1)
        choice("wheel_geom", self.wheel_geom, _WHEEL_GEOMS)
        for name, unit in (("actuator_kv", "N m s/rad"), ("torque_limit", "N m"),
                           ("max_accel", "m/s^2")):  # fmt: skip
            if getattr(self, name) is not None:  # None: derived (servo_gain, ...)
                positive(name, getattr(self, name), unit)
        positive("max_wheel_speed", self.max_wheel_speed, "rad/s")
        finite_number("timestep", self.timestep, "s", minimum=_MIN_TIMESTEP, maximum=_MAX_TIMESTEP)
        choice("integrator", self.integrator, tuple(_INTEGRATORS))
        spin_inertia = self.wheel_mass * self.wheel_radius**2 / 2
        require(
            self.integrator.startswith("implicit")
            or self.servo_gain * self.timestep < spin_inertia,
            "integrator",
            self.integrator,
            f"'implicitfast' or 'implicit' when actuator_kv * timestep >= wheel spin inertia "
            f"{spin_inertia:.3g} kg m^2 (explicit integration of the servo damping diverges)",
        )
        require(
            isinstance(self.solref, tuple)
            and len(self.solref) == 2
            and all(is_number(v) and v > 0 for v in self.solref),
            "solref",
            self.solref,
            "a tuple (timeconst s, dampratio) of two finite numbers > 0",
        )
        require(
            self.solref[0] >= 2 * self.timestep,
            "solref",
            self.solref,
            f"timeconst >= 2 * timestep = {2 * self.timestep} s (MuJoCo would clamp it)",
        )
        require(
            isinstance(self.solimp, tuple)
            and len(self.solimp) == 3
            and all(is_number(v) for v in self.solimp)
            and 0 < self.solimp[0] <= self.solimp[1] < 1
            and self.solimp[2] > 0,
            "solimp",
            self.solimp,
            "a tuple (dmin, dmax, width m) with 0 < dmin <= dmax < 1 and width > 0",
        )
        for name in ("left_wheel_radius_scale", "right_wheel_radius_scale"):
            finite_number(name, getattr(self, name), "(built radius / wheel_radius)",
                          minimum=0.5, maximum=2.0)  # fmt: skip

    @classmethod
    def paper(cls) -> VehicleParams:
        """The paper's vehicle: L = 1.8 m, the rest chosen as documented (== the defaults)."""
        return cls()

    @classmethod
    def plain_servo(cls) -> VehicleParams:
        """The paper vehicle with a plain stiff velocity servo: kv = 2e4 N m s/rad, 150 N m, no
        load feedforward. The slip study (docs/slip_study.md) was measured on it: its
        compliance floor r^2 d m V_P / (2 L^2 kv) is one of the effects studied, and its sweeps
        start with staircase ramps whose jumps saturate both servos alike. Ramped profiles
        make this servo chatter (see `servo_gain`); use it with ``profile="step"``.
        """
        return cls(actuator_kv=20000.0, torque_limit=150.0, servo_feedforward=False)

    @classmethod
    def indoor(cls) -> VehicleParams:
        """A small indoor robot, sized as a ROBOTIS TurtleBot3 Burger.

        Reference (approximate, from the ROBOTIS TurtleBot3 e-Manual specifications and the
        ``turtlebot3_burger`` URDF): wheel radius 0.033 m, wheel separation 0.160 m (L = 0.080 m),
        total mass about 1 kg, rear ball caster about 0.081 m behind the axle, base centre of mass
        about 0.032 m behind the axle and 0.08 m above the ground, wheel mass about 0.028 kg,
        maximum speed 0.22 m/s (6.67 rad/s), Dynamixel XL430 stall torque about 1.5 N m.
        Wheel width 0.018 m, caster radius 0.01 m and kv are our choices.
        """
        return cls(
            half_width=0.080,
            wheel_radius=0.033,
            wheel_width=0.018,
            chassis_mass=0.94,
            wheel_mass=0.03,
            com_offset=-0.032,
            com_height=0.08,
            caster_offset=-0.081,
            caster_radius=0.01,
            # Path errors fall as 1/kv (0.36% worst radius error at 0.3, 1.1% at 0.1); kv = 1
            # went unstable at the 2 ms step with these 16 g cm^2 wheels.
            actuator_kv=0.3,
            torque_limit=1.5,
            max_wheel_speed=6.67,
        )

    @property
    def total_mass(self) -> float:
        """Chassis plus both wheels (kg)."""
        return self.chassis_mass + 2 * self.wheel_mass

    @property
    def wheel_spin_inertia(self) -> float:
        """I_w: a wheel's moment of inertia about its axle, a solid disc (kg m^2)."""
        return self.wheel_mass * self.wheel_radius**2 / 2

    @property
    def wheel_load(self) -> float:
        """N_w: static normal force on each driven wheel, m g (1 - f_c) / 2 (N)."""
        return self.total_mass * GRAVITY * (1.0 - self.caster_weight_share) / 2

    @property
    def yaw_inertia(self) -> float:
        """I_P: moment of inertia of the whole vehicle about the vertical axis through P (kg m^2):
        the chassis plate (parallel axis to its centre of mass) and both wheels at +-L."""
        _, size = _chassis_plate(self)
        plate = _box_inertia(self.chassis_mass, size)[2]
        wheel_transverse = self.wheel_mass * (3 * self.wheel_radius**2 + self.wheel_width**2) / 12
        return (plate + self.chassis_mass * self.com_offset**2
                + 2 * (self.wheel_mass * self.half_width**2 + wheel_transverse))  # fmt: skip

    @property
    def servo_gain(self) -> float:
        """kv (N m s/rad): ``actuator_kv``, or derived as SERVO_SHARE J_eff / timestep.

        J_eff = I_w + m r^2 / 2 is the inertia a wheel's servo drives on the ground (its own spin
        and half the vehicle's mass at radius r); J_eff / kv is the speed loop's time constant,
        here 1 / SERVO_SHARE = 5 timesteps. A stiffer loop is what MuJoCo's clamp cannot
        follow: it clamps the servo's force *estimate* kv (ctrl - qvel) to the torque limit
        before the implicit step, and a ramp moves ctrl by max_accel dt / r per step, so the
        estimate jumps by kv max_accel dt / r. With the paper vehicle's former kv = 2e4 that
        is 205 N m per step at 1.78 m/s^2, past its 143 N m limit: the clamp breaks the implicit
        linearisation and the servos chatter at +-limit every other step (measured: both wheels
        at +-143 N m in anti-phase, a 2.7 mrad heading drift over a 5 m straight; at 2.5 steps
        a 5 m/s straight still drifted 8.7 mrad, at 5 steps 1e-11 rad). At this gain the jump
        is at most 0.2 of the limit (`max_ramp_accel`). The cost, compliance (the turn's
        steady torque needs a speed error torque / kv, r^2 d m V_P / (2 L^2 kv)), is what the
        servo's load feedforward (``servo_feedforward``) removes.
        """
        if self.actuator_kv is not None:
            return float(self.actuator_kv)
        inertia = self.wheel_spin_inertia + self.total_mass * self.wheel_radius**2 / 2
        return SERVO_SHARE * inertia / self.timestep

    @property
    def max_ramp_accel(self) -> float:
        """Largest ramp acceleration (m/s^2) whose per-step command change keeps the servo's
        force estimate within RAMP_CLAMP_SHARE of the torque limit: kv a dt / r <= 0.2 torque
        (see `servo_gain`)."""
        return (RAMP_CLAMP_SHARE * self.servo_torque_limit * self.wheel_radius
                / (self.servo_gain * self.timestep))  # fmt: skip

    @property
    def servo_torque_limit(self) -> float:
        """Torque limit (N m): ``torque_limit``, or TRACTION_SHARE mu_0 N_w r: half of the torque
        the wheel's traction passes on a dry floor (mu_0 = DESIGN_FRICTION), so a start at the
        limit does not spin it. The motor is sized for the vehicle, not for the floor: a
        friction sweep keeps it."""
        if self.torque_limit is not None:
            return float(self.torque_limit)
        return TRACTION_SHARE * DESIGN_FRICTION * self.wheel_load * self.wheel_radius

    @property
    def accel_limit(self) -> float:
        """Acceleration limit of each wheel's contact point (m/s^2): ``max_accel``, or derived.

        Derived as ACCEL_SHARE (0.5) of the smallest of: what the torque limit gives in a
        straight start (torque / (r (m/2 + I_w / r^2))), in a spin start (torque /
        (r (I_P / (2 L^2) + I_w / r^2)), the wheels pushing the yaw inertia about P), and what
        friction holds, mu g (1 - f_c). The half leaves the servo room to hold the ratio of the
        wheel speeds (the turn needs torque too) so it never saturates.
        """
        if self.max_accel is not None:
            return float(self.max_accel)
        r, torque = self.wheel_radius, self.servo_torque_limit
        spin_mass = self.wheel_spin_inertia / r**2
        straight = torque / (r * (self.total_mass / 2 + spin_mass))
        spin = torque / (r * (self.yaw_inertia / (2 * self.half_width**2) + spin_mass))
        grip = self.friction * GRAVITY * (1.0 - self.caster_weight_share)
        return min(ACCEL_SHARE * min(straight, spin, grip), self.max_ramp_accel)

    @classmethod
    def from_dict(cls, data: object) -> VehicleParams:
        """A vehicle from a mapping of any subset of the fields (the rest default, the derived
        ones derived); lists become tuples (``solref``, ``solimp``).

        Raises:
            ValueError: not a mapping, an unknown field (named, with the closest match), or a
                value the field refuses.
        """
        if not isinstance(data, dict):
            raise ValueError(
                f"a vehicle must be a JSON object of fields, got {type(data).__name__}"
            )
        names = [f.name for f in dataclasses.fields(cls)]
        for key in data:
            if key not in names:
                close = difflib.get_close_matches(str(key), names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ValueError(f"unknown vehicle field {key!r}{hint}")
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**values)

    @classmethod
    def resolve(cls, spec: str, *, name: str = "vehicle") -> VehicleParams:
        """A preset by name (`PRESETS`) or a JSON vehicle file (`from_json`).

        Raises:
          ValueError: neither, naming ``name`` (e.g. ``"--vehicle"``) and the presets.
        """
        if isinstance(spec, str) and spec in PRESETS:
            return getattr(cls, spec)()
        if isinstance(spec, str) and spec.endswith(".json"):
            return cls.from_json(spec)
        raise ValueError(
            f"{name} must be one of {', '.join(PRESETS)} or a .json file, got {spec!r}"
        )

    @classmethod
    def from_ros(
        cls,
        *,
        wheel_separation: float,
        wheel_radius: float,
        wheel_separation_multiplier: float = 1.0,
        left_wheel_radius_multiplier: float = 1.0,
        right_wheel_radius_multiplier: float = 1.0,
        base: VehicleParams | None = None,
        **fields,
    ) -> VehicleParams:
        """The vehicle a ROS 2 ``diff_drive_controller`` configuration describes.

        ROS names the FULL track width ``wheel_separation`` (= 2L) and corrects its nominal
        ``wheel_separation`` and ``wheel_radius`` by multipliers (calibration factors: the real
        separation is ``wheel_separation * wheel_separation_multiplier``, the real left radius
        ``wheel_radius * left_wheel_radius_multiplier``). This builds the real vehicle:

        ====================================  ==================================================
        ROS parameter                         VehicleParams
        ====================================  ==================================================
        wheel_separation * separation mult.   2 * half_width
        wheel_radius * (left + right mult)/2  wheel_radius (the mean real radius)
        left / right wheel_radius_multiplier  left / right_wheel_radius_scale, over their mean
        ====================================  ==================================================

        Equal multipliers fold into ``wheel_radius`` (scales 1) and the vehicle drives as ROS's
        would. Unequal ones build wheels of different sizes, but the project's runners command
        both wheels with the mean ``wheel_radius``, where ROS divides each wheel's command by
        its own corrected radius: a twist that a calibrated ROS robot drives straight curves
        here (0.98 / 1.02 on the TurtleBot3's wheels: 0.025 rad/s at 0.1 m/s), the drift of an
        uncalibrated robot that docs/odometry_calibration.md measures and corrects. The odometry
        that knows them, as ROS's does, is `twowheel_mj.control.odometry.OdometryParams.from_ros` of the
        same parameters.

        ROS describes only the wheels; the body (masses, centre of mass, caster, servo) is
        ``base``'s, by default the preset of the nearest size: `indoor` (a TurtleBot3) for a
        separation under 1 m, else `paper`. Give the rest as ``fields``.

        Args:
          wheel_separation: distance between the wheel centres (m), > 0.
          wheel_radius: nominal wheel radius (m), > 0.
          wheel_separation_multiplier, left_wheel_radius_multiplier,
          right_wheel_radius_multiplier: the ROS correction factors (> 0, default 1).
          base: the vehicle whose other fields are kept (default: see above).
          **fields: any other `VehicleParams` field (masses, friction...), over ``base``'s.

        Raises:
          ValueError: a parameter that is not a finite number > 0 (named), or a field refused.
        """
        separation = positive("wheel_separation", wheel_separation, "m")
        radius = positive("wheel_radius", wheel_radius, "m")
        multipliers = [
            positive(name, value, "(a ratio)")
            for name, value in (
                ("wheel_separation_multiplier", wheel_separation_multiplier),
                ("left_wheel_radius_multiplier", left_wheel_radius_multiplier),
                ("right_wheel_radius_multiplier", right_wheel_radius_multiplier),
            )
        ]
        for taken in ("half_width", "wheel_radius", "left_wheel_radius_scale",
                      "right_wheel_radius_scale"):  # fmt: skip
            if taken in fields:
                raise ValueError(f"{taken} comes from the ROS parameters; do not give it too")
        mean = 0.5 * (multipliers[1] + multipliers[2])
        if base is None:
            base = cls.indoor() if separation < 1.0 else cls.paper()
        elif not isinstance(base, VehicleParams):
            raise ValueError(f"base must be a VehicleParams, got {type(base).__name__}")
        return cls.from_dict(
            {
                **dataclasses.asdict(base),
                **fields,
                "half_width": 0.5 * separation * multipliers[0],
                "wheel_radius": radius * mean,
                "left_wheel_radius_scale": multipliers[1] / mean,
                "right_wheel_radius_scale": multipliers[2] / mean,
            }
        )

    def planner(self):
        """Segment constructors for this vehicle's L (`twowheel_mj.analytic.segments.Planner`)."""
        from twowheel_mj.analytic.segments import Planner

        return Planner(self.half_width)

    @classmethod
    def from_json(cls, path: str) -> VehicleParams:
        """`from_dict` of a JSON file (an object of `VehicleParams` fields).

        Raises:
            ValueError: the file cannot be read or parsed (`inputs.read_json_file`), or
                `from_dict` refuses it (the message names the file).
        """
        data = read_json_file(path, what="vehicle file")
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as error:
            raise ValueError(f"vehicle file {str(path)!r}: {error}") from None

    @property
    def caster_weight_share(self) -> float:
        """f_c: fraction of the weight on the caster, from statics (moments about the axle).

        The wheels sit at x = 0, so the vehicle's centre of mass is at
        ``chassis_mass * com_offset / total_mass`` and f_c = x_cm / caster_offset.
        """
        return self.chassis_mass * self.com_offset / self.total_mass / self.caster_offset


def scene_path() -> str:
    """Path of ``models/scene.xml`` (vehicle plus floor, light and cameras)."""
    return str(models_dir() / "scene.xml")


def _box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    """Principal moments of a solid box of full side lengths ``size`` (kg m^2)."""
    x, y, z = size
    return mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])


def _chassis_plate(p: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """Chassis plate (centre in the chassis frame, full sizes): from a wheel radius ahead of the
    axle to the far side of the caster, between the wheels, a thickness of 0.3 wheel radii at the
    centre-of-mass height."""
    ahead = p.wheel_radius if p.caster_offset < 0 else -p.wheel_radius
    behind = p.caster_offset + math.copysign(p.caster_radius, p.caster_offset)
    centre = np.array([(ahead + behind) / 2, 0.0, p.com_height - p.wheel_radius])
    size = np.array(
        [abs(ahead - behind), 2 * p.half_width - 2 * p.wheel_width, 0.3 * p.wheel_radius]
    )
    return centre, size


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
    plate_centre, plate_size = _chassis_plate(p)
    chassis.inertia = _box_inertia(p.chassis_mass, plate_size)
    plate = spec.geom(CHASSIS_GEOM)
    plate.pos = plate_centre
    plate.size = plate_size / 2

    # mjsGeom.solimp has 5 entries: (dmin, dmax, width, midpoint, power); keep MuJoCo's 0.5, 2.
    solimp = [*p.solimp, 0.5, 2.0]
    caster = spec.geom(CASTER_GEOM)
    caster.pos = [p.caster_offset, 0.0, p.caster_radius - r]
    caster.size = [p.caster_radius, 0.0, 0.0]
    caster.solref = p.solref
    caster.solimp = solimp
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


def make_model(params: VehicleParams | None = None) -> mujoco.MjModel:
    """Compiles :func:`make_spec` (``None`` means the paper's vehicle).

    Args:
        params: The variant.

    Returns:
        The compiled ``mujoco.MjModel``.
    """
    return make_spec(params).compile()


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        kind = obj.name.removeprefix("mjOBJ_").lower()
        raise ValueError(
            f"model has no {kind} named {name!r}; build it with twowheel_mj.physics.vehicle.make_model()"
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
        root = _id(model, obj.mjOBJ_JOINT, ROOT_JOINT)
        left_j = _id(model, obj.mjOBJ_JOINT, LEFT_WHEEL_JOINT)
        right_j = _id(model, obj.mjOBJ_JOINT, RIGHT_WHEEL_JOINT)
        return cls(
            chassis_body=_id(model, obj.mjOBJ_BODY, CHASSIS_BODY),
            root_qpos_adr=int(model.jnt_qposadr[root]),
            root_qvel_adr=int(model.jnt_dofadr[root]),
            left_wheel_qpos_adr=int(model.jnt_qposadr[left_j]),
            right_wheel_qpos_adr=int(model.jnt_qposadr[right_j]),
            left_wheel_qvel_adr=int(model.jnt_dofadr[left_j]),
            right_wheel_qvel_adr=int(model.jnt_dofadr[right_j]),
            left_motor=_id(model, obj.mjOBJ_ACTUATOR, LEFT_MOTOR),
            right_motor=_id(model, obj.mjOBJ_ACTUATOR, RIGHT_MOTOR),
            left_wheel_geom=_id(model, obj.mjOBJ_GEOM, LEFT_WHEEL_GEOM),
            right_wheel_geom=_id(model, obj.mjOBJ_GEOM, RIGHT_WHEEL_GEOM),
            caster_geom=_id(model, obj.mjOBJ_GEOM, CASTER_GEOM),
            floor_geom=_id(model, obj.mjOBJ_GEOM, FLOOR_GEOM),
            axle_site=_id(model, obj.mjOBJ_SITE, AXLE_SITE),
        )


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
    left_b = _id(model, obj.mjOBJ_BODY, LEFT_WHEEL_BODY)
    right_b = _id(model, obj.mjOBJ_BODY, RIGHT_WHEEL_BODY)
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


# Sensor names in models/twowheel.xml, in the order they are read.
_SENSORS = {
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
}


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
    def build(cls, params: VehicleParams | None = None) -> Vehicle:
        params = VehicleParams() if params is None else params
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a VehicleParams, got {type(params).__name__}")
        model = make_model(params)
        return cls(model, VehicleIndex.from_model(model), read_geometry(model), params)

    def sensor_slices(self) -> dict[str, slice]:
        """Where each named sensor sits in ``data.sensordata``."""
        slices = {}
        for name, dim in _SENSORS.items():
            sensor = self.model.sensor(name)
            if int(sensor.dim[0]) != dim:
                raise ValueError(f"sensor {name!r} has dim {sensor.dim[0]}, expected {dim}")
            slices[name] = slice(int(sensor.adr[0]), int(sensor.adr[0]) + dim)
        return slices


def yaw_of(quat: np.ndarray) -> np.ndarray:
    """Heading (rad, in (-pi, pi]) of unit quaternions (w, x, y, z), shape (..., 4) -> (...)."""
    w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def upright_of(quat: np.ndarray) -> np.ndarray:
    """z component of the body's up axis for quaternions (w, x, y, z): 1 level, 0 on its side."""
    return 1.0 - 2.0 * (quat[..., 1] ** 2 + quat[..., 2] ** 2)


def place(qpos: np.ndarray, root: int, pose0: tuple[float, float, float]) -> None:
    """Put P at ``pose0`` (x m, y m, theta rad) in a free joint's qpos starting at ``root``."""
    x0, y0, theta0 = pose0
    qpos[root : root + 2] = (x0, y0)
    qpos[root + 3 : root + 7] = (math.cos(theta0 / 2), 0.0, 0.0, math.sin(theta0 / 2))
