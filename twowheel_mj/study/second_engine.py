"""The vehicle in a second physics engine, Drake's MultibodyPlant: an independent check of MuJoCo.

Above all in the sliding regime, where the two engines' contact models differ most: MuJoCo's
contact is soft and convex (its relaxation couples the normal and tangential impulses, so a wheel
sliding on it hops; `twowheel_mj.physics.slide_friction` replaces a sliding wheel's friction with
explicit Coulomb friction for that reason), Drake's here is compliant point contact with
regularised Coulomb friction solved without that coupling. The plant is built here in code from a
`VehicleParams` (its public fields and properties only), not from the MJCF, so nothing of
MuJoCo's compiled model leaks into it; ``benchmarks/cross_engine.py`` checks that the masses and
inertias equal MuJoCo's ``body_mass`` / ``body_inertia`` and runs both engines side by side
(docs/cross_engine.md has its tables).

Model (SI units; chassis frame: origin at the axle midpoint P at axle height, +x forward, +y
left, +z up, as in ``models/twowheel.xml``):

- chassis: ``chassis_mass`` at (com_offset, 0, com_height - r), central inertia of the solid
  chassis plate box (the same formula as ``make_spec``); a free body (quaternion floating).
- wheels: ``wheel_mass`` solid discs at (0, +-L, 0), central inertia
  m (3 r^2 + w^2) / 12 (transverse) and m r^2 / 2 (spin, about y); revolute joints about +y, no
  damping: positive speed rolls the wheel forward.
- collision: a sphere of radius r at each wheel centre (one contact under the axle); a
  frictionless sphere caster of ``caster_radius`` at (caster_offset, 0, caster_radius - r);
  the floor is a half space z <= 0. No other geometry.
- contact: point contact, compliant with Hunt & Crossley dissipation, solved by Drake's SAP
  solver in the ``kLagged`` approximation (`APPROXIMATION`): convex, so the solve never fails,
  and unlike ``kSap``/``kSimilar`` it has no O(dt mu v_slip) "gliding" of sliding contacts, the
  artefact of a convex relaxation that MuJoCo's soft model shows as a hop. The price is that the
  friction bound uses the previous step's normal force (mu N_0), a weak lag that only matters in
  impacts. Stiffness k = (static load) / ``rest_penetration`` for each contact (2 um default:
  MuJoCo's measured 1.8-2.1 um for the wheels on both presets). Friction is Coulomb,
  mu = ``friction`` on the wheels and 0 on the caster, regularised with Drake's stiction
  tolerance v_s (``stiction_tolerance``): a contact inside the cone creeps at less than v_s.
- servos: each wheel's joint actuator is an implicit PD controller with p = 0, d = kv =
  ``servo_gain`` and effort limit ``servo_torque_limit`` (Drake clamps kv (w_d - w) + u_ff to
  the limit inside the implicit step), i.e. the MuJoCo velocity servo torque = kv (w_cmd - w),
  clamped. With ``servo_feedforward`` the desired speed carries the same load feedforward as
  ``twowheel_mj.physics.feedforward.ServoFeedforward`` (rederived here from the public fields).

pydrake is an optional dependency, imported on first use: ``pip install 'twowheel-mj[drake]'``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from twowheel_mj.physics.params import VehicleParams

__all__ = [
    "APPROXIMATION",
    "DEFAULT_PENETRATION",
    "DEFAULT_STICTION",
    "DEFAULT_TIMESTEP",
    "DISSIPATION_RATIO",
    "FLOOR_STIFFNESS_RATIO",
    "GRAVITY",
    "SETTLE_TIME",
    "DrakeRun",
    "DrakeVehicle",
    "chassis_inertia",
    "feedforward",
    "run_drake",
    "wheel_inertia",
]

GRAVITY = 9.81
"""Gravity magnitude (m/s^2), MuJoCo's default in ``models/scene.xml``."""

DEFAULT_TIMESTEP = 1e-3
"""Drake's discrete step (s): half MuJoCo's 2 ms, so the servo and the contacts are resolved at
least as finely as there."""

