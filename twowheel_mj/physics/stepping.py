"""The stepping core: settle, command, step, record and check, for one simulation or a batch.

Every runner of the project is this one loop with a different command source:

- `Schedule`: open-loop commands fixed in advance per range of physics steps (a `Program`'s
  segments, a motion profile's ramps, one schedule per simulation of a batch);
- `ControllerSource`: a `Controller` that sees the sensors after every physics step and decides
  the next command and when a segment ends (closed-loop segments, a user's controller).

An engine holds the physics state: `SingleEngine` (one ``MjData``, faults raise
`SimulationError`) or `BatchEngine` (``mujoco.batch.Batch``, a faulty simulation is stopped alone
and keeps what it recorded). `run` asks the source how many steps its command holds, steps the
engine that far in C (``nstep``), records a sample every ``record_every`` steps and at every step
that ends a segment, and checks the samples for faults in blocks. `build_trajectory` turns the
recording into a `Trajectory`.

Timing: MuJoCo computes the sensors at the start of ``mj_step``, before it integrates, so a row
read after step s holds the state at step s - 1; `Trajectory.t` carries that state's own time.
A command source sees the same rows: a one-step (2 ms by default) sensor latency.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Protocol

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle, place, upright_of, yaw_of
from twowheel_mj.utils.inputs import finite_number

__all__ = [
    "CHECK_BLOCK",
    "MAX_WHEEL_LIFT",
    "MIN_UPRIGHT",
    "SETTLE_TIME",
    "BatchEngine",
    "CommandSource",
    "Controller",
    "ControllerSource",
    "Loop",
    "Recording",
    "Schedule",
    "ServoFeedforward",
    "SimulationError",
    "SingleEngine",
    "build_trajectory",
    "command_kinematics",
    "raise_on_warning",
    "run",
]

SETTLE_TIME = 0.3
"""Seconds the vehicle rests with zero commands before the run starts (s).

The model starts with its wheels exactly touching the floor; the soft contacts then sink to
their equilibrium depth within a few contact time constants (4 ms), so 0.3 s is ample."""

MAX_WHEEL_LIFT = 0.02
"""Default limit on a wheel centre's rise above its resting height (m) before a run is stopped.

2 cm is ~6% of the paper vehicle's wheel radius: a wheel that high is off the ground (the vehicle
tips, or its sliding wheels hop) and the kinematic model no longer describes it. None disables
the check (the slip sweeps record lift instead)."""

MIN_UPRIGHT = math.cos(math.radians(45.0))
"""A chassis whose up axis tilts more than 45 deg from vertical has flipped over."""

TURN_FAULT_SHARE = 0.5
"""A wheel lift at a lateral acceleration below this share of the static tip and slide limits
is reported as a bounce (servo, step command), not as the turn's doing."""

CHECK_BLOCK = 50
"""Samples between fault checks of a single run (0.5 s at the defaults): checking every sample
in Python costs more than the recording itself; a fault is still reported at its own sample."""


class SimulationError(ValueError):
    """The physics left the regime a run can report on: divergence, a flip, a lifted wheel.

    A ValueError because the inputs (speeds, timestep, vehicle) caused it; the message names the
    time, the segment and the likely fix. ``time`` and ``segment`` hold the same facts.
    """

    def __init__(self, message: str, *, time: float, segment: int):
        super().__init__(f"at t = {time:.3f} s (segment {segment}): {message}")
        self.time = time
        self.segment = segment


# Command sources --------------------------------------------------------------------------


class CommandSource(Protocol):
    """What `run` drives: commands for the next steps, and when the run and its segments end."""

    done: bool
    """True once the source has no more commands: the run ends."""

    def command(self) -> tuple[np.ndarray, np.ndarray | None, int, int]:
        """(ctrl, accel, segment, hold): wheel speed commands (left, right) (rad/s), shape (2,)
        or (nsim, 2); their rate of change (rad/s^2, same shape) when the source plans it, else
        None; the segment they belong to; how many physics steps they hold (>= 1) before the
        source needs to see the sensors again."""

    def observe(self, step: int, sensordata: np.ndarray) -> bool:
        """Read the sensors after ``step`` steps, when the last command's hold ran out; True
        when that step ended a segment (a sample is taken)."""


