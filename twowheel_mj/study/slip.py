"""Slip metrics of a physics run, and the closed-form limits they are compared with.

The kinematic model (eqs 5-7) assumes that both wheels roll without slip. This module measures
how far a `Trajectory` departs from that (sideslip angle, longitudinal slip ratios, lateral
acceleration, wheel lift, errors of R, omega and V_P) and gives the analytic predictions of where
the assumption must fail. It imports numpy and the analysis helpers only, no MuJoCo.

Symbols (SI units): a = V_P^2 / R = omega V_P, lateral acceleration of a steady turn (m/s^2);
mu, wheel-floor friction coefficient; f_c, share of the weight on the frictionless caster; g,
gravity (m/s^2); L, half track width (m); h, height of the centre of mass (m); d, distance of the
centre of mass behind the axle (m); m, total mass (kg); r, wheel radius (m); kv, velocity-servo
gain (N m s/rad).

Limits (rigid vehicle, steady turn):

- sliding: only the two wheels carry friction, (1 - f_c) m g of normal load, so the lateral force
  m a exceeds their friction when a > mu g (1 - f_c)  (`sliding_threshold`); at a given a the
  wheels slide below mu* = a / (g (1 - f_c))  (`critical_friction`).
- tipping: rolling moments about the centre line, N_out - N_in = m a h / L, with
  N_out + N_in = (1 - f_c) m g, so the inner wheel lifts when a > (1 - f_c) g L / h
  (`tip_threshold`). Which limit comes first as a rises depends only on mu h / L
  (`first_limit`): slide if mu < L / h, tip otherwise.
- servo compliance (the no-slip "creep floor"): a velocity servo makes torque only from a speed
  error. The wheel forces of a steady turn (the centripetal force acts at the CoM, d behind the
  axle) are F_x,left + F_x,right = m omega^2 d and F_x,right - F_x,left = -m a d / L, so the wheel
  rim speeds are off by r^2 F_x / kv and the yaw rate by r^2 d m V_P / (2 L^2 kv) (relative,
  `servo_yaw_rate_error`).
"""

from __future__ import annotations

import math

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics import analysis
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.utils.inputs import finite_array, finite_number

__all__ = [
    "GRAVITY",
    "LIFT_THRESHOLD",
    "METRIC_COLUMNS",
    "MIN_SIDESLIP_SPEED",
    "SIDESLIP_THRESHOLD",
    "SLIDE_THRESHOLD",
    "analytic",
    "critical_friction",
    "event_onsets",
    "first_limit",
    "fit_track_width",
    "inner_slide_threshold",
    "lateral_accel",
    "measure",
    "measured_regime",
    "predicted_regime",
    "roll_lift",
    "servo_yaw_rate_error",
    "sideslip",
    "sliding_threshold",
    "slip_ratios",
    "tip_threshold",
    "track_width_factor",
]

GRAVITY = 9.81
"""Magnitude of MuJoCo's default gravity (m/s^2)."""

LIFT_THRESHOLD = 0.001
"""A wheel whose centre rises more than this above its resting height has left the ground (m).

1 mm is about 500 times the paper vehicle's rest penetration (1.8 um, docs/contact_model.md) and
far above the few micrometres by which load transfer changes it, so only a real lift crosses it."""

SLIDE_THRESHOLD = 0.02
"""|relative yaw-rate error| above which a run counts as sliding.

2%: about 60 times the servo-compliance floor of the paper vehicle (0.03%, `servo_yaw_rate_error`)
and below the 5-50% errors of runs past the friction limit (docs/slip_study.md), so the
classification does not depend on where in that gap the line is drawn."""

SIDESLIP_THRESHOLD = math.radians(2.0)
"""|sideslip| above which a wheel pair has broken loose (rad): 2 deg, 40 times the creep
sideslip of the paper vehicle at 3 m/s^2 (0.05 deg) and below the 13-80 deg of sliding runs."""

MIN_SIDESLIP_SPEED = 0.2
"""Speed of P below which the sideslip angle is not used (m/s): at rest the direction of travel
is noise; 0.2 m/s is 4% of the paper's 5 m/s."""

