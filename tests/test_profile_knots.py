"""`twowheel_mj.analytic.profiles` piece by piece, without physics and without its slow paths:
the knots each profile makes for one segment, from rest or at speed, long and short, written out
by hand (binary fractions, so equal to the last bit); the command's interpolation, slope, segment
and per-step staircase on hand-made profiles; the jerk-limited ramp's pieces; and the pose of a
piece against its own closed form or a fine RK4 written here.

Each profile's promises, checked here on every start and end and segment length: the command
time of a segment is its planned duration, and an S-curve's acceleration never jumps."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from twowheel_mj.analytic import kinematics, profiles
from twowheel_mj.analytic.profiles import CommandProfile, profile_program
from twowheel_mj.analytic.segments import Program, Segment

L = 0.5
V = np.array([1.0, 2.0])  # the faster wheel at 2 m/s: a scale of 1 is V


def _program(*segments: tuple[float, float, float]) -> Program:
    return Program(tuple(Segment(*s) for s in segments), half_width=L)


def _hand(times, speeds, segment, bends=None, **kwargs) -> CommandProfile:
    """A profile made by hand (its knots as given)."""
    fields = {
        "times": np.asarray(times, dtype=float),
        "speeds": np.asarray(speeds, dtype=float).reshape(-1, 2),
        "segment": np.asarray(segment, dtype=np.int64),
        "segment_ends": np.zeros(max(segment) + 1),
        "half_width": L,
        "pose0": (0.0, 0.0, 0.0),
        "profile": "ramp",
        "transition": "stop",
        "start": "rest",
        "max_accel": 1.0,
        "bends": None if bends is None else np.asarray(bends, dtype=float).reshape(-1, 2),
    }
    return CommandProfile(**{**fields, **kwargs})


def _command_time(profile: CommandProfile, k: int, speed: float = 2.0) -> float:
    """Segment k's command time: the integral of the right wheel's speed over its intervals,
    divided by its planned ``speed`` (Simpson's rule, exact for the quadratic pieces)."""
    total = 0.0
    for i in np.flatnonzero(profile.segment == k):
        t0, t1 = profile.times[i], profile.times[i + 1]
        if t1 > t0:
            u = np.array([t0, 0.5 * (t0 + t1), t1 - 1e-15 * max(t1, 1.0)])
            s = profile.speeds_at(u)[:, 1]
            total += (t1 - t0) / 6.0 * (s[0] + 4.0 * s[1] + s[2])
    return total / speed


# --- the step profile ------------------------------------------------------------------------


def test_step_knots_jump_at_each_boundary():
    program = _program((1.0, 2.0, 1.0), (0.0, 0.0, 0.5), (-1.0, 1.0, 2.0))
    profile = profile_program(program, profile="step")
    assert profile.times.tolist() == [0.0, 1.0, 1.0, 1.5, 1.5, 3.5]
    assert profile.speeds.tolist() == [[1, 2], [1, 2], [0, 0], [0, 0], [-1, 1], [-1, 1]]
    assert profile.segment.tolist() == [0, 1, 1, 2, 2]
    assert profile.segment_ends.tolist() == [1.0, 1.5, 3.5]
    assert profile.max_accel == math.inf and profile.bends is None
    assert profile.initial_speeds == (0.0, 0.0)  # from rest: the first command is a jump


# --- the ramp profile, stop transition -------------------------------------------------------

# One segment V = (1, 2) m/s at 1 m/s^2: a ramp of 2 s (the faster wheel), knot (time, scale).
RAMP = {
    ("rest", "rest", 5.0): [(0, 0), (2, 1), (5, 1), (7, 0)],  # trapezoid
    ("rest", "rest", 0.5): [(0, 0), (1, 0.5), (2, 0)],  # triangle of peak sqrt(d / ramp)
    ("at-speed", "rest", 5.0): [(0, 1), (4, 1), (6, 0)],
    ("at-speed", "rest", 1.0): [(0, 1), (0, 1), (2, 0)],  # just long enough: d = ramp / 2
    ("rest", "at-speed", 5.0): [(0, 0), (2, 1), (6, 1)],
    ("rest", "at-speed", 1.0): [(0, 0), (2, 1), (2, 1)],  # d = ramp / 2: the top, no hold
    ("rest", "at-speed", 0.25): [(0, 0), (1, 0.5)],  # a ramp to peak sqrt(2 d / ramp)
    ("rest", "at-speed", 0.765625): [(0, 0), (1.75, 0.875)],  # p = 0.875: d = p^2 ramp / 2
    ("at-speed", "at-speed", 5.0): [(0, 1), (5, 1)],
}


@pytest.mark.parametrize(("start", "end", "duration"), list(RAMP))
def test_ramp_knots_of_one_segment(start, end, duration):
    profile = profile_program(_program((*V, duration)), start=start, end=end, max_accel=1.0)
    knots = RAMP[start, end, duration]
    assert profile.times.tolist() == [t for t, _ in knots]
    assert profile.speeds.tolist() == [(s * V).tolist() for _, s in knots]
    assert profile.segment.tolist() == [0] * (len(knots) - 1)
    assert profile.segment_ends.tolist() == [knots[-1][0]]
    # 1e-14 s: round-off (measured 8.9e-16 at the worst of these)
    assert _command_time(profile, 0) == pytest.approx(duration, abs=1e-14)
    assert profile.initial_speeds == (tuple(V) if start == "at-speed" else (0.0, 0.0))
    assert (profile.profile, profile.transition, profile.start) == ("ramp", "stop", start)
    assert profile.max_accel == 1.0 and profile.bends is None


def test_ramp_knots_of_halts_and_of_several_segments():
    program = _program((*V, 5.0), (0.0, 0.0, 1.0), (*V, 0.0), (-2.0, -2.0, 3.0))
    profile = profile_program(program, start="at-speed", end="at-speed", max_accel=1.0)
    # at speed, down by 6 s; a halt holds still; an empty segment too; the last from rest,
    # kept going to its end (ramp 2 s: 2 s up, then 2 s more of command time)
    assert profile.times.tolist() == [0, 4, 6, 7, 7, 9, 11]
    assert profile.speeds.tolist() == [[1, 2], [1, 2], [0, 0], [0, 0], [0, 0], [-2, -2], [-2, -2]]
    assert profile.segment.tolist() == [0, 0, 1, 2, 3, 3]
    assert profile.segment_ends.tolist() == [6, 7, 7, 11]
    for k, duration in enumerate((5.0, 0.0, 0.0)):  # halts: no command time
        assert _command_time(profile, k) == pytest.approx(duration, abs=1e-14)
    assert _command_time(profile, 3, speed=-2.0) == pytest.approx(3.0, abs=1e-14)
    # a halt that ends the run keeps going: it holds its (zero) speeds to its end
    held = profile_program(
        _program(
            (0.0, 0.0, 2.0),
        ),
        end="at-speed",
        max_accel=1.0,
    )
    assert held.times.tolist() == [0, 2] and held.speeds.tolist() == [[0, 0], [0, 0]]


def test_a_segment_too_short_to_stop_from_speed_is_refused_with_what_to_change():
    with pytest.raises(ValueError, match=(
        r"^segments\[0\] lasts 0.9 s, too short to stop from speed at max_accel 1 m/s\^2 "
        r"\(needs 1 s\): raise max_accel or start at rest$"
    )):  # fmt: skip
        profile_program(_program((*V, 0.9)), start="at-speed", max_accel=1.0)


# --- the S-curve -----------------------------------------------------------------------------

# V = (1, 2) m/s at A = 4 m/s^2, J = 16 m/s^3: of the scale, a = 2 /s, j = 8 /s^2 (a^2 / j = 0.5,
# unlike 1 / j or a j); a full ramp 0 -> 1 is a jerk phase of a / j = 0.25 s (to 0.25), a hold at
# a of 0.25 s (to 0.75) and a jerk phase back: T(1) = 1 / a + a / j = 0.75 s. Knot (time, scale,
# bend of the scale in the interval ending there: +-j / 2).
UP = [(0.25, 0.25, 4), (0.5, 0.75, 0), (0.75, 1, -4)]
A, J = 4.0, 16.0


def _down(t):
    return [(t + 0.25, 0.75, -4), (t + 0.5, 0.25, 0), (t + 0.75, 0, 4)]


SCURVE = {
    ("rest", "rest", 3.0): [(0, 0, 0), *UP, (3, 1, 0), *_down(3)],
    ("at-speed", "rest", 2.0): [(0, 1, 0), (1.625, 1, 0), *_down(1.625)],
    ("at-speed", "rest", 0.375): [(0, 1, 0), (0, 1, 0), *_down(0)],  # d = T / 2
    ("rest", "at-speed", 2.0): [(0, 0, 0), *UP, (2.375, 1, 0)],
    ("rest", "at-speed", 1.0): [(0, 0, 0), *UP, (1.375, 1, 0)],  # d >= T / 2: all of the ramp
    ("at-speed", "at-speed", 2.0): [(0, 1, 0), (2, 1, 0)],
}


def _scurve(program, **options):
    return profile_program(program, profile="scurve", max_accel=A, max_jerk=J, **options)


@pytest.mark.parametrize(("start", "end", "duration"), list(SCURVE))
def test_scurve_knots_of_one_segment(start, end, duration):
    profile = _scurve(_program((*V, duration)), start=start, end=end)
    knots = SCURVE[start, end, duration]
    assert profile.times.tolist() == [t for t, _, _ in knots]
    assert profile.speeds.tolist() == [(s * V).tolist() for _, s, _ in knots]
    assert profile.bends.tolist() == [(q * V).tolist() for _, _, q in knots[1:]]
    assert profile.segment_ends.tolist() == [knots[-1][0]]
    assert _command_time(profile, 0) == pytest.approx(duration, abs=1e-14)  # (8.9e-16)
    assert (profile.profile, profile.max_accel, profile.max_jerk) == ("scurve", A, J)


@pytest.mark.parametrize(
    ("start", "end", "duration"),
    [("rest", "rest", 0.5), ("rest", "rest", 0.05), ("rest", "at-speed", 0.3),
     ("rest", "at-speed", 0.02), ("rest", "rest", 3.0), ("at-speed", "rest", 0.7)],
)  # fmt: skip
def test_scurve_short_segments_keep_their_command_time_and_limits(start, end, duration):
    """Shorter than a ramp (0.75 s) up and down, or half of it to speed: a lower peak p with
    p T(p) = d (up and down; half of it to speed), whether the peak reaches the acceleration
    limit (0.5, 0.3 s: p > a^2 / j = 0.5) or not (0.05, 0.02 s)."""
    profile = _scurve(_program((*V, duration)), start=start, end=end)
    assert _command_time(profile, 0) == pytest.approx(duration, rel=1e-14)  # (8.7e-16)
    t = np.linspace(0.0, profile.duration, 20001)
    slope = profile.slope_at(t)
    h = t[1] - t[0]
    assert np.max(np.abs(slope)) <= A * (1 + 1e-12)  # the acceleration limit (reached)
    # the jerk J: the slope's steps at most J h (round-off over it: measured 3.5e-12)
    assert np.max(np.abs(np.diff(slope, axis=0))) <= J * h * (1 + 4e-11)
    scale = profile.speeds_at(t)[:, 1] / 2.0
    assert np.max(scale) <= 1.0 + 1e-12
    assert scale[-1] == pytest.approx(0.0 if end == "rest" else np.max(scale), abs=1e-12)


def test_scurve_halts_and_the_default_jerk():
    program = _program((0.0, 0.0, 1.0), (*V, 3.0), (0.0, 0.0, 0.5))
    profile = profile_program(program, profile="scurve", end="at-speed", max_accel=2.0)
    assert profile.max_jerk == 2.0 / profiles.DEFAULT_JERK_TIME
    assert profile.times[:2].tolist() == [0.0, 1.0]  # the halt holds still
    assert profile.speeds[:2].tolist() == [[0, 0], [0, 0]]
    assert profile.segment_ends[-1] - profile.segment_ends[-2] == 0.5
    assert profile.speeds[-1].tolist() == [0, 0]  # the last halt, at speed: its own zero


@pytest.mark.parametrize("scurve", [False, True])
def test_an_empty_moving_segment_holds_its_speeds_only_at_the_end(scurve):
    """A moving segment of no duration: nothing to run, so rest, unless it ends the run at
    speed, where its speeds are the command left in effect."""
    make = _scurve if scurve else lambda p, **o: profile_program(p, max_accel=A, **o)
    last = make(_program((*V, 0.0)), end="at-speed")
    assert last.times.tolist() == [0.0, 0.0] and last.speeds.tolist() == [[0, 0], [1, 2]]
    inner = make(_program((*V, 0.0), (*V, 1.0)), end="at-speed")
    assert inner.times[:2].tolist() == [0.0, 0.0] and inner.speeds[:2].tolist() == [[0, 0]] * 2


def test_scurve_too_short_to_stop_from_speed_is_refused_with_what_to_change():
    with pytest.raises(ValueError, match=(
        r"^segments\[0\] lasts 0.3 s, too short to stop from speed at max_accel 4 m/s\^2 and "
        r"max_jerk 16 m/s\^3 \(needs 0.375 s\): raise them or start at rest$"
    )):  # fmt: skip
        _scurve(_program((*V, 0.3)), start="at-speed")


def test_s_ramp_pieces_up_down_and_short():
    # a = 2 /s, j = 8 /s^2 (a^2 / j = 0.5): from 0.5 to 2, a rise of 1.5: jerk 0.25 s, hold
    # 0.5 s (at a: 1.5 / 2 - 0.25), jerk 0.25 s
    v = np.array([0.0, 1.0])  # a wheel at rest: its bend is 0, not 0 / 0
    pieces = profiles._s_ramp(1.0, v, 0.5, 2.0, 2.0, 8.0)
    assert [(t, s.tolist(), q.tolist()) for t, s, q in pieces] == [
        (1.25, [0, 0.75], [0, 4]), (1.75, [0, 1.75], [0, 0]), (2.0, [0, 2.0], [0, -4])
    ]  # fmt: skip
    pieces = profiles._s_ramp(0.0, v, 2.0, 0.5, 2.0, 8.0)  # the same, down
    assert [(t, s[1], q[1]) for t, s, q in pieces] == [
        (0.25, 1.75, -4), (0.75, 0.75, 0), (1.0, 0.5, 4)
    ]  # fmt: skip
    pieces = profiles._s_ramp(0.0, v, 1.0, 1.5, 2.0, 8.0)  # a^2 / j: the jerk phases meet
    assert [(t, s[1], q[1]) for t, s, q in pieces] == [(0.25, 1.25, 4), (0.5, 1.5, -4)]
    pieces = profiles._s_ramp(0.0, v, 1.0, 1.125, 2.0, 8.0)  # shorter: sqrt(rise / j)
    assert [(t, s[1], q[1]) for t, s, q in pieces] == [(0.125, 1.0625, 4), (0.25, 1.125, -4)]


@pytest.mark.parametrize(("rise", "time"), [(1.5, 1.0), (0.5, 0.5), (0.125, 0.25)])
def test_s_ramp_time_is_the_pieces_length(rise, time):
    assert profiles._s_ramp_time(rise, 2.0, 8.0) == time  # a = 2, j = 8: by hand, as above


@pytest.mark.parametrize("tau", [0.05, 0.1, 0.25, 0.4, 1.0, 3.0])
def test_s_peak_covers_the_command_time(tau):
    """p T(p) = tau, T written here: p / a + a / j from p = a^2 / j (0.5) up, 2 sqrt(p / j)
    below (tau = 0.25 is that corner)."""
    a, j = 2.0, 8.0
    p = profiles._s_peak(tau, a, j)
    ramp = p / a + a / j if p >= a * a / j else 2.0 * math.sqrt(p / j)
    assert p * ramp == pytest.approx(tau, rel=1e-15)  # round-off (measured 1.5e-16)


# --- the blend transition --------------------------------------------------------------------


def test_blend_knots_of_two_segments():
    # (1, 2) then (2, 2) at 1 m/s^2: blends of 2 s (from rest), 1 s, 2 s (to rest), centred on
    # the planned boundaries 0, 4, 7 shifted by 1 s (the first ramp starts at 0)
    speeds = np.array([[1.0, 2.0], [2.0, 2.0]])
    times, knots, labels, ends = profiles._blend_knots(
        speeds, np.array([4.0, 3.0]), 1.0, at_speed=False, keep_going=False
    )
    assert times == [0.0, 1.0, 2.0, 4.5, 5.0, 5.5, 7.0, 8.0, 9.0]
    assert np.asarray(knots).tolist() == [
        [0, 0], [0.5, 1], [1, 2], [1, 2], [1.5, 2], [2, 2], [2, 2], [1, 1], [0, 0]
    ]  # fmt: skip
    assert labels == [0, 0, 0, 0, 1, 1, 1, 1]
    assert ends == [5.0, 9.0]
    assert profiles._blend_widths(speeds, 1.0, at_speed=False, keep_going=False) == [2, 1, 2]
    assert profiles._blend_widths(speeds, 1.0, at_speed=True, keep_going=True) == [0, 1, 0]
    # at speed at both ends: no blend there, only the segment label changes at the first
    times, knots, labels, ends = profiles._blend_knots(
        speeds, np.array([4.0, 3.0]), 1.0, at_speed=True, keep_going=True
    )
    assert times == [0.0, 3.5, 4.0, 4.5, 7.0] and labels == [0, 0, 1, 1]
    assert ends == [4.0, 7.0]


@pytest.mark.parametrize("end", ["rest", "at-speed"])
@pytest.mark.parametrize("start", ["rest", "at-speed"])
def test_blends_keep_a_small_programs_lines_from_rest_or_speed(start, end):
    """Straights joined by spins (each corner cut): the straights' durations are planned so that
    the path is back on the next straight's line in its middle and ends on the planned end
    point, from rest or at speed and to either (5e-15 m: round-off, measured 4.9e-16)."""
    program = Program(
        (Segment.straight(2.0), Segment.spin(math.pi / 2, half_width=L), Segment.straight(1.5),
         Segment.spin(-2.0, half_width=L), Segment.straight(1.0)),
        half_width=L,
    )  # fmt: skip
    profile = profile_program(program, transition="blend", start=start, end=end, max_accel=4.0)
    waypoints = program.waypoints()
    end_pose = profile.pose(profile.duration)
    assert math.dist(end_pose[:2], waypoints[-1, :2]) < 5e-15
    middle = profile.pose((profile.segment_ends[1] + profile.segment_ends[2]) / 2)
    heading = waypoints[2, 2]
    normal = np.array([-math.sin(heading), math.cos(heading)])
    assert abs((middle[:2] - waypoints[2, :2]) @ normal) < 5e-15
    assert profile.speeds[0].tolist() == ([1.0, 1.0] if start == "at-speed" else [0.0, 0.0])
    assert profile.speeds[-1].tolist() == ([1.0, 1.0] if end == "at-speed" else [0.0, 0.0])


def test_blend_knots_kept_going_exactly_fitting_and_unchanged():
    speeds = np.array([[1.0, 2.0], [2.0, 2.0]])
    # ending at speed: no last blend (widths 2, 1, 0), so 1.25 s holds the 1 s blend
    times, knots, labels, ends = profiles._blend_knots(
        speeds, np.array([4.0, 1.25]), 1.0, at_speed=False, keep_going=True
    )
    assert times == [0.0, 1.0, 2.0, 4.5, 5.0, 5.5, 6.25] and ends == [5.0, 6.25]
    assert labels == [0, 0, 0, 0, 1, 1]
    assert np.asarray(knots)[-1].tolist() == [2, 2]
    # segments exactly as long as their blends (1.5 s each): no hold, no refusal
    times, knots, labels, ends = profiles._blend_knots(
        speeds, np.array([1.5, 1.5]), 1.0, at_speed=False, keep_going=False
    )
    assert times == [0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 5.0] and labels == [0, 0, 0, 1, 1, 1]
    # the same speeds twice: no blend between, only the label changes at the boundary
    times, knots, labels, ends = profiles._blend_knots(
        np.array([[1.0, 2.0], [1.0, 2.0]]), np.array([4.0, 3.0]), 1.0, at_speed=False,
        keep_going=False,
    )  # fmt: skip
    assert times == [0.0, 1.0, 2.0, 5.0, 7.0, 8.0, 9.0] and labels == [0, 0, 0, 1, 1, 1]
    assert np.asarray(knots)[3].tolist() == [1, 2]
    three = np.array([[1.0, 2.0], [2.0, 2.0], [0.0, 1.0]])
    assert profiles._blend_widths(three, 1.0, at_speed=False, keep_going=True) == [2, 1, 2, 0]


def test_blends_planned_at_speed_2_and_past_a_near_parallel_corner():
    """Straights at 2 m/s (the planner divides by the straights' speed); then a corner of
    0.05 rad (|sin| < 0.1: the straight before it keeps its time), followed by one it steers:
    the last straight is on its line in its middle, and the end on the planned end point
    (5e-15 m: round-off, measured 1.0e-15)."""
    fast = Program(
        (Segment.straight(3.0, speed=2.0), Segment.spin(math.pi / 2, half_width=L, wheel_speed=2.0),
         Segment.straight(2.0, speed=2.0), Segment.spin(-2.0, half_width=L, wheel_speed=2.0),
         Segment.straight(2.0, speed=2.0)),
        half_width=L,
    )  # fmt: skip
    near = Program(
        (Segment.straight(2.0), Segment.spin(0.05, half_width=L), Segment.straight(1.5),
         Segment.spin(math.pi / 2, half_width=L), Segment.straight(1.0)),
        half_width=L,
    )  # fmt: skip
    for program, accel in ((fast, 16.0), (near, 80.0)):
        profile = profile_program(program, transition="blend", max_accel=accel)
        waypoints = program.waypoints()
        end_pose = profile.pose(profile.duration)
        assert math.dist(end_pose[:2], waypoints[-1, :2]) < 5e-15
        for j in (2, 4):
            if program is near and j == 2:
                continue  # after the near-parallel corner: off its line by design (5e-8 m)
            middle = profile.pose((profile.segment_ends[j - 1] + profile.segment_ends[j]) / 2)
            heading = waypoints[j, 2]
            normal = np.array([-math.sin(heading), math.cos(heading)])
            assert abs((middle[:2] - waypoints[j, :2]) @ normal) < 5e-15


def test_blends_planned_around_a_gentle_arc_end_on_the_end_point():
    """Straights at 2 m/s joined by an arc (1.8, 2.2) m/s: blends of 0.5 s from and to rest,
    0.05 s at the arc; the last straight on its line and the end on the planned end point
    (5e-15 m: round-off, measured 9.9e-16)."""
    program = Program(
        (
            Segment.straight(2.0, speed=2.0),
            Segment(1.8, 2.2, 1.5),
            Segment.straight(2.0, speed=2.0),
        ),
        half_width=L,
    )
    profile = profile_program(program, transition="blend", max_accel=4.0)
    waypoints = program.waypoints()
    assert math.dist(profile.pose(profile.duration)[:2], waypoints[-1, :2]) < 5e-15
    middle = profile.pose((profile.segment_ends[1] + profile.segment_ends[2]) / 2)
    heading = waypoints[2, 2]
    assert abs((middle[:2] - waypoints[2, :2]) @ (-math.sin(heading), math.cos(heading))) < 5e-15


@pytest.mark.parametrize("start", ["rest", "at-speed"])
def test_blends_planned_around_a_short_straight_read_it_in_its_hold(start):
    """A 0.3 s straight between spins at 8 m/s^2: blends of 0.25 s into and out of it leave a
    hold of 0.05 s about its middle, where the planner must read its offset: it is on its line
    there, as is the last straight, and the end on the end point (5e-15 m: measured 5.6e-16)."""
    program = Program(
        (Segment.straight(1.0), Segment.spin(math.pi / 2, half_width=L), Segment.straight(0.3),
         Segment.spin(-2.0, half_width=L), Segment.straight(1.0)),
        half_width=L,
    )  # fmt: skip
    profile = profile_program(program, transition="blend", start=start, max_accel=8.0)
    waypoints = program.waypoints()
    assert math.dist(profile.pose(profile.duration)[:2], waypoints[-1, :2]) < 5e-15
    for j in (2, 4):
        middle = profile.pose((profile.segment_ends[j - 1] + profile.segment_ends[j]) / 2)
        heading = waypoints[j, 2]
        normal = np.array([-math.sin(heading), math.cos(heading)])
        assert abs((middle[:2] - waypoints[j, :2]) @ normal) < 5e-15


def test_a_blend_from_speed_too_long_for_its_segment_is_refused():
    with pytest.raises(ValueError, match=r"^segments\[1\] lasts 1 s, shorter than its blends "
                       r"\(1.5 s at max_accel 1 m/s\^2\)"):  # fmt: skip
        profiles._blend_knots(np.array([[1.0, 2.0], [2.0, 2.0]]), np.array([4.0, 1.0]), 1.0,
                              at_speed=True, keep_going=False)  # fmt: skip


def test_a_segment_shorter_than_its_blends_is_refused_with_what_to_change():
    with pytest.raises(ValueError, match=(
        r"^segments\[1\] lasts 1 s, shorter than its blends \(1.5 s at max_accel 1 m/s\^2\): "
        r"use transition 'stop' or raise max_accel$"
    )):  # fmt: skip
        profiles._blend_knots(np.array([[1.0, 2.0], [2.0, 2.0]]), np.array([4.0, 1.0]), 1.0,
                              at_speed=False, keep_going=False)  # fmt: skip


# --- profile_program's options ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"profile": "ramp"}, r"^the ramp profile needs max_accel \(m/s\^2\)$"),
        ({"profile": "scurve"}, r"^the scurve profile needs max_accel \(m/s\^2\)$"),
        ({"profile": "scurve", "max_accel": 1.0, "transition": "blend"},
         r"^the scurve profile has the stop transition only, got transition 'blend'$"),
        ({"profile": "scurve", "max_accel": 1.0, "max_jerk": 0.0},
         r"^max_jerk must be a finite number > 0 m/s\^3, got 0.0$"),
        ({"profile": "scurve", "max_accel": -1.0},
         r"^max_accel must be a finite number > 0 m/s\^2, got -1.0$"),
        ({"profile": "scurve", "max_accel": 0.0},
         r"^max_accel must be a finite number > 0 m/s\^2, got 0.0$"),
        ({"max_accel": 0.0}, r"^max_accel must be a finite number > 0 m/s\^2, got 0.0$"),
        ({"profile": "jerky"}, r"^profile must be one of 'ramp', 'step', 'scurve', got 'jerky'$"),
        ({"transition": "glide", "max_accel": 1.0}, r"^transition must be one of 'stop', 'blend'"),
        ({"start": "moving", "max_accel": 1.0}, r"^start must be one of 'rest', 'at-speed'"),
        ({"end": "moving", "max_accel": 1.0}, r"^end must be one of 'rest', 'at-speed'"),
    ],
)  # fmt: skip
def test_profile_program_refuses_bad_options_naming_them(options, message):
    with pytest.raises(ValueError, match=message):
        profile_program(_program((*V, 1.0)), **options)


