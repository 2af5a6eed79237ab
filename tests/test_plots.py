"""The paper's figures from simulation: each is drawn, captioned and saved as a non-empty PNG."""

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from twowheel_mj import plots
from twowheel_mj.analysis import CaseRun
from twowheel_mj.programs import bowtie
from twowheel_mj.segments import Program, Segment
from twowheel_mj.sim import simulate
from twowheel_mj.vehicle import Vehicle


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle.build()


def case(vehicle, v_left, v_right, duration=3.0, physics=True):
    program = Program((Segment(v_left, v_right, duration),), pose0=(0.0, 0.0, np.pi / 2))
    plan = program.sample(0.05)
    if not physics:
        return CaseRun(v_left, v_right, plan, None, "at t = 1 s (segment 0): stopped")
    return CaseRun(v_left, v_right, plan, simulate(program, vehicle=vehicle))


def test_importing_plots_neither_loads_the_renderer_nor_chooses_a_gl_backend():
    # A fresh interpreter: this one has imported render (and conftest set MUJOCO_GL) already.
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    probe = (
        "import os, sys; import twowheel_mj.plots; "
        "print('twowheel_mj.render' in sys.modules, 'MUJOCO_GL' in os.environ)"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["False", "False"]


def check_png(path, min_size=(400, 300)):
    assert path.stat().st_size > 5000
    with Image.open(path) as image:
        assert image.size[0] >= min_size[0] and image.size[1] >= min_size[1]
        pixels = np.asarray(image.convert("L"), dtype=float)
    assert pixels.std() > 10  # not a blank canvas


def test_every_figure_kind_is_drawn_and_saved(vehicle, tmp_path):
    runs = [
        case(vehicle, 2.0, -2.0),
        case(vehicle, 2.0, 0.0),
        case(vehicle, 2.0, 3.0, physics=False),
    ]
    drawers = {
        "p": plots.trajectories_p,
        "wheels": plots.wheel_trajectories,
        "time": plots.time_responses,
        "case": plots.case_responses,
    }
    for name, draw in drawers.items():
        figure = draw(runs, caption=f"Paper Fig. X ({name})")
        assert figure.caption == f"Paper Fig. X ({name})"
        check_png(plots.save(figure, tmp_path / f"{name}.png"))


def test_motion_type_map_marks_cases(tmp_path):
    figure = plots.motion_type_map([(2.0, 1.0, 3), (7.5, -5.0, 6)], caption="Paper Fig. 14")
    labels = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    assert "simulated: planned type" in labels and "simulated: other type" in labels
    check_png(plots.save(figure, tmp_path / "fig14.png"))


def test_path_figure_with_and_without_physics(vehicle, tmp_path):
    program = bowtie(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, record_every=25)
    check_png(plots.save(plots.path_figure(program, trajectory, caption="Fig. 18"),
                         tmp_path / "fig18.png"))  # fmt: skip
    stopped = plots.path_figure(program, None, caption="Fig. 18", error="flipped")
    check_png(plots.save(stopped, tmp_path / "stopped.png"))


def test_save_into_a_missing_folder_is_a_one_line_error(tmp_path):
    figure = plots.motion_type_map(caption="x")
    with pytest.raises(ValueError, match="does not exist"):
        plots.save(figure, tmp_path / "nowhere" / "x.png")
