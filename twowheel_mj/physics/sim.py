"""The physics runner: a `Program` of constant wheel speeds driven on the MuJoCo vehicle.

The controller is the paper's: each segment holds its wheel speeds, commanded to the velocity
servos as wheel angular speeds omega_wheel = V / r, and switches at the segment boundaries. Nothing
closes a loop on the pose in `simulate`. `simulate_controlled` is the closed-loop runner: a
`Controller` (see `twowheel_mj.control.closed_loop`) sees the encoders and the true pose after every
physics step and decides the commands and when each segment ends. Both are the stepping core
(`twowheel_mj.physics.loop`) with a different command source.

Timing: segment k runs the physics steps n with start_k <= (n + 1/2) dt < start_{k+1}, so each
boundary lands on the nearest step (error <= dt/2, no drift). Samples are taken every
``record_every`` steps and at every segment boundary, so each segment's end is a sample.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from twowheel_mj.analytic.profiles import CommandProfile, profile_program
from twowheel_mj.analytic.segments import Program
from twowheel_mj.physics import servo
from twowheel_mj.physics.assembly import build_trajectory
from twowheel_mj.physics.engines import SETTLE_TIME, SingleEngine
from twowheel_mj.physics.faults import MAX_WHEEL_LIFT, SimulationError, raise_on_warning
from twowheel_mj.physics.loop import run
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.rolled import run_schedule
from twowheel_mj.physics.sources import Controller, ControllerSource, Schedule
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.utils.inputs import integer

__all__ = [
    "MAX_RECORD_BYTES",
    "MAX_WHEEL_LIFT",
    "SETTLE_TIME",
    "Controller",
    "RunPlan",
    "SimulationError",
    "check_program",
    "plan_run",
    "raise_on_warning",
    "settled_data",
    "simulate",
    "simulate_controlled",
]

MAX_RECORD_BYTES = 256 * 2**20
"""Most memory a run's sensor recording may take (bytes): 256 MiB is ~1e6 samples, 2.9
simulated hours at 100 Hz. The recording, the `Trajectory` built from it and its copies take
about four times this at their peak, so a run stays near 1 GiB; longer programs are refused
before running, naming the longest duration that fits."""


def check_program(program: Program, vehicle: Vehicle) -> None:
    """Refuse, before running, a program this vehicle cannot drive as planned.

    Raises:
      ValueError: a segment's wheel speed beyond the servo's range (names the segment and both
        units), or a program planned for another L (the vehicle owns L: plan the program from it).
    """
    if not isinstance(program, Program):
        raise ValueError(f"program must be a Program, got {type(program).__name__}")
    geometry = vehicle.geometry
    if not math.isclose(program.half_width, geometry.half_width, rel_tol=1e-9):
        raise ValueError(
            f"program is planned for half_width {program.half_width:g} m but the vehicle has "
            f"L = {geometry.half_width:g} m; plan it for this vehicle (e.g. "
            f"stadium(half_width={geometry.half_width:g}))"
        )
    limit = geometry.max_wheel_speed
    for i, segment in enumerate(program.segments):
        for side, speed in (("v_left", segment.v_left), ("v_right", segment.v_right)):
            rate = speed / geometry.wheel_radius
            if abs(rate) > limit * (1 + 1e-12):
                raise ValueError(
                    f"segments[{i}].{side} = {speed:g} m/s needs {rate:.4g} rad/s, beyond the "
                    f"wheel servo range +-{limit:g} rad/s (+-{limit * geometry.wheel_radius:.4g}"
                    " m/s) of this vehicle"
                )


def _schedule(program: Program, timestep: float) -> np.ndarray:
    """First physics step of each segment and the total step count, shape (n_segments + 1,)."""
    steps = np.rint(program.start_times() / timestep).astype(np.int64)
    return np.maximum.accumulate(steps)


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """A program turned into physics steps for one vehicle (what `simulate` and a batch share).

    The commands come in pieces, each held over a range of physics steps; a segment is one piece
    or several (a motion profile's ramp is a staircase of pieces).

    Attributes:
      starts: first step of each piece, then the total step count, shape (K + 1,) int.
      commands: wheel servo commands (left, right) per piece (rad/s), shape (K, 2).
      segment: program segment of each piece, shape (K,) int.
      pose0: initial pose of P (x m, y m, theta rad).
      n_segments: segments of the program.
      initial_speeds: (V_L, V_R) (m/s) the vehicle moves at when the run starts: (0, 0) at
        rest, the first segment's at speed.
      accels: the commands' planned rate of change per piece (rad/s^2), shape (K, 2), for the
        servo's load feedforward; None for the step profile (its commands jump).
      profile: the command profile the pieces were cut from (`plan_run` keeps it, so a caller
        that also wants it, e.g. ``path`` for a blend's corners, need not build it again).
    """

    starts: np.ndarray
    commands: np.ndarray
    segment: np.ndarray
    pose0: tuple[float, float, float]
    n_segments: int
    initial_speeds: tuple[float, float] = (0.0, 0.0)
    accels: np.ndarray | None = None
    profile: CommandProfile | None = None

    @property
    def total_steps(self) -> int:
        return int(self.starts[-1])

    def schedule(self) -> Schedule:
        """A fresh open-loop command source for this plan."""
        return Schedule(self.starts, self.commands, self.segment, self.accels)

    def timing_key(self) -> tuple:
        """Plans with equal keys sample at the same steps (they can share a batch)."""
        return (tuple(self.starts.tolist()), tuple(self.segment.tolist()))


def check_record_every(record_every: int) -> int:
    """``record_every`` if it is an integer >= 1 (steps), else ValueError naming it."""
    return integer("record_every", record_every, "step", minimum=1)


def check_recording_size(
    duration: float, vehicle: Vehicle, *, record_every: int, n_segments: int = 1
) -> None:
    """Refuse a run whose recording would pass `MAX_RECORD_BYTES`, naming the longest duration
    that fits at this ``record_every``."""
    timestep = float(vehicle.model.opt.timestep)
    row = (vehicle.model.nsensordata + 4) * 8  # sensordata, ctrl, segment, step
    samples = duration / timestep / record_every + n_segments + 1
    if samples * row > MAX_RECORD_BYTES:
        longest = (MAX_RECORD_BYTES / row - n_segments - 1) * record_every * timestep
        raise ValueError(
            f"duration {duration:.6g} s records {samples:.3g} samples ({samples * row / 2**20:.4g}"
            f" MiB, limit {MAX_RECORD_BYTES / 2**20:g} MiB): at record_every = {record_every} "
            f"({record_every * timestep * 1000:g} ms) the longest run is {longest:.6g} s; "
            "shorten it or raise record_every"
        )


def plan_run(
    program: Program,
    vehicle: Vehicle,
    *,
    record_every: int = 5,
    profile: str = "ramp",
    transition: str = "stop",
    start: str = "rest",
    end: str = "rest",
    max_accel: float | None = None,
    allow_saturation: bool = False,
    max_jerk: float | None = None,
) -> RunPlan:
    """Validate ``program`` for ``vehicle`` and turn it into steps and commands.

    Args:
      program: the plan.
      vehicle: the vehicle it runs on.
      record_every: sample period (physics steps).
      profile, transition, start, end: the motion profile (`twowheel_mj.analytic.profiles`).
      max_accel: wheel acceleration limit of the ramp profile (m/s^2); default the vehicle's
        `VehicleParams.accel_limit`, lowered for a program whose steady torque leaves the ramp
        less room (`twowheel_mj.physics.servo.program_accel`).
      allow_saturation: run a program whose steady torque exceeds the servo limit (refused by
        default, `twowheel_mj.physics.servo.check_holdable`), to see the servos saturate.
      max_jerk: wheel jerk limit of the scurve profile (m/s^3); default 10 max_accel per s.

    Raises:
      ValueError: as `check_program`, a steady torque beyond the servo limit, a bad option, or
        a recording too large.
    """
    check_record_every(record_every)
    check_program(program, vehicle)
    if not allow_saturation:
        servo.check_holdable(vehicle.params, program.segments)
    if max_accel is None:
        max_accel = servo.program_accel(vehicle.params, program.segments)
    command = profile_program(
        program, profile=profile, transition=transition, start=start, end=end,
        max_accel=max_accel, max_jerk=max_jerk,
    )  # fmt: skip
    try:
        check_recording_size(
            command.duration, vehicle, record_every=record_every, n_segments=len(program.segments)
        )
    except ValueError as error:
        if command.duration <= 2 * program.duration + 60:
            raise
        # the ramps made it long: say why (a huge wheel_radius makes the accel limit tiny)
        p = vehicle.params
        raise ValueError(
            f"the {program.duration:.6g} s program's ramps at max_accel = {max_accel:.3g} m/s^2 "
            f"last {command.duration:.3g} s (the accel limit follows the vehicle: wheel_radius "
            f"= {p.wheel_radius:g} m, chassis_mass = {p.chassis_mass:g} kg); {error}"
        ) from None
    timestep = float(vehicle.model.opt.timestep)
    radius = vehicle.geometry.wheel_radius
    n = len(program.segments)
    accels = None
    if profile == "step":  # one piece per segment, boundaries on the nearest step
        starts = _schedule(program, timestep)
        commands = np.array([(s.v_left / radius, s.v_right / radius) for s in program.segments])
        segment = np.arange(n)
    else:
        starts, speeds, segment = command.schedule(timestep)
        commands = speeds / radius
        accels = command.slope_at((starts[:-1] + 0.5) * timestep) / radius
    return RunPlan(
        starts, commands, segment, program.pose0, n, command.initial_speeds, accels, command
    )


def settled_data(vehicle: Vehicle, pose0: tuple[float, float, float]) -> mujoco.MjData:
    """A fresh MjData with P at ``pose0`` (x m, y m, theta rad), settled at rest, time 0
    (`twowheel_mj.physics.engines.SingleEngine.settle`).

    Raises:
      SimulationError: MuJoCo warned while settling.
    """
    engine = SingleEngine(vehicle, max_wheel_lift=None)
    engine.settle(pose0)
    return engine.data


def _vehicle(params: VehicleParams | None, vehicle: Vehicle | None) -> Vehicle:
    if vehicle is None:
        return Vehicle.build(params)
    if params is not None:
        raise ValueError("give params or vehicle, not both")
    return vehicle


def simulate(
    program: Program,
    params: VehicleParams | None = None,
    *,
    vehicle: Vehicle | None = None,
    record_every: int = 5,
    max_wheel_lift: float | None = MAX_WHEEL_LIFT,
    profile: str = "ramp",
    transition: str = "stop",
    start: str = "rest",
    end: str = "rest",
    max_accel: float | None = None,
    allow_saturation: bool = False,
    max_jerk: float | None = None,
) -> Trajectory:
    """Drive ``program`` open loop on the MuJoCo vehicle and record what the physics did.

    The segments' speeds reach the servos through a motion profile
    (`twowheel_mj.analytic.profiles`): by default acceleration-limited, ratio-preserving ramps that
    stop between segments, so P follows the paper's circles from the first centimetre and every
    segment covers its planned distance and angle. ``trajectory.reference`` is the kinematics of the
    commands sent.

    Args:
      program: the segments, planned for this vehicle's L.
      params: vehicle parameters (default: the paper's vehicle). Give either this or ``vehicle``.
      vehicle: a prebuilt `Vehicle`, to skip compiling when running many programs.
      record_every: sample every this many physics steps (plus every segment boundary); with
        the default 2 ms step, 5 is 100 Hz.
      max_wheel_lift: stop with `SimulationError` when a wheel centre rises more than this (m)
        above its resting height; None records lift without stopping.
      profile: ``"ramp"`` (default), ``"scurve"`` (jerk-limited ramps) or ``"step"`` (the
        paper's jumps, torque-limited starts).
      transition: ``"stop"`` (default) or ``"blend"`` between segments.
      start: ``"rest"`` (default) or ``"at-speed"`` (in the first segment's steady motion).
      end: ``"rest"`` (default: ramp down to rest) or ``"at-speed"`` (stop recording while the
        last segment still holds its speeds).
      max_accel: wheel acceleration limit (m/s^2); default the vehicle's ``accel_limit``, or
        lower where the program's steady torque leaves the ramp less room.
      allow_saturation: run a program whose steady wheel torque exceeds the servo limit
        (refused by default, naming the segment, the torque and the limit).
      max_jerk: wheel jerk limit of ``profile="scurve"`` (m/s^3); default 10 max_accel per s.

    Returns:
      The `Trajectory`, t = 0 at the program's start, P placed at ``program.pose0``.

    Raises:
      ValueError: bad arguments, speeds beyond the servo range or a steady torque beyond its
        limit (before running).
      SimulationError: a MuJoCo warning (divergence, contact overflow...), a flip or a lifted
        wheel during the run, with the time and segment.
    """
    vehicle = _vehicle(params, vehicle)
    plan = plan_run(
        program, vehicle, record_every=record_every, profile=profile, transition=transition,
        start=start, end=end, max_accel=max_accel, allow_saturation=allow_saturation,
        max_jerk=max_jerk,
    )  # fmt: skip
    return run_plan(plan, vehicle, record_every=record_every, max_wheel_lift=max_wheel_lift)


def run_plan(
    plan: RunPlan,
    vehicle: Vehicle,
    *,
    record_every: int = 5,
    max_wheel_lift: float | None = MAX_WHEEL_LIFT,
    rolled: bool = True,
) -> Trajectory:
    """Settle ``vehicle`` at ``plan.pose0`` and drive the plan's schedule (see `simulate`).

    ``rolled``: step it in C in chunks (`run_schedule`: by the slide model's C loop where it
    builds, else by ``mujoco.rollout``), else one stepping call per piece and sample (`run`);
    the trajectory is the same bit for bit."""
    engine = SingleEngine(vehicle, max_wheel_lift=max_wheel_lift)
    engine.settle(plan.pose0)
    if any(plan.initial_speeds):
        engine.set_motion(*plan.initial_speeds)
    drive = run_schedule if rolled else run
    recording = drive(engine, plan.schedule(), record_every=record_every)
    return build_trajectory(vehicle, recording, plan.pose0)


def simulate_controlled(
    controller: Controller,
    pose0: tuple[float, float, float],
    *,
    vehicle: Vehicle,
    max_steps: int,
    record_every: int = 5,
    max_wheel_lift: float | None = MAX_WHEEL_LIFT,
) -> tuple[Trajectory, np.ndarray]:
    """Run ``controller`` on the vehicle one physics step at a time until it says it is done.

    Samples are taken every ``record_every`` steps and at every step that ended a segment, so
    each segment's end is a sample.

    Args:
      controller: decides commands and segment ends (`twowheel_mj.control.closed_loop`).
      pose0: initial pose of P (x m, y m, theta rad).
      vehicle: the built vehicle.
      max_steps: stop with `SimulationError` past this many steps (a controller that never
        finishes).
      record_every: sample period in physics steps (>= 1).
      max_wheel_lift: as in `simulate` (m, or None).

    Returns:
      The `Trajectory`, and the physics steps run before each of its samples, shape (N,) (to
      pick a controller's own per-step log at the samples).

    Raises:
      ValueError: a bad ``record_every`` or ``max_steps``.
      SimulationError: a MuJoCo warning, a flip or lifted wheel, or ``max_steps`` exceeded.
    """
    check_record_every(record_every)
    integer("max_steps", max_steps, minimum=1)
    engine = SingleEngine(vehicle, max_wheel_lift=max_wheel_lift)
    engine.settle(pose0)
    timestep = float(vehicle.model.opt.timestep)
    source = ControllerSource(controller, vehicle, timestep=timestep, max_steps=max_steps)
    source.start(engine.sensordata)
    recording = run(engine, source, record_every=record_every)
    return build_trajectory(vehicle, recording, pose0), recording.steps
