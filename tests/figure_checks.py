"""Judging a figure by the data it draws, not by its pixels: helpers for the figure tests.

A figure passes when each series it should show is drawn by one of its lines (found by its data,
not by its style, which the plots may restyle), every line's data is finite and inside the
axes' view, and where physics and closed form should agree, the two lines lie close.
"""

from __future__ import annotations

import numpy as np


def lines_of(ax) -> list[np.ndarray]:
    """The (N, 2) data of every line on ``ax``."""
    return [
        np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
        for line in ax.get_lines()
    ]


def draws(ax, x, y, *, atol: float = 1e-9) -> bool:
    """Whether one line of ``ax`` draws exactly the points (x, y) (same count, equal to atol)."""
    target = np.column_stack([x, y]).astype(float)
    return any(
        data.shape == target.shape and np.allclose(data, target, rtol=0.0, atol=atol)
        for data in lines_of(ax)
    )


def covers(ax, points) -> bool:
    """Whether every one of ``points`` (N, 2) is a vertex of some line on ``ax`` (exactly).

    For series drawn in pieces (a path coloured by segment): the pieces together must hold every
    sample.
    """
    drawn = {tuple(point) for data in lines_of(ax) for point in data}
    return all(tuple(point) in drawn for point in np.asarray(points, dtype=float))


def check_lines_finite_and_in_view(ax) -> int:
    """Every line's points are finite and inside the axes' limits; returns the points checked.

    Call after ``figure.canvas.draw()`` so that autoscaled limits are settled.
    """
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    checked = 0
    for line in ax.get_lines():
        if line.get_transform() is not ax.transData:
            continue  # axvline, axhline: drawn in axes coordinates on one side
        data = np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
        assert np.all(np.isfinite(data)), f"non-finite data in line {line.get_label()!r}"
        slack_x = 1e-9 * (abs(x1 - x0) + 1.0)
        slack_y = 1e-9 * (abs(y1 - y0) + 1.0)
        inside = (data[:, 0] >= x0 - slack_x) & (data[:, 0] <= x1 + slack_x)
        inside &= (data[:, 1] >= y0 - slack_y) & (data[:, 1] <= y1 + slack_y)
        assert inside.all(), f"line {line.get_label()!r} runs outside the axes' view"
        checked += len(data)
    return checked


