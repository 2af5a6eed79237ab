"""Batched parameter sweeps: a grid of constant-speed runs stepped by ``mujoco.batch.Batch``.

A grid maps axis names to value lists; its Cartesian product is a list of `Case` (one
constant-speed segment on one vehicle variant). `run_cases` steps them with MuJoCo's own thread
pool: every distinct `VehicleParams` is compiled once by `Vehicle.build` (exactly as the serial
runner does) and handed to the batch through ``Batch.set_models``, so structural variants (cone,
wheel shape, masses, CoM) and numeric ones share one batch. The schedule, the settling and the
recording are the serial runner's (`twowheel_mj.sim`), so each recorded trajectory is bit-for-bit
the one `simulate` gives (``tests/test_sweep.py``). `run_sweep` reduces each run to one row of
`slip.measure` metrics: a tidy table, saved as CSV.

A run the serial runner would stop (a MuJoCo warning, the chassis tilting past 45 deg, an error
raised inside MuJoCo) is stopped alone and recorded with its status and time; the wheel-lift stop
is off (``max_wheel_lift=None``): lift is measured instead.

Axes: ``v_left``, ``v_right`` (m/s); or ``speed`` (V_P, m/s) with ``radius`` (R, m, signed;
Lemma 1 gives the wheel speeds); ``heading`` (initial theta, rad); ``duration`` (s); any
`VehicleParams` field (``friction``, ``chassis_mass``, ``com_height``, ``com_offset``,
``actuator_kv``, ``torque_limit``, ``cone``, ``wheel_geom``, ``wheel_radius``, ...); and
``contact_timeconst`` (s), the contact softness solref[0] with damping ratio 1.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import difflib
import io
import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from twowheel_mj import kinematics, slip
from twowheel_mj._validate import finite_number
from twowheel_mj.segments import Program, Segment
from twowheel_mj.sim import (
    MAX_RECORD_BYTES,
    MIN_UPRIGHT,
    SETTLE_TIME,
    RunPlan,
    build_trajectory,
    plan_run,
)
from twowheel_mj.trajectory import Trajectory, atomic_write
from twowheel_mj.vehicle import Vehicle, VehicleParams, place, read_geometry, upright_of

__all__ = [
    "DRIVE_AXES",
    "RUN_COLUMNS",
    "Case",
    "RunResult",
    "SweepInterrupted",
    "SweepResult",
    "expand_grid",
    "run_cases",
    "run_sweep",
]

DEFAULT_DURATION = 10.0
"""Seconds each sweep run drives (s): 2 s of start transient, then 8 s of steady window."""

DEFAULT_RECORD_EVERY = 5
"""Physics steps between samples (the serial runner's default: 100 Hz at the 2 ms step)."""

MAX_BATCH = 128
"""Most simulations stepped in one `mujoco.batch.Batch`: bounds the recorded sensordata to
~25 MB for 10 s runs at 100 Hz, keeps every thread busy, and is the grain at which an
interrupted sweep keeps its finished rows (`SweepInterrupted`)."""

MAX_CASES = 100_000
"""Most cases one grid may expand to (a 1,000-run map takes ~20 s; 10^5 runs ~30 minutes)."""

RAMP_STEPS = 20
"""Steps of a ramp's staircase: each raises the speeds by 5%, a jump the servo follows in a few
milliseconds, so the start's acceleration is set by the ramp, not by the torque limit."""

SETTLE_AFTER_RAMP = 1.5
"""Seconds after a ramp before the steady window opens (s): the yaw and sideslip transients of the
paper vehicle decay within about 1 s of the last step (docs/slip_study.md)."""

DRIVE_AXES = ("v_left", "v_right", "speed", "radius", "heading", "duration", "ramp")
"""Axes that set the program rather than the vehicle."""

_PARAM_AXES = tuple(f.name for f in dataclasses.fields(VehicleParams))
_ALIASES = ("contact_timeconst",)

RUN_COLUMNS = (
    "status", "fail_time", "predicted_regime", "inner_slide_threshold", "measured_regime",
)  # fmt: skip
"""Per-run outcome columns: "ok", "flipped", "warning" or "error"; when the run stopped (s);
the regime the closed form predicts (`slip.predicted_regime`), the refined sliding threshold
(`slip.inner_slide_threshold`, m/s^2) and what was measured first (`slip.measured_regime`)."""

CASE_COLUMNS = (
    "v_left", "v_right", "duration", "ramp", "heading", "friction", "chassis_mass", "com_height",
    "com_offset", "actuator_kv", "torque_limit", "contact_timeconst", "cone", "wheel_geom",
    "wheel_radius", "half_width", "caster_share", "total_mass", "com_height_total",
)  # fmt: skip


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
        """The program this case drives: the ramp's staircase, then the held speeds."""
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


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; ``results`` holds the runs that finished (None for the others).

    `run_sweep` re-raises it with ``table``, the `SweepResult` of the finished rows, so a
    caller can save them (the CLI writes them to the CSV before exiting).
    """

    def __init__(self, results: list[RunResult | None]):
        super().__init__("sweep interrupted")
        self.results = results
        self.table: SweepResult | None = None
        self.note = ""


@dataclasses.dataclass(frozen=True)
class RunResult:
    """What one batched simulation produced.

    Attributes:
      case: the case that ran.
      trajectory: the recorded samples, up to the stop for a failed run (None if it failed
        before the first sample).
      status: "ok"; "flipped" (chassis tilted beyond 45 deg); "warning" (MuJoCo warned, e.g. it
        diverged); "error" (MuJoCo raised).
      fail_time: time of the sample at which the run was stopped (s), NaN when "ok".
      message: why it stopped ('' when "ok").
    """

    case: Case
    trajectory: Trajectory | None
    status: str
    fail_time: float
    message: str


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


def _group_key(case: Case, plan: RunPlan) -> tuple:
    return (
        case.params.timestep, tuple(plan.starts.tolist()), tuple(plan.record_steps.tolist())
    )  # fmt: skip


def _build(params: VehicleParams, built: dict[VehicleParams, Vehicle]) -> Vehicle:
    """`Vehicle.build`, or for a variant that differs from a built one only in friction, a copy
    of that compiled model (``built`` maps each family, friction set to the default, to its
    first compiled member) with the wheels' ``geom_friction`` set (the compiler copies the value
    there and derives nothing from it; 13 ms of compiling saved per variant)."""
    family = dataclasses.replace(params, friction=VehicleParams.friction)
    sibling = built.get(family)
    if sibling is None:
        vehicle = Vehicle.build(params)
        built[family] = vehicle  # type: ignore[index]
        return vehicle
    model = copy.copy(sibling.model)
    for geom in (sibling.index.left_wheel_geom, sibling.index.right_wheel_geom):
        model.geom_friction[geom, 0] = params.friction
    return Vehicle(model, sibling.index, read_geometry(model), params)


def run_cases(
    cases: Sequence[Case],
    *,
    record_every: int = DEFAULT_RECORD_EVERY,
    nthread: int = 0,
    max_batch: int = MAX_BATCH,
    progress: Callable[[int, int], None] | None = None,
) -> list[RunResult]:
    """Run every case with ``mujoco.batch.Batch``; one `RunResult` per case, in order.

    Cases that share a timestep and a schedule (duration) run in one batch (up to
    ``max_batch`` at a time), each on its own compiled model.

    Args:
      cases: the simulations.
      record_every: physics steps between samples (as `simulate`).
      nthread: batch threads (0: all CPUs).
      max_batch: most simulations per batch.
      progress: called as ``progress(done, total)`` in physics steps summed over all cases,
        after every sample of every batch.

    Raises:
      ValueError: bad arguments, or a case's wheel speed beyond its servo range (before any
        run, naming the case).
    """
    cases = list(cases)
    if not cases:
        raise ValueError("cases must hold at least one Case, got none")
    for i, case in enumerate(cases):
        if not isinstance(case, Case):
            raise ValueError(f"cases[{i}] must be a Case, got {type(case).__name__}")
    if isinstance(nthread, bool) or not isinstance(nthread, int) or nthread < 0:
        raise ValueError(f"nthread must be an integer >= 0 (0: all CPUs), got {nthread!r}")
    if isinstance(max_batch, bool) or not isinstance(max_batch, int) or max_batch < 1:
        raise ValueError(f"max_batch must be an integer >= 1, got {max_batch!r}")
    vehicles: dict[VehicleParams, Vehicle] = {}
    families: dict[VehicleParams, Vehicle] = {}
    plans = []
    for i, case in enumerate(cases):
        if case.params not in vehicles:
            vehicles[case.params] = _build(case.params, families)
        try:
            plans.append(plan_run(case.program(), vehicles[case.params], record_every=record_every))
        except ValueError as error:
            raise ValueError(f"cases[{i}]: {error}") from None
    recorded = sum(len(p.record_steps) * (vehicles[c.params].model.nsensordata + 3) * 8
                   for c, p in zip(cases, plans, strict=True))  # fmt: skip
    if recorded > MAX_RECORD_BYTES:  # every run's trajectory is kept in memory
        raise ValueError(
            f"the sweep's {len(cases)} runs would record {recorded / 2**30:.3g} GiB (limit "
            f"{MAX_RECORD_BYTES / 2**30:g} GiB): shorten duration, raise record_every, or split "
            "the grid"
        )
    groups: dict[tuple, list[int]] = {}
    for i, (case, plan) in enumerate(zip(cases, plans, strict=True)):
        groups.setdefault(_group_key(case, plan), []).append(i)
    total = sum(int(plan.starts[-1]) for plan in plans)
    done = [0]

    def advance(steps: int) -> None:
        done[0] += steps
        if progress is not None:
            progress(done[0], total)

    results: list[RunResult | None] = [None] * len(cases)
    try:
        for members in groups.values():
            for start in range(0, len(members), max_batch):
                chunk = members[start : start + max_batch]
                runs = _run_batch(
                    [cases[i] for i in chunk],
                    [vehicles[cases[i].params] for i in chunk],
                    [plans[i] for i in chunk],
                    nthread,
                    advance,
                )
                for i, run in zip(chunk, runs, strict=True):
                    results[i] = run
    except KeyboardInterrupt:
        raise SweepInterrupted(results) from None
    return results  # type: ignore[return-value]


def _run_batch(
    cases: list[Case],
    vehicles: list[Vehicle],
    plans: list[RunPlan],
    nthread: int,
    advance: Callable[[int], None],
) -> list[RunResult]:
    """Settle, drive and record one group of cases whose plans share one schedule."""
    nsim = len(cases)
    plan = plans[0]
    first = vehicles[0]
    batch = mjbatch.Batch(first.model, nsim, nthread)
    batch.set_models([v.model for v in vehicles])
    # Derived fields must be bound before the calls that fill them.
    sensordata = batch.bind("sensordata")
    index = first.index
    slices = first.sensor_slices()
    quat = slices["axle_quat"]
    root = index.root_qpos_adr
    motors = [index.left_motor, index.right_motor]
    timestep = float(first.model.opt.timestep)
    record_steps = plan.record_steps
    n_samples = len(record_steps)

    status = ["ok"] * nsim
    fail_time = [math.nan] * nsim
    message = [""] * nsim
    n_recorded = np.full(nsim, n_samples)
    active = np.ones(nsim, dtype=bool)

    def stop(sims: Iterable[int], kind: str, time: float, text: str, recorded: int) -> None:
        for sim in sims:
            if active[sim]:
                active[sim] = False
                status[sim], fail_time[sim], message[sim] = kind, time, text
                n_recorded[sim] = recorded

    def call(method: Callable[..., None], recorded: int, time: float, **kwargs: Any) -> None:
        ids = np.flatnonzero(active).astype(np.int32)
        if ids.size == 0:
            return
        try:
            method(ids=ids if ids.size < nsim else None, **kwargs)
        except mjbatch.SimulationError as error:
            for sim in error.ids:
                stop([int(sim)], "error", time, batch.error(int(sim)), recorded)

    def check(recorded: int, time: float) -> None:
        counts = batch.warning[:, :, 1]
        for sim in np.flatnonzero(active & np.any(counts > 0, axis=1)):
            kinds = [mujoco.mjtWarning(k).name.removeprefix("mjWARN_") for k in
                     np.flatnonzero(counts[sim])]  # fmt: skip
            stop([int(sim)], "warning", time, f"MuJoCo warning {', '.join(kinds)}", recorded)
        flipped = np.flatnonzero(active & (upright_of(sensordata[:, quat]) < MIN_UPRIGHT))
        stop(flipped.tolist(), "flipped", time, "chassis tilted beyond 45 deg", recorded)

    # settled_data(): pose, forward, SETTLE_TIME at zero command, time 0, forward.
    batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
    qpos = batch.bind("qpos")
    for sim, own in enumerate(plans):
        place(qpos[sim], root, own.pose0)
    call(batch.forward, 0, 0.0)
    call(batch.step, 0, 0.0, nstep=max(1, int(round(SETTLE_TIME / timestep))))
    check(0, 0.0)
    batch.bind("time")[:] = 0.0
    call(batch.forward, 0, 0.0)

    sensors = np.empty((nsim, n_samples, first.model.nsensordata))
    ctrl = np.empty((nsim, n_samples, 2))
    segment_of = np.zeros(n_samples, dtype=np.int64)
    commands = np.stack([own.commands for own in plans])  # (nsim, n_segments, 2) rad/s
    ctrl_rows = batch.bind("ctrl")
    sensors[:, 0] = sensordata
    ctrl[:, 0] = commands[:, 0]
    step = 0
    for i in range(1, n_samples):
        target = int(record_steps[i])
        # record_steps holds every segment start, so one segment runs up to each sample.
        segment = plan.segment_of_step(step)
        ctrl_rows[:, motors] = commands[:, segment]
        call(batch.step, i, target * timestep, nstep=target - step)
        advance((target - step) * nsim)
        step = target
        sensors[:, i] = sensordata
        ctrl[:, i] = commands[:, segment]
        segment_of[i] = segment
        check(i + 1, (step - 1) * timestep)  # the sample's state time, as Trajectory.t
        if not active.any():
            break
    advance((int(record_steps[-1]) - step) * nsim)  # the rest of runs that all stopped early

    runs = []
    for sim, (case, vehicle, own) in enumerate(zip(cases, vehicles, plans, strict=True)):
        count = int(n_recorded[sim])
        trajectory = None
        if count >= 1:
            part = dataclasses.replace(own, record_steps=record_steps[:count])
            trajectory = build_trajectory(
                vehicle, part, sensors[sim, :count].copy(), ctrl[sim, :count].copy(),
                segment_of[:count].copy(),
            )  # fmt: skip
        runs.append(RunResult(case, trajectory, status[sim], fail_time[sim], message[sim]))
    return runs


def _case_values(case: Case) -> dict[str, Any]:
    p = case.params
    share = p.caster_weight_share
    total = p.total_mass
    com_total = (p.chassis_mass * p.com_height + 2 * p.wheel_mass * p.wheel_radius) / total
    return {
        "v_left": case.v_left,
        "v_right": case.v_right,
        "duration": case.duration,
        "ramp": case.ramp,
        "heading": case.heading,
        "friction": p.friction,
        "chassis_mass": p.chassis_mass,
        "com_height": p.com_height,
        "com_offset": p.com_offset,
        "actuator_kv": p.actuator_kv,
        "torque_limit": p.torque_limit,
        "contact_timeconst": p.solref[0],
        "cone": p.cone,
        "wheel_geom": p.wheel_geom,
        "wheel_radius": p.wheel_radius,
        "half_width": p.half_width,
        "caster_share": share,
        "total_mass": total,
        "com_height_total": com_total,
    }


def _row(run: RunResult) -> dict[str, Any]:
    case = run.case
    row = _case_values(case)
    for name, value in case.axes:  # axes not in the fixed columns (e.g. impratio)
        row.setdefault(name, value)
    metrics = dict.fromkeys(slip.METRIC_COLUMNS, math.nan)
    trajectory = run.trajectory
    planned_end = case.program().waypoints()[-1]
    if run.status == "ok" and trajectory is not None:
        metrics.update(
            slip.measure(
                trajectory, case.v_left, case.v_right, skip=case.skip, planned_end=planned_end
            )
        )
    elif trajectory is not None and len(trajectory) > 0:
        # A stopped run has no steady state; its maxima up to the stop still say what happened.
        metrics["lateral_accel_max"] = float(np.max(np.abs(slip.lateral_accel(trajectory))))
        metrics["lift_left_max"] = float(np.max(trajectory.lift[:, 0]))
        metrics["lift_right_max"] = float(np.max(trajectory.lift[:, 1]))
        metrics["normal_force_min"] = float(np.min(trajectory.normal_force[:, :2]))
        roll = slip.roll_lift(trajectory, case.v_left, case.v_right)
        metrics["roll_lift_max"] = float(np.max(roll))
        onsets = slip.event_onsets(trajectory, case.v_left, case.v_right)
        metrics["slide_onset"], metrics["tip_onset"] = onsets
    metrics.update(slip.analytic(case.v_left, case.v_right, case.params.half_width))
    row.update(metrics)
    accel = abs(metrics["lateral_accel_analytic"])
    row["status"] = run.status
    row["fail_time"] = run.fail_time
    row["predicted_regime"] = slip.predicted_regime(
        accel, row["friction"], row["half_width"], row["com_height_total"], row["caster_share"]
    )
    row["inner_slide_threshold"] = slip.inner_slide_threshold(
        row["friction"], row["caster_share"], row["half_width"], row["com_height_total"]
    )
    ran = run.status in ("ok", "flipped")
    row["measured_regime"] = slip.measured_regime(row) if ran else run.status
    return row


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """A tidy table: one row per simulation, parameters then metrics.

    Attributes:
      columns: column names, in CSV order: `CASE_COLUMNS`, any extra grid axes,
        `slip.METRIC_COLUMNS`, `RUN_COLUMNS`.
      rows: one dict per simulation (column -> value), in the order of the cases.
    """

    columns: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """One column as an array (float for numbers, object for text)."""
        if name not in self.columns:
            raise ValueError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        values = [row[name] for row in self.rows]
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
            return np.array(values, dtype=float)
        return np.array(values, dtype=object)

    def where(self, **equal: Any) -> SweepResult:
        """The rows whose columns equal the given values, e.g. ``where(cone="pyramidal")``."""
        for name in equal:
            if name not in self.columns:
                raise ValueError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        rows = tuple(r for r in self.rows if all(r[k] == v for k, v in equal.items()))
        return SweepResult(self.columns, rows)

    def to_csv(self, path: str | Path | None = None) -> str:
        """The table as CSV text (floats with 17 significant digits); written atomically to
        ``path`` when given."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.columns)
        for row in self.rows:
            writer.writerow([_format(row[name]) for name in self.columns])
        text = buffer.getvalue()
        if path is not None:
            atomic_write(path, text.encode())
        return text


