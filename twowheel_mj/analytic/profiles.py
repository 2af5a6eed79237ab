"""Motion profiles: the wheel-speed commands a program is driven with, and their exact kinematics.

A step command into torque-limited servos saturates both wheels: they accelerate equally, the
vehicle runs straight until the slower wheel reaches its speed, and the circle is shifted. If
instead both wheel speeds follow one scale, V(t) = s(t) (V_L, V_R), the ratio V_L / V_R, hence
R, never changes: the path is the paper's circle from the first centimetre, only traversed
later. Eqs. (5)-(7) stay exact with t replaced by the command time

    tau(t) = integral_0^t s(u) du          (tau = t^2 / (2 T_r) during a linear ramp of T_r)

and with an acceleration limit below what the torque limit and friction allow, the servos never
saturate and the physics follows that kinematics.

A `CommandProfile` is the command as a piecewise-linear function of time: knots (t_i, V_L, V_R),
linear in between (equal knot times make a jump). Profiles:

- ``"ramp"``: every wheel contact point accelerates at most ``max_accel`` (m/s^2).
- ``"step"``: each segment's speeds from its first physics step (the servo's torque limit sets
  the start): the paper's idealisation, kept for comparison.
- ``"scurve"``: the ramps jerk-limited: the scale s(t) rises with jerk ``max_jerk`` (m/s^3 at
  the faster wheel) to the acceleration ``max_accel``, holds it, and eases off with the same
  jerk, so the commanded acceleration never jumps. Still ratio-preserving (one scale for both
  wheels), with the stop transition only. A ramp of the scale by dp lasts
  T(dp) = dp / a + a / j (a = A / V, j = J / V; 2 sqrt(dp / j) when dp < a^2 / j), and is
  symmetric about its middle, so it covers dp T / 2 of command time like a linear ramp of
  T: tau is the ramp's with T_r replaced by T, and between knots the speed is quadratic,
  tau cubic (closed form).

Transitions between segments (ramp profile):

- ``"stop"``: each segment ramps up from rest and down to rest, ratio-preserving; its command
  time sums to its planned duration, so its distance and angle, hence every waypoint, are
  exactly as planned. A segment shorter than its ramp gets a triangle with a lower peak.
- ``"blend"``: wheel speeds move linearly from one segment's to the next's over
  max |Delta V| / max_accel, centred on the boundary; no halt. Each wheel's integral is kept,
  so a turn keeps its angle; the path cuts corners, and the straights' durations are planned
  (`_planned_blend_durations`) so that it leaves each corner on the next planned line and ends
  on the planned end point. A corner into a spin is cut by design (76.3 mm on the bow-tie;
  `CommandProfile.closest_approach` measures it).

Starts: ``"rest"`` ramps the first segment up from rest; ``"at-speed"`` starts the vehicle in the
first segment's steady motion (`twowheel_mj.physics.engines.SingleEngine.set_motion`), with no
ramp-up.
Ends: ``"rest"`` ramps the last segment down to rest; ``"at-speed"`` ends the run while it still
holds its speeds (a single drive, as the paper's simulations), so nothing brakes.

ROS 2 ``diff_drive_controller`` bounds the twist instead: ``linear.x.max_acceleration`` (m/s^2
of V_P) and ``angular.z.max_acceleration`` (rad/s^2 of omega). Our per-wheel limit A bounds
both: a wheel's acceleration is a_P -+ alpha L, so setting ``linear.x.max_acceleration = A`` and
``angular.z.max_acceleration = A / L`` admits every ramp of ours (a ratio-preserving ramp
reaches at most A at the faster wheel), while ROS' bounds alone allow a wheel up to 2 A.
ROS' jerk limits (``max_jerk``) are the ``"scurve"`` profile's ``max_jerk`` (of the faster wheel).

The physics is compared with the kinematics of the command actually sent: the per-step
staircase `schedule` returns, composed exactly by
`twowheel_mj.analytic.kinematics.integrate_pieces`.
`CommandProfile.pose` is the continuous form (closed form in tau for ratio-preserving pieces,
Gauss-Legendre quadrature for blends); the two agree to O(dt^2) at every step boundary. A
run's last sample holds the state one physics step before its end (the sensors read one step
late, `twowheel_mj.physics.loop`): a run that ends at speed is compared with `pose` at that
sample's own time (``Trajectory.t[-1]``), not at ``duration`` (V dt apart: 16 mm at 8 m/s).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.segments import Program
from twowheel_mj.utils.inputs import choice, finite_number

__all__ = [
    "PROFILES",
    "STARTS",
    "TRANSITIONS",
    "CommandProfile",
    "profile_program",
]

PROFILES = ("ramp", "step", "scurve")
TRANSITIONS = ("stop", "blend")
STARTS = ("rest", "at-speed")

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(16)
"""16-point Gauss-Legendre rule: exact for polynomials of degree 31; a blend's heading is a
quadratic in t, so cos/sin of it over one sub-interval are resolved to round-off."""

DEFAULT_JERK_TIME = 0.1
"""The S-curve's default jerk phase (s): max_jerk = max_accel / 0.1 s, 50 steps of 2 ms, slow
against the servo's speed loop (5 steps) so the commanded acceleration builds up smoothly."""

