"""The reference tracker: the law's arithmetic, the path metric, a slip run, bad inputs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from twowheel_mj.analytic.profiles import profile_program
from twowheel_mj.analytic.programs import bowtie, stadium
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.control.tracker import (
    Gains,
    body_error,
    clamp_to_servos,
    kanayama_command,
    path_deviation,
    track,
)
from twowheel_mj.physics import analysis
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle

L = 1.8
GAINS = Gains(k_x=2.0, k_y=3.0, k_theta=4.0, k_heading=0.5)


# The law ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("pose", "reference", "expected"),
    [
        ((0.0, 0.0, 0.0), (1.0, 2.0, 0.3), (1.0, 2.0, 0.3)),  # body frame = world frame
        ((0.0, 0.0, math.pi / 2), (0.0, 1.0, math.pi / 2), (1.0, 0.0, 0.0)),  # ahead
        ((0.0, 0.0, math.pi / 2), (-1.0, 0.0, math.pi / 2), (0.0, 1.0, 0.0)),  # to the left
        ((1.0, 1.0, math.pi), (2.0, 1.0, math.pi - 0.1), (-1.0, 0.0, -0.1)),  # behind, CW
    ],
)
def test_body_error_is_the_reference_seen_from_the_vehicle(pose, reference, expected) -> None:
    assert body_error(pose, reference) == pytest.approx(expected, abs=1e-12)


def test_forward_command_is_kanayamas_law() -> None:
    # v = v_r cos e_theta + K_x e_x; omega = omega_r + v_r (K_y e_y + K_theta sin e_theta)
    v, omega = kanayama_command((0.1, 0.2, 0.3), 1.5, 0.2, GAINS)
    assert v == pytest.approx(1.5 * math.cos(0.3) + 2.0 * 0.1, abs=1e-12)
    assert omega == pytest.approx(0.2 + 1.5 * (3.0 * 0.2 + 4.0 * math.sin(0.3)), abs=1e-12)


def test_reverse_command_keeps_the_heading_term_damping() -> None:
    # Reversing, the K_y term keeps v_r's sign (e_y' = v_r e_theta) and the heading term takes
    # |v_r|: with v_r K_theta the lateral loop would be anti-damped.
    v, omega = kanayama_command((0.1, 0.2, 0.3), -1.5, 0.2, GAINS)
    assert v == pytest.approx(-1.5 * math.cos(0.3) + 2.0 * 0.1, abs=1e-12)
    assert omega == pytest.approx(0.2 - 1.5 * 3.0 * 0.2 + 1.5 * 4.0 * math.sin(0.3), abs=1e-12)


def test_spin_command_corrects_heading_with_the_floor_gain() -> None:
    # v_r = 0: Kanayama's heading term vanishes; the floor K_h keeps it, K_x holds the spot.
    v, omega = kanayama_command((0.1, 0.2, 0.3), 0.0, -0.5, GAINS)
    assert v == pytest.approx(2.0 * 0.1, abs=1e-12)
    assert omega == pytest.approx(-0.5 + 0.5 * math.sin(0.3), abs=1e-12)


def test_linearised_reverse_tracking_decays() -> None:
    # The law's closed loop, integrated in the error coordinates (Kanayama's eq. for p_e'):
    # e_x' = omega e_y - v + v_r cos e_theta, e_y' = -omega e_x + v_r sin e_theta,
    # e_theta' = omega_r - omega. Reversing along a straight, a 0.1 m lateral offset must decay
    # (it grows with Kanayama's own v_r K_theta heading term).
    gains = Gains.critically_damped(1.0)
    error = np.array([0.0, 0.1, 0.0])
    dt, v_ref, omega_ref = 1e-3, -1.0, 0.0
    for _ in range(int(10.0 / dt)):
        v, omega = kanayama_command(tuple(error), v_ref, omega_ref, gains)
        e_x, e_y, e_theta = error
        error = error + dt * np.array([
            omega * e_y - v + v_ref * math.cos(e_theta),
            -omega * e_x + v_ref * math.sin(e_theta),
            omega_ref - omega,
        ])  # fmt: skip
    # critically damped at |v_r| / ell = 1 1/s: (1 + t) e^-t at t = 10 s is 5e-4 of the start
    assert np.all(np.abs(error) < 1e-3 * 0.1)


def test_clamp_scales_both_wheels_into_the_servo_range() -> None:
    assert clamp_to_servos(12.0, 6.0, 10.5) == pytest.approx((10.5, 5.25, True))
    assert clamp_to_servos(-3.0, 11.0, 5.5) == pytest.approx((-1.5, 5.5, True))
    assert clamp_to_servos(-12.0, 6.0, 10.5) == pytest.approx((-10.5, 5.25, True))
    assert clamp_to_servos(-3.0, 2.0, 10.5) == (-3.0, 2.0, False)


def test_critically_damped_gains() -> None:
    gains = Gains.critically_damped(0.5, k_x=3.0)
    assert (gains.k_x, gains.k_y, gains.k_theta, gains.k_heading) == pytest.approx(
        (3.0, 4.0, 4.0, 2.0)
    )
    assert gains.k_theta == pytest.approx(2.0 * math.sqrt(gains.k_y))  # Kanayama's choice


# The path metric ----------------------------------------------------------------------------


def test_path_deviation_against_hand_geometry() -> None:
    # An arc alone: R = -5.4 (CW) through 180 deg from (0, 0) heading 0: centre (0, -5.4), the
    # right half of the circle, ends at (0, -10.8); then a spin in place there.
    arc = Program(
        (Segment.arc(-5.4, math.pi, speed=1.5, half_width=L), Segment.spin(1.0, half_width=L)),
        half_width=L,
    )
    cases = [
        ((5.4 + 0.1, -5.4), 0.1),  # just outside the arc, abeam its middle
        ((3.0, -5.4), 2.4),  # inside the circle, on the arc's side
        ((0.0, -5.4), 5.4),  # the centre: every point of the arc is R away
        ((-2.0, -5.4), math.hypot(2.0, 5.4)),  # the half it does not sweep: nearest is an end
        ((-1.0, -10.8), 1.0),  # behind the end, where the spin stays
    ]
    for point, expected in cases:
        assert path_deviation(np.array([point]), arc) == pytest.approx(expected, abs=1e-12)
    straight = Program((Segment.straight(5.0),), half_width=L)
    for point, expected in [((2.0, 0.3), 0.3), ((-1.0, 0.0), 1.0), ((6.0, -1.0), math.sqrt(2))]:
        assert path_deviation(np.array([point]), straight) == pytest.approx(expected, abs=1e-12)


def test_path_deviation_is_the_worst_point() -> None:
    program = Program((Segment.straight(5.0),), half_width=L)
    points = np.array([[1.0, 0.01], [2.0, -0.05], [3.0, 0.02]])
    assert path_deviation(points, program) == pytest.approx(0.05, abs=1e-12)


# Physics ------------------------------------------------------------------------------------

SHORT = Program(  # a straight, a quarter of the stadium's arc, a halt: 10.7 s
    (
        Segment.straight(2.0),
        Segment.arc(-5.4, math.pi / 2, speed=1.5, half_width=L),
        Segment.halt(0.5),
    ),
    half_width=L,
)


@pytest.fixture(scope="module")
def slippery() -> Vehicle:
    return Vehicle.build(dataclasses.replace(VehicleParams.paper(), friction=0.3))


def test_tracker_beats_open_loop_under_slip(slippery) -> None:
    # mu = 0.3 with ramps of 2.5 m/s^2 (0.3 allows a derived 1.11): the wheels slide in the
    # ramps and open loop ends 132 mm off the plan (measured). At the dry floor's 1.78 m/s^2
    # the slides are brief and their outcome swings (3.8 to 9.5 mm for a 0.2% change of the
    # ramp), too close to the 5 mm this test needs. Both runs are measured against the
    # planned path (exact lines and arcs), not against each other's physics.
    accel = 2.5
    open_loop = simulate(SHORT, vehicle=slippery, max_accel=accel)
    run = track(SHORT, vehicle=slippery, pose_source="truth", max_accel=accel)
    assert run.fault is None
    open_closure = analysis.closure_error(open_loop, SHORT)
    open_deviation = path_deviation(open_loop.pose[:, :2], SHORT)
    # Open loop must actually slip here, or the comparison proves nothing: > 5 mm off.
    assert open_closure > 5e-3
    # The tracker, fed the true pose, must end within a fifth of open loop's closure error and
    # stay closer to the path (measured 6.1 mm and 16 mm against 132 and 57); a fifth leaves
    # room for the slip during the last ramp, which the 0.5 s time constant K_x = 2 1/s
    # corrects only in part before the halt ends.
    assert run.closure_error < 0.2 * open_closure
    assert run.path_deviation < open_deviation
    # The metrics the run reports are those of its trajectory.
    assert run.closure_error == pytest.approx(analysis.closure_error(run.trajectory, SHORT))
    assert run.trajectory.odometry is not None
    assert len(run.trajectory.odometry) == len(run.trajectory)


def test_a_ramped_hold_keeps_the_bowtie_corners_under_slip(slippery) -> None:
    """At a 20 ms period, holding each command as a jump slips the wheels on mu = 0.3 (ramps
    planned for mu = 1) and overshoots the bow-tie's corners: measured 9.6 mm off the path.
    Ramping each command over its period measured 6.4 mm: the wheels still slide in the
    ramps (planned for three times the grip), now on the floor under Coulomb friction where
    the former soft contact's hop had let the tracker pull them back (1.79 mm). Bound: the
    ramp within 0.8 of the jumps (measured 0.66: a planted ramp that still jumps is 1.0)."""
    accel = VehicleParams.paper().accel_limit
    runs = {
        hold: track(bowtie(), vehicle=slippery, control_period=0.02, max_accel=accel, hold=hold)
        for hold in ("step", "ramp")
    }
    assert runs["ramp"].path_deviation < 0.8 * runs["step"].path_deviation
    # Closure measured 0.11 mm (jumps 0.16): the tracker still closes the loop, 2e-4 m.
    assert runs["ramp"].closure_error < 2e-4


def test_tracker_converges_reversing_from_an_offset_start() -> None:
    # A 5 m straight driven backwards, started 5 cm to the side of it. Linearised, the lateral
    # error is critically damped over the travelled distance s: e_y = e_0 (1 + s/ell) e^(-s/ell)
    # with ell = L / 2 = 0.9 m, 0.025 e_0 after 5 m. Bound: a tenth of the offset, leaving room
    # for the ramps, where the speed and so the lateral gain are low.
    program = Program((Segment.straight(5.0, speed=-1.0), Segment.halt(0.5)), half_width=L)
    offset = 0.05
    run = track(program, VehicleParams.paper(), start_pose=(0.0, offset, 0.0))
    assert run.fault is None
    final = run.trajectory.pose[-1]
    # It reversed the whole way: the along-track end measured 0.16 mm past -5 m, bound the
    # same tenth of the offset (the lateral end measured 1.3 mm).
    assert final[0] == pytest.approx(-5.0, abs=0.1 * offset)
    assert abs(final[1]) < 0.1 * offset
    # The start is the worst point: measured 5 cm + 1.3e-9 m; 2% allows the first period's
    # motion, before the law has turned the vehicle back, to add at most 1 mm.
    assert run.path_deviation == pytest.approx(offset, rel=0.02)


# Bad inputs ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["k_x", "k_y", "k_theta", "k_heading"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "2"])
def test_bad_gains_are_named(name, value) -> None:
    fields = {"k_x": 1.0, "k_y": 1.0, "k_theta": 2.0, "k_heading": 1.0, name: value}
    with pytest.raises(ValueError, match=f"^{name} must be a finite number > 0"):
        Gains(**fields)


@pytest.mark.parametrize("value", [0.0, -0.5, math.nan])
def test_bad_settle_length_is_named(value) -> None:
    with pytest.raises(ValueError, match="^settle_length must be"):
        Gains.critically_damped(value)


def test_bad_track_arguments_are_named() -> None:
    vehicle = Vehicle.build()
    program = Program((Segment.straight(0.1),), half_width=L)
    with pytest.raises(ValueError, match="pose_source must be one of 'truth', 'odometry'"):
        track(program, vehicle=vehicle, pose_source="gps")
    with pytest.raises(ValueError, match="control_period"):
        track(program, vehicle=vehicle, control_period=math.nan)
    with pytest.raises(ValueError, match="gains must be a Gains"):
        track(program, vehicle=vehicle, gains=(1.0, 1.0, 2.0, 1.0))
    with pytest.raises(ValueError, match="max_accel"):
        track(program, vehicle=vehicle, max_accel=-1.0)
    with pytest.raises(ValueError, match="planned for half_width"):
        track(stadium(half_width=1.0), vehicle=vehicle)
    with pytest.raises(ValueError, match=r"pose\[1\] must be a finite number"):
        track(program, vehicle=vehicle, start_pose=(0.0, math.nan, 0.0))
    with pytest.raises(ValueError, match="profile must be a ramp CommandProfile"):
        track(program, vehicle=vehicle, profile=profile_program(program, profile="step"))
