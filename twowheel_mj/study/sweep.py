"""Parameter sweeps as a table: one row of slip metrics per batched constant-speed run.

`run_sweep` expands a grid (`twowheel_mj.study.grid`), runs its cases batched
(`twowheel_mj.study.batch`,
bit-for-bit the serial runner's trajectories) and reduces each run to one row of `slip.measure`
metrics beside its parameters: a tidy `SweepResult`, saved as CSV or Parquet. A stopped run
keeps its row, with its status and time.

The cases run in chunks (`plan_chunks`: cases of one timing, variant by variant), here one after
the other, or on a Dask cluster (``cluster=``, `twowheel_mj.study.cluster`) with the same batch
engine on every worker: each row depends only on its own case, so the table is bit for bit the
same in any cluster shape and chunk size. With ``output=`` each finished chunk is written at
once (`twowheel_mj.study.sweep_store`), and ``resume=True`` skips the cases whose rows are there,
matched by `case_key`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.study import slip
from twowheel_mj.study.batch import (
    DEFAULT_RECORD_EVERY,
    MAX_BATCH,
    RunResult,
    SweepInterrupted,
    check_cases,
    check_recorded,
    run_cases,
)
from twowheel_mj.study.grid import DEFAULT_DURATION, DRIVE_AXES, Case, expand_grid
from twowheel_mj.study.sweep_result import SweepResult
from twowheel_mj.study.sweep_store import KEY_COLUMN, SweepStore
from twowheel_mj.utils.inputs import integer

__all__ = [
    "CASE_COLUMNS",
    "DRIVE_AXES",
    "KEY_COLUMN",
    "RUN_COLUMNS",
    "Case",
    "RunResult",
    "SweepFailed",
    "SweepInterrupted",
    "case_key",
    "expand_grid",
    "plan_chunks",
    "run_cases",
    "run_sweep",
]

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

_TEXT_COLUMNS = ("cone", "wheel_geom", "status", "predicted_regime", "measured_regime")
"""Columns that hold names (besides `KEY_COLUMN` and grid axes of names)."""


def _canonical(value: Any) -> Any:
    """A parameter as the key sees it: every number a float (1 and 1.0 are one case)."""
    if isinstance(value, tuple):
        return tuple(_canonical(v) for v in value)
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return value


def case_key(case: Case, record_every: int = DEFAULT_RECORD_EVERY) -> str:
    """A digest of everything that makes a case's row: the drive (wheel speeds, duration, ramp,
    heading), every `VehicleParams` field, the grid values and ``record_every``.

    16 hex digits (64 bits of SHA-256): two different cases of a 10^6-run sweep share one with
    a chance of about 3e-8. A resumed sweep matches rows by it (`twowheel_mj.study.sweep_store`).
    """
    params = tuple(
        (f.name, _canonical(getattr(case.params, f.name)))
        for f in dataclasses.fields(VehicleParams)
    )
    drive = tuple(_canonical(v) for v in (case.v_left, case.v_right, case.duration, case.ramp,
                                          case.heading))  # fmt: skip
    axes = tuple((name, _canonical(value)) for name, value in case.axes)
    text = repr((drive, params, axes, int(record_every)))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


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
        "actuator_kv": p.servo_gain,
        "torque_limit": p.servo_torque_limit,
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
    row = _expected(case)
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


def _keyed_rows(runs: Sequence[RunResult | None], record_every: int) -> list[dict | None]:
    rows = []
    for run in runs:
        row = None
        if run is not None:
            row = _row(run)
            row[KEY_COLUMN] = case_key(run.case, record_every)
        rows.append(row)
    return rows


def run_chunk(
    cases: Sequence[Case],
    record_every: int,
    nthread: int,
    max_batch: int,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """One chunk's rows: `run_cases`, then each run measured (what a cluster worker runs)."""
    runs = run_cases(
        cases, record_every=record_every, nthread=nthread, max_batch=max_batch, progress=progress
    )
    return _keyed_rows(runs, record_every)  # type: ignore[return-value]


