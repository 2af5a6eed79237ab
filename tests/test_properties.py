"""Property-based tests (hypothesis): any wheel speeds and durations either run to a finite state
or are refused up front with a ValueError; the kinematics' identities hold everywhere."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import classify
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics.servo import steady_torques
from twowheel_mj.physics.sim import SimulationError, simulate
from twowheel_mj.physics.vehicle import Vehicle

speeds = st.floats(min_value=-12.0, max_value=12.0, allow_nan=False)  # servo limit: 10.5 m/s
durations = st.floats(min_value=0.0, max_value=3.0, allow_nan=False)


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle.build()


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(v_left=speeds, v_right=speeds, duration=durations)
def test_simulate_completes_finite_or_refuses_up_front(vehicle, v_left, v_right, duration):
    program = Program((Segment(v_left, v_right, duration),), half_width=1.8)
    limit = vehicle.geometry.max_wheel_speed * vehicle.geometry.wheel_radius
    if max(abs(v_left), abs(v_right)) > limit * (1 + 1e-12):
        with pytest.raises(ValueError, match="beyond the wheel servo range"):
            simulate(program, vehicle=vehicle)
        return
    need = max(abs(t) for t in steady_torques(vehicle.params, v_left, v_right))
    if need > vehicle.params.servo_torque_limit:
        with pytest.raises(ValueError, match="beyond the servo limit"):
            simulate(program, vehicle=vehicle)
        return
    # The CoM sits com_offset behind P, so it circles the centre at sqrt(R^2 + d^2): its
    # acceleration sqrt((V_P omega)^2 + (omega^2 d)^2) is what the tyres must hold.
    com_accel = kinematics.com_acceleration(v_left, v_right, 1.8, vehicle.geometry.com_offset)
    gentle = com_accel < 0.5 * vehicle.geometry.lateral_accel_limit
    try:
        trajectory = simulate(program, vehicle=vehicle, profile="step")  # its timing below
    except SimulationError as error:
        # Physics may legitimately stop a violent run (a tip, a flip), saying
        # when and where; a gentle one (no-slip regime, half the friction limit) must finish.
        assert not gentle, str(error)
        assert error.time >= 0 and error.segment == 0
        return
    for field in ("pose", "com", "wheel_speed", "normal_force", "lift"):
        assert np.all(np.isfinite(getattr(trajectory, field))), field
    # the last sample holds the state one step before the end (sensors precede integration)
    steps = round(duration / trajectory.timestep)
    assert trajectory.t[-1] == pytest.approx(max(steps - 1, 0) * trajectory.timestep)


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(duration=st.floats(min_value=1e6, max_value=1e300), speed=st.floats(-5.0, 5.0))
def test_absurd_durations_are_refused_before_running(vehicle, duration, speed):
    # The recording of such a drive would not fit in memory: the plan refuses it up front,
    # naming the longest duration that fits.
    program = Program((Segment(speed, speed, duration),), half_width=1.8)
    with pytest.raises(ValueError, match=r"duration .* the longest run is .* s; shorten it"):
        simulate(program, vehicle=vehicle)


finite = st.floats(min_value=-50, max_value=50, allow_nan=False)


@given(v_left=finite, v_right=finite, t=st.floats(min_value=0, max_value=100))
def test_closed_form_stays_on_its_circle(v_left, v_right, t):
    pose = kinematics.pose_at([0.0, 0.0, 0.0], v_left, v_right, 1.8, t)
    assert np.all(np.isfinite(pose))
    radius = kinematics.turning_radius(v_left, v_right, 1.8)
    if math.isfinite(radius) and abs(radius) < 1e6:
        centre = kinematics.circle_center([0.0, 0.0, 0.0], v_left, v_right, 1.8)
        # distance from the centre stays |R| (to rounding of coordinates of size ~|R| + V t)
        scale = abs(radius) + abs(v_left) + abs(v_right)
        assert np.linalg.norm(pose[:2] - centre) == pytest.approx(abs(radius), abs=1e-9 * scale)


@given(v_left=finite, v_right=finite)
def test_classification_is_total_and_matches_signs(v_left, v_right):
    motion = classify(v_left, v_right)
    assert 1 <= motion.value <= 9
    # Mirror symmetry: swapping the wheels mirrors left and right turns (I <-> III, VII <-> IX),
    # spins (IV <-> VI), and keeps straights and halt.
    mirror = {1: 3, 3: 1, 4: 6, 6: 4, 7: 9, 9: 7, 2: 2, 5: 5, 8: 8}
    assert classify(v_right, v_left).value == mirror[motion.value]