DEFAULT_STICTION = 1e-3
"""Stiction tolerance v_s (m/s): Drake's default. Inside the friction cone a contact creeps at
less than v_s; at the cone's edge it slips at v_s. 1 mm/s is 0.05-0.5% of the speeds driven."""

DEFAULT_PENETRATION = 2e-6
"""Rest penetration the contact stiffness is chosen for (m): MuJoCo's settled wheels sink 1.8 um
(paper car) and 2.1 um (indoor robot) with its solref (0.004, 1), solimp (0.99, 0.995, 5e-4)."""

DISSIPATION_RATIO = 1.0
"""Hunt & Crossley dissipation as a damping ratio at the rest penetration: d = 2 zeta
sqrt(m_c / k) / x_0 (s/m), m_c the load's mass per contact; 1 = critically damped, as
MuJoCo's solref dampratio 1."""

APPROXIMATION = "lagged"
"""Drake's discrete contact approximation (`DiscreteContactApproximation.kLagged`): see the
module docstring."""

FLOOR_STIFFNESS_RATIO = 1e6
"""Floor stiffness over the wheel contact's: Drake combines two geometries' stiffness in series,
so a floor this much stiffer leaves each contact its own geometry's k and d (to 1e-6)."""

SETTLE_TIME = 0.3
"""Seconds at rest with zero commands before t = 0 (s): as the MuJoCo runner's
``twowheel_mj.physics.engines.SETTLE_TIME``; the contacts settle within a few ms."""

INSTALL_HINT = "the Drake second engine needs pydrake: pip install 'twowheel-mj[drake]'"
"""The one-line ImportError message when pydrake is missing (an optional dependency)."""


def _pydrake() -> dict[str, Any]:
    """pydrake's classes used here, by name (imported on first use).

    Raises:
      ImportError: pydrake is not installed (`INSTALL_HINT`).
    """
    try:
        import pydrake  # noqa: F401
    except ImportError:
        raise ImportError(INSTALL_HINT) from None
    from pydrake.geometry import AddContactMaterial, HalfSpace, ProximityProperties, Sphere
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.plant import (
        AddMultibodyPlantSceneGraph,
        CoulombFriction,
        DiscreteContactApproximation,
    )
    from pydrake.multibody.tree import (
        FixedOffsetFrame,
        PdControllerGains,
        RevoluteJoint,
        RotationalInertia,
        SpatialInertia,
    )
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    # A half-space floor makes Drake warn once per plant that deformable contact is unsupported.
    logging.getLogger("drake").setLevel(logging.ERROR)

    return dict(
        HalfSpace=HalfSpace, ProximityProperties=ProximityProperties, Sphere=Sphere,
        RigidTransform=RigidTransform, RotationMatrix=RotationMatrix,
        AddContactMaterial=AddContactMaterial,
        AddMultibodyPlantSceneGraph=AddMultibodyPlantSceneGraph,
        CoulombFriction=CoulombFriction, DiscreteContactApproximation=DiscreteContactApproximation,
        FixedOffsetFrame=FixedOffsetFrame, PdControllerGains=PdControllerGains,
        RevoluteJoint=RevoluteJoint, RotationalInertia=RotationalInertia,
        SpatialInertia=SpatialInertia, Simulator=Simulator, DiagramBuilder=DiagramBuilder,
        SpatialVelocity=SpatialVelocity,
    )  # fmt: skip


# Mass properties, from VehicleParams' public fields --------------------------------------------


