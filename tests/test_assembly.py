"""`twowheel_mj.physics.assembly` on a hand-made `Recording` (the model compiled once, never
stepped): each sensor reaches its `Trajectory` field, the heading is unwrapped onto the planned
branch, a batch's simulation and a run's first samples are picked, and the reference is the
closed form of the commands composed here piece by piece (`kinematics.pose_at`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics.assembly import build_trajectory, command_kinematics
from twowheel_mj.physics.loop import Recording
from twowheel_mj.physics.vehicle import Vehicle

DT = 0.01
HEADINGS = np.array([3.0, 3.1, 3.2, 3.3, 3.4, 3.5])
"""The chassis' yaw at each sample (rad): past pi from the third on, where the sensor's
quaternion reads it as 3.2 - 2 pi."""


@pytest.fixture(scope="module")
def vehicle() -> Vehicle:
    return Vehicle.build()


def _sensors(vehicle: Vehicle, rng: np.random.Generator) -> np.ndarray:
    """Sensor rows of made-up numbers, the axle's quaternion turning through `HEADINGS`."""
    slices = vehicle.sensor_slices()
    rows = rng.normal(size=(len(HEADINGS), vehicle.model.nsensordata))
    quat = np.zeros((len(HEADINGS), 4))
    quat[:, 0], quat[:, 3] = np.cos(HEADINGS / 2), np.sin(HEADINGS / 2)
    rows[:, slices["axle_quat"]] = quat
    return rows


def _recording(vehicle, sensors, ctrl, commands, sliding=None) -> Recording:
    return Recording(
        steps=np.arange(len(HEADINGS)) * 2,  # a sample every 2 steps, the first at step 0
        sensors=sensors,
        ctrl=ctrl,
        segment=np.array([0, 0, 1, 1, 2, 2]),
        timestep=DT,
        command_steps=np.array([0, 3, 7]),
        commands=commands,
        sliding=sliding,
    )


COMMANDS = np.array([[2.0, 2.0], [1.0, 3.0], [-2.0, 2.0]])  # rad/s: straight, arc, spin


def _reference(pose0, speeds, half_width, at_steps):
    """The commands' closed form, composed here: piece 0 for 3 steps, piece 1 for 4, then 2."""
    out = []
    for n in at_steps:
        pose, done = np.asarray(pose0, dtype=float), 0
        for first, last, (vl, vr) in ((0, 3, speeds[0]), (3, 7, speeds[1]), (7, 10**9, speeds[2])):
            steps = min(n, last) - first
            if steps > 0:
                pose = kinematics.pose_at(pose, vl, vr, half_width, steps * DT)
                done += steps
        assert done == n
        out.append(pose)
    return np.array(out)


