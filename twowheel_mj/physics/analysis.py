"""Measuring a physics trajectory against the closed form: circle fit, rates, pose errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import classified_radius
from twowheel_mj.analytic.segments import KinematicTrajectory, Program
from twowheel_mj.physics.trajectory import Trajectory

__all__ = [
    "CaseRun",
    "CircleFit",
    "Slide",
    "SteadyState",
    "closure_error",
    "fit_circle",
    "pose_errors",
    "segment_ends",
    "slide_of",
    "reference_errors",
    "reference_trajectory",
    "steady_state",
]

MIN_FIT_ANGLE = 1.0
"""Smallest heading sweep (rad) over which a circle fit gives the radius; below it, V/omega."""

RATE_FLOOR = 1e-9
"""Measured yaw rates below this (rad/s) count as no turn: straight (R = +-inf) or halt (nan).

1e-9 rad/s turns the heading by 1e-6 rad in 1000 s; the physics' straight runs measure ~1e-14."""

SPEED_FLOOR = 1e-6
"""Measured centre speeds below this (m/s) with no turn count as a halt (R = nan)."""

SETTLED_REL, SETTLED_ABS = 0.01, 0.01
"""The wheels count as settled when every sample of the steady window turns each wheel within
1% of its commanded speed plus 0.01 rad/s (the absolute part covers commands near zero)."""


@dataclasses.dataclass(frozen=True)
class CaseRun:
    """One constant-speed case: the commands, the closed form, what the physics did.

    What the case figures of `twowheel_mj.paper.plots` draw and `twowheel_mj.paper.report`
    tabulates.

    Attributes:
      v_left, v_right: the commanded wheel speeds V_L, V_R (m/s).
      plan: the kinematic closed form, sampled (`Program.sample`).
      physics: what MuJoCo did, or None when the run stopped (then ``error`` says why).
      error: the `SimulationError` message of a stopped run, else "".
    """

    v_left: float
    v_right: float
    plan: KinematicTrajectory
    physics: Trajectory | None = None
    error: str = ""

    @property
    def title(self) -> str:
        return f"V_L = {self.v_left:g}, V_R = {self.v_right:g} m/s"


@dataclasses.dataclass(frozen=True)
class CircleFit:
    """Least-squares circle through points.

    Attributes:
      center: (x, y) of the centre (m).
      radius: radius (m), > 0.
      residual: RMS distance of the points from the circle (m).
    """

    center: np.ndarray
    radius: float
    residual: float


