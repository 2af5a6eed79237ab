"""The servo numbers derived from a vehicle's fields: gain, torque limit, acceleration limits.

Each function reads a `twowheel_mj.physics.params.VehicleParams` by attribute (its properties
of the same names call these); this module does not import it, as `params` imports this one.
"""

from __future__ import annotations

import math

__all__ = [
    "ACCEL_SHARE",
    "DESIGN_FRICTION",
    "GRAVITY",
    "RAMP_CLAMP_SHARE",
    "SERVO_SHARE",
    "TRACTION_SHARE",
    "accel_limit",
    "max_ramp_accel",
    "servo_gain",
    "servo_torque_limit",
]

GRAVITY = 9.81
"""Magnitude of gravity in ``models/scene.xml`` (m/s^2), for the derived servo numbers."""

SERVO_SHARE = 0.2
"""Derived servo gain kv as a share of J_eff / timestep (see `servo_gain`)."""

RAMP_CLAMP_SHARE = 0.2
"""Most of the torque limit one ramp step may move the servo's force estimate by."""

TRACTION_SHARE = 0.5
"""Derived torque limit as a share of the wheel's static traction torque mu_0 N_w r."""

DESIGN_FRICTION = 1.0
"""mu_0, the friction a derived motor is sized for: rubber on a dry floor."""

ACCEL_SHARE = 0.5
"""Derived acceleration limit as a share of what torque and friction allow (`accel_limit`)."""


def servo_gain(p) -> float:
    """kv (N m s/rad): ``actuator_kv``, or derived as SERVO_SHARE J_eff / timestep.

    J_eff = I_w + m r^2 / 2 is the inertia a wheel's servo drives on the ground (its own spin
    and half the vehicle's mass at radius r); J_eff / kv is the speed loop's time constant,
    here 1 / SERVO_SHARE = 5 timesteps. A stiffer loop is what MuJoCo's clamp cannot
    follow: it clamps the servo's force *estimate* kv (ctrl - qvel) to the torque limit
    before the implicit step, and a ramp moves ctrl by max_accel dt / r per step, so the
    estimate jumps by kv max_accel dt / r. With the paper vehicle's former kv = 2e4 that
    is 205 N m per step at 1.78 m/s^2, past its 143 N m limit: the clamp breaks the implicit
    linearisation and the servos chatter at +-limit every other step (measured: both wheels
    at +-143 N m in anti-phase, a 2.7 mrad heading drift over a 5 m straight; at 2.5 steps
    a 5 m/s straight still drifted 8.7 mrad, at 5 steps 1e-11 rad). At this gain the jump
    is at most 0.2 of the limit (`max_ramp_accel`). The cost, compliance (the turn's
    steady torque needs a speed error torque / kv, r^2 d m V_P / (2 L^2 kv)), is what the
    servo's load feedforward (``servo_feedforward``) removes.
    """
    if p.actuator_kv is not None:
        return float(p.actuator_kv)
    inertia = p.wheel_spin_inertia + p.total_mass * p.wheel_radius**2 / 2
    return SERVO_SHARE * inertia / p.timestep


def max_ramp_accel(p) -> float:
    """Largest ramp acceleration (m/s^2) whose per-step command change keeps the servo's
    force estimate within RAMP_CLAMP_SHARE of the torque limit: kv a dt / r <= 0.2 torque
    (see `servo_gain`)."""
    return (RAMP_CLAMP_SHARE * p.servo_torque_limit * p.wheel_radius
            / (p.servo_gain * p.timestep))  # fmt: skip


def servo_torque_limit(p) -> float:
    """Torque limit (N m): ``torque_limit``, or TRACTION_SHARE mu_0 N_w r: half of the torque
    the wheel's traction passes on a dry floor (mu_0 = DESIGN_FRICTION), so a start at the
    limit does not spin it. The motor is sized for the vehicle, not for the floor: a
    friction sweep keeps it."""
    if p.torque_limit is not None:
        return float(p.torque_limit)
    return TRACTION_SHARE * DESIGN_FRICTION * p.wheel_load * p.wheel_radius


def accel_limit(p) -> float:
    """Acceleration limit of each wheel's contact point (m/s^2): ``max_accel``, or derived.

    Derived as ACCEL_SHARE (0.5) of the smallest of: what the torque limit gives in a
    straight start (torque / (r (m/2 + I_w / r^2))), in a spin start (torque /
    (r (I_P / (2 L^2) + I_w / r^2)), the wheels pushing the yaw inertia about P), and what
    friction holds, mu g (1 - f_c). The half leaves the servo room to hold the ratio of the
    wheel speeds (the turn needs torque too) so it never saturates.
    """
    if p.max_accel is not None:
        return float(p.max_accel)
    r, torque = p.wheel_radius, p.servo_torque_limit
    spin_mass = p.wheel_spin_inertia / r**2
    straight = torque / (r * (p.total_mass / 2 + spin_mass))
    spin = torque / (r * (p.yaw_inertia / (2 * p.half_width**2) + spin_mass))
    grip = p.friction * GRAVITY * (1.0 - p.caster_weight_share)
    return min(ACCEL_SHARE * min(straight, spin, grip), p.max_ramp_accel)