@dataclasses.dataclass
class Schedule:
    """Open-loop commands: piece k runs physics steps [starts[k], starts[k + 1]).

    Attributes:
      starts: first step of each piece, then the total step count, shape (K + 1,) int.
      commands: wheel servo commands per piece (rad/s), shape (K, 2), or (K, nsim, 2) for a
        batch whose simulations share the timing.
      segment: program segment of each piece, shape (K,) int (non-decreasing).
      accels: the commands' planned rate of change per piece (rad/s^2), shaped as
        ``commands``; None for commands that jump (the servo's load feedforward then leaves
        out the inertial torque).
    """

    starts: np.ndarray
    commands: np.ndarray
    segment: np.ndarray
    accels: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._starts = [int(v) for v in self.starts]
        self._segments = [int(v) for v in self.segment]
        self._piece = -1
        self.done = self._starts[-1] == 0
        self._next_piece()

    def _next_piece(self) -> None:
        """Move to the next piece that runs at least one step (empty ones never run)."""
        self._piece += 1
        last = len(self._segments) - 1
        while self._piece < last and self._starts[self._piece + 1] <= self._starts[self._piece]:
            self._piece += 1

    def command(self) -> tuple[np.ndarray, np.ndarray | None, int, int]:
        k = self._piece
        accel = None if self.accels is None else self.accels[k]
        return self.commands[k], accel, self._segments[k], self._starts[k + 1] - self._starts[k]

    def observe(self, step: int, sensordata: np.ndarray) -> bool:
        """At the end of a piece: True when the next piece belongs to another segment."""
        segment = self._segments[self._piece]
        if step >= self._starts[-1]:
            self.done = True
            return True
        self._next_piece()
        return self._segments[self._piece] != segment


