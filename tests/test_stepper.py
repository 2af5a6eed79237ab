"""The step API (`twowheel_mj.control.stepper`), twists, ROS parameters and the L-bound planner.

The stepper is the same core as `simulate`: a command sequence held for a program's segment
durations must give that program's trajectory bit for bit, and a twist must equal its
wheel-speed twin. Physics is judged against the closed form (R = v / omega, eq. 15).
"""

import json
import math

import numpy as np
import pytest

from twowheel_mj.analytic.programs import program_from_dict
from twowheel_mj.analytic.segments import Planner, Program, Segment
from twowheel_mj.cli import main
from twowheel_mj.control.stepper import Stepper
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle

L = 1.8
SEGMENTS = (Segment(1.0, 1.5, 2.0), Segment(2.0, 1.0, 1.0), Segment(-1.0, 1.0, 0.6))


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle.build(VehicleParams.paper())


def _stepped(vehicle, segments, *, start_speeds=(0.0, 0.0), record_every=5):
    stepper = Stepper(vehicle=vehicle, control_period=0.02, record_every=record_every)
    stepper.reset((0.0, 0.0, 0.0), speeds=start_speeds)
    for k, segment in enumerate(segments):
        for _ in range(round(segment.duration / 0.02)):
            stepper.step(segment.v_left, segment.v_right, segment=k)
    return stepper


@pytest.mark.parametrize("record_every", [5, 10])
@pytest.mark.parametrize("start", ["rest", "at-speed"])
def test_stepped_commands_equal_the_program_bit_for_bit(vehicle, start, record_every, slide_loop):
    """The same commands through the step API and through `simulate` (step profile): every
    recorded array is identical, so the two paths share the servo model, settling and loop.
    A sample every period (10 steps, the default) is a period in C where the C loop builds
    (`Loop.hold_in_c`; planted there: the servo feedforward left out, which only this case
    caught); a sample inside each period takes `Loop.hold`'s general path."""
    program = Program(SEGMENTS, half_width=L)
    expected = simulate(program, vehicle=vehicle, profile="step", start=start, end="at-speed",
                        record_every=record_every)  # fmt: skip
    first = (SEGMENTS[0].v_left, SEGMENTS[0].v_right) if start == "at-speed" else (0.0, 0.0)
    got = _stepped(vehicle, SEGMENTS, start_speeds=first, record_every=record_every).trajectory()
    for name in ("t", "pose", "segment", "wheel_angle", "wheel_speed", "normal_force", "ctrl"):
        assert np.array_equal(getattr(got, name), getattr(expected, name)), name
    # The reference composes 180 pieces instead of 3: equal to rounding (1e-12 m on 10 m).
    np.testing.assert_allclose(got.reference, expected.reference, rtol=0, atol=1e-9)


ODD = (Segment(1.0, 1.5, 1.013), Segment(2.0, 1.0, 0.5071), Segment(-1.0, 1.0, 0.3333))
"""Durations that are no whole number of 20 ms periods (nor of 5-step samples): 50.65, 25.355
and 16.665 periods."""


@pytest.mark.parametrize("hold", ["hold_until", "step"])
def test_commands_held_until_each_segment_end_equal_the_program_bit_for_bit(vehicle, hold):
    """Held until each segment's end, the last period of each segment shorter: every recorded
    array equals `simulate`'s (step profile). Holding whole periods instead ends the segments
    up to half a period off (the stadium at 20 ms: 4461 samples against 4463, 30 mm apart)."""
    program = Program(ODD, half_width=L)
    expected = simulate(program, vehicle=vehicle, profile="step", end="at-speed")
    stepper = Stepper(vehicle=vehicle, control_period=0.02, record_every=5)
    stepper.reset((0.0, 0.0, 0.0))
    for k, (segment, end) in enumerate(zip(ODD, program.start_times()[1:], strict=True)):
        if hold == "hold_until":
            stepper.hold_until(segment.v_left, segment.v_right, end, segment=k)
        else:  # the same, period by period
            while stepper.steps < round(end / 0.002):
                stepper.step(segment.v_left, segment.v_right, segment=k, until=end)
    got = stepper.trajectory()
    for name in ("t", "pose", "segment", "wheel_angle", "wheel_speed", "normal_force", "ctrl"):
        assert np.array_equal(getattr(got, name), getattr(expected, name)), name
    np.testing.assert_allclose(got.reference, expected.reference, rtol=0, atol=1e-9)


def test_until_must_lie_ahead(vehicle):
    stepper = Stepper(vehicle=vehicle, control_period=0.02)
    stepper.reset()
    stepper.step(1.0, 1.0, until=0.007)  # a 4-step period: 0.007 s rounds to step 4 (0.008 s)
    assert stepper.steps == 4
    stepper.step(1.0, 1.0)  # back on the clock: to its next tick, 20 ms from the reset
    assert stepper.steps == 10
    with pytest.raises(ValueError, match=r"until = 0\.02 s is not ahead of the current step"):
        stepper.step(1.0, 1.0, until=0.02)
    with pytest.raises(ValueError, match="until must be a finite number"):
        stepper.step(1.0, 1.0, until=float("nan"))


