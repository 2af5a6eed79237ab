"""``--video FILE`` and the render options, shared by the subcommands that produce a Trajectory.

The options become a `twowheel_mj.render.options.VideoOptions` here, so the renderer itself never
sees an ``argparse.Namespace``.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from twowheel_mj.render.options import CAMERAS, VideoOptions
from twowheel_mj.render.video import VideoInfo, check_video_path, render_video

if TYPE_CHECKING:  # vehicle imports mujoco: not at CLI start
    from twowheel_mj.analytic.segments import Program
    from twowheel_mj.physics.trajectory import Trajectory
    from twowheel_mj.physics.vehicle import Vehicle

__all__ = ["add_video_options", "video_from_args", "video_options"]


def add_video_options(parser: argparse.ArgumentParser) -> None:
    """``--video FILE`` and the render options, for a subcommand that produces a Trajectory."""
    defaults = VideoOptions()
    group = parser.add_argument_group("video")
    group.add_argument("--video", metavar="FILE", help="render the run to FILE (.mp4 or .gif)")
    group.add_argument("--width", type=int, default=defaults.width, help="frame width (px)")
    group.add_argument("--height", type=int, default=defaults.height, help="frame height (px)")
    group.add_argument("--fps", type=float, default=defaults.fps, help="video frames per second")
    group.add_argument(
        "--speed",
        type=float,
        default=defaults.speed,
        help=f"playback speed, simulated s per video s (default {defaults.speed:g}: time-lapse)",
    )
    group.add_argument(
        "--camera",
        choices=CAMERAS,
        default=defaults.camera,
        help="track: follows the vehicle; top: the whole run from above, with a scale bar; "
        f"chase: close and low, chassis, wheels and caster (default {defaults.camera})",
    )
    group.add_argument(
        "--beside",
        choices=CAMERAS,
        default=None,
        help="a second view beside the first, each half the frame's width (e.g. --camera top "
        "--beside chase)",
    )
    group.add_argument(
        "--reflection",
        action="store_true",
        help="draw the floor's mirror image (off by default: about 1.7x the CPU per frame)",
    )
    group.add_argument(
        "--video-duration",
        type=float,
        default=None,
        metavar="S",
        help="render only the first S simulated seconds (default: the whole run)",
    )


def video_options(args: argparse.Namespace) -> VideoOptions | None:
    """The `VideoOptions` that `add_video_options`' arguments describe; None without --video.

    Checks the file name and folder too, so that a command can call this before its run.

    Raises:
      ValueError: bad option values or video path (one line naming it).
    """
    if getattr(args, "video", None) is None:  # --video "" is refused by check_video_path
        return None
    check_video_path(args.video)
    return VideoOptions(
        width=args.width,
        height=args.height,
        fps=args.fps,
        speed=args.speed,
        camera=args.camera,
        beside=getattr(args, "beside", None),
        duration=args.video_duration,
        reflection=getattr(args, "reflection", False),
    )


def video_from_args(
    args: argparse.Namespace,
    trajectory: Trajectory,
    *,
    vehicle: Vehicle,
    program: Program | None = None,
) -> VideoInfo | None:
    """Render ``--video FILE`` for a command's run (progress and a summary line on stderr)."""
    options = video_options(args)
    if options is None:
        return None
    info = render_video(
        trajectory, args.video, vehicle=vehicle, program=program, options=options, progress=True
    )
    print(
        f"video {info.path}: {info.frames} frames at {info.fps:g} fps, {options.speed:g}x, "
        f"{options.width}x{options.height}, {' + '.join(options.views)} "
        f"camera{'s' if options.beside else ''} ({info.seconds:.1f} s)",
        file=sys.stderr,
    )
    return info