def plan_chunks(cases: Sequence[Case], chunk_size: int) -> list[list[int]]:
    """Indices of ``cases`` in chunks of at most ``chunk_size``: cases of one timing (timestep,
    duration, ramp) together, so a chunk is one batch schedule, and within it variant after
    variant (in order of first appearance), so a chunk compiles few models."""
    integer("chunk_size", chunk_size, minimum=1)
    groups: dict[tuple, dict[VehicleParams, list[int]]] = {}
    for i, case in enumerate(cases):
        timing = (case.params.timestep, case.duration, case.ramp)
        groups.setdefault(timing, {}).setdefault(case.params, []).append(i)
    chunks = []
    for variants in groups.values():
        order = [i for members in variants.values() for i in members]
        chunks += [order[k : k + chunk_size] for k in range(0, len(order), chunk_size)]
    return chunks


class SweepFailed(RuntimeError):
    """Chunks that failed on a cluster (raised, or kept killing their workers), reported once
    after every other chunk finished; or the cluster itself failed (`cluster.ClusterError`: a
    lost scheduler, no workers, a worker that cannot import the package).

    Attributes:
      table: the `SweepResult` of the rows that finished (also written to the output, if any).
      failures: (cases, error text) for each failed chunk.
    """

    def __init__(self, message: str, table: SweepResult, failures: list[tuple[list[Case], str]]):
        super().__init__(message)
        self.table = table
        self.failures = failures


def _describe(case: Case) -> str:
    values = case.axes or (("v_left", case.v_left), ("v_right", case.v_right))
    return "(" + ", ".join(f"{name}={value!r}" for name, value in values) + ")"


def _failure_message(failures: list[tuple[list[Case], str]], finished: int, total: int,
                     output: str | os.PathLike[str] | None) -> str:  # fmt: skip
    parts = []
    for cases, error in failures:
        shown = ", ".join(_describe(c) for c in cases[:3])
        more = f" and {len(cases) - 3} more" if len(cases) > 3 else ""
        parts.append(f"a chunk of {len(cases)} cases {shown}{more} failed ({error})")
    where = f", written to {os.fspath(output)}" if output is not None else ""
    again = "; --resume runs the missing cases again" if output is not None else ""
    return (f"{len(failures)} chunk(s) failed and were not retried: {'; '.join(parts)}; "
            f"{finished} of {total} rows finished{where}{again}")  # fmt: skip


def _text_columns(columns: Sequence[str], cases: Sequence[Case]) -> set[str]:
    text = set(_TEXT_COLUMNS)
    for case in cases:
        for name, value in case.axes:
            if isinstance(value, str | tuple):
                text.add(name)
    return text & set(columns)


