"""Offscreen rendering (Mesa EGL in CI): frames, trails, videos on disk, and clear failures."""

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from twowheel_mj.analytic.motion import MotionType
from twowheel_mj.analytic.programs import stadium
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.cli import main
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.render import renderer as renderer_module
from twowheel_mj.render.options import VideoOptions
from twowheel_mj.render.overlay import LEGEND_ENTRIES
from twowheel_mj.render.palette import PALETTE, segment_rgba
from twowheel_mj.render.renderer import RenderError, VideoRenderer, open_renderer
from twowheel_mj.render.video import check_video_path, read_video, render_video

SMALL = VideoOptions(width=160, height=96, fps=10, speed=4.0, camera="top")


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle.build()


@pytest.fixture(scope="module")
def gl(vehicle):
    """Skip the module's GL tests only if no OpenGL backend opens at all."""
    try:
        open_renderer(vehicle.model, 32, 32).close()
    except RenderError as error:
        pytest.skip(f"no OpenGL backend loads here: {error}")


@pytest.fixture(scope="module")
def drive(vehicle):
    """2 s of a CCW turn (V_L = 1, V_R = 2) from the origin, and its program."""
    program = Program((Segment(1.0, 2.0, 2.0),), half_width=vehicle.geometry.half_width)
    return program, simulate(program, vehicle=vehicle, profile="step")  # timing as planned


def _backend_in_a_fresh_process(**env):
    """MUJOCO_GL as a new interpreter sees it after importing the renderer (and then mujoco)."""
    code = (
        "import os, sys; import twowheel_mj.render.renderer; import mujoco; "
        "from twowheel_mj.render.gl import gl_backend; "
        "print(os.environ.get('MUJOCO_GL', ''), gl_backend())"
    )
    clean = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    done = subprocess.run(
        [sys.executable, "-c", code], env={**clean, **env}, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_the_renderer_chooses_a_headless_backend_before_mujoco_loads():
    # conftest sets MUJOCO_GL for this process, so the choice is watched in a fresh one.
    chosen, reported = _backend_in_a_fresh_process()
    assert chosen in ("egl", "osmesa") and reported == chosen


def test_a_backend_the_user_chose_is_kept():
    assert _backend_in_a_fresh_process(MUJOCO_GL="osmesa") == ["osmesa", "osmesa"]


def test_frames_are_not_blank_and_show_the_chassis(gl, vehicle, drive):
    program, trajectory = drive
    plain = dataclasses.replace(SMALL, trails=False, overlay=False)
    with VideoRenderer(trajectory, vehicle, program=program, options=plain) as renderer:
        with_vehicle = renderer.frame(0.0).astype(float)
        camera = renderer.top_position
    # The same view with the vehicle moved 100 m away: the empty scene (the top camera held
    # where it was: it would follow the run).
    far = dataclasses.replace(trajectory, pose=trajectory.pose + np.array([100.0, 0.0, 0.0]))
    with VideoRenderer(far, vehicle, options=plain) as renderer:
        renderer.top_position = camera
        empty = renderer.frame(0.0).astype(float)
    assert with_vehicle.shape == (96, 160, 3)
    assert with_vehicle.std() > 5.0  # not a blank frame
    changed = np.abs(with_vehicle - empty).sum(axis=2) > 30
    assert 0.005 < changed.mean() < 0.5  # the chassis covers part of the top view, not all


def test_trails_and_overlay_change_the_picture(gl, vehicle, drive):
    program, trajectory = drive
    bare = dataclasses.replace(SMALL, trails=False, overlay=False)
    with VideoRenderer(trajectory, vehicle, program=program, options=bare) as renderer:
        plain = renderer.frame(2.0).astype(float)
    with VideoRenderer(trajectory, vehicle, program=program, options=SMALL) as renderer:
        drawn = renderer.frame(2.0).astype(float)
        assert renderer.sample_index(2.0) == len(trajectory) - 1
    assert np.abs(drawn - plain).sum(axis=2).astype(bool).mean() > 0.01


def test_overlay_names_the_motion_type_as_motion_does(gl, vehicle):
    program = Program((Segment(1.0, -1.0, 1.0),), half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, record_every=50, profile="step")
    with VideoRenderer(trajectory, vehicle, program=program, options=SMALL) as renderer:
        lines = renderer.overlay_lines(len(trajectory) - 1)
    assert lines[1] == f"segment 1/1: {MotionType.VI}"  # Type VI (clockwise self-spin)
    assert lines[2] == "V_L = +1.00 m/s   V_R = -1.00 m/s"


def test_video_reads_back_with_the_expected_frame_count(gl, vehicle, drive, tmp_path):
    program, trajectory = drive
    # 2 s at 10 fps, 4x: frames every 0.4 s; the last sample holds the state at 1.998 s (sensors
    # precede integration), so the frames are t = 0, 0.4, ..., 1.6: 5 of them.
    expected = len(SMALL.frame_times(float(trajectory.t[-1])))
    info = render_video(
        trajectory, tmp_path / "turn.mp4", vehicle=vehicle, program=program, options=SMALL
    )
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(info.path))
    assert info.frames == expected == frames == 5
    # read back as a notebook user would (mediapy.read_video cannot with ffmpeg >= 7)
    video = read_video(info.path)
    assert video.shape == (5, SMALL.height, SMALL.width, 3) and video.dtype == np.uint8
    assert video.std() > 10  # frames, not a blank
    gif = render_video(trajectory, tmp_path / "turn.gif", vehicle=vehicle, options=SMALL)
    assert gif.path.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["turn.gif", "turn.mp4"]


