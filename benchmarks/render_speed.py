"""Render speed: the project's frame loop against a bare ``Renderer`` loop, and the main job's time.

Measures, in one run on this machine:

- frames/s of `twowheel_mj.render.renderer.VideoRenderer.frame` (pose replay, trails, caster,
  overlay) over the stadium run, against a bare ``Renderer.update_scene`` + ``render`` loop at
  the same size, camera and reflection setting (target ratio >= 0.9). The two loops alternate
  in rounds and each reports its median round, so that a background burst on a 2-core machine
  does not favour either;
- frames/s of `render_video` (the same frames, encoded to mp4 by ffmpeg);
- the mp4 encoder's settings: ms per frame and the PSNR of the decoded frames against the
  rendered ones (the frame difference, in dB over the whole frame) for libx264's presets, on
  frames of the paper job's bow-tie video (`twowheel_mj.render.video.H264_PRESET`);
- the paper job against its parts, one after the other in fresh processes: the figures alone
  (``paper --no-video``), each path video alone (`render_video`, one process, the path's run
  made first and not timed), then the whole job (the videos in worker processes beside the
  figures). Target: the job within 1.2x the longest video plus the figures;
- wall time of ``twowheel-mj paper --quick``.

Usage::

    python benchmarks/render_speed.py              # ~4 min on a quiet 2-core machine
    python benchmarks/render_speed.py --no-paper   # the render loops and the encoder (~1 min)
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from twowheel_mj.analytic.programs import stadium
from twowheel_mj.render.gl import gl_backend
from twowheel_mj.render.options import VideoOptions
from twowheel_mj.render.renderer import VideoRenderer  # sets MUJOCO_GL before mujoco is imported
from twowheel_mj.render.video import render_video


def _fps(loop, frames: int) -> float:
    started = time.perf_counter()
    loop()
    return frames / (time.perf_counter() - started)


def render_loops(options: VideoOptions, rounds: int, per_round: int) -> dict[str, float]:
    import mujoco

    from twowheel_mj.physics.sim import simulate
    from twowheel_mj.physics.vehicle import Vehicle

    vehicle = Vehicle.build()
    program = stadium(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle)
    times = np.linspace(0.0, float(trajectory.t[-1]), per_round)
    project_fps, bare_fps = [], []
    with VideoRenderer(trajectory, vehicle, program=program, options=options) as ours:
        bare = mujoco.Renderer(vehicle.model, options.height, options.width)
        # The same scene as ours: the floor's reflection drawn or not as the options say.
        bare.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = bool(options.reflection)
        data = mujoco.MjData(vehicle.model)
        mujoco.mj_forward(vehicle.model, data)
        camera = options.camera
        for _ in range(3):  # warm both GL contexts
            ours.frame(0.0)
            bare.update_scene(data, camera=camera)
            bare.render()

        def project() -> None:
            for t in times:
                ours.frame(float(t))

        def plain() -> None:
            for _ in times:
                bare.update_scene(data, camera=camera)
                bare.render()

        for _ in range(rounds):
            project_fps.append(_fps(project, per_round))
            bare_fps.append(_fps(plain, per_round))
        bare.close()
        lines = len(ours._lines.start) + ours._n_static
    with tempfile.TemporaryDirectory() as folder:
        short = VideoOptions(
            width=options.width,
            height=options.height,
            fps=options.fps,
            speed=options.speed,
            camera=options.camera,
            duration=20.0,
        )
        info = render_video(
            trajectory, Path(folder) / "v.mp4", vehicle=vehicle, program=program, options=short
        )
    return {
        "project": statistics.median(project_fps),
        "bare": statistics.median(bare_fps),
        "video": info.frames / info.seconds,
        "video_frames": info.frames,
        "trail_geoms": lines,
    }


def paper_time(*extra: str) -> float:
    """Wall time (s) of ``twowheel-mj paper EXTRA`` in a fresh process, into a temporary folder."""
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "twowheel_mj", "paper", "--out", folder, *extra]
        started = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, text=True)
        return time.perf_counter() - started


_ONE_VIDEO = """
import sys, tempfile, time
from pathlib import Path
from twowheel_mj.render.video import render_video
from twowheel_mj.analytic.programs import resolve_program
from twowheel_mj.paper.experiments import PATH_VIDEO
from twowheel_mj.paper.runs import run_path
from twowheel_mj.physics.vehicle import Vehicle
vehicle = Vehicle.build()
program = resolve_program(sys.argv[1], half_width=vehicle.geometry.half_width)
trajectory = run_path(vehicle, program).trajectory
with tempfile.TemporaryDirectory() as folder:
    info = render_video(trajectory, Path(folder) / "v.mp4", vehicle=vehicle, program=program,
                        options=PATH_VIDEO)
