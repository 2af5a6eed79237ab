"""The nine motion types (Table 1), their boundaries, and the paper's summary items (i)-(viii)."""

import math

import numpy as np
import pytest

from twowheel_mj.analytic import kinematics as kin
from twowheel_mj.analytic.motion import (
    DEFAULT_TOL,
    MotionType,
    classified_radius,
    classify,
    classify_array,
)

L = 1.8

CASES = [
    # (V_L, V_R, type)
    (0.0, 5.0, MotionType.I),
    (2.0, 2.0, MotionType.II),
    (7.5, 5.0, MotionType.III),
    (-5.0, 5.0, MotionType.IV),
    (0.0, 0.0, MotionType.V),
    (5.0, -5.0, MotionType.VI),
    (0.0, -5.0, MotionType.VII),
    (-5.0, -5.0, MotionType.VIII),
    (-7.5, 5.0, MotionType.IX),
]


@pytest.mark.parametrize(("v_left", "v_right", "expected"), CASES)
def test_each_type(v_left, v_right, expected):
    assert classify(v_left, v_right) is expected
    assert int(classify_array(v_left, v_right)) == expected.value


def test_descriptions_follow_table_1():
    assert MotionType.I.description == "turn left forward"
    assert MotionType.V.description == "halt"
    assert MotionType.IX.description == "turn right backward"
    assert str(MotionType.IV) == "Type IV (counterclockwise self-spin)"


def test_table_columns_follow_the_centre_of_rotation():
    # Left column (I, VII) has R > 0, right column (III, IX) R < 0: the centre's side.
    for v_left, v_right, expected in CASES:
        radius = kin.turning_radius(v_left, v_right, L)
        if expected in (MotionType.I, MotionType.VII):
            assert radius > 0
        if expected in (MotionType.III, MotionType.IX):
            assert radius < 0


def test_boundaries_use_the_tolerance():
    # 0.1 + 0.2 != 0.3 in floating point: the tolerance absorbs it.
    assert classify(0.1 + 0.2, 0.3) is MotionType.II
    assert classify(-(0.1 + 0.2), 0.3) is MotionType.IV
    assert classify(DEFAULT_TOL / 2, -DEFAULT_TOL / 2) is MotionType.V
    # Just outside the tolerance it is a (very wide) turn.
    assert classify(1.0, 1.0 + 10 * DEFAULT_TOL) is MotionType.I
    assert classify(1.0, 1.0 - 10 * DEFAULT_TOL) is MotionType.III
    # A wider tolerance moves the boundary.
    assert classify(1.0, 1.01, tol=0.1) is MotionType.II
    # Pivots on a stopped wheel are turns, not spins (docs/paper_notes.md #2).
    assert classify(0.0, 1.0) is MotionType.I
    assert classify(1.0, 0.0) is MotionType.III
    assert classify(-1.0, 0.0) is MotionType.IX


# Probes just inside (0.9x) and just outside (1.1x) each boundary's tolerance: a tolerance that
# grew or shrank by more than 10% moves one of them across. Speeds are near 0.5 m/s, where a
# sum or difference rounds by ~1e-16 m/s: 1e-7 of the 0.1 tol between probe and boundary.
BOUNDARY_PROBES = [
    # (V_L, V_R as offsets in units of tol, expected): straight |V_R - V_L| <= tol
    ((0.5, 0.0), (0.5, 0.9), MotionType.II),
    ((0.5, 0.0), (0.5, 1.1), MotionType.I),
    ((0.5, 0.0), (0.5, -1.1), MotionType.III),
    ((-0.5, 0.0), (-0.5, -0.9), MotionType.VIII),
    ((-0.5, 0.0), (-0.5, 1.1), MotionType.IX),  # backward, omega > 0: centre on the right
    # spin |V_R + V_L| <= tol
    ((-0.5, 0.0), (0.5, 0.9), MotionType.IV),
    ((-0.5, 0.0), (0.5, 1.1), MotionType.I),
    ((0.5, 0.0), (-0.5, -0.9), MotionType.VI),
    ((0.5, 0.0), (-0.5, -1.1), MotionType.VII),  # backward, omega < 0: centre on the left
    # halt: both within tol
    ((0.0, 0.45), (0.0, 0.45), MotionType.V),  # V_R + V_L = 0.9 tol
    ((0.0, 0.55), (0.0, 0.55), MotionType.II),  # V_R + V_L = 1.1 tol: creeping forward
    ((0.0, 0.45), (0.0, -0.45), MotionType.V),  # V_R - V_L = -0.9 tol
    ((0.0, 0.55), (0.0, -0.55), MotionType.VI),  # V_R - V_L = -1.1 tol: creeping CW spin
]