def test_profile_program_refuses_what_is_not_a_program():
    with pytest.raises(ValueError, match=r"^program must be a Program, got tuple$"):
        profile_program((Segment(1.0, 1.0, 1.0),), max_accel=1.0)


def test_the_profile_keeps_the_programs_width_pose_and_options():
    program = Program((Segment(1.0, 1.0, 3.0),), half_width=0.25, pose0=(1.0, 2.0, 0.5))
    profile = profile_program(program, transition="blend", max_accel=2.0)
    assert (profile.half_width, profile.pose0) == (0.25, (1.0, 2.0, 0.5))
    assert (profile.transition, profile.max_accel, profile.max_jerk) == ("blend", 2.0, math.inf)
    assert profile.times.dtype == float and profile.segment.dtype == np.int64
    # limits below 1 are limits too (only 0 and below are refused)
    slow = profile_program(program, profile="scurve", max_accel=0.5, max_jerk=0.25)
    assert (slow.max_accel, slow.max_jerk) == (0.5, 0.25)
    assert profile_program(program, max_accel=0.5).max_accel == 0.5


# --- the command between the knots -----------------------------------------------------------

# A ramp up over 1 s, a jump at 1 s, a ramp down to 3 s, a jump at the end.
JUMPY = _hand([0, 1, 1, 3, 3], [[0, 0], [1, 2], [2, 2], [0, 0], [4, 4]], [0, 0, 1, 1])


