"""``twowheel-mj paper --quick`` end to end: the files, the report's measured values against the
physics runs that made them, the figures' data, and the job's failure modes."""

import contextlib
import io
import math
import re
from decimal import Decimal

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
from twowheel_mj.analytic.motion import MotionType, classify
from twowheel_mj.cli import main
from twowheel_mj.paper import figure_parts, job, plots, runs
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.render.renderer import RenderError, open_renderer


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """One quick paper job, with every figure it saved and every run it measured kept aside."""
    try:
        open_renderer(Vehicle.build().model, 32, 32).close()
        videos = True
    except RenderError:
        videos = False
    out = tmp_path_factory.mktemp("paper") / "results"
    figures, cases, paths = {}, [], []
    save, run_case, run_path = plots.save, runs.run_case, runs.run_path

    def keep_figure(figure, path, **options):
        figures[str(path).rsplit("/", 1)[-1]] = figure
        return save(figure, path, **options)

    def keep_case(*args, **kwargs):
        cases.append(run_case(*args, **kwargs))
        return cases[-1]

    def keep_path(*args, **kwargs):
        paths.append(run_path(*args, **kwargs))
        return paths[-1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(plots, "save", keep_figure)
        patch.setattr(job, "run_case", keep_case)
        patch.setattr(job, "run_path", keep_path)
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
        if row["regime"] == "grips" and steady.yaw_rate_analytic != 0:
            ratio = cell(row, "omega measured") / cell(row, "omega analytic")
            assert ratio == pytest.approx(1.0, abs=5e-3), row


def test_fig2_draws_each_physics_run_beside_its_closed_form(paper):
    figure = paper["figures"]["fig02_p_paths.png"]
    ax, _ = figure.axes  # the paths, the error panel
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
    panel = paper["figures"]["fig04_wheels_vl2.png"].axes[4]  # (c): after (a), (b) and theirs
    assert draws(panel, ccw.physics.x, ccw.physics.y)
    xy = ccw.physics.pose[:, :2] - ccw.physics.pose[:, :2].mean(axis=0)
    assert np.sum(xy[:-1, 0] * xy[1:, 1] - xy[1:, 0] * xy[:-1, 1]) > 0
    # Fig. 10: V_L = 0 pivots about the stopped left wheel, |R| = L. The wheel stays within 2 cm
    # of its start and P on a circle of radius L about it (measured 13.8 mm: the soft contact's
    # lateral creep, a_c (timeconst / 2 + dt) of slip under a centripetal load a_c, because
    # MuJoCo's friction rows leave out the contact frame's turning; docs/contact_model.md).
    half_width = Vehicle.build().geometry.half_width
    figure = paper["figures"]["fig10_vl0.png"]
    for k, v_right in enumerate((5.0, -5.0)):
        run = runs[("Fig. 10", 0.0, v_right)]
        assert draws(figure.axes[4 * k], *run.physics.left.T)
        wheel = run.physics.left
        assert np.linalg.norm(wheel - wheel[0], axis=1).max() < 0.02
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
    # A chassis 3 m high tips (limit 4.5 m/s^2) long before it slides: the run stops.
    tall = Vehicle.build(VehicleParams(com_height=3.0))
    result = runs.run_case(tall, 10.0, 5.0, 8.0, experiment="Fig. 2")
    assert result.run.physics is None and "left the ground" in result.run.error
    assert "tipping" in result.run.error and "hopping" not in result.run.error
    assert result.lateral_accel > tall.geometry.lateral_accel_limit


def test_fig2s_fastest_turn_slides_and_is_measured():
    # 10.4 m/s^2 against the 7.43 the wheels hold: it slides, on its wheels, to the end. The
    # former soft contact hopped its wheels 2 cm off the floor and the run was stopped.
    vehicle = Vehicle.build()
    result = runs.run_case(vehicle, 10.0, 5.0, 8.0, experiment="Fig. 2")
    assert result.run.error == "" and result.run.physics.sliding.any()
    assert result.run.physics.lift.max() < 0.002  # measured 0.0 mm: no hop


@pytest.mark.parametrize("make", ["file", "under_file"])
def test_bad_out_is_one_line_exit_2(tmp_path, capsys, make):
    blocker = tmp_path / "taken"
    blocker.write_text("x")
    out = blocker if make == "file" else blocker / "sub"
    assert main(["paper", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and err.count("\n") == 1 and "Traceback" not in err


def test_no_text_box_or_legend_covers_a_label_or_a_data_point(paper):
    # Every figure of the job: captions, legends, region labels, notes. A legend inside Fig. 14's
    # axes hid the simulated cases at V_R = -5 m/s; region labels sat on (V_R, V_L) = (+-5, 0);
    # a fixed 6% caption reserve ran over Fig. 2's "x (m)".
    checked = {name: check_no_text_covers(figure) for name, figure in paper["figures"].items()}
    assert len(checked) == 8 and all(checked.values()), checked


def test_every_xy_panel_shows_the_direction_and_the_start(paper):
    # The paper is about clockwise against counterclockwise: Fig. 10(a) and (b) are the same
    # circles run opposite ways, told apart only by their arrows.
    panels = {name: xy_panels(figure) for name, figure in paper["figures"].items()}
    # Figs 2, 4, 10, 9, 11, 16, 18 of the quick job
    assert sum(map(len, panels.values())) == 1 + 3 + 2 + 1 + 2 + 1 + 1
    for name, axes in panels.items():
        for ax in axes:
            assert check_direction_and_start(ax) >= 1, name
    # Both paths get one arrow per segment that moves (the bow-tie's spins by a wheel).
    for name, figure in paper["figures"].items():
        if name.startswith(("fig16", "fig18")):
            path = next(p for p in paper["paths"] if p.program.name in name)
            moving = [s for s in path.program.segments if s.v_left or s.v_right]
            assert check_direction_and_start(xy_panels(figure)[0]) == len(moving), name


def near(text, value):
    """Whether the printed number ``text`` is ``value`` to the digits it shows (half a unit of
    its last digit), as `prints` judges a table cell."""
    half_unit = float(Decimal(1).scaleb(Decimal(text).as_tuple().exponent)) / 2
    if "e" not in text.lower() and len(text.lstrip("-").replace(".", "").lstrip("0")) <= 3:
        half_unit = max(half_unit, abs(value) * 5e-3)  # 3 significant digits (.3g)
    return abs(float(text) - value) <= half_unit * (1 + 1e-9)


NUMBER = r"(-?\d+(?:\.\d+)?(?:e-?\d+)?)"


def test_captions_state_what_their_figures_draw(paper):
    # Every number a caption states is computed from the runs it draws: Fig. 11's once said "P
    # stays at the origin" while P moved 17 cm. Each claim is read back from the caption and
    # recomputed here from the drawn data (the physics lines the figure holds, by `draws`).
    half_width = Vehicle.build().geometry.half_width
    checked = 0
    for name, figure in paper["figures"].items():
        caption = figure.caption
        for stated in re.findall(r"(?<![\w_])L = " + NUMBER + " m", caption):
            assert float(stated) == half_width, (name, stated)
            checked += 1
        panels = xy_panels(figure)
        drawn = [
            r
            for r in paper["cases"]
            if any(draws(ax, *r.run.physics.pose[:, :2].T) for ax in panels)
        ]
        for vl, vr, radius, rate in re.findall(
            rf"\({NUMBER}, {NUMBER}\): R = {NUMBER} m, omega = {NUMBER} rad/s", caption
        ):
            assert any((r.run.v_left, r.run.v_right) == (float(vl), float(vr)) for r in drawn)
            assert near(radius, kinematics.turning_radius(float(vl), float(vr), half_width))
            assert near(rate, kinematics.yaw_rate(float(vl), float(vr), half_width))
            checked += 1
        for vl, vr, accel, measured, analytic in re.findall(
            rf"\({NUMBER}, {NUMBER}\) asks {NUMBER} m/s\^2 of the centre of mass and "
            r"(?:slides|leaves the closed form without sliding): "
            rf"omega {NUMBER} rad/s measured against {NUMBER}",
            caption,
        ):
            (result,) = [
                r for r in drawn if (r.run.v_left, r.run.v_right) == (float(vl), float(vr))
            ]
            assert near(accel, result.lateral_accel), name
            assert near(measured, result.steady.yaw_rate_measured), name
            assert near(analytic, result.steady.yaw_rate_analytic), name
            checked += 1
        for stated in re.findall(rf"P stays within {NUMBER} mm of its start", caption):
            assert drawn, name
            drift = max(
                np.linalg.norm(r.run.physics.pose[:, :2] - r.run.physics.pose[0, :2], axis=1).max()
                for r in drawn
            )
            assert near(stated, 1000 * drift), (name, stated, drift)
            checked += 1
        for stated in re.findall(rf"ends {NUMBER} mm from the planned end", caption):
            path = next(p for p in paper["paths"] if p.program.name in name)
            assert draws(panels[0], *path.program.sample(0.05).pose[:, :2].T)
            assert near(stated, 1000 * path.closure), (name, stated)
            checked += 1
    # At least: the two paths' closures, Fig. 11's drift, Fig. 9's R and its slide's two
    # omegas, Fig. 10's and 11's L: 8 claims; a claim the job stops making fails here.
    assert checked >= 8, checked
    assert "P stays within" in paper["figures"]["fig11_spins.png"].caption
    assert (
        "asks 6.17 m/s^2 of the centre of mass and" in paper["figures"]["fig09_vl7.5.png"].caption
    )


def test_report_sets_every_figure_beside_the_papers_description(paper):
    text = (paper["out"] / "report.md").read_text()
    section = text.split("## Beside the paper (Section IV)", 1)[1].split("\n## ", 1)[0]
    lines = {line.split("]", 1)[0][3:]: line for line in section.splitlines() if line[:3] == "- ["}
    assert set(lines) == set(paper["figures"])
    for name, line in lines.items():
        says, rest = line.split(" Paper: ", 1)[1].split(" Ours: ", 1)
        ours, differs = rest.split(" Where they differ: ", 1)
        assert says and ours and differs, name
    # "Ours" is measured: each case of a figure with its measured type, the planned one beside
    # it where sliding changed it, and the closed form's omega where the measured is 5% off.
    for result in paper["cases"]:
        run = result.run
        planned = classify(run.v_left, run.v_right)
        shown = MotionType(result.measured_type).roman
        head = f"({run.v_left:g}, {run.v_right:g}) type {shown}"
        if result.measured_type != planned.value:
            head += f" (planned {planned.roman})"
        owners = [line for line in lines.values() if head in line]
        assert owners, head
        steady = result.steady
        closed_form = steady.yaw_rate_analytic
        off = closed_form != 0 and abs(steady.yaw_rate_measured / closed_form - 1) > runs.SLIDE_REL
        assert off == (f"(closed form {closed_form:.3g})" in owners[0]), head
    sliding = lines["fig09_vl7.5.png"]
    assert "closed form" in sliding.split(" Ours: ")[1].split(" Where")[0]
    for path in paper["paths"]:
        line = next(v for k, v in lines.items() if path.program.name in k)
        assert f"P ends {1000 * path.closure:.2g} mm from the planned end" in line
    # The report stands alone: it links its own figures only, no path up or absolute path.
    outside = re.findall(r"\.\./|(?:^|[\s(`'\"])/[A-Za-z]", text, flags=re.M)
    assert not outside, outside


def test_every_figure_is_print_ready(paper):
    # No text under 9 pt (the panel titles were 7-8 pt), every legend entry drawn
    # ("kinematics (dashed)" was in Figs 5 and 7's legends with no dashed line in them). The
    # quick job writes drafts (100 dpi, no SVG); the full job's 300 dpi PNG and SVG are
    # `plots.save`'s, checked in test_plots.py.
    checked = {name: check_print_ready(figure) for name, figure in paper["figures"].items()}
    assert len(checked) == 8 and all(checked.values()), checked
    for name in paper["figures"]:
        with Image.open(paper["out"] / name) as image:
            assert round(image.info["dpi"][0]) == figure_parts.DRAFT_DPI, name
        assert not (paper["out"] / name).with_suffix(".svg").exists(), name
    assert "drafts (`--quick`" in (paper["out"] / "report.md").read_text()


def test_every_case_panel_shows_its_closed_form_and_arrows_on_its_physics(paper):
    # On the job's own figures: the closed form a band under each physics line (P and both
    # wheels), and the arrows on the physics, which leaves its plan in Fig. 9's (7.5, -5).
    checked = 0
    for result in paper["cases"]:
        run = result.run
        physics = [run.physics.pose[:, :2], run.physics.left, run.physics.right]
        for figure in paper["figures"].values():
            for ax in xy_panels(figure):
                if not draws(ax, *physics[0].T) or len(figure.axes) == 2:
                    continue  # Fig. 2 (two axes) draws P only, its arrows checked below
                for measured, planned in zip(
                    physics, (run.plan.pose[:, :2], run.plan.left, run.plan.right), strict=True
                ):
                    check_closed_form_visible(ax, measured, planned)
                check_arrows_follow(ax, physics)
                checked += 1
    assert checked == 1 + 3 + 2 + 2  # Figs 9 (1 case), 4 (3), 10 (2), 11 (2) of the quick job
    fig2 = paper["figures"]["fig02_p_paths.png"].axes[0]
    runs_2 = [r.run for r in paper["cases"] if r.experiment == "Fig. 2"]
    assert check_arrows_follow(fig2, [r.physics.pose[:, :2] for r in runs_2]) == len(runs_2)


def test_captions_give_the_worst_error_measured(paper):
    # "worst P 46 mm (5, -5)": the largest distance of P from the kinematics of the commands
    # sent, of that case, recomputed here; and each case that left its plan gets its own.
    checked = 0
    by_speeds = {(r.run.v_left, r.run.v_right): r.run for r in paper["cases"]}
    for name, figure in paper["figures"].items():
        caption = figure.caption
        if name.startswith(("fig14", "fig16", "fig18")):
            continue
        assert "Distance from the closed form at the same instant" in caption, name
        for stated, unit, vl, vr in re.findall(
            rf"worst P {NUMBER} (mm|m) \({NUMBER}, {NUMBER}\)", caption
        ) + [(a, u, b, c) for b, c, a, u in re.findall(
            rf"\({NUMBER}, {NUMBER}\) up to {NUMBER} (mm|m) for P", caption)]:  # fmt: skip
            run = by_speeds[(float(vl), float(vr))]
            distance = np.linalg.norm(
                run.physics.pose[:, :2] - run.physics.reference[:, :2], axis=1
            )
            scale = 1000 if unit == "mm" else 1
            assert near(stated, scale * distance.max()), (name, stated, distance.max())
            checked += 1
    assert checked >= 5, checked  # one per case figure of the quick job


def test_gallery_lists_every_figure_and_a_frame_of_each_video(paper, tmp_path):
    from twowheel_mj.paper.gallery import write_gallery

    page = write_gallery(paper["out"], tmp_path)
    text = page.read_text()
    for name in paper["figures"]:
        assert (
            f"(figures/gallery/{name})" in text and (tmp_path / "figures/gallery" / name).is_file()
        )
    videos = sorted(p.name for p in paper["out"].iterdir() if p.suffix == ".mp4")
    assert len(videos) == (2 if paper["videos"] else 0)
    for video in videos:
        still = tmp_path / "figures/gallery" / video.replace(".mp4", "_frame.png")
        assert still.is_file() and f"a frame of {video}" in text
    # the captions come from the report: Fig. 11's states its drift
    assert "P stays within" in text


def test_a_stopped_run_keeps_and_draws_its_physics_up_to_the_stop(monkeypatch):
    # Fig. 2 drew none of the 5.24 s of physics of its stopped V_L = 10 run. A stop on a lifted
    # wheel is rerun without the lift check and cut at the stop; here the first run is made to
    # stop at 1.5 s (the physics itself does not stop this case).
    from twowheel_mj.physics import sim
    from twowheel_mj.physics.faults import SimulationError

    real = sim.simulate

    def stops(program, *args, **kwargs):
        trajectory = real(program, *args, **kwargs)
        if kwargs.get("max_wheel_lift", "default") is not None:
            raise SimulationError("a wheel left the ground (test)", time=1.5, segment=0)
        return trajectory

    monkeypatch.setattr(sim, "simulate", stops)
    vehicle = Vehicle.build()
    result = runs.run_case(vehicle, 0.0, 2.0, 3.0, experiment="Fig. 2")
    run = result.run
    assert "left the ground" in run.error and run.physics is not None
    assert run.physics.t[-1] <= 1.5 < run.physics.t[-1] + 0.02  # up to the stop, 100 Hz
    full = real(runs.Program((runs.Segment(0.0, 2.0, 3.0),), pose0=(0.0, 0.0, runs.HEADING0)),
                vehicle=vehicle, end="at-speed", allow_saturation=True)  # fmt: skip
    np.testing.assert_array_equal(run.physics.pose, full.pose[: len(run.physics.t)])
    np.testing.assert_array_equal(run.plan.pose, full.reference[: len(run.physics.t)])
    figure = plots.trajectories_p([run], caption="Fig. 2")
    assert draws(figure.axes[0], run.physics.x, run.physics.y)
    legend = [text.get_text() for text in figure.legends[0].get_texts()]
    assert "V_L = 0 (stopped)" in legend
    left = runs.departure(run)
    assert left is not None and left.stop == 1.5 and left.drawn_until == run.physics.t[-1]
    assert "drawn up to the stop" in left.text("(0, 2)")


def test_report_explains_or_lists_the_mirror_pairs_that_differ():
    # (7.5, -5) and (-7.5, 5) trace one path in opposite directions; the physics runs them
    # differently (one slides, one saturates its servos or is still on its slowed ramp). The
    # report names the pair, what each measured and what differs, or says the why is open.
    from twowheel_mj.paper import report

    vehicle = Vehicle.build()
    cases = [runs.run_case(vehicle, vl, vr, 3.0, experiment="Fig. 9") for vl, vr in
             ((7.5, -5.0), (-7.5, 5.0))]  # fmt: skip
    assert [len(p) for p in report.mirror_pairs(cases)] == [2]
    text = "\n".join(report._mirror_section(cases, vehicle.params))
    assert "- (7.5, -5), Fig. 9: omega" in text and "- (-7.5, 5), Fig. 9: omega" in text
    assert "What differs between" in text
    assert "never reaches its commanded speeds" in text or "open" in text
