"""Offscreen rendering (Mesa EGL in CI): frames, trails, videos on disk, and clear failures."""

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from twowheel_mj import render
from twowheel_mj.cli import main
from twowheel_mj.motion import MotionType
from twowheel_mj.programs import stadium
from twowheel_mj.segments import Program, Segment
from twowheel_mj.sim import simulate
from twowheel_mj.vehicle import Vehicle

SMALL = render.VideoOptions(width=160, height=96, fps=10, speed=4.0, camera="top")


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle.build()


@pytest.fixture(scope="module")
def gl(vehicle):
    """Skip the module's GL tests only if no OpenGL backend opens at all."""
    try:
        render.open_renderer(vehicle.model, 32, 32).close()
    except render.RenderError as error:
        pytest.skip(f"no OpenGL backend loads here: {error}")


@pytest.fixture(scope="module")
def drive(vehicle):
    """2 s of a CCW turn (V_L = 1, V_R = 2) from the origin, and its program."""
    program = Program((Segment(1.0, 2.0, 2.0),), half_width=vehicle.geometry.half_width)
    return program, simulate(program, vehicle=vehicle, profile="step")  # timing as planned


def _backend_in_a_fresh_process(**env):
    """MUJOCO_GL as a new interpreter sees it after importing the renderer (and then mujoco)."""
    code = (
        "import os, sys; import twowheel_mj.render as r; import mujoco; "
        "print(os.environ.get('MUJOCO_GL', ''), r.gl_backend())"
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
    with render.VideoRenderer(trajectory, vehicle, program=program, options=plain) as renderer:
        with_vehicle = renderer.frame(0.0).astype(float)
    # The same view with the vehicle moved 100 m away: the empty scene.
    far = dataclasses.replace(trajectory, pose=trajectory.pose + np.array([100.0, 0.0, 0.0]))
    with render.VideoRenderer(far, vehicle, options=plain) as renderer:
        empty = renderer.frame(0.0).astype(float)
    assert with_vehicle.shape == (96, 160, 3)
    assert with_vehicle.std() > 5.0  # not a blank frame
    changed = np.abs(with_vehicle - empty).sum(axis=2) > 30
    assert 0.005 < changed.mean() < 0.5  # the chassis covers part of the top view, not all


def test_trails_and_overlay_change_the_picture(gl, vehicle, drive):
    program, trajectory = drive
    bare = dataclasses.replace(SMALL, trails=False, overlay=False)
    with render.VideoRenderer(trajectory, vehicle, program=program, options=bare) as renderer:
        plain = renderer.frame(2.0).astype(float)
    with render.VideoRenderer(trajectory, vehicle, program=program, options=SMALL) as renderer:
        drawn = renderer.frame(2.0).astype(float)
        assert renderer.sample_index(2.0) == len(trajectory) - 1
    assert np.abs(drawn - plain).sum(axis=2).astype(bool).mean() > 0.01


def test_overlay_names_the_motion_type_as_motion_does(gl, vehicle):
    program = Program((Segment(1.0, -1.0, 1.0),), half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, record_every=50, profile="step")
    with render.VideoRenderer(trajectory, vehicle, program=program, options=SMALL) as renderer:
        lines = renderer.overlay_lines(len(trajectory) - 1)
    assert lines[1] == f"segment 1/1: {MotionType.VI}"  # Type VI (clockwise self-spin)
    assert lines[2] == "V_L = +1.00 m/s   V_R = -1.00 m/s"


def test_video_reads_back_with_the_expected_frame_count(gl, vehicle, drive, tmp_path):
    program, trajectory = drive
    # 2 s at 10 fps, 4x: frames every 0.4 s; the last sample holds the state at 1.998 s (sensors
    # precede integration), so the frames are t = 0, 0.4, ..., 1.6: 5 of them.
    expected = len(SMALL.frame_times(float(trajectory.t[-1])))
    info = render.render_video(
        trajectory, tmp_path / "turn.mp4", vehicle=vehicle, program=program, options=SMALL
    )
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(info.path))
    assert info.frames == expected == frames == 5
    # read back as a notebook user would (mediapy.read_video cannot with ffmpeg >= 7)
    video = render.read_video(info.path)
    assert video.shape == (5, SMALL.height, SMALL.width, 3) and video.dtype == np.uint8
    assert video.std() > 10  # frames, not a blank
    gif = render.render_video(trajectory, tmp_path / "turn.gif", vehicle=vehicle, options=SMALL)
    assert gif.path.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["turn.gif", "turn.mp4"]


def test_interrupted_render_leaves_no_file(gl, vehicle, drive, tmp_path):
    program, trajectory = drive

    def interrupt(done, total, elapsed):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render.render_video(
            trajectory, tmp_path / "cut.mp4", vehicle=vehicle, options=SMALL, progress=interrupt
        )
    assert list(tmp_path.iterdir()) == []


def test_path_frames_count_the_segments(gl, vehicle):
    program = stadium(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, record_every=25, profile="step")
    with render.VideoRenderer(trajectory, vehicle, program=program, options=SMALL) as renderer:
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
        render.VideoOptions(**kwargs)


def test_frame_beyond_the_framebuffer_names_width(vehicle):
    with pytest.raises(ValueError, match="width 2000 px exceeds the offscreen framebuffer's 1920"):
        render.open_renderer(vehicle.model, 2000, 100)
    with pytest.raises(ValueError, match="height 1200 px exceeds"):
        render.open_renderer(vehicle.model, 100, 1200)


def test_bad_video_path(tmp_path):
    with pytest.raises(ValueError, match="must end in .mp4 or .gif"):
        render.check_video_path(tmp_path / "x.avi")
    with pytest.raises(ValueError, match="does not exist"):
        render.check_video_path(tmp_path / "nowhere" / "x.mp4")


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