def chassis_inertia(params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """(com position in the chassis frame (m), principal central moments (kg m^2)) of the chassis.

    The plate spans from a wheel radius ahead of the axle to the far side of the caster, between
    the wheels less a wheel width each side, 0.3 wheel radii thick (``make_spec``'s plate): a
    solid box of ``chassis_mass``.
    """
    p = params
    ahead = p.wheel_radius if p.caster_offset < 0 else -p.wheel_radius
    behind = p.caster_offset + math.copysign(p.caster_radius, p.caster_offset)
    x, y, z = abs(ahead - behind), 2 * p.half_width - 2 * p.wheel_width, 0.3 * p.wheel_radius
    moments = p.chassis_mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
    com = np.array([p.com_offset, 0.0, p.com_height - p.wheel_radius])
    return com, moments


def wheel_inertia(params: VehicleParams) -> np.ndarray:
    """Principal central moments of a wheel, a solid disc spinning about y (kg m^2)."""
    r, w, m = params.wheel_radius, params.wheel_width, params.wheel_mass
    transverse = m * (3 * r * r + w * w) / 12
    return np.array([transverse, params.wheel_spin_inertia, transverse])


def feedforward(
    params: VehicleParams,
    w_left: float,
    w_right: float,
    a_left: float = 0.0,
    a_right: float = 0.0,
) -> tuple[float, float]:
    """The servo's desired wheel speeds (rad/s) for commanded wheel speeds (rad/s) changing at
    (a_left, a_right) (rad/s^2): w + tau / kv with the steady-turn (and planned-acceleration) load
    torque tau (N m) of the commanded rolling motion (see
    ``twowheel_mj.physics.feedforward.ServoFeedforward``).

    F_L,R = (m d / 2) (omega^2 +- V_P omega / L) + m a_P / 2 -+ I_P alpha / (2 L), tau = r F +
    I_w a_w, m d = chassis_mass * (-com_offset) (the whole vehicle's m times its CoM offset).
    Returns the commands unchanged when ``params.servo_feedforward`` is False.
    """
    if not params.servo_feedforward:
        return w_left, w_right
    r, length, kv = params.wheel_radius, params.half_width, params.servo_gain
    gain = r / kv
    md = params.chassis_mass * -params.com_offset
    speed = 0.5 * r * (w_left + w_right)
    rate = r * (w_right - w_left) / (2.0 * length)
    half = 0.5 * md * gain
    common, differential = half * rate * rate, half * speed * rate / length
    alpha = r * (a_right - a_left) / (2.0 * length)
    common += 0.25 * params.total_mass * r * (a_left + a_right) * gain
    differential -= params.yaw_inertia * alpha / (2.0 * length) * gain
    spin = params.wheel_spin_inertia / kv
    return (w_left + common + differential + spin * a_left,
            w_right + common - differential + spin * a_right)  # fmt: skip


# The plant ---------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class DrakeVehicle:
    """A built Drake diagram of the vehicle (build once per parameter set with `build`).

    Attributes:
      params: the `VehicleParams` it was built from.
      timestep: discrete step (s).
      stiffness: point-contact stiffness of (wheel, caster) contacts (N/m, combined).
      dissipation: Hunt & Crossley dissipation of (wheel, caster) contacts (s/m).
      stiction_tolerance: v_s (m/s).
      diagram: the Drake ``Diagram`` (plant and scene graph).
      plant: its ``MultibodyPlant``.
      bodies: ``"chassis"``, ``"left"``, ``"right"`` -> the plant's rigid bodies.
      geometry_ids: ``"left"``, ``"right"``, ``"caster"``, ``"floor"`` -> collision geometry ids.
      joints: ``"left"``, ``"right"`` -> the wheels' revolute joints.
      instance: the vehicle's model instance.
      explicit_servo: True when the servos have no PD gains and `run_drake` applies the torque.
    """

    params: VehicleParams
    timestep: float
    stiffness: tuple[float, float]
    dissipation: tuple[float, float]
    stiction_tolerance: float
    diagram: Any
    plant: Any
    bodies: dict[str, Any]
    geometry_ids: dict[str, Any]
    joints: dict[str, Any]
    instance: Any
    explicit_servo: bool = False

    @classmethod
    def build(
        cls,
        params: VehicleParams,
        *,
        timestep: float = DEFAULT_TIMESTEP,
        stiction_tolerance: float = DEFAULT_STICTION,
        rest_penetration: float = DEFAULT_PENETRATION,
        approximation: str = APPROXIMATION,
        near_rigid_threshold: float | None = None,
        explicit_servo: bool = False,
    ) -> DrakeVehicle:
        """Build the plant for ``params`` (a `VehicleParams`).

        Args:
          params: the vehicle.
          timestep: discrete step (s).
          stiction_tolerance: friction regularisation v_s (m/s).
          rest_penetration: static penetration each contact's stiffness is chosen for (m).
          approximation: "lagged" (default), "similar" or "sap" (SAP solver variants), or
            "tamsi" (Drake's older non-convex solver; needs ``explicit_servo``).
          near_rigid_threshold: SAP's beta (None: Drake's default 1).
          explicit_servo: no PD controllers; `run_drake` applies clamp(kv (w_d - w)) from the
            state at each step's start through the actuation port (needed for "tamsi", which
            has no implicit actuators; stable only for kv dt < 2 I_w).

        Raises:
          ImportError: pydrake is not installed.
        """
        d = _pydrake()
        p = params
        r, length = p.wheel_radius, p.half_width
        wheel_load = p.wheel_load  # N_w = m g (1 - f_c) / 2
        caster_load = p.total_mass * GRAVITY * p.caster_weight_share
        k_wheel, k_caster = wheel_load / rest_penetration, caster_load / rest_penetration

        def hunt_crossley(load: float, k: float) -> float:
            mass = load / GRAVITY
            return 2.0 * DISSIPATION_RATIO * math.sqrt(mass / k) / rest_penetration

        diss_wheel, diss_caster = (
            hunt_crossley(wheel_load, k_wheel),
            hunt_crossley(caster_load, k_caster),
        )

        builder = d["DiagramBuilder"]()
        plant, _scene_graph = d["AddMultibodyPlantSceneGraph"](builder, time_step=timestep)
        approx = d["DiscreteContactApproximation"]
        plant.set_discrete_contact_approximation(
            {
                "lagged": approx.kLagged,
                "similar": approx.kSimilar,
                "sap": approx.kSap,
                "tamsi": approx.kTamsi,
            }[approximation]
        )
        plant.set_stiction_tolerance(stiction_tolerance)
        if near_rigid_threshold is not None:
            plant.set_sap_near_rigid_threshold(near_rigid_threshold)
        instance = plant.AddModelInstance("twowheel")
        SpatialInertia, RotationalInertia = d["SpatialInertia"], d["RotationalInertia"]
        RigidTransform = d["RigidTransform"]

        com, moments = chassis_inertia(p)
        chassis = plant.AddRigidBody(
            "chassis", instance,
            SpatialInertia.MakeFromCentralInertia(p.chassis_mass, com, RotationalInertia(*moments)),
        )  # fmt: skip
        wheel_moments = wheel_inertia(p)
        bodies, joints, gids = {"chassis": chassis}, {}, {}

        def props(k: float, diss: float, mu: float):
            pp = d["ProximityProperties"]()
            d["AddContactMaterial"](
                dissipation=diss, point_stiffness=k, friction=d["CoulombFriction"](mu, mu),
                properties=pp,
            )  # fmt: skip
            return pp

        for side, sign in (("left", 1.0), ("right", -1.0)):
            scale = getattr(p, f"{side}_wheel_radius_scale")
            r_i = r * scale
            wheel = plant.AddRigidBody(
                f"{side}_wheel", instance,
                SpatialInertia.MakeFromCentralInertia(p.wheel_mass, np.zeros(3),
                                                      RotationalInertia(*wheel_moments)),
            )  # fmt: skip
            axle = plant.AddFrame(
                d["FixedOffsetFrame"](
                    f"{side}_axle", chassis.body_frame(), RigidTransform([0.0, sign * length,
                                                                          r_i - r])
                )
            )  # fmt: skip
            joint = plant.AddJoint(
                d["RevoluteJoint"](f"{side}_wheel_joint", axle, wheel.body_frame(), [0, 1, 0], 0.0)
            )
            actuator = plant.AddJointActuator(f"{side}_wheel_motor", joint, p.servo_torque_limit)
            if not explicit_servo:
                actuator.set_controller_gains(d["PdControllerGains"](p=0.0, d=p.servo_gain))
            gids[side] = plant.RegisterCollisionGeometry(
                wheel, RigidTransform(), d["Sphere"](r_i), f"{side}_wheel_collision",
                props(k_wheel, diss_wheel, p.friction),
            )  # fmt: skip
            bodies[side], joints[side] = wheel, joint
        gids["caster"] = plant.RegisterCollisionGeometry(
            chassis, RigidTransform([p.caster_offset, 0.0, p.caster_radius - r]),
            d["Sphere"](p.caster_radius), "caster", props(k_caster, diss_caster, 0.0),
        )  # fmt: skip
        # The floor: Drake combines two geometries' stiffness in series (k1 k2 / (k1 + k2)),
        # dissipation stiffness-weighted (k2 d1 + k1 d2) / (k1 + k2) and friction as
        # 2 mu1 mu2 / (mu1 + mu2). A floor FLOOR_STIFFNESS_RATIO times stiffer than the wheel
        # leaves each contact its own geometry's k and d (to 1e-6) and, with mu = the wheels'
        # mu, gives mu on the wheels and 0 on the caster.
        gids["floor"] = plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform(), d["HalfSpace"](), "floor",
            props(FLOOR_STIFFNESS_RATIO * k_wheel, 0.0, p.friction),
        )  # fmt: skip
        plant.Finalize()
        diagram = builder.Build()
        return cls(p, timestep, (k_wheel, k_caster), (diss_wheel, diss_caster), stiction_tolerance,
                   diagram, plant, bodies, gids, joints, instance, explicit_servo)  # fmt: skip


