"""A sweep's progress line on stderr: cases done of the total, the rate, and the time left.

    sweep [############..................]  41.2%  412/1000 cases   21.3 cases/s  ETA 27 s

`twowheel_mj.study.sweep.run_sweep` reports progress in physics steps (a chunk's steps as it runs
here, or when it comes back from a cluster); the line shows them as cases (the finished share of
the work times the cases of this run), the rate in cases per second since the start, and the
time left at that rate. Drawn only on a terminal: a log file or a pipe gets no carriage returns.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["SweepProgress", "format_seconds"]


def format_seconds(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``, ``2 h 07 min``."""
    if seconds != seconds or seconds == float("inf"):
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class SweepProgress:
    """``progress(done, total)`` for `twowheel_mj.study.sweep.run_sweep`, redrawn at most 10 times
    a second, with a final line at 100%.

    Args:
      n_cases: the cases this run holds (`start_run` corrects it for a resumed sweep).
      stream: where to draw (default ``sys.stderr``, looked up when made).
      width: characters of the bar.
      enabled: draw at all (default: only if ``stream`` is a terminal).
    """

    def __init__(self, n_cases: int, *, stream: TextIO | None = None, width: int = 30,
                 enabled: bool | None = None):  # fmt: skip
        self.n_cases = n_cases
        self.stream = sys.stderr if stream is None else stream
        self.width = width
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = callable(isatty) and bool(isatty())
        self.enabled = enabled
        self.start = time.perf_counter()
        self.last = -1.0
        self.finished = False

    def start_run(self, to_run: int) -> None:
        """When the first run starts: count only the cases this run makes, and time from now
        (not from the checks, the resume scan and the cluster's start)."""
        self.n_cases = to_run
        self.start = time.perf_counter()

    def __call__(self, done: float, total: float) -> None:
        now = time.perf_counter()
        if not self.enabled or self.finished or (done < total and now - self.last < 0.1):
            return
        self.finished = done >= total
        self.last = now
        share = done / total if total else 1.0
        filled = int(round(self.width * share))
        elapsed = now - self.start
        cases = share * self.n_cases
        rate = cases / elapsed if elapsed > 0 else 0.0
        eta = (1 - share) * elapsed / share if share > 0 else float("inf")
        self.stream.write(
            f"\rsweep [{'#' * filled}{'.' * (self.width - filled)}] {100 * share:5.1f}%  "
            f"{int(cases):>{len(str(self.n_cases))}}/{self.n_cases} cases {rate:7.1f} cases/s  "
            + (f"in {format_seconds(elapsed)}" if self.finished else f"ETA {format_seconds(eta)}")
            + "   "
        )
        if self.finished:
            self.stream.write("\n")
        self.stream.flush()

    def end_line(self) -> None:
        """End a half-drawn line (before an interrupt message)."""
        if self.last >= 0 and not self.finished:
            self.stream.write("\n")
            self.stream.flush()
            self.finished = True
