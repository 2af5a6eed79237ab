"""The ROS 2 ``diff_drive_controller`` parameters as `VehicleParams` field values (`from_ros`).

`twowheel_mj.physics.params.VehicleParams.from_ros` builds the vehicle from these values; this
module does not import it.
"""

from __future__ import annotations

from collections.abc import Container

from twowheel_mj.utils.inputs import positive

__all__ = ["wheel_fields"]


def wheel_fields(
    *,
    wheel_separation: float,
    wheel_radius: float,
    wheel_separation_multiplier: float = 1.0,
    left_wheel_radius_multiplier: float = 1.0,
    right_wheel_radius_multiplier: float = 1.0,
    given: Container[str] = (),
) -> dict[str, float]:
    """The `VehicleParams` fields a ROS 2 ``diff_drive_controller`` configuration gives.

    ROS names the FULL track width ``wheel_separation`` (= 2L) and corrects its nominal
    ``wheel_separation`` and ``wheel_radius`` by multipliers (calibration factors: the real
    separation is ``wheel_separation * wheel_separation_multiplier``, the real left radius
    ``wheel_radius * left_wheel_radius_multiplier``). These are the real vehicle's:

    ====================================  ==================================================
    ROS parameter                         VehicleParams
    ====================================  ==================================================
    wheel_separation * separation mult.   2 * half_width
    wheel_radius * (left + right mult)/2  wheel_radius (the mean real radius)
    left / right wheel_radius_multiplier  left / right_wheel_radius_scale, over their mean
    ====================================  ==================================================

    Equal multipliers fold into ``wheel_radius`` (scales 1) and the vehicle drives as ROS's
    would. Unequal ones build wheels of different sizes, but the project's runners command
    both wheels with the mean ``wheel_radius``, where ROS divides each wheel's command by
    its own corrected radius: a twist that a calibrated ROS robot drives straight curves
    here (0.98 / 1.02 on the TurtleBot3's wheels: 0.025 rad/s at 0.1 m/s), the drift of an
    uncalibrated robot that docs/odometry_calibration.md measures and corrects. The odometry
    that knows them, as ROS's does, is `twowheel_mj.control.odometry.OdometryParams.from_ros` of the
    same parameters.

    Args:
      wheel_separation, wheel_radius, wheel_separation_multiplier,
      left_wheel_radius_multiplier, right_wheel_radius_multiplier: as `VehicleParams.from_ros`.
      given: the names of the other fields the caller gives (none may be one of these).

    Returns:
      ``half_width``, ``wheel_radius``, ``left_wheel_radius_scale`` and
      ``right_wheel_radius_scale``.

    Raises:
      ValueError: a parameter that is not a finite number > 0 (named), or a field in ``given``
        that the ROS parameters give.
    """
    separation = positive("wheel_separation", wheel_separation, "m")
    radius = positive("wheel_radius", wheel_radius, "m")
    multipliers = [
        positive(name, value, "(a ratio)")
        for name, value in (
            ("wheel_separation_multiplier", wheel_separation_multiplier),
            ("left_wheel_radius_multiplier", left_wheel_radius_multiplier),
            ("right_wheel_radius_multiplier", right_wheel_radius_multiplier),
        )
    ]
    for taken in ("half_width", "wheel_radius", "left_wheel_radius_scale",
                  "right_wheel_radius_scale"):  # fmt: skip
        if taken in given:
            raise ValueError(f"{taken} comes from the ROS parameters; do not give it too")
    ratio = multipliers[1] / multipliers[2]
    if not 1 / 3 <= ratio <= 3:  # each radius over the mean, 2 r / (1 + r), stays in [0.5, 1.5]
        raise ValueError(
            "left_wheel_radius_multiplier / right_wheel_radius_multiplier must be in [1/3, 3] "
            f"(each wheel's radius 0.5-1.5x their mean), got {multipliers[1]:g} / "
            f"{multipliers[2]:g} = {ratio:.4g}"
        )
    mean = 0.5 * (multipliers[1] + multipliers[2])
    return {
        "half_width": 0.5 * separation * multipliers[0],
        "wheel_radius": radius * mean,
        "left_wheel_radius_scale": multipliers[1] / mean,
        "right_wheel_radius_scale": multipliers[2] / mean,
    }