def run_sweep(
    grid: Mapping[str, Any] | Sequence[Case],
    *,
    base: VehicleParams | None = None,
    duration: float = DEFAULT_DURATION,
    ramp: float = 0.0,
    record_every: int = DEFAULT_RECORD_EVERY,
    nthread: int = 0,
    max_batch: int = MAX_BATCH,
    progress: Callable[[float, int], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    cluster: Any = None,
    chunk_size: int | None = None,
    output: str | os.PathLike[str] | None = None,
    resume: bool = False,
    keep_rows: bool = True,
) -> SweepResult:
    """Expand ``grid`` (or take the cases), run them batched in chunks and measure each run.

    Args:
      grid: axis -> values (see `expand_grid`), or a list of `Case`.
      base: vehicle the grid starts from (default the paper's); only with a grid.
      duration: run length (s) when the grid has no ``duration`` axis.
      ramp: speed ramp (s) when the grid has no ``ramp`` axis (see `Case`).
      record_every: physics steps between samples.
      nthread: batch threads here (0: all CPUs); on a cluster each chunk runs on one thread
        (start workers with one thread per core).
      max_batch: most simulations per batch.
      progress: ``progress(done, total)`` in physics steps of the cases this call runs (``done``
        may be fractional: the finished share of a chunk running here).
      on_start: ``on_start(to_run, skipped)`` once before any run: the cases this call runs,
        and those a resumed sweep found already in ``output``.
      cluster: None (run here), ``"local:N"``, ``"tcp://HOST:PORT"`` or a `distributed.Client`
        (`twowheel_mj.study.cluster`; needs ``pip install 'twowheel-mj[cluster]'``).
      chunk_size: cases per chunk (default `MAX_BATCH` here, `cluster.CLUSTER_CHUNK` on a
        cluster): the grain of writing, of resuming and of work on a cluster.
      output: a ``.csv`` or ``.parquet`` file written chunk by chunk
        (`twowheel_mj.study.sweep_store`).
      resume: keep the rows already in ``output`` and run only the cases missing there; a
        stored row that is not whole, or whose key does not match its parameters, refuses the
        resume (ValueError naming the file and line; nothing is run or rewritten).
      keep_rows: with ``output``, read the table back (False: the result holds no rows, only
        ``written`` and ``stopped``, so memory does not grow with the file).

    Returns:
      The table, one row per case in grid order; with ``output``, read back from it when the
      sweep ends (rows are not held in memory while it runs; numbers come back as floats),
      ``skipped`` saying how many rows a resumed sweep found there.

    Raises:
      ValueError: a bad argument or case (before any run), or an output that cannot be written.
      ImportError: a cluster without dask.distributed, Parquet without pyarrow.
      SweepInterrupted: Ctrl-C; ``table`` holds the finished rows (written to ``output``).
      SweepFailed: chunks failed on the cluster; the others' rows are in ``table`` (and output).
    """
    if isinstance(grid, Mapping):
        cases = expand_grid(grid, base=base, duration=duration, ramp=ramp)
    else:
        if base is not None:
            raise ValueError("base applies to a grid, not to a list of cases")
        cases = list(grid)
        for i, case in enumerate(cases):
            if not isinstance(case, Case):
                raise TypeError(
                    f"run_sweep takes a grid (axis -> values) or a list of Case; cases[{i}] is "
                    f"a {type(case).__name__}"
                )
    if not cases:
        raise ValueError("cases must hold at least one Case, got none")
    integer("nthread", nthread, minimum=0)
    integer("max_batch", max_batch, minimum=1)
    if cluster is not None:
        from twowheel_mj.study import cluster as dask_cluster

        dask_cluster.parse_cluster(cluster)  # a bad spec fails before any work
    if chunk_size is None:
        chunk_size = max_batch if cluster is None else dask_cluster.CLUSTER_CHUNK
    integer("chunk_size", chunk_size, minimum=1)
    if resume and output is None:
        raise ValueError("resume needs the output file to resume (output=...)")
    sizes = check_cases(cases, record_every=record_every)
    # every grid axis is a column (speed and radius too, beside the wheel speeds they give)
    extra = sorted({name for case in cases for name, _ in case.axes} - set(CASE_COLUMNS))
    columns = (*CASE_COLUMNS, *extra, *slip.METRIC_COLUMNS, *RUN_COLUMNS, KEY_COLUMN)
    settings = _Settings(
        record_every=record_every, nthread=nthread, max_batch=max_batch, chunk_size=chunk_size,
        cluster=cluster, output=output, keep_rows=keep_rows, progress=progress, on_start=on_start,
    )  # fmt: skip
    opened = contextlib.nullcontext()
    if output is not None:
        opened = SweepStore(
            output, columns, text_columns=_text_columns(columns, cases), resume=resume
        )
    with opened as store:  # the output's lock goes on any exit
        keys = [case_key(case, record_every) for case in cases]
        stored = _stored_keys(store, cases, keys) if store is not None and resume else set()
        return _run_stored(
            cases, keys, settings, columns=columns, sizes=sizes, store=store, stored=stored
        )


def _expected(case: Case) -> dict[str, Any]:
    """The parameter cells of a case's row (what a stored row of its key must hold): the fixed
    columns, then the axes not among them (e.g. impratio)."""
    row = _case_values(case)
    for name, value in case.axes:
        row.setdefault(name, value)
    return row


def _stored_keys(store: SweepStore, cases: Sequence[Case], keys: Sequence[str]) -> set[str]:
    """The keys already in ``store``, every row checked (whole; a key of ours: our case's)."""
    index = {key: i for i, key in enumerate(keys)}
    return store.stored_keys(lambda key: _expected(cases[index[key]]) if key in index else None)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Settings:
    """How `run_sweep` runs its cases and reports, its arguments as checked there."""

    record_every: int
    nthread: int
    max_batch: int
    chunk_size: int
    cluster: Any
    output: str | os.PathLike[str] | None
    keep_rows: bool
    progress: Callable[[float, int], None] | None
    on_start: Callable[[int, int], None] | None


def _run_stored(
    cases: Sequence[Case],
    keys: Sequence[str],
    settings: _Settings,
    *,
    columns: Sequence[str],
    sizes: Sequence[float],
    store: SweepStore | None,
    stored: set[str],
) -> SweepResult:
    """`run_sweep` once the output is open (and locked) and the stored keys are known:
    ``sizes`` each case's recording (bytes, `check_cases`), ``stored`` the keys in ``store``."""
    record_every, nthread, max_batch = settings.record_every, settings.nthread, settings.max_batch
    cluster, output = settings.cluster, settings.output
    progress = _forward_only(settings.progress)
    todo = [i for i, key in enumerate(keys) if key not in stored]
    rows: list[dict[str, Any] | None] = [None] * len(cases)
    failures: list[tuple[list[Case], str]] = []
    steps = [round(case.duration / case.params.timestep) for case in cases]
    done = [0]
    total = sum(steps[i] for i in todo)
    chunks = [[todo[k] for k in chunk] for chunk in plan_chunks([cases[i] for i in todo],
                                                                 settings.chunk_size)]  # fmt: skip
    for chunk in chunks:  # each chunk is one batch in memory: refused now, not when it runs
        check_recorded(sum(sizes[i] for i in chunk), len(chunk), what="a chunk's")

    def take(indices: Sequence[int], chunk_rows: Sequence[dict[str, Any] | None]) -> None:
        finished = [(i, row) for i, row in zip(indices, chunk_rows, strict=True) if row]
        if store is not None:  # rows live in the output, not here: memory stays flat
            store.write_chunk([row for _, row in finished])
        else:
            for i, row in finished:
                rows[i] = row
        done[0] += sum(steps[i] for i, _ in finished)
        if progress is not None:
            progress(done[0], total)

    def table() -> SweepResult:
        skipped = len(cases) - len(todo)
        if store is not None:  # the table is what the output holds, read back
            written = store.finish(keys)
            if not settings.keep_rows:
                return SweepResult(columns, (), skipped=skipped, written=written,
                                   stopped=store.stopped)  # fmt: skip
            found = store.read_rows(keys)
            rows[:] = [found.get(key) for key in keys]
        finished = tuple(row for row in rows if row is not None)
        return SweepResult(columns, finished, skipped=skipped)

    if settings.on_start is not None:
        settings.on_start(len(todo), len(cases) - len(todo))
    try:
        if progress is not None and total:
            progress(0, total)
        if not chunks:
            pass  # a resumed sweep that was complete: no cluster to start
        elif cluster is None:
            _run_here(cases, chunks, take, record_every, nthread, max_batch, progress,
                      lambda chunk: (done[0], sum(steps[i] for i in chunk), total))  # fmt: skip
        else:
            from twowheel_mj.study.cluster import ClusterError

            try:
                _run_on_cluster(cluster, cases, chunks, take, failures, record_every, max_batch)
            except ClusterError as error:  # the finished rows are kept, whole
                result = table()
                finished = result.count - result.skipped
                where = f", written to {os.fspath(output)}" if output is not None else ""
                again = "; --resume runs the rest" if output is not None else ""
                raise SweepFailed(
                    f"{error}; {finished} of {len(todo)} rows finished{where}{again}", result,
                    failures,
                ) from None  # fmt: skip
    except KeyboardInterrupt as stop:
        interrupted = stop if isinstance(stop, SweepInterrupted) else SweepInterrupted([])
        interrupted.table = table()
        raise interrupted from None
    result = table()
    if failures:
        raise SweepFailed(
            _failure_message(failures, result.count - result.skipped, len(todo), output), result,
            failures,
        )  # fmt: skip
    return result


def _forward_only(progress: Callable[[float, float], None] | None):
    """``progress`` called only with steps done at or past the last it was given (None: None):
    `_run_here` reports a chunk's runs before their rows are taken."""
    if progress is None:
        return None
    shown = [-math.inf]

    def forward(done: float, total: float) -> None:
        if done >= shown[0]:
            shown[0] = done
            progress(done, total)

    return forward


def _run_here(cases, chunks, take, record_every, nthread, max_batch, progress, position):
    """The chunks one after the other in this process (``nthread`` batch threads);
    ``position(chunk)`` is (steps done before it, its steps, the sweep's steps).

    Each chunk's runs are measured (`_keyed_rows`, plain Python) on a thread of their own while
    the next chunk runs: its C loops hold no GIL, so the measuring takes a core's idle moments
    instead of waiting for them (the 1,000-run slip map: 34.1 s serial, see
    ``benchmarks/sweep_speed.py``). A chunk's rows are taken once measured, in order; an
    interrupt keeps every chunk whose runs finished."""
    now = [(0, 0, 0)]
    measuring: list = []  # [(chunk, future of its rows)], in the chunks' order

    def within(steps: int, steps_total: int) -> None:
        before, chunk_steps, total = now[0]
        if progress is not None and steps < steps_total:  # the chunk's end is take()'s
            progress(before + chunk_steps * steps / steps_total, total)

    def measured(keep: int = 0) -> None:
        """Take the rows of the chunks being measured, in order, waiting for them, until
        ``keep`` are left (a chunk whose measuring failed is dropped, and its error raised)."""
        while len(measuring) > keep:
            chunk, future = measuring[0]
            try:
                rows = future.result()
            except KeyboardInterrupt:  # the wait was interrupted: the chunk is still to take
                raise
            except BaseException:
                measuring.pop(0)
                raise
            measuring.pop(0)
            take(chunk, rows)

    with ThreadPoolExecutor(1, thread_name_prefix="twowheel_mj-measure") as measurer:
        try:
            for chunk in chunks:
                before, chunk_steps, total = position(chunk)
                before += sum(position(c)[1] for c, _ in measuring)  # run, not yet taken
                now[0] = (before, chunk_steps, total)
                try:
                    runs = run_cases([cases[i] for i in chunk], record_every=record_every,
                                     nthread=nthread, max_batch=max_batch,
                                     progress=within)  # fmt: skip
                except SweepInterrupted as interrupted:  # keep the runs that finished, in order
                    finished = Future()
                    finished.set_result(_keyed_rows(interrupted.results, record_every))
                    measuring.append((chunk, finished))
                    measured()
                    raise
                measuring.append((chunk, measurer.submit(_keyed_rows, runs, record_every)))
                measured(keep=1)  # the chunk before, measured while this one ran
            measured()
        except BaseException:  # a Ctrl-C between chunks or while waiting, or a failure
            try:  # every chunk whose runs finished is kept
                measured()
            except Exception:  # a measuring that failed too: the first failure is the news
                pass
            raise


def _run_on_cluster(cluster, cases, chunks, take, failures, record_every, max_batch):
    """The chunks on a Dask cluster, each on one worker thread; failures collected."""
    from twowheel_mj.study import cluster as dask_cluster

    payloads = [([cases[i] for i in chunk], record_every, 1, max_batch) for chunk in chunks]

    def on_failure(failure: dask_cluster.ChunkFailure) -> None:
        failures.append(([cases[i] for i in chunks[failure.index]], failure.error))

    with dask_cluster.connect(cluster) as client:
        dask_cluster.run_chunks(
            client, run_chunk, payloads,
            on_result=lambda index, chunk_rows: take(chunks[index], chunk_rows),
            on_failure=on_failure,
        )  # fmt: skip
