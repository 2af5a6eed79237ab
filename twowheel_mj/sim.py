"""The physics runner: a `Program` of constant wheel speeds driven on the MuJoCo vehicle.

The controller is the paper's: each segment holds its wheel speeds, commanded to the velocity
servos as wheel angular speeds omega_wheel = V / r, and switches at the segment boundaries. Nothing
closes a loop on the pose in `simulate`. `simulate_controlled` is the closed-loop runner: a
`Controller` (see `twowheel_mj.closed_loop`) sees the encoders and the true pose after every
physics step and decides the commands and when each segment ends.

Timing: segment k runs the physics steps n with start_k <= (n + 1/2) dt < start_{k+1}, so each
boundary lands on the nearest step (error <= dt/2, no drift). Samples are taken every
``record_every`` steps and at every segment boundary, so each segment's end is a sample.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import mujoco
import numpy as np

from twowheel_mj.segments import Program
from twowheel_mj.trajectory import Trajectory
from twowheel_mj.vehicle import Vehicle, VehicleParams, place, upright_of, yaw_of

__all__ = [
    "Controller",
    "RunPlan",
    "SampleChecker",
    "SimulationError",
    "build_trajectory",
    "check_program",
    "plan_run",
    "raise_on_warning",
    "settled_data",
    "simulate",
    "simulate_controlled",
]

SETTLE_TIME = 0.3
"""Seconds the vehicle rests with zero commands before the program starts (s).

The model starts with its wheels exactly touching the floor; the soft contacts then sink to
their equilibrium depth within a few contact time constants (4 ms), so 0.3 s is ample."""

MAX_WHEEL_LIFT = 0.02
"""Default limit on a wheel centre's rise above its resting height (m) before a run is stopped.

2 cm is ~6% of the paper vehicle's wheel radius: a wheel that high is off the ground (the vehicle
tips, or its sliding wheels hop) and the kinematic model no longer describes it. None disables
the check (the slip sweeps record lift instead)."""

MIN_UPRIGHT = math.cos(math.radians(45.0))
"""A chassis whose up axis tilts more than 45 deg from vertical has flipped over."""

MAX_RECORD_BYTES = 2 * 2**30
"""Most memory a run's recording may take (bytes): 2 GiB is ~22 simulated hours at 100 Hz.

Longer programs are refused before running, naming the duration (a 1e9 s drive would ask for
terabytes)."""

CHECK_BLOCK = 50
"""Samples between checks for warnings, flips and lifted wheels (0.5 s at the defaults)."""


class SimulationError(ValueError):
    """The physics left the regime a run can report on: divergence, a flip, a lifted wheel.

    A ValueError because the inputs (speeds, timestep, vehicle) caused it; the message names the
    time, the segment and the likely fix. ``time`` and ``segment`` hold the same facts.
    """

    def __init__(self, message: str, *, time: float, segment: int):
        super().__init__(f"at t = {time:.3f} s (segment {segment}): {message}")
        self.time = time
        self.segment = segment


def check_program(program: Program, vehicle: Vehicle, *, check_half_width: bool = True) -> None:
    """Refuse, before running, a program this vehicle cannot drive as planned.

    Raises:
      ValueError: a segment's wheel speed beyond the servo's range (names the segment and both
        units), or a program planned for another L (unless ``check_half_width`` is False).
    """
    if not isinstance(program, Program):
        raise ValueError(f"program must be a Program, got {type(program).__name__}")
    geometry = vehicle.geometry
    if check_half_width and not math.isclose(program.half_width, geometry.half_width, rel_tol=1e-9):
        raise ValueError(
            f"program is planned for half_width {program.half_width:g} m but the vehicle has "
            f"L = {geometry.half_width:g} m; plan it for this vehicle (e.g. "
            f"stadium(half_width={geometry.half_width:g})) or pass check_half_width=False"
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

    Attributes:
      starts: first step of each segment, then the total step count, shape (n_segments + 1,).
      commands: wheel servo commands (left, right) per segment (rad/s), shape (n_segments, 2).
      record_steps: steps after which a sample is taken (0 = the settled start), sorted, (N,).
      pose0: initial pose of P (x m, y m, theta rad).
    """

    starts: np.ndarray
    commands: np.ndarray
    record_steps: np.ndarray
    pose0: tuple[float, float, float]

    def segment_of_step(self, step: int) -> int:
        """Index of the segment that runs physics step ``step`` (0-based)."""
        return int(np.searchsorted(self.starts, step, side="right") - 1)