# Per-run metrics that `measure` returns, in CSV column order.
METRIC_COLUMNS = (
    "radius_analytic", "radius_measured", "radius_error",
    "yaw_rate_analytic", "yaw_rate_measured", "yaw_rate_error",
    "speed_analytic", "speed_measured", "speed_error",
    "lateral_accel_analytic", "lateral_accel_max",
    "sideslip_deg", "slip_ratio_left", "slip_ratio_right",
    "lift_left_max", "lift_right_max", "roll_lift_max", "roll_lift_mean", "normal_force_min",
    "slide_onset", "tip_onset",
    "track_width_factor", "final_position_error",
)  # fmt: skip


def sliding_threshold(friction: float, caster_share: float, gravity: float = GRAVITY) -> float:
    """mu g (1 - f_c): the largest lateral acceleration the driven wheels can hold (m/s^2).

    Args:
      friction: mu, wheel-floor friction coefficient (> 0).
      caster_share: f_c, fraction of the weight on the frictionless caster, in [0, 1).
      gravity: g (m/s^2).
    """
    friction = finite_number("friction", friction, minimum=0.0, strict=True)
    share = _share(caster_share)
    return friction * gravity * (1.0 - share)


def critical_friction(lateral_accel: float, caster_share: float, gravity: float = GRAVITY) -> float:
    """mu* = a / (g (1 - f_c)): the smallest friction that holds a steady turn at ``a`` m/s^2."""
    accel = finite_number("lateral_accel", lateral_accel, "m/s^2", minimum=0.0)
    return accel / (gravity * (1.0 - _share(caster_share)))


def tip_threshold(
    half_width: float, com_height: float, caster_share: float, gravity: float = GRAVITY
) -> float:
    """(1 - f_c) g L / h: the lateral acceleration at which the inner wheel lifts (m/s^2).

    Args:
      half_width: L (m).
      com_height: h, height of the whole vehicle's centre of mass (m).
      caster_share: f_c.
      gravity: g (m/s^2).
    """
    length = finite_number("half_width", half_width, "m", minimum=0.0, strict=True)
    height = finite_number("com_height", com_height, "m", minimum=0.0, strict=True)
    return (1.0 - _share(caster_share)) * gravity * length / height


def inner_slide_threshold(
    friction: float,
    caster_share: float,
    half_width: float,
    com_height: float,
    gravity: float = GRAVITY,
) -> float:
    """mu g (1 - f_c) / (1 + mu h / L): where the inner wheel slides if both wheels carry equal
    lateral force (m/s^2).

    The roll moment moves m a h / (2L) of load from the inner to the outer wheel; with each
    wheel asked for m a / 2 (the rigid axle leaves the split to the contact solver, which
    shares it about equally), the inner wheel saturates first:
    m a / 2 = mu ((1 - f_c) m g - m a h / L) / 2. Always below both `sliding_threshold` and
    `tip_threshold`: as the inner wheel unloads it loses its grip before it lifts.
    """
    slide = sliding_threshold(friction, caster_share, gravity)
    height = finite_number("com_height", com_height, "m", minimum=0.0, strict=True)
    length = finite_number("half_width", half_width, "m", minimum=0.0, strict=True)
    return slide / (1.0 + friction * height / length)


def first_limit(friction: float, half_width: float, com_height: float) -> str:
    """Which limit a rising lateral acceleration meets first: ``"slide"`` or ``"tip"``.

    mu g (1 - f_c) < (1 - f_c) g L / h  <=>  mu < L / h: f_c and g cancel.
    """
    friction = finite_number("friction", friction, minimum=0.0, strict=True)
    length = finite_number("half_width", half_width, "m", minimum=0.0, strict=True)
    height = finite_number("com_height", com_height, "m", minimum=0.0, strict=True)
    return "slide" if friction < length / height else "tip"


