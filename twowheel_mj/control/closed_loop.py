"""Closed-loop segments: end a constant-speed segment on what the robot senses, not on time.

The paper drives its programs open loop: segment k lasts the duration the kinematics gives
(eqs. 5-7). Here a segment may end instead on

- `Distance`: P has travelled this far since the segment began (m);
- `HeadingChange`: the heading has changed by this signed angle (rad, CCW > 0);
- `Arrive`: P is within a tolerance of a point, or has passed it (the point is abeam or behind);
- `Duration`: the segment's own duration (open loop, as the paper).

Conditions are measured from a reference (``reference``): "segment" measures from the judged
pose where the segment began (a literal "distance travelled, heading change"); "plan" measures
from where the plan says the segment begins - the planned cumulative path length and the planned
heading - so that the coast after one switch (the servo and traction lag: about 0.13 m and
0.11 rad on the paper vehicle) is taken off the next segment instead of piling up.
An `Arrive` is absolute either way.

With the ramp profile (the default) a moving segment ramps up at the acceleration limit and
brakes into its target: the braking curve is re-planned from the judged progress every step,
the command changes by at most max_accel dt a step both ways (its rate goes to the servo's
load feedforward, as an open-loop ramp's does), and the segment ends only when its condition
holds *and* its command is back at zero, so the next segment starts from rest, not on a
coasting vehicle. A target reached early (the vehicle ahead of its command) is braked on at the
limit, never cut.

With step commands a segment ended exactly on its target still coasts after the switch: the
servos are torque limited, so the paper vehicle takes about 0.4 s to stop a 1/1.8 rad/s spin and
overshoots by about 0.11 rad (measured, docs/odometry_calibration.md). Open-loop timing hides
this lag because it is symmetric (the next segment starts as late as the last one stops).
``stop_lead`` (s) anticipates it: a `Distance` or `HeadingChange` segment ends when its progress
plus the commanded rate (|V_P| or |omega|) times ``stop_lead`` reaches the target. 0 (default)
ends on the target itself. An `Arrive` takes no lead (its tolerance plays that role).

Each condition is judged either from the robot's wheel odometry (``judge="odometry"``: what a
robot knows, `twowheel_mj.control.odometry`) or from the simulator's ground truth
(``judge="truth"``: an
oracle, for comparison). The wheel speeds stay the segment's constant (V_L, V_R) - the paper's
controller - unless ``heading_gain`` is set: then a straight (V_L = V_R) holds its planned
heading theta* by the proportional correction

    omega_c = clip(k (theta* - theta_judged), -|V| / (2 L), +|V| / (2 L))
    (V_L, V_R) = (V - omega_c L, V + omega_c L)                       (eq. 7 inverted)

with theta_judged from the same judge. The clip keeps both wheels turning forwards. Off by
default: the default is the paper's pure constant-speed behaviour.

`closed_loop_program` derives the conditions from a `Program`: turning segments (omega != 0:
arcs, turns, spins, pivots) end on their planned heading change omega T, straights on their
path length |V_P| T (or, with ``straights="arrive"``, on arriving at their planned end point),
halts on their duration. A segment that has not met its condition after
``timeout_factor`` T + ``timeout_margin`` s is ended anyway and flagged in `ClosedLoopRun`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np

from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.control.odometry import Encoders, Odometry, OdometryParams
from twowheel_mj.physics.sim import check_program, simulate_controlled
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.utils.inputs import choice, finite_number

__all__ = [
    "JUDGES",
    "Arrive",
    "ClosedLoopRun",
    "ClosedLoopSegment",
    "Distance",
    "Duration",
    "EndCondition",
    "HeadingChange",
    "Judge",
    "closed_loop_program",
    "simulate_closed_loop",
]

Judge = Literal["odometry", "truth"]
JUDGES = ("odometry", "truth")


@dataclasses.dataclass(frozen=True)
class Duration:
    """End after the segment's own duration (s): the paper's open-loop behaviour."""


@dataclasses.dataclass(frozen=True)
class Distance:
    """End when P has travelled ``distance`` (m, >= 0) since the segment began."""

    distance: float

    def __post_init__(self) -> None:
        value = finite_number("distance", self.distance, "m", minimum=0.0)
        object.__setattr__(self, "distance", value)


@dataclasses.dataclass(frozen=True)
class HeadingChange:
    """End when the heading has changed by ``change`` (rad, signed, CCW > 0) since the start."""

    change: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "change", finite_number("change", self.change, "rad"))


@dataclasses.dataclass(frozen=True)
class Arrive:
    """End when P is within ``tolerance`` (m) of ``point`` (x, y) (m), or has passed it.

    "Passed" means the point lies abeam or behind P along the direction of travel, so a run
    that misses the tolerance circle still ends at its closest approach.
    """

    point: tuple[float, float]
    tolerance: float = 0.05

    def __post_init__(self) -> None:
        point = tuple(self.point) if np.ndim(self.point) == 1 else ()
        if len(point) != 2:
            raise ValueError(f"point must be (x, y) in m, got {self.point!r}")
        point = tuple(finite_number(f"point[{i}]", v, "m") for i, v in enumerate(point))
        object.__setattr__(self, "point", point)
        tol = finite_number("tolerance", self.tolerance, "m", minimum=0.0, strict=True)
        object.__setattr__(self, "tolerance", tol)


EndCondition = Duration | Distance | HeadingChange | Arrive


@dataclasses.dataclass(frozen=True)
class ClosedLoopSegment:
    """A constant-speed segment with the condition that ends it.

    Attributes:
      segment: the wheel speeds (and the planned duration, for `Duration` and timeouts).
      end: what ends it.
      hold_heading: planned heading theta* (rad) a heading-hold keeps on this segment; None
        for none (only straights get one from `closed_loop_program`).
    """

    segment: Segment
    end: EndCondition
    hold_heading: float | None = None


def closed_loop_program(
    program: Program,
    *,
    straights: Literal["distance", "arrive"] = "distance",
    arrive_tolerance: float = 0.05,
    heading_hold: bool = False,
) -> tuple[ClosedLoopSegment, ...]:
    """The end conditions the plan implies, segment by segment (see the module docstring).

    Args:
      program: the open-loop program.
      straights: end straights on their path length ("distance") or on reaching their planned
        end point ("arrive", within ``arrive_tolerance`` m).
      arrive_tolerance: capture radius for "arrive" (m).
      heading_hold: give straights their planned heading to hold (used when the run has a
        ``heading_gain``).

    Raises:
      ValueError: an unknown ``straights``.
    """
    choice("straights", straights, ("distance", "arrive"))
    waypoints = program.waypoints()
    out = []
    for i, segment in enumerate(program.segments):
        rate = segment.yaw_rate(program.half_width)
        speed = segment.center_speed()
        hold = None
        if rate != 0.0:
            end: EndCondition = HeadingChange(rate * segment.duration)
        elif speed != 0.0:
            if straights == "arrive":
                end = Arrive(tuple(waypoints[i + 1, :2]), arrive_tolerance)
            else:
                end = Distance(abs(speed) * segment.duration)
            hold = float(waypoints[i, 2]) if heading_hold else None
        else:
            end = Duration()
        out.append(ClosedLoopSegment(segment, end, hold))
    return tuple(out)


class _Tracker:
    """Heading unwrapping and path length of the true pose, step by step."""

    def __init__(self, pose: tuple[float, float, float], theta0: float):
        self.x, self.y = pose[0], pose[1]
        # Unwrap the first yaw reading to the branch of the planned initial heading.
        self.theta = pose[2] + 2.0 * math.pi * round((theta0 - pose[2]) / (2.0 * math.pi))
        self.distance = 0.0

    def update(self, pose: tuple[float, float, float]) -> None:
        self.distance += math.hypot(pose[0] - self.x, pose[1] - self.y)
        self.x, self.y = pose[0], pose[1]
        self.theta += math.remainder(pose[2] - self.theta, 2.0 * math.pi)


class _SegmentController:
    """The `twowheel_mj.physics.sources.Controller` for a closed-loop program (pure Python floats:
    it runs after every physics step)."""

    def __init__(
        self,
        segments: tuple[ClosedLoopSegment, ...],
        *,
        judge: Judge,
        odometry: OdometryParams,
        seed: int | None,
        wheel_radius: float,
        half_width: float,
        timestep: float,
        heading_gain: float | None,
        theta0: float,
        pose0: tuple[float, float, float],
        timeout_factor: float,
        timeout_margin: float,
        planned_starts: list[tuple[float, float]] | None,
        stop_lead: float,
        accel: float | None = None,
    ):
        self._lead = stop_lead
        self._met = False  # the running segment's condition held on the latest reading
        self._last = (0.0, 0.0)  # the last command (rad/s)
        self.command_rate: tuple[float, float] | None = None
        self._accel = accel
        self._scale = 0.0
        self._tau = 0.0
        self.segments = segments
        self._planned_starts = planned_starts
        self.judge = judge
        self.segment = 0
        self._params = odometry
        self._encoders = Encoders(odometry, seed=seed)
        self._odometry: Odometry | None = None
        self._truth: _Tracker | None = None
        self._pose0 = pose0
        self._theta0 = theta0
        self._radius = wheel_radius
        self._half_width = half_width
        # Each segment's omega (eq. 7), once: the end checks read it every physics step.
        self._yaw_rates = [item.segment.yaw_rate(half_width) for item in self.segments]
        self._dt = timestep
        self._gain = heading_gain
        self._timeout_factor = timeout_factor
        self._timeout_margin = timeout_margin
        self._time = 0.0
        self._start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # time, distance, heading
        self.end_times: list[float] = []
        self.timed_out: list[bool] = []
        self.done = False
        self._odometry_log: list[tuple[float, float, float]] = []

    # What the judge sees ----------------------------------------------------------------
    def _judged(self) -> tuple[float, float, float, float]:
        """(x, y, theta, distance) as the judge knows them."""
        if self.judge == "truth":
            t = self._truth
            return t.x, t.y, t.theta, t.distance
        o = self._odometry
        return o.pose[0], o.pose[1], o.pose[2], o.distance

    def odometry_log(self) -> np.ndarray:
        """Odometry pose after each observed step (x m, y m, theta rad), shape (steps + 1, 3)."""
        return np.array(self._odometry_log)

    # Segment logic ------------------------------------------------------------------------
    def _begin_segment(self) -> None:
        if self._planned_starts is not None:
            distance, theta = self._planned_starts[self.segment]
        else:
            _, _, theta, distance = self._judged()
        self._start = (self._time, distance, theta)
        self._scale = 0.0
        self._met = False
        self._tau = 0.0  # command time the ramp has covered in this segment (s)

    def _condition_met(self) -> bool:
        """Whether the running segment's end condition holds on the latest reading."""
        item = self.segments[self.segment]
        x, y, theta, distance = self._judged()
        t0, d0, theta_start = self._start
        elapsed = self._time - t0
        end = item.end
        segment = item.segment
        if isinstance(end, Distance):
            lead = abs(segment.center_speed()) * self._lead
            return distance - d0 + lead >= end.distance
        if isinstance(end, HeadingChange):
            lead = abs(self._yaw_rates[self.segment]) * self._lead
            progress = math.copysign(1.0, end.change) * (theta - theta_start)
            return progress + lead >= abs(end.change)
        if isinstance(end, Arrive):
            dx, dy = end.point[0] - x, end.point[1] - y
            if math.hypot(dx, dy) <= end.tolerance:
                return True
            direction = math.copysign(1.0, item.segment.center_speed() or 1.0)
            return direction * (dx * math.cos(theta) + dy * math.sin(theta)) <= 0.0
        if self._ramped(segment):  # a ramped segment lasts its command time, ramps included
            return self._tau >= segment.duration - 1e-12
        return elapsed >= item.segment.duration - 0.5 * self._dt

    def _finished(self) -> bool:
        """The condition holds and, when ramped, the command has come down to zero: a ramped
        segment that reaches its target still moving brakes on at the limit first, so the next
        segment never starts on a moving command."""
        self._met = self._condition_met()
        ramped = self._ramped(self.segments[self.segment].segment)
        return self._met and (not ramped or self._scale == 0.0)

    def _ramped(self, segment: Segment) -> bool:
        return self._accel is not None and (segment.v_left != 0.0 or segment.v_right != 0.0)

    def _remaining(self) -> float:
        """Command time left in the running segment (s): what is left of its condition over
        the rate it is covered at full speed (|V_P| or |omega|). A sensed condition takes off
        the step in flight, which the reading (one step late) does not show yet."""
        item = self.segments[self.segment]
        x, y, theta, distance = self._judged()
        t0, d0, theta_start = self._start
        end, segment = item.end, item.segment
        speed, rate = abs(segment.center_speed()), abs(self._yaw_rates[self.segment])
        in_flight = self._scale * self._dt
        if isinstance(end, Distance) and speed > 0:
            return (end.distance - (distance - d0)) / speed - in_flight
        if isinstance(end, HeadingChange) and rate > 0:
            progress = math.copysign(1.0, end.change) * (theta - theta_start)
            return (abs(end.change) - progress) / rate - in_flight
        if isinstance(end, Arrive) and speed > 0:
            direction = math.copysign(1.0, segment.center_speed() or 1.0)
            along = (end.point[0] - x) * math.cos(theta) + (end.point[1] - y) * math.sin(theta)
            return direction * along / speed - in_flight
        if self._ramped(segment):
            return segment.duration - self._tau
        return segment.duration - (self._time - t0)

    def _ramp_scale(self, top: float) -> float:
        """The speed scale s (0..1 of the segment's speeds) of a ramp that stops on the target.

        Per step s changes by at most eps = dt / T_r (T_r = top speed / max_accel), up or down:
        the acceleration limit holds both ways. Below that, s is at most the largest next
        value from which a staircase down by eps a step covers no more than the command time
        tau still left, k eps with eps dt k (k + 1) / 2 = tau:

            s_stop = (sqrt(dt^2 / 4 + 2 T_r tau) - dt / 2) / T_r

        re-planned from the judged progress every step, so the command reaches zero on the
        target. Once the condition holds s brakes on by eps a step to zero (the target was
        reached early); while it does not, s stays >= eps (creeping to a target the physics
        fell short of).
        """
        ramp = top / self._accel
        eps = self._dt / ramp
        if self._met:
            self._scale = max(self._scale - eps, 0.0)
        else:
            remaining = self._remaining()
            stop = (math.sqrt(0.25 * self._dt**2 + 2.0 * ramp * max(remaining, 0.0))
                    - 0.5 * self._dt) / ramp  # fmt: skip
            target = min(1.0, self._scale + eps, max(stop, eps))
            self._scale = max(target, self._scale - eps)
        self._tau += self._scale * self._dt
        return self._scale

    def _timed_out(self) -> bool:
        limit = self._timeout_factor * self.segments[self.segment].segment.duration
        return self._time - self._start[0] >= limit + self._timeout_margin

    def _advance(self) -> None:
        """End segments while their condition holds (zero-length ones end at once)."""
        while not self.done:
            finished = self._finished()
            timed_out = not finished and self._timed_out()
            if not (finished or timed_out):
                return
            self.end_times.append(self._time)
            self.timed_out.append(timed_out)
            if self.segment + 1 == len(self.segments):
                self.done = True
                return
            self.segment += 1
            self._begin_segment()

    def observe(
        self, time: float, pose: tuple[float, float, float], wheel_angle: tuple[float, float]
    ) -> bool:
        self._time = time
        reading = self._encoders.read(*wheel_angle)
        if self._odometry is None:
            self._odometry = Odometry(self._params, self._pose0, reading)
            self._truth = _Tracker(pose, self._theta0)
            self._begin_segment()
            self._advance()
            self._odometry_log.append(self._odometry.pose)
            return False
        self._odometry.update(*reading)
        self._truth.update(pose)
        self._odometry_log.append(self._odometry.pose)
        before = self.segment, self.done
        self._advance()
        return (self.segment, self.done) != before

    def command(self) -> tuple[float, float] | None:
        if self.done:
            return None
        item = self.segments[self.segment]
        v_left, v_right = item.segment.v_left, item.segment.v_right
        top = max(abs(v_left), abs(v_right))
        if self._accel is not None and top > 0:
            scale = self._ramp_scale(top)
            v_left, v_right = scale * v_left, scale * v_right
        if self._gain is not None and item.hold_heading is not None and v_left == v_right:
            error = math.remainder(item.hold_heading - self._judged()[2], 2.0 * math.pi)
            limit = abs(v_left) / (2.0 * self._half_width)
            correction = max(-limit, min(limit, self._gain * error)) * self._half_width
            v_left, v_right = v_left - correction, v_right + correction
        ctrl = v_left / self._radius, v_right / self._radius
        if self._accel is not None:  # the ramp's rate, for the servo's feedforward
            last, dt = self._last, self._dt
            self.command_rate = ((ctrl[0] - last[0]) / dt, (ctrl[1] - last[1]) / dt)
        self._last = ctrl
        return ctrl