# Runs --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class DrakeRun:
    """Samples of one Drake run (N samples, SI units).

    Attributes:
      t: time since the commands started (s), shape (N,); t = 0 is the settled state.
      pose: (x m, y m, theta rad) of P, the axle midpoint; theta unwrapped, shape (N, 3).
      speed: centre speed, P's velocity along the heading (m/s), shape (N,).
      lateral_speed: P's velocity to the vehicle's left (m/s), shape (N,).
      yaw_rate: chassis yaw rate (rad/s, CCW > 0), shape (N,).
      wheel_speed: wheel joint speeds (left, right) (rad/s), shape (N, 2).
      command: commanded wheel speeds (left, right) before the feedforward (rad/s), (N, 2).
      motor_torque: servo torque actually applied (left, right) (N m), shape (N, 2).
      normal_force: contact normal force on (left wheel, right wheel, caster) (N), (N, 3); 0 when
        out of contact.
      friction_force: friction force on each wheel from the floor in the chassis frame,
        (forward, lateral) (N), shape (N, 2, 2) [sample, wheel (left, right), component].
      slip_speed: each wheel's contact slip speed as Drake's contact results report it (m/s),
        shape (N, 2).
      lift: wheel centre height above its settled height (left, right) (m), shape (N, 2).
      penetration: contact depth of (left, right, caster) (m, > 0 in contact), shape (N, 3).
      timestep: discrete step (s).
      mu: the wheels' friction coefficient.
    """

    t: np.ndarray
    pose: np.ndarray
    speed: np.ndarray
    lateral_speed: np.ndarray
    yaw_rate: np.ndarray
    wheel_speed: np.ndarray
    command: np.ndarray
    motor_torque: np.ndarray
    normal_force: np.ndarray
    friction_force: np.ndarray
    slip_speed: np.ndarray
    lift: np.ndarray
    penetration: np.ndarray
    timestep: float
    mu: float

    @property
    def lateral_accel(self) -> np.ndarray:
        """omega * V_forward (m/s^2), > 0 towards the left, shape (N,)."""
        return self.yaw_rate * self.speed

    @property
    def friction_magnitude(self) -> np.ndarray:
        """|F_t| of each wheel (N), shape (N, 2)."""
        return np.linalg.norm(self.friction_force, axis=2)

    @property
    def friction_use(self) -> np.ndarray:
        """|F_t| / (mu N) of each wheel (NaN where N = 0): 1 at the cone's edge, shape (N, 2)."""
        return _ratio(self.friction_magnitude, self.mu * self.normal_force[:, :2])