def predicted_regime(
    lateral_accel: float,
    friction: float,
    half_width: float,
    com_height: float,
    caster_share: float,
    gravity: float = GRAVITY,
) -> str:
    """``"grip"`` below both limits, else the one the acceleration passes first.

    Returns:
      "grip", "slide" or "tip".
    """
    accel = abs(finite_number("lateral_accel", lateral_accel, "m/s^2"))
    slide = sliding_threshold(friction, caster_share, gravity)
    tip = tip_threshold(half_width, com_height, caster_share, gravity)
    if accel <= min(slide, tip):
        return "grip"
    return "slide" if slide < tip else "tip"


def measured_regime(row: dict) -> str:
    """What a measured row shows first: "slide", "tip" (or "flip"), or "grip".

    The earlier of ``slide_onset`` and ``tip_onset`` (`event_onsets`) wins; a tip whose run the
    runner stopped because the chassis tilted past 45 deg is a "flip". Without either event,
    a steady yaw-rate error beyond `SLIDE_THRESHOLD` still counts as "slide".
    """
    slide, tip = row["slide_onset"], row["tip_onset"]
    if math.isfinite(tip) and not (math.isfinite(slide) and slide < tip):
        return "flip" if row.get("status") == "flipped" else "tip"
    if math.isfinite(slide):
        return "slide"
    error = row["yaw_rate_error"]
    if math.isfinite(error) and abs(error) > SLIDE_THRESHOLD:
        return "slide"
    return "grip"


def event_onsets(trajectory: Trajectory, v_left: float, v_right: float) -> tuple[float, float]:
    """First times (s) of sliding and of tipping; NaN for an event that did not happen.

    Sliding: |`sideslip`| > `SIDESLIP_THRESHOLD` while P moves faster than
    `MIN_SIDESLIP_SPEED` (so a spin in place never counts). Tipping: `roll_lift` >
    `LIFT_THRESHOLD` (a sliding vehicle also hops on both wheels, which roll lift ignores).
    """

    def first(mask: np.ndarray) -> float:
        hits = np.flatnonzero(mask)
        return float(trajectory.t[hits[0]]) if hits.size else math.nan

    if len(trajectory) < 2:
        return math.nan, math.nan
    velocity = np.gradient(trajectory.pose[:, :2], trajectory.t, axis=0)
    moving = np.linalg.norm(velocity, axis=1) > MIN_SIDESLIP_SPEED
    slide = first(moving & (np.abs(sideslip(trajectory)) > SIDESLIP_THRESHOLD))
    tip = first(roll_lift(trajectory, v_left, v_right) > LIFT_THRESHOLD)
    return slide, tip


def servo_yaw_rate_error(
    speed: float,
    *,
    wheel_radius: float,
    com_offset: float,
    total_mass: float,
    half_width: float,
    actuator_kv: float,
) -> float:
    """Relative yaw-rate error from velocity-servo compliance: r^2 d m V_P / (2 L^2 kv).

    Valid below the sliding limit (rolling contacts). It does not depend on the radius: the
    wheel-force difference m a d / L grows with a = omega V_P exactly as omega does.

    Args:
      speed: V_P (m/s).
      wheel_radius: r (m).
      com_offset: x of the whole vehicle's CoM relative to the axle (m; < 0 behind).
      total_mass: m (kg).
      half_width: L (m).
      actuator_kv: kv (N m s/rad).
    """
    distance = -finite_number("com_offset", com_offset, "m")
    return wheel_radius**2 * distance * total_mass * speed / (2.0 * half_width**2 * actuator_kv)


def roll_lift(trajectory: Trajectory, v_left: float, v_right: float) -> np.ndarray:
    """Inner wheel's lift minus the outer wheel's (m), shape (N,): > 0 when the vehicle rolls out.

    The inner wheel is on the side of the commanded centre of rotation (left when
    V_P omega > 0); for a spin or a straight run, where no side is inner, |left - right|.
    """
    side = float(kinematics.center_speed(v_left, v_right)) * (v_right - v_left)
    difference = trajectory.lift[:, 0] - trajectory.lift[:, 1]
    if side == 0.0:
        return np.abs(difference)
    return difference if side > 0 else -difference