def check_record_every(record_every: int) -> int:
    """``record_every`` if it is an integer >= 1 (steps), else ValueError naming it."""
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1 step, got {record_every!r}")
    return record_every


def plan_run(
    program: Program, vehicle: Vehicle, *, record_every: int = 5, check_half_width: bool = True
) -> RunPlan:
    """Validate ``program`` for ``vehicle`` and turn it into steps, commands and sample steps.

    Raises:
      ValueError: as `check_program`, or a bad ``record_every``.
    """
    check_record_every(record_every)
    check_program(program, vehicle, check_half_width=check_half_width)
    timestep = float(vehicle.model.opt.timestep)
    steps = program.duration / timestep
    samples = steps / record_every + len(program.segments) + 1
    size = samples * (vehicle.model.nsensordata + 3) * 8  # sensordata, ctrl, segment rows
    if size > MAX_RECORD_BYTES:
        raise ValueError(
            f"program duration {program.duration:.4g} s is {steps:.3g} steps of {timestep:g} s; "
            f"recording it every {record_every} steps needs {size / 2**30:.3g} GiB (limit "
            f"{MAX_RECORD_BYTES / 2**30:g} GiB): shorten the program or raise record_every"
        )
    starts = _schedule(program, timestep)
    radius = vehicle.geometry.wheel_radius
    commands = np.array([(s.v_left / radius, s.v_right / radius) for s in program.segments])
    record_steps = np.union1d(np.arange(0, int(starts[-1]) + 1, record_every), starts)
    return RunPlan(starts, commands, record_steps, program.pose0)


def settled_data(vehicle: Vehicle, pose0: tuple[float, float, float]) -> mujoco.MjData:
    """A fresh MjData with P at ``pose0`` (x m, y m, theta rad), settled at rest, time 0.

    The wheels start exactly touching the floor; `SETTLE_TIME` at zero command lets the soft
    contacts sink to equilibrium. Sensors are evaluated for the settled state.

    Raises:
      SimulationError: MuJoCo warned while settling.
    """
    model, index = vehicle.model, vehicle.index
    data = mujoco.MjData(model)
    place(data.qpos, index.root_qpos_adr, pose0)
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=max(1, int(round(SETTLE_TIME / model.opt.timestep))))
    raise_on_warning(data, time=0.0, segment=0)
    data.time = 0.0
    mujoco.mj_forward(model, data)
    return data


class SampleChecker:
    """Stops a run whose vehicle has flipped or lifted a wheel; reads one sensordata row."""

    def __init__(self, vehicle: Vehicle, rest_sensors: np.ndarray, max_wheel_lift: float | None):
        if max_wheel_lift is not None and not (
            isinstance(max_wheel_lift, int | float)
            and not isinstance(max_wheel_lift, bool)
            and max_wheel_lift > 0
        ):
            raise ValueError(
                f"max_wheel_lift must be a number > 0 m or None, got {max_wheel_lift!r}"
            )
        slices = vehicle.sensor_slices()
        self.quat = slices["axle_quat"]
        self.lift_index = [slices["left_wheel_pos"].start + 2, slices["right_wheel_pos"].start + 2]
        self.rest_height = np.asarray(rest_sensors)[self.lift_index].copy()
        self.max_wheel_lift = max_wheel_lift

    def __call__(self, row: np.ndarray, *, time: float, segment: int) -> None:
        """Check one sensordata row taken at ``time`` (s) during ``segment``."""
        self.check_block(np.asarray(row)[None, :], np.array([time]), np.array([segment]))

    def check_block(self, rows: np.ndarray, times: np.ndarray, segments: np.ndarray) -> None:
        """Check sensordata rows (k, nsensordata) at once; report the first bad one.

        Raises:
          SimulationError: the chassis tilted past 45 deg, or a wheel rose beyond the limit.
        """
        flipped = upright_of(rows[:, self.quat]) < MIN_UPRIGHT
        lifted = np.zeros(len(rows), dtype=bool)
        if self.max_wheel_lift is not None:
            lift = rows[:, self.lift_index] - self.rest_height
            lifted = np.any(lift > self.max_wheel_lift, axis=1)
        bad = np.flatnonzero(flipped | lifted)
        if not bad.size:
            return
        i = int(bad[0])
        time, segment = float(times[i]), int(segments[i])
        if flipped[i]:
            raise SimulationError(
                "the vehicle flipped over (chassis tilted beyond 45 deg); lower com_height "
                "or the speeds",
                time=time,
                segment=segment,
            )
        high, low = (0, 1) if lift[i, 0] > lift[i, 1] else (1, 0)
        side, other = ("left", "right") if high == 0 else ("right", "left")
        # A lifted wheel is a roll (tipping) or the hop of wheels sliding sideways (measured up
        # to 1.8 cm, docs/slip_study.md); one sample cannot tell them apart, so say both.
        raise SimulationError(
            f"the {side} wheel left the ground ({lift[i, high] * 1000:.1f} mm above rest, the "
            f"{other} {lift[i, low] * 1000:.1f} mm; limit {self.max_wheel_lift * 1000:g} mm): "
            "the vehicle is tipping, or hopping as it slides; lower the lateral acceleration "
            "or com_height",
            time=time,
            segment=segment,
        )