def steady_torques(p, v_left: float, v_right: float) -> tuple[float, float]:
    """Wheel torques (N m, left, right) that a steady constant-speed motion (V_L, V_R) (m/s)
    needs of the servos, rolling without slip.

    The centre of mass sits d = -m_c x_c / m behind the axle, so circling at omega it needs a
    centripetal force at the CoM whose component along the heading the wheels must push:
    F_L + F_R = m omega^2 d, and its lateral part m a (a = omega V_P) at the lever d turns the
    chassis about P, which the wheels' difference holds: F_R - F_L = -m a d / L. The torques are
    r F. A spin in place (a = 0) needs r m omega^2 d / 2 of each wheel: 131 N m at 5.5 m/s on
    the paper car, against its 143 N m limit.
    """
    r, length, mass = p.wheel_radius, p.half_width, p.total_mass
    behind = -p.chassis_mass * p.com_offset / mass
    rate = (v_right - v_left) / (2.0 * length)
    accel = rate * 0.5 * (v_left + v_right)
    common = mass * rate * rate * behind
    differential = mass * accel * behind / length
    return (0.5 * r * (common + differential), 0.5 * r * (common - differential))


def ramp_torques(p, v_left: float, v_right: float) -> tuple[float, float]:
    """Wheel torque (N m, left, right) per m/s^2 of a ratio-preserving ramp into (V_L, V_R),
    the acceleration given at the faster wheel's contact (the ramp profile's).

    The wheels accelerate at a_i = A V_i / V_max; P at a_P = (a_L + a_R) / 2 and the heading at
    alpha = (a_R - a_L) / (2 L), which take the forces m a_P / 2 -+ I_P alpha / (2 L) (I_P the
    yaw inertia about P), and each wheel's spin I_w a_i / r^2 more (the servo feedforward's
    model, `twowheel_mj.physics.feedforward`).
    """
    fastest = max(abs(v_left), abs(v_right))
    if fastest == 0.0:
        return (0.0, 0.0)
    r, length = p.wheel_radius, p.half_width
    a_left, a_right = v_left / fastest, v_right / fastest
    push = p.total_mass * 0.25 * (a_left + a_right)
    turn = p.yaw_inertia * (a_right - a_left) / (4.0 * length * length)
    spin = p.wheel_spin_inertia / r
    return (r * (push - turn) + spin * a_left, r * (push + turn) + spin * a_right)


def program_accel(p, segments) -> float:
    """The ramp acceleration (m/s^2) for a program of ``segments``: `accel_limit`, lowered
    where the end of a ramp into a segment, its steady torque (`steady_torques`) plus the
    ramp's (`ramp_torques`), would pass the servo limit. Only where ``max_accel`` is derived:
    a given one is kept.

    A 5.5 m/s spin on the paper car holds 131 N m steady: a ramp at the derived 1.78 m/s^2
    asked 131 + 35 N m at its end and sat at the 143 N m limit for 0.7 s (P drifted 13 mm).
    """
    limit = accel_limit(p)
    if p.max_accel is not None:
        return limit
    torque = servo_torque_limit(p)
    for segment in segments:
        steady = steady_torques(p, segment.v_left, segment.v_right)
        per_accel = ramp_torques(p, segment.v_left, segment.v_right)
        for need, slope in zip(steady, per_accel, strict=True):
            room = torque - math.copysign(1.0, slope) * need
            if slope != 0.0 and room > 0.0:
                limit = min(limit, room / abs(slope))
    return limit


def check_holdable(p, segments) -> None:
    """Refuse a program whose steady torque exceeds the servo limit, naming the first segment.

    Raises:
      ValueError: one line with the segment, the torque it needs and the limit.
    """
    torque = servo_torque_limit(p)
    for i, segment in enumerate(segments):
        left, right = steady_torques(p, segment.v_left, segment.v_right)
        need = max(abs(left), abs(right))
        if need > torque:
            raise ValueError(
                f"segments[{i}] (V_L = {segment.v_left:g}, V_R = {segment.v_right:g} m/s) needs "
                f"{need:.4g} N m of steady wheel torque, beyond the servo limit {torque:.4g} N m "
                f"(the turn's centripetal force at the centre of mass behind the axle); slow it "
                f"down, or pass allow_saturation=True (--allow-saturation) to see it saturate"
            )