def analytic(v_left: float, v_right: float, half_width: float) -> dict[str, float]:
    """The closed-form columns of `measure` (R, omega, V_P, a = omega V_P) for one run."""
    rate = float(kinematics.yaw_rate(v_left, v_right, half_width))
    speed = float(kinematics.center_speed(v_left, v_right))
    return {
        "radius_analytic": float(kinematics.turning_radius(v_left, v_right, half_width)),
        "yaw_rate_analytic": rate,
        "speed_analytic": speed,
        "lateral_accel_analytic": rate * speed,
    }


def lateral_accel(trajectory: Trajectory) -> np.ndarray:
    """Centripetal acceleration of P, omega * v_forward (m/s^2, > 0 towards the left), (N,)."""
    return trajectory.yaw_rate * trajectory.v_forward


def sideslip(trajectory: Trajectory) -> np.ndarray:
    """Sideslip angle beta of P: direction of travel minus heading (rad), shape (N,).

    The velocity of P comes from central differences of its recorded position (first-order at
    the ends); beta = atan2(v_lateral, |v_forward|): the angle between the velocity and the
    vehicle's long axis, taken forward or backward as it travels (so a gripping reverse run has
    beta ~ 0, not pi), > 0 when P drifts to the vehicle's left.
    """
    velocity = np.gradient(trajectory.pose[:, :2], trajectory.t, axis=0)
    theta = trajectory.theta
    lateral = -np.sin(theta) * velocity[:, 0] + np.cos(theta) * velocity[:, 1]
    forward = np.cos(theta) * velocity[:, 0] + np.sin(theta) * velocity[:, 1]
    return np.arctan2(lateral, np.abs(forward))


def slip_ratios(trajectory: Trajectory) -> np.ndarray:
    """Longitudinal slip ratio of each wheel, (r w - v) / max(|r w|, |v|), shape (N, 2).

    w is the measured wheel speed (rad/s) and v the wheel centre's velocity along the heading,
    from the rigid chassis: v_forward -/+ omega L for the left/right wheel. > 0: the wheel spins
    faster than it travels (traction); 0 where both speeds are below 1 mm/s.
    """
    rim = trajectory.wheel_speed * trajectory.wheel_radius
    offset = trajectory.yaw_rate * trajectory.half_width
    travel = np.column_stack([trajectory.v_forward - offset, trajectory.v_forward + offset])
    scale = np.maximum(np.abs(rim), np.abs(travel))
    return np.where(scale > 1e-3, (rim - travel) / np.maximum(scale, 1e-3), 0.0)


def track_width_factor(v_left: float, v_right: float, half_width: float, yaw_rate: float) -> float:
    """chi of omega = (V_R - V_L) / (2 chi L) for one run: (V_R - V_L) / (2 L omega).

    NaN for a straight command or a zero measured yaw rate.
    """
    if v_right == v_left or yaw_rate == 0.0:
        return math.nan
    return (v_right - v_left) / (2.0 * half_width * yaw_rate)


def fit_track_width(
    v_left: np.ndarray, v_right: np.ndarray, yaw_rate: np.ndarray, half_width: float
) -> float:
    """Least-squares chi of omega = (V_R - V_L) / (2 chi L) over many runs.

    Fits k = 1 / chi in omega = k x, x = (V_R - V_L) / 2L, so k = sum(x omega) / sum(x^2), and
    returns 1 / k: the ``wheel_separation_multiplier`` that ROS diff-drive users hand-tune.

    Args:
      v_left, v_right: commanded wheel speeds (m/s), shape (n,).
      yaw_rate: measured yaw rates (rad/s), shape (n,).
      half_width: L (m).

    Raises:
      ValueError: non-finite inputs, mismatched shapes, or no run that turns.
    """
    left = finite_array("v_left", v_left, "m/s")
    right = finite_array("v_right", v_right, "m/s")
    rate = finite_array("yaw_rate", yaw_rate, "rad/s")
    if not left.shape == right.shape == rate.shape:
        raise ValueError(
            f"v_left, v_right and yaw_rate must have one shape, got {left.shape}, {right.shape}"
            f" and {rate.shape}"
        )
    x = (right - left) / (2.0 * finite_number("half_width", half_width, "m", minimum=0.0))
    denominator = float(np.sum(x * x))
    if denominator == 0.0:
        raise ValueError("fit_track_width needs at least one run with v_right != v_left")
    return denominator / float(np.sum(x * rate))


