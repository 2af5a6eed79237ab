"""Render speed: the project's frame loop against a bare ``Renderer`` loop, and the main job's time.

Measures, in one run on this machine:

- frames/s of `twowheel_mj.render.renderer.VideoRenderer.frame` (pose replay, trails, caster,
  overlay) over the stadium run, against a bare ``Renderer.update_scene`` + ``render`` loop at
  the same size and camera (target ratio >= 0.9). The two loops alternate in rounds and each
  reports its median round, so that a background burst on a 2-core machine does not favour
  either;
- frames/s of `render_video` (the same frames, encoded to mp4 by ffmpeg);
- wall time of ``twowheel-mj paper`` (and ``--quick``) in a subprocess, into a temporary folder.

Usage::

    python benchmarks/render_speed.py              # ~2 min
    python benchmarks/render_speed.py --no-paper   # the render loops only (~30 s)
"""

from __future__ import annotations

import argparse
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


def paper_time(quick: bool) -> float:
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "twowheel_mj", "paper", "--out", folder]
        started = time.perf_counter()
        subprocess.run(
            command + (["--quick"] if quick else []), check=True, capture_output=True, text=True
        )
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-paper", action="store_true", help="skip timing the paper job")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=20, help="frames per round")
    args = parser.parse_args()
    import mujoco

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
    if not args.no_paper:
        quick = paper_time(True)
        full = paper_time(False)
        rows += [
            ("twowheel-mj paper --quick", f"{quick:.1f} s", f"{quick / 180:.2f} of 3 min"),
            ("twowheel-mj paper", f"{full:.1f} s", f"{full / 180:.2f} of 3 min"),
        ]
    width = max(len(r[0]) for r in rows)
    print(f"| {'measurement':<{width}} | {'value':>16} | {'ratio':>14} |")
    print(f"|{'-' * (width + 2)}|{'-' * 18}|{'-' * 16}|")
    for name, value, ratio in rows:
        print(f"| {name:<{width}} | {value:>16} | {ratio:>14} |")


if __name__ == "__main__":
    main()