@pytest.mark.parametrize("tol", [DEFAULT_TOL, 0.1])
@pytest.mark.parametrize(("left", "right", "expected"), BOUNDARY_PROBES)
def test_each_boundary_sits_at_its_tolerance(tol, left, right, expected):
    v_left, v_right = left[0] + left[1] * tol, right[0] + right[1] * tol
    kwargs = {} if tol == DEFAULT_TOL else {"tol": tol}
    assert classify(v_left, v_right, **kwargs) is expected
    assert int(classify_array(np.array([v_left]), np.array([v_right]), **kwargs)[0]) == expected


def test_classify_array_covers_the_plane():
    vr, vl = np.meshgrid(np.linspace(-5, 5, 41), np.linspace(-5, 5, 41))
    codes = classify_array(vl, vr)
    assert set(np.unique(codes)) == set(range(1, 10))


def _motion_from_heading_pi_2(v_left, v_right, t_end=30.0):
    t = np.linspace(0, t_end, 3001)
    return kin.pose_at([0.0, 0.0, np.pi / 2], v_left, v_right, L, t)


def _winding(poses):
    """Sign of the area swept around the path's own centroid: > 0 counterclockwise."""
    xy = poses[:, :2] - poses[:, :2].mean(axis=0)
    return np.sign(np.sum(xy[:-1, 0] * xy[1:, 1] - xy[1:, 0] * xy[:-1, 1]))


@pytest.mark.parametrize(
    ("item", "v_left", "v_right", "half_plane", "winding"),
    [
        ("(i) |V_R| < -V_L", -7.5, 5.0, +1, +1),  # CCW, right half plane (Fig. 8a)
        ("(i) |V_R| < -V_L", -7.5, -5.0, +1, +1),  # Fig. 8b
        ("(ii) |V_R| < V_L", 7.5, 5.0, +1, -1),  # CW, right half plane (Fig. 9a)
        ("(ii) |V_R| < V_L", 7.5, -5.0, +1, -1),  # Fig. 9b
        ("(iii) V_R > |V_L|", 0.0, 5.0, -1, +1),  # CCW, left half plane (Fig. 10a)
        ("(iv) -V_R > |V_L|", 0.0, -5.0, -1, -1),  # CW, left half plane (Fig. 10b)
    ],
)
def test_summary_items_i_to_iv(item, v_left, v_right, half_plane, winding):
    poses = _motion_from_heading_pi_2(v_left, v_right)
    x = poses[:, 0]
    # whole circle on one side of the y axis (touching it at the start, x = 0)
    assert np.all(half_plane * x >= -1e-9), item
    assert np.max(half_plane * x) > 0.1, item
    assert _winding(poses) == winding, item


@pytest.mark.parametrize(("v_left", "v_right", "sign"), [(-5.0, 5.0, +1), (5.0, -5.0, -1)])
def test_summary_items_v_vi_spin_at_origin(v_left, v_right, sign):
    poses = _motion_from_heading_pi_2(v_left, v_right, t_end=5.0)
    np.testing.assert_allclose(poses[:, :2], 0.0, atol=1e-12)  # P stays at the origin
    assert np.all(sign * np.diff(poses[:, 2]) > 0)  # (v) CCW, (vi) CW


@pytest.mark.parametrize(("speed", "sign"), [(5.0, +1), (-5.0, -1)])
def test_summary_items_vii_viii_straight_along_y(speed, sign):
    poses = _motion_from_heading_pi_2(speed, speed, t_end=4.0)
    np.testing.assert_allclose(poses[:, 0], 0.0, atol=1e-12)
    assert sign * poses[-1, 1] == pytest.approx(20.0)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((np.nan, 1.0), {}, "v_left must be finite"),
        ((1.0, np.inf), {}, "v_right must be finite"),
        ((1.0, 1.0), {"tol": -1.0}, "tol must be a finite number >= 0"),
        (([1.0, 2.0], 1.0), {}, "v_left must be a single number"),
        (("a", 1.0), {}, "v_left must be a number"),
    ],
)
def test_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        classify(*args, **kwargs)


@pytest.mark.parametrize(
    ("v_left", "v_right", "radius"),
    [
        (1.0, 1.0 + 1e-10, math.inf),  # typed II (straight): R = 3.6e10 m from the bare formula
        (0.30000000000000004, 0.3, math.inf),  # 0.1 + 0.2: R = -1.9e16 m from the formula
        (-1.0, -1.0 - 1e-10, -math.inf),  # VIII
        (-1.0, 1.0 + 1e-10, 0.0),  # a spin
        (1e-10, -2e-10, math.nan),  # a halt
        (2.0, 1.0, -5.4),  # off every boundary: the closed form
    ],
)
def test_the_reported_radius_agrees_with_the_type(v_left, v_right, radius):
    value = classified_radius(v_left, v_right, 1.8)
    assert value == pytest.approx(radius, rel=1e-12) or (math.isnan(value) and math.isnan(radius))
