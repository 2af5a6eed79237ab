"""The slip-study notebook runs headless in QUICK mode: no cell error, no cell's own assertion
failing, every series it plots carries data that lands inside its axes, and its headline figure
(measured against predicted slide onset) draws the closed forms and the measured onsets right."""

from __future__ import annotations

import json
import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.vehicle import Vehicle

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "slip_effects.ipynb"

FIGURES = 8
"""Figures the notebook draws (the headline, then sections 1 to 6, two in section 5); section 7
shows a video. A new figure updates this number, so that a plot call deleted by mistake cannot
pass unnoticed."""

HEADLINE = """
import json as _json
_axes = _plt.figure(1).axes[0]
_bars = [[[float(x), float(y)] for x, y in line.get_xydata()]
         for line in _axes.get_lines() if line.get_label() == "_onset bar"]
print("HEADLINE " + _json.dumps({"cells": HEADLINE, "bars": _bars, "title": _axes.get_title()}))
"""
"""Appended after the survey: the headline figure's data as the notebook measured it and as its
first figure draws it (the bars from the largest a that held to the smallest that left)."""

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
    notebook.cells.append(nbformat.v4.new_code_cell(HEADLINE))
    client = NotebookClient(
        notebook,
        timeout=300,  # per cell: the headline sweep took 85 s at a load average of 15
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
    text = "".join(o.get("text", "") for o in notebook.cells[-2].outputs)
    survey = json.loads(text.split("SURVEY ", 1)[1])
    assert survey["figures"] == FIGURES
    empty = [entry for entry in survey["series"] if entry[3] == 0]
    assert not empty, f"series with no finite point inside its axes (figure, axes, what): {empty}"


def test_the_video_cell_uses_the_projects_renderer():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    video = next(cell.source for cell in notebook.cells if "mediapy.show_video" in cell.source)
    assert "render.VideoRenderer" in video and "mujoco.Renderer" not in video
    assert "except Exception" not in video  # only a missing GL context may skip the video


def test_the_notebook_opens_with_its_answer_on_the_paper_jobs_vehicle():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    first = notebook.cells[0].source
    assert "**The answer.**" in first and "paper job's vehicle" in first
    code = [cell.source for cell in notebook.cells if cell.cell_type == "code"]
    assert "JOB = VehicleParams()" in code[1]
    assert "HEADLINE" in code[2] and "base=JOB" in code[2]  # the first sweep is the headline
    assert notebook.cells[-1].source.startswith("## Summary")


def test_the_headline_figure_is_measured_against_the_closed_forms(executed):
    """The headline's numbers, checked against the closed forms computed here from the paper
    job's own compiled vehicle, and against what its figure draws."""
    notebook, failure = executed
    assert failure is None, "the notebook stopped before its headline cell"
    text = "".join(o.get("text", "") for o in notebook.cells[-1].outputs)
    headline = json.loads(text.split("HEADLINE ", 1)[1])
    cells = headline["cells"]
    vehicle = Vehicle.build(VehicleParams())
    geometry = vehicle.geometry
    f_c, h, length = geometry.caster_share, geometry.com_height, geometry.half_width
    g = -float(vehicle.model.opt.gravity[2])
    assert len({c["friction"] for c in cells}) >= 2 and len({c["radius"] for c in cells}) >= 2
    for c in cells:
        naive = c["friction"] * g * (1 - f_c)  # mu g (1 - f_c)
        inner = naive / (1 + c["friction"] * h / length)
        # the same formula, in another order of operations: equal to rounding
        assert c["naive"] == pytest.approx(naive, rel=1e-12), c
        assert c["inner"] == pytest.approx(inner, rel=1e-12), c
        # the measured onset: bracketed by the ladder, between the two closed forms (the
        # ladder's 3% step below the inner-wheel limit; measured 0.98 of it at the lowest)
        assert c["held"] < c["left"], c
        assert c["held"] < c["naive"] and c["left"] > 0.97 * c["inner"], c
    # the onset does not depend on the curvature: at each friction the brackets of every radius
    # overlap or touch, as the notebook's conclusion says (measured: the same brackets at both
    # radii, a spread of minus one rung; 1e-9 of the limit is round-off, not a rung of 0.06)
    for mu in {c["friction"] for c in cells}:
        same = [c for c in cells if c["friction"] == mu]
        spread = max(c["held"] for c in same) - min(c["left"] for c in same)
        assert spread <= 1e-9 * same[0]["naive"], same
    # the figure draws exactly these brackets, one bar per (mu, R)
    drawn = sorted((round(low, 9), round(high, 9)) for (_, low), (_, high) in headline["bars"])
    measured = sorted((round(c["held"], 9), round(c["left"], 9)) for c in cells)
    assert drawn == measured
    assert "slide onset" in headline["title"]
