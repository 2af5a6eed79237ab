"""Sweep grids: axis name -> values, expanded into `Case` (one constant-speed run each).

Axes: ``v_left``, ``v_right`` (m/s); or ``speed`` (V_P, m/s) with ``radius`` (R, m, signed;
Lemma 1 gives the wheel speeds); ``heading`` (initial theta, rad); ``duration`` (s); ``ramp``
(s); any `VehicleParams` field (``friction``, ``chassis_mass``, ``com_height``, ``com_offset``,
``actuator_kv``, ``torque_limit``, ``cone``, ``wheel_geom``, ``wheel_radius``, ...); and
``contact_timeconst`` (s), the contact softness solref[0] with damping ratio 1.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.utils.inputs import finite_number

__all__ = ["CASE_PROFILE", "DEFAULT_DURATION", "DRIVE_AXES", "MAX_CASES", "Case", "expand_grid"]

DEFAULT_DURATION = 10.0
"""Seconds each sweep run drives (s): 2 s of start transient, then 8 s of steady window."""

MAX_CASES = 100_000
"""Most cases one grid may expand to (a 1,000-run slip map of 10 s runs took 158-193 s on 2
cores at load 4-7, `benchmarks/sweep_speed.py --parts 4`: 10^5 runs are hours)."""

RAMP_STEPS = 20
"""Steps of a ramp's staircase: each raises the speeds by 5%, a jump the servo follows in a few
milliseconds, so the start's acceleration is set by the ramp, not by the torque limit."""

SETTLE_AFTER_RAMP = 1.5
"""Seconds after a ramp before the steady window opens (s): the yaw and sideslip transients of the
paper vehicle decay within about 1 s of the last step (docs/slip_study.md)."""

CASE_PROFILE = "step"
"""Motion profile a `Case` runs with: its ramp is its own staircase (`Case.program`), so the
servos get exactly those segments (the slip study's runs, docs/slip_study.md)."""

DRIVE_AXES = ("v_left", "v_right", "speed", "radius", "heading", "duration", "ramp")
"""Axes that set the program rather than the vehicle."""

_PARAM_AXES = tuple(f.name for f in dataclasses.fields(VehicleParams))
_ALIASES = ("contact_timeconst",)


@dataclasses.dataclass(frozen=True)
class Case:
    """One simulation of a sweep: constant wheel speeds on one vehicle variant.

    Attributes:
      v_left: V_L (m/s).
      v_right: V_R (m/s).
      duration: length of the run (s), > 0.
      heading: initial heading theta_0 (rad); P starts at the origin.
      ramp: seconds over which the speeds rise from 0 in `RAMP_STEPS` equal steps (0: a step
        start at the servo's torque limit); ``duration`` includes it.
      axes: the grid values that made this case (axis name -> value), for the table.
    """

    v_left: float
    v_right: float
    duration: float
    params: VehicleParams
    heading: float = 0.0
    ramp: float = 0.0
    axes: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        for name, unit in (("v_left", "m/s"), ("v_right", "m/s"), ("heading", "rad")):
            object.__setattr__(self, name, finite_number(name, getattr(self, name), unit))
        duration = finite_number("duration", self.duration, "s", minimum=0.0, strict=True)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "ramp", finite_number("ramp", self.ramp, "s", minimum=0.0))
        if not isinstance(self.params, VehicleParams):
            raise ValueError(f"params must be a VehicleParams, got {type(self.params).__name__}")
        if not 0.0 <= self.ramp < self.duration:
            raise ValueError(
                f"ramp must be in [0, duration = {self.duration:g}) s, got {self.ramp!r}"
            )

    def program(self) -> Program:
        """The program this case drives: the ramp's staircase, then the held speeds (run it with
        ``profile=CASE_PROFILE``)."""
        steps = RAMP_STEPS if self.ramp > 0 else 0
        segments = [
            Segment(self.v_left * k / steps, self.v_right * k / steps, self.ramp / steps)
            for k in range(1, steps + 1)
        ]
        segments.append(Segment(self.v_left, self.v_right, self.duration - self.ramp))
        return Program(
            tuple(segments), half_width=self.params.half_width, pose0=(0.0, 0.0, self.heading)
        )

    @property
    def skip(self) -> float | None:
        """Seconds the steady window leaves out: the ramp plus `SETTLE_AFTER_RAMP`, or half of
        what follows the ramp if that is shorter (None without a ramp: the default of
        `analysis.steady_state`)."""
        if self.ramp == 0:
            return None
        return self.ramp + min(SETTLE_AFTER_RAMP, (self.duration - self.ramp) / 2)


