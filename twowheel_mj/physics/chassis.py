"""The chassis plate the vehicle is built with: where it sits, its size and its inertia.

`twowheel_mj.physics.spec.make_spec` builds the plate; `VehicleParams.yaw_inertia` counts it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["box_inertia", "chassis_plate"]


def box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    """Principal moments of a solid box of full side lengths ``size`` (kg m^2)."""
    x, y, z = size
    return mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])


def chassis_plate(p) -> tuple[np.ndarray, np.ndarray]:
    """Chassis plate of a `VehicleParams` ``p`` (centre in the chassis frame, full sizes): from a
    wheel radius ahead of the axle to the far side of the caster, between the wheels, a thickness
    of 0.3 wheel radii at the centre-of-mass height."""
    ahead = p.wheel_radius if p.caster_offset < 0 else -p.wheel_radius
    behind = p.caster_offset + math.copysign(p.caster_radius, p.caster_offset)
    centre = np.array([(ahead + behind) / 2, 0.0, p.com_height - p.wheel_radius])
    size = np.array(
        [abs(ahead - behind), 2 * p.half_width - 2 * p.wheel_width, 0.3 * p.wheel_radius]
    )
    return centre, size
