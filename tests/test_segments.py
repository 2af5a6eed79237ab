"""Segments from geometric intent, programs' exact waypoints, and the paper's two examples."""

import json
import math

import numpy as np
import pytest

from twowheel_mj.analytic.motion import MotionType
from twowheel_mj.analytic.programs import (
    bowtie,
    load_program,
    program_from_dict,
    program_to_dict,
    stadium,
)
from twowheel_mj.analytic.segments import Program, Segment

L = 1.8


def test_constructors_give_the_intended_geometry():
    straight = Segment.straight(10.0, speed=2.0)
    assert (straight.v_left, straight.v_right, straight.duration) == (2.0, 2.0, 5.0)
    back = Segment.straight(3.0, speed=-1.5)
    assert back.motion_type is MotionType.VIII and back.duration == 2.0
    arc = Segment.arc(-5.4, math.pi, speed=1.5, half_width=L)
    assert arc.v_left == pytest.approx(2.0) and arc.v_right == pytest.approx(1.0)
    assert arc.duration == pytest.approx(3.6 * math.pi)
    spin = Segment.spin(-3 * math.pi / 4, wheel_speed=1.0, half_width=L)
    assert (spin.v_left, spin.v_right) == (1.0, -1.0) and spin.motion_type is MotionType.VI
    assert spin.duration == pytest.approx(3 * math.pi / 4 * 1.8)
    pivot = Segment.pivot(math.pi / 2, about="left", wheel_speed=1.0, half_width=L)
    assert (pivot.v_left, pivot.v_right) == (0.0, 1.0)
    assert pivot.duration == pytest.approx(math.pi / 2 * 3.6)
    turn = Segment.turn(2.0, 1.0, math.pi, half_width=L)
    assert turn.duration == pytest.approx(arc.duration)
    assert Segment.halt(3.0).motion_type is MotionType.V


@pytest.mark.parametrize(
    ("segment", "heading_change"),
    [
        (Segment.spin(1.0, wheel_speed=0.5, half_width=L), 1.0),
        (Segment.spin(-2.0, wheel_speed=2.0, half_width=L), -2.0),
        (Segment.pivot(0.7, about="left", half_width=L), 0.7),
        (Segment.pivot(0.7, about="right", half_width=L), 0.7),
        (Segment.pivot(-0.7, about="right", half_width=L), -0.7),
        (Segment.arc(3.0, 1.2, speed=1.0, half_width=L), 1.2),
        (Segment.arc(3.0, 1.2, speed=-1.0, half_width=L), -1.2),
        (Segment.arc(-3.0, 1.2, speed=1.0, half_width=L), -1.2),
    ],
)
def test_heading_change_is_the_one_asked_for(segment, heading_change):
    program = Program((segment,), half_width=L)
    assert program.waypoints()[-1, 2] == pytest.approx(heading_change, abs=1e-12)


