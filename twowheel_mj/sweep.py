"""Parameter sweeps as a table: one row of slip metrics per batched constant-speed run.

`run_sweep` expands a grid (`twowheel_mj.grid`), runs its cases batched (`twowheel_mj.batch`,
bit-for-bit the serial runner's trajectories) and reduces each run to one row of `slip.measure`
metrics beside its parameters: a tidy `SweepResult`, saved as CSV. A stopped run keeps its row,
with its status and time.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from twowheel_mj import slip
from twowheel_mj.batch import (
    DEFAULT_RECORD_EVERY,
    MAX_BATCH,
    RunResult,
    SweepInterrupted,
    run_cases,
)
from twowheel_mj.grid import DEFAULT_DURATION, DRIVE_AXES, Case, expand_grid
from twowheel_mj.trajectory import atomic_write
from twowheel_mj.vehicle import VehicleParams

__all__ = [
    "CASE_COLUMNS",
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

    def to_pandas(self):
        """The table as a ``pandas.DataFrame``, one row per run, columns in CSV order (pandas is
        optional: ``pip install twowheel-mj[pandas]``).

        Raises:
          ImportError: pandas is not installed (the message says how to install it).
        """
        try:
            import pandas
        except ImportError:
            raise ImportError("to_pandas needs pandas: pip install 'twowheel-mj[pandas]'") from None
        return pandas.DataFrame(list(self.rows), columns=list(self.columns))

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
        for i, case in enumerate(cases):
            if not isinstance(case, Case):
                raise TypeError(
                    f"run_sweep takes a grid (axis -> values) or a list of Case; cases[{i}] is "
                    f"a {type(case).__name__}"
                )
    # every grid axis is a column (speed and radius too, beside the wheel speeds they give)
    extra = sorted({name for case in cases for name, _ in case.axes} - set(CASE_COLUMNS))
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