def simulate(
    program: Program,
    params: VehicleParams | None = None,
    *,
    vehicle: Vehicle | None = None,
    record_every: int = 5,
    max_wheel_lift: float | None = MAX_WHEEL_LIFT,
    check_half_width: bool = True,
) -> Trajectory:
    """Drive ``program`` open loop on the MuJoCo vehicle and record what the physics did.

    Args:
      program: the segments, planned for this vehicle's L.
      params: vehicle parameters (default: the paper's vehicle). Give either this or ``vehicle``.
      vehicle: a prebuilt `Vehicle`, to skip compiling when running many programs.
      record_every: sample every this many physics steps (plus every segment boundary); with
        the default 2 ms step, 5 is 100 Hz.
      max_wheel_lift: stop with `SimulationError` when a wheel centre rises more than this (m)
        above its resting height; None records lift without stopping.
      check_half_width: refuse a program planned for another L.

    Returns:
      The `Trajectory`, t = 0 at the program's start, P placed at ``program.pose0``.

    Raises:
      ValueError: bad arguments, speeds beyond the servo range (before running).
      SimulationError: a MuJoCo warning (divergence, contact overflow...), a flip or a lifted
        wheel during the run, with the time and segment.
    """
    if vehicle is None:
        vehicle = Vehicle.build(params)
    elif params is not None:
        raise ValueError("give params or vehicle, not both")
    plan = plan_run(program, vehicle, record_every=record_every, check_half_width=check_half_width)
    model = vehicle.model
    data = settled_data(vehicle, plan.pose0)
    check = SampleChecker(vehicle, data.sensordata, max_wheel_lift)
    starts, commands, record_steps = plan.starts, plan.commands, plan.record_steps
    n_samples = len(record_steps)
    sensors = np.empty((n_samples, model.nsensordata))
    ctrl = np.empty((n_samples, 2))
    segment_of = np.empty(n_samples, dtype=np.int64)
    motors = [vehicle.index.left_motor, vehicle.index.right_motor]

    sensors[0] = data.sensordata
    ctrl[0] = commands[0]
    segment_of[0] = 0
    times = np.maximum(record_steps - 1, 0) * float(model.opt.timestep)  # as Trajectory.t
    segment, step, checked = 0, 0, 0
    data.ctrl[motors] = commands[0]
    for i in range(1, n_samples):
        target = int(record_steps[i])
        while step < target:
            if starts[segment + 1] <= step:
                while starts[segment + 1] <= step:
                    segment += 1
                data.ctrl[motors] = commands[segment]
            stop = min(target, int(starts[segment + 1]))
            mujoco.mj_step(model, data, nstep=stop - step)
            step = stop
        sensors[i] = data.sensordata
        ctrl[i] = commands[segment]
        segment_of[i] = segment
        if i - checked >= CHECK_BLOCK or i == n_samples - 1:
            # Checks run on blocks of samples (numpy, not per-sample Python): a fault stops
            # the run at most CHECK_BLOCK samples later, and is reported at its own sample.
            _check_since(data, check, sensors, times, segment_of, checked + 1, i + 1)
            checked = i
    return build_trajectory(vehicle, plan, sensors, ctrl, segment_of)


def _check_since(data, check, sensors, times, segment_of, first: int, end: int) -> None:
    """Warnings raised during samples [first, end), then flips/lifts among those samples."""
    if data.warning.number.any():
        # MuJoCo resets the state (time included) when it diverges: name the window.
        raise_on_warning(
            data, time=float(times[first - 1]), segment=int(segment_of[first - 1]),
            until=float(times[end - 1]),
        )  # fmt: skip
    check.check_block(sensors[first:end], times[first:end], segment_of[first:end])


