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