def distance_to_curve(points: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Distance (m) of each of ``points`` (N, 2) from the polyline ``curve`` (M, 2)."""
    points, curve = np.asarray(points, dtype=float), np.asarray(curve, dtype=float)
    if len(curve) == 1:
        return np.linalg.norm(points - curve[0], axis=1)
    start, end = curve[:-1], curve[1:]
    along = end - start
    length2 = np.maximum(np.sum(along**2, axis=1), 1e-300)
    offset = points[:, None, :] - start[None, :, :]
    fraction = np.clip(np.sum(offset * along, axis=2) / length2, 0.0, 1.0)
    nearest = start[None] + fraction[..., None] * along[None]
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)


def _visible_texts(texts) -> list:
    return [text for text in texts if text.get_visible() and text.get_text().strip()]


def text_boxes(figure, renderer) -> list[tuple[str, object]]:
    """(what, pixel box) of every text box and legend the figure draws: its caption and other
    figure texts, its legends, and each axes' texts (arrows without text left out) and legend."""
    boxes = [(f"text {t.get_text()[:30]!r}", t.get_window_extent(renderer))
             for t in _visible_texts(figure.texts)]  # fmt: skip
    legends = list(figure.legends) + [ax.get_legend() for ax in figure.axes]
    boxes += [("legend", legend.get_window_extent(renderer)) for legend in legends if legend]
    for ax in figure.axes:
        boxes += [(f"text {t.get_text()[:30]!r}", t.get_window_extent(renderer))
                  for t in _visible_texts(ax.texts)]  # fmt: skip
    return boxes


def label_boxes(figure, renderer) -> list[tuple[str, object]]:
    """(what, pixel box) of every axis label, title and tick label of every axes."""
    boxes = []
    for ax in figure.axes:
        labels = [ax.xaxis.label, ax.yaxis.label, ax.title, ax._left_title, ax._right_title]
        for axis in (ax.xaxis, ax.yaxis):  # the drawn ticks: those inside the view
            low, high = sorted(axis.get_view_interval())
            ticks = [t for t in axis.get_major_ticks() if low <= t.get_loc() <= high]
            labels += [tick.label1 for tick in ticks]
        boxes += [(f"label {t.get_text()!r}", t.get_window_extent(renderer))
                  for t in _visible_texts(labels)]  # fmt: skip
    return boxes


def data_pixels(ax) -> np.ndarray:
    """Pixel positions (M, 2) of every vertex of every data line on ``ax`` inside its view."""
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    points = []
    for line in ax.get_lines():
        if line.get_transform() is not ax.transData or not line.get_visible():
            continue  # axvline, axhline: in axes coordinates
        data = np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
        inside = (data[:, 0] >= x0) & (data[:, 0] <= x1) & (data[:, 1] >= y0) & (data[:, 1] <= y1)
        points.append(data[inside])
    if not points:
        return np.zeros((0, 2))
    return ax.transData.transform(np.concatenate(points))


def check_no_text_covers(figure) -> int:
    """No text box or legend of ``figure`` overlaps another, an axis label (x, y, title, ticks)
    or a data point (a vertex of a line, inside its axes' view). Returns the boxes checked.

    Draws the figure first, so the boxes are those of the saved PNG (same DPI).
    """
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    boxes, labels = text_boxes(figure, renderer), label_boxes(figure, renderer)
    for k, (name, box) in enumerate(boxes):
        for other, label in labels + boxes[k + 1 :]:
            assert not box.overlaps(label), f"{name} overlaps {other}"
        for ax in figure.axes:
            hidden = box.count_contains(data_pixels(ax))  # strictly inside
            assert not hidden, f"{name} hides {hidden} data points"
    return len(boxes)


def xy_panels(figure) -> list:
    """The axes of ``figure`` that draw paths in the plane (x and y in metres)."""
    return [ax for ax in figure.axes if (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")]


def check_direction_and_start(ax) -> int:
    """``ax`` marks the start (a lone round marker) and carries direction arrows, each running
    along one of its lines in that line's order (tail and head vertices i < j): an arrow turned
    round, or one not on any path, fails. Returns the arrows checked."""
    starts = [
        line for line in ax.get_lines() if line.get_marker() == "o" and len(line.get_xdata()) == 1
    ]
    assert starts, f"{ax.get_title()!r}: no start marker"
    arrows = [a for a in ax.texts if getattr(a, "arrow_patch", None) is not None]
    lines = lines_of(ax)
    moves = any(len(data) > 1 and np.ptp(data, axis=0).max() > 1e-3 for data in lines)
    assert arrows or not moves, f"{ax.get_title()!r}: no direction arrow"  # a halt has none
    for arrow in arrows:
        tail, head = np.asarray(arrow.xyann, float), np.asarray(arrow.xy, float)
        assert not np.allclose(tail, head), "a zero-length arrow points nowhere"
        along = False
        for data in lines:
            i = np.flatnonzero(np.all(data == tail, axis=1))
            j = np.flatnonzero(np.all(data == head, axis=1))
            steps = j[None, :] - i[:, None]  # head after tail, within half the line
            along |= bool(np.any((steps > 0) & (steps < len(data) / 2)))
        assert along, f"{ax.get_title()!r}: an arrow at {tail} does not run along a drawn path"
    return len(arrows)


def lines_drawing(ax, points) -> list:
    """The Line2D artists of ``ax`` whose data are exactly ``points`` (N, 2)."""
    target = np.asarray(points, dtype=float)
    found = []
    for line in ax.get_lines():
        data = np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
        if data.shape == target.shape and np.array_equal(data, target):
            found.append(line)
    return found


BAND_WIDTH_RATIO = 3.0
"""A closed form stays visible under a coincident physics line when it is drawn beneath it and
at least this many times as wide (the plots draw 7 pt under 1-1.6 pt: 4.4x and more)."""

BAND_ALPHA = 0.5
"""...and light enough that the physics line over it reads (the plots use 0.22)."""


def check_closed_form_visible(ax, physics, closed_form) -> None:
    """The closed form ``closed_form`` (N, 2) is drawn on ``ax`` so that the physics
    ``physics`` (M, 2) over it cannot hide it: under it (lower zorder), `BAND_WIDTH_RATIO` as
    wide, at most `BAND_ALPHA` opaque. Fails where a closed form is drawn over its physics, or as
    thin as it (one line seen where two coincide)."""
    (measured, *_) = lines_drawing(ax, physics) or [None]
    (reference, *_) = lines_drawing(ax, closed_form) or [None]
    assert measured is not None, f"{ax.get_title()!r}: the physics is not drawn"
    assert reference is not None, f"{ax.get_title()!r}: the closed form is not drawn"
    assert reference.get_zorder() < measured.get_zorder(), (
        f"{ax.get_title()!r}: the closed form is drawn over its physics"
    )
    ratio = reference.get_linewidth() / measured.get_linewidth()
    assert ratio >= BAND_WIDTH_RATIO, (
        f"{ax.get_title()!r}: the closed form is {ratio:.2g}x its physics line's width: hidden "
        "under it where they coincide"
    )
    alpha = 1.0 if reference.get_alpha() is None else reference.get_alpha()
    assert alpha <= BAND_ALPHA, f"{ax.get_title()!r}: the closed form's band is opaque ({alpha})"


def check_arrows_follow(ax, physics: list[np.ndarray]) -> int:
    """Every direction arrow of ``ax`` lies on one of the ``physics`` paths (each (N, 2)) and
    points the way it runs: tail and head are two of its samples, head after tail. An arrow
    placed on the plan where the physics runs the other way fails. Returns the arrows checked."""
    arrows = [a for a in ax.texts if getattr(a, "arrow_patch", None) is not None]
    for arrow in arrows:
        tail, head = np.asarray(arrow.xyann, float), np.asarray(arrow.xy, float)
        along = False
        for data in physics:
            i = np.flatnonzero(np.all(data == tail, axis=1))
            j = np.flatnonzero(np.all(data == head, axis=1))
            along |= bool(i.size and j.size and j.max() > i.min())
        assert along, f"{ax.get_title()!r}: the arrow at {tail} is not on the physics' path"
    return len(arrows)


MIN_POINTS = 9.0
"""The smallest text a figure may print (pt): legible at print size."""

PRINT_DPI = 300


def check_print_ready(figure, png=None) -> int:
    """The saved ``png`` (when given) is `PRINT_DPI` with an SVG beside it; no text of
    ``figure`` is under `MIN_POINTS`; every legend entry exists in the figure: a line with data
    drawn in its style (colour, line style, width, alpha, marker), or for the direction entry
    (marker '>') an arrow. Returns the texts checked.

    The figure is read as it stands, not drawn again: font sizes, legend handles and lines are
    properties of the artists, set when the figure is made (a draw would cost seconds a figure
    and change none of them)."""
    from matplotlib.text import Text
    from PIL import Image

    if png is not None:
        with Image.open(png) as image:
            dpi = image.info.get("dpi", (0, 0))
            assert round(dpi[0]) == PRINT_DPI, f"{png}: {dpi} dpi"
        assert png.with_suffix(".svg").is_file(), f"{png}: no SVG beside it"
    texts = [t for t in figure.findobj(Text) if t.get_visible() and t.get_text().strip()]
    for text in texts:
        assert text.get_fontsize() >= MIN_POINTS, (
            f"{text.get_text()[:30]!r} is {text.get_fontsize()} pt"
        )
    drawn = [line for ax in figure.axes for line in ax.get_lines() if len(line.get_xdata())]
    arrows = any(
        getattr(a, "arrow_patch", None) is not None for ax in figure.axes for a in ax.texts
    )
    legends = list(figure.legends) + [ax.get_legend() for ax in figure.axes if ax.get_legend()]
    for legend in legends:
        for handle, label in zip(legend.legend_handles, legend.get_texts(), strict=True):
            if not hasattr(handle, "get_linestyle"):
                continue
            if handle.get_marker() == ">":
                assert arrows, f"legend entry {label.get_text()!r}: no arrow drawn"
                continue
            assert any(_same_style(handle, line) for line in drawn), (
                f"legend entry {label.get_text()!r} matches no line drawn"
            )
    return len(texts)


def _same_style(handle, line) -> bool:
    from matplotlib.colors import to_rgba

    if handle.get_marker() not in ("None", "", None) or line.get_marker() not in ("None", ""):
        if handle.get_marker() != line.get_marker():
            return False
    if handle.get_linestyle() != line.get_linestyle():
        return False
    if (
        handle.get_linestyle() != "None"
        and abs(handle.get_linewidth() - line.get_linewidth()) > 1e-6
    ):
        return False
    if (handle.get_alpha() or 1.0) != (line.get_alpha() or 1.0):
        return False
    return to_rgba(handle.get_color()) == to_rgba(line.get_color())
