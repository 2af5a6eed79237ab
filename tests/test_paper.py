"""``twowheel-mj paper --quick`` end to end: the files, the report's measured values against the
physics runs that made them, the figures' data, and the job's failure modes."""

import contextlib
import io
import math
from decimal import Decimal

import numpy as np
import pytest
from figure_checks import check_lines_finite_and_in_view, covers, distance_to_curve, draws

from twowheel_mj import plots, render, report
from twowheel_mj.cli import main
from twowheel_mj.vehicle import Vehicle


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """One quick paper job, with every figure it saved and every run it measured kept aside."""
    try:
        render.open_renderer(Vehicle.build().model, 32, 32).close()
        videos = True
    except render.RenderError:
        videos = False
    out = tmp_path_factory.mktemp("paper") / "results"
    figures, cases, paths = {}, [], []
    save, run_case, run_path = plots.save, report.run_case, report.run_path

    def keep_figure(figure, path):
        figures[str(path).rsplit("/", 1)[-1]] = figure
        return save(figure, path)

    def keep_case(*args, **kwargs):
        cases.append(run_case(*args, **kwargs))
        return cases[-1]

    def keep_path(*args, **kwargs):
        paths.append(run_path(*args, **kwargs))
        return paths[-1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(plots, "save", keep_figure)
        patch.setattr(report, "run_case", keep_case)
        patch.setattr(report, "run_path", keep_path)
        argv = ["paper", "--quick", "--out", str(out)] + ([] if videos else ["--no-video"])
        with contextlib.redirect_stdout(io.StringIO()) as printed:
            status = main(argv)
    assert status == 0
    assert "Fig. 14" in printed.getvalue() and "report" in printed.getvalue()
    assert figures and cases and paths, "the job no longer goes through plots.save / run_case"
    return {"out": out, "videos": videos, "figures": figures, "cases": cases, "paths": paths}


def test_paper_quick_writes_figures_videos_and_report(paper):
    out = paper["out"]
    names = sorted(p.name for p in out.iterdir())
    for expected in ("fig02_p_paths.png", "fig14_motion_types.png", "fig16_stadium.png",
                     "fig18_bowtie.png", "report.md"):  # fmt: skip
        assert expected in names
    if paper["videos"]:
        assert {"stadium.mp4", "bowtie.mp4"} <= set(names)
    assert not [n for n in names if n.startswith(".")]  # no temporary files left
    text = (out / "report.md").read_text()
    assert "| Fig. 10 | 0 | 5 | I | I | 1.8 |" in text
    assert "closure error" in text and "fig16_stadium.png" in text


def case_rows(text):
    """The constant-speed table of report.md as dicts keyed by its header cells."""
    lines = text.split("## Constant-speed cases", 1)[1].split("\n## ", 1)[0].splitlines()
    header, _, *body = [line for line in lines if line.startswith("|")]

    def cells(line):
        return [cell.strip() for cell in line.strip().strip("|").split("|")]

    return [dict(zip(cells(header), cells(line), strict=True)) for line in body]


def cell(row, starts):
    """The value of the column whose header starts with ``starts`` ('-' reads as nan)."""
    (name,) = [key for key in row if key.startswith(starts)]
    return math.nan if row[name] == "-" else float(row[name])


def prints(row, starts, value):
    """Whether the cell shows ``value`` rounded to the digits it prints (half a unit of its last
    digit): the check that tells a measured value from the analytic one beside it, which in the
    no-slip regime differ by ~3e-4 relative, a few units of the 4th digit."""
    (name,) = [key for key in row if key.startswith(starts)]
    text = row[name]
    if text in ("inf", "-inf") or not math.isfinite(value):
        return float(text) == value
    half_unit = float(Decimal(1).scaleb(Decimal(text).as_tuple().exponent)) / 2
    return abs(float(text) - value) <= half_unit * (1 + 1e-9)


def test_report_rows_are_the_measurements_of_their_own_runs(paper):
    rows = case_rows((paper["out"] / "report.md").read_text())
    runs = {(r.experiment, r.run.v_left, r.run.v_right): r for r in paper["cases"]}
    assert len(rows) == len(runs) >= 8
    for row in rows:
        result = runs[(row["figure"], float(row["V_L"]), float(row["V_R"]))]
        steady = result.steady
        assert result.run.physics is not None and steady is not None, row
        distance, heading = result.final_error
        for column, value in (
            ("omega measured", steady.yaw_rate_measured),
            ("V_P measured", steady.speed_measured),
            ("omega analytic", steady.yaw_rate_analytic),
            ("V_P analytic", steady.speed_analytic),
            ("final pos err", distance),
            ("final heading err", heading),
        ):
            assert prints(row, column, value), (row, column, value)
        if math.isfinite(steady.radius_analytic) and steady.radius_analytic != 0:
            assert prints(row, "R measured", steady.radius_measured), row
        # And the physics itself: in the no-slip regime the measured yaw rate is within test_sim's
        # 0.5% of the closed form (measured worst 0.07%).
        if row["regime"] == "no-slip" and steady.yaw_rate_analytic != 0:
            ratio = cell(row, "omega measured") / cell(row, "omega analytic")
            assert ratio == pytest.approx(1.0, abs=5e-3), row


def test_fig2_draws_each_physics_run_beside_its_closed_form(paper):
    figure = paper["figures"]["fig02_p_paths.png"]
    (ax,) = figure.axes
    assert check_lines_finite_and_in_view(ax) > 0
    fig2 = [r for r in paper["cases"] if r.experiment == "Fig. 2"]
    assert len(fig2) == 3
    for result in fig2:
        run = result.run
        assert draws(ax, run.physics.x, run.physics.y), run.title
        assert draws(ax, run.plan.x, run.plan.y), run.title
        if run.v_left in (0.0, run.v_right):
            # The pivot (its centre, the stopped wheel, cannot move) and the straight run lie on
            # their closed-form curve: measured 0.9 mm, 0. The last 0.05 s are left out: there
            # P may lead the reference's last point (15 mm at 5 m/s: contact creep), past the
            # end of the drawn curve.
            early = run.physics.t <= run.physics.t[-1] - 0.05
            distance = distance_to_curve(run.physics.pose[early][::5, :2], run.plan.pose[:, :2])
            assert distance.max() < 0.01, run.title


def test_fig4_and_fig10_show_what_their_captions_say(paper):
    runs = {(r.experiment, r.run.v_left, r.run.v_right): r.run for r in paper["cases"]}
    # Fig. 4: V_R > V_L turns counterclockwise (Lemma 1): the drawn path of P winds CCW.
    ccw = runs[("Fig. 4", 2.0, 3.0)]
    panel = paper["figures"]["fig04_wheels_vl2.png"].axes[2]
    assert draws(panel, ccw.physics.x, ccw.physics.y)
    xy = ccw.physics.pose[:, :2] - ccw.physics.pose[:, :2].mean(axis=0)
    assert np.sum(xy[:-1, 0] * xy[1:, 1] - xy[1:, 0] * xy[:-1, 1]) > 0
    # Fig. 10: V_L = 0 pivots about the stopped left wheel, |R| = L. The wheel stays within 1 cm
    # of its start and P on a circle of radius L about it (measured: a few mm; the soft
    # contacts let the stopped wheel creep).
    half_width = Vehicle.build().geometry.half_width
    figure = paper["figures"]["fig10_vl0.png"]
    for k, v_right in enumerate((5.0, -5.0)):
        run = runs[("Fig. 10", 0.0, v_right)]
        assert draws(figure.axes[3 * k], *run.physics.left.T)
        wheel = run.physics.left
        assert np.linalg.norm(wheel - wheel[0], axis=1).max() < 0.01
        arm = np.linalg.norm(run.physics.pose[:, :2] - wheel, axis=1)
        np.testing.assert_allclose(arm, half_width, atol=0.01)


def test_fig14_marks_every_case_and_fig18_draws_every_sample(paper):
    (ax,) = paper["figures"]["fig14_motion_types.png"].axes
    marked = [(r.run.v_right, r.run.v_left) for r in paper["cases"] if r.measured_type]
    assert marked and covers(ax, np.array(marked))  # each case at (V_R, V_L)
    bowtie = next(p for p in paper["paths"] if p.program.name == "bowtie")
    path = paper["figures"]["fig18_bowtie.png"].axes[0]
    assert check_lines_finite_and_in_view(path) > 0
    for measured in (
        bowtie.trajectory.pose[:, :2],
        bowtie.trajectory.left,
        bowtie.trajectory.right,
    ):
        assert covers(path, measured)
    assert draws(path, *bowtie.program.sample(0.05).pose[:, :2].T)


def test_a_case_the_physics_cannot_finish_is_reported_not_raised():
    vehicle = Vehicle.build()
    result = report.run_case(vehicle, 10.0, 5.0, 8.0, experiment="Fig. 2")
    assert result.run.physics is None and "left the ground" in result.run.error
    assert result.lateral_accel > vehicle.geometry.lateral_accel_limit


@pytest.mark.parametrize("make", ["file", "under_file"])
def test_bad_out_is_one_line_exit_2(tmp_path, capsys, make):
    blocker = tmp_path / "taken"
    blocker.write_text("x")
    out = blocker if make == "file" else blocker / "sub"
    assert main(["paper", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and err.count("\n") == 1 and "Traceback" not in err


def test_no_caption_covers_an_axis_label(paper):
    # The caption sits under the axes: its box overlaps no x label, tick label or title of any
    # axes (a fixed 6% reserve lets a three-line caption run over Fig. 2's "x (m)").
    for name, figure in paper["figures"].items():
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        caption = figure.texts[-1].get_window_extent(renderer)
        for ax in figure.axes:
            labels = [ax.xaxis.label, ax.title, *ax.get_xticklabels()]
            for label in labels:
                if label.get_text() and label.get_visible():
                    box = label.get_window_extent(renderer)
                    assert not caption.overlaps(box), (name, label.get_text())