def build_trajectory(
    vehicle: Vehicle,
    plan: RunPlan,
    sensors: np.ndarray,
    ctrl: np.ndarray,
    segment_of: np.ndarray,
) -> Trajectory:
    """Assemble a `Trajectory` from recorded sensordata rows.

    Args:
      vehicle: the vehicle that ran.
      plan: its `RunPlan`; sample i was taken after ``plan.record_steps[i]`` steps.
      sensors: sensordata rows, shape (N, nsensordata); row 0 is the settled start.
      ctrl: wheel commands in effect before each sample (rad/s), shape (N, 2).
      segment_of: segment that ran up to each sample, shape (N,).
    """
    slices = vehicle.sensor_slices()

    def column(name: str) -> np.ndarray:
        return sensors[:, slices[name]]

    theta0 = plan.pose0[2]
    record_steps = plan.record_steps
    rest_height = np.array([column("left_wheel_pos")[0, 2], column("right_wheel_pos")[0, 2]])
    timestep = float(vehicle.model.opt.timestep)
    heading = np.unwrap(yaw_of(column("axle_quat")))
    heading += 2.0 * math.pi * round((theta0 - heading[0]) / (2.0 * math.pi))
    forward = np.column_stack([np.cos(heading), np.sin(heading)])
    linvel = column("axle_linvel")
    wheel_z = np.column_stack([column("left_wheel_pos")[:, 2], column("right_wheel_pos")[:, 2]])
    return Trajectory(
        # mj_step evaluates the sensors before it integrates: a row read after step s holds
        # the state at step s - 1 (row 0 comes from mj_forward on the settled state, step 0).
        t=np.maximum(record_steps - 1, 0) * timestep,
        pose=np.column_stack([column("axle_pos")[:, :2], heading]),
        left=column("left_wheel_pos")[:, :2].copy(),
        right=column("right_wheel_pos")[:, :2].copy(),
        segment=segment_of,
        com=column("vehicle_com").copy(),
        v_forward=np.einsum("ij,ij->i", linvel[:, :2], forward),
        yaw_rate=column("axle_angvel")[:, 2].copy(),
        wheel_speed=np.column_stack([column("left_wheel_speed"), column("right_wheel_speed")]),
        wheel_angle=np.column_stack([column("left_wheel_angle"), column("right_wheel_angle")]),
        ctrl=ctrl,
        normal_force=np.column_stack(
            [column("left_wheel_touch"), column("right_wheel_touch"), column("caster_touch")]
        ),
        lift=wheel_z - rest_height,
        wheel_radius=vehicle.geometry.wheel_radius,
        half_width=vehicle.geometry.half_width,
        timestep=timestep,
    )


def raise_on_warning(
    data: mujoco.MjData, *, time: float, segment: int, until: float | None = None
) -> None:
    """Raise `SimulationError` if MuJoCo has counted any warning in ``data``.

    ``until`` (s), when given, says the warning came between ``time`` and ``until``.
    """
    counts = data.warning.number
    if np.any(counts):
        kinds = [mujoco.mjtWarning(i).name.removeprefix("mjWARN_") for i in np.flatnonzero(counts)]
        hint = ""
        if "BADQACC" in kinds or "BADQPOS" in kinds or "BADQVEL" in kinds:
            hint = "; the physics diverged: use a smaller timestep or softer actuator gain"
        window = f" (between t = {time:.3f} and {until:.3f} s)" if until is not None else ""
        raise SimulationError(
            f"MuJoCo warning {', '.join(kinds)}{window}{hint}", time=time, segment=segment
        )


class Controller(Protocol):
    """What `simulate_controlled` drives: observes after every step, commands before the next.

    Inputs are read from ``data.sensordata``, which `mujoco.mj_step` computes before it
    integrates: the controller sees the state one physics step late (a 2 ms sensor latency by
    default), the same rows the `Trajectory` records.
    """

    segment: int
    """Index of the segment now running (advanced by `observe` when one ends)."""

    def observe(
        self, time: float, pose: tuple[float, float, float], wheel_angle: tuple[float, float]
    ) -> bool:
        """Take a reading: true pose of P (x m, y m, yaw rad in (-pi, pi]) and encoder joint
        angles (rad). Returns True when this reading ended the running segment."""

    def command(self) -> tuple[float, float] | None:
        """Wheel servo commands (left, right) (rad/s) for the next step; None when done."""

    def odometry_pose(self) -> tuple[float, float, float]:
        """The controller's current odometry pose (x m, y m, theta rad)."""