def test_speeds_and_slopes_between_and_at_the_knots():
    t = np.array([-1.0, 0.0, 0.25, 1.0, 2.0, 3.0, 5.0])
    assert JUMPY.speeds_at(t).tolist() == [
        [0, 0], [0, 0], [0.25, 0.5], [2, 2], [1, 1], [4, 4], [4, 4]
    ]  # fmt: skip
    # right-continuous; past the end (a jump: zero width), the last knot and no slope
    assert JUMPY.slope_at(t).tolist() == [
        [1, 2], [1, 2], [1, 2], [-1, -1], [-1, -1], [0, 0], [0, 0]
    ]  # fmt: skip
    assert JUMPY.segment_at(t).tolist() == [0, 0, 0, 1, 1, 1, 1]
    assert JUMPY.speeds_at(np.zeros((2, 3))).shape == (2, 3, 2)
    assert JUMPY.duration == 3.0 and isinstance(JUMPY.duration, float)


def test_bends_add_their_quadratic_and_its_slope():
    bent = _hand([0, 2, 4], [[0, 0], [2, 2], [2, 2]], [0, 0], bends=[[1, -1], [0.5, 0]])
    t = np.array([0.5, 1.0, 3.0, 4.0])
    # q u (u - w): at u = 0.5 of 2: -0.75 q; the middle: -w^2 / 4 q; slope + q (2 u - w)
    assert bent.speeds_at(t).tolist() == [[-0.25, 1.25], [0, 2], [1.5, 2], [2, 2]]
    assert bent.slope_at(t).tolist() == [[0, 2], [1, 1], [0, 0], [1, 0]]