def fit_circle(points: np.ndarray) -> CircleFit:
    """Algebraic (Kasa) circle fit, then one Gauss-Newton polish on the geometric distance.

    Args:
      points: (N, 2) positions (m), N >= 3, not collinear.

    Raises:
      ValueError: fewer than 3 points.
    """
    xy = np.asarray(points, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 3:
        raise ValueError(f"points must have shape (N >= 3, 2), got {xy.shape}")
    mean = xy.mean(axis=0)
    u = xy - mean  # centred for conditioning
    a = np.column_stack([2 * u, np.ones(len(u))])
    b = np.sum(u * u, axis=1)
    (cx, cy, c), *_ = np.linalg.lstsq(a, b, rcond=None)
    center = np.array([cx, cy])
    for _ in range(5):  # Gauss-Newton on sum (|p - c| - r)^2
        d = u - center
        dist = np.linalg.norm(d, axis=1)
        radius = dist.mean()
        jac = -d / dist[:, None]
        residual = dist - radius
        jac = jac - jac.mean(axis=0)
        step, *_ = np.linalg.lstsq(jac, -residual, rcond=None)
        center = center + step
    dist = np.linalg.norm(u - center, axis=1)
    radius = float(dist.mean())
    return CircleFit(center + mean, radius, float(np.sqrt(np.mean((dist - radius) ** 2))))


@dataclasses.dataclass(frozen=True)
class SteadyState:
    """Measured steady motion of a constant-speed run, beside the analytic values.

    Attributes:
      radius_analytic / radius_measured: signed turning radius (m); measured from a circle fit
        of P when the heading sweeps >= `MIN_FIT_ANGLE`, else (and for spins, whose P barely
        moves) as V_P / omega of the means; +-inf when the yaw rate is below `RATE_FLOOR`, nan
        when the vehicle also stands still (halt).
      yaw_rate_analytic / yaw_rate_measured: omega (rad/s), measured as the slope of theta(t).
      speed_analytic / speed_measured: V_P (m/s), measured as the mean forward velocity of P.
      fit: the circle fit (None when not used).
      window: (start, end) time of the steady window (s).
      wheels_settled: whether both wheels turned at their commanded speed over the whole window
        (within `SETTLED_REL` and `SETTLED_ABS`); False means the start transient reaches into
        the window and the measured values are not steady-state (run longer).
    """

    radius_analytic: float
    radius_measured: float
    yaw_rate_analytic: float
    yaw_rate_measured: float
    speed_analytic: float
    speed_measured: float
    fit: CircleFit | None
    window: tuple[float, float]
    wheels_settled: bool


def steady_state(
    trajectory: Trajectory, v_left: float, v_right: float, *, skip: float | None = None
) -> SteadyState:
    """Measure radius, yaw rate and speed after the start transient.

    The window is the cruise: the samples whose command is the full (V_L, V_R) (a motion
    profile's ramps are left out), after ``skip``.

    Args:
      trajectory: a run of one constant-speed segment.
      v_left, v_right: the commanded wheel speeds (m/s).
      skip: the window opens this many seconds after the run's start (default: a transient
        after the cruise begins, min(2 s, a third of the cruise); the paper vehicle reaches
        5 m/s from rest in about 1.3 s at its torque limit).
    """
    t = trajectory.t
    command = np.array([v_left, v_right]) / trajectory.wheel_radius
    cruise = np.all(np.isclose(trajectory.ctrl, command, rtol=1e-9, atol=1e-12), axis=1)
    if not cruise.any():  # a run too short to reach its speeds: measure what there is
        cruise = np.ones(len(t), dtype=bool)
    begin, end = t[cruise][0], t[cruise][-1]
    skip = begin + min(2.0, (end - begin) / 3.0) if skip is None else skip
    window = cruise & (t >= skip)
    if window.sum() < 3:
        raise ValueError(f"run too short to measure: {window.sum()} samples after {skip} s")
    length = trajectory.half_width
    speed = float(np.mean(trajectory.v_forward[window]))
    theta = trajectory.theta[window]
    rate = float(np.polyfit(t[window], theta, 1)[0])
    radius_analytic = classified_radius(v_left, v_right, length)
    fit = None
    turning = abs(theta[-1] - theta[0]) >= MIN_FIT_ANGLE
    if abs(rate) < RATE_FLOOR:  # no measurable turn: straight, or a halt
        radius = math.nan if abs(speed) < SPEED_FLOOR else math.copysign(math.inf, speed)
    elif turning and math.isfinite(radius_analytic) and radius_analytic != 0.0:
        fit = fit_circle(trajectory.pose[window, :2])
        radius = math.copysign(fit.radius, speed * rate)
    else:  # a spin (P barely moves: no circle to fit), or too short an arc
        radius = speed / rate
    return SteadyState(
        radius_analytic=radius_analytic,
        radius_measured=float(radius),
        yaw_rate_analytic=float(kinematics.yaw_rate(v_left, v_right, length)),
        yaw_rate_measured=rate,
        speed_analytic=float(kinematics.center_speed(v_left, v_right)),
        speed_measured=speed,
        fit=fit,
        window=(float(t[window][0]), float(t[window][-1])),
        wheels_settled=_wheels_settled(trajectory, window),
    )


def _wheels_settled(trajectory: Trajectory, window: np.ndarray) -> bool:
    command = trajectory.ctrl[window]
    lag = np.abs(trajectory.wheel_speed[window] - command)
    return bool(np.all(lag <= SETTLED_REL * np.abs(command) + SETTLED_ABS))


def reference_errors(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Position error (m) and heading error (rad) of every sample against the kinematics of
    the commands actually sent (``trajectory.reference``), each shape (N,).

    Raises:
      ValueError: the trajectory carries no reference (loaded from an older file).
    """
    if trajectory.reference is None:
        raise ValueError("the trajectory has no reference (kinematics of its commands)")
    distance = np.linalg.norm(trajectory.pose[:, :2] - trajectory.reference[:, :2], axis=1)
    return distance, trajectory.theta - trajectory.reference[:, 2]


def reference_trajectory(trajectory: Trajectory) -> KinematicTrajectory:
    """``trajectory.reference`` as a `KinematicTrajectory` (P and both wheel points) at the
    trajectory's sample times: the closed form to draw beside the physics."""
    if trajectory.reference is None:
        raise ValueError("the trajectory has no reference (kinematics of its commands)")
    left, right = kinematics.wheel_points(trajectory.reference, trajectory.half_width)
    return KinematicTrajectory(trajectory.t, trajectory.reference, left, right, trajectory.segment)


def pose_errors(trajectory: Trajectory, program: Program) -> tuple[np.ndarray, np.ndarray]:
    """Position error (m) and heading error (rad) of every sample against the plan.

    Returns:
      (distance |P_measured - P_planned|, theta_measured - theta_planned), each shape (N,).
    """
    planned = program.pose(trajectory.t)
    distance = np.linalg.norm(trajectory.pose[:, :2] - planned[:, :2], axis=1)
    return distance, trajectory.theta - planned[:, 2]


def segment_ends(trajectory: Trajectory, program: Program) -> tuple[np.ndarray, np.ndarray]:
    """Planned and measured pose at every segment end, each shape (n_segments, 3)."""
    ends = trajectory.segment_end_indices(len(program.segments))
    return program.waypoints()[1:], trajectory.pose[ends]


def closure_error(trajectory: Trajectory, program: Program) -> float:
    """Distance between the measured and the planned final position of P (m)."""
    return float(np.linalg.norm(trajectory.pose[-1, :2] - program.waypoints()[-1, :2]))


@dataclasses.dataclass(frozen=True)
class Slide:
    """When a run's wheels slid: the slide model switched their contacts to sliding friction.

    Attributes:
      first: the wheel that slid first, ``"left"``, ``"right"`` or ``"both"`` (in one sample).
      time: when it started (s).
      times: each wheel's first sliding sample (s, left and right; NaN for one that never slid).
      share: the share of the samples in which each wheel slid (left, right).
    """

    first: str
    time: float
    times: tuple[float, float]
    share: tuple[float, float]


def slide_of(trajectory: Trajectory) -> Slide | None:
    """How ``trajectory`` slid, or None: no wheel slid (or the run had no slide model)."""
    sliding = trajectory.sliding
    if sliding is None or not sliding.any():
        return None
    times = []
    for wheel in range(2):
        hits = np.flatnonzero(sliding[:, wheel])
        times.append(float(trajectory.t[hits[0]]) if hits.size else math.nan)
    left, right = times
    if left == right:
        first = "both"
    else:
        first = "left" if math.isnan(right) or left < right else "right"
    share = sliding.mean(axis=0)
    return Slide(first, float(np.nanmin(times)), (left, right), (float(share[0]), float(share[1])))
