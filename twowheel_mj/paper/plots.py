"""The paper's figures redrawn from simulation: MuJoCo physics beside the closed-form kinematics.

Styles follow the paper (Fig 16's legend): the trajectory of P is a solid line, the right wheel's
dash-dot, the left wheel's dashed. In x-y panels those styles carry the physics in colour and the
kinematic closed form (eqs 5-7) is a thin black dotted line over it; in time-response panels
(x-t, y-t) the physics is solid and the kinematics dashed, coloured by point (P black, left wheel
blue, right wheel red). Paths (Figs 16, 18) are coloured per segment with the colours the videos
use (`twowheel_mj.render.palette.segment_rgba`).

Figures are built on ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot, no display, no
global state) and saved with `save` (temporary file, then rename). Each function returns the
figure with its caption in ``figure.caption`` (also drawn under the axes): the paper figure it
reproduces and the reading of the paper it depends on, cited as ``paper_notes.md #N`` (item N of
``docs/paper_notes.md``).
"""

from __future__ import annotations

import io
import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from twowheel_mj.analytic.motion import MotionType, classify, classify_array
from twowheel_mj.analytic.segments import Program
from twowheel_mj.physics.analysis import CaseRun
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.render.palette import segment_rgba
from twowheel_mj.utils.outputs import atomic_write

__all__ = [
    "case_responses",
    "motion_type_map",
    "path_figure",
    "save",
    "time_responses",
    "trajectories_p",
    "wheel_trajectories",
]

P_COLOR, LEFT_COLOR, RIGHT_COLOR = "black", "tab:blue", "tab:red"
STYLES = {"P": "-", "left": "--", "right": "-."}
"""The paper's line styles: P solid, left wheel dashed, right wheel dash-dot (Fig 16)."""

KINEMATIC = {"color": "black", "linestyle": ":", "linewidth": 1.0}
"""x-y panels of P alone: the closed-form kinematics, thin and dotted over the physics."""

REFERENCE = {"color": "black", "linewidth": 0.8, "alpha": 0.55}
"""x-y panels with the wheels: each reference in its physics line's style, thin and light, so
P's, the left wheel's and the right wheel's closed forms can be told apart."""


def _direction_arrow(ax, points: np.ndarray, color, *, at: float = 1 / 3) -> None:
    """An arrow along ``points`` (m, shape (N, 2)) at fraction ``at`` of its length: which way it
    runs (the paper is about clockwise against counter-clockwise). Tail and head are two of
    ``points``, in their order."""
    if len(points) < 3:
        return
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    if along[-1] < 1e-3:
        return  # a spin's P, a pivot's stopped wheel, a halt: no path to point along (1 mm)
    i = int(np.searchsorted(along, along[-1] * at))
    j = min(i + 1, len(points) - 1)
    while j < len(points) - 1 and np.allclose(points[j], points[i]):
        j += 1
    ax.annotate("", xy=points[j], xytext=points[i],
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2,
                            "mutation_scale": 12})  # fmt: skip


START = {"marker": "o", "linestyle": "", "color": P_COLOR, "markersize": 4}
"""The start marker of x-y panels: where P is at t = 0."""


def _start_marker(ax, pose0) -> None:
    ax.plot([pose0[0]], [pose0[1]], label="start", zorder=5, **START)


DPI = 100


def _figure(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


CAPTION_POINTS = 8
"""Caption font size (pt)."""


def _caption(figure: Figure, text: str) -> Figure:
    """Write ``text`` under the axes, wrapped to the figure's width, and keep the axes (and
    their x labels) above it: the layout reserves the caption's own height."""
    figure.caption = text  # type: ignore[attr-defined]
    width_in, height_in = figure.get_size_inches()
    # ~0.5 em per character on average: the conservative count of characters a line holds
    per_line = max(20, int(width_in * 72 / (0.55 * CAPTION_POINTS)))
    lines = textwrap.wrap(text, per_line) or [""]
    reserved = (len(lines) * 1.25 * CAPTION_POINTS + 6) / (height_in * 72)  # line height 1.25 em
    figure.get_layout_engine().set(rect=(0, reserved, 1, 1 - reserved))  # (x, y, w, h)
    figure.text(0.5, 0.005, "\n".join(lines), ha="center", va="bottom", fontsize=CAPTION_POINTS)
    return figure


def save(figure: Figure, path: str | Path) -> Path:
    """Write ``figure`` as PNG to ``path`` via a temporary file (no half-written file).

    Raises:
      ValueError: the folder does not exist or is not writable.
    """
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    atomic_write(path, buffer.getvalue())
    return Path(path)


def _stopped_note(ax, run: CaseRun) -> None:
    if run.physics is None or run.error:
        text = "physics stopped:\n" + _wrap(run.error or "no trajectory", 40)
        ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=7, color="tab:red", va="bottom")