def measure(
    trajectory: Trajectory,
    v_left: float,
    v_right: float,
    *,
    skip: float | None = None,
    planned_end: np.ndarray | None = None,
) -> dict[str, float]:
    """Every metric of `METRIC_COLUMNS` for a run of one constant-speed segment.

    Steady-state values (radius, yaw rate, speed and their relative errors vs the kinematics,
    sideslip and slip ratios as means) use `analysis.steady_state`'s window (after ``skip`` s);
    maxima (lateral acceleration, lift) and the minimum normal force on a wheel cover the whole
    run; ``roll_lift_mean`` is the steady window's mean of `roll_lift`. Errors are signed,
    measured / analytic - 1 (NaN where the analytic value is 0 or infinite).
    ``final_position_error`` is |P_end - P_planned| (m): the closed form's end point, which
    includes the lag of the start (the vehicle starts from rest; the kinematics at full speed).

    Args:
      trajectory: the run.
      v_left, v_right: its commanded (held) wheel speeds (m/s).
      skip: seconds of start transient to leave out (default as `analysis.steady_state`).
      planned_end: the program's planned end pose (x, y, theta); default the closed form of
        (v_left, v_right) held from the first sample.
    """
    steady = analysis.steady_state(trajectory, v_left, v_right, skip=skip)
    window = trajectory.t >= steady.window[0]
    length = trajectory.half_width
    if planned_end is None:
        pose0 = trajectory.pose[0]
        planned_end = kinematics.pose_at(pose0, v_left, v_right, length, float(trajectory.t[-1]))
    planned = np.asarray(planned_end, dtype=float)
    ratios = slip_ratios(trajectory)[window].mean(axis=0)
    roll = roll_lift(trajectory, v_left, v_right)
    slide_onset, tip_onset = event_onsets(trajectory, v_left, v_right)
    return {
        "radius_analytic": steady.radius_analytic,
        "radius_measured": steady.radius_measured,
        "radius_error": _relative(steady.radius_measured, steady.radius_analytic),
        "yaw_rate_analytic": steady.yaw_rate_analytic,
        "yaw_rate_measured": steady.yaw_rate_measured,
        "yaw_rate_error": _relative(steady.yaw_rate_measured, steady.yaw_rate_analytic),
        "speed_analytic": steady.speed_analytic,
        "speed_measured": steady.speed_measured,
        "speed_error": _relative(steady.speed_measured, steady.speed_analytic),
        "lateral_accel_analytic": steady.yaw_rate_analytic * steady.speed_analytic,
        "lateral_accel_max": float(np.max(np.abs(lateral_accel(trajectory)))),
        "sideslip_deg": math.degrees(float(np.mean(sideslip(trajectory)[window]))),
        "slip_ratio_left": float(ratios[0]),
        "slip_ratio_right": float(ratios[1]),
        "lift_left_max": float(np.max(trajectory.lift[:, 0])),
        "lift_right_max": float(np.max(trajectory.lift[:, 1])),
        "roll_lift_max": float(np.max(roll)),
        "roll_lift_mean": float(np.mean(roll[window])),
        "normal_force_min": float(np.min(trajectory.normal_force[:, :2])),
        "slide_onset": slide_onset,
        "tip_onset": tip_onset,
        "track_width_factor": track_width_factor(v_left, v_right, length, steady.yaw_rate_measured),
        "final_position_error": float(np.linalg.norm(trajectory.pose[-1, :2] - planned[:2])),
    }


def _relative(measured: float, analytic: float) -> float:
    if analytic == 0.0 or not math.isfinite(analytic):
        return math.nan
    return measured / analytic - 1.0


def _share(caster_share: float) -> float:
    share = finite_number("caster_share", caster_share, minimum=0.0)
    if share >= 1.0:
        raise ValueError(f"caster_share must be in [0, 1), got {caster_share!r}")
    return share