_QUADRATURE_SPLITS = 64
"""Sub-intervals per blend piece for the quadrature (keeps each one's turn far below 1 rad)."""


@dataclasses.dataclass(frozen=True)
class CommandProfile:
    """Wheel-speed commands as a piecewise-linear function of time, for one program.

    Attributes:
      times: knot times (s), shape (M,), non-decreasing; equal neighbours make a jump.
      speeds: (V_L, V_R) at the knots (m/s), shape (M, 2).
      bends: per interval, q (m/s^3) of the quadratic term q u (u - w) added to the linear
        interpolation (u the time into the interval, w its width), shape (M - 1, 2); None for
        none (piecewise-linear: ramp, step, blend). An S-curve's jerk phases have q = +-J / 2.
      segment: program segment of each interval [times[i], times[i + 1]), shape (M - 1,).
      segment_ends: time each segment's command ends (s), shape (n_segments,).
      half_width: L the program was planned for (m).
      pose0: initial pose of P (x m, y m, theta rad).
      profile, transition, start: how it was made (see the module docstring).
      max_accel: the wheel acceleration limit (m/s^2); inf for ``"step"``.
    """

    times: np.ndarray
    speeds: np.ndarray
    segment: np.ndarray
    segment_ends: np.ndarray
    half_width: float
    pose0: tuple[float, float, float]
    profile: str
    transition: str
    start: str
    max_accel: float
    bends: np.ndarray | None = None
    max_jerk: float = math.inf

    @property
    def duration(self) -> float:
        """When the last command ends (s)."""
        return float(self.times[-1])

    @property
    def initial_speeds(self) -> tuple[float, float]:
        """(V_L, V_R) the vehicle moves at when the run starts (m/s): zero from rest, the first
        segment's at speed (the step profile's first command is a jump from rest)."""
        if self.start == "rest":
            return 0.0, 0.0
        return float(self.speeds[0, 0]), float(self.speeds[0, 1])

    def speeds_at(self, t: np.ndarray) -> np.ndarray:
        """Commanded (V_L, V_R) (m/s) at times t (s), shape t.shape + (2,); right-continuous
        at a jump."""
        t = np.asarray(t, dtype=float)
        index = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        t0, t1 = self.times[index], self.times[index + 1]
        width = t1 - t0
        frac = np.where(width > 0, (t - t0) / np.where(width > 0, width, 1.0), 1.0)
        frac = np.clip(frac, 0.0, 1.0)[..., None]
        value = self.speeds[index] + frac * (self.speeds[index + 1] - self.speeds[index])
        if self.bends is not None:
            u = frac * width[..., None]
            value = value + self.bends[index] * u * (u - width[..., None])
        return value

    def slope_at(self, t: np.ndarray) -> np.ndarray:
        """Rate of change of the commanded (V_L, V_R) (m/s^2) at times t (s), shape
        t.shape + (2,); right-continuous at a knot (0 across a jump's zero-width interval)."""
        t = np.asarray(t, dtype=float)
        index = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        width = (self.times[index + 1] - self.times[index])[..., None]
        rise = self.speeds[index + 1] - self.speeds[index]
        slope = np.where(width > 0, rise / np.where(width > 0, width, 1.0), 0.0)
        if self.bends is not None:
            u = np.clip(t[..., None] - self.times[index][..., None], 0.0, width)
            slope = slope + self.bends[index] * (2.0 * u - width)
        return slope

    def segment_at(self, t: np.ndarray) -> np.ndarray:
        """The program segment each time t (s) falls in (a knot belongs to the interval after
        it), shape t.shape, int."""
        interval = np.searchsorted(self.times, np.asarray(t, dtype=float), side="right") - 1
        return self.segment[np.clip(interval, 0, len(self.segment) - 1)]

    def schedule(self, timestep: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The per-physics-step staircase: (starts (K + 1,), speeds (K, 2) m/s, segment (K,)).

        Step n (time [n dt, (n + 1) dt)) gets the command at its midpoint: for a linear ramp
        that holds the step's exact mean, so the staircase's command time equals tau at every
        step boundary; an S-curve's quadratic pieces add their q dt^2 / 12 to it (their exact
        mean too, for a step within one piece). Runs of equal commands within a segment are
        one piece.
        """
        steps = int(round(self.duration / timestep))
        mid = (np.arange(steps) + 0.5) * timestep
        speeds = self.speeds_at(mid)
        if self.bends is not None:
            interval = np.searchsorted(self.times, mid, side="right") - 1
            interval = np.clip(interval, 0, len(self.times) - 2)
            speeds = speeds + self.bends[interval] * timestep**2 / 12.0
        segment = self.segment_at(mid)
        if steps == 0:  # no physics step: one empty piece, so the run is its settled sample
            return np.zeros(2, dtype=np.int64), self.speeds[:1].copy(), self.segment[:1].copy()
        change = np.any(speeds[1:] != speeds[:-1], axis=1) | (segment[1:] != segment[:-1])
        first = np.concatenate([[0], np.flatnonzero(change) + 1])
        starts = np.append(first, steps).astype(np.int64)
        return starts, speeds[first], segment[first]

    def pose(self, t: np.ndarray) -> np.ndarray:
        """Kinematics of this (continuous) command at times t (s), shape t.shape + (3,).

        Ratio-preserving pieces use eqs. (5)-(7) with the command time tau (closed form);
        others (blends) integrate eqs. (5)-(7) by Gauss-Legendre quadrature.
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        knots = self._knot_poses()
        index = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        flat_t, flat_i = t.ravel(), index.ravel()
        out = np.array([self._advance(knots[i], i, ti - self.times[i])
                        for ti, i in zip(flat_t, flat_i, strict=True)])  # fmt: skip
        return out.reshape(t.shape + (3,))

    def closest_approach(self, points: np.ndarray, *, samples: int = 1001) -> np.ndarray:
        """How close this command's kinematic path of P comes to each point (x, y) (m), shape
        (N,): the path sampled at ``samples`` even times, then around the nearest sample at
        1/100 of that spacing (m; a blend's corner cut is its value at a waypoint)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        t = np.linspace(0.0, self.duration, samples)
        xy = self.pose(t)[:, :2]
        spacing = self.duration / (samples - 1)
        out = []
        for point in points:
            best = t[int(np.argmin(np.linalg.norm(xy - point, axis=1)))]
            fine = np.linspace(best - spacing, best + spacing, 201)
            out.append(np.min(np.linalg.norm(self.pose(fine)[:, :2] - point, axis=1)))
        return np.array(out)

    def _knot_poses(self) -> np.ndarray:
        """The pose at the start of each interval, shape (M - 1, 3)."""
        poses = [np.asarray(self.pose0, dtype=float)]
        for i in range(len(self.times) - 2):  # (the pose after the last one is not needed)
            poses.append(self._advance(poses[-1], i, self.times[i + 1] - self.times[i]))
        return np.stack(poses)

    @functools.cached_property
    def _directions(self) -> list[tuple]:
        """`_common_direction` of every interval, once: `pose` asks it for each time it is
        given (an environment's reference: thousands of times in a few intervals)."""
        return [_common_direction(self.speeds[i], self.speeds[i + 1])
                for i in range(len(self.times) - 1)]  # fmt: skip

    def _advance(self, pose: np.ndarray, i: int, dt: float) -> np.ndarray:
        """Pose after ``dt`` s into interval ``i`` from ``pose`` at its start."""
        width = self.times[i + 1] - self.times[i]
        if width <= 0.0 or dt <= 0.0:
            return pose
        a, b = self.speeds[i], self.speeds[i + 1]
        direction, s0, s1 = self._directions[i]
        if direction is not None:
            tau = s0 * dt + (s1 - s0) * dt * dt / (2.0 * width)
            if self.bends is not None and np.any(self.bends[i]):
                k = int(np.argmax(np.abs(direction)))
                bend = self.bends[i, k] / direction[k]  # q of the scale (1/s^2)
                tau += bend * (dt**3 / 3.0 - width * dt * dt / 2.0)  # integral of q u (u - w)
            # `kinematics.pose_at` of the direction's wheel speeds, its checks made once: the
            # knots, speeds and half width are this profile's own, checked when it was made
            v_left, v_right = float(direction[0]), float(direction[1])
            speed = kinematics._center_speed(v_left, v_right)
            rate = kinematics._yaw_rate(v_left, v_right, self.half_width)
            return kinematics._arc(pose, speed, rate, tau)
        return _quadrature(pose, a, b, width, dt, self.half_width)


def _common_direction(a: np.ndarray, b: np.ndarray):
    """(direction, s_a, s_b) with a = s_a d and b = s_b d when a and b are parallel (a ramp of
    one ratio), else (None, 0, 0)."""
    ref = b if np.any(b) else a
    if not np.any(ref):
        return ref, 0.0, 0.0
    scale = float(np.max(np.abs(ref)))
    d = ref / scale
    k = int(np.argmax(np.abs(d)))
    s_a, s_b = a[k] / d[k], b[k] / d[k]
    # b is s_b d by construction (d is b's direction, or b is zero): only a needs checking
    if np.allclose(a, s_a * d, rtol=0, atol=1e-12 * scale):
        return d, float(s_a), float(s_b)
    return None, 0.0, 0.0


def _quadrature(pose, a, b, width: float, dt: float, half_width: float) -> np.ndarray:
    """Eqs. (5)-(7) integrated over [0, dt] with speeds linear from a (at 0) to b (at width)."""
    slope = (b - a) / width
    x0, y0, theta0 = (float(v) for v in pose)
    w0 = (a[1] - a[0]) / (2.0 * half_width)
    w1 = (slope[1] - slope[0]) / (2.0 * half_width)

    def heading(u):
        return theta0 + w0 * u + 0.5 * w1 * u * u

    edges = np.linspace(0.0, dt, _QUADRATURE_SPLITS + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    u = 0.5 * (hi - lo) * _GAUSS_NODES + 0.5 * (hi + lo)
    w = 0.5 * (hi - lo) * _GAUSS_WEIGHTS
    v = 0.5 * (a[0] + a[1]) + 0.5 * (slope[0] + slope[1]) * u
    th = heading(u)
    return np.array([x0 + np.sum(w * v * np.cos(th)), y0 + np.sum(w * v * np.sin(th)),
                     heading(dt)])  # fmt: skip


def profile_program(
    program: Program,
    *,
    profile: str = "ramp",
    transition: str = "stop",
    start: str = "rest",
    end: str = "rest",
    max_accel: float | None = None,
    max_jerk: float | None = None,
) -> CommandProfile:
    """The commands that drive ``program``: its segments under a motion profile.

    Args:
      program: the plan (segments, L, pose0).
      profile: ``"ramp"`` (acceleration-limited) or ``"step"`` (the paper's jumps).
      transition: ``"stop"`` or ``"blend"`` between segments (ramp profile; see the module
        docstring).
      start: ``"rest"`` or ``"at-speed"`` (the vehicle starts in segment 0's steady motion).
      end: ``"rest"`` (ramp down to rest) or ``"at-speed"`` (the last segment's speeds hold to
        its end, as the paper's single-segment runs: no braking).
      max_accel: most acceleration of either wheel's contact point (m/s^2, > 0); needed for
        the ramp and S-curve profiles.
      max_jerk: most jerk of either wheel's contact point (m/s^3, > 0) for ``"scurve"``;
        default `DEFAULT_JERK_TIME`: 10 max_accel per s, a jerk phase of 0.1 s.

    Raises:
      ValueError: an unknown option, a missing or bad ``max_accel``, or a segment too short for
        the transition asked (named, with what to change).
    """
    choice("profile", profile, PROFILES)
    choice("transition", transition, TRANSITIONS)
    choice("start", start, STARTS)
    choice("end", end, STARTS)
    if not isinstance(program, Program):
        raise ValueError(f"program must be a Program, got {type(program).__name__}")
    speeds = np.array([(s.v_left, s.v_right) for s in program.segments], dtype=float)
    durations = np.array([s.duration for s in program.segments], dtype=float)
    bends, jerk = None, math.inf
    if profile == "step":
        accel = math.inf
        times, knots, labels, ends = _step_knots(speeds, durations)
    elif profile == "scurve":
        if max_accel is None:
            raise ValueError("the scurve profile needs max_accel (m/s^2)")
        accel = finite_number("max_accel", max_accel, "m/s^2", minimum=0.0, strict=True)
        if max_jerk is None:
            jerk = accel / DEFAULT_JERK_TIME
        else:
            jerk = finite_number("max_jerk", max_jerk, "m/s^3", minimum=0.0, strict=True)
        if transition != "stop":
            raise ValueError(
                f"the scurve profile has the stop transition only, got transition {transition!r}"
            )
        times, knots, labels, ends, bends = _scurve_knots(
            speeds, durations, accel, jerk, at_speed=start == "at-speed",
            keep_going=end == "at-speed",
        )  # fmt: skip
    else:
        if max_accel is None:
            raise ValueError("the ramp profile needs max_accel (m/s^2)")
        accel = finite_number("max_accel", max_accel, "m/s^2", minimum=0.0, strict=True)
        options = {"at_speed": start == "at-speed", "keep_going": end == "at-speed"}
        if transition == "stop":
            times, knots, labels, ends = _stop_knots(speeds, durations, accel, **options)
        else:
            durations = _planned_blend_durations(program, speeds, durations, accel, **options)
            times, knots, labels, ends = _blend_knots(speeds, durations, accel, **options)
    return CommandProfile(
        times=np.asarray(times, dtype=float),
        speeds=np.asarray(knots, dtype=float).reshape(-1, 2),
        segment=np.asarray(labels, dtype=np.int64),
        segment_ends=np.asarray(ends, dtype=float),
        half_width=program.half_width,
        pose0=program.pose0,
        profile=profile,
        transition=transition,
        start=start,
        max_accel=accel,
        bends=None if bends is None else np.asarray(bends, dtype=float).reshape(-1, 2),
        max_jerk=jerk,
    )


def _step_knots(speeds: np.ndarray, durations: np.ndarray):
    times, knots, labels = [0.0], [speeds[0]], []
    t = 0.0
    for k, (v, d) in enumerate(zip(speeds, durations, strict=True)):
        if k:
            times.append(t)  # a jump: two knots at one time
            knots.append(v)
            labels.append(k)
        t += d
        times.append(t)
        knots.append(v)
        labels.append(k)
    return times, knots, labels, np.cumsum(durations)


def _stop_knots(
    speeds: np.ndarray, durations: np.ndarray, accel: float, *, at_speed: bool, keep_going: bool
):
    """Each segment: ramp up, hold, ramp down; command time = planned duration. With
    ``at_speed`` segment 0 starts at speed, with ``keep_going`` the last one ends at speed."""
    zero = np.zeros(2)
    times, knots, labels, ends = [0.0], [speeds[0] if at_speed else zero], [], []
    t = 0.0
    last = len(speeds) - 1
    for k, (v, d) in enumerate(zip(speeds, durations, strict=True)):
        top = float(np.max(np.abs(v)))
        ramp = top / accel
        up = not (k == 0 and at_speed)  # ramp up from rest at the start
        down = not (k == last and keep_going)  # ramp down to rest at the end
        if top == 0.0 or d == 0.0:  # a halt (or an empty segment): hold still
            points = [(t + d, v if not down else zero)]
        elif not up and not down:  # tau = d
            points = [(t + d, v)]
        elif not up:  # from speed: tau = (d - ramp/2) + ramp/2
            if d < ramp / 2:
                raise ValueError(
                    f"segments[0] lasts {d:.4g} s, too short to stop from speed at max_accel "
                    f"{accel:g} m/s^2 (needs {ramp / 2:.4g} s): raise max_accel or start at rest"
                )
            points = [(t + d - ramp / 2, v), (t + d + ramp / 2, zero)]
        elif not down:  # to speed: tau = ramp/2 + (d - ramp/2), or a ramp of peak p: p^2 ramp/2
            if d >= ramp / 2:
                points = [(t + ramp, v), (t + d + ramp / 2, v)]
            else:
                peak = math.sqrt(2 * d / ramp)
                points = [(t + peak * ramp, peak * v)]
        elif d >= ramp:  # trapezoid: tau = ramp/2 + (d - ramp) + ramp/2 = d
            points = [(t + ramp, v), (t + d, v), (t + d + ramp, zero)]
        else:  # triangle with peak p: tau = p^2 ramp = d
            peak = math.sqrt(d / ramp)
            points = [(t + peak * ramp, peak * v), (t + 2 * peak * ramp, zero)]
        for time, value in points:
            times.append(time)
            knots.append(value)
            labels.append(k)
        t = times[-1]
        ends.append(t)
    return times, knots, labels, ends


def _blend_knots(
    speeds: np.ndarray, durations: np.ndarray, accel: float, *, at_speed: bool, keep_going: bool
):
    """Linear blends of width max|dV| / accel centred on the planned boundaries."""
    n = len(speeds)
    zero = np.zeros(2)
    before = [speeds[0] if at_speed else zero, *speeds]  # speeds before each boundary
    after = [*speeds, speeds[-1] if keep_going else zero]
    widths = [float(np.max(np.abs(b - a))) / accel for a, b in zip(before, after, strict=True)]
    shift = widths[0] / 2  # the first ramp starts at t = 0
    bounds = shift + np.concatenate([[0.0], np.cumsum(durations)])
    for k in range(n):
        room = durations[k] - (widths[k] + widths[k + 1]) / 2
        if room < -1e-12:
            raise ValueError(
                f"segments[{k}] lasts {durations[k]:.4g} s, shorter than its blends "
                f"({(widths[k] + widths[k + 1]) / 2:.4g} s at max_accel {accel:g} m/s^2): use "
                "transition 'stop' or raise max_accel"
            )
    times, knots, labels = [0.0], [before[0]], []

    def knot(time: float, value: np.ndarray, label: int) -> None:
        times.append(time)
        knots.append(value)
        labels.append(min(max(label, 0), n - 1))  # the interval ending at this knot

    for k in range(n + 1):
        b, w = bounds[k], widths[k]
        if w == 0.0:  # same speeds on both sides: only the segment label changes here
            if 0 < k:
                knot(b, before[k], k - 1)
            continue
        if b - w / 2 > times[-1]:
            knot(b - w / 2, before[k], k - 1)  # hold the previous segment's speeds
        knot(b, (before[k] + after[k]) / 2, k - 1)  # the blend, split at the planned boundary
        knot(b + w / 2, after[k], k)
    ends = [*bounds[1:-1], times[-1]]
    return times, knots, labels, ends


_STEERABLE = 0.1
"""Smallest |sin| of the angle between a straight and the next one for the first to steer the
second onto its line (near-parallel lines, as the stadium's, cannot be)."""


def _planned_blend_durations(
    program: Program,
    speeds: np.ndarray,
    durations: np.ndarray,
    accel: float,
    *,
    at_speed: bool,
    keep_going: bool,
) -> np.ndarray:
    """Segment durations (s) for blends that keep the plan's lines.

    A blend turns while P still moves (into a spin, P's heading changes before it stops), so
    the path leaves a corner shifted sideways of the next planned line. Straights hold no
    heading to keep: lengthening one by a moves all that follows by a u (u its direction) and
    the next straight's line sideways by a sin(angle between them). So, in order, each straight
    takes (or gives) the time that puts the next straight back on its planned line, and the
    last straight the time that puts the end on the planned end point along it. The turns keep
    their durations, hence their angles, and a straight nearly parallel to the next one
    (|sin| < `_STEERABLE`, as the stadium's) keeps its own. Exact in one pass: each shift is
    linear and moves only what comes after it.
    """
    durations = durations.astype(float).copy()
    waypoints = program.waypoints()
    straights = [k for k, (v_left, v_right) in enumerate(speeds)
                 if v_left == v_right and v_left != 0.0]  # fmt: skip
    if not straights:
        return durations

    def pose_at(t: float, durations: np.ndarray) -> np.ndarray:
        times, knots, labels, _ = _blend_knots(
            speeds, durations, accel, at_speed=at_speed, keep_going=keep_going
        )
        profile = CommandProfile(
            times=np.asarray(times, dtype=float),
            speeds=np.asarray(knots, dtype=float).reshape(-1, 2),
            segment=np.asarray(labels, dtype=np.int64),
            segment_ends=np.zeros(len(speeds)),
            half_width=program.half_width,
            pose0=program.pose0,
            profile="ramp",
            transition="blend",
            start="at-speed" if at_speed else "rest",
            max_accel=accel,
        )
        return profile.pose(t)

    def middle(j: int, durations: np.ndarray) -> float:
        """A time inside straight j's hold (its middle, on the blend's timeline)."""
        widths = _blend_widths(speeds, accel, at_speed=at_speed, keep_going=keep_going)
        start = widths[0] / 2 + float(np.sum(durations[:j]))
        return start + durations[j] / 2

    for k, j in zip(straights[:-1], straights[1:], strict=True):
        heading_k, heading_j = waypoints[k, 2], waypoints[j, 2]
        sine = math.sin(heading_k - heading_j)  # u_k . n_j, n_j the left normal of line j
        if abs(sine) < _STEERABLE:
            continue
        pose = pose_at(middle(j, durations), durations)
        normal = np.array([-math.sin(heading_j), math.cos(heading_j)])
        side = float((pose[:2] - waypoints[j, :2]) @ normal)  # P's offset from line j (m)
        # a longer straight k (by dt, V_P signed) moves line j's offset by V_P dt sine
        durations[k] -= side / (sine * speeds[k, 0])
    last = straights[-1]
    speed = 0.5 * (speeds[last, 0] + speeds[last, 1])
    direction = np.array([math.cos(waypoints[last, 2]), math.sin(waypoints[last, 2])])
    widths = _blend_widths(speeds, accel, at_speed=at_speed, keep_going=keep_going)
    end = pose_at(widths[0] / 2 + float(np.sum(durations)) + widths[-1] / 2, durations)
    along = float((end[:2] - waypoints[-1, :2]) @ direction)  # past the end point (m)
    durations[last] -= along / speed
    return durations


def _blend_widths(speeds: np.ndarray, accel: float, *, at_speed: bool, keep_going: bool):
    """Each boundary's blend width (s): max |Delta V| / accel, the start and end included."""
    zero = np.zeros(2)
    before = [speeds[0] if at_speed else zero, *speeds]
    after = [*speeds, speeds[-1] if keep_going else zero]
    return [float(np.max(np.abs(b - a))) / accel for a, b in zip(before, after, strict=True)]


def _s_ramp(t: float, v: np.ndarray, s_from: float, s_to: float, a: float, j: float):
    """Knots of a jerk-limited change of the scale from ``s_from`` to ``s_to`` starting at t (s):
    [(time, speeds, bend of the interval ending there)], scale accel a (1/s), jerk j (1/s^2)."""
    rise = abs(s_to - s_from)
    sign = 1.0 if s_to >= s_from else -1.0
    if rise >= a * a / j:
        jerk_time, hold = a / j, rise / a - a / j
    else:
        jerk_time, hold = math.sqrt(rise / j), 0.0
    corner = 0.5 * j * jerk_time**2
    points = [(t + jerk_time, (s_from + sign * corner) * v, sign * 0.5 * j * v)]
    if hold > 0.0:
        points.append((t + jerk_time + hold, (s_to - sign * corner) * v, 0.0 * v))
    points.append((t + 2 * jerk_time + hold, s_to * v, -sign * 0.5 * j * v))
    return points


def _s_ramp_time(rise: float, a: float, j: float) -> float:
    """Duration (s) of a jerk-limited change of the scale by ``rise`` (see `_s_ramp`)."""
    return rise / a + a / j if rise >= a * a / j else 2.0 * math.sqrt(rise / j)


def _s_peak(tau: float, a: float, j: float) -> float:
    """The peak p < 1 of an S-curve up to p and straight back down covering command time tau
    (s): p T(p) = tau, T the ramp time of `_s_ramp_time`."""
    p = 0.5 * a * (-a / j + math.sqrt((a / j) ** 2 + 4.0 * tau / a))
    if p >= a * a / j:
        return p
    return (0.5 * tau * math.sqrt(j)) ** (2.0 / 3.0)


def _scurve_knots(
    speeds: np.ndarray,
    durations: np.ndarray,
    accel: float,
    jerk: float,
    *,
    at_speed: bool,
    keep_going: bool,
):
    """`_stop_knots` with jerk-limited ramps: each moving segment's scale rises 0 -> 1 (or a
    lower peak) and falls back, command time = planned duration."""
    zero = np.zeros(2)
    times, knots, labels, ends, bends = [0.0], [speeds[0] if at_speed else zero], [], [], []
    t = 0.0
    last = len(speeds) - 1
    for k, (v, d) in enumerate(zip(speeds, durations, strict=True)):
        top = float(np.max(np.abs(v)))
        up = not (k == 0 and at_speed)
        down = not (k == last and keep_going)
        if top == 0.0 or d == 0.0:
            points = [(t + d, v if not down else zero, zero)]
        else:
            a, j = accel / top, jerk / top  # of the scale
            ramp = _s_ramp_time(1.0, a, j)
            if not up and not down:
                points = [(t + d, v, zero)]
            elif not up:  # from speed: hold, then down
                if d < ramp / 2:
                    raise ValueError(
                        f"segments[0] lasts {d:.4g} s, too short to stop from speed at max_accel "
                        f"{accel:g} m/s^2 and max_jerk {jerk:g} m/s^3 (needs {ramp / 2:.4g} s): "
                        "raise them or start at rest"
                    )
                points = [(t + d - ramp / 2, v, zero), *_s_ramp(t + d - ramp / 2, v, 1, 0, a, j)]
            elif not down:  # up, then hold: tau = ramp / 2 + hold
                if d < ramp / 2:
                    peak = _s_peak(2.0 * d, a, j)
                    points = _s_ramp(t, v, 0.0, peak, a, j)
                else:
                    points = [*_s_ramp(t, v, 0, 1, a, j), (t + d + ramp / 2, v, zero)]
            elif d >= ramp:  # up, hold, down: tau = ramp / 2 + (d - ramp) + ramp / 2
                points = [*_s_ramp(t, v, 0, 1, a, j), (t + d, v, zero),
                          *_s_ramp(t + d, v, 1, 0, a, j)]  # fmt: skip
            else:  # up to a peak p and down: tau = p T(p) = d
                peak = _s_peak(d, a, j)
                half = _s_ramp_time(peak, a, j)
                points = [*_s_ramp(t, v, 0.0, peak, a, j), *_s_ramp(t + half, v, peak, 0, a, j)]
        for time, value, bend in points:
            times.append(time)
            knots.append(np.asarray(value, dtype=float))
            labels.append(k)
            bends.append(np.asarray(bend, dtype=float))
        t = times[-1]
        ends.append(t)
    return times, knots, labels, ends, bends