def _wrap(text: str, width: int) -> str:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + len(word) + 1 > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return "\n".join([*lines, line][:4])


def _xy_panel(ax, run: CaseRun, *, wheels: bool) -> None:
    """Physics in the paper's styles, kinematics dotted; equal axes."""
    plan, physics = run.plan, run.physics
    points = [("P", plan.pose[:, :2], None if physics is None else physics.pose[:, :2], P_COLOR)]
    if wheels:
        points += [
            ("left", plan.left, None if physics is None else physics.left, LEFT_COLOR),
            ("right", plan.right, None if physics is None else physics.right, RIGHT_COLOR),
        ]
    for name, planned, measured, color in points:
        if measured is not None:
            ax.plot(measured[:, 0], measured[:, 1], STYLES[name], color=color, linewidth=1.6)
        ax.plot(planned[:, 0], planned[:, 1], STYLES[name], **REFERENCE)
        _direction_arrow(ax, planned, color)
    _start_marker(ax, plan.pose[0])
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, linewidth=0.3)
    _stopped_note(ax, run)


def _legend_handles(wheels: bool) -> list[Line2D]:
    handles = [Line2D([], [], color=P_COLOR, linestyle="-", label="P (physics)")]
    if wheels:
        handles += [
            Line2D([], [], color=LEFT_COLOR, linestyle="--", label="left wheel (physics)"),
            Line2D([], [], color=RIGHT_COLOR, linestyle="-.", label="right wheel (physics)"),
        ]
    handles.append(Line2D([], [], linestyle="-", label="kinematics, eqs 5-7 (thin, light; "
                          "each in its line's style)", **REFERENCE))  # fmt: skip
    handles.append(Line2D([], [], label="start", **START))
    handles.append(Line2D([], [], color="gray", marker=">", linestyle="", label="direction"))
    return handles


def trajectories_p(runs: Sequence[CaseRun], *, caption: str) -> Figure:
    """Fig 2: the path of P for several (V_L, V_R), one axes, coloured by case."""
    figure = _figure(7.5, 6.0)
    ax = figure.add_subplot()
    for k, run in enumerate(runs):
        color = f"C{k % 10}"
        if run.physics is not None:
            ax.plot(
                run.physics.x,
                run.physics.y,
                "-",
                color=color,
                linewidth=1.6,
                label=f"V_L = {run.v_left:g}" + (" (stopped)" if run.error else ""),
            )
        else:
            ax.plot([], [], "-", color=color, label=f"V_L = {run.v_left:g} (stopped)")
        ax.plot(run.plan.x, run.plan.y, **KINEMATIC)
        _direction_arrow(ax, run.plan.pose[:, :2], color)
    if runs:
        _start_marker(ax, runs[0].plan.pose[0])
    ax.plot([], [], label="kinematics", **KINEMATIC)
    ax.plot([], [], color="gray", marker=">", linestyle="", label="direction")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, linewidth=0.3)
    # Outside the axes: a legend inside would hide part of a path wherever it sat.
    figure.legend(
        handles=ax.get_legend_handles_labels()[0],
        loc="outside right upper",
        fontsize=8,
        title=f"V_R = {runs[0].v_right:g} m/s" if runs else None,
        title_fontsize=8,
    )
    return _caption(figure, caption)


def wheel_trajectories(runs: Sequence[CaseRun], *, caption: str) -> Figure:
    """Figs 3, 4, 6: P and both wheels for one V_L and several V_R, one panel per case."""
    n = len(runs)
    columns = min(3, n)
    rows = math.ceil(n / columns)
    figure = _figure(3.4 * columns, 3.2 * rows + 0.9)
    for k, run in enumerate(runs):
        ax = figure.add_subplot(rows, columns, k + 1)
        _xy_panel(ax, run, wheels=True)
        ax.set_title(
            f"({chr(97 + k)}) {run.title}\n{classify(run.v_left, run.v_right)}", fontsize=8
        )
    figure.legend(handles=_legend_handles(True), loc="outside upper center", ncol=4, fontsize=8)
    return _caption(figure, caption)