def test_interrupted_render_leaves_no_file(gl, vehicle, drive, tmp_path):
    program, trajectory = drive

    def interrupt(done, total, elapsed):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_video(
            trajectory, tmp_path / "cut.mp4", vehicle=vehicle, options=SMALL, progress=interrupt
        )
    assert list(tmp_path.iterdir()) == []


def test_a_signal_while_ffmpeg_starts_leaves_no_ffmpeg_and_no_file(
    gl, vehicle, drive, tmp_path, monkeypatch
):
    # The Ctrl-C (or SIGTERM) lands right after mediapy started ffmpeg, inside its writer's
    # __enter__, which cleans up after an Exception only. Planted: the signals not held there;
    # ffmpeg was left running, to write the temporary again once its input closed (a SIGTERM
    # test of test_bad_input.py found its .part.mp4 in one CI run of five).
    import signal
    import time

    import mediapy

    program, trajectory = drive
    started = []
    spawn = mediapy._run_ffmpeg

    def spawn_then_interrupt(*args, **kwargs):
        started.append(spawn(*args, **kwargs))
        signal.raise_signal(signal.SIGINT)  # a Ctrl-C, before mediapy's writer keeps ffmpeg
        return started[-1]

    monkeypatch.setattr(mediapy, "_run_ffmpeg", spawn_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        render_video(trajectory, tmp_path / "cut.mp4", vehicle=vehicle, options=SMALL)
    (process,) = started
    assert process.poll() is not None  # reaped, not left running
    time.sleep(0.2)  # (a running ffmpeg would have written by now: its input is closed)
    assert list(tmp_path.iterdir()) == []


def test_path_frames_count_the_segments(gl, vehicle):
    program = stadium(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, record_every=25, profile="step")
    with VideoRenderer(trajectory, vehicle, program=program, options=SMALL) as renderer:
        assert renderer.frame(30.0).shape == (96, 160, 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 161}, "width must be an even number of pixels, got 161"),
        ({"height": 0}, "height must be an integer >= 16 px, got 0"),
        ({"fps": 0}, r"fps must be a finite number in \[1, 240\] frames/s"),
        ({"speed": float("nan")}, "speed must be"),
        ({"camera": "side"}, "camera must be one of 'track', 'top'"),
        ({"duration": -1.0}, "duration must be"),
    ],
)
def test_bad_options_name_the_option(kwargs, match):
    with pytest.raises(ValueError, match=match):
        VideoOptions(**kwargs)