def test_the_command_at_and_past_a_jump_divides_by_no_zero():
    """A jump is an interval of zero width: its slope is 0, read without dividing by 0."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning (0 / 0) fails the test
        t = np.array([1.0, 3.0, 4.0])
        assert JUMPY.speeds_at(t).tolist() == [[2, 2], [4, 4], [4, 4]]
        assert JUMPY.slope_at(t).tolist() == [[-1, -1], [0, 0], [0, 0]]


def test_bends_outside_the_command_hold_its_ends_slope():
    bent = _hand([0, 2, 4], [[0, 0], [2, 2], [2, 2]], [0, 0], bends=[[1, -1], [0.5, 0]])
    # before it, the first interval's slope at its start; after it, the last one's at its end
    assert bent.slope_at(np.array([-0.5, 5.0])).tolist() == [[-1, 3], [1, 0]]
    assert bent.speeds_at(np.array([-0.5, 5.0])).tolist() == [[0, 0], [2, 2]]


def test_initial_speeds_at_speed_are_the_first_knots():
    at_speed = _hand([0, 1], [[1, 2], [1, 2]], [0], start="at-speed")
    assert at_speed.initial_speeds == (1.0, 2.0)
    assert all(type(v) is float for v in at_speed.initial_speeds)


def test_schedule_samples_each_step_at_its_middle():
    ramp = _hand([0, 0.5, 1.25], [[0, 0], [2, 4], [2, 4]], [0, 1])
    starts, speeds, segment = ramp.schedule(0.25)
    assert starts.tolist() == [0, 1, 2, 5] and starts.dtype == np.int64
    assert speeds.tolist() == [[0.5, 1], [1.5, 3], [2, 4]]
    assert segment.tolist() == [0, 0, 1]
    # a run of equal speeds across a segment boundary is two pieces
    held = _hand([0, 0.5, 1.25], [[2, 2], [2, 2], [2, 2]], [0, 1])
    starts, speeds, segment = held.schedule(0.25)
    assert starts.tolist() == [0, 2, 5] and segment.tolist() == [0, 1]
    # a bend's step mean: q dt^2 / 12 more than its midpoint
    bent = _hand([0, 0.5], [[1, 1], [1, 1]], [0], bends=[[3, 6]])
    starts, speeds, _ = bent.schedule(0.25)
    assert starts.tolist() == [0, 2]  # u (u - w) is -3/64 at both midpoints: one piece
    mid = 3 * -3 / 64 + 3 * 0.25**2 / 12  # q u (u - w) + q dt^2 / 12, left wheel
    assert speeds[0, 0] == pytest.approx(1 + mid, abs=1e-15)
    assert speeds[0, 1] == pytest.approx(1 + 2 * mid, abs=1e-15)
    # each step takes its own interval's bend: here the second interval has none
    two = _hand([0, 0.5, 1.0], [[1, 1], [1, 1], [1, 1]], [0, 0], bends=[[3, 6], [0, 0]])
    starts, speeds, _ = two.schedule(0.25)
    assert starts.tolist() == [0, 2, 4] and speeds[1].tolist() == [1, 1]
    assert speeds[0, 0] == pytest.approx(1 + mid, abs=1e-15)
    # a midpoint on a knot takes the interval after it (0.375 s: the second step's)
    knot = _hand([0, 0.375, 1.0], [[1, 1], [1, 1], [1, 1]], [0, 0], bends=[[3, 6], [0, 0]])
    assert knot.schedule(0.25)[1][1:].tolist() == [[1, 1]]  # steps 2 to 4: no bend, one piece
    # the last midpoint at the end (0.875 s, 3.5 steps rounded to 4): the last interval's bend
    end = _hand([0, 0.875], [[1, 1], [1, 1]], [0], bends=[[-3, -6]])
    assert end.schedule(0.25)[0].tolist()[-1] == 4
    # shorter than half a step: no step, one empty piece at the first knot's speeds
    short = _hand([0, 0.06, 0.12], [[1, 2], [3, 4], [5, 6]], [0, 1])
    starts, speeds, segment = short.schedule(0.25)
    assert starts.tolist() == [0, 0] and speeds.tolist() == [[1, 2]] and segment.tolist() == [0]
    assert starts.dtype == np.int64


# --- the pose of a piece -----------------------------------------------------------------------


def _rk4(pose, speeds_at, t_end, steps=1000):
    """Eqs. (5)-(7) by classical RK4 from ``pose`` under wheel speeds ``speeds_at(t)``."""
    state = np.array(pose, dtype=float)
    h = t_end / steps

    def rates(t, s):
        vl, vr = speeds_at(t)
        return np.array([(vl + vr) / 2 * math.cos(s[2]), (vl + vr) / 2 * math.sin(s[2]),
                         (vr - vl) / (2 * L)])  # fmt: skip

    for n in range(steps):
        t = n * h
        k1 = rates(t, state)
        k2 = rates(t + h / 2, state + h / 2 * k1)
        k3 = rates(t + h / 2, state + h / 2 * k2)
        k4 = rates(t + h, state + h * k3)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return state


def test_the_pose_of_a_ratio_preserving_bent_piece_is_closed_form_in_tau():
    """A scale 0.5 -> 1.5 over 2 s with q = 0.25 /s^2 of the scale, along V = (1, 2): tau by
    Simpson's rule of the scale (exact), the pose by eqs. (5)-(7) in tau."""
    profile = _hand([0, 2], [0.5 * V, 1.5 * V], [0], bends=[0.25 * V], pose0=(1.0, -1.0, 0.3))
    pivot = np.array([0.0, 2.0])  # about the left wheel: the right one carries the scale
    about = _hand([0, 2], [0.5 * pivot, 1.5 * pivot], [0], bends=[0.25 * pivot],
                  pose0=(1.0, -1.0, 0.3))  # fmt: skip
    for t in (0.7, 2.0):

        def scale(u):
            return 0.5 + 0.5 * u + 0.25 * u * (u - 2)

        tau = t / 6 * (scale(0) + 4 * scale(t / 2) + scale(t))
        expected = kinematics.pose_at((1.0, -1.0, 0.3), V[0], V[1], L, tau)
        around = kinematics.pose_at((1.0, -1.0, 0.3), 0.0, 2.0, L, tau)
        np.testing.assert_allclose(about.pose(t), around, rtol=0, atol=2e-15)
        np.testing.assert_allclose(
            profile.pose(t), expected, rtol=0, atol=2e-15
        )  # round-off (measured 2.2e-16)
    assert profile.pose(np.array([-1.0, 9.0])).tolist() == [
        [1.0, -1.0, 0.3], profile.pose(2.0).tolist()
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("a", "b"), [((1.0, 2.0), (2.0, 1.0)), ((-1.0, 1.0), (1.0, 1.0)), ((0.0, 0.0), (2.0, 0.5))]
)
def test_the_pose_of_a_blend_piece_is_eqs_5_to_7_integrated(a, b):
    """Speeds linear from a to b over 1.5 s (the ratio changes), then held: against RK4 of
    1000 steps (1e-11: RK4's own error, measured 9.1e-13 at the worst, 5.5e-14 at 2000
    steps: fourth order; the quadrature is at round-off)."""
    profile = _hand([0, 1.5, 2.5], [a, b, b], [0, 1], pose0=(0.5, 0.25, -0.4))
    a, b = np.array(a), np.array(b)

    def speeds(u):
        return a + (b - a) * min(u, 1.5) / 1.5

    for t in (0.6, 1.5, 2.5):
        expected = _rk4((0.5, 0.25, -0.4), speeds, t)
        np.testing.assert_allclose(profile.pose(t), expected, rtol=0, atol=1e-11)


