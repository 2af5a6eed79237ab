"""Faults of a run: `SimulationError`, MuJoCo's warnings, and the flip and wheel-lift check."""

from __future__ import annotations

import math
import operator

import mujoco
import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics.vehicle import Vehicle, upright_of
from twowheel_mj.utils.inputs import finite_number

__all__ = [
    "CHECK_BLOCK",
    "MAX_WHEEL_LIFT",
    "MIN_UPRIGHT",
    "TURN_FAULT_SHARE",
    "LiftCheck",
    "SimulationError",
    "raise_on_warning",
]

MAX_WHEEL_LIFT = 0.02
"""Default limit on a wheel centre's rise above its resting height (m) before a run is stopped.

2 cm is ~6% of the paper vehicle's wheel radius: a wheel that high is off the ground (the vehicle
tips; under the former soft slide model, its sliding wheels hop) and the kinematic model no
longer describes it. None disables
the check (the slip sweeps record lift instead)."""

MIN_UPRIGHT = math.cos(math.radians(45.0))
"""A chassis whose up axis tilts more than 45 deg from vertical has flipped over."""

TURN_FAULT_SHARE = 0.5
"""A wheel lift at a lateral acceleration below this share of the static tip and slide limits
is reported as a bounce (servo, step command), not as the turn's doing."""

CHECK_BLOCK = 50
"""Samples between fault checks of a single run (0.5 s at the defaults): checking every sample
in Python costs more than the recording itself; a fault is still reported at its own sample."""


class SimulationError(ValueError):
    """The physics left the regime a run can report on: divergence, a flip, a lifted wheel.

    A ValueError because the inputs (speeds, timestep, vehicle) caused it; the message names the
    time, the segment and the likely fix. ``time`` and ``segment`` hold the same facts.
    """

    def __init__(self, message: str, *, time: float, segment: int):
        super().__init__(f"at t = {time:.3f} s (segment {segment}): {message}")
        self.time = time
        self.segment = segment


def raise_on_warning(
    data: mujoco.MjData, *, time: float, segment: int, until: float | None = None
) -> None:
    """Raise `SimulationError` if MuJoCo has counted any warning in ``data``.

    ``until`` (s), when given, says the warning came between ``time`` and ``until``.
    """
    counts = data.warning.number
    if np.any(counts):
        kinds = [mujoco.mjtWarning(i).name.removeprefix("mjWARN_") for i in np.flatnonzero(counts)]
        hint = ""
        if "BADQACC" in kinds or "BADQPOS" in kinds or "BADQVEL" in kinds:
            hint = "; the physics diverged: use a smaller timestep or softer actuator gain"
        window = f" (between t = {time:.3f} and {until:.3f} s)" if until is not None else ""
        raise SimulationError(
            f"MuJoCo warning {', '.join(kinds)}{window}{hint}", time=time, segment=segment
        )