def _time_panel(ax, run: CaseRun, axis: int, *, wheels: bool) -> None:
    """x-t (axis 0) or y-t (axis 1): physics solid, kinematics dashed, coloured by point."""
    plan, physics = run.plan, run.physics
    series = [("P", plan.pose, None if physics is None else physics.pose, P_COLOR)]
    if wheels:
        series += [
            ("left", plan.left, None if physics is None else physics.left, LEFT_COLOR),
            ("right", plan.right, None if physics is None else physics.right, RIGHT_COLOR),
        ]
    for _, planned, measured, color in series:
        if measured is not None:
            ax.plot(physics.t, measured[:, axis], "-", color=color, linewidth=1.5)
        ax.plot(plan.t, planned[:, axis], "--", color=color, linewidth=1.0, alpha=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(("x", "y")[axis] + " (m)")
    ax.grid(True, linewidth=0.3)
    _stopped_note(ax, run)


def _time_legend() -> list[Line2D]:
    return [
        Line2D([], [], color=P_COLOR, label="P"),
        Line2D([], [], color=LEFT_COLOR, label="left wheel"),
        Line2D([], [], color=RIGHT_COLOR, label="right wheel"),
        Line2D([], [], color="gray", linestyle="-", label="physics"),
        Line2D([], [], color="gray", linestyle="--", label="kinematics"),
    ]


def time_responses(runs: Sequence[CaseRun], *, caption: str) -> Figure:
    """Figs 5, 7: x-t and y-t of P and both wheels, one row per case ((a)/(b), (c)/(d)...)."""
    figure = _figure(9.0, 2.4 * len(runs) + 1.0)
    for k, run in enumerate(runs):
        for axis in (0, 1):
            ax = figure.add_subplot(len(runs), 2, 2 * k + axis + 1)
            _time_panel(ax, run, axis, wheels=True)
            label = chr(97 + 2 * k + axis)
            ax.set_title(f"({label}) {('X', 'Y')[axis]}-t, {run.title}", fontsize=8)
    figure.legend(handles=_time_legend(), loc="outside upper center", ncol=5, fontsize=8)
    return _caption(figure, caption)


def case_responses(runs: Sequence[CaseRun], *, caption: str) -> Figure:
    """Figs 8-12: per case (a), (b) a row: x-y path, x-t and y-t of P and both wheels."""
    figure = _figure(11.0, 3.3 * len(runs) + 1.0)
    for k, run in enumerate(runs):
        ax = figure.add_subplot(len(runs), 3, 3 * k + 1)
        _xy_panel(ax, run, wheels=True)
        ax.set_title(
            f"({chr(97 + k)}) {run.title}\n{classify(run.v_left, run.v_right)}", fontsize=8
        )
        for axis in (0, 1):
            ax = figure.add_subplot(len(runs), 3, 3 * k + axis + 2)
            _time_panel(ax, run, axis, wheels=True)
            ax.set_title(f"({chr(97 + k)}) {('X', 'Y')[axis]}-t", fontsize=8)
    handles = _legend_handles(True) + [
        Line2D([], [], color="gray", linestyle="-", label="x-t, y-t: physics"),
        Line2D([], [], color="gray", linestyle="--", label="x-t, y-t: kinematics"),
    ]
    figure.legend(handles=handles, loc="outside upper center", ncol=3, fontsize=8)
    return _caption(figure, caption)


def motion_type_map(
    measured: Sequence[tuple[float, float, int]] = (),
    *,
    limit: float = 8.0,
    caption: str,
) -> Figure:
    """Fig 14: the nine motion types over the (V_R, V_L) plane, boundaries drawn.

    Args:
      measured: (V_L, V_R, measured type number) of simulated cases; each is marked at its
        commanded speeds, filled when the physics showed the planned type, a cross otherwise.
      limit: half-width of the plotted square (m/s).
      caption: the caption.
    """
    figure = _figure(7.0, 7.0)
    ax = figure.add_subplot()
    grid = np.linspace(-limit, limit, 401)
    v_right, v_left = np.meshgrid(grid, grid)
    types = classify_array(v_left, v_right, tol=1e-12)
    colors = {1: "#cfe8cf", 3: "#f6dcc0", 7: "#d6dcf2", 9: "#f2d0dc"}
    image = np.ones(types.shape + (3,))
    for number, hex_color in colors.items():
        rgb = np.array([int(hex_color[i : i + 2], 16) / 255 for i in (1, 3, 5)])
        image[types == number] = rgb
    ax.imshow(image, origin="lower", extent=(-limit, limit, -limit, limit), interpolation="nearest")
    # The boundaries: V_R = V_L (straight, II / VIII) and V_R = -V_L (spins, IV / VI).
    ax.plot([0, limit], [0, limit], color="tab:green", linewidth=3, label="II straight forward")
    ax.plot([-limit, 0], [-limit, 0], color="tab:olive", linewidth=3, label="VIII straight back")
    ax.plot([0, limit], [0, -limit], color="tab:purple", linewidth=3, label="IV CCW self-spin")
    ax.plot([-limit, 0], [limit, 0], color="tab:pink", linewidth=3, label="VI CW self-spin")
    ax.plot(0, 0, "ks", markersize=8, label="V halt")
    matched = [(vr, vl) for vl, vr, got in measured if got == int(classify(vl, vr))]
    missed = [(vr, vl) for vl, vr, got in measured if got != int(classify(vl, vr))]
    if matched:
        ax.plot(
            *np.array(matched).T, "o", color="black", markersize=5, label="simulated: planned type"
        )
    if missed:
        ax.plot(
            *np.array(missed).T,
            "x",
            color="tab:red",
            markersize=8,
            markeredgewidth=2,
            label="simulated: other type",
        )
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_xlabel("V_R (m/s)")
    ax.set_ylabel("V_L (m/s)")
    ax.set_aspect("equal")
    # Above the axes: inside, wherever it sat, it would hide markers (at V_R = -5 m/s it did).
    figure.legend(loc="outside upper center", ncol=3, fontsize=7)
    _caption(figure, caption)
    labels = []
    for number, direction in REGION_DIRECTIONS.items():
        motion = MotionType(number)
        text = f"{motion.roman}\n{motion.description}"
        labels.append((ax.text(0, 0, text, ha="center", va="center", fontsize=9), direction))
    _place_clear_of_points(ax, labels, [*matched, *missed, (0.0, 0.0)], limit)
    return figure


REGION_DIRECTIONS = {1: (1.0, 0.0), 3: (0.0, 1.0), 7: (-1.0, 0.0), 9: (0.0, -1.0)}
"""The turn types' wedges of Fig 14, each as the unit vector (V_R, V_L) of its bisector."""

MARKER_CLEARANCE_PX = 6.0
"""A label keeps this far (px) from a marker's centre: the radius of the largest marker (8 pt
at 100 dpi is 11 px across) plus a pixel."""


def _place_clear_of_points(ax, labels, points, limit: float) -> None:
    """Move each (text, wedge direction) of ``labels`` to the first spot along its wedge whose
    box holds none of ``points`` ((V_R, V_L), m/s): a label never hides a simulated case.

    The spots go outwards along the bisector, then sideways, staying inside the wedge; the
    layout is drawn first, so the boxes are the final ones in pixels."""
    figure = ax.get_figure()
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    pixels = ax.transData.transform(np.asarray(points, dtype=float).reshape(-1, 2))
    spots = [
        (along, side)
        for along in (0.62, 0.5, 0.75, 0.4, 0.85, 0.3)
        for side in (0.0, 0.12, -0.12, 0.24, -0.24, 0.36, -0.36)
        if abs(side) < 0.6 * along
    ]
    for text, (dx, dy) in labels:
        for along, side in spots:
            text.set_position((limit * (along * dx - side * dy), limit * (along * dy + side * dx)))
            box = text.get_window_extent(renderer).padded(MARKER_CLEARANCE_PX)
            if not box.count_contains(pixels):
                break  # else: the last spot tried (no clear one: never with the paper's cases)


def path_figure(
    program: Program,
    physics: Trajectory | None,
    *,
    caption: str,
    error: str = "",
    dt: float = 0.05,
) -> Figure:
    """Figs 16, 18: (a) the path by segment (P solid, right dash-dot, left dashed, plan dotted);
    (b) the time responses x-t, y-t of P by segment, physics solid and the kinematics of the
    commands sent (``physics.reference``) dashed."""
    plan = program.sample(dt)
    figure = _figure(12.0, 6.0)
    grid = figure.add_gridspec(2, 2, width_ratios=(1.2, 1.0))
    ax = figure.add_subplot(grid[:, 0])
    n_segments = len(program.segments)
    if physics is not None:
        for k in range(n_segments):
            mask = _segment_mask(physics.segment, k)
            if not mask.any():
                continue
            color = segment_rgba(k)
            for name, points in (
                ("P", physics.pose),
                ("right", physics.right),
                ("left", physics.left),
            ):
                ax.plot(
                    points[mask, 0],
                    points[mask, 1],
                    STYLES[name],
                    color=color,
                    linewidth=1.8 if name == "P" else 1.2,
                )
    for points in (plan.pose, plan.left, plan.right):
        ax.plot(points[:, 0], points[:, 1], **KINEMATIC)
    waypoints = program.waypoints()
    ax.plot(waypoints[:, 0], waypoints[:, 1], "k.", markersize=5)
    for k in range(n_segments):  # which way each segment runs; a spin's by its left wheel
        in_segment = plan.segment == k
        moving = plan.pose[in_segment, :2]
        if len(moving) and np.ptp(moving, axis=0).max() < 1e-3:
            moving = plan.left[in_segment]
        _direction_arrow(ax, moving, segment_rgba(k), at=0.5)
    _start_marker(ax, program.pose0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, linewidth=0.3)
    ax.set_title("(a) trajectory", fontsize=9)
    segment_handles = [
        Line2D(
            [],
            [],
            color=segment_rgba(k),
            linewidth=3,
            label=f"{k + 1}: {program.segments[k].motion_type.roman}",
        )
        for k in range(n_segments)
        if program.segments[k].duration > 0
    ]
    style_handles = [
        Line2D([], [], color="gray", linestyle="-", label="P"),
        Line2D([], [], color="gray", linestyle="-.", label="right wheel"),
        Line2D([], [], color="gray", linestyle="--", label="left wheel"),
        Line2D([], [], label="kinematics", **KINEMATIC),
        Line2D([], [], label="start", **START),
        Line2D([], [], color="gray", marker=">", linestyle="", label="direction"),
    ]
    # Outside the axes, on the left: inside it would hide part of the path wherever it sat.
    figure.legend(
        handles=segment_handles + style_handles, fontsize=7, loc="outside left upper", ncol=1
    )
    if physics is None or error:
        ax.text(
            0.02,
            0.02,
            "physics stopped: " + _wrap(error, 60),
            transform=ax.transAxes,
            fontsize=7,
            color="tab:red",
        )
    for axis in (0, 1):
        ax = figure.add_subplot(grid[axis, 1])
        if physics is not None:
            for k in range(n_segments):
                mask = _segment_mask(physics.segment, k)
                if mask.any():
                    ax.plot(
                        physics.t[mask],
                        physics.pose[mask, axis],
                        "-",
                        color=segment_rgba(k),
                        linewidth=1.8,
                    )
        # In time, the reference is the kinematics of the commands sent (their ramps and stops
        # shift the paper's timing); without a run, the plan's own timing.
        reference = None if physics is None else physics.reference
        if reference is not None:
            ax.plot(physics.t, reference[:, axis], "--", color="black", linewidth=0.9)
            starts = physics.t[physics.segment_end_indices(n_segments)[:-1]]
        else:
            ax.plot(plan.t, plan.pose[:, axis], "--", color="black", linewidth=0.9)
            starts = program.start_times()[1:-1]
        for start in starts:
            ax.axvline(start, color="gray", linewidth=0.4)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(("x", "y")[axis] + " of P (m)")
        ax.grid(True, linewidth=0.3)
        ax.set_title(f"(b) time response, {('X', 'Y')[axis]}-t (dashed: kinematics)", fontsize=9)
    return _caption(figure, caption)


def _segment_mask(segment: np.ndarray, k: int) -> np.ndarray:
    """Samples of segment k plus the one before (so consecutive segments join up)."""
    mask = segment == k
    first = np.flatnonzero(mask)
    if first.size and first[0] > 0:
        mask = mask.copy()
        mask[first[0] - 1] = True
    return mask
