"""The wheel servos' load feedforward: the steady (and planned) torque of the commanded motion."""

from __future__ import annotations

import numpy as np

from twowheel_mj.physics.vehicle import Vehicle

__all__ = [
    "ServoFeedforward",
]


class ServoFeedforward:
    """The wheel servos' load feedforward: the steady torque of the commanded motion.

    A velocity servo makes torque only from a speed error, torque / kv, and a steady turn needs
    torque: the centre of mass sits d behind the axle, so its centripetal acceleration
    omega^2 (d, R) (body frame, P at the origin, centre of rotation at (0, R)) has a forward
    part, and the lateral force at the axle turns it about the CoM unless the wheels push
    differently. Rigid-body statics with a frictionless caster give the wheels' forward forces

        F_L + F_R = m omega^2 d,    L (F_R - F_L) = -d m omega^2 R = -d m V_P omega

    so F_L,R = (m d / 2) (omega^2 +- V_P omega / L), from eqs. (5)-(7) of the commanded speeds.
    A planned acceleration (a_P of P, alpha of the heading) adds m a_P / 2 -+ I_P alpha / (2 L)
    to the forces and I_w a_w to each wheel's torque (a_w its commanded spin acceleration,
    rad/s^2; I_P the yaw inertia about P, I_w the wheel's spin inertia). The servo is sent
    ctrl + tau / kv (rad/s), tau = r F (+ I_w a_w): the speed plus the error that makes the
    torque. Exact for rolling without slip; slip and
    unplanned jumps are left to the loop.

    Args:
      vehicle: its compiled geometry (m, d, r, L) and servo gain (read from the model).
      enabled: False gives the plain velocity servo (the commands unchanged).
    """

    def __init__(self, vehicle: Vehicle, *, enabled: bool = True):
        g = vehicle.geometry
        kv = float(vehicle.model.actuator_gainprm[vehicle.index.left_motor, 0])
        self.enabled = enabled
        self._r, self._length = g.wheel_radius, g.half_width
        self._md = g.total_mass * -g.com_offset  # m d, d > 0 behind the axle (kg m)
        self._gain = g.wheel_radius / kv  # servo command per unit wheel force (r / kv)
        self._mass = g.total_mass
        self._yaw_inertia = vehicle.params.yaw_inertia  # I_P (kg m^2)
        self._spin = vehicle.params.wheel_spin_inertia / kv  # per unit wheel accel (rad/s^2)

    def __call__(self, ctrl: np.ndarray, accel: np.ndarray | None = None) -> np.ndarray:
        """Servo commands (rad/s) for wheel-speed commands ``ctrl`` (rad/s), shape (..., 2),
        changing at ``accel`` (rad/s^2, same shape, or None)."""
        if not self.enabled:
            return ctrl
        if np.ndim(ctrl) == 1:  # one vehicle: plain floats, as this runs at every command
            return np.array(self.one(float(ctrl[0]), float(ctrl[1]), accel))
        ctrl = np.asarray(ctrl, dtype=float)
        accels = None if accel is None else np.asarray(accel, dtype=float).reshape(-1, 2)
        return self.rows(ctrl.reshape(-1, 2), accels).reshape(ctrl.shape)

    def rows(self, ctrl: np.ndarray, accel: np.ndarray | None) -> np.ndarray:
        """`one` of every row of ``ctrl`` (K, 2) (rad/s) at ``accel`` (K, 2) (rad/s^2, or
        None), shape (K, 2): the same arithmetic (`_servo`) on arrays, so each row is `one`'s
        bit for bit (a run's commands computed up front)."""
        ctrl = np.asarray(ctrl, dtype=float)
        if not self.enabled:
            return ctrl.copy()
        a_left = a_right = None
        if accel is not None:
            accel = np.asarray(accel, dtype=float)
            a_left, a_right = accel[:, 0], accel[:, 1]
        return np.column_stack(self._servo(ctrl[:, 0], ctrl[:, 1], a_left, a_right))

    def one(self, left: float, right: float, accel) -> tuple[float, float]:
        """Servo commands (rad/s) for one vehicle's wheel-speed commands (rad/s), changing at
        ``accel`` ((left, right) rad/s^2, or None)."""
        if accel is None:
            return self._servo(left, right, None, None)
        return self._servo(left, right, float(accel[0]), float(accel[1]))

    def _servo(self, left, right, a_left, a_right):
        """The servo commands (left, right) for wheel-speed commands and their rates (a_left is
        None: no rate), on floats (`one`, every step) or on arrays (`rows`): only +, -, * and /,
        which numpy applies element by element as Python does to floats, so both agree bitwise."""
        r, length, gain = self._r, self._length, self._gain
        speed = 0.5 * r * (left + right)
        rate = r * (right - left) / (2.0 * length)
        half = 0.5 * self._md * gain
        common, differential = half * rate * rate, half * speed * rate / length
        spin_left = spin_right = 0.0
        if a_left is not None:
            alpha = r * (a_right - a_left) / (2.0 * length)
            common = common + 0.25 * self._mass * r * (a_left + a_right) * gain
            differential = differential - self._yaw_inertia * alpha / (2.0 * length) * gain
            spin_left, spin_right = self._spin * a_left, self._spin * a_right
        return (left + common + differential + spin_left,
                right + common - differential + spin_right)  # fmt: skip
