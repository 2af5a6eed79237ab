"""A run's `Recording` assembled into a `Trajectory`, with the kinematics of its commands."""

from __future__ import annotations

import math

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics.loop import Recording
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle, yaw_of

__all__ = [
    "build_trajectory",
    "command_kinematics",
]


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
        sliding=_sliding_of(recording, sim, end),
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


def _sliding_of(recording: Recording, sim: int | None, end: int) -> np.ndarray | None:
    """The recording's sliding flags of simulation ``sim`` (or of the single run), first ``end``
    samples."""
    sliding = recording.sliding
    if sliding is None:
        return None
    return np.ascontiguousarray(sliding[:end] if sim is None else sliding[:end, sim])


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
