"""``twowheel-mj sweep``: a grid of constant-speed runs, batched, one CSV row per simulation.

Grid on the command line (each ``--grid`` one axis) or in a JSON file::

    twowheel-mj sweep --grid radius=5.4 --grid speed=1:7:7 --grid friction=0.5,1 -o out.csv
    twowheel-mj sweep --file grid.json -o out.csv

VALUES is a comma list (``0.2,0.5,1`` or ``elliptic,pyramidal``) or ``start:stop:count``
(``count`` evenly spaced numbers, both ends included). The JSON file holds
``{"grid": {axis: [values]}, "duration": s, "ramp": s, "vehicle": "paper", "record_every": n}``
(all but ``grid`` optional; command-line options override them). A progress bar goes to stderr;
the CSV is written atomically (to stdout without ``--output``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

from twowheel_mj.commands._common import PRESETS

_FILE_KEYS = {"grid", "duration", "ramp", "vehicle", "record_every"}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "sweep", help="batched grid of constant-speed runs; slip metrics per run as CSV"
    )
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="AXIS=VALUES",
        help="one grid axis: v_left, v_right, speed+radius, heading, duration, ramp, "
        "contact_timeconst or a VehicleParams field; VALUES 'a,b,c' or 'start:stop:count'",
    )
    parser.add_argument("--file", metavar="FILE.json", help="grid (and options) from JSON")
    parser.add_argument("--duration", type=float, default=None, help="run length (s; default 10)")
    parser.add_argument("--ramp", type=float, default=None, help="speed ramp at start (s; 0)")
    parser.add_argument("--vehicle", choices=PRESETS, default=None, help="preset (paper)")
    parser.add_argument("--record-every", type=int, default=None, help="steps per sample (5)")
    parser.add_argument("--threads", type=int, default=0, help="batch threads (0: all CPUs)")
    parser.add_argument("-o", "--output", metavar="FILE.csv", help="CSV file (default stdout)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def parse_values(text: str) -> list[Any]:
    """``a,b,c`` (numbers or words) or ``start:stop:count`` as a list of values.

    Raises:
      ValueError: an empty item, a bad range, or a count < 1.
    """
    if text.count(":") == 2:
        start, stop, count = text.split(":")
        try:
            low, high, n = float(start), float(stop), int(count)
        except ValueError:
            raise ValueError(f"range {text!r} must be start:stop:count with numbers") from None
        if n > MAX_RANGE_COUNT:
            raise ValueError(f"range {text!r} has more than {MAX_RANGE_COUNT:,} values")
        if n < 1 or not (math.isfinite(low) and math.isfinite(high)):
            raise ValueError(f"range {text!r} needs finite ends and a count >= 1")
        if n == 1:
            return [low]
        return [low + (high - low) * i / (n - 1) for i in range(n)]
    items = text.split(",")
    if any(not item.strip() for item in items):
        raise ValueError(f"values {text!r} have an empty item")
    return [_scalar(item.strip()) for item in items]


def _scalar(item: str) -> Any:
    try:
        return float(item)
    except ValueError:
        return item


MAX_RANGE_COUNT = 100_000
"""Most values one start:stop:count range may make (the grid's own limit is the same)."""


def parse_grid(options: list[str]) -> dict[str, list[Any]]:
    """``--grid`` options as {axis: values}; each axis at most once."""
    grid: dict[str, list[Any]] = {}
    for option in options:
        name, sep, values = option.partition("=")
        name = name.strip()
        if not sep or not name or not values:
            raise ValueError(f"--grid {option!r} must be AXIS=VALUES, e.g. friction=0.2,0.5,1")
        if name in grid:
            raise ValueError(f"--grid axis {name!r} given twice")
        grid[name] = parse_values(values)
    return grid


def load_grid_file(path: str) -> dict[str, Any]:
    """The JSON grid file as a dict with a ``grid`` mapping.

    Raises:
      ValueError: missing, not a regular file, too large, not JSON, not an object, unknown keys,
        or no ``grid`` object (see `twowheel_mj.inputs.read_json_file`).
    """
    from twowheel_mj.inputs import read_json_file

    data = read_json_file(path, what="grid file")
    if not isinstance(data, dict):
        raise ValueError(f"{path!r} must hold a JSON object with a 'grid' object")
    unknown = sorted(set(data) - _FILE_KEYS)
    if unknown:
        raise ValueError(f"{path!r} has unknown keys {unknown}; allowed: {sorted(_FILE_KEYS)}")
    if not isinstance(data.get("grid"), dict) or not data["grid"]:
        raise ValueError(f"{path!r} needs a non-empty 'grid' object of axis -> values")
    return data


class ProgressBar:
    """A one-line bar on stderr, redrawn at most 10 times a second."""

    def __init__(self, n_sims: int, *, stream=None, width: int = 30):
        # sys.stderr looked up now, not at import: it may have been replaced since.
        self.n_sims, self.width = n_sims, width
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self.last = -1.0
        self.finished = False

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if self.finished or (done < total and now - self.last < 0.1):
            return
        self.finished = done >= total
        self.last = now
        share = done / total if total else 1.0
        filled = int(round(self.width * share))
        self.stream.write(
            f"\rsweep [{'#' * filled}{'.' * (self.width - filled)}] {100 * share:5.1f}% "
            f"of {self.n_sims} sims, {now - self.start:6.1f} s"
        )
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()

    def end_line(self) -> None:
        """End a half-drawn bar's line (before an interrupt message)."""
        if self.last >= 0 and not self.finished:
            self.stream.write("\n")
            self.stream.flush()
            self.finished = True


def run(args: argparse.Namespace) -> int:
    settings: dict[str, Any] = {}
    grid: dict[str, Any] = {}
    if args.file is not None:
        settings = load_grid_file(args.file)
        grid.update(settings["grid"])
    for name, values in parse_grid(args.grid).items():
        grid[name] = values
    if not grid:
        raise ValueError("give the grid with --grid AXIS=VALUES or --file FILE.json")
    duration = args.duration if args.duration is not None else settings.get("duration", 10.0)
    ramp = args.ramp if args.ramp is not None else settings.get("ramp", 0.0)
    preset = args.vehicle or settings.get("vehicle", "paper")
    if preset not in PRESETS:
        raise ValueError(f"vehicle must be one of {', '.join(PRESETS)}, got {preset!r}")
    record_every = (
        args.record_every if args.record_every is not None else settings.get("record_every", 5)
    )
    if args.threads < 0:
        raise ValueError(f"--threads must be >= 0 (0: all CPUs), got {args.threads}")

    from twowheel_mj import sweep
    from twowheel_mj.outputs import check_output_file
    from twowheel_mj.vehicle import VehicleParams

    if args.output is not None:  # fail on a bad output before the runs, not after
        check_output_file(args.output)
    base = getattr(VehicleParams, preset)()
    cases = sweep.expand_grid(grid, base=base, duration=duration, ramp=ramp)
    bar = None if args.quiet else ProgressBar(len(cases))
    try:
        result = sweep.run_sweep(
            cases, record_every=record_every, nthread=args.threads, progress=bar
        )
    except KeyboardInterrupt as interrupted:
        if bar is not None:
            bar.end_line()
        # Keep what finished: a CSV of complete rows (grid order, unfinished cases left out).
        table = getattr(interrupted, "table", None)
        if args.output is not None and table is not None and len(table):
            table.to_csv(args.output)
            interrupted.note = (
                f"wrote the {len(table)} finished rows of {len(cases)} to {args.output}"
            )
        raise
    if args.output is not None:
        result.to_csv(args.output)
        failed = sum(row["status"] != "ok" for row in result.rows)
        print(
            f"wrote {len(result)} rows ({failed} stopped early) to {args.output}",
            file=sys.stderr,
        )
    else:
        sys.stdout.write(result.to_csv())
    return 0
