"""A sweep's progress line on stderr: cases done of the total, the rate, and the time left.

    sweep  412/1000 cases  41.2%  [############..................]  21.3 cases/s  ETA 27 s

Drawn only on a terminal (`SweepProgress.wanted`): a log file or a pipe gets no carriage
returns. The rate is that of this run (cases resumed from an earlier one are not counted), and
the ETA is the cases left at that rate.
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
    """``progress(done, total)`` for `twowheel_mj.sweep.run_sweep`, redrawn at most 10 times
    a second, with a final line at 100%.

    Args:
      stream: where to draw (default ``sys.stderr``, looked up when made).
      width: characters of the bar.
    """

    def __init__(self, *, stream: TextIO | None = None, width: int = 30):
        self.stream = sys.stderr if stream is None else stream
        self.width = width
        self.start = time.perf_counter()
        self.last = -1.0
        self.finished = False

    @staticmethod
    def wanted(quiet: bool, stream: TextIO | None = None) -> bool:
        """Whether to draw: not ``quiet`` and ``stream`` (default stderr) is a terminal."""
        stream = sys.stderr if stream is None else stream
        isatty = getattr(stream, "isatty", None)
        return not quiet and callable(isatty) and bool(isatty())

    def __call__(self, done: float, total: int) -> None:
        now = time.perf_counter()
        if self.finished or (done < total and now - self.last < 0.1):
            return
        self.finished = done >= total
        self.last = now
        share = done / total if total else 1.0
        filled = int(round(self.width * share))
        elapsed = now - self.start
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else float("inf")
        self.stream.write(
            f"\rsweep {int(done):>{len(str(total))}}/{total} cases {100 * share:5.1f}% "
            f"[{'#' * filled}{'.' * (self.width - filled)}] {rate:6.1f} cases/s  "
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
