"""Command sources for the loop: open-loop `Schedule`, or a `Controller` seeing the sensors.

A `CommandSource` gives `twowheel_mj.physics.loop.run` its commands and says when the run and its
segments end: a `Schedule` fixes them in advance per range of physics steps, a `ControllerSource`
asks a `Controller` after every physics step.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import numpy as np

from twowheel_mj.physics.faults import SimulationError
from twowheel_mj.physics.vehicle import Vehicle, yaw_of_floats

__all__ = [
    "CommandSource",
    "Controller",
    "ControllerSource",
    "Schedule",
]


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
        # Plain ints for the per-piece loop (tolist: one C call, not a Python loop per piece).
        self._starts = np.asarray(self.starts, dtype=np.int64).tolist()
        self._segments = np.asarray(self.segment, dtype=np.int64).tolist()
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

    It sees the sensors one physics step late (see `twowheel_mj.physics.loop`).
    """

    segment: int
    """Index of the segment now running (advanced by `observe` when one ends)."""

    def observe(
        self, time: float, pose: tuple[float, float, float], wheel_angle: tuple[float, float]
    ) -> bool:
        """Take a reading: true pose of P (x m, y m, yaw rad in (-pi, pi]) and encoder joint
        angles (rad). Returns True when this reading ended the running segment."""

    def command(self) -> tuple[float, float] | None:
        """Wheel servo commands (left, right) (rad/s) for the next step; None when done.

        A controller may also hold ``command_rate``: the planned rate of change of the command
        it just gave ((left, right) rad/s^2, or None for a jump), which the servo's load
        feedforward turns into the inertial torque of a planned acceleration
        (`twowheel_mj.physics.feedforward`); without it the feedforward leaves that torque out.
        """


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
        self._reading_index = np.array([self._pos.start, self._pos.start + 1,
                                        *range(self._quat.start, self._quat.stop), self._left,
                                        self._right])  # fmt: skip
        self.controller = controller
        self._dt = timestep
        self._max_steps = max_steps
        self._next: tuple[float, float] | None = None
        self._segment = 0
        self.done = False

    def _reading(self, sensordata: np.ndarray):
        x, y, w, qx, qy, qz, left, right = sensordata[self._reading_index].tolist()
        return (x, y, yaw_of_floats(w, qx, qy, qz)), (left, right)

    def start(self, sensordata: np.ndarray) -> None:
        """Show the controller the settled state (time 0)."""
        self.controller.observe(0.0, *self._reading(sensordata))
        self._next = self.controller.command()
        self.done = self._next is None

    def command(self) -> tuple[np.ndarray, np.ndarray | None, int, int]:
        ctrl = (0.0, 0.0) if self._next is None else self._next
        rate = getattr(self.controller, "command_rate", None)  # optional: see `Controller`
        accel = None if rate is None or self._next is None else np.asarray(rate, dtype=float)
        return np.asarray(ctrl, dtype=float), accel, self._segment, 1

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
