"""The batch runner: many `Case` stepped together by ``mujoco.batch.Batch``, on the stepping core.

`run_cases` steps cases with MuJoCo's own thread pool: every distinct `VehicleParams` is compiled
once by `Vehicle.build` (as the serial runner does, without the scene's textures: the physics
is the same, the compile and each model copy cheaper) and handed to the batch through
``Batch.set_models``, so structural variants (cone, wheel shape, masses, CoM) and numeric ones
share one batch. The steps are taken in C a chunk at a time (`twowheel_mj.physics.rolled_batch`:
under the Coulomb slide model by its C loop, `twowheel_mj.physics.slide_native`, slides and all;
otherwise by ``Batch.rollout``), with the stepping core's settling, commanding, recording and
fault checks (`twowheel_mj.physics.loop`) where a run warns or faults (and, on the rollout path,
slides), so each recorded trajectory is bit-for-bit the one `twowheel_mj.physics.sim.simulate`
gives (``tests/test_sweep.py``, ``tests/test_batch_rolled.py``).

A run the serial runner would stop (a MuJoCo warning, the chassis tilting past 45 deg, an error
raised inside MuJoCo) is stopped alone and recorded with its status and time; the wheel-lift stop
is off: lift is measured instead.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from twowheel_mj.physics import loop
from twowheel_mj.physics.assembly import build_trajectory
from twowheel_mj.physics.engines import BatchEngine
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.rolled_batch import run_batch_schedule
from twowheel_mj.physics.sim import RunPlan, plan_run
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle, read_geometry
from twowheel_mj.study.grid import CASE_PROFILE, Case
from twowheel_mj.utils.inputs import integer

if TYPE_CHECKING:
    from twowheel_mj.study.sweep_result import SweepResult

__all__ = [
    "DEFAULT_RECORD_EVERY",
    "MAX_BATCH",
    "MAX_SWEEP_RECORD_BYTES",
    "RunResult",
    "SweepInterrupted",
    "check_cases",
    "check_recorded",
    "recorded_bytes",
    "run_cases",
]

DEFAULT_RECORD_EVERY = 5
"""Physics steps between samples (the serial runner's default: 100 Hz at the 2 ms step)."""

MAX_BATCH = 128
"""Most simulations stepped in one `mujoco.batch.Batch`: bounds the recorded sensordata to
~25 MB for 10 s runs at 100 Hz, keeps every thread busy, and is the grain at which an
interrupted sweep keeps its finished rows (`SweepInterrupted`)."""

MAX_SWEEP_RECORD_BYTES = 2 * 2**30
"""Most memory the recordings of one `run_cases` call may take together (bytes): every run's
trajectory is kept until its row is measured; 2 GiB holds a 1,000-run map of 10 s runs eight
times over. `twowheel_mj.study.sweep.run_sweep` calls it once per chunk, so the limit is a
chunk's."""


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


def _build(params: VehicleParams, built: dict[VehicleParams, Vehicle]) -> Vehicle:
    """`Vehicle.build`, or for a variant that differs from a built one only in friction, a copy
    of that compiled model (``built`` maps each family, friction set to the default, to its
    first compiled member) with the wheels' ``geom_friction`` set (the compiler copies the value
    there and derives nothing from it; 13 ms of compiling saved per variant)."""
    family = dataclasses.replace(params, friction=VehicleParams.friction)
    sibling = built.get(family)
    if sibling is None:
        vehicle = Vehicle.build(params, textures=False)  # never drawn: copies cost 0.6 ms
        built[family] = vehicle  # type: ignore[index]
        return vehicle
    model = copy.copy(sibling.model)
    for geom in (sibling.index.left_wheel_geom, sibling.index.right_wheel_geom):
        model.geom_friction[geom, 0] = params.friction
    return Vehicle(model, sibling.index, read_geometry(model), params)


def recorded_bytes(plan: RunPlan, vehicle: Vehicle, record_every: int) -> float:
    """Memory a run of ``plan`` records on ``vehicle`` (bytes): its samples' sensordata, ctrl,
    segment and step, as `twowheel_mj.physics.sim.check_recording_size` counts them."""
    samples = plan.total_steps / record_every + plan.n_segments + 1
    return samples * (vehicle.model.nsensordata + 4) * 8


def check_recorded(total: float, runs: int, *, what: str = "the sweep's") -> None:
    """Refuse ``runs`` runs that together record ``total`` bytes, more than
    `MAX_SWEEP_RECORD_BYTES` (a batch keeps every run's trajectory in memory)."""
    if total > MAX_SWEEP_RECORD_BYTES:
        raise ValueError(
            f"{what} {runs} runs would record {total / 2**30:.3g} GiB (limit "
            f"{MAX_SWEEP_RECORD_BYTES / 2**30:g} GiB): shorten duration, raise record_every, or "
            "split the grid (or lower chunk_size)"
        )


def check_cases(cases: Sequence[Case], *, record_every: int = DEFAULT_RECORD_EVERY) -> list[float]:
    """Refuse, before any run, a case its vehicle cannot drive or record (as `run_cases` would);
    returns each case's recording size (bytes, `recorded_bytes`) for a chunk's total.

    For a sweep split into chunks (`twowheel_mj.study.sweep.run_sweep`): each chunk plans its own
    cases where it runs, so a bad case in the last chunk would fail after the others ran. The
    plan (`twowheel_mj.physics.sim.plan_run`: wheel speeds against the servo range, the recording's
    size) reads only the wheel radius, servo range and half-width of the compiled model, and
    its sensor count and step, so one vehicle is compiled per distinct set of those, not one
    per variant.

    Raises:
      ValueError: as `run_cases` (``cases[i]: ...``).
    """
    probes: dict[tuple, Vehicle] = {}
    sizes = []
    for i, case in enumerate(cases):
        if not isinstance(case, Case):
            raise ValueError(f"cases[{i}] must be a Case, got {type(case).__name__}")
        p = case.params
        key = (p.half_width, p.wheel_radius, p.max_wheel_speed, p.timestep, p.wheel_geom)
        if key not in probes:
            probes[key] = Vehicle.build(p, textures=False)  # read, never drawn
        try:
            # A sweep measures what the servos do, saturated or not.
            plan = plan_run(case.program(), probes[key], record_every=record_every,
                            profile=CASE_PROFILE, allow_saturation=True)  # fmt: skip
        except ValueError as error:
            raise ValueError(f"cases[{i}]: {error}") from None
        sizes.append(recorded_bytes(plan, probes[key], record_every))
    return sizes


def run_cases(
    cases: Sequence[Case],
    *,
    record_every: int = DEFAULT_RECORD_EVERY,
    nthread: int = 0,
    max_batch: int = MAX_BATCH,
    progress: Callable[[int, int], None] | None = None,
    rolled: bool = True,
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
        after every chunk of every batch (every sample when not ``rolled``).
      rolled: step the batches in C in chunks (`run_batch_schedule`), else one stepping call
        per piece and sample (`twowheel_mj.physics.loop.run`); the results are the same bit
        for bit.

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
    integer("nthread", nthread, minimum=0)
    integer("max_batch", max_batch, minimum=1)
    vehicles: dict[VehicleParams, Vehicle] = {}
    families: dict[VehicleParams, Vehicle] = {}
    plans = []
    for i, case in enumerate(cases):
        if case.params not in vehicles:
            vehicles[case.params] = _build(case.params, families)
        try:
            plans.append(
                plan_run(case.program(), vehicles[case.params], record_every=record_every,
                         profile=CASE_PROFILE, allow_saturation=True)
            )  # fmt: skip
        except ValueError as error:
            raise ValueError(f"cases[{i}]: {error}") from None
    recorded = sum(recorded_bytes(p, vehicles[c.params], record_every)
                   for c, p in zip(cases, plans, strict=True))  # fmt: skip
    check_recorded(recorded, len(cases))
    groups: dict[tuple, list[int]] = {}
    for i, (case, plan) in enumerate(zip(cases, plans, strict=True)):
        key = (case.params.timestep, plan.timing_key())
        groups.setdefault(key, []).append(i)
    total = sum(plan.total_steps for plan in plans)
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
                    nthread=nthread,
                    record_every=record_every,
                    advance=advance,
                    rolled=rolled,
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
    *,
    nthread: int,
    record_every: int,
    advance: Callable[[int], None],
    rolled: bool = True,
) -> list[RunResult]:
    """Settle, drive and record one group of cases whose plans share one timing."""
    # A batch runs the step schedules of its cases (CASE_PROFILE): no planned accelerations
    # for the servo feedforward, no start at speed; refuse anything else rather than drop it.
    if any(plan.accels is not None or any(plan.initial_speeds) for plan in plans):
        raise ValueError("the batch runner takes step-profile plans from rest only")
    engine = BatchEngine(vehicles, nthread=nthread, progress=None if rolled else advance)
    engine.settle([plan.pose0 for plan in plans])
    first = plans[0]
    commands = np.stack([plan.commands for plan in plans], axis=1)  # (pieces, nsim, 2) rad/s
    schedule = Schedule(first.starts, commands, first.segment)
    if rolled:
        recording = run_batch_schedule(
            engine, schedule, record_every=record_every, progress=advance
        )
    else:
        recording = loop.run(engine, schedule, record_every=record_every)
    advance(max(first.total_steps - engine.steps_run, 0) * len(cases))  # runs that all stopped
    runs = []
    for sim, (case, vehicle, plan) in enumerate(zip(cases, vehicles, plans, strict=True)):
        count = int(engine.n_recorded[sim]) if engine.status[sim] != "ok" else len(recording.steps)
        trajectory = None
        if count >= 1:
            trajectory = build_trajectory(vehicle, recording, plan.pose0, sim=sim, count=count)
        runs.append(
            RunResult(case, trajectory, engine.status[sim], engine.fail_time[sim],
                      engine.message[sim])
        )  # fmt: skip
    return runs