def simulate_controlled(
    controller: Controller,
    pose0: tuple[float, float, float],
    *,
    vehicle: Vehicle,
    max_steps: int,
    record_every: int = 5,
    max_wheel_lift: float | None = MAX_WHEEL_LIFT,
    nominal_commands: np.ndarray | None = None,
) -> Trajectory:
    """Run ``controller`` on the vehicle one physics step at a time until it says it is done.

    Samples are taken every ``record_every`` steps and at every step that ended a segment, so
    each segment's end is a sample; the `Trajectory` carries the controller's odometry pose.

    Args:
      controller: decides commands and segment ends (`twowheel_mj.closed_loop`).
      pose0: initial pose of P (x m, y m, theta rad).
      vehicle: the built vehicle.
      max_steps: stop with `SimulationError` past this many steps (a controller that never
        finishes).
      record_every: sample period in physics steps (>= 1).
      max_wheel_lift: as in `simulate` (m, or None).
      nominal_commands: per-segment nominal wheel commands (rad/s), shape (n_segments, 2), kept
        in the `RunPlan` the trajectory is built from; zeros when None.

    Raises:
      ValueError: a bad ``record_every`` or ``max_steps``.
      SimulationError: a MuJoCo warning, a flip or lifted wheel, or ``max_steps`` exceeded.
    """
    check_record_every(record_every)
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
    model = vehicle.model
    timestep = float(model.opt.timestep)
    data = settled_data(vehicle, pose0)
    check = SampleChecker(vehicle, data.sensordata, max_wheel_lift)
    slices = vehicle.sensor_slices()
    pos, quat = slices["axle_pos"], slices["axle_quat"]
    left_i, right_i = slices["left_wheel_angle"].start, slices["right_wheel_angle"].start
    motors = [vehicle.index.left_motor, vehicle.index.right_motor]
    sensordata = data.sensordata

    def reading() -> tuple[tuple[float, float, float], tuple[float, float]]:
        yaw = float(yaw_of(sensordata[quat]))
        p = sensordata[pos]
        return (float(p[0]), float(p[1]), yaw), (
            float(sensordata[left_i]),
            float(sensordata[right_i]),
        )

    controller.observe(0.0, *reading())
    rows, ctrls, segments, steps, odometry = [], [], [], [], []
    starts = [0]

    def record(step: int, segment: int) -> None:
        rows.append(sensordata.copy())
        ctrls.append(data.ctrl[motors].copy())
        segments.append(segment)
        steps.append(step)
        odometry.append(controller.odometry_pose())

    command = controller.command()
    data.ctrl[motors] = (0.0, 0.0) if command is None else command
    record(0, 0)
    step = 0
    while command is not None:
        if step >= max_steps:
            raise SimulationError(
                f"the controller did not finish within {max_steps} steps",
                time=step * timestep,
                segment=controller.segment,
            )
        data.ctrl[motors] = command
        mujoco.mj_step(model, data)
        step += 1
        segment = controller.segment
        # The controller decides at the clock time step * dt from sensors that hold the state
        # one step earlier, (step - 1) * dt: a one-step sensor latency (see `Controller`).
        now = (step - 1) * timestep
        ended = controller.observe(step * timestep, *reading())
        command = controller.command()
        if ended or command is None or step % record_every == 0:
            # ctrl recorded is the one that ran up to this sample, like `simulate`.
            record(step, segment)
            raise_on_warning(data, time=now, segment=segment)
            check(rows[-1], time=now, segment=segment)
        while len(starts) <= controller.segment:
            starts.append(step)
    n_segments = max(len(starts), 0 if nominal_commands is None else len(nominal_commands))
    starts += [step] * (n_segments - len(starts))
    commands = np.zeros((n_segments, 2)) if nominal_commands is None else nominal_commands
    plan = RunPlan(
        starts=np.array([*starts, step], dtype=np.int64),
        commands=np.asarray(commands, dtype=float),
        record_steps=np.array(steps, dtype=np.int64),
        pose0=tuple(float(v) for v in pose0),
    )
    trajectory = build_trajectory(
        vehicle, plan, np.array(rows), np.array(ctrls), np.array(segments, dtype=np.int64)
    )
    return dataclasses.replace(trajectory, odometry=np.array(odometry))