def _ratio(force: np.ndarray, normal: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(normal > 0, force / normal, np.nan)


def run_drake(
    params: VehicleParams,
    v_left: float,
    v_right: float,
    duration: float,
    *,
    ramp: float = 0.0,
    timestep: float = DEFAULT_TIMESTEP,
    record_every: int = 10,
    vehicle: DrakeVehicle | None = None,
    stiction_tolerance: float = DEFAULT_STICTION,
    rest_penetration: float = DEFAULT_PENETRATION,
    at_speed: bool = False,
) -> DrakeRun:
    """Drive wheel speeds (V_L, V_R) (m/s) on the Drake vehicle and record what it did.

    The vehicle settles `SETTLE_TIME` at rest (wheels touching, zero command), then the command
    rises linearly from 0 to (V_L, V_R) over ``ramp`` seconds (ratio-preserving: R fixed; 0 is a
    step) and holds to ``duration``. Each step's command is the command at its midpoint, as the
    MuJoCo runner's staircase. The servo gets the load feedforward of the command and its ramp
    rate when ``params.servo_feedforward``.

    Args:
      params: a `VehicleParams`.
      v_left, v_right: wheel rim speeds (m/s).
      duration: seconds from the command start to the end (s).
      ramp: seconds to reach full speed (s, >= 0).
      timestep: Drake's discrete step (s); ignored if ``vehicle`` is given.
      record_every: sample every this many steps.
      vehicle: a prebuilt `DrakeVehicle` (built for ``params``) to reuse.
      stiction_tolerance, rest_penetration: see `DrakeVehicle.build`.
      at_speed: start in the steady rolling motion of the full command (no ramp, no settle of
        the motion: the wheels spin at V / r and P moves at V_P, omega).

    Returns:
      The `DrakeRun`.

    Raises:
      ImportError: pydrake is not installed.
    """
    if vehicle is None:
        vehicle = DrakeVehicle.build(params, timestep=timestep,
                                     stiction_tolerance=stiction_tolerance,
                                     rest_penetration=rest_penetration)  # fmt: skip
    p = vehicle.params
    d = _pydrake()
    plant, diagram = vehicle.plant, vehicle.diagram
    dt = vehicle.timestep
    r, length = p.wheel_radius, p.half_width
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    chassis = vehicle.bodies["chassis"]
    # Settled height: the wheels sink by their rest penetration.
    z0 = r - vehicle.params.wheel_load / vehicle.stiffness[0]
    plant.SetFreeBodyPose(pc, chassis, d["RigidTransform"]([0.0, 0.0, z0]))
    desired = plant.get_desired_state_input_port(vehicle.instance)
    actuation = plant.get_actuation_input_port(vehicle.instance)
    actuation.FixValue(pc, np.zeros(2))
    desired.FixValue(pc, np.zeros(4))
    simulator = d["Simulator"](diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(SETTLE_TIME)
    t_start = context.get_time()

    if at_speed:
        speed = 0.5 * (v_left + v_right)
        rate = (v_right - v_left) / (2.0 * length)
        # Heading 0: P moves along +x at V_P and the chassis yaws at omega.
        plant.SetFreeBodySpatialVelocity(
            pc, chassis, d["SpatialVelocity"](w=[0, 0, rate], v=[speed, 0, 0])
        )
        vehicle.joints["left"].set_angular_rate(pc, v_left / r)
        vehicle.joints["right"].set_angular_rate(pc, v_right / r)

    left_j, right_j = vehicle.joints["left"], vehicle.joints["right"]
    gid = vehicle.geometry_ids
    contact_port = plant.get_contact_results_output_port()
    steps = int(round(duration / dt))
    rows = []
    rest = None
    top = np.array([v_left, v_right]) / r

    def command_at(t: float) -> tuple[np.ndarray, np.ndarray]:
        if ramp > 0 and t < ramp and not at_speed:
            return top * (t / ramp), top / ramp
        return top, np.zeros(2)

    def record(step: int, cmd: np.ndarray) -> None:
        nonlocal rest
        X = plant.EvalBodyPoseInWorld(pc, chassis)
        V = plant.EvalBodySpatialVelocityInWorld(pc, chassis)
        R = X.rotation().matrix()
        theta = math.atan2(R[1, 0], R[0, 0])
        vel = V.translational()
        heading = np.array([math.cos(theta), math.sin(theta)])
        left_dir = np.array([-heading[1], heading[0]])
        wl, wr = left_j.get_angular_rate(pc), right_j.get_angular_rate(pc)
        zl = plant.EvalBodyPoseInWorld(pc, vehicle.bodies["left"]).translation()[2]
        zr = plant.EvalBodyPoseInWorld(pc, vehicle.bodies["right"]).translation()[2]
        if rest is None:
            rest = np.array([zl, zr])
        results = contact_port.Eval(pc)
        normal = np.zeros(3)
        friction = np.zeros((2, 2))
        slip = np.zeros(2)
        depth = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            ids = {pair.id_A, pair.id_B}
            force = np.asarray(info.contact_force())  # on body B, world frame
            # Force on the vehicle's body from the floor: +force if the vehicle is B.
            if pair.id_B == gid["floor"]:
                force = -force
            for k, name in enumerate(("left", "right", "caster")):
                if gid[name] in ids:
                    normal[k] = force[2]
                    depth[k] = pair.depth
                    if k < 2:
                        friction[k] = (force[:2] @ heading, force[:2] @ left_dir)
                        slip[k] = info.slip_speed()
        rows.append((
            (step * dt), X.translation()[0], X.translation()[1], theta,
            float(vel[:2] @ heading), float(vel[:2] @ left_dir), float(V.rotational()[2]), wl, wr,
            cmd[0], cmd[1], *normal, *friction.ravel(), *slip, zl - rest[0], zr - rest[1],
            *depth,
        ))  # fmt: skip

    record(0, np.zeros(2) if not at_speed else top)
    for n in range(steps):
        cmd, slope = command_at((n + 0.5) * dt)
        wd = feedforward(p, cmd[0], cmd[1], slope[0], slope[1])
        if vehicle.explicit_servo:
            w = np.array([left_j.get_angular_rate(pc), right_j.get_angular_rate(pc)])
            limit = p.servo_torque_limit
            actuation.FixValue(pc, np.clip(p.servo_gain * (np.asarray(wd) - w), -limit, limit))
        else:
            desired.FixValue(pc, np.array([0.0, 0.0, wd[0], wd[1]]))
        simulator.AdvanceTo(t_start + (n + 1) * dt)
        if (n + 1) % record_every == 0 or n + 1 == steps:
            record(n + 1, cmd)
    a = np.array(rows)
    pose = a[:, 1:4].copy()
    pose[:, 2] = np.unwrap(pose[:, 2])
    wheel_speed = a[:, 7:9]
    command = a[:, 9:11]
    wd = np.array([feedforward(p, c[0], c[1]) for c in command])
    torque = np.clip(p.servo_gain * (wd - wheel_speed), -p.servo_torque_limit,
                     p.servo_torque_limit)  # fmt: skip
    return DrakeRun(
        t=a[:, 0], pose=pose, speed=a[:, 4], lateral_speed=a[:, 5], yaw_rate=a[:, 6],
        wheel_speed=wheel_speed, command=command, motor_torque=torque,
        normal_force=a[:, 11:14], friction_force=a[:, 14:18].reshape(-1, 2, 2),
        slip_speed=a[:, 18:20], lift=a[:, 20:22], penetration=a[:, 22:25], timestep=dt,
        mu=float(p.friction),
    )  # fmt: skip