def test_pivot_keeps_the_stopped_wheel_still():
    program = Program((Segment.pivot(math.pi, about="left", half_width=L),), half_width=L)
    trajectory = program.sample(0.1)
    np.testing.assert_allclose(trajectory.left - trajectory.left[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(trajectory.pose[:, :2] - trajectory.left, axis=1), L)


def test_stadium_waypoints_and_closure():
    program = stadium()
    expected = [
        (0, 0, 0),
        (5, 0, 0),
        (5, -10.8, -math.pi),
        (-5, -10.8, -math.pi),
        (-5, 0, -2 * math.pi),
        (0, 0, -2 * math.pi),
        (0, 0, -2 * math.pi),
    ]
    np.testing.assert_allclose(program.waypoints(), expected, atol=1e-12)
    arcs = [program.segments[1], program.segments[3]]
    for arc in arcs:  # the paper's wheel speeds, V_L = 2, V_R = 1, each half turn 3.6 pi s
        assert arc.v_left == pytest.approx(2.0, abs=1e-14)
        assert arc.v_right == pytest.approx(1.0, abs=1e-14)
        assert arc.duration == pytest.approx(3.6 * math.pi, rel=1e-14)
    types = [s.motion_type for s in program.segments]
    assert types == [MotionType.II, MotionType.III] * 2 + [MotionType.II, MotionType.V]
    assert program.path_length == pytest.approx(20 + 2 * math.pi * 5.4)


def test_bowtie_waypoints_and_closure():
    program = bowtie()
    xy = program.waypoints()[:, :2]
    corners = [
        (0, 0),
        (5, 5),
        (5, 5),
        (5, -5),
        (5, -5),
        (-5, 5),
        (-5, 5),
        (-5, -5),
        (-5, -5),
        (0, 0),
        (0, 0),
    ]
    np.testing.assert_allclose(xy, corners, atol=1e-12)
    headings = program.waypoints()[:, 2]
    assert headings[-1] == pytest.approx(math.pi / 4, abs=1e-12)
    spins = [s for s in program.segments if s.motion_type in (MotionType.IV, MotionType.VI)]
    assert len(spins) == 4
    for spin in spins:  # 3pi/4 at |omega| = 1/1.8 rad/s: about 4.24 s (docs/paper_notes.md #4)
        assert spin.duration == pytest.approx(0.75 * math.pi * 1.8, rel=1e-14)
        assert abs(spin.v_left) == 1.0 and spin.v_right == -spin.v_left


def test_sample_includes_both_ends_and_segment_indices():
    program = stadium()
    trajectory = program.sample(0.5)
    assert trajectory.t[0] == 0.0 and trajectory.t[-1] == pytest.approx(program.duration)
    assert trajectory.pose.shape == (len(trajectory.t), 3)
    assert trajectory.left.shape == trajectory.right.shape == (len(trajectory.t), 2)
    assert trajectory.segment[0] == 0 and trajectory.segment[-1] == len(program.segments) - 1
    assert np.all(np.diff(trajectory.segment) >= 0)
    np.testing.assert_allclose(trajectory.pose[-1], program.waypoints()[-1], atol=1e-12)
    # between samples, |P_L - P_R| stays the track width 2L
    np.testing.assert_allclose(np.linalg.norm(trajectory.left - trajectory.right, axis=1), 2 * L)


def test_json_round_trip_keeps_the_plan():
    program = bowtie()
    again = program_from_dict(json.loads(json.dumps(program_to_dict(program))))
    np.testing.assert_allclose(again.waypoints(), program.waypoints(), atol=1e-12)


def test_other_half_width_keeps_geometric_intent():
    # arcs and spins are stored by geometry, so the stadium keeps its shape for another L
    small = stadium(half_width=0.08)
    np.testing.assert_allclose(small.waypoints(), stadium().waypoints(), atol=1e-9)
    assert small.segments[1].v_left - small.segments[1].v_right == pytest.approx(1.5 * 0.16 / 5.4)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: Segment(1.0, 1.0, -1.0), "duration must be a finite number >= 0 s"),
        (lambda: Segment(np.nan, 1.0, 1.0), "v_left must be a finite number"),
        (lambda: Segment(1.0, np.inf, 1.0), "v_right must be a finite number"),
        (lambda: Segment.straight(-1.0), "distance must be a finite number >= 0 m"),
        (lambda: Segment.straight(1.0, speed=0.0), "speed must be a finite non-zero"),
        (lambda: Segment.arc(0.0, 1.0, speed=1.0, half_width=L), "radius must be"),
        (lambda: Segment.arc(1.0, 1.0, speed=1.0, half_width=0.0), "half_width must be"),
        (lambda: Segment.spin(1.0, wheel_speed=0.0, half_width=L), "wheel_speed must be"),
        (lambda: Segment.pivot(1.0, about="middle", half_width=L), "about must be 'left'"),
        (lambda: Segment.turn(1.0, 1.0, 1.0, half_width=L), "turn needs v_left != v_right"),
        (lambda: Program(()), "segments must hold at least one"),
        (lambda: Program((Segment.halt(1.0),), pose0=(0, 0)), "pose0 must be"),
        (lambda: Program((Segment.halt(1.0),), half_width=-2), "half_width must be"),
        (lambda: stadium().sample(0.0), "dt must be a finite number > 0 s"),
    ],
)
def test_bad_segments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ([], "a program must be a JSON object"),
        ({}, "missing 'segments'"),
        ({"segments": []}, "segments must be a non-empty list"),
        ({"segments": [{"kind": "zigzag"}]}, r"segments\[0\]\.kind must be one of"),
        ({"segments": [{"kind": "halt"}]}, r"segments\[0\] \(halt\) is missing field"),
        ({"segments": [{"kind": "halt", "duration": -1}]}, "duration must be a finite number"),
        ({"segments": [{"kind": "spin"}]}, "exactly one of 'angle'"),
        ({"segments": [{"kind": "spin", "angle": 1, "angle_deg": 9}]}, "exactly one of"),
        ({"segments": [{"kind": "spin", "angle": "x"}]}, r"segments\[0\]\.angle must be"),
        ({"segments": [{"kind": "halt", "duration": 1, "speed": 2}]}, "unknown field"),
        ({"segments": [{"kind": "halt", "duration": 1}], "pose0": [0, 0]}, "pose0 must be"),
        ({"segments": [{"kind": "halt", "duration": 1}], "half_width": 0}, "half_width must be"),
        ({"segments": [{"kind": "halt", "duration": 1}], "colour": "red"}, "unknown field"),
        ({"segments": ["halt"]}, r"segments\[0\] must be a JSON object"),
    ],
)
def test_bad_json_programs(data, match):
    with pytest.raises(ValueError, match=match):
        program_from_dict(data)


def test_bad_files(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_program(tmp_path / "missing.json")
    broken = tmp_path / "broken.json"
    broken.write_text("{ not json")
    with pytest.raises(ValueError, match="is not valid JSON"):
        load_program(broken)


def test_segment_constructors_take_degrees_as_json_does():
    # JSON programs say angle_deg; the constructors take it too, or angle in rad: exactly one.
    L = 1.8
    assert Segment.arc(-5.4, angle_deg=180, speed=1.5, half_width=L) == Segment.arc(
        -5.4, math.pi, speed=1.5, half_width=L
    )
    assert Segment.spin(angle_deg=-90, half_width=L) == Segment.spin(-math.pi / 2, half_width=L)
    assert Segment.pivot(angle_deg=45, about="left", half_width=L) == Segment.pivot(
        math.pi / 4, about="left", half_width=L
    )
    assert Segment.turn(2, 1, angle_deg=90, half_width=L) == Segment.turn(
        2, 1, math.pi / 2, half_width=L
    )
    with pytest.raises(ValueError, match="angle .rad. or angle_deg .deg., exactly one"):
        Segment.spin(1.0, angle_deg=57.3, half_width=L)
    with pytest.raises(ValueError, match="exactly one"):
        Segment.arc(5.0, speed=1.0, half_width=L)
