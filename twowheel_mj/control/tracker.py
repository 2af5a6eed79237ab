"""A reference tracker: Kanayama's tracking law driving the step API along a motion profile.

The law is that of Y. Kanayama, Y. Kimura, F. Miyazaki and T. Noguchi, "A stable tracking control
method for an autonomous mobile robot", Proc. IEEE ICRA 1990, pp. 384-389. The reference is a
time-parameterised pose p_r(t) = (x_r, y_r, theta_r) with its twist (v_r, omega_r); the error is
taken in the vehicle's body frame,

    e_x =  cos(theta) (x_r - x) + sin(theta) (y_r - y)        (m, ahead of the vehicle > 0)
    e_y = -sin(theta) (x_r - x) + cos(theta) (y_r - y)        (m, to its left > 0)
    e_theta = theta_r - theta                                 (rad, CCW > 0)

and the command (Kanayama's eq. for (v, omega), his "error posture" p_e) is

    v     = v_r cos(e_theta) + K_x e_x
    omega = omega_r + v_r K_y e_y + max(|v_r| K_theta, K_h) sin(e_theta)

Two changes to the published law, both where it is silent or unstable:

- Reverse. Kanayama's heading term is v_r K_theta sin(e_theta). Linearised about e = 0 at a
  constant v_r the lateral error obeys e_y'' + v_r K_theta e_y' + v_r^2 K_y e_y = 0: damped for
  v_r > 0, *anti*-damped when reversing. With |v_r| the polynomial is s^2 + |v_r| K_theta s +
  v_r^2 K_y in either direction (the K_y term keeps v_r's sign: e_y' = v_r e_theta).
- Spins and halts. At v_r = 0 (a spin, a halt, the ends of every ramp) the published heading
  term vanishes and omega = omega_r is open loop. The floor K_h (1/s) keeps a proportional
  heading correction; above |v_r| = K_h / K_theta the law is Kanayama's. During a spin the
  along-heading error is held by K_x; the lateral error cannot be corrected without moving (a
  differential drive cannot move sideways) and is left to the next straight.

Gains (`Gains`), their units and how the defaults are chosen:

- K_y (1/m^2): lateral stiffness. Lateral and heading errors settle over a travelled distance
  ell = 1 / sqrt(K_y) (m), whatever the speed: the natural frequency is |v_r| sqrt(K_y).
- K_theta (1/m): heading damping. K_theta = 2 sqrt(K_y) makes the lateral loop critically
  damped (Kanayama's own choice; the polynomial above has a double root at -|v_r| / ell).
- K_x (1/s): along-track stiffness: e_x decays as exp(-K_x t) (first order: e_x' = -K_x e_x).
- K_h (1/s): heading stiffness when the reference barely moves (spins, halts, ramp ends).

`Gains.for_vehicle` takes ell = L / 2 (half the half width) and K_x = K_h = 2 1/s (a 0.5 s time
constant: 50 control periods at 10 ms, slow against the servos' ~10 ms and the one-step sensor
delay, fast against the drift it corrects). On the paper vehicle (L = 1.8 m) that is
K_y = 1.23 1/m^2, K_theta = 2.22 1/m: at 1.5 m/s the lateral loop's double pole sits at
1.7 rad/s. docs/tracking.md has the measurements the choice rests on (softer K_y leaves a
lateral lag on arcs: the law is proportional and an arc needs a steady yaw correction).

Commands. (v, omega) become wheel speeds V_L,R = v -+ omega L (eq. 7 inverted) and are clamped
to the servo range by scaling both by one factor (so the commanded curvature is kept); how many
periods were clamped is reported (`TrackingRun.clamped`). They are held one control period
(`twowheel_mj.control.stepper.Stepper`). The feed-forward twist is the reference's at the period's
midpoint, the mean over the period of a linear ramp (as `CommandProfile.schedule` takes it).

Control period: 10 ms by default, not the step API's 20 ms. The commands jump each period (a
zero-order hold): along a ramp of acceleration a by a T per wheel, which the servo catches up
within its ~10 ms time constant tau, a brief extra a T / tau. The derived ramp acceleration is
half of what friction holds, so at 20 ms the peak reaches the limit and on mu = 0.3 the wheels
slip at every jump (the stadium's odometry drifted 0.11 m from the truth at 20 ms, 0.014 m at
10 ms and at 4 ms; docs/tracking.md).

Reference. `track` follows a program's ramp profile (`twowheel_mj.analytic.profiles`):
ratio-preserving
ramps, so its kinematics are exact and, below the acceleration limit, feasible for the servos.
A step profile's reference is not (a wheel cannot jump to its speed), so it is not offered.

Pose. ``pose_source="truth"`` feeds the law the simulator's pose of P (the observation's);
``"odometry"`` the robot's dead reckoning from its encoders (`twowheel_mj.control.odometry`),
which is what a robot has: it drifts with slip, and the tracker follows the drifted pose.

Metrics (`TrackingRun`): closure error (final vs planned final position of P, m, as
`twowheel_mj.physics.analysis.closure_error`), worst path deviation (`path_deviation`: the largest
distance of P from the planned path, each sample to the nearest point of the path, m) and
worst tracking error (time-aligned, |P(t) - p_r(t)|, m).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.profiles import CommandProfile, profile_program
from twowheel_mj.analytic.segments import Program
from twowheel_mj.control.odometry import Encoders, Odometry, OdometryParams
from twowheel_mj.control.stepper import Stepper
from twowheel_mj.physics import analysis
from twowheel_mj.physics.faults import SimulationError
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import check_program
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.utils.inputs import choice, finite_number

__all__ = [
    "POSE_SOURCES",
    "Gains",
    "TrackingRun",
    "body_error",
    "clamp_to_servos",
    "kanayama_command",
    "path_deviation",
    "track",
]

POSE_SOURCES = ("truth", "odometry")


@dataclasses.dataclass(frozen=True)
class Gains:
    """Gains of the tracking law (see the module docstring for the law and the defaults).

    Attributes:
      k_x: K_x (1/s), along-track error to speed: e_x decays as exp(-K_x t).
      k_y: K_y (1/m^2), lateral error to yaw rate per unit speed; ell = 1 / sqrt(K_y) is the
        distance over which a lateral error settles.
      k_theta: K_theta (1/m), heading error to yaw rate per unit speed; 2 sqrt(K_y) is
        critical damping.
      k_heading: K_h (1/s), the heading gain's floor where the reference speed is near zero
        (spins, halts).

    Raises:
      ValueError: a gain that is not a finite number > 0 (named).
    """

    k_x: float
    k_y: float
    k_theta: float
    k_heading: float

    def __post_init__(self) -> None:
        for name, unit in (("k_x", "1/s"), ("k_y", "1/m^2"), ("k_theta", "1/m"),
                           ("k_heading", "1/s")):  # fmt: skip
            value = finite_number(name, getattr(self, name), unit, minimum=0.0, strict=True)
            object.__setattr__(self, name, value)

    @classmethod
    def critically_damped(
        cls, settle_length: float, *, k_x: float = 2.0, k_heading: float = 2.0
    ) -> Gains:
        """K_y = 1 / ell^2, K_theta = 2 / ell (critical damping) for a settling length
        ``settle_length`` ell (m); ``k_x`` and ``k_heading`` in 1/s."""
        ell = finite_number("settle_length", settle_length, "m", minimum=0.0, strict=True)
        return cls(k_x=k_x, k_y=1.0 / ell**2, k_theta=2.0 / ell, k_heading=k_heading)

    @classmethod
    def for_vehicle(cls, half_width: float) -> Gains:
        """The defaults for a vehicle of half width L (m): ell = L / 2, K_x = K_h = 2 1/s."""
        length = finite_number("half_width", half_width, "m", minimum=0.0, strict=True)
        return cls.critically_damped(0.5 * length)


def body_error(pose, reference) -> tuple[float, float, float]:
    """(e_x m, e_y m, e_theta rad): the reference pose seen from the vehicle's body frame
    (x ahead, y to the left). e_theta is the plain difference (continuous headings)."""
    x, y, theta = (float(v) for v in pose)
    dx, dy = float(reference[0]) - x, float(reference[1]) - y
    cos, sin = math.cos(theta), math.sin(theta)
    return cos * dx + sin * dy, -sin * dx + cos * dy, float(reference[2]) - theta


def kanayama_command(
    error: tuple[float, float, float], v_ref: float, omega_ref: float, gains: Gains
) -> tuple[float, float]:
    """The law's twist (v m/s, omega rad/s) for a body-frame error and the reference twist
    (v_r m/s, omega_r rad/s); see the module docstring."""
    e_x, e_y, e_theta = error
    v = v_ref * math.cos(e_theta) + gains.k_x * e_x
    heading_gain = max(abs(v_ref) * gains.k_theta, gains.k_heading)
    omega = omega_ref + v_ref * gains.k_y * e_y + heading_gain * math.sin(e_theta)
    return v, omega


def clamp_to_servos(v_left: float, v_right: float, limit: float) -> tuple[float, float, bool]:
    """(V_L, V_R) scaled by one factor so that neither exceeds ``limit`` (m/s) in magnitude
    (the ratio, hence the curvature, is kept), and whether it was scaled."""
    top = max(abs(v_left), abs(v_right))
    if top <= limit:
        return v_left, v_right, False
    scale = limit / top
    return v_left * scale, v_right * scale, True


@dataclasses.dataclass(frozen=True)
class TrackingRun:
    """What `track` did.

    Attributes:
      trajectory: the physics run (a sample every control period); ``odometry`` holds the
        robot's dead reckoning, ``reference`` the kinematics of the commands sent.
      planned: the reference pose p_r at every sample time (x m, y m, theta rad), (N, 3).
      closure_error: |final P - planned final P| (m).
      path_deviation: largest distance of P from the planned path (m), see `path_deviation`.
      tracking_error: largest |P(t) - p_r(t)| over the samples (m), time-aligned.
      clamped: control periods whose command was scaled into the servo range.
      pose_source: "truth" or "odometry".
      gains: the gains used.
      fault: the `SimulationError` that ended the run early (its time and segment), or None.
    """

    trajectory: Trajectory
    planned: np.ndarray
    closure_error: float
    path_deviation: float
    tracking_error: float
    clamped: int
    pose_source: str
    gains: Gains
    fault: SimulationError | None = None


def path_deviation(points: np.ndarray, program: Program) -> float:
    """Largest distance (m) from any of ``points`` (N, 2) to the program's planned path: each
    point's distance to the nearest point of the path, in space, whatever the time.

    The path is exact, not sampled: each segment is a line (a straight), an arc of the circle
    eqs. (5)-(7) give (centre P_0 + R (-sin theta_0, cos theta_0), R = V_P / omega, swept
    omega T) or a point (a spin, a halt). Ramps that keep the wheel-speed ratio trace this same
    path, only later, so it is the planned path of every variant. Where the path crosses itself
    (the bow-tie at the origin) a point is measured to the nearer branch, so a deviation there
    reads low.
    """
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    waypoints = program.waypoints()
    nearest = np.full(len(xy), np.inf)
    for segment, begin, finish in zip(program.segments, waypoints[:-1], waypoints[1:],
                                      strict=True):  # fmt: skip
        nearest = np.minimum(nearest, _distance_to_segment(xy, segment, begin, finish,
                                                           program.half_width))  # fmt: skip
    return float(np.max(nearest))


def _distance_to_segment(xy, segment, begin, finish, half_width: float) -> np.ndarray:
    """Distance (m) of each point of ``xy`` to one segment's planned path from ``begin`` to
    ``finish`` (poses)."""
    speed, rate = segment.center_speed(), segment.yaw_rate(half_width)
    corners = np.minimum(np.linalg.norm(xy - begin[:2], axis=1),
                         np.linalg.norm(xy - finish[:2], axis=1))  # fmt: skip
    if speed == 0.0 or segment.duration == 0.0:  # a spin or a halt: P stays at a point
        return corners
    if rate == 0.0:  # a straight: the line from begin to finish
        edge = finish[:2] - begin[:2]
        rel = xy - begin[:2]
        along = np.clip(rel @ edge / float(edge @ edge), 0.0, 1.0)
        return np.linalg.norm(rel - along[:, None] * edge, axis=1)
    radius = speed / rate  # signed: the centre is on the left for R > 0 (eq. 15)
    centre = kinematics.circle_center(begin, segment.v_left, segment.v_right, half_width)
    sweep = rate * segment.duration  # the radius vector turns with the heading
    rel = xy - centre
    start = math.atan2(begin[1] - centre[1], begin[0] - centre[0])
    turned = np.mod(math.copysign(1.0, sweep) * (np.arctan2(rel[:, 1], rel[:, 0]) - start),
                    2.0 * math.pi)  # fmt: skip
    on_arc = (turned <= abs(sweep)) | (abs(sweep) >= 2.0 * math.pi)
    to_circle = np.abs(np.linalg.norm(rel, axis=1) - abs(radius))
    return np.where(on_arc, to_circle, corners)


def track(
    program: Program,
    params: VehicleParams | None = None,
    *,
    vehicle: Vehicle | None = None,
    pose_source: str = "truth",
    gains: Gains | None = None,
    control_period: float = 0.01,
    max_accel: float | None = None,
    odometry: OdometryParams | None = None,
    seed: int | None = 0,
    profile: CommandProfile | None = None,
    start_pose: tuple[float, float, float] | None = None,
    hold: str = "step",
) -> TrackingRun:
    """Drive ``program`` with the tracking law along its ramp profile (module docstring).

    Args:
      program: the plan, planned for this vehicle's L.
      params: vehicle parameters (default the paper's); give this or ``vehicle``.
      vehicle: a prebuilt `Vehicle`.
      pose_source: ``"truth"`` (the simulator's pose of P) or ``"odometry"`` (the robot's
        dead reckoning from its encoders, updated every control period).
      gains: the law's gains; default `Gains.for_vehicle` of the vehicle's L.
      control_period: how long each command is held (s), a whole number of physics steps;
        10 ms by default (see the module docstring for why not 20).
      max_accel: the reference ramps' wheel acceleration (m/s^2); default the vehicle's
        ``accel_limit`` (as `twowheel_mj.physics.sim.simulate`).
      odometry: the robot's beliefs and encoders for ``"odometry"``; default nominal (the
        vehicle's nominal wheel radius, the program's L, exact encoders).
      seed: encoder noise seed.
      profile: the reference, a ramp `CommandProfile` of ``program`` (default: made here).
      start_pose: where P starts, at rest (x m, y m, theta rad); default the program's pose0.
        An offset start shows the law converging; the odometry starts there too (the robot
        knows where it was put).
      hold: how each command is held over its period (`twowheel_mj.control.stepper.Stepper`):
        ``"step"`` (default) or ``"ramp"`` (linear from the last command, no jumps).

    Raises:
      ValueError: a bad argument (named), a program the vehicle cannot drive.
    """
    choice("pose_source", pose_source, POSE_SOURCES)
    stepper = Stepper(params, vehicle=vehicle, control_period=control_period, hold=hold)
    vehicle = stepper.vehicle
    check_program(program, vehicle)
    if gains is None:
        gains = Gains.for_vehicle(program.half_width)
    if not isinstance(gains, Gains):
        raise ValueError(f"gains must be a Gains, got {type(gains).__name__}")
    if profile is None:
        accel = vehicle.params.accel_limit if max_accel is None else max_accel
        profile = profile_program(program, profile="ramp", max_accel=accel)
    elif not isinstance(profile, CommandProfile) or profile.profile != "ramp":
        raise ValueError("profile must be a ramp CommandProfile (a step's reference is infeasible)")
    if odometry is None:
        odometry = OdometryParams.nominal(stepper.wheel_radius, program.half_width)
    if not isinstance(odometry, OdometryParams):
        raise ValueError(f"odometry must be an OdometryParams, got {type(odometry).__name__}")

    period, length = stepper.control_period, stepper.half_width
    periods = int(math.ceil(profile.duration / period - 1e-9))
    # The reference pose at each observation's time (a physics step before the period's end,
    # `Stepper.observation`), and the feed-forward twist and segment at each period's middle.
    observed_at = np.maximum(np.arange(periods + 1) * period - period / stepper.control_steps, 0)
    reference = profile.pose(observed_at)
    middle = (np.arange(periods) + 0.5) * period
    speeds = profile.speeds_at(middle)
    v_ref, omega_ref = kinematics.to_twist(speeds[:, 0], speeds[:, 1], profile.half_width)
    labels = profile.segment_at(middle)

    observation = stepper.reset(program.pose0 if start_pose is None else start_pose)
    encoders = Encoders(odometry, seed=seed)
    start = tuple(float(v) for v in observation.pose)
    dead_reckoning = Odometry(odometry, start, encoders.read(*observation.wheel_angle))
    odometry_log = [dead_reckoning.pose]
    clamped = 0
    for k in range(periods):
        pose = observation.pose if pose_source == "truth" else dead_reckoning.pose
        error = body_error(pose, reference[k])
        v, omega = kanayama_command(error, float(v_ref[k]), float(omega_ref[k]), gains)
        v_left, v_right, scaled = clamp_to_servos(
            *kinematics.from_twist(v, omega, length), stepper.max_wheel_speed
        )
        clamped += scaled
        observation = stepper.step(v_left, v_right, segment=int(labels[k]))
        dead_reckoning.update(*encoders.read(*observation.wheel_angle))
        odometry_log.append(dead_reckoning.pose)
        if stepper.fault is not None:
            break
    trajectory = stepper.trajectory()
    if len(trajectory) == len(odometry_log):
        trajectory = dataclasses.replace(trajectory, odometry=np.array(odometry_log))
    if len(trajectory) == len(reference) and np.allclose(trajectory.t, observed_at, atol=1e-12):
        planned = reference  # sampled at the observations (`CommandProfile.pose` is slow)
    else:
        planned = profile.pose(trajectory.t)
    offset = trajectory.pose[:, :2] - planned[:, :2]
    return TrackingRun(
        trajectory=trajectory,
        planned=planned,
        closure_error=analysis.closure_error(trajectory, program),
        path_deviation=path_deviation(trajectory.pose[:, :2], program),
        tracking_error=float(np.max(np.linalg.norm(offset, axis=1))),
        clamped=clamped,
        pose_source=pose_source,
        gains=gains,
        fault=stepper.fault,
    )
