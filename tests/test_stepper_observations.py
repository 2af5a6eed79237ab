"""The step API's observations, period by period, against a slow path read from MuJoCo itself.

`Stepper.step` reads MuJoCo's sensors once per period as a list of floats, which its slide check,
its fault check and its observation share (`twowheel_mj.physics.loop.Loop.hold`); `TrackEnv.step`
builds its observation vector from those floats without the `Observation` arrays. These tests
recompute every observation from ``stepper.data`` by the named sensor slices, with numpy, and
require equality element for element (no tolerance: the same numbers through another path), over
200 periods of changing commands, recording or not, in each hold mode, sliding, with ``until``
and with a sample period that does not divide the control period.
"""

import dataclasses
import math

import numpy as np
import pytest

from twowheel_mj.control.stepper import Observation, Stepper
from twowheel_mj.physics.params import VehicleParams

PERIODS = 200


def _slow_observation(stepper: Stepper, heading: float, rest: np.ndarray, command) -> tuple:
    """The observation as the sensors in ``stepper.data`` give it, by named slices: (time, pose,
    twist, wheel_angle, wheel_speed, normal_force, lift, command) and the heading (rad)."""
    data = stepper.data
    s = stepper.vehicle.sensor_slices()
    sensors = np.array(data.sensordata)  # a copy: nothing below reads the stepper's own list
    w, qx, qy, qz = sensors[s["axle_quat"]]
    yaw = float(np.arctan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)))
    turns = round((heading - yaw) / (2.0 * math.pi))  # the branch nearest the last heading
    heading = yaw + 2.0 * math.pi * turns
    vx, vy = sensors[s["axle_linvel"]][:2]
    speed = float(vx) * math.cos(heading) + float(vy) * math.sin(heading)
    heights = sensors[[s["left_wheel_pos"].start + 2, s["right_wheel_pos"].start + 2]]
    pick = {name: sensors[s[name]][0] for name in s}
    observation = (
        max(stepper.steps - 1, 0) * float(stepper.vehicle.model.opt.timestep),
        np.array([*sensors[s["axle_pos"]][:2], heading]),
        np.array([speed, sensors[s["axle_angvel"]][2]]),
        np.array([pick["left_wheel_angle"], pick["right_wheel_angle"]]),
        np.array([pick["left_wheel_speed"], pick["right_wheel_speed"]]),
        np.array([pick["left_wheel_touch"], pick["right_wheel_touch"], pick["caster_touch"]]),
        heights - rest,
        np.array(command, dtype=float),
    )
    return observation, heading


def _assert_same(got: Observation, expected: tuple, where: str) -> None:
    assert type(got) is Observation, where
    assert got.time == expected[0], where
    for name, value, want in zip(Observation._fields[1:], got[1:], expected[1:], strict=True):
        assert type(value) is np.ndarray and value.dtype == np.float64, (where, name)
        assert value.shape == want.shape and np.array_equal(value, want), (where, name, value)


CASES = {
    "default": ({}, {}),
    "record=False": ({}, {"record": False}),
    "ramp": ({}, {"hold": "ramp"}),
    "record_every=7, until": ({}, {"record_every": 7}),
    "plain servo": ({"servo_feedforward": False}, {}),
    "sliding (mu = 0.3)": ({"friction": 0.3}, {}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_every_observation_is_the_sensors_read_by_name(case, slide_loop):
    """200 periods of commands that change every period (a random third of them anywhere in
    the servo range: on mu = 0.3 they slide); each observation equals the slow path's."""
    changes, options = CASES[case]
    stepper = Stepper(dataclasses.replace(VehicleParams.paper(), **changes), **options)
    stepper.reset((0.3, -0.2, 3.0), speeds=(1.0, 1.2))
    rest = np.array(stepper.data.sensordata)[stepper._engine._faults.lift_index]
    heading = 3.0
    expected, heading = _slow_observation(stepper, heading, rest, (1.0, 1.2))
    _assert_same(stepper.observation(), expected, "reset")
    rng = np.random.default_rng(25)
    limit = stepper.max_wheel_speed
    sensors, sampled = [], []
    for k in range(PERIODS):
        a, b = 1.0 + 0.2 * math.sin(k / 9), 1.3 + 0.2 * math.cos(k / 7)
        if rng.random() < 0.3:
            a, b = (float(v) for v in rng.uniform(-0.6 * limit, 0.6 * limit, 2))
        until = (stepper.steps + 3) * 0.002 if "until" in case and k % 5 == 0 else None
        got = stepper.step(a, b, until=until)
        assert stepper.fault is None, (case, k, stepper.fault)
        expected, heading = _slow_observation(stepper, heading, rest, (a, b))
        _assert_same(got, expected, f"{case}, period {k}")
        sensors.append(np.array(stepper.data.sensordata))
        sampled.append(stepper.steps)
    if "sliding" in case:  # the case slides: the slide model's switches happened in it
        assert stepper._engine.slide.events, "no wheel slid: the case tests nothing of sliding"
    if stepper.record:  # every period end is a sample, holding the sensors then
        recording = stepper._loop.recording()
        at = np.searchsorted(recording.steps, sampled)
        assert np.array_equal(recording.steps[at], sampled)
        assert np.array_equal(recording.sensors[at], np.array(sensors))


@pytest.mark.parametrize("action", ["wheels", "twist"])
def test_env_observations_equal_those_built_from_the_stepper_observation(action, slide_loop):
    """`TrackEnv.step` reads the stepper's floats: its observation equals, bit for bit, the
    vector built from `Stepper.observation`'s arrays (the former path) over 200 steps."""
    gymnasium = pytest.importorskip("gymnasium")  # noqa: F841  (the env needs it)
    from twowheel_mj.control.env import TrackEnv, _wrap

    env = TrackEnv(program="bowtie", action=action, friction_range=(0.6, 1.0))
    env.reset(seed=3)
    rng = np.random.default_rng(4)
    for k in range(PERIODS):
        action_now = (rng.uniform(-1.0, 1.0, 2) * env.action_space.high).astype(np.float32)
        observation, _, terminated, truncated, info = env.step(action_now)
        obs = env.stepper.observation()  # the same state (the heading branch is kept)
        x, y, theta = obs.pose.tolist()
        period = min(env._period, env.n_periods)
        rx, ry, rtheta = env.reference_pose[period].tolist()
        c, s = math.cos(theta), math.sin(theta)
        dx, dy = rx - x, ry - y
        r = env.stepper.wheel_radius
        v_ref, omega_ref = env._ref_twist[period].tolist()
        expected = np.array(
            [c * dx + s * dy, -s * dx + c * dy, _wrap(rtheta - theta), *obs.twist.tolist(),
             v_ref, omega_ref, *(obs.wheel_speed * r).tolist(), env._time_left[period]],
            dtype=np.float32,
        )  # fmt: skip
        assert observation.dtype == np.float32
        assert np.array_equal(observation, expected), (action, k, observation, expected)
        assert info["position_error"] == math.hypot(dx, dy)
        if terminated or truncated:
            env.reset()