def test_every_sensor_reaches_its_field(vehicle):
    rng = np.random.default_rng(3)
    sensors = _sensors(vehicle, rng)
    ctrl = rng.normal(size=(6, 2))
    sliding = rng.random((6, 2)) < 0.5
    pose0 = (0.5, -0.5, 3.0 + 2 * math.pi)  # planned on the branch one turn up
    run = build_trajectory(vehicle, _recording(vehicle, sensors, ctrl, COMMANDS, sliding), pose0)
    s = vehicle.sensor_slices()

    def column(name):
        return sensors[:, s[name]]

    np.testing.assert_array_equal(run.t, [0.0, 0.01, 0.03, 0.05, 0.07, 0.09])  # (steps - 1) dt
    np.testing.assert_array_equal(run.pose[:, :2], column("axle_pos")[:, :2])
    # unwrapped, then moved onto pose0's branch (1e-14: the quaternion's round trip, 1.8e-15)
    np.testing.assert_allclose(run.pose[:, 2], HEADINGS + 2 * math.pi, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(run.left, column("left_wheel_pos")[:, :2])
    np.testing.assert_array_equal(run.right, column("right_wheel_pos")[:, :2])
    np.testing.assert_array_equal(run.segment, [0, 0, 1, 1, 2, 2])
    np.testing.assert_array_equal(run.com, column("vehicle_com"))
    linvel = column("axle_linvel")
    forward = linvel[:, 0] * np.cos(HEADINGS) + linvel[:, 1] * np.sin(HEADINGS)
    np.testing.assert_allclose(run.v_forward, forward, rtol=0, atol=1e-14)  # (1.7e-15)
    np.testing.assert_array_equal(run.yaw_rate, column("axle_angvel")[:, 2])
    np.testing.assert_array_equal(
        run.wheel_speed, np.hstack([column("left_wheel_speed"), column("right_wheel_speed")])
    )
    np.testing.assert_array_equal(
        run.wheel_angle, np.hstack([column("left_wheel_angle"), column("right_wheel_angle")])
    )
    np.testing.assert_array_equal(run.ctrl, ctrl)
    np.testing.assert_array_equal(
        run.normal_force,
        np.hstack(
            [column("left_wheel_touch"), column("right_wheel_touch"), column("caster_touch")]
        ),
    )
    heights = np.column_stack([column("left_wheel_pos")[:, 2], column("right_wheel_pos")[:, 2]])
    np.testing.assert_array_equal(run.lift, heights - heights[0])  # above the first sample
    np.testing.assert_array_equal(run.sliding, sliding)
    geometry = vehicle.geometry
    assert (run.wheel_radius, run.half_width, run.timestep) == (
        geometry.wheel_radius, geometry.half_width, DT
    )  # fmt: skip
    # the reference: after steps - 1 (0 for the first sample) of the commands in m/s
    expected = _reference(
        pose0, COMMANDS * geometry.wheel_radius, geometry.half_width, [0, 1, 3, 5, 7, 9]
    )
    np.testing.assert_allclose(run.reference, expected, rtol=0, atol=1e-14)  # (measured 0)
    assert run.odometry is None
    for name in ("left", "right", "com", "yaw_rate", "segment", "ctrl"):  # copies, not views
        assert not np.shares_memory(getattr(run, name), sensors), name
    assert run.ctrl.flags.c_contiguous and run.sliding.flags.c_contiguous


def test_a_batchs_simulation_and_a_runs_first_samples(vehicle):
    rng = np.random.default_rng(4)
    sims = np.stack([_sensors(vehicle, rng) for _ in range(3)], axis=1)  # (6, 3, nsensordata)
    ctrl = rng.normal(size=(6, 3, 2))
    commands = np.stack([COMMANDS, 2 * COMMANDS, -COMMANDS], axis=1)  # (3 pieces, 3 sims, 2)
    sliding = rng.random((6, 3, 2)) < 0.5
    recording = _recording(vehicle, sims, ctrl, commands, sliding)
    pose0 = (0.0, 0.0, 3.0)
    run = build_trajectory(vehicle, recording, pose0, sim=1, count=4)
    assert len(run) == 4
    s = vehicle.sensor_slices()
    np.testing.assert_array_equal(run.pose[:, :2], sims[:4, 1, s["axle_pos"]][:, :2])
    np.testing.assert_array_equal(run.ctrl, ctrl[:4, 1])
    np.testing.assert_array_equal(run.sliding, sliding[:4, 1])
    np.testing.assert_array_equal(run.segment, [0, 0, 1, 1])
    np.testing.assert_allclose(run.pose[:, 2], HEADINGS[:4], rtol=0, atol=1e-14)
    radius, half_width = vehicle.geometry.wheel_radius, vehicle.geometry.half_width
    expected = _reference(pose0, 2 * COMMANDS * radius, half_width, [0, 1, 3, 5])
    np.testing.assert_allclose(run.reference, expected, rtol=0, atol=1e-14)
    plain = build_trajectory(vehicle, _recording(vehicle, sims[:, 0], ctrl[:, 0], COMMANDS),
                             pose0)  # fmt: skip
    assert plain.sliding is None and len(plain) == 6


def test_command_kinematics_composes_the_pieces_in_closed_form():
    speeds = np.array([[1.0, 1.0], [0.5, 1.5], [-1.0, 1.0]])  # m/s
    pose0 = (1.0, 2.0, 0.25)
    at = np.array([0, 2, 3, 5, 7, 12])
    got = command_kinematics(np.array([0, 3, 7]), speeds, at, pose0, half_width=0.5,
                             timestep=DT)  # fmt: skip
    np.testing.assert_allclose(got, _reference(pose0, speeds, 0.5, at), rtol=0, atol=1e-14)  # (0)
    assert got.shape == (6, 3)
    np.testing.assert_array_equal(got[0], pose0)


@pytest.mark.parametrize(
    ("planned", "turns"),
    [(0.5 + 4 * math.pi, 2), (0.5 - 4 * math.pi, -2), (-2.5, 0)],
)
def test_the_heading_takes_the_planned_branch_of_the_first_sample(vehicle, planned, turns):
    """Measured 0, 3, 6 rad (read as 0, 3, -0.28 from the quaternion; unwrapped): moved by the
    whole turns between the plan's initial heading and the first sample's (-2.5 rad is 0
    turns from 0, though 1 turn below the second sample's 3)."""
    headings = np.array([0.0, 3.0, 6.0])
    sensors = np.zeros((3, vehicle.model.nsensordata))
    slices = vehicle.sensor_slices()
    sensors[:, slices["axle_quat"]] = np.column_stack(
        [np.cos(headings / 2), np.zeros(3), np.zeros(3), np.sin(headings / 2)]
    )
    recording = Recording(
        steps=np.arange(3), sensors=sensors, ctrl=np.zeros((3, 2)), segment=np.zeros(3, int),
        timestep=DT, command_steps=np.array([0]), commands=np.zeros((1, 2)),
    )  # fmt: skip
    run = build_trajectory(vehicle, recording, (0.0, 0.0, planned))
    # 1e-14: the quaternion's round trip (measured 0 here)
    np.testing.assert_allclose(run.pose[:, 2], headings + 2 * math.pi * turns, rtol=0, atol=1e-14)
