"""The pieces every paper figure is built from: styles, the closed-form band, arrows, error panels.

Styles follow the paper (Fig 16's legend): the trajectory of P is a solid line, the right wheel's
dash-dot, the left wheel's dashed, coloured by point (P black, left wheel blue, right wheel red)
or, in Figs 2, 16 and 18, by case or segment. The physics is a thin line in those styles, on top;
the kinematic closed form (eqs 5-7) is a wide light band of the same colour under it
(`BAND`), so where the two coincide (to millimetres, in the no-slip regime) both stay visible:
a thin line down the middle of a band. Beside each x-y panel an error panel (`error_panel`)
plots the distance of P and of each wheel drawn from its closed form at the same instant, in
mm, on a log axis where it spans decades.

Direction arrows and start markers sit on the physics, not on the plan: where the physics
reverses or stops, they show what it did.

Figures are ``matplotlib.figure.Figure`` on the Agg canvas (no pyplot, no global state), at
`DPI` with no text under `TEXT_POINTS`; `save` writes the PNG and an SVG beside it.
"""

from __future__ import annotations

import io
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from twowheel_mj.utils.outputs import atomic_write

__all__ = [
    "BAND",
    "DPI",
    "ERROR_FLOOR_MM",
    "PHYSICS_WIDTH",
    "START",
    "STYLES",
    "TEXT_POINTS",
    "band",
    "caption",
    "direction_arrow",
    "error_panel",
    "new_figure",
    "save",
    "start_marker",
]

DPI = 300
"""Dots per inch of the saved PNG (print resolution)."""

DRAFT_DPI = 100
"""Dots per inch of a draft PNG (``paper --quick``: a screen's resolution, no SVG)."""

PNG_COMPRESSION = 3
"""zlib level of the saved PNGs (Pillow's default is 6). PNG is lossless, so the pixels are the
same at any level; at 3, encoding Fig. 9's 300 dpi PNG took 0.41 s against 0.66 s and the file
is 12% larger (2.3 against 2.1 MB), and Fig. 2's 0.18 s against 0.28 s (+15%): encoding was
8.2 s of the figures' 40 s of CPU in ``paper --no-video`` (cProfile, 2026-12-17)."""

TEXT_POINTS = 9
"""The smallest text of any figure (pt): tick labels, legends, captions, notes."""

TITLE_POINTS = 10
"""Panel titles and axis labels (pt)."""

P_COLOR, LEFT_COLOR, RIGHT_COLOR = "black", "tab:blue", "tab:red"
STYLES = {"P": "-", "left": "--", "right": "-."}
"""The paper's line styles: P solid, left wheel dashed, right wheel dash-dot (Fig 16)."""

PHYSICS_WIDTH = 1.0
"""Width of a physics line (pt): thin, drawn on top (zorder 3)."""

BAND = {"linewidth": 7.0, "alpha": 0.22, "zorder": 1, "solid_capstyle": "round", "linestyle": "-"}
"""The closed form: a band 7x as wide as the physics line, light and under it, in the physics
line's colour. A physics line on its closed form runs down the band's middle; one that leaves it
runs off the band."""

START = {"marker": "o", "linestyle": "", "color": P_COLOR, "markersize": 5, "zorder": 5}
"""The start marker of x-y panels: where the physics' P is at t = 0."""

ERROR_FLOOR_MM = 1e-3
"""Errors are drawn no lower than this (mm, 1 um) on the log axes: the start, where physics and
closed form coincide to round-off, would otherwise stretch the axis over 10 decades. 1 um is
below the vehicle's rest penetration into the floor (1.8 um, docs/contact_model.md)."""

LOG_SPAN = 100.0
"""An error panel turns logarithmic when its largest error is this many times its smallest
(two decades)."""

ARROW_MIN_PATH = 0.01
"""A path shorter than this (m) gets no arrow: a spin's P drifts a millimetre, which an arrow
could not point along at the panel's scale (its wheels carry the arrows)."""


ARROW_CHORD = 0.03
"""An arrow spans this fraction of its path's extent (tail to head)."""


def new_figure(width: float, height: float) -> Figure:
    """An empty figure of ``width`` x ``height`` inches at `DPI`, constrained layout."""
    figure = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def style_axes(ax, *, xlabel: str, ylabel: str, title: str = "") -> None:
    """Labels, title and ticks at the figure sizes (`TITLE_POINTS`, `TEXT_POINTS`), a light
    grid."""
    ax.set_xlabel(xlabel, fontsize=TITLE_POINTS)
    ax.set_ylabel(ylabel, fontsize=TITLE_POINTS)
    if title:
        ax.set_title(title, fontsize=TITLE_POINTS)
    ax.tick_params(labelsize=TEXT_POINTS)
    ax.grid(True, linewidth=0.3)


def caption(figure: Figure, text: str) -> Figure:
    """Write ``text`` under the axes, wrapped to the figure's width, and keep the axes (and
    their x labels) above it: the layout reserves the caption's own height."""
    figure.caption = text  # type: ignore[attr-defined]
    width_in, height_in = figure.get_size_inches()
    # ~0.55 em per character on average: the conservative count of characters a line holds
    per_line = max(20, int(width_in * 72 / (0.55 * TEXT_POINTS)))
    lines = textwrap.wrap(text, per_line) or [""]
    reserved = (len(lines) * 1.25 * TEXT_POINTS + 8) / (height_in * 72)  # line height 1.25 em
    figure.get_layout_engine().set(rect=(0, reserved, 1, 1 - reserved))  # (x, y, w, h)
    figure.text(0.5, 0.005, "\n".join(lines), ha="center", va="bottom", fontsize=TEXT_POINTS)
    return figure


