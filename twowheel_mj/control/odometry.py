"""Wheel odometry: dead reckoning of P's pose from the wheel encoders (numpy only).

What a differential-drive robot knows about where it is. Each update takes the two encoder
angles phi_L, phi_R (rad), turns their increments into wheel travel s = r_i dphi_i with the
*believed* wheel radii, and integrates eqs. (5)-(7) of Liaw et al. over the increment:

    d = (s_R + s_L) / 2,   dtheta = (s_R - s_L) / (2 L)          (eqs. 5-7 over one update)

exactly along the arc (constant wheel speeds over an update, the paper's own assumption):

    x += (d / dtheta) [sin(theta + dtheta) - sin(theta)]
    y -= (d / dtheta) [cos(theta + dtheta) - cos(theta)]

with the second-order Runge-Kutta step x += d cos(theta + dtheta / 2) (and sin for y) when
|dtheta| < `EXACT_MIN_TURN`, as ROS's ``diff_drive_controller`` (``Odometry::integrateExact``,
threshold 1e-6 rad) does: the arc formula divides by dtheta.

The believed radii and half width (`OdometryParams`) may differ from the vehicle's, so that a
mis-calibrated robot can be simulated; ROS's ``wheel_separation_multiplier`` and
``left/right_wheel_radius_multiplier`` map onto them (`OdometryParams.from_ros`). Encoders may be
quantised to N ticks per revolution and carry seeded Gaussian reading noise (`Encoders`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twowheel_mj.utils.inputs import finite_array, finite_number, integer

__all__ = [
    "EXACT_MIN_TURN",
    "Encoders",
    "Odometry",
    "OdometryParams",
    "dead_reckon",
    "integrate_increment",
]

EXACT_MIN_TURN = 1e-6
"""Heading increment (rad) below which the exact arc gives way to the RK2 step (ROS's value).

At 1e-6 rad the two differ by d dtheta^2 / 24 ~ 4e-14 d: below double round-off of x."""


def integrate_increment(
    pose: tuple[float, float, float], distance: float, turn: float
) -> tuple[float, float, float]:
    """Advance (x m, y m, theta rad) by a travel ``distance`` (m) of P and a ``turn`` (rad).

    Exact arc (eqs. 5-7 at constant speeds over the increment); RK2 below `EXACT_MIN_TURN`.
    """
    x, y, theta = pose
    if abs(turn) < EXACT_MIN_TURN:
        heading = theta + 0.5 * turn
        return x + distance * math.cos(heading), y + distance * math.sin(heading), theta + turn
    radius = distance / turn
    new = theta + turn
    return (
        x + radius * (math.sin(new) - math.sin(theta)),
        y - radius * (math.cos(new) - math.cos(theta)),
        new,
    )


@dataclasses.dataclass(frozen=True)
class OdometryParams:
    """What the robot believes about its wheels, and how its encoders read.

    Attributes:
      left_wheel_radius: believed left wheel radius r_L (m), > 0.
      right_wheel_radius: believed right wheel radius r_R (m), > 0.
      half_width: believed L, half the wheel separation (m), > 0. ROS's ``wheel_separation``
        is 2 L.
      ticks_per_rev: encoder resolution N (counts per wheel revolution); None = exact angles.
      noise_std: standard deviation of white Gaussian noise on each angle reading (rad), >= 0,
        added before quantisation. A reading error, so it does not accumulate.
    """

    left_wheel_radius: float
    right_wheel_radius: float
    half_width: float
    ticks_per_rev: int | None = None
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        for name, unit in (
            ("left_wheel_radius", "m"),
            ("right_wheel_radius", "m"),
            ("half_width", "m"),
        ):
            value = finite_number(name, getattr(self, name), unit, minimum=0.0, strict=True)
            object.__setattr__(self, name, value)
        if self.ticks_per_rev is not None:  # None: exact angles
            integer("ticks_per_rev", self.ticks_per_rev, minimum=1)
        noise = finite_number("noise_std", self.noise_std, "rad", minimum=0.0)
        object.__setattr__(self, "noise_std", noise)

    @classmethod
    def nominal(cls, wheel_radius: float, half_width: float, **encoder: object) -> OdometryParams:
        """Both wheels at ``wheel_radius`` (m), ``half_width`` L (m): a robot as designed."""
        return cls(wheel_radius, wheel_radius, half_width, **encoder)

    @classmethod
    def from_ros(
        cls,
        wheel_radius: float,
        wheel_separation: float,
        *,
        wheel_separation_multiplier: float = 1.0,
        left_wheel_radius_multiplier: float = 1.0,
        right_wheel_radius_multiplier: float = 1.0,
        **encoder: object,
    ) -> OdometryParams:
        """ROS 2 ``diff_drive_controller`` parameters: r_i = multiplier_i r, L = mult b / 2."""
        return cls(
            left_wheel_radius_multiplier * wheel_radius,
            right_wheel_radius_multiplier * wheel_radius,
            0.5 * wheel_separation_multiplier * wheel_separation,
            **encoder,
        )

    def ros_multipliers(self, wheel_radius: float, half_width: float) -> dict[str, float]:
        """These parameters as ROS multipliers of a nominal ``wheel_radius`` and L (m)."""
        return {
            "wheel_separation_multiplier": self.half_width / half_width,
            "left_wheel_radius_multiplier": self.left_wheel_radius / wheel_radius,
            "right_wheel_radius_multiplier": self.right_wheel_radius / wheel_radius,
        }


class Encoders:
    """Turns true wheel joint angles into encoder readings (rad): noise, then quantisation.

    Quantisation floors to whole ticks (an incremental encoder's count): reading =
    floor(phi / q) q with q = 2 pi / N. Noise uses ``numpy.random.default_rng(seed)``.
    """

    def __init__(self, params: OdometryParams, *, seed: int | None = 0):
        self.params = params
        self._rng = np.random.default_rng(seed) if params.noise_std > 0 else None
        ticks = params.ticks_per_rev
        self._quantum = None if ticks is None else 2.0 * math.pi / ticks

    def read(self, phi_left: float, phi_right: float) -> tuple[float, float]:
        """One reading of both encoders from the true angles (rad)."""
        if self._rng is not None:
            noise = self._rng.normal(0.0, self.params.noise_std, size=2)
            phi_left, phi_right = phi_left + float(noise[0]), phi_right + float(noise[1])
        if self._quantum is not None:
            q = self._quantum
            phi_left, phi_right = math.floor(phi_left / q) * q, math.floor(phi_right / q) * q
        return phi_left, phi_right


class Odometry:
    """Online dead reckoning: feed encoder readings one at a time, read the pose.

    Attributes:
      pose: current (x m, y m, theta rad) of P; theta unwrapped.
      distance: path length travelled by P so far, sum of |d| over updates (m).
    """

    def __init__(
        self,
        params: OdometryParams,
        pose0: tuple[float, float, float],
        phi0: tuple[float, float],
    ):
        """Start at ``pose0`` with the encoders reading ``phi0`` (rad, already read)."""
        self.params = params
        self.pose = tuple(float(v) for v in pose0)
        self.distance = 0.0
        self._phi = (float(phi0[0]), float(phi0[1]))

    def update(self, phi_left: float, phi_right: float) -> None:
        """Integrate the increment from the previous reading to this one (rad)."""
        p = self.params
        s_left = p.left_wheel_radius * (phi_left - self._phi[0])
        s_right = p.right_wheel_radius * (phi_right - self._phi[1])
        self._phi = (phi_left, phi_right)
        distance = 0.5 * (s_right + s_left)
        self.pose = integrate_increment(
            self.pose, distance, (s_right - s_left) / (2 * p.half_width)
        )
        self.distance += abs(distance)


def dead_reckon(
    wheel_angle: np.ndarray,
    params: OdometryParams,
    pose0: tuple[float, float, float],
    *,
    seed: int | None = 0,
) -> np.ndarray:
    """Odometry pose at every row of logged encoder angles (what `Odometry` gives online).

    Args:
      wheel_angle: true wheel joint angles (left, right) (rad), shape (N, 2), e.g.
        ``Trajectory.wheel_angle``; row 0 is where the odometry starts.
      params: the robot's beliefs and encoder model.
      pose0: pose of P at row 0 (x m, y m, theta rad).
      seed: seed of the reading noise (used only when ``params.noise_std`` > 0).

    Returns:
      (x, y, theta) per row, shape (N, 3); theta unwrapped.

    Raises:
      ValueError: ``wheel_angle`` not of shape (N >= 1, 2) or not finite.
    """
    angles = finite_array("wheel_angle", wheel_angle, "rad")
    if angles.ndim != 2 or angles.shape[1] != 2 or len(angles) < 1:
        raise ValueError(f"wheel_angle must have shape (N >= 1, 2), got {angles.shape}")
    encoders = Encoders(params, seed=seed)
    odometry = Odometry(params, pose0, encoders.read(*angles[0]))
    poses = np.empty((len(angles), 3))
    poses[0] = odometry.pose
    for i in range(1, len(angles)):
        odometry.update(*encoders.read(*angles[i]))
        poses[i] = odometry.pose
    return poses