def test_frame_beyond_the_framebuffer_names_width(vehicle):
    with pytest.raises(ValueError, match="width 2000 px exceeds the offscreen framebuffer's 1920"):
        open_renderer(vehicle.model, 2000, 100)
    with pytest.raises(ValueError, match="height 1200 px exceeds"):
        open_renderer(vehicle.model, 100, 1200)


def test_bad_video_path(tmp_path):
    with pytest.raises(ValueError, match="must end in .mp4 or .gif"):
        check_video_path(tmp_path / "x.avi")
    with pytest.raises(ValueError, match="does not exist"):
        check_video_path(tmp_path / "nowhere" / "x.mp4")


def test_drive_video_from_the_command_line(gl, tmp_path, capsys):
    video = tmp_path / "drive.mp4"
    argv = ["drive", "--vl", "1", "--vr", "2", "--duration", "1", "--video", str(video)]
    assert main([*argv, "--width", "160", "--height", "96", "--fps", "10"]) == 0
    assert video.stat().st_size > 0
    assert "video " in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--video", "x.avi"], "must end in .mp4 or .gif"),
        (["--video", "x.mp4", "--width", "4000"], "width 4000 px exceeds"),
        (["--video", "x.mp4", "--width", "33"], "width must be an even"),
    ],
)
def test_bad_video_options_exit_2_in_one_line(extra, match, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["drive", "--vl", "1", "--vr", "1", "--duration", "0.5", *extra]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(Path(tmp_path).iterdir()) == []


@pytest.fixture(scope="module")
def small_square():
    """A 2 m square (four straights, three quarter spins) on the indoor robot (L = 8 cm): the
    run a fixed 26 m top view showed as a speck."""
    robot = Vehicle.build(VehicleParams.indoor())
    length = robot.geometry.half_width
    turn = Segment.spin(angle_deg=-90, wheel_speed=0.2, half_width=length)
    legs = [Segment.straight(2.0, speed=0.2)]
    for _ in range(3):
        legs += [turn, Segment.straight(2.0, speed=0.2)]
    program = Program(tuple(legs), half_width=length)
    return robot, program, simulate(program, vehicle=robot, record_every=25)


FRAMED = VideoOptions(width=320, height=180, fps=10, speed=4.0, camera="top")


@pytest.fixture(scope="module")
def square_frames(gl, small_square):
    """The square's last frame bare (no trails, no overlay), with trails only, and with
    everything; and the renderer that drew the last (closed: its layout methods still answer)."""
    robot, program, trajectory = small_square
    end = float(trajectory.t[-1])
    frames = []
    for trails, overlay in ((False, False), (True, False), (True, True)):
        options = dataclasses.replace(FRAMED, trails=trails, overlay=overlay)
        with VideoRenderer(trajectory, robot, program=program, options=options) as renderer:
            frames.append(renderer.frame(end).astype(int))
    return renderer, *frames


def test_top_view_frames_the_run_and_its_scale_bar_is_true(small_square, square_frames):
    robot, program, trajectory = small_square
    renderer, bare, trails, drawn = square_frames
    changed = np.abs(trails - bare).sum(axis=2) > 40
    rows, columns = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    extent_px = np.array([np.ptp(columns), np.ptp(rows)]) + 1
    # The run fills the frame: its trails span most of the limiting side (measured 0.80 of the
    # height); the fixed 26 m view gave them 18 px of 180 (the camera not moved: planted).
    assert extent_px[1] > 0.6 * FRAMED.height, extent_px
    # The floor's scale, measured: the run's extent in metres (P and both wheels) over its
    # trails' extent in pixels, less the wheel trails' 2 px width (measured 0.01586 and
    # 0.01578 m/px across and up; the renderer's own figure is 0.01579).
    extent_m = np.ptp(
        np.concatenate([trajectory.pose[:, :2], trajectory.left, trajectory.right]), axis=0
    )
    true_scale = extent_m / (extent_px - 2)
    # Square pixels, top down: measured 0.5% apart; 2% is the trails' 2 px ends and a pixel of
    # rounding each way on the ~150 px extents.
    assert true_scale[0] == pytest.approx(true_scale[1], rel=0.02)
    true_scale = float(np.mean(true_scale))
    # The scale bar: a white bar, bottom left, as long as its label says on that scale.
    left, top, right, bottom = renderer.overlay.scale_bar_box()
    white = np.all(drawn[top:bottom, left:right] >= 250, axis=2)
    runs = [np.diff(np.flatnonzero(np.diff(np.r_[0, row, 0]))).max(initial=0) for row in white]
    bar_px = max(runs[len(runs) // 2 :])  # the bar's rows: the lower half of the box
    assert bar_px == renderer.overlay.scale_bar_pixels()
    # The longest 1, 2 or 5 x 10^k m within 20% of the width, on the scale measured above
    # (0.5 m of the 1.0 m room: the run now spans 2.5 m across).
    room = 0.2 * FRAMED.width * true_scale
    assert renderer.overlay.scale_bar_metres() == pytest.approx(
        max(step * 10.0 ** math.floor(math.log10(room)) for step in (1.0, 2.0, 5.0)
            if step * 10.0 ** math.floor(math.log10(room)) <= room * 1.03)
    )  # fmt: skip
    # 3%: a pixel of the 63 px bar is 1.6%, and the trails' ends as much again.
    assert bar_px * true_scale == pytest.approx(renderer.overlay.scale_bar_metres(), rel=0.03)
    # The track camera's perspective has no one scale: no bar.
    with VideoRenderer(trajectory, robot, options=SMALL_TRACK) as tracking:
        assert tracking.overlay.scale_bar_box() is None and tracking.metres_per_pixel is None


SMALL_TRACK = dataclasses.replace(SMALL, camera="track")


def test_frames_carry_a_legend_of_the_trails_in_their_patterns(square_frames):
    renderer, plain, _, drawn = square_frames
    assert [label for label, _, _ in LEGEND_ENTRIES] == [
        "P", "right wheel", "left wheel", "plan of P"
    ]  # fmt: skip
    left, top, right, bottom = renderer.overlay.legend_box()
    box = drawn[top:bottom, left:right]
    # The box is darkened over the scene and written on: measured 99.9% of its pixels changed.
    assert np.abs(box - plain[top:bottom, left:right]).sum(axis=2).astype(bool).mean() > 0.9
    # Each entry's sample line, in its trail's pattern: P solid, the wheels broken (dashed,
    # dash-dot), the plan dotted and faint. The sample lines are the rows of grey runs left of
    # the text; the ghost's swatch and the segment colours are the rows below them.
    size = renderer.overlay.font_size()
    samples = box[:, 6 : 6 + 3 * size]
    # Lit: brighter than the darkened floor (at most 89 of 255, measured) and than nothing the
    # faint plan line is not (114): 100 splits the gap. A sample line lights 29% (the plan's
    # dots) to 100% of its row, every other row none: 0.2 splits that.
    lit = samples.max(axis=2) > 100
    lines = [row for row in range(len(lit)) if lit[row].mean() > 0.2]
    groups = np.split(np.array(lines), np.flatnonzero(np.diff(lines) > 1) + 1)
    # the four trail entries, then the ghost's swatch (a filled block) and the segment row
    assert len(groups) >= len(LEGEND_ENTRIES) + 1
    middle = [lit[int(np.median(g))] for g in groups[: len(LEGEND_ENTRIES)]]
    breaks = [int(np.sum(np.diff(row.astype(int)) != 0)) for row in middle]
    assert breaks[0] == 0 and breaks[1] > 0 and breaks[2] > 0, breaks
    # the plan's dots break its row more often than any trail's dashes: a pattern no trail has
    assert breaks[3] > max(breaks[1], breaks[2]), breaks
    assert samples[groups[3]].max() < samples[groups[0]].max()  # the plan fainter than P


def test_trails_show_the_figures_segment_colours(gl, vehicle):
    """Lit by the scene, the trails keep the figures' palette (lavender and white trails were
    tab10's purple and grey washed out by the lights)."""
    program = stadium(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, record_every=25)
    options = VideoOptions(width=320, height=180, camera="top", overlay=False, ghost=False)
    end = float(trajectory.t[-1])
    with VideoRenderer(trajectory, vehicle, program=program, options=options) as renderer:
        drawn = renderer.frame(end).astype(int)
    bare = dataclasses.replace(options, trails=False)
    with VideoRenderer(trajectory, vehicle, program=program, options=bare) as renderer:
        plain = renderer.frame(end).astype(int)
    trail_pixels = drawn[np.abs(drawn - plain).sum(axis=2) > 60]
    palette = 255 * np.array(PALETTE[: len(program.segments)])
    nearest = np.abs(trail_pixels[:, None, :] - palette[None]).max(axis=2).min(axis=1)
    # measured a median 19 of 255 from the nearest palette colour (65 with the lights' gain
    # not compensated, LIGHT_GAIN = 1: planted); 30 splits them, and 0.62's 40.
    assert np.median(nearest) < 30, np.median(nearest)


def _floor_point(renderer, row: float, column: float) -> np.ndarray:
    """The floor point (m) under pixel (row, column) of a top view."""
    width, height = renderer.options.view_size()
    scale = renderer.metres_per_pixel
    centre = renderer.top_position[:2]
    return centre + scale * np.array([column - width / 2, height / 2 - row])


def test_the_ghost_is_drawn_at_the_reference_pose(gl, vehicle, drive):
    program, trajectory = drive
    # The closed form moved 2.5 m along +x: the ghost must follow it, not the physics.
    moved = dataclasses.replace(trajectory, reference=trajectory.reference + [2.5, 0.0, 0.0])
    options = VideoOptions(width=320, height=240, camera="top", trails=False, overlay=False)
    t = 1.0
    with VideoRenderer(moved, vehicle, options=options) as renderer:
        with_ghost = renderer.frame(t).astype(int)
        i = renderer.sample_index(t)
        lines = renderer.overlay_lines(i)
        without = dataclasses.replace(options, ghost=False)
        with VideoRenderer(moved, vehicle, options=without) as bare:
            bare.top_position = renderer.top_position  # the same view
            plain = bare.frame(t).astype(int)
        rows, columns = np.nonzero(np.abs(with_ghost - plain).sum(axis=2) > 15)
        assert len(rows) > 100, len(rows)  # measured 2,170 px: the ghost shows
        centre = _floor_point(renderer, rows.mean(), columns.mean())
    ref, pose = moved.reference[i, :2], moved.pose[i, :2]
    # The ghost's pixels centre near its P (its plate reaches 0.625 m further back than its
    # wheels: measured 0.56 m off) and far from the physics' P, 2.5 m away (measured 2.27 m;
    # planted, the ghost drawn at the measured pose: 3.47 m from the reference).
    assert np.linalg.norm(centre - ref) < 0.8, (centre, ref)
    assert np.linalg.norm(centre - pose) > 1.7, (centre, pose)
    assert lines[-1] == f"P from the closed form: {math.dist(ref, pose):.2f} m"


def test_two_views_side_by_side_are_the_single_views(gl, vehicle, drive):
    """``beside``: the left half is the first camera's view and the right half the second's,
    drawn by the one renderer (planted: the first view drawn twice)."""
    program, trajectory = drive
    both = VideoOptions(width=320, height=120, camera="top", beside="chase", overlay=False)
    with VideoRenderer(trajectory, vehicle, program=program, options=both) as renderer:
        pair = renderer.frame(1.0)
    halves = []
    for camera in ("top", "chase"):
        one = dataclasses.replace(both, width=160, camera=camera, beside=None)
        with VideoRenderer(trajectory, vehicle, program=program, options=one) as renderer:
            halves.append(renderer.frame(1.0))
    assert pair.shape == (120, 320, 3)
    # the same pipeline: measured identical pixels; 2 of 255 allows a rounding in the GL stack
    assert np.abs(pair[:, :160].astype(int) - halves[0]).max() <= 2
    assert np.abs(pair[:, 160:].astype(int) - halves[1]).max() <= 2
    assert np.abs(halves[0].astype(int) - halves[1]).mean() > 10  # two different views


def test_the_chase_view_shows_the_chassis_the_wheels_and_the_caster(gl, vehicle, drive,
                                                                    monkeypatch):  # fmt: skip
    """The chase view is close and low: the chassis, the dark tyres and the caster under the
    plate are all in view (planted: the view 40 L away instead of 4 L, a speck)."""
    program, trajectory = drive
    options = VideoOptions(width=320, height=240, camera="chase", trails=False, overlay=False,
                           ghost=False)  # fmt: skip
    with VideoRenderer(trajectory, vehicle, options=options) as renderer:
        shown = renderer.frame(1.0).astype(int)
    monkeypatch.setattr(renderer_module, "_CASTER_RGBA", np.float32([0, 0, 0, 0]))
    with VideoRenderer(trajectory, vehicle, options=options) as renderer:
        hidden = renderer.frame(1.0).astype(int)
    # The caster: what changes when it is not drawn (measured 95 px; 1 from 40 L).
    caster = int((np.abs(shown - hidden).sum(axis=2) > 30).sum())
    assert caster > 20, caster
    # The tyres (0.15 grey, lit: darker than 40) and the blue plate: measured 1.6% and 3.0% of
    # the view (0.007% and 0.03% from 40 L).
    dark = (shown.max(axis=2) < 40).mean()
    blue = ((shown[..., 2] > 150) & (shown[..., 0] < 100)).mean()
    assert dark > 0.004 and blue > 0.008, (dark, blue)


def test_the_legend_keys_each_segment_colour(square_frames, small_square):
    renderer, _, _, drawn = square_frames
    _, program, _ = small_square
    boxes = renderer.overlay.swatch_boxes()
    assert len(boxes) == len(program.segments) == 7
    for k, (left, top, _, _) in enumerate(boxes):
        corner = drawn[top + 1, left + 1]  # off the number written in the middle
        expected = np.round(255 * np.array(segment_rgba(k)[:3]))
        assert np.abs(corner - expected).max() <= 1, (k, corner, expected)


def test_the_floors_reflection_is_drawn_only_when_asked(gl, vehicle, drive):
    """`VideoOptions.reflection` (off by default) draws the floor's mirror image of the vehicle
    below it in the chase view, and changes nothing above the vehicle (planted: the option not
    passed to the scene's flag, the two frames identical; the flag reversed, which the frames
    alone cannot tell: the scene's flag is checked)."""
    _, trajectory = drive
    off = VideoOptions(width=320, height=240, camera="chase", trails=False, overlay=False,
                       ghost=False)  # fmt: skip
    assert off.reflection is False
    import mujoco

    frames = []
    for options in (off, dataclasses.replace(off, reflection=True)):
        with VideoRenderer(trajectory, vehicle, options=options) as renderer:
            flags = renderer._renderer.scene.flags  # the scene the frames are drawn from
            assert flags[mujoco.mjtRndFlag.mjRND_REFLECTION] == options.reflection
            frames.append(renderer.frame(1.0).astype(int))
    plain, mirrored = frames
    rows, _ = np.nonzero(np.abs(mirrored - plain).sum(axis=2) > 15)
    vehicle_rows, _ = np.nonzero((plain[..., 2] > 150) & (plain[..., 0] < 100))  # blue plate
    assert len(rows) > 100, len(rows)  # measured 635 px
    # Image rows grow downwards: the mirror image lies below the plate (measured: its pixels'
    # mean row 175 against the plate's 122, none above the plate's top row 106).
    assert rows.mean() > vehicle_rows.mean(), (rows.mean(), vehicle_rows.mean())
    assert rows.min() >= vehicle_rows.min(), (rows.min(), vehicle_rows.min())


def test_the_reflection_flag_reaches_the_video_options():
    import argparse

    from twowheel_mj.commands._video import add_video_options, video_options

    parser = argparse.ArgumentParser()
    add_video_options(parser)
    assert video_options(parser.parse_args(["--video", "a.mp4"])).reflection is False
    assert video_options(parser.parse_args(["--video", "a.mp4", "--reflection"])).reflection