def test_pose_keeps_the_shape_of_its_times():
    profile = _hand([0, 1], [V, V], [0])
    assert profile.pose(np.zeros((2, 3))).shape == (2, 3, 3)
    assert profile.pose(0.5).shape == (3,)


@pytest.mark.parametrize(
    ("a", "b", "direction", "s_a", "s_b"),
    [
        ((1.0, 2.0), (2.0, 4.0), (0.5, 1.0), 2.0, 4.0),
        ((0.0, 0.0), (-2.0, 1.0), (-1.0, 0.5), 0.0, 2.0),
        ((-2.0, 1.0), (0.0, 0.0), (-1.0, 0.5), 2.0, 0.0),  # b at rest: a sets the direction
        ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0), 0.0, 0.0),
        ((1.0, 2.0), (2.0, 4.000001), None, 0.0, 0.0),  # not one ratio
        ((1.0, 2.0), (2.000001, 4.0), None, 0.0, 0.0),
        ((1.0, 2.0 + 1e-10), (2.0, 4.0), None, 0.0, 0.0),  # off by more than 1e-12 of 4
        ((1.0, 2.0 + 1e-12), (2.0, 4.0), (0.5, 1.0), 2.0 + 1e-12, 4.0),  # within it
        ((0.0, 1.0), (0.0, 2.0), (0.0, 1.0), 1.0, 2.0),  # the right wheel alone sets the scale
    ],
)
def test_common_direction(a, b, direction, s_a, s_b):
    d, got_a, got_b = profiles._common_direction(np.array(a), np.array(b))
    assert (None if d is None else d.tolist()) == (None if direction is None else list(direction))
    assert (got_a, got_b) == (s_a, s_b)