class LiftCheck:
    """Flips and lifted wheels in blocks of sensordata rows."""

    def __init__(self, vehicle: Vehicle, max_wheel_lift: float | None):
        if max_wheel_lift is not None:
            finite_number("max_wheel_lift", max_wheel_lift, "m (or None)", minimum=0, strict=True)
        slices = vehicle.sensor_slices()
        self.quat = slices["axle_quat"]
        self.linvel = slices["axle_linvel"]
        self.yaw_rate = slices["axle_angvel"].start + 2
        self.lift_index = [slices["left_wheel_pos"].start + 2, slices["right_wheel_pos"].start + 2]
        q = self.quat.start
        self._fine_values = operator.itemgetter(q + 1, q + 2, *self.lift_index)  # `fine`'s
        self.max_wheel_lift = max_wheel_lift
        self.soft = vehicle.params.slide_model == "soft"
        self.rest_height = None  # set by the engine once settled
        g = vehicle.geometry
        self.wheel_radius, self.half_width, self.com_offset = (
            g.wheel_radius,
            g.half_width,
            g.com_offset,
        )
        self.slide_limit = g.lateral_accel_limit
        # Static roll over the outer wheel: the inner wheel unloads at a = g (1 - f_c) L / h.
        self.tip_limit = g.gravity * (1.0 - g.caster_share) * g.half_width / g.com_height

    @property
    def rest_height(self) -> np.ndarray | None:
        """Wheel centres' heights at rest (left, right) (m), or None before the engine settles."""
        return self._rest_height

    @rest_height.setter
    def rest_height(self, value: np.ndarray | None) -> None:
        self._rest_height = value
        # The same two heights as floats, for the checks made once per control period.
        self.rest_floats = None if value is None else (float(value[0]), float(value[1]))

    def fine(self, row: np.ndarray | list[float]) -> bool:
        """True when one sensordata row, an array or its ``tolist()``, is upright with both
        wheels down (plain floats: a stepper reads its row once per period, as a list)."""
        qx, qy, left, right = self._fine_values(row if type(row) is list else row.tolist())
        if not 1.0 - 2.0 * (qx * qx + qy * qy) >= MIN_UPRIGHT:
            return False
        if self.max_wheel_lift is None:
            return True
        limit, (rest_left, rest_right) = self.max_wheel_lift, self.rest_floats
        return left - rest_left <= limit and right - rest_right <= limit

    def first_fault(self, rows: np.ndarray, ctrl: np.ndarray) -> tuple[int, str] | None:
        """(row index, message) of the first flipped or lifted row among ``rows`` (k, nsd),
        ``ctrl`` the wheel-speed commands in effect (k, 2) (rad/s)."""
        flipped = upright_of(rows[:, self.quat]) < MIN_UPRIGHT
        lifted = np.zeros(len(rows), dtype=bool)
        if self.max_wheel_lift is not None:
            lift = rows[:, self.lift_index] - self.rest_height
            lifted = np.any(lift > self.max_wheel_lift, axis=1)
        bad = np.flatnonzero(flipped | lifted)
        if not bad.size:
            return None
        i = int(bad[0])
        if flipped[i]:
            return i, (
                "the vehicle flipped over (chassis tilted beyond 45 deg); lower com_height "
                "or the speeds"
            )
        high, low = (0, 1) if lift[i, 0] > lift[i, 1] else (1, 0)
        side, other = ("left", "right") if high == 0 else ("right", "left")
        # A lifted wheel is a roll (tipping) or an over-stiff servo bouncing a light vehicle;
        # under the former soft slide model also the hop of sliding wheels (up to 35 mm). The
        # CoM acceleration the command asks for, beside both limits, says which: the measured
        # one is inflated by the bounce itself.
        v_left, v_right = ctrl[i] * self.wheel_radius
        accel = float(kinematics.com_acceleration(v_left, v_right, self.half_width,
                                                  self.com_offset))  # fmt: skip
        # The static limits ignore roll inertia and the caster (a ramped turn lifted a wheel at
        # 0.91 of the tip limit); only far below both is the turn ruled out.
        if accel >= TURN_FAULT_SHARE * min(self.tip_limit, self.slide_limit):
            hop = ", or hopping as it slides (slide_model='soft')" if self.soft else ""
            cause = (
                f"the vehicle is tipping (its roll lifts the wheel){hop}; lower the lateral "
                "acceleration or com_height"
            )
        else:
            cause = (
                "far below both limits, so not the turn: the wheels bounce (a servo too "
                "stiff for this vehicle, or a step command); lower actuator_kv or max_accel"
            )
        return i, (
            f"the {side} wheel left the ground ({lift[i, high] * 1000:.1f} mm above rest, the "
            f"{other} {lift[i, low] * 1000:.1f} mm; limit {self.max_wheel_lift * 1000:g} mm) "
            f"with the command asking {accel:.3g} m/s^2 of the centre of mass (tips at "
            f"{self.tip_limit:.3g}, slides at {self.slide_limit:.3g}): {cause}"
        )
