"""Constant-speed programs: segments of held wheel speeds, and the exact poses they plan.

A `Segment` holds (V_L, V_R) for a duration; its constructors turn geometric intent (a distance, an
arc of radius R through an angle, a spin, a pivot, a halt) into those speeds and that duration with
the kinematics of eqs. (5)-(7) and Lemma 1. A `Program` is an initial pose, the half width L it was
planned for, and an ordered tuple of segments: Section IV.B's "simulation procedure".

Angles: a spin or pivot takes a *signed* heading change (rad, CCW > 0); an arc or turn takes the
*swept* angle (rad, > 0), its direction being set by the radius' side and the travel direction.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import MotionType, classify
from twowheel_mj.utils.inputs import finite_number
from twowheel_mj.utils.inputs import pose as inputs_pose

__all__ = ["KinematicTrajectory", "Planner", "Program", "Segment"]

PAPER_HALF_WIDTH = 1.8
"""L used by every simulation of the paper (Section IV.A), m."""

MAX_SAMPLES = 2 * 10**6
"""Most samples `Program.sample` makes: about 0.4 GB at its peak and 2-3 s (10^7 samples
measured 1.9 GB and 12 s, with the pose's temporaries). Videos sample the plan at 0.05 s, so a
day-long program (`twowheel_mj.analytic.programs.MAX_PROGRAM_DURATION`) is 1.7e6 samples; dt =
1e-12 s would have asked for 10^12 and run out of memory."""


@dataclasses.dataclass(frozen=True)
class Segment:
    """Constant wheel speeds held for a duration.

    Attributes:
      v_left: V_L, linear speed of the left wheel contact (m/s).
      v_right: V_R (m/s).
      duration: how long the speeds are held (s), >= 0.
      label: free text, e.g. the paper's step "(iii) forwards to (-5, -10.8)".
    """

    v_left: float
    v_right: float
    duration: float
    label: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "v_left", finite_number("v_left", self.v_left, "m/s"))
        object.__setattr__(self, "v_right", finite_number("v_right", self.v_right, "m/s"))
        object.__setattr__(
            self, "duration", finite_number("duration", self.duration, "s", minimum=0.0)
        )
        if not isinstance(self.label, str):
            raise ValueError(f"label must be a string, got {self.label!r}")

    @property
    def motion_type(self) -> MotionType:
        """The segment's type in Table 1."""
        return classify(self.v_left, self.v_right)

    def center_speed(self) -> float:
        """V_P (m/s)."""
        return 0.5 * (self.v_left + self.v_right)

    def yaw_rate(self, half_width: float) -> float:
        """omega = (V_R - V_L) / 2L (rad/s), eq. (7)."""
        return float(kinematics.yaw_rate(self.v_left, self.v_right, half_width))

    def path_length(self) -> float:
        """Distance travelled by P (m): |V_P| times the duration."""
        return abs(self.center_speed()) * self.duration

    # Constructors from geometric intent ------------------------------------------------------

    @classmethod
    def straight(cls, distance: float, *, speed: float = 1.0, label: str = "") -> Segment:
        """Type II (speed > 0) or VIII (speed < 0): P travels ``distance`` m at |speed| m/s."""
        distance = finite_number("distance", distance, "m", minimum=0.0)
        speed = _nonzero("speed", speed, "m/s")
        return cls(speed, speed, distance / abs(speed), label)

    @classmethod
    def arc(
        cls,
        radius: float,
        angle: float | None = None,
        *,
        angle_deg: float | None = None,
        speed: float,
        half_width: float,
        label: str = "",
    ) -> Segment:
        """P follows a circle of signed ``radius`` (m, > 0 centre left) through ``angle`` rad.

        ``speed`` is V_P (m/s; < 0 reverses). By eq. (15) omega = V_P / R, and Lemma 1 gives
        V_R = omega (R + L), V_L = omega (R - L). ``angle`` is the swept angle (rad, > 0), or
        ``angle_deg`` in degrees, as in a JSON program.
        """
        radius = _nonzero("radius", radius, "m")
        angle = finite_number("angle", _radians(angle, angle_deg), "rad", minimum=0.0)
        speed = _nonzero("speed", speed, "m/s")
        rate = speed / radius
        v_left, v_right = kinematics.wheel_speeds(radius, rate, half_width)
        return cls(float(v_left), float(v_right), angle / abs(rate), label)

    @classmethod
    def turn(
        cls,
        v_left: float,
        v_right: float,
        angle: float | None = None,
        *,
        angle_deg: float | None = None,
        half_width: float,
        label: str = "",
    ) -> Segment:
        """Given wheel speeds held until the heading has swept ``angle`` rad (> 0), or
        ``angle_deg`` degrees.

        The paper's phrasing, e.g. Example 1 (ii): "V_L = 2, V_R = 1: turns right pi radians".
        """
        v_left = finite_number("v_left", v_left, "m/s")
        v_right = finite_number("v_right", v_right, "m/s")
        angle = finite_number("angle", _radians(angle, angle_deg), "rad", minimum=0.0)
        rate = float(kinematics.yaw_rate(v_left, v_right, half_width))
        if rate == 0.0:
            raise ValueError(
                f"turn needs v_left != v_right to change heading, got {v_left!r} and {v_right!r}"
            )
        return cls(v_left, v_right, angle / abs(rate), label)

    @classmethod
    def spin(
        cls,
        angle: float | None = None,
        *,
        angle_deg: float | None = None,
        wheel_speed: float = 1.0,
        half_width: float,
        label: str = "",
    ) -> Segment:
        """Self-spin about P (type IV for angle > 0 CCW, VI for angle < 0): V_R = -V_L.

        Each wheel runs at ``wheel_speed`` m/s (> 0), so |omega| = wheel_speed / L. ``angle``
        in rad, or ``angle_deg`` in degrees.
        """
        angle = finite_number("angle", _radians(angle, angle_deg), "rad")
        wheel_speed = finite_number("wheel_speed", wheel_speed, "m/s", minimum=0.0, strict=True)
        length = _half_width(half_width)
        v_right = math.copysign(wheel_speed, angle)
        return cls(-v_right, v_right, abs(angle) * length / wheel_speed, label)

    @classmethod
    def pivot(
        cls,
        angle: float | None = None,
        *,
        angle_deg: float | None = None,
        about: str,
        wheel_speed: float = 1.0,
        half_width: float,
        label: str = "",
    ) -> Segment:
        """Turn about one stopped wheel (``about`` = 'left' or 'right'): |R| = L, not a spin.

        The moving wheel runs at ``wheel_speed`` m/s (> 0), so |omega| = wheel_speed / 2L;
        ``angle`` is the signed heading change (rad, CCW > 0; or ``angle_deg`` in degrees). About
        the left wheel a CCW pivot drives forward (type I), about the right wheel it reverses
        (type IX).
        """
        angle = finite_number("angle", _radians(angle, angle_deg), "rad")
        wheel_speed = finite_number("wheel_speed", wheel_speed, "m/s", minimum=0.0, strict=True)
        length = _half_width(half_width)
        duration = abs(angle) * 2.0 * length / wheel_speed
        moving = math.copysign(wheel_speed, angle)  # omega sign = sign(V_R - V_L)
        if about == "left":
            return cls(0.0, moving, duration, label)
        if about == "right":
            return cls(-moving, 0.0, duration, label)
        raise ValueError(f"about must be 'left' or 'right', got {about!r}")

    @classmethod
    def halt(cls, duration: float, *, label: str = "") -> Segment:
        """Type V: both wheels stopped for ``duration`` s."""
        return cls(0.0, 0.0, duration, label)

    @classmethod
    def twist(
        cls, v: float, omega: float, duration: float, *, half_width: float, label: str = ""
    ) -> Segment:
        """A body twist held for ``duration`` s, as a ROS ``cmd_vel`` (linear.x, angular.z):
        P moves at ``v`` m/s and yaws at ``omega`` rad/s (CCW > 0).

        Eqs. (5)-(7) inverted: V_L = v - omega L, V_R = v + omega L, so the segment's radius is
        R = v / omega (eq. 15) and its type that of those wheel speeds (Table 1).
        """
        v_left, v_right = kinematics.from_twist(v, omega, _half_width(half_width))
        return cls(v_left, v_right, duration, label)


class Planner:
    """`Segment` constructors bound to one vehicle's L, so no call repeats ``half_width``.

    The vehicle owns L: take the planner from it (``VehicleParams.planner()``, or
    ``Planner(vehicle.geometry.half_width)``), build segments, then `program` them::

        plan = VehicleParams.indoor().planner()
        program = plan.program([plan.straight(2.0, speed=0.5), plan.arc(0.5, angle_deg=180,
                                speed=0.3), plan.spin(angle_deg=90, wheel_speed=0.2)])

    Args:
      half_width: L (m), > 0.
    """

    def __init__(self, half_width: float):
        self.half_width = _half_width(half_width)

    def __repr__(self) -> str:
        return f"Planner(half_width={self.half_width!r})"

    def speeds(self, v_left: float, v_right: float, duration: float, *, label: str = ""):
        """`Segment` (V_L, V_R) m/s held for ``duration`` s."""
        return Segment(v_left, v_right, duration, label)

    def straight(self, distance: float, *, speed: float = 1.0, label: str = "") -> Segment:
        """`Segment.straight`."""
        return Segment.straight(distance, speed=speed, label=label)

    def halt(self, duration: float, *, label: str = "") -> Segment:
        """`Segment.halt`."""
        return Segment.halt(duration, label=label)

    def arc(self, radius: float, angle: float | None = None, **kwargs) -> Segment:
        """`Segment.arc` for this L."""
        return Segment.arc(radius, angle, half_width=self.half_width, **kwargs)

    def turn(self, v_left: float, v_right: float, angle: float | None = None, **kwargs):
        """`Segment.turn` for this L."""
        return Segment.turn(v_left, v_right, angle, half_width=self.half_width, **kwargs)

    def spin(self, angle: float | None = None, **kwargs) -> Segment:
        """`Segment.spin` for this L."""
        return Segment.spin(angle, half_width=self.half_width, **kwargs)

    def pivot(self, angle: float | None = None, **kwargs) -> Segment:
        """`Segment.pivot` for this L."""
        return Segment.pivot(angle, half_width=self.half_width, **kwargs)

    def twist(self, v: float, omega: float, duration: float, *, label: str = "") -> Segment:
        """`Segment.twist` for this L."""
        return Segment.twist(v, omega, duration, half_width=self.half_width, label=label)

    def program(self, segments, *, pose0=(0.0, 0.0, 0.0), name: str = "", description=""):
        """A `Program` of ``segments`` planned for this L."""
        return Program(tuple(segments), self.half_width, pose0, name, description)


def _radians(angle: float | None, angle_deg: float | None) -> float:
    """The angle in rad from exactly one of ``angle`` (rad) and ``angle_deg`` (deg)."""
    if (angle is None) == (angle_deg is None):
        raise ValueError(
            f"give the angle as angle (rad) or angle_deg (deg), exactly one; got angle={angle!r}, "
            f"angle_deg={angle_deg!r}"
        )
    if angle is not None:
        return angle
    return math.radians(finite_number("angle_deg", angle_deg, "deg"))


def _nonzero(name: str, value: float, unit: str) -> float:
    number = finite_number(name, value, unit)
    if number == 0.0:
        raise ValueError(f"{name} must be a finite non-zero number {unit}, got {value!r}")
    return number


def _half_width(value: float) -> float:
    return finite_number("half_width", value, "m", minimum=0.0, strict=True)


class PoseColumns:
    """``x``, ``y``, ``theta`` views of a ``pose`` array of shape (N, 3) (m, m, rad)."""

    pose: np.ndarray

    @property
    def x(self) -> np.ndarray:
        return self.pose[:, 0]

    @property
    def y(self) -> np.ndarray:
        return self.pose[:, 1]

    @property
    def theta(self) -> np.ndarray:
        return self.pose[:, 2]


@dataclasses.dataclass(frozen=True)
class KinematicTrajectory(PoseColumns):
    """A program's planned (no-slip) motion sampled in time.

    Attributes:
      t: sample times (s), shape (N,).
      pose: (x m, y m, theta rad) of P, shape (N, 3); theta is continuous (not wrapped).
      left: left wheel ground point P_L (m), shape (N, 2).
      right: right wheel ground point P_R (m), shape (N, 2).
      segment: index of the segment each sample lies in, shape (N,), int.
    """

    t: np.ndarray
    pose: np.ndarray
    left: np.ndarray
    right: np.ndarray
    segment: np.ndarray


@dataclasses.dataclass(frozen=True)
class Program:
    """An ordered list of constant-speed segments from an initial pose.

    Attributes:
      segments: the segments, in order (a tuple; a list is converted).
      half_width: L the program was planned for (m); poses are computed with it.
      pose0: initial (x m, y m, theta rad) of P.
      name: short name, e.g. 'stadium'.
      description: free text (what the paper printed, what was corrected).
    """

    segments: tuple[Segment, ...]
    half_width: float = PAPER_HALF_WIDTH
    pose0: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        segments = tuple(self.segments)
        if not segments:
            raise ValueError("segments must hold at least one Segment, got none")
        for i, segment in enumerate(segments):
            if not isinstance(segment, Segment):
                raise ValueError(f"segments[{i}] must be a Segment, got {segment!r}")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "half_width", _half_width(self.half_width))
        pose0 = tuple(self.pose0) if np.ndim(self.pose0) == 1 else ()
        if len(pose0) != 3:
            raise ValueError(f"pose0 must be (x, y, theta), got {self.pose0!r}")
        pose0 = inputs_pose("pose0", pose0)  # the one bound on poses (utils.inputs.pose)
        object.__setattr__(self, "pose0", pose0)

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return float(self.start_times()[-1])

    @property
    def path_length(self) -> float:
        """Distance P travels over the whole program (m)."""
        return float(sum(segment.path_length() for segment in self.segments))

    def start_times(self) -> np.ndarray:
        """Segment boundaries (s), shape (n_segments + 1,): 0, end of segment 0, ..., total."""
        return np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])])

    def waypoints(self) -> np.ndarray:
        """Exact planned pose at the start and at every segment end, shape (n_segments + 1, 3):
        `kinematics.pose_at` of each segment from the last one's end, on the values the
        program and its segments checked when they were made (not checked again)."""
        poses = [np.asarray(self.pose0, dtype=float)]
        length = self.half_width
        for segment in self.segments:
            v_left, v_right = segment.v_left, segment.v_right
            speed = kinematics._center_speed(v_left, v_right)
            rate = kinematics._yaw_rate(v_left, v_right, length)
            poses.append(kinematics._arc(poses[-1], speed, rate, segment.duration))
        return np.stack(poses)

    def segment_at(self, t: np.ndarray) -> np.ndarray:
        """Index of the segment running at times t (s); a boundary belongs to the next segment."""
        starts = self.start_times()
        index = np.searchsorted(starts, np.asarray(t, dtype=float), side="right") - 1
        return np.clip(index, 0, len(self.segments) - 1)

    def pose(self, t: np.ndarray) -> np.ndarray:
        """Planned pose at arbitrary times t (s), shape t.shape + (3,); t clipped to the program."""
        time = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        index = self.segment_at(time)
        starts, start_poses = self.start_times(), self.waypoints()
        v_left = np.array([s.v_left for s in self.segments])[index]
        v_right = np.array([s.v_right for s in self.segments])[index]
        return kinematics.pose_at(
            start_poses[index], v_left, v_right, self.half_width, time - starts[index]
        )

    def sample(self, dt: float) -> KinematicTrajectory:
        """Planned trajectory at t = 0, dt, 2 dt, ..., with the final time always included.

        Args:
          dt: sample interval (s), > 0.

        Raises:
          ValueError: ``dt`` not a finite number > 0, or more than `MAX_SAMPLES` samples.
        """
        dt = finite_number("dt", dt, "s", minimum=0.0, strict=True)
        total = self.duration
        ratio = total / dt  # may be inf (1e300 s / 1e-300 s)
        if ratio + 1 > MAX_SAMPLES:
            raise ValueError(
                f"dt = {dt:g} s samples the {total:.4g} s program at {ratio + 1:.3g} times, more "
                f"than MAX_SAMPLES = {MAX_SAMPLES:.0e}; use dt >= {total / (MAX_SAMPLES - 1):.3g} s"
            )
        count = int(math.floor(ratio + 1e-9)) + 1
        t = np.arange(count) * dt
        if total - t[-1] > 1e-9 * max(1.0, total):
            t = np.append(t, total)
        pose = self.pose(t)
        left, right = kinematics.wheel_points(pose, self.half_width)
        return KinematicTrajectory(t, pose, left, right, self.segment_at(t))