print(info.frames, info.seconds)
"""


def one_video(name: str) -> tuple[int, float]:
    """Frames and render + encode time (s) of path ``name``'s paper video, alone in a fresh
    process (the run that it films made first, not timed)."""
    done = subprocess.run([sys.executable, "-c", _ONE_VIDEO, name], check=True,
                          capture_output=True, text=True)  # fmt: skip
    frames, seconds = done.stdout.split()[-2:]
    return int(frames), float(seconds)


def encoder_settings(frames: np.ndarray, fps: float) -> list[tuple[str, float, float, int]]:
    """(settings, ms per frame, PSNR dB, KiB) of libx264 on ``frames`` (best of 3 encodings)."""
    import mediapy

    from twowheel_mj.render.video import _ffmpeg_ready, read_video

    _ffmpeg_ready()
    settings = [
        ("medium, qp 20 (mediapy's default up to 640x480)", {"qp": 20}, "medium"),
        ("medium, qp 28 (mediapy's default above 640x480)", {"qp": 28}, "medium"),
        ("veryfast, qp 20", {"qp": 20}, "veryfast"),
        ("ultrafast, crf 18 (render_video's)", {"crf": 18}, "ultrafast"),
    ]
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "v.mp4"
        for label, rate, preset in settings:
            times = []
            for _ in range(3):
                started = time.perf_counter()
                args = {"codec": "h264", "fps": fps, "ffmpeg_args": ["-preset", preset], **rate}
                with mediapy.VideoWriter(path, frames.shape[1:3], **args) as writer:
                    for image in frames:
                        writer.add_image(image)
                times.append(time.perf_counter() - started)
            back = read_video(path).astype(float)
            mse = float(np.mean((back - frames.astype(float)) ** 2))
            psnr = 10 * np.log10(255.0**2 / mse)
            rows.append((label, 1000 * min(times) / len(frames), psnr, path.stat().st_size // 1024))
    return rows


def paper_frames(count: int) -> tuple[np.ndarray, float]:
    """``count`` frames of the paper job's bow-tie video, spread over the run, and its fps."""
    from twowheel_mj.analytic.programs import resolve_program
    from twowheel_mj.paper.experiments import PATH_VIDEO
    from twowheel_mj.paper.runs import run_path
    from twowheel_mj.physics.vehicle import Vehicle

    vehicle = Vehicle.build()
    program = resolve_program("bowtie", half_width=vehicle.geometry.half_width)
    trajectory = run_path(vehicle, program).trajectory
    times = np.linspace(0.0, float(trajectory.t[-1]), count)
    with VideoRenderer(trajectory, vehicle, program=program, options=PATH_VIDEO) as renderer:
        return np.stack([renderer.frame(float(t)) for t in times]), PATH_VIDEO.fps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-paper", action="store_true", help="skip timing the paper job")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=20, help="frames per round")
    parser.add_argument("--encode-frames", type=int, default=40, help="frames for the encoder")
    args = parser.parse_args()
    import mujoco

    load = os.getloadavg()
    options = VideoOptions()
    result = render_loops(options, args.rounds, args.frames)
    print(
        f"MuJoCo {mujoco.__version__}, MUJOCO_GL={gl_backend()}, "
        f"{options.width}x{options.height}, camera {options.camera}, "
        f"{result['trail_geoms']} trail/guide line geoms, median of {args.rounds} rounds x "
        f"{args.frames} frames"
    )
    rows = [
        ("bare update_scene + render", f"{result['bare']:.2f} frames/s", "1.00"),
        (
            "VideoRenderer.frame (replay, trails, overlay)",
            f"{result['project']:.2f} frames/s",
            f"{result['project'] / result['bare']:.2f}",
        ),
        (
            f"render_video to mp4 ({result['video_frames']} frames)",
            f"{result['video']:.2f} frames/s",
            f"{result['video'] / result['bare']:.2f}",
        ),
    ]
    frames, fps = paper_frames(args.encode_frames)
    for label, ms, psnr, kib in encoder_settings(frames, fps):
        rows.append((f"encode {frames.shape[2]}x{frames.shape[1]}: {label}",
                     f"{ms:.1f} ms/frame", f"{psnr:.2f} dB, {kib} KiB"))  # fmt: skip
    if not args.no_paper:
        quick = paper_time("--quick")
        figures = paper_time("--no-video")
        videos = {name: one_video(name) for name in ("stadium", "bowtie")}
        full = paper_time()
        longest = max(seconds for _, seconds in videos.values())
        rows += [("twowheel-mj paper --quick", f"{quick:.1f} s", f"{quick / 60:.2f} of 1 min")]
        rows += [("twowheel-mj paper --no-video (the figures)", f"{figures:.1f} s", "")]
        for name, (count, seconds) in videos.items():
            rows.append((f"{name} video alone ({count} frames)", f"{seconds:.1f} s",
                         f"{count / seconds:.2f} frames/s"))  # fmt: skip
        rows += [
            ("twowheel-mj paper", f"{full:.1f} s", f"{full / 60:.2f} of 1 min"),
            (
                "paper / (longest video + figures)",
                f"{full / (longest + figures):.2f}",
                "target <= 1.2",
            ),  # fmt: skip
        ]
    width = max(len(r[0]) for r in rows)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in load)}; after: "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")  # fmt: skip
    print(f"| {'measurement':<{width}} | {'value':>16} | {'ratio':>20} |")
    print(f"|{'-' * (width + 2)}|{'-' * 18}|{'-' * 22}|")
    for name, value, ratio in rows:
        print(f"| {name:<{width}} | {value:>16} | {ratio:>20} |")


if __name__ == "__main__":
    main()