def test_closest_approach_of_a_straight_line():
    """P drives x from 0 to 4 m along y = 0: a point 0.3 m off the line is 0.3 m away, one past
    the end as far as the end."""
    profile = _hand([0, 2], [[2, 2], [2, 2]], [0])
    got = profile.closest_approach(np.array([[1.2345, 0.3], [5.0, 0.0], [-3.0, -4.0]]))
    # 1e-9: the fine samples are 4e-5 m apart, so the nearest is up to sqrt(0.3^2 + 2e-5^2)
    # - 0.3 = 6.7e-10 m farther than the line (measured 6.7e-10)
    np.testing.assert_allclose(got, [0.3, 1.0, 5.0], rtol=0, atol=1e-9)
    # 5 samples 1 m apart, then 201 around the nearest (x = 1 m), 1 cm apart: 1.23 m is the
    # nearest of those
    near = profile.closest_approach([[1.2345, 0.0]], samples=5)
    assert near.shape == (1,) and near[0] == pytest.approx(0.0045, abs=1e-12)
    # by default 1001 samples (4 mm apart), then 201 (40 um apart) around the nearest (1.236 m):
    # 1.2345 m falls half-way between two of those
    default = profile.closest_approach([[1.2345, 0.0]])
    assert default[0] == pytest.approx(2e-5, abs=1e-12)