def _values(name: str, values: Any) -> list[Any]:
    if isinstance(values, str) or not isinstance(values, Sequence | np.ndarray):
        values = [values]
    values = list(values.tolist() if isinstance(values, np.ndarray) else values)
    if not values:
        raise ValueError(f"grid axis {name!r} has no values")
    values = [tuple(v) if isinstance(v, list) else v for v in values]
    for value in values:  # numbers, names (cone, wheel_geom) or tuples of numbers (solimp...)
        items = value if isinstance(value, tuple) else (value,)
        if not all(isinstance(v, int | float | str) and not isinstance(v, bool) for v in items):
            raise ValueError(f"grid axis {name!r} values must be numbers or names, got {value!r}")
    return values


def _check_axis(name: str) -> None:
    known = (*DRIVE_AXES, *_PARAM_AXES, *_ALIASES)
    if name not in known:
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(
            f"unknown grid axis {name!r}{hint}; axes: {', '.join(DRIVE_AXES)}, "
            "contact_timeconst or a VehicleParams field"
        )


def _number(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"grid axis {name!r} needs finite numbers ({unit}), got {value!r}")
    return float(value)


def expand_grid(
    grid: Mapping[str, Any],
    *,
    base: VehicleParams | None = None,
    duration: float = DEFAULT_DURATION,
    ramp: float = 0.0,
) -> list[Case]:
    """The Cartesian product of ``grid`` as cases, in row-major order of the axes given.

    Args:
      grid: axis name -> a value or a list of values. Wheel speeds come from ``v_left`` and
        ``v_right``, or from ``speed`` and ``radius`` (not both pairs); a missing speed is 0.
      base: the vehicle the other parameters start from (default the paper's).
      duration: run length when the grid has no ``duration`` axis (s).
      ramp: speed ramp at the start when the grid has no ``ramp`` axis (s, see `Case`).

    Raises:
      ValueError: an unknown axis, an empty axis, a non-number where a number is needed, a
        mixed speed description, or a parameter `VehicleParams` refuses (its message).
    """
    if not isinstance(grid, Mapping) or not grid:
        raise ValueError(f"grid must be a non-empty mapping of axis -> values, got {grid!r}")
    base = VehicleParams() if base is None else base
    if not isinstance(base, VehicleParams):
        raise ValueError(f"base must be a VehicleParams, got {type(base).__name__}")
    names = list(grid)
    for name in names:
        if not isinstance(name, str):
            raise ValueError(f"grid axis names must be strings, got {name!r}")
        _check_axis(name)
    by_wheels = {"v_left", "v_right"} & set(names)
    by_radius = {"speed", "radius"} & set(names)
    if by_wheels and by_radius:
        raise ValueError("give the wheel speeds as v_left/v_right or as speed/radius, not both")
    if by_radius and by_radius != {"speed", "radius"}:
        raise ValueError("speed and radius go together: give both axes")
    sizes = [len(grid[name]) if isinstance(grid[name], Sequence | np.ndarray)
             and not isinstance(grid[name], str) else 1 for name in names]  # fmt: skip
    if math.prod(sizes) > MAX_CASES:  # refuse before expanding (or compiling) anything
        raise ValueError(
            f"the grid has {math.prod(sizes):,} cases ({' x '.join(map(str, sizes))}), more than "
            f"{MAX_CASES:,}: split it into several sweeps"
        )
    axes = [_values(name, grid[name]) for name in names]
    duration = _number("duration", duration, "s")
    cache: dict[tuple, VehicleParams] = {}
    cases = []
    for combo in itertools.product(*axes):
        values = dict(zip(names, combo, strict=True))
        overrides = {k: v for k, v in values.items() if k in _PARAM_AXES}
        if "contact_timeconst" in values:
            timeconst = _number("contact_timeconst", values["contact_timeconst"], "s")
            overrides["solref"] = (timeconst, 1.0)
        key = tuple(sorted(overrides.items()))
        if key not in cache:
            cache[key] = dataclasses.replace(base, **overrides) if overrides else base
        params = cache[key]
        if by_radius:
            speed = _number("speed", values["speed"], "m/s")
            radius = _number("radius", values["radius"], "m")
            if radius == 0.0:
                raise ValueError("grid axis 'radius' must be non-zero (a spin has no V_P)")
            v_left, v_right = (
                float(v) for v in kinematics.wheel_speeds(radius, speed / radius, params.half_width)
            )
        else:
            v_left = _number("v_left", values.get("v_left", 0.0), "m/s")
            v_right = _number("v_right", values.get("v_right", 0.0), "m/s")
        run_time = _number("duration", values.get("duration", duration), "s")
        if run_time <= 0:
            raise ValueError(f"duration must be > 0 s, got {run_time!r}")
        heading = _number("heading", values.get("heading", 0.0), "rad")
        run_ramp = _number("ramp", values.get("ramp", ramp), "s")
        cases.append(
            Case(
                v_left,
                v_right,
                run_time,
                params,
                heading,
                run_ramp,
                tuple(sorted(values.items())),
            )  # fmt: skip
        )
    return cases
