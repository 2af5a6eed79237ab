"""Closed-form kinematics of the two-wheel vehicle at constant wheel speeds (numpy only).

Liaw, Kuo, Hung, Hu, "A Study of Two-Wheel Vehicle Dynamics with Constant Speed":

    x' = V_P cos(theta)                      (5)
    y' = V_P sin(theta)                      (6)
    theta' = omega = (V_R - V_L) / (2 L)     (7)
    V_P = (V_R + V_L) / 2

Conventions (docs/paper_notes.md): ``half_width`` is L, HALF the track width, in m; wheel
speeds ``v_left``/``v_right`` are linear speeds of the wheel contacts in m/s; heading theta is in
rad, CCW from the X axis; the signed turning radius R > 0 puts the centre of rotation on the
vehicle's left. Every function broadcasts over numpy arrays.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from twowheel_mj.utils.inputs import finite_array, positive_array

ArrayLike = npt.ArrayLike

__all__ = [
    "center_speed",
    "circle_center",
    "com_acceleration",
    "from_twist",
    "integrate_pieces",
    "pose_at",
    "to_twist",
    "turning_radius",
    "wheel_points",
    "wheel_speeds",
    "yaw_rate",
]


def _half_width(half_width: ArrayLike) -> np.ndarray:
    return positive_array("half_width", half_width, "m")


def _finite(name: str, value: ArrayLike) -> np.ndarray:
    return finite_array(name, value)


def _pose(name: str, value: ArrayLike) -> np.ndarray:
    """A finite (..., 3) array of (x m, y m, theta rad), or ValueError naming ``name``."""
    pose = finite_array(name, value)
    if pose.shape[-1:] != (3,):
        raise ValueError(f"{name} must have shape (..., 3) for (x, y, theta), got {pose.shape}")
    return pose


def _scalar_or_array(value: np.ndarray) -> float | np.ndarray:
    return float(value) if value.ndim == 0 else value


def _center_speed(vl, vr):
    """V_P = (V_R + V_L) / 2 on checked floats or arrays (`center_speed`'s arithmetic)."""
    return 0.5 * (vr + vl)


def _yaw_rate(vl, vr, half_width):
    """omega = (V_R - V_L) / (2 L) on checked floats or arrays (`yaw_rate`'s arithmetic)."""
    return (vr - vl) / (2.0 * half_width)


def center_speed(v_left: ArrayLike, v_right: ArrayLike) -> float | np.ndarray:
    """Speed of the reference point P, V_P = (V_R + V_L) / 2 (m/s), text after eq. (7)."""
    vl, vr = _finite("v_left", v_left), _finite("v_right", v_right)
    return _scalar_or_array(_center_speed(vl, vr))


def yaw_rate(v_left: ArrayLike, v_right: ArrayLike, half_width: ArrayLike) -> float | np.ndarray:
    """Yaw rate omega = (V_R - V_L) / (2 L) (rad/s, CCW positive), eq. (7).

    Args:
      v_left: left wheel speed V_L (m/s).
      v_right: right wheel speed V_R (m/s).
      half_width: L, half the track width (m).
    """
    vl, vr = _finite("v_left", v_left), _finite("v_right", v_right)
    return _scalar_or_array(_yaw_rate(vl, vr, _half_width(half_width)))


def turning_radius(
    v_left: ArrayLike, v_right: ArrayLike, half_width: ArrayLike
) -> float | np.ndarray:
    """Signed turning radius R = L (V_R + V_L) / (V_R - V_L) (m), from eqs. (9)-(10), (15).

    R > 0: centre of rotation on the vehicle's left; R < 0: on its right. Exact cases (no
    tolerance here; `twowheel_mj.analytic.motion.classify` applies one):

    - V_R == V_L != 0 (straight): +inf when travelling forward, -inf backward;
    - V_R == -V_L != 0 (self-spin): 0.0;
    - V_R == V_L == 0 (halt): nan, no circle exists.

    Args:
      v_left: V_L (m/s).
      v_right: V_R (m/s).
      half_width: L (m).

    Returns:
      R in m, a float for scalar input, else an array of the broadcast shape.
    """
    vl, vr = np.broadcast_arrays(_finite("v_left", v_left), _finite("v_right", v_right))
    length = _half_width(half_width)
    total, difference = vr + vl, vr - vl
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = length * total / difference
    radius = np.where(difference == 0.0, np.copysign(np.inf, total), radius)
    radius = np.where((difference == 0.0) & (total == 0.0), np.nan, radius)
    radius = np.where((total == 0.0) & (difference != 0.0), 0.0, radius)
    return _scalar_or_array(np.asarray(radius, dtype=float))


def wheel_speeds(
    radius: ArrayLike, rate: ArrayLike, half_width: ArrayLike
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Wheel speeds for a circle of signed radius R at yaw rate mu, Lemma 1 (iii), eqs. (9)-(10).

    V_R = mu (R + L), V_L = mu (R - L); by eq. (15) mu equals the yaw rate omega. A straight line
    (R = inf) has no finite (R, mu) form: use `from_twist` for it.

    Args:
      radius: signed R (m), finite.
      rate: mu = omega (rad/s, CCW positive).
      half_width: L (m).

    Returns:
      (V_L, V_R) in m/s.

    Raises:
      ValueError: for a non-finite radius or rate, or half_width <= 0.
    """
    r, mu = _finite("radius", radius), _finite("rate", rate)
    length = _half_width(half_width)
    return _scalar_or_array(mu * (r - length)), _scalar_or_array(mu * (r + length))


def to_twist(
    v_left: ArrayLike, v_right: ArrayLike, half_width: ArrayLike
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Wheel speeds to the body twist (v, omega) = (V_P, (V_R - V_L) / 2L), in m/s and rad/s."""
    return center_speed(v_left, v_right), yaw_rate(v_left, v_right, half_width)


def from_twist(
    v: ArrayLike, omega: ArrayLike, half_width: ArrayLike
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Twist (v m/s, omega rad/s) to wheel speeds (V_L, V_R) = (v - omega L, v + omega L).

    The inverse of `to_twist`, as a ROS ``cmd_vel`` would be turned into wheel commands.
    """
    speed, rate = _finite("v", v), _finite("omega", omega)
    length = _half_width(half_width)
    return _scalar_or_array(speed - rate * length), _scalar_or_array(speed + rate * length)


def pose_at(
    pose0: ArrayLike,
    v_left: ArrayLike,
    v_right: ArrayLike,
    half_width: ArrayLike,
    t: ArrayLike,
) -> np.ndarray:
    """Exact pose (x, y, theta) at times t under constant wheel speeds: eqs. (5)-(7) integrated.

    With dtheta = omega t, the closed form x = x0 + R [sin(theta0 + dtheta) - sin(theta0)] (and
    the like for y) is rewritten as

        x = x0 + V_P t cos(theta0 + dtheta/2) sinc(dtheta/2)
        y = y0 + V_P t sin(theta0 + dtheta/2) sinc(dtheta/2),   sinc(u) = sin(u)/u,

    which is the same function but has no 0/0 as omega -> 0: straight motion is its omega = 0 limit.

    Args:
      pose0: initial pose (x0 m, y0 m, theta0 rad), shape (..., 3).
      v_left: V_L (m/s).
      v_right: V_R (m/s).
      half_width: L (m).
      t: time since the start (s), >= 0 is not required (the formula runs backwards too).

    Returns:
      Poses of shape broadcast(pose0[..., 0], v_left, v_right, t) + (3,); theta is not wrapped.
    """
    pose = _pose("pose0", pose0)
    time = _finite("t", t)
    speed = np.asarray(center_speed(v_left, v_right))
    rate = np.asarray(yaw_rate(v_left, v_right, half_width))
    return _arc(pose, speed, rate, time)


def _arc(pose: np.ndarray, speed, rate, time) -> np.ndarray:
    """`pose_at` on checked inputs: ``pose`` (..., 3), V_P (m/s), omega (rad/s) and t (s) as
    float arrays (or floats), with V_P and omega as `center_speed` and `yaw_rate` compute them.
    For callers that have checked them once and ask many times (a profile's poses)."""
    x0, y0, theta0 = pose[..., 0], pose[..., 1], pose[..., 2]
    half_turn = 0.5 * rate * time
    chord = speed * time * np.sinc(half_turn / np.pi)  # np.sinc(u) = sin(pi u)/(pi u)
    mid_heading = theta0 + half_turn
    x = x0 + chord * np.cos(mid_heading)
    y = y0 + chord * np.sin(mid_heading)
    theta = theta0 + 2.0 * half_turn
    x, y, theta = np.broadcast_arrays(x, y, theta)
    return np.stack([x, y, theta], axis=-1)


def integrate_pieces(
    pose0: ArrayLike,
    v_left: ArrayLike,
    v_right: ArrayLike,
    half_width: float,
    durations: ArrayLike,
) -> np.ndarray:
    """Poses at the ends of consecutive constant-speed pieces: eqs. (5)-(7) composed exactly.

    Piece k holds (V_L, V_R)[k] for ``durations[k]`` s; each is the exact arc of `pose_at`, and
    the arcs are chained in closed form (heading by a cumulative sum of omega_k d_k, position by
    a cumulative sum of each chord rotated to its heading), so a staircase of physics-step
    commands gets its kinematics with no integration error beyond round-off.

    Args:
      pose0: initial pose (x0 m, y0 m, theta0 rad).
      v_left, v_right: wheel speeds of each piece (m/s), shape (K,).
      half_width: L (m).
      durations: length of each piece (s), shape (K,), >= 0.

    Returns:
      Poses at the start and at every piece end, shape (K + 1, 3); theta not wrapped.
    """
    x0, y0, theta0 = (float(v) for v in _pose("pose0", pose0))
    v_left, v_right = _finite("v_left", v_left), _finite("v_right", v_right)
    d = _finite("durations", durations)
    speed = np.asarray(center_speed(v_left, v_right))
    turn = np.asarray(yaw_rate(v_left, v_right, half_width)) * d
    heading = theta0 + np.concatenate([[0.0], np.cumsum(turn)])
    chord = speed * d * np.sinc(0.5 * turn / np.pi)
    mid = heading[:-1] + 0.5 * turn
    x = x0 + np.concatenate([[0.0], np.cumsum(chord * np.cos(mid))])
    y = y0 + np.concatenate([[0.0], np.cumsum(chord * np.sin(mid))])
    return np.column_stack([x, y, heading])


def wheel_points(pose: ArrayLike, half_width: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Ground points of the wheels, P_L = P + L n and P_R = P - L n with n = (-sin, cos)(theta).

    Args:
      pose: (x, y, theta) of P, shape (..., 3), in m and rad.
      half_width: L (m).

    Returns:
      (P_L, P_R), each of shape (..., 2) in m.
    """
    p = _pose("pose", pose)
    length = _half_width(half_width)
    normal = np.stack([-np.sin(p[..., 2]), np.cos(p[..., 2])], axis=-1)
    offset = np.asarray(length)[..., None] * normal
    return p[..., :2] + offset, p[..., :2] - offset


def circle_center(
    pose: ArrayLike, v_left: ArrayLike, v_right: ArrayLike, half_width: ArrayLike
) -> np.ndarray:
    """Centre (x_c, y_c) of the circle P follows, eqs. (12)-(13): P + R (-sin theta, cos theta).

    A self-spin's centre is P itself (R = 0). A straight run (R = +-inf) and a halt have no centre:
    both give (nan, nan).

    Returns:
      Centres of shape broadcast(pose[..., 0], v_left, v_right) + (2,), in m.
    """
    p = _pose("pose", pose)
    radius = np.asarray(turning_radius(v_left, v_right, half_width))
    finite = np.isfinite(radius)
    r = np.where(finite, radius, np.nan)
    x_c = p[..., 0] - r * np.sin(p[..., 2])
    y_c = p[..., 1] + r * np.cos(p[..., 2])
    x_c, y_c = np.broadcast_arrays(x_c, y_c)
    return np.stack([x_c, y_c], axis=-1)


def com_acceleration(
    v_left: ArrayLike, v_right: ArrayLike, half_width: ArrayLike, com_offset: ArrayLike
) -> float | np.ndarray:
    """Centripetal acceleration (m/s^2) of a point ``com_offset`` m ahead of P (< 0 behind).

    The centre of rotation lies at (0, R) in the body frame (eqs. 12-13), so the point circles it
    at sqrt(R^2 + d^2) and a = omega^2 sqrt(R^2 + d^2) = hypot(V_P omega, omega^2 d): what the
    tyres must hold when d is the centre of mass's offset. 0 when straight; omega^2 |d| in a spin.
    """
    speed = np.asarray(center_speed(v_left, v_right))
    rate = np.asarray(yaw_rate(v_left, v_right, half_width))
    offset = _finite("com_offset", com_offset)
    return _scalar_or_array(np.hypot(speed * rate, rate * rate * offset))
