"""UMBmark and the least-squares fit: formulas against an exact square, then physics."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twowheel_mj.cli import main
from twowheel_mj.control import calibration
from twowheel_mj.control.odometry import OdometryParams
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.vehicle import Vehicle

R, L, SIDE = 0.35, 1.8, 4.0


def _square_error(direction: int, alpha: float, beta: float) -> np.ndarray:
    """End position of the exact square (start at the origin heading +x) whose 90 deg turns are
    really 90 deg - alpha and whose legs are arcs turning by beta: the eps of Borenstein & Feng."""
    x = y = theta = 0.0
    for _ in range(4):
        radius = SIDE / beta
        x += radius * (math.sin(theta + beta) - math.sin(theta))
        y -= radius * (math.cos(theta + beta) - math.cos(theta))
        theta += beta + direction * (math.pi / 2 - alpha)
    return np.array([x, y])


@pytest.mark.parametrize(("alpha", "beta"), [(0.02, 0.005), (-0.03, 0.01), (0.045, -0.011)])
def test_formulas_recover_planted_alpha_beta(alpha: float, beta: float) -> None:
    correction = calibration.umbmark_correction(
        _square_error(-1, alpha, beta), _square_error(1, alpha, beta), side=SIDE, half_width=L
    )
    # First-order formulas: the neglected terms are of relative size ~|alpha| + |beta| (3.4%
    # measured on beta at alpha = 0.045 rad). 5% covers these cases, all up to 0.045 rad.
    assert correction.alpha == pytest.approx(alpha, rel=0.05)
    assert correction.beta == pytest.approx(beta, rel=0.05)
    # E_d from R = (s/2)/sin(beta/2): a right wheel that travels more curves the legs left.
    radius = (SIDE / 2) / math.sin(correction.beta / 2)
    assert correction.e_d == pytest.approx((radius + L) / (radius - L), rel=1e-12)
    assert correction.c_right / correction.c_left == pytest.approx(correction.e_d, rel=1e-12)
    assert 0.5 * (correction.c_left + correction.c_right) == pytest.approx(1.0, rel=1e-12)


def test_no_error_gives_unit_factors() -> None:
    correction = calibration.umbmark_correction((0, 0), (0, 0), side=SIDE, half_width=L)
    assert (correction.e_d, correction.e_b, correction.radius) == (1.0, 1.0, math.inf)


def test_correction_refuses_huge_errors() -> None:
    with pytest.raises(ValueError, match="too large for a first-order correction"):
        calibration.umbmark_correction((-30, 0), (-30, 0), side=SIDE, half_width=L)


@pytest.fixture(scope="module")
def planted():
    """The CLI's default vehicle: r_L = 0.995 r, r_R = 1.005 r; the robot believes L 3% short."""
    params = VehicleParams(left_wheel_radius_scale=0.995, right_wheel_radius_scale=1.005)
    vehicle = Vehicle.build(params)
    believed = OdometryParams.nominal(R, 0.97 * L)
    return vehicle, believed, calibration.run_umbmark(vehicle, believed)


def test_umbmark_recovers_planted_errors(planted) -> None:
    vehicle, believed, before = planted
    g = vehicle.geometry
    correction = calibration.umbmark_correction(
        before.centroid_cw, before.centroid_ccw, side=before.side, half_width=believed.half_width
    )
    planted_e_d = g.right_wheel_radius / g.left_wheel_radius  # 1.01005
    planted_e_b = L / believed.half_width  # 1.03093
    # Measured: E_d - 1 = 0.01000 (0.5% short of 0.01005), E_b - 1 = 0.0317 (2.3% over 0.0309):
    # the squares are driven with ramps that stop on each odometry target, so the switches
    # leave little slip for UMBmark to fold into alpha and beta. E_d within 1% (2x measured),
    # E_b within 10% (4x).
    assert correction.e_d - 1 == pytest.approx(planted_e_d - 1, rel=0.01)
    assert correction.e_b - 1 == pytest.approx(planted_e_b - 1, rel=0.10)
    refined = calibration.umbmark_correction(
        before.centroid_cw, before.centroid_ccw, side=before.side,
        half_width=believed.half_width * correction.e_b,
    )  # fmt: skip
    # B&F's E_d = (R + b/2)/(R - b/2) takes the wheelbase b it is given, and E_d - 1 ~ b/R
    # scales with it: with the corrected E_b b it grows by E_b (measured 1.032 vs 1.0317).
    assert (refined.e_d - 1) / (correction.e_d - 1) == pytest.approx(correction.e_b, rel=0.01)
    after = calibration.run_umbmark(vehicle, calibration.apply_correction(believed, correction))
    # E_max measured 0.677 m before, 0.013 m after: demand at least a 20x shrink.
    assert after.e_max < before.e_max / 20


def test_least_squares_fit_recovers_geometry(planted) -> None:
    vehicle, believed, before = planted
    g = vehicle.geometry
    fitted = calibration.fit_odometry(before.trajectories, believed)
    # Measured: radii within 0.015%, L within 0.003% of the built values. Tolerance 0.1%:
    # the no-slip runs still creep in the switches (see above).
    assert fitted.left_wheel_radius == pytest.approx(g.left_wheel_radius, rel=1e-3)
    assert fitted.right_wheel_radius == pytest.approx(g.right_wheel_radius, rel=1e-3)
    assert fitted.half_width == pytest.approx(g.half_width, rel=1e-3)
    multipliers = fitted.ros_multipliers(R, L)
    assert multipliers["left_wheel_radius_multiplier"] == pytest.approx(0.995, abs=1e-3)
    assert multipliers["right_wheel_radius_multiplier"] == pytest.approx(1.005, abs=1e-3)


def test_fit_needs_runs() -> None:
    with pytest.raises(ValueError, match="trajectories must be a non-empty list"):
        calibration.fit_odometry([], OdometryParams.nominal(R, L))


def test_square_program_turns_the_right_way() -> None:
    ccw = calibration.square_program("ccw", half_width=L)
    np.testing.assert_allclose(ccw.waypoints()[-1], [0.0, 0.0, 2 * math.pi], atol=1e-12)
    cw = calibration.square_program("cw", half_width=L)
    np.testing.assert_allclose(cw.waypoints()[2], [SIDE, 0.0, -math.pi / 2], atol=1e-12)
    with pytest.raises(ValueError, match="direction must be one of 'cw', 'ccw'"):
        calibration.square_program("left", half_width=L)


@pytest.mark.parametrize(("options", "match"), [
    ({"track_belief": 0.0}, "track_belief"),
    ({"track_belief": math.nan}, "track_belief"),
    ({"side": -4.0}, "side"),
])  # fmt: skip
def test_calibrate_refuses_bad_options_before_driving(planted, options, match) -> None:
    with pytest.raises(ValueError, match=match):
        calibration.calibrate(planted[0], **options)


def test_calibrate_cli(capsys) -> None:
    assert main(["calibrate", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["umbmark"]["after_e_max"] < result["umbmark"]["before"]["e_max"] / 20
    assert main(["calibrate", "--left-scale", "3"]) == 2
    err = capsys.readouterr().err
    assert "left_wheel_radius_scale must be" in err and err.count("\n") == 1
