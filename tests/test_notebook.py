"""The slip-study notebook runs headless in QUICK mode: no cell error, no cell's own assertion
failing, and every series it plots carries data that lands inside its axes."""

from __future__ import annotations

import json
import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "slip_effects.ipynb"

FIGURES = 6
"""Figures the notebook draws (sections 1 to 6); section 7 shows a video. A new figure updates
this number, so that a plot call deleted by mistake cannot pass unnoticed."""

SURVEY = '''
import json as _json

import matplotlib.pyplot as _plt
import numpy as _np


def _inside(points, transform, bbox):
    """How many of ``points`` are finite and land inside the axes' box once drawn."""
    points = _np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(points):
        return 0
    with _np.errstate(all="ignore"):
        shown = transform.transform(points)
    finite = _np.all(_np.isfinite(shown), axis=1)
    x, y = shown[finite].T
    slack = 1.0  # px: a marker on the frame still shows
    inside = (x >= bbox.x0 - slack) & (x <= bbox.x1 + slack)
    inside &= (y >= bbox.y0 - slack) & (y <= bbox.y1 + slack)
    return int(inside.sum())


_series = []
for _number in _plt.get_fignums():
    _figure = _plt.figure(_number)
    _figure.canvas.draw()  # settle autoscaling and layout before reading the boxes
    for _k, _ax in enumerate(_figure.axes):
        for _line in _ax.get_lines():
            xy = _np.column_stack([_line.get_xdata(), _line.get_ydata()])
            _series.append([_number, _k, "line " + _line.get_label(),
                            _inside(xy, _line.get_transform(), _ax.bbox)])
        for _collection in _ax.collections:
            _series.append([_number, _k, "collection " + str(_collection.get_label()),
                            _inside(_collection.get_offsets(), _collection.get_offset_transform(),
                                    _ax.bbox)])
        if not (_ax.get_lines() or _ax.collections):
            _series.append([_number, _k, "axes without any series", 0])
print("SURVEY " + _json.dumps({"figures": len(_plt.get_fignums()), "series": _series}))
'''


def test_notebook_is_committed_without_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert "MUJOCO_GL" in code[0].source
    assert all(not cell.get("outputs") and cell.get("execution_count") is None for cell in code)


@pytest.fixture(scope="module")
def executed():
    """The notebook run in QUICK mode on Agg (figures stay open), with a survey cell appended."""
    env = dict(os.environ, SLIP_QUICK="1", MPLBACKEND="Agg")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    notebook.cells.append(nbformat.v4.new_code_cell(SURVEY))
    client = NotebookClient(
        notebook,
        timeout=110,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )
    try:
        client.execute(env=env)
    except Exception as error:  # CellExecutionError names the cell, its assertion and traceback
        return notebook, f"notebook cell failed: {error}"
    return notebook, None


def test_notebook_runs_in_quick_mode_and_its_cells_assertions_hold(executed):
    notebook, failure = executed
    assert failure is None, failure
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors


def test_every_plotted_series_shows_data(executed):
    notebook, failure = executed
    assert failure is None, "the notebook stopped before its survey cell"
    text = "".join(o.get("text", "") for o in notebook.cells[-1].outputs)
    survey = json.loads(text.split("SURVEY ", 1)[1])
    assert survey["figures"] == FIGURES
    empty = [entry for entry in survey["series"] if entry[3] == 0]
    assert not empty, f"series with no finite point inside its axes (figure, axes, what): {empty}"


def test_the_video_cell_uses_the_projects_renderer():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    video = next(cell.source for cell in notebook.cells if "mediapy.show_video" in cell.source)
    assert "render.VideoRenderer" in video and "mujoco.Renderer" not in video
    assert "except Exception" not in video  # only a missing GL context may skip the video
