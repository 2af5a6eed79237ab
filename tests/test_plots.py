"""The paper's figures from simulation, judged by the data they draw: every series present,
finite and in view, the physics beside its closed form where the two should agree."""

import os
import subprocess
import sys

import numpy as np
import pytest
from figure_checks import (
    check_arrows_follow,
    check_closed_form_visible,
    check_direction_and_start,
    check_lines_finite_and_in_view,
    check_no_text_covers,
    check_print_ready,
    covers,
    distance_to_curve,
    draws,
    xy_panels,
)
from PIL import Image

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import classify
from twowheel_mj.analytic.programs import bowtie
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.paper import figure_parts, plots
from twowheel_mj.physics.analysis import CaseRun
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle

AGREE = {(2.0, -2.0): 0.01, (2.0, 0.0): 0.005}
"""Largest distance (m) of a physics path from its closed-form curve, for the cases where the two
should lie on one curve. The spin: P stays put, the wheels on their circle; the issue's target is
1 cm of drift per turn (measured 3.5 mm). The pivot about the stopped right wheel: the start
transient cannot move the centre, so the circle stays (measured 1.3 mm; 5 mm is 4x)."""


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
        "import os, sys; import twowheel_mj.paper.plots; "
        "print('twowheel_mj.render.renderer' in sys.modules, 'MUJOCO_GL' in os.environ)"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["False", "False"]


@pytest.fixture(scope="module")
def runs(vehicle):
    """A spin, a pivot and a stopped run (plan only): what every case figure must handle."""
    return [
        case(vehicle, 2.0, -2.0),
        case(vehicle, 2.0, 0.0),
        case(vehicle, 2.0, 3.0, physics=False),
    ]


def check_png(path, min_size=(400, 300)):
    with Image.open(path) as image:
        assert image.size[0] >= min_size[0] and image.size[1] >= min_size[1]