def test_observation_is_the_recorded_state(vehicle):
    stepper = _stepped(vehicle, SEGMENTS[:1])
    obs = stepper.observation()
    trajectory = stepper.trajectory()
    assert obs.time == trajectory.t[-1] == pytest.approx(2.0 - 0.002)  # one step late
    assert np.array_equal(obs.pose, trajectory.pose[-1])
    assert np.array_equal(obs.wheel_angle, trajectory.wheel_angle[-1])
    assert np.array_equal(obs.normal_force, trajectory.normal_force[-1])
    assert np.array_equal(obs.command, [1.0, 1.5])
    assert obs.twist[0] == pytest.approx(trajectory.v_forward[-1])
    # The wheels carry the weight the caster does not: all three forces positive, summing to mg.
    weight = vehicle.geometry.total_mass * vehicle.geometry.gravity
    assert np.all(obs.normal_force > 0)
    # No vertical acceleration in a steady turn: the three contacts carry exactly the weight
    # (measured to 4e-14 relative); 1e-6 leaves room for the soft contacts' settling.
    assert obs.normal_force.sum() == pytest.approx(weight, rel=1e-6)


def test_every_period_end_is_a_sample(vehicle, slide_loop):
    """A sample period that does not divide the control period still samples each period's end
    (what `trajectory` shares with the observations)."""
    stepper = Stepper(vehicle=vehicle, control_period=0.02, record_every=7)
    stepper.reset()
    for _ in range(6):
        stepper.step(1.0, 1.0)
    steps = np.rint(stepper.trajectory().t / 0.002).astype(int) + 1  # the state is a step old
    assert set(range(10, 61, 10)) <= set(steps.tolist())
    assert set(range(7, 61, 7)) <= set(steps.tolist())


def test_twist_steps_equal_their_wheel_speed_twins(vehicle):
    """(1 m/s, 0.5 rad/s) on L = 1.8 m against its twin written by hand, (0.1, 1.9) m/s: equal
    to the physics' sensitivity to the last bit of v - omega L (measured 2.2e-16 m, one ulp of
    the pose; bound 2e-15 m, 10x: a twist off by one more ulp of V_L moves the pose by ~1e-15)."""
    a = Stepper(vehicle=vehicle)
    b = Stepper(vehicle=vehicle)
    a.reset()
    b.reset()
    for _ in range(50):
        a.step_twist(1.0, 0.5)
        b.step(0.1, 1.9)
    np.testing.assert_allclose(a.trajectory().pose, b.trajectory().pose, rtol=0, atol=2e-15)


def test_twist_segment_equals_its_wheel_speed_twin(vehicle):
    """The twin is written by hand, (0.1, 1.9) m/s, not by the same formula: v - omega L
    rounds to 0.09999999999999998, so the runs agree to the physics' sensitivity to the last
    bit (measured 1.8e-15 m over 3 s), bound 2e-14 m (11x)."""
    twist = Segment.twist(1.0, 0.5, 3.0, half_width=L)
    twin = Segment(0.1, 1.9, 3.0)
    runs = [simulate(Program((s,), half_width=L), vehicle=vehicle) for s in (twist, twin)]
    np.testing.assert_allclose(runs[0].pose, runs[1].pose, rtol=0, atol=2e-14)
    assert twist.duration == twin.duration


@pytest.mark.parametrize(
    "v, omega, roman",
    [(1, 0.2, "I"), (1, 0, "II"), (1, -0.2, "III"), (0, 0.5, "IV"), (0, 0, "V"), (0, -0.5, "VI"),
     (-1, -0.2, "VII"), (-1, 0, "VIII"), (-1, 0.2, "IX")],
)  # fmt: skip
def test_nine_types_from_twists(v, omega, roman):
    """Table 1 from (v, omega): backward with CCW yaw has its centre on the right (IX)."""
    assert Segment.twist(v, omega, 1.0, half_width=L).motion_type.roman == roman