@dataclasses.dataclass(frozen=True)
class ClosedLoopRun:
    """A closed-loop run and how each segment ended.

    Attributes:
      trajectory: the samples, with ``trajectory.odometry`` the robot's dead-reckoned pose.
      end_times: time each segment ended (s), shape (n_segments,).
      timed_out: per segment, True if it was ended by the timeout, not by its condition.
      judge: "odometry" or "truth".
    """

    trajectory: Trajectory
    end_times: np.ndarray
    timed_out: tuple[bool, ...]
    judge: str


def simulate_closed_loop(
    program: Program,
    *,
    vehicle: Vehicle,
    judge: Judge = "odometry",
    segments: tuple[ClosedLoopSegment, ...] | None = None,
    odometry: OdometryParams | None = None,
    heading_gain: float | None = None,
    reference: Literal["plan", "segment"] = "plan",
    stop_lead: float = 0.0,
    profile: str = "ramp",
    max_accel: float | None = None,
    seed: int | None = 0,
    record_every: int = 5,
    timeout_factor: float = 3.0,
    timeout_margin: float = 2.0,
) -> ClosedLoopRun:
    """Drive ``program`` on the MuJoCo vehicle, each segment ending on its condition.

    Args:
      program: the plan (pose0, L, wheel speeds, planned durations).
      vehicle: the built vehicle; its nominal ``wheel_radius`` turns speeds into commands.
      judge: "odometry" (the robot's encoders) or "truth" (the simulator's pose of P).
      segments: the conditions; default `closed_loop_program` (heading hold on straights
        when ``heading_gain`` is given).
      odometry: the robot's beliefs and encoders; default nominal (the vehicle's nominal
        wheel radius for both wheels, the program's L, exact encoders).
      heading_gain: k of the heading hold on straights (1/s, > 0); None: pure constant speed.
      reference: measure the conditions from the planned segment start ("plan") or from the
        judged pose where the segment began ("segment"); see the module docstring.
      stop_lead: anticipation of the coast after a switch (s, >= 0); see the module docstring.
        Needed only with ``profile="step"``.
      profile: ``"ramp"`` (default): each segment ramps up at ``max_accel`` and ramps down into
        its target, the ramp re-planned from the judged progress every step and never steeper
        than ``max_accel``, so it ends on its condition with its command at zero; ``"step"``:
        the segment's speeds from its first step (the servos' torque limit sets the
        switches).
      max_accel: wheel acceleration limit of the ramp (m/s^2); default the vehicle's
        ``accel_limit``.
      seed: encoder noise seed.
      record_every: sample period (physics steps).
      timeout_factor, timeout_margin: a segment still running after
        ``timeout_factor`` x its planned duration + ``timeout_margin`` s is ended and flagged.

    Raises:
      ValueError: a bad argument (named), speeds beyond the servo range.
      SimulationError: as `twowheel_mj.physics.sim.simulate`.
    """
    choice("judge", judge, JUDGES)
    choice("reference", reference, ("plan", "segment"))
    check_program(program, vehicle)
    if heading_gain is not None:
        heading_gain = finite_number("heading_gain", heading_gain, "1/s", minimum=0, strict=True)
    stop_lead = finite_number("stop_lead", stop_lead, "s", minimum=0.0)
    if profile not in ("ramp", "step"):
        raise ValueError(f"profile must be 'ramp' or 'step', got {profile!r}")
    if profile == "ramp" and stop_lead > 0:
        raise ValueError(
            f"stop_lead = {stop_lead:g} s is for step commands: a ramp ends on its target by "
            "decelerating into it (use profile='step' with a stop lead)"
        )
    accel = None
    if profile == "ramp":
        accel = vehicle.params.accel_limit if max_accel is None else finite_number(
            "max_accel", max_accel, "m/s^2", minimum=0.0, strict=True)  # fmt: skip
    moving = [seg.duration for seg in program.segments if seg.v_left or seg.v_right]
    if moving and stop_lead >= min(moving):
        # a lead as long as a segment would end it before it moves (a closure of 0 from a
        # vehicle standing still on a closed path)
        raise ValueError(
            f"stop_lead must be shorter than the shortest moving segment ({min(moving):.3g} s), "
            f"got {stop_lead!r}"
        )
    timeout_factor = finite_number("timeout_factor", timeout_factor, "", minimum=1.0)
    timeout_margin = finite_number("timeout_margin", timeout_margin, "s", minimum=0.0)
    if segments is None:
        segments = closed_loop_program(program, heading_hold=heading_gain is not None)
    if len(segments) != len(program.segments):
        raise ValueError(
            f"segments has {len(segments)} entries but the program has {len(program.segments)}"
        )
    geometry = vehicle.geometry
    if odometry is None:
        odometry = OdometryParams.nominal(geometry.wheel_radius, program.half_width)
    if not isinstance(odometry, OdometryParams):
        raise ValueError(f"odometry must be an OdometryParams, got {type(odometry).__name__}")
    timestep = float(vehicle.model.opt.timestep)
    planned_starts = None
    if reference == "plan":
        lengths = np.concatenate([[0.0], np.cumsum([s.path_length() for s in program.segments])])
        headings = program.waypoints()[:, 2]
        planned_starts = [(float(d), float(h)) for d, h in zip(lengths, headings, strict=True)]
    controller = _SegmentController(
        tuple(segments),
        judge=judge,
        odometry=odometry,
        seed=seed,
        wheel_radius=geometry.wheel_radius,
        half_width=program.half_width,
        timestep=timestep,
        heading_gain=heading_gain,
        theta0=program.pose0[2],
        pose0=program.pose0,
        timeout_factor=timeout_factor,
        timeout_margin=timeout_margin,
        planned_starts=planned_starts,
        stop_lead=stop_lead,
        accel=accel,
    )
    limit = sum(timeout_factor * s.segment.duration + timeout_margin for s in segments)
    trajectory, steps = simulate_controlled(
        controller,
        program.pose0,
        vehicle=vehicle,
        max_steps=int(math.ceil(limit / timestep)) + 2,
        record_every=record_every,
    )
    trajectory = dataclasses.replace(trajectory, odometry=controller.odometry_log()[steps])
    return ClosedLoopRun(
        trajectory=trajectory,
        end_times=np.array(controller.end_times),
        timed_out=tuple(controller.timed_out),
        judge=judge,
    )