class Controller(Protocol):
    """A closed-loop command source for `ControllerSource`: pose and encoders in, commands out.

    It sees the sensors one physics step late (see the module docstring).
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


class ControllerSource:
    """A `Controller` as a `CommandSource`: one physics step per command.

    Args:
      controller: the controller.
      vehicle: the vehicle (where its sensors sit in ``sensordata``).
      timestep: physics timestep (s).
      max_steps: stop with `SimulationError` past this many steps.
    """

    def __init__(
        self, controller: Controller, vehicle: Vehicle, *, timestep: float, max_steps: int
    ):
        slices = vehicle.sensor_slices()
        self._pos, self._quat = slices["axle_pos"], slices["axle_quat"]
        self._left = slices["left_wheel_angle"].start
        self._right = slices["right_wheel_angle"].start
        self.controller = controller
        self._dt = timestep
        self._max_steps = max_steps
        self._next: tuple[float, float] | None = None
        self._segment = 0
        self.done = False

    def _reading(self, sensordata: np.ndarray):
        p = sensordata[self._pos]
        pose = (float(p[0]), float(p[1]), float(yaw_of(sensordata[self._quat])))
        return pose, (float(sensordata[self._left]), float(sensordata[self._right]))

    def start(self, sensordata: np.ndarray) -> None:
        """Show the controller the settled state (time 0)."""
        self.controller.observe(0.0, *self._reading(sensordata))
        self._next = self.controller.command()
        self.done = self._next is None

    def command(self) -> tuple[np.ndarray, np.ndarray | None, int, int]:
        ctrl = (0.0, 0.0) if self._next is None else self._next
        return np.asarray(ctrl, dtype=float), None, self._segment, 1

    def observe(self, step: int, sensordata: np.ndarray) -> bool:
        ended = self.controller.observe(step * self._dt, *self._reading(sensordata))
        self._next = self.controller.command()
        self._segment = self.controller.segment
        self.done = self._next is None
        if not self.done and step >= self._max_steps:
            raise SimulationError(
                f"the controller did not finish within {self._max_steps} steps",
                time=step * self._dt,
                segment=self._segment,
            )
        return ended or self.done


# Engines ------------------------------------------------------------------------------------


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


class _LiftCheck:
    """Flips and lifted wheels in blocks of sensordata rows."""

    def __init__(self, vehicle: Vehicle, max_wheel_lift: float | None):
        if max_wheel_lift is not None:
            finite_number("max_wheel_lift", max_wheel_lift, "m (or None)", minimum=0, strict=True)
        slices = vehicle.sensor_slices()
        self.quat = slices["axle_quat"]
        self.linvel = slices["axle_linvel"]
        self.yaw_rate = slices["axle_angvel"].start + 2
        self.lift_index = [slices["left_wheel_pos"].start + 2, slices["right_wheel_pos"].start + 2]
        self.max_wheel_lift = max_wheel_lift
        self.rest_height: np.ndarray | None = None
        g = vehicle.geometry
        self.wheel_radius, self.half_width, self.com_offset = (
            g.wheel_radius,
            g.half_width,
            g.com_offset,
        )
        self.slide_limit = g.lateral_accel_limit
        # Static roll over the outer wheel: the inner wheel unloads at a = g (1 - f_c) L / h.
        self.tip_limit = g.gravity * (1.0 - g.caster_share) * g.half_width / g.com_height

    def fine(self, row: np.ndarray) -> bool:
        """True when one sensordata row is upright with both wheels down (plain floats)."""
        q = self.quat.start
        if not 1.0 - 2.0 * (row[q + 1] ** 2 + row[q + 2] ** 2) >= MIN_UPRIGHT:
            return False
        if self.max_wheel_lift is None:
            return True
        left, right = self.lift_index
        limit, rest = self.max_wheel_lift, self.rest_height
        return bool(row[left] - rest[0] <= limit and row[right] - rest[1] <= limit)

    def first_fault(self, rows: np.ndarray, ctrl: np.ndarray) -> tuple[int, str] | None:
        """(row index, message) of the first flipped or lifted row among ``rows`` (k, nsd),
        ``ctrl`` the wheel-speed commands in effect (k, 2) (rad/s)."""
        flipped = upright_of(rows[:, self.quat]) < MIN_UPRIGHT
        lifted = np.zeros(len(rows), dtype=bool)
        if self.max_wheel_lift is not None:
            lift = rows[:, self.lift_index] - self.rest_height
            lifted = np.any(lift > self.max_wheel_lift, axis=1)
        bad = np.flatnonzero(flipped | lifted)
        if not bad.size:
            return None
        i = int(bad[0])
        if flipped[i]:
            return i, (
                "the vehicle flipped over (chassis tilted beyond 45 deg); lower com_height "
                "or the speeds"
            )
        high, low = (0, 1) if lift[i, 0] > lift[i, 1] else (1, 0)
        side, other = ("left", "right") if high == 0 else ("right", "left")
        # A lifted wheel is a roll (tipping), the hop of wheels sliding sideways (measured up
        # to 1.8 cm, docs/slip_study.md), or an over-stiff servo bouncing a light vehicle. The
        # CoM acceleration the command asks for, beside both limits, says which: the measured
        # one is inflated by the bounce itself.
        v_left, v_right = ctrl[i] * self.wheel_radius
        accel = float(kinematics.com_acceleration(v_left, v_right, self.half_width,
                                                  self.com_offset))  # fmt: skip
        # The static limits ignore roll inertia and the caster (a ramped turn lifted a wheel at
        # 0.91 of the tip limit); only far below both is the turn ruled out.
        if accel >= TURN_FAULT_SHARE * min(self.tip_limit, self.slide_limit):
            cause = (
                "the vehicle is tipping, or hopping as it slides; lower the lateral "
                "acceleration or com_height"
            )
        else:
            cause = (
                "far below both limits, so not the turn: the wheels bounce (a servo too "
                "stiff for this vehicle, or a step command); lower actuator_kv or max_accel"
            )
        return i, (
            f"the {side} wheel left the ground ({lift[i, high] * 1000:.1f} mm above rest, the "
            f"{other} {lift[i, low] * 1000:.1f} mm; limit {self.max_wheel_lift * 1000:g} mm) "
            f"with the command asking {accel:.3g} m/s^2 of the centre of mass (tips at "
            f"{self.tip_limit:.3g}, slides at {self.slide_limit:.3g}): {cause}"
        )


class ServoFeedforward:
    """The wheel servos' load feedforward: the steady torque of the commanded motion.

    A velocity servo makes torque only from a speed error, torque / kv, and a steady turn needs
    torque: the centre of mass sits d behind the axle, so its centripetal acceleration
    omega^2 (d, R) (body frame, P at the origin, centre of rotation at (0, R)) has a forward
    part, and the lateral force at the axle turns it about the CoM unless the wheels push
    differently. Rigid-body statics with a frictionless caster give the wheels' forward forces

        F_L + F_R = m omega^2 d,    L (F_R - F_L) = -d m omega^2 R = -d m V_P omega

    so F_L,R = (m d / 2) (omega^2 +- V_P omega / L), from eqs. (5)-(7) of the commanded speeds.
    A planned acceleration (a_P of P, alpha of the heading) adds m a_P / 2 -+ I_P alpha / (2 L)
    to the forces and I_w a_w to each wheel's torque (a_w its commanded spin acceleration,
    rad/s^2; I_P the yaw inertia about P, I_w the wheel's spin inertia). The servo is sent
    ctrl + tau / kv (rad/s), tau = r F (+ I_w a_w): the speed plus the error that makes the
    torque. Exact for rolling without slip; slip and
    unplanned jumps are left to the loop.

    Args:
      vehicle: its compiled geometry (m, d, r, L) and servo gain (read from the model).
      enabled: False gives the plain velocity servo (the commands unchanged).
    """

    def __init__(self, vehicle: Vehicle, *, enabled: bool = True):
        g = vehicle.geometry
        kv = float(vehicle.model.actuator_gainprm[vehicle.index.left_motor, 0])
        self.enabled = enabled
        self._r, self._length = g.wheel_radius, g.half_width
        self._md = g.total_mass * -g.com_offset  # m d, d > 0 behind the axle (kg m)
        self._gain = g.wheel_radius / kv  # servo command per unit wheel force (r / kv)
        self._mass = g.total_mass
        self._yaw_inertia = vehicle.params.yaw_inertia  # I_P (kg m^2)
        self._spin = vehicle.params.wheel_spin_inertia / kv  # per unit wheel accel (rad/s^2)

    def __call__(self, ctrl: np.ndarray, accel: np.ndarray | None = None) -> np.ndarray:
        """Servo commands (rad/s) for wheel-speed commands ``ctrl`` (rad/s), shape (..., 2),
        changing at ``accel`` (rad/s^2, same shape, or None)."""
        if not self.enabled:
            return ctrl
        if np.ndim(ctrl) == 1:  # one vehicle: plain floats, as this runs at every command
            return np.array(self.one(float(ctrl[0]), float(ctrl[1]), accel))
        ctrl = np.asarray(ctrl, dtype=float)
        accels = None if accel is None else np.asarray(accel, dtype=float).reshape(-1, 2)
        rows = [self.one(float(c[0]), float(c[1]), None if accels is None else accels[i])
                for i, c in enumerate(ctrl.reshape(-1, 2))]  # fmt: skip
        return np.array(rows).reshape(ctrl.shape)

    def one(self, left: float, right: float, accel) -> tuple[float, float]:
        """Servo commands (rad/s) for one vehicle's wheel-speed commands (rad/s), changing at
        ``accel`` ((left, right) rad/s^2, or None)."""
        r, length, gain = self._r, self._length, self._gain
        speed = 0.5 * r * (left + right)
        rate = r * (right - left) / (2.0 * length)
        half = 0.5 * self._md * gain
        common, differential = half * rate * rate, half * speed * rate / length
        spin_left = spin_right = 0.0
        if accel is not None:
            a_left, a_right = float(accel[0]), float(accel[1])
            alpha = r * (a_right - a_left) / (2.0 * length)
            common += 0.25 * self._mass * r * (a_left + a_right) * gain
            differential -= self._yaw_inertia * alpha / (2.0 * length) * gain
            spin_left, spin_right = self._spin * a_left, self._spin * a_right
        return (left + common + differential + spin_left,
                right + common - differential + spin_right)  # fmt: skip


class SingleEngine:
    """One simulation on one ``MjData``; a fault raises `SimulationError`.

    Args:
      vehicle: the built vehicle.
      max_wheel_lift: stop when a wheel centre rises more than this (m) above rest; None: never.
    """

    check_every = CHECK_BLOCK
    judges_lift = True

    def __init__(self, vehicle: Vehicle, *, max_wheel_lift: float | None = MAX_WHEEL_LIFT):
        self.vehicle = vehicle
        self.model = vehicle.model
        self.data = mujoco.MjData(self.model)
        self._faults = _LiftCheck(vehicle, max_wheel_lift)
        self._motors = [vehicle.index.left_motor, vehicle.index.right_motor]
        self._servo = ServoFeedforward(vehicle, enabled=vehicle.params.servo_feedforward)
        self.sensordata = self.data.sensordata
        self.active = True

    def settle(self, pose0: tuple[float, float, float]) -> None:
        """P at ``pose0`` (x m, y m, theta rad), `SETTLE_TIME` at rest, time 0, sensors fresh.

        The wheels start exactly touching the floor; the soft contacts sink to equilibrium.
        """
        model, data = self.model, self.data
        place(data.qpos, self.vehicle.index.root_qpos_adr, pose0)
        mujoco.mj_forward(model, data)
        mujoco.mj_step(model, data, nstep=max(1, int(round(SETTLE_TIME / model.opt.timestep))))
        raise_on_warning(data, time=0.0, segment=0)
        data.time = 0.0
        mujoco.mj_forward(model, data)
        self._faults.rest_height = self.sensordata[self._faults.lift_index].copy()

    def set_motion(self, v_left: float, v_right: float) -> None:
        """Put the settled vehicle in the steady motion of wheel speeds (V_L, V_R) (m/s).

        P moves at V_P along its heading and the chassis yaws at omega (eqs. 5-7); each wheel
        spins at V / r about its axle; the servos are commanded the same, so they hold it. The
        contacts keep their settled depth; the caster is frictionless, so it needs no spin.
        """
        model, data, index = self.model, self.data, self.vehicle.index
        geometry = self.vehicle.geometry
        speed = float(kinematics.center_speed(v_left, v_right))
        rate = float(kinematics.yaw_rate(v_left, v_right, geometry.half_width))
        heading = float(yaw_of(data.qpos[index.root_qpos_adr + 3 : index.root_qpos_adr + 7]))
        # Free joint: linear velocity of the body origin (the axle midpoint P, world frame),
        # then angular velocity in the body frame (level: a pure yaw rate).
        root = index.root_qvel_adr
        data.qvel[root : root + 6] = (speed * math.cos(heading), speed * math.sin(heading), 0.0,
                                      0.0, 0.0, rate)  # fmt: skip
        data.qvel[index.left_wheel_qvel_adr] = v_left / geometry.wheel_radius
        data.qvel[index.right_wheel_qvel_adr] = v_right / geometry.wheel_radius
        self.set_ctrl(np.array([v_left, v_right]) / geometry.wheel_radius)
        mujoco.mj_forward(model, data)

    def set_ctrl(self, ctrl: np.ndarray, accel: np.ndarray | None = None) -> None:
        """Command wheel speeds ``ctrl`` (left, right) (rad/s), changing at ``accel``
        (rad/s^2, or None), through the servo model."""
        servo = self._servo
        if servo.enabled:  # plain floats: a ramp sets a command every step
            self.data.ctrl[self._motors] = servo.one(float(ctrl[0]), float(ctrl[1]), accel)
        else:
            self.data.ctrl[self._motors] = ctrl

    def step(self, nstep: int) -> None:
        mujoco.mj_step(self.model, self.data, nstep=nstep)

    def fine(self, row: np.ndarray) -> bool:
        """True when no warning was counted and ``row`` is upright, both wheels down (cheap)."""
        return not self.data.warning.number.any() and self._faults.fine(row)

    def check(
        self, rows: np.ndarray, times: np.ndarray, segments: np.ndarray, ctrl: np.ndarray
    ) -> None:
        """Warnings counted so far, then flips/lifts among ``rows``; raises on the first."""
        if self.data.warning.number.any():
            # MuJoCo resets the state (time included) when it diverges: name the window.
            raise_on_warning(
                self.data, time=float(times[0]), segment=int(segments[0]),
                until=float(times[-1]),
            )  # fmt: skip
        fault = self._faults.first_fault(rows, ctrl)
        if fault is not None:
            i, message = fault
            raise SimulationError(message, time=float(times[i]), segment=int(segments[i]))


class BatchEngine:
    """Simulations of several vehicle models stepped together by ``mujoco.batch.Batch``.

    A simulation that faults (a MuJoCo warning, a flip, an error raised inside MuJoCo) is stopped
    alone: its ``status``, ``fail_time``, ``message`` and ``n_recorded`` say where. Wheel lift is
    not a fault here (a sweep measures it).

    Args:
      vehicles: one per simulation, all of one vehicle structure and timestep.
      nthread: batch threads (0: all CPUs).
      progress: called with the number of physics steps just run, summed over simulations.
    """

    check_every = 1
    judges_lift = False

    def __init__(
        self,
        vehicles: Sequence[Vehicle],
        *,
        nthread: int = 0,
        progress: Callable[[int], None] | None = None,
    ):
        first = vehicles[0]
        self.vehicle = first
        self.model = first.model
        self.nsim = len(vehicles)
        self.batch = mjbatch.Batch(first.model, self.nsim, nthread)
        self.batch.set_models([v.model for v in vehicles])
        # Derived fields must be bound before the calls that fill them.
        self.sensordata = self.batch.bind("sensordata")
        self._ctrl = self.batch.bind("ctrl")
        self._motors = [first.index.left_motor, first.index.right_motor]
        self._servos = [ServoFeedforward(v, enabled=v.params.servo_feedforward) for v in vehicles]
        self._quat = first.sensor_slices()["axle_quat"]
        self._progress = progress
        self._dt = float(first.model.opt.timestep)
        self._step = 0
        self._samples = 0
        self.status = ["ok"] * self.nsim
        self.fail_time = [math.nan] * self.nsim
        self.message = [""] * self.nsim
        self.n_recorded = np.zeros(self.nsim, dtype=np.int64)
        self.alive = np.ones(self.nsim, dtype=bool)
        self.active = True

    def _stop(self, sims, kind: str, time: float, text: str) -> None:
        for sim in sims:
            if self.alive[sim]:
                self.alive[sim] = False
                self.status[sim], self.fail_time[sim], self.message[sim] = kind, time, text
                self.n_recorded[sim] = self._samples
        self.active = bool(self.alive.any())

    def _call(self, method: Callable[..., None], time: float, **kwargs) -> None:
        ids = np.flatnonzero(self.alive).astype(np.int32)
        if ids.size == 0:
            return
        try:
            method(ids=ids if ids.size < self.nsim else None, **kwargs)
        except mjbatch.SimulationError as error:
            for sim in error.ids:
                self._stop([int(sim)], "error", time, self.batch.error(int(sim)))

    def _check_state(self, time: float) -> None:
        counts = self.batch.warning[:, :, 1]
        for sim in np.flatnonzero(self.alive & np.any(counts > 0, axis=1)):
            kinds = [mujoco.mjtWarning(k).name.removeprefix("mjWARN_") for k in
                     np.flatnonzero(counts[sim])]  # fmt: skip
            self._stop([int(sim)], "warning", time, f"MuJoCo warning {', '.join(kinds)}")
        flipped = np.flatnonzero(self.alive & (upright_of(self.sensordata[:, self._quat]) <
                                               MIN_UPRIGHT))  # fmt: skip
        self._stop(flipped.tolist(), "flipped", time, "chassis tilted beyond 45 deg")

    def settle(self, poses: Sequence[tuple[float, float, float]]) -> None:
        """As `SingleEngine.settle`, each simulation at its own pose."""
        batch = self.batch
        batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        qpos = batch.bind("qpos")
        root = self.vehicle.index.root_qpos_adr
        for sim, pose in enumerate(poses):
            place(qpos[sim], root, pose)
        self._call(batch.forward, 0.0)
        self._call(batch.step, 0.0, nstep=max(1, int(round(SETTLE_TIME / self._dt))))
        self._check_state(0.0)
        batch.bind("time")[:] = 0.0
        self._call(batch.forward, 0.0)
        self._samples = 1  # the settled state is the first sample

    @property
    def steps_run(self) -> int:
        """Physics steps the batch has run since settling."""
        return self._step

    def set_ctrl(self, ctrl: np.ndarray, accel: np.ndarray | None = None) -> None:
        """Command wheel speeds ``ctrl`` (nsim, 2) (rad/s), each through its servo model."""
        accels = [None] * self.nsim if accel is None else accel
        sims = zip(self._servos, ctrl, accels, strict=True)
        self._ctrl[:, self._motors] = [servo(c, a) for servo, c, a in sims]

    def step(self, nstep: int) -> None:
        self._call(self.batch.step, (self._step + nstep) * self._dt, nstep=nstep)
        self._step += nstep
        if self._progress is not None:
            self._progress(nstep * self.nsim)

    def fine(self, row: np.ndarray) -> bool:
        """Never: a batch counts every sample in `check`."""
        return False

    def check(
        self, rows: np.ndarray, times: np.ndarray, segments: np.ndarray, ctrl: np.ndarray
    ) -> None:
        """Stop the simulations that faulted at the latest sample (one sample at a time)."""
        self._samples += len(rows)
        self._check_state(float(times[-1]))


# The loop -----------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Recording:
    """The samples `run` took.

    Attributes:
      steps: physics steps run before each sample (0 = the settled start), shape (N,) int.
      sensors: sensordata rows, shape (N, nsensordata), or (N, nsim, nsensordata).
      ctrl: commands in effect up to each sample (rad/s), shape (N, 2) or (N, nsim, 2).
      segment: segment that ran up to each sample, shape (N,) int.
      timestep: physics timestep (s).
      command_steps: first step of each command sent, shape (P,) int, increasing from 0.
      commands: each command sent (rad/s), shape (P, 2) or (P, nsim, 2); the last one runs to
        the final sample.
    """

    steps: np.ndarray
    sensors: np.ndarray
    ctrl: np.ndarray
    segment: np.ndarray
    timestep: float
    command_steps: np.ndarray
    commands: np.ndarray

    @property
    def times(self) -> np.ndarray:
        """Time of the state each sample holds (s), as `Trajectory.t`."""
        return np.maximum(self.steps - 1, 0) * self.timestep


class _Rows:
    """A growing array of rows (amortised doubling: no per-row Python object is kept)."""

    def __init__(self, first: np.ndarray, capacity: int = 1024):
        first = np.asarray(first)
        self.data = np.empty((capacity, *first.shape), dtype=first.dtype)
        self.data[0] = first
        self.n = 1

    def grow(self) -> None:
        self.data = np.concatenate([self.data, np.empty_like(self.data)])

    def since(self, first: int) -> np.ndarray:
        return self.data[first : self.n]

    def array(self) -> np.ndarray:
        return self.data[: self.n].copy()


class Loop:
    """The loop's state for one engine: the commands sent, the samples taken, the fault checks.

    `run` drives it from a `CommandSource`; `twowheel_mj.control.stepper.Stepper` drives it one control
    period per call. Both send commands with `send`, step with `advance` (a sample after every
    ``record_every``-th step) and take the extra samples a segment end asks for with `sample`,
    so a user's commands meet the same servo model, recording and fault checks as a program's.

    Args:
      engine: a settled `SingleEngine` or `BatchEngine`.
      record_every: sample period (physics steps, >= 1).
    """

    def __init__(self, engine, *, record_every: int):
        self.engine = engine
        self.record_every = record_every
        self.dt = float(engine.model.opt.timestep)
        self.rows = _Rows(engine.sensordata)
        self.steps = [0]
        self.step = 0
        self.change_steps: list[int] = []
        self.change_ctrl: list[np.ndarray] = []
        self.change_segment: list[int] = []
        self._unchecked = 0

    def send(self, ctrl: np.ndarray, accel: np.ndarray | None, segment: int) -> None:
        """Command ``ctrl`` (rad/s) changing at ``accel`` (rad/s^2, or None) from this step on."""
        self.engine.set_ctrl(ctrl, accel)
        self.change_steps.append(self.step)
        self.change_ctrl.append(ctrl)
        self.change_segment.append(segment)

    def advance(self, nstep: int) -> bool:
        """Step ``nstep`` steps with the command sent last (fewer if the engine stops); True when
        the last step taken was sampled (a multiple of ``record_every``)."""
        engine, every, sampled = self.engine, self.record_every, False
        while nstep and engine.active:
            n = every - self.step % every
            if nstep < n:
                n = nstep
            engine.step(n)
            self.step += n
            nstep -= n
            sampled = self.step % every == 0
            if sampled:
                self.sample()
        return sampled

    def sample(self) -> None:
        """Record the sensors now; check the unchecked samples once a block is full."""
        rows = self.rows
        if rows.n == len(rows.data):
            rows.grow()
        rows.data[rows.n] = self.engine.sensordata
        rows.n += 1
        self.steps.append(self.step)
        self._unchecked += 1
        if self._unchecked >= self.engine.check_every:
            self.check()

    def check(self) -> None:
        """Check the samples not yet checked (a `SingleEngine` raises on a fault)."""
        count, self._unchecked = self._unchecked, 0
        if not count:
            return
        engine, rows, changes = self.engine, self.rows, self.change_steps
        if count == 1 and engine.fine(rows.data[rows.n - 1]):  # a stepper's every period
            return
        # The state a sample holds is one step old: its command is the last sent before that.
        before = [max(step - 1, 0) for step in self.steps[-count:]]
        piece = [bisect.bisect_right(changes, step) - 1 for step in before]
        times = np.array(before, dtype=float) * self.dt
        # Only a single run judges a lift by its command; a batch checks flips every sample.
        ctrl = None
        if engine.judges_lift:
            ctrl = np.array([self.change_ctrl[k] for k in piece], dtype=float)
        segments = np.array([self.change_segment[k] for k in piece])
        engine.check(rows.since(rows.n - count), times, segments, ctrl)

    def forget(self) -> None:
        """Keep only the latest sample and command: a stepper that records nothing grows not."""
        rows = self.rows
        rows.data[0] = rows.data[rows.n - 1]
        rows.n = 1
        self.steps = self.steps[-1:]
        self.change_steps = self.change_steps[-1:]
        self.change_ctrl = self.change_ctrl[-1:]
        self.change_segment = self.change_segment[-1:]

    def recording(self) -> Recording:
        """What was recorded so far."""
        sample_steps = np.array(self.steps, dtype=np.int64)
        # The command (and segment) in effect up to a sample is the last one set before its step.
        piece = _piece_of(self.change_steps, sample_steps)
        commands = np.array(self.change_ctrl, dtype=float)
        return Recording(
            steps=sample_steps,
            sensors=self.rows.array(),
            ctrl=commands[piece],
            segment=np.array(self.change_segment, dtype=np.int64)[piece],
            timestep=self.dt,
            command_steps=np.array(self.change_steps, dtype=np.int64),
            commands=commands,
        )


def run(engine, source: CommandSource, *, record_every: int) -> Recording:
    """Drive a settled ``engine`` with ``source`` until it is done; sample and check on the way.

    The source is consulted only when the hold of its last command runs out: it then sees the
    sensors (`CommandSource.observe`) and gives the next command. A sample is taken after every
    ``record_every``-th step, after every step that ended a segment and at the end; the first
    sample is the settled state. Faults are checked every ``engine.check_every`` samples and at
    the end.

    Raises:
      SimulationError: from a `SingleEngine` (or the source) on a fault.
    """
    loop = Loop(engine, record_every=record_every)
    ctrl, accel, segment, hold = source.command()
    loop.send(ctrl, accel, segment)
    done = source.done
    while not done and engine.active:
        sampled = loop.advance(hold)
        if not engine.active:
            break
        ended = source.observe(loop.step, engine.sensordata)
        done = source.done
        if not done:
            ctrl, accel, segment, hold = source.command()
            loop.send(ctrl, accel, segment)
        if (ended or done) and not sampled:
            loop.sample()
    loop.check()
    return loop.recording()


def _piece_of(change_steps: list[int], sample_steps: np.ndarray) -> np.ndarray:
    """Index of the command that ran the step before each sample (the first for sample 0)."""
    before = np.maximum(sample_steps - 1, 0)
    return np.searchsorted(np.array(change_steps), before, side="right") - 1


def build_trajectory(
    vehicle: Vehicle,
    recording: Recording,
    pose0: tuple[float, float, float],
    *,
    sim: int | None = None,
    count: int | None = None,
) -> Trajectory:
    """A `Trajectory` from ``recording`` (of simulation ``sim`` of a batch, its first
    ``count`` samples); ``pose0`` unwraps the heading onto the planned initial branch."""
    sensors, ctrl, commands = recording.sensors, recording.ctrl, recording.commands
    if sim is not None:
        sensors, ctrl, commands = sensors[:, sim], ctrl[:, sim], commands[:, sim]
    end = len(recording.steps) if count is None else count
    sensors, ctrl = sensors[:end], ctrl[:end]
    slices = vehicle.sensor_slices()

    def column(name: str) -> np.ndarray:
        return sensors[:, slices[name]]

    rest_height = np.array([column("left_wheel_pos")[0, 2], column("right_wheel_pos")[0, 2]])
    heading = np.unwrap(yaw_of(column("axle_quat")))
    heading += 2.0 * math.pi * round((pose0[2] - heading[0]) / (2.0 * math.pi))
    forward = np.column_stack([np.cos(heading), np.sin(heading)])
    linvel = column("axle_linvel")
    wheel_z = np.column_stack([column("left_wheel_pos")[:, 2], column("right_wheel_pos")[:, 2]])
    return Trajectory(
        t=recording.times[:end],
        pose=np.column_stack([column("axle_pos")[:, :2], heading]),
        left=column("left_wheel_pos")[:, :2].copy(),
        right=column("right_wheel_pos")[:, :2].copy(),
        segment=recording.segment[:end].copy(),
        com=column("vehicle_com").copy(),
        v_forward=np.einsum("ij,ij->i", linvel[:, :2], forward),
        yaw_rate=column("axle_angvel")[:, 2].copy(),
        wheel_speed=np.column_stack([column("left_wheel_speed"), column("right_wheel_speed")]),
        wheel_angle=np.column_stack([column("left_wheel_angle"), column("right_wheel_angle")]),
        ctrl=np.ascontiguousarray(ctrl),
        normal_force=np.column_stack(
            [column("left_wheel_touch"), column("right_wheel_touch"), column("caster_touch")]
        ),
        lift=wheel_z - rest_height,
        wheel_radius=vehicle.geometry.wheel_radius,
        half_width=vehicle.geometry.half_width,
        timestep=recording.timestep,
        reference=command_kinematics(
            recording.command_steps,
            commands * vehicle.geometry.wheel_radius,
            np.maximum(recording.steps[:end] - 1, 0),
            pose0,
            half_width=vehicle.geometry.half_width,
            timestep=recording.timestep,
        ),  # fmt: skip
    )


def command_kinematics(
    command_steps: np.ndarray,
    speeds: np.ndarray,
    at_steps: np.ndarray,
    pose0: tuple[float, float, float],
    *,
    half_width: float,
    timestep: float,
) -> np.ndarray:
    """Where P would be after ``at_steps`` physics steps of the commands sent, rolling without
    slip (eqs. 5-7 composed exactly, `kinematics.integrate_pieces`), shape (len(at_steps), 3).

    Args:
      command_steps: first step of each command, shape (P,), increasing from 0.
      speeds: its wheel speeds (V_L, V_R) (m/s), shape (P, 2).
      at_steps: physics steps after which to give the pose, shape (N,).
      pose0: pose at step 0 (x m, y m, theta rad).
      half_width: L (m).
      timestep: physics timestep (s).
    """
    durations = np.diff(command_steps) * timestep
    starts = kinematics.integrate_pieces(
        pose0, speeds[:-1, 0], speeds[:-1, 1], half_width, durations
    )
    piece = np.searchsorted(command_steps, at_steps, side="right") - 1
    since = (at_steps - command_steps[piece]) * timestep
    return kinematics.pose_at(starts[piece], speeds[piece, 0], speeds[piece, 1], half_width, since)