def test_drive_twist_reports_r_2(capsys):
    assert main(["drive", "--v", "1", "--omega", "0.5", "--duration", "8", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["motion_type"] == "I"
    assert result["radius_analytic"] == pytest.approx(2.0, rel=1e-12)  # R = v / omega
    # Measured over the steady window: the servo feedforward holds R to 0.03% (README).
    assert result["radius_measured"] == pytest.approx(2.0, rel=1e-3)
    assert result["v_left"] == pytest.approx(0.1) and result["v_right"] == pytest.approx(1.9)


@pytest.mark.parametrize(
    "argv",
    [
        ["--v", "1", "--duration", "2"],
        ["--vl", "1", "--vr", "1", "--omega", "1", "--duration", "2"],
    ],
)
def test_drive_needs_one_pair(argv, capsys):
    assert main(["drive", *argv]) == 2
    err = capsys.readouterr().err
    assert "--v and --omega" in err and len(err.strip().splitlines()) == 1


def test_twist_in_a_json_program():
    program = program_from_dict(
        {"half_width": L, "segments": [{"kind": "twist", "v": 1.0, "omega": -0.5, "duration": 2}]}
    )
    segment = program.segments[0]
    assert (segment.v_left, segment.v_right) == pytest.approx((1.9, 0.1))
    missing = r"segments\[0\] \(twist\) is missing field\(s\) \['omega'\]"
    with pytest.raises(ValueError, match=missing):
        program_from_dict({"segments": [{"kind": "twist", "v": 1.0, "duration": 2}]})


def test_from_ros_maps_the_parameters():
    """ROS's wheel_separation is the full track 2L; the multipliers correct the nominal values."""
    params = VehicleParams.from_ros(wheel_separation=0.160, wheel_radius=0.033, wheel_mass=0.03)
    assert params.half_width == pytest.approx(0.080)
    assert params.wheel_radius == pytest.approx(0.033)
    assert params.wheel_mass == 0.03
    scaled = VehicleParams.from_ros(
        wheel_separation=0.160, wheel_radius=0.033, wheel_separation_multiplier=1.05,
        left_wheel_radius_multiplier=0.98, right_wheel_radius_multiplier=1.02,
    )  # fmt: skip
    assert scaled.half_width == pytest.approx(0.084)
    assert scaled.wheel_radius == pytest.approx(0.033)  # the mean of 0.98 and 1.02
    assert scaled.wheel_radius * scaled.left_wheel_radius_scale == pytest.approx(0.033 * 0.98)
    assert scaled.wheel_radius * scaled.right_wheel_radius_scale == pytest.approx(0.033 * 1.02)
    with pytest.raises(ValueError, match="wheel_separation"):
        VehicleParams.from_ros(wheel_separation=-1, wheel_radius=0.033)
    with pytest.raises(ValueError, match="left_wheel_radius_multiplier"):
        VehicleParams.from_ros(wheel_separation=1, wheel_radius=0.1, left_wheel_radius_multiplier=0)
    with pytest.raises(ValueError, match="half_width comes from the ROS"):
        VehicleParams.from_ros(wheel_separation=1, wheel_radius=0.1, half_width=0.5)


def test_planner_takes_l_from_the_vehicle():
    plan = VehicleParams.indoor().planner()
    assert plan.half_width == 0.080
    arc = plan.arc(0.5, angle_deg=180, speed=0.1)
    assert arc == Segment.arc(0.5, angle_deg=180, speed=0.1, half_width=0.080)
    assert plan.spin(angle_deg=90, wheel_speed=0.1).duration == pytest.approx(
        math.pi / 2 * 0.080 / 0.1
    )
    program = plan.program([plan.straight(1.0, speed=0.2), arc, plan.twist(0.1, 0.5, 1.0)])
    assert program.half_width == 0.080
    with pytest.raises(ValueError, match="half_width"):
        Planner(0.0)


def test_drive_twist_beyond_the_servos_names_the_twist(capsys):
    assert main(["drive", "--v", "20", "--omega", "0", "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "--v 20 m/s with --omega 0 rad/s needs V_L = 20" in err


def test_a_stepper_that_does_not_record_stays_flat(vehicle):
    stepper = Stepper(vehicle=vehicle, record=False)
    stepper.reset()
    for _ in range(300):
        obs = stepper.step(1.0, 1.2)
    assert stepper._loop.rows.n == 1 and len(stepper._loop.steps) == 1
    assert obs.time == pytest.approx(6.0 - 0.002)
    with pytest.raises(ValueError, match="record=False"):
        stepper.trajectory()


def test_a_ramped_hold_ends_each_period_on_its_command() -> None:
    """From rest to (1, 1.2) m/s: one command per physics step on the straight line, the last
    the target (rtol 1e-12: the division by the wheel radius and back)."""
    stepper = Stepper(VehicleParams.paper(), hold="ramp")
    stepper.reset()
    obs = stepper.step(1.0, 1.2)
    assert np.array_equal(obs.command, [1.0, 1.2])
    n = stepper.control_steps
    sent = np.array(stepper._loop.change_ctrl) * stepper.wheel_radius  # one per physics step
    np.testing.assert_allclose(sent, np.outer(np.arange(1, n + 1) / n, [1.0, 1.2]), rtol=1e-12)
    with pytest.raises(ValueError, match="hold must be one of"):
        Stepper(VehicleParams.paper(), hold="cubic")


def test_a_ramped_hold_starts_from_the_last_command_not_from_rest() -> None:
    """A second period, (1, 1.2) -> (0.5, 1.5) m/s: its ramp starts from the first period's
    command (a ramp from zero would brake both wheels to rest and jump back each period), one
    command per physics step, the last the target (rtol 1e-12: the division by r and back)."""
    stepper = Stepper(VehicleParams.paper(), hold="ramp")
    stepper.reset()
    stepper.step(1.0, 1.2)
    n = stepper.control_steps
    obs = stepper.step(0.5, 1.5)
    assert np.array_equal(obs.command, [0.5, 1.5])
    sent = np.array(stepper._loop.change_ctrl)[-n:] * stepper.wheel_radius
    expected = np.array([1.0, 1.2]) + np.outer(np.arange(1, n + 1) / n, [-0.5, 0.3])
    np.testing.assert_allclose(sent, expected, rtol=1e-12)


def test_a_period_that_could_turn_pi_is_refused(vehicle):
    """The heading is followed between observations: the paper car's fastest spin (10.5 m/s
    over L = 1.8 m, 5.83 rad/s) turns pi in 0.539 s."""
    with pytest.raises(ValueError, match="use less than 0.539 s"):
        Stepper(vehicle=vehicle, control_period=0.6)
    Stepper(vehicle=vehicle, control_period=0.5)


def test_a_fault_ends_the_episode(slide_loop):
    """A light robot commanded a full-range spin jump bounces off the floor: the lift check
    fires, ``fault`` holds it, and the next step refuses to run on."""
    stepper = Stepper(VehicleParams.indoor(), max_wheel_lift=1e-4)  # 0.1 mm: any bounce
    stepper.reset()
    limit = stepper.max_wheel_speed
    for _ in range(200):
        stepper.step(-limit, limit)
        if stepper.fault is not None:
            break
    assert stepper.fault is not None and "left the ground" in str(stepper.fault)
    # Reported in the period it happened, not a check block (50 samples, 1 s) later.
    assert stepper.time - stepper.control_period <= stepper.fault.time <= stepper.time
    with pytest.raises(ValueError, match="ended on a fault"):
        stepper.step(0.0, 0.0)
    stepper.reset()
    assert stepper.fault is None


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda s: s.step(math.nan, 0.0), "V_L"),
        (lambda s: s.step(0.0, 11.0), r"V_R = 11 m/s is beyond the wheel servo range"),
        (lambda s: s.step_twist(math.inf, 0.0), r"\bv must be finite"),
        (lambda s: s.step("1", 0.0), "V_L"),
        (lambda s: s.reset((0.0, 0.0)), "pose must be 3 numbers"),
        (lambda s: s.reset(speeds=(0.0, math.nan)), r"speeds\[1\]"),
    ],
)
def test_bad_commands_are_value_errors(vehicle, call, match):
    stepper = Stepper(vehicle=vehicle)
    stepper.reset()
    with pytest.raises(ValueError, match=match):
        call(stepper)


def test_bad_construction_and_order(vehicle):
    with pytest.raises(ValueError, match="control_period must be a whole number"):
        Stepper(vehicle=vehicle, control_period=0.003)
    with pytest.raises(ValueError, match="call reset"):
        Stepper(vehicle=vehicle).step(0.0, 0.0)


def readme_block(marker: str) -> str:
    """The README's ``marker`` example, as a user would paste it."""
    import pathlib
    import re

    readme = (pathlib.Path(__file__).parents[1] / "README.md").read_text(encoding="utf-8")
    return re.search(rf"<!-- {marker} -->\n```python\n(.*?)```", readme, re.S).group(1)


def test_the_readme_stepper_example_circles_at_r():
    """250 periods of (0.1 m/s, 0.5 rad/s) on the indoor robot: P circles at R = v / omega =
    0.2 m (eq. 15). Fitted after the first second: radius 0.19999926 m measured (3.7e-6
    relative), bound 3e-5 (8x; the plain servo, feedforward off, gives 0.19980 m, 1e-3: the old
    bound of 0.1% passed it); the ramped start shifts the centre by 1.1 mm from (0, 0.2),
    bound 3 mm. (Held as jumps, the first command bounced the robot 7.7 mm
    off the floor and it landed sliding: 19 mm.)"""
    from twowheel_mj.physics.analysis import fit_circle

    namespace: dict = {}
    exec(compile(readme_block("stepper-example"), "README.md", "exec"), namespace)
    obs, trajectory = namespace["obs"], namespace["trajectory"]
    assert obs.time == pytest.approx(5.0 - 0.002)
    circle = fit_circle(trajectory.pose[50:, :2])
    assert circle.radius == pytest.approx(0.2, rel=3e-5)
    assert np.hypot(circle.center[0], circle.center[1] - 0.2) < 3e-3