def small_figure():
    """A one-line figure for the tests of `plots.save` itself (the motion-type map takes a
    second to build)."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4, 3))
    figure.add_subplot().plot([0, 1], [0, 1])
    return figure


def settled(figure, path):
    """Save as a draft PNG (which settles autoscaling, aspect and layout as a print save does:
    both draw the same figure, in inches), then check every axes' lines: finite and inside the
    view. The print save (300 dpi and SVG) is checked once, in the print-ready test."""
    check_png(plots.save(figure, path, draft=True))
    assert sum(check_lines_finite_and_in_view(ax) for ax in figure.axes) > 0
    return figure


def points(run):
    """(name, planned (N, 2), measured (M, 2) or None) of P and both wheels."""
    plan, physics = run.plan, run.physics
    return [
        ("P", plan.pose[:, :2], None if physics is None else physics.pose[:, :2]),
        ("left", plan.left, None if physics is None else physics.left),
        ("right", plan.right, None if physics is None else physics.right),
    ]


def check_xy_panel(ax, run, names=("P", "left", "right"), *, note=True):
    for name, planned, measured in points(run):
        if name not in names:
            continue
        assert draws(ax, *planned.T), f"{run.title}: closed form of {name} not drawn"
        if measured is None:
            continue
        assert draws(ax, *measured.T), f"{run.title}: physics of {name} not drawn"
        bound = AGREE[(run.v_left, run.v_right)]
        assert distance_to_curve(measured[::5], planned).max() < bound, (run.title, name)
    if note and run.physics is None:  # the panel says why its physics is missing
        assert any("physics stopped" in text.get_text() for text in ax.texts)


def check_error_panel(ax, run, names=("P", "left", "right")):
    """The panel plots each point's distance (mm) from the kinematics of the commands sent at
    the same instant, computed here from the run (floored at 1 um for the log axis)."""
    physics = run.physics
    if physics is None:
        assert any("no physics" in text.get_text() for text in ax.texts)
        return
    left, right = kinematics.wheel_points(physics.reference, physics.half_width)
    for name, measured, reference in (
        ("P", physics.pose[:, :2], physics.reference[:, :2]),
        ("left", physics.left, left),
        ("right", physics.right, right),
    ):
        if name in names:
            distance = 1000 * np.linalg.norm(measured - reference, axis=1)
            floored = np.maximum(distance, plots.parts.ERROR_FLOOR_MM)
            assert draws(ax, physics.t, floored), f"{run.title}: error of {name}"
    assert ax.get_ylabel() == "distance (mm)"


def check_time_panel(ax, run, axis):
    plan, physics = run.plan, run.physics
    for name, planned in (("P", plan.pose), ("left", plan.left), ("right", plan.right)):
        assert draws(ax, plan.t, planned[:, axis]), f"{run.title}: closed form of {name}(t)"
    if physics is not None:
        for name, measured in (
            ("P", physics.pose),
            ("left", physics.left),
            ("right", physics.right),
        ):
            assert draws(ax, physics.t, measured[:, axis]), f"{run.title}: physics of {name}(t)"


def test_fig2_draws_each_run_and_its_closed_form(runs, tmp_path):
    figure = settled(plots.trajectories_p(runs, caption="Paper Fig. 2"), tmp_path / "p.png")
    ax, errors = figure.axes
    for run in runs:
        check_xy_panel(ax, run, names=("P",), note=False)
        if run.physics is not None:  # one panel for all: a stopped run adds no line
            check_error_panel(errors, run, names=("P",))
    (legend_box,) = figure.legends
    legend = [text.get_text() for text in legend_box.get_texts()]
    assert any("stopped" in label for label in legend)  # the run without physics says so


def test_wheel_figures_draw_p_and_both_wheels_per_case(runs, tmp_path):
    figure = settled(plots.wheel_trajectories(runs, caption="Paper Fig. 4"), tmp_path / "w.png")
    assert len(figure.axes) == 2 * len(runs)  # an x-y panel and its error panel per case
    for k, run in enumerate(runs):
        ax, errors = figure.axes[2 * k : 2 * k + 2]
        check_xy_panel(ax, run)
        check_error_panel(errors, run)
        assert str(classify(run.v_left, run.v_right)) in ax.get_title()


def test_time_responses_draw_x_and_y_of_every_point(runs, tmp_path):
    figure = settled(plots.time_responses(runs, caption="Paper Fig. 5"), tmp_path / "t.png")
    assert len(figure.axes) == 3 * len(runs)  # x-t, y-t and the error panel per case
    for k, run in enumerate(runs):
        for axis in (0, 1):
            check_time_panel(figure.axes[3 * k + axis], run, axis)
        check_error_panel(figure.axes[3 * k + 2], run)


def test_case_responses_draw_the_path_and_both_time_responses(runs, tmp_path):
    figure = settled(plots.case_responses(runs, caption="Paper Fig. 8"), tmp_path / "c.png")
    assert len(figure.axes) == 4 * len(runs)  # x-y, its error panel, x-t, y-t per case
    for k, run in enumerate(runs):
        check_xy_panel(figure.axes[4 * k], run)
        check_error_panel(figure.axes[4 * k + 1], run)
        for axis in (0, 1):
            check_time_panel(figure.axes[4 * k + 2 + axis], run, axis)
    assert figure.caption == "Paper Fig. 8"


def test_motion_type_map_marks_cases_and_draws_the_boundaries(tmp_path):
    figure = plots.motion_type_map(
        [(2.0, 1.0, 3), (7.5, -5.0, 6), (10.0, 5.0, 0)], slid=[(2.0, 1.0)], caption="Fig. 14"
    )
    settled(figure, tmp_path / "fig14.png")
    (ax,) = figure.axes
    (legend,) = figure.legends
    labels = [text.get_text() for text in legend.get_texts()]
    assert "simulated: planned type" in labels and "(7.5, -5): measured VI, planned III" in labels
    assert "simulated: stopped, no type" in labels and "simulated: planned type, but slid" in labels
    assert draws(ax, [5.0], [10.0]) and ax.get_xlim()[1] >= 10.0  # the stopped case, in view
    # markers at (V_R, V_L): (2, 1) is III as planned; (7.5, -5) is III, measured VI: a miss
    assert draws(ax, [1.0], [2.0]) and draws(ax, [-5.0], [7.5])
    # The caption's boundaries: V_R = V_L (II forward, VIII back), V_R = -V_L (IV, VI), halt.
    lines = [np.column_stack([line.get_xdata(), line.get_ydata()]) for line in ax.get_lines()]
    for sign_x, sign_y in ((1, 1), (-1, -1), (1, -1), (-1, 1)):  # II, VIII, IV, VI
        on_it = [
            data
            for data in lines
            if len(data) >= 2
            and np.allclose(sign_y * data[:, 1], sign_x * data[:, 0])
            and np.all(sign_x * data[:, 0] >= 0)
            and np.ptp(data[:, 0]) > 0
        ]
        assert on_it, f"no boundary drawn along V_L = {sign_x * sign_y:+d} V_R in that quadrant"
    assert draws(ax, [0.0], [0.0])  # the halt


@pytest.fixture(scope="module")
def bowtie_run(vehicle):
    program = bowtie(half_width=vehicle.geometry.half_width)
    return program, simulate(program, vehicle=vehicle, record_every=25)


def test_path_figure_draws_every_sample_and_the_plan(bowtie_run, tmp_path):
    program, trajectory = bowtie_run
    figure = settled(plots.path_figure(program, trajectory, caption="Fig. 18"), tmp_path / "18.png")
    path, x_t, y_t, errors = figure.axes
    plan = program.sample(0.05)
    # (a): the segments' pieces together hold every sample of P and both wheels
    for measured in (trajectory.pose[:, :2], trajectory.left, trajectory.right):
        assert covers(path, measured)
    for planned in (plan.pose[:, :2], plan.left, plan.right):
        assert draws(path, *planned.T)
    assert draws(path, *program.waypoints()[:, :2].T)
    # Open loop on ramps that stop between segments, P stays within 1 cm of the planned path
    # (measured 3.1 mm; with step commands 0.135 m, the start and stop transients).
    assert distance_to_curve(trajectory.pose[:, :2], plan.pose[:, :2]).max() < 0.01
    # (b): x-t and y-t of P, physics by segment, the kinematics of the commands sent whole
    for ax, axis in ((x_t, 0), (y_t, 1)):
        assert covers(ax, np.column_stack([trajectory.t, trajectory.pose[:, axis]]))
        assert draws(ax, trajectory.t, trajectory.reference[:, axis])
    # (c): the distance of P from the kinematics of the commands sent, in mm
    distance = 1000 * np.linalg.norm(trajectory.pose[:, :2] - trajectory.reference[:, :2], axis=1)
    assert draws(errors, trajectory.t, np.maximum(distance, plots.parts.ERROR_FLOOR_MM))


def test_path_figure_without_physics_draws_the_plan_and_says_why(bowtie_run, tmp_path):
    program, _ = bowtie_run
    figure = settled(
        plots.path_figure(program, None, caption="Fig. 18", error="flipped"), tmp_path / "s.png"
    )
    plan = program.sample(0.05)
    assert draws(figure.axes[0], *plan.pose[:, :2].T)
    assert any("flipped" in text.get_text() for text in figure.axes[0].texts)


def test_a_draft_is_a_screen_png_alone_and_leaves_no_stale_svg(tmp_path):
    # `paper --quick`'s figures: DRAFT_DPI, no SVG; an SVG a full run left beside the PNG goes
    # (else the folder would hold a print SVG that disagrees with its draft PNG).
    figure = small_figure()
    (tmp_path / "x.svg").write_text("<svg/>")
    png = plots.save(figure, tmp_path / "x.png", draft=True)
    with Image.open(png) as image:
        assert round(image.info["dpi"][0]) == figure_parts.DRAFT_DPI != figure_parts.DPI
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


def test_save_into_a_missing_folder_is_a_one_line_error(tmp_path):
    figure = small_figure()
    with pytest.raises(ValueError, match="does not exist"):
        plots.save(figure, tmp_path / "nowhere" / "x.png")


def test_the_closed_form_never_hides_its_physics(runs, bowtie_run):
    # Physics and closed form agree to millimetres in the no-slip regime: a closed form drawn as
    # a line over (or as thin as) its physics leaves one line in view and no reference. Every
    # x-y and time panel, P and both wheels, must draw the closed form as a band under it.
    panels = []
    figure = plots.case_responses(runs[:2], caption="test")
    for k, run in enumerate(runs[:2]):
        xy, _, x_t, y_t = figure.axes[4 * k : 4 * k + 4]
        for planned, measured in (
            (run.plan.pose[:, :2], run.physics.pose[:, :2]),
            (run.plan.left, run.physics.left),
            (run.plan.right, run.physics.right),
        ):
            panels.append((xy, measured, planned))
        for ax, axis in ((x_t, 0), (y_t, 1)):
            for planned, measured in ((run.plan.pose, run.physics.pose),
                                      (run.plan.left, run.physics.left)):  # fmt: skip
                panels.append((ax, np.column_stack([run.physics.t, measured[:, axis]]),
                               np.column_stack([run.plan.t, planned[:, axis]])))  # fmt: skip
    fig2 = plots.trajectories_p(runs[:2], caption="test")
    for run in runs[:2]:
        panels.append((fig2.axes[0], run.physics.pose[:, :2], run.plan.pose[:, :2]))
    program, trajectory = bowtie_run
    path = plots.path_figure(program, trajectory, caption="test").axes[0]
    plan = program.sample(0.05)
    for ax, measured, planned in panels:
        check_closed_form_visible(ax, measured, planned)
    # the path figure: its physics by segment, each piece over the plan's band
    (band,) = [line for line in path.get_lines() if draws_line(line, plan.pose[:, :2])]
    pieces = [line for line in path.get_lines() if line.get_zorder() > band.get_zorder()]
    assert pieces and band.get_linewidth() >= 3 * max(p.get_linewidth() for p in pieces)


def draws_line(line, points):
    data = np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
    return data.shape == points.shape and np.array_equal(data, points)


def test_arrows_follow_the_physics_where_it_reverses(vehicle):
    # Fig. 9(b) once drew its arrows on the plan: forward and clockwise, while the physics'
    # P reversed. Here the plan pivots forward (V_L, V_R) = (0, 2), CCW about the left wheel,
    # and the physics is the reversing (0, -2) run on the same circle, CW: every arrow must sit
    # on the physics and point the way it went.
    forward = Program((Segment(0.0, 2.0, 3.0),), pose0=(0.0, 0.0, np.pi / 2))
    backward = Program((Segment(0.0, -2.0, 3.0),), pose0=(0.0, 0.0, np.pi / 2))
    run = CaseRun(0.0, 2.0, forward.sample(0.05), simulate(backward, vehicle=vehicle))
    physics = [run.physics.pose[:, :2], run.physics.left, run.physics.right]
    for ax in (
        plots.case_responses([run], caption="test").axes[0],
        plots.wheel_trajectories([run], caption="test").axes[0],
        plots.trajectories_p([run], caption="test").axes[0],
    ):
        assert check_arrows_follow(ax, physics) >= 1, ax.get_title()
        starts = [line for line in ax.get_lines() if line.get_marker() == "o"]
        assert any(draws_line(line, run.physics.pose[:1, :2]) for line in starts)
    # and the panel title says what the physics did against the plan
    title = plots.case_responses([run], caption="test").axes[0].get_title()
    assert "plan: Type I" in title and "measured VII" in title, title


def test_fig14_hides_no_case_of_the_full_job():
    # Every case `twowheel-mj paper` marks (not only the quick job's): a legend inside the axes
    # hid the cases at V_R = -5 m/s, and the region labels sat on (V_R, V_L) = (+-5, 0).
    from twowheel_mj.paper.experiments import experiments

    cases = {case for experiment in experiments() for case in experiment.cases}
    # Every case inside the view, V_L = 10 (Fig. 2's fastest turn) too.
    measured = [(vl, vr, int(classify(vl, vr))) for vl, vr in sorted(cases)]
    figure = plots.motion_type_map(measured, caption="Paper Fig. 14")
    assert check_no_text_covers(figure) == 6  # legend, caption, four region labels
    (ax,) = figure.axes
    assert covers(ax, np.array([(vr, vl) for vl, vr, _ in measured]))
    assert check_lines_finite_and_in_view(ax) > 0  # the markers inside the axes


def test_path_figures_show_each_segments_direction_and_the_start(bowtie_run):
    program, trajectory = bowtie_run
    figure = plots.path_figure(program, trajectory, caption="Fig. 18")
    (path,) = xy_panels(figure)
    moving = [s for s in program.segments if s.v_left or s.v_right]
    assert check_direction_and_start(path) == len(moving)  # the spins' on a wheel
    assert check_no_text_covers(figure) == 2  # the legend and the caption


def test_every_kind_of_figure_is_print_ready(runs, bowtie_run, tmp_path):
    # 300 dpi PNG and an SVG beside it, no text under 9 pt, every legend entry drawn: on each
    # drawer, with a stopped run among the cases (its legend and note too).
    program, trajectory = bowtie_run
    figures = {
        "p": plots.trajectories_p(runs, caption="Fig. 2"),
        "wheels": plots.wheel_trajectories(runs, caption="Fig. 4"),
        "time": plots.time_responses(runs, caption="Fig. 5"),
        "case": plots.case_responses(runs, caption="Fig. 8"),
        "map": plots.motion_type_map([(2.0, 1.0, 3), (7.5, -5.0, 6)], caption="Fig. 14"),
        "path": plots.path_figure(program, trajectory, caption="Fig. 18"),
    }
    # `plots.save` is the one writer of every figure (its DPI and SVG): one save checks it; the
    # texts and legends are each drawer's own (a 300 dpi PNG and an SVG cost 2-4 s a figure).
    png = plots.save(figures["p"], tmp_path / "p.png")  # the smallest of them (about 2 s)
    for name, figure in figures.items():
        assert check_print_ready(figure, png if name == "p" else None) > 0, name


def test_the_svg_is_drawn_with_the_pngs_layout_and_the_layout_engine_stays(tmp_path):
    """`save` draws the SVG with the layout the PNG's drawing computed (the axes' corner where a
    PNG alone puts it, in points), and leaves the figure's constrained layout in place for its
    next drawing (planted: the layout computed again for the SVG, its axes then 0.3 pt off; the
    engine left at 'none')."""
    import io
    import re

    from matplotlib.layout_engine import ConstrainedLayoutEngine

    from twowheel_mj.paper import figure_parts

    def made():
        figure = figure_parts.new_figure(4.0, 3.0)
        ax = figure.add_subplot()
        figure_parts.style_axes(ax, xlabel="x (m)", ylabel="y (m)", title="a title")
        ax.plot([0.0, 1.0], [0.0, 100.0])
        figure_parts.caption(figure, "A caption long enough to wrap onto a second line. " * 2)
        return figure, ax

    saved, _ = made()
    figure_parts.save(saved, tmp_path / "f.png")
    assert isinstance(saved.get_layout_engine(), ConstrainedLayoutEngine)
    alone, ax = made()
    alone.savefig(io.BytesIO(), format="png", dpi=figure_parts.DPI)
    box = ax.get_position()  # as a PNG's drawing lays it out
    width, height = alone.get_size_inches() * 72.0  # SVG units: points, y down
    x, y = box.x0 * width, height - box.y0 * height
    svg = (tmp_path / "f.svg").read_text()
    starts = [(float(a), float(b)) for a, b in re.findall(r"M ([\d.]+) ([\d.]+)", svg)]
    assert any(abs(a - x) < 1e-4 and abs(b - y) < 1e-4 for a, b in starts), (x, y)