def save(figure: Figure, path: str | Path, *, draft: bool = False) -> Path:
    """Write ``figure`` as a `DPI` PNG to ``path`` and as SVG beside it (same stem), each via a
    temporary file (no half-written file).

    ``draft``: a `DRAFT_DPI` PNG alone (a quick run's check; an SVG an earlier run left beside
    it is removed, so that no file disagrees with the PNG). At print size a figure costs 2-4 s
    of drawing (PNG and SVG), a draft a fifth of that.

    Raises:
      ValueError: the folder does not exist or is not writable.
    """
    path = Path(path)
    png = {"pil_kwargs": {"compress_level": PNG_COMPRESSION}}
    kinds = (((".png", {"dpi": DRAFT_DPI, **png}),) if draft
             else ((".png", {"dpi": DPI, **png}), (".svg", {})))  # fmt: skip
    engine = figure.get_layout_engine()
    try:
        for suffix, options in kinds:
            buffer = io.BytesIO()
            figure.savefig(buffer, format=suffix[1:], **options)
            atomic_write(path.with_suffix(suffix), buffer.getvalue())
            # The SVG keeps the layout the PNG's drawing computed (within 0.5 pt of the one
            # it would compute at its own 72 dpi): constrained layout is a third of a figure's
            # drawing time. `paper --no-video` 48.9 -> 43.6 s, the PNGs byte for byte the same.
            if engine is not None:
                figure.set_layout_engine("none")
    finally:
        if engine is not None:
            figure.set_layout_engine(engine)
    if draft:
        path.with_suffix(".svg").unlink(missing_ok=True)
    return path


def band(ax, x, y, color, *, alpha: float | None = None) -> Line2D:
    """The closed form (x, y) as a wide light band in ``color``, under the physics."""
    style = dict(BAND) if alpha is None else {**BAND, "alpha": alpha}
    (line,) = ax.plot(x, y, color=color, **style)
    return line


def physics_line(ax, x, y, name: str, color, *, width: float = PHYSICS_WIDTH) -> Line2D:
    """The physics (x, y) of point ``name`` ('P', 'left', 'right'), thin, in its style, on top."""
    (line,) = ax.plot(x, y, STYLES[name], color=color, linewidth=width, zorder=3)
    return line


def direction_arrow(ax, points: np.ndarray, color, *, at: float = 1 / 3) -> bool:
    """An arrow along ``points`` (m, shape (N, 2), the physics) at fraction ``at`` of its
    length: which way it runs (the paper is about clockwise against counterclockwise). Tail and
    head are two of ``points``, in their order. Returns whether one was drawn (none along a
    path shorter than `ARROW_MIN_PATH`)."""
    if len(points) < 3:
        return False
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    if along[-1] < ARROW_MIN_PATH:
        return False  # a spin's P, a pivot's stopped wheel, a halt: no path to point along
    i = min(int(np.searchsorted(along, along[-1] * at)), len(points) - 2)
    # the head a short chord further on (3% of the path's extent, at least the next distinct
    # sample): the arrow points along the local direction, however long the path
    extent = float(np.ptp(points, axis=0).max())
    chord = np.linalg.norm(points[i + 1 :] - points[i], axis=1)
    far = np.flatnonzero(chord >= ARROW_CHORD * extent)
    j = i + 1 + int(far[0]) if far.size else len(points) - 1
    ax.annotate("", xy=points[j], xytext=points[i], zorder=6,
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2,
                            "mutation_scale": 14})  # fmt: skip
    return True


def start_marker(ax, pose0) -> None:
    """The start of the physics (x, y of P at t = 0, m)."""
    ax.plot([pose0[0]], [pose0[1]], label="start", **START)


def error_mm(measured: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Distance (mm) of each measured point (N, 2) from its reference point (N, 2, same
    instants)."""
    return 1000.0 * np.linalg.norm(np.asarray(measured) - np.asarray(reference), axis=1)


def error_panel(ax, series, *, title: str) -> float:
    """Plot the distance of points from their closed form over time.

    Args:
      ax: the axes.
      series: (t s, error mm, colour, style name 'P'/'left'/'right') per point.
      title: the panel title.

    Returns:
      The largest error drawn (mm; nan if none). The axis is logarithmic where the errors span
      `LOG_SPAN` or more; errors under `ERROR_FLOOR_MM` are drawn at it.
    """
    worst, least = np.nan, np.inf
    for t, error, color, name in series:
        error = np.asarray(error, dtype=float)
        if not len(error):
            continue
        drawn = np.maximum(error, ERROR_FLOOR_MM)
        ax.plot(t, drawn, STYLES[name], color=color, linewidth=PHYSICS_WIDTH, zorder=3)
        worst = float(np.nanmax([worst, drawn.max()]))
        least = min(least, float(drawn.min()))
    if np.isfinite(worst) and worst / least >= LOG_SPAN:
        ax.set_yscale("log")
    style_axes(ax, xlabel="t (s)", ylabel="distance (mm)", title=title)
    if not np.isfinite(worst):
        ax.text(0.5, 0.5, "no physics", transform=ax.transAxes, ha="center",
                fontsize=TEXT_POINTS, color="tab:red")  # fmt: skip
    return worst