def _format(value: Any) -> str:
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else
                                                         repr(value))  # fmt: skip
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value)
    return str(value)


def run_sweep(
    grid: Mapping[str, Any] | Sequence[Case],
    *,
    base: VehicleParams | None = None,
    duration: float = DEFAULT_DURATION,
    ramp: float = 0.0,
    record_every: int = DEFAULT_RECORD_EVERY,
    nthread: int = 0,
    max_batch: int = MAX_BATCH,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Expand ``grid`` (or take the cases), run them batched and measure each run.

    Args:
      grid: axis -> values (see `expand_grid`), or a list of `Case`.
      base: vehicle the grid starts from (default the paper's); only with a grid.
      duration: run length (s) when the grid has no ``duration`` axis.
      ramp: speed ramp (s) when the grid has no ``ramp`` axis (see `Case`).
      record_every: physics steps between samples.
      nthread: batch threads (0: all CPUs).
      max_batch: most simulations per batch.
      progress: ``progress(done, total)`` in physics steps.

    Returns:
      The table, one row per case in grid order.
    """
    if isinstance(grid, Mapping):
        cases = expand_grid(grid, base=base, duration=duration, ramp=ramp)
    else:
        if base is not None:
            raise ValueError("base applies to a grid, not to a list of cases")
        cases = list(grid)
    extra = sorted({name for case in cases for name, _ in case.axes} - set(CASE_COLUMNS)
                   - set(DRIVE_AXES))  # fmt: skip
    columns = (*CASE_COLUMNS, *extra, *slip.METRIC_COLUMNS, *RUN_COLUMNS)
    try:
        runs = run_cases(
            cases, record_every=record_every, nthread=nthread, max_batch=max_batch,
            progress=progress,
        )  # fmt: skip
    except SweepInterrupted as interrupted:
        finished = tuple(_row(run) for run in interrupted.results if run is not None)
        interrupted.table = SweepResult(columns, finished)
        raise
    return SweepResult(columns, tuple(_row(run) for run in runs))
