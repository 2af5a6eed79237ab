"""The servo numbers derived from a vehicle's fields: gain, torque limit, acceleration limits.

Each function reads a `twowheel_mj.physics.params.VehicleParams` by attribute (its properties
of the same names call these); this module does not import it, as `params` imports this one.
"""

from __future__ import annotations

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
