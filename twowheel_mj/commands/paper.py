"""``twowheel-mj paper``: the main job. Every experiment of the paper in physics, into one folder.

Writes the figures (PNG), a video of each built-in path and ``report.md`` (physics against the
closed form, per case and per path) into ``--out`` (default ``results/``): a log line per figure
and per video on stdout, and on a terminal a progress line on stderr (figures, each video's
frames, the report). See `twowheel_mj.paper.job`.
"""

from __future__ import annotations

import argparse

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import MotionType, classify
from twowheel_mj.analytic.segments import PAPER_HALF_WIDTH

# One representative (V_L, V_R) per type, m/s, taken from the paper's figures where it has one.
EXAMPLE_SPEEDS = {
    MotionType.I: (0.0, 5.0),  # Fig. 10(a)
    MotionType.II: (5.0, 5.0),  # Fig. 12(a)
    MotionType.III: (7.5, 5.0),  # Fig. 9(a)
    MotionType.IV: (-5.0, 5.0),  # Fig. 11(a)
    MotionType.V: (0.0, 0.0),
    MotionType.VI: (5.0, -5.0),  # Fig. 11(b)
    MotionType.VII: (0.0, -5.0),  # Fig. 10(b)
    MotionType.VIII: (-5.0, -5.0),  # Fig. 12(b)
    MotionType.IX: (-7.5, 5.0),  # Fig. 8(a)
}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "paper", help="reproduce the paper (main job): figures, path videos, report.md"
    )
    parser.add_argument(
        "--out", default="results", metavar="DIR", help="output folder (default: results/)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a reduced set with small videos and draft figures (100 dpi PNG, no SVG; for tests)",
    )
    parser.add_argument("--no-video", action="store_true", help="skip the path videos")
    parser.set_defaults(handler=run)


def type_table(length: float = PAPER_HALF_WIDTH) -> str:
    """The nine motion types (Table 1) with one example each, analytic R and omega."""
    lines = [f"The nine motion types (Table 1), L = {length} m:"]
    for motion, (v_left, v_right) in EXAMPLE_SPEEDS.items():
        if classify(v_left, v_right) is not motion:
            raise AssertionError(f"example speeds of type {motion.roman} classify otherwise")
        radius = kinematics.turning_radius(v_left, v_right, length)
        rate = kinematics.yaw_rate(v_left, v_right, length)
        lines.append(
            f"  {motion.roman:<5} {motion.description:<27} V_L={v_left:5.1f} V_R={v_right:5.1f}"
            f"  R={radius:8.4g} m  omega={rate:7.4f} rad/s"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from twowheel_mj.render.gl import select_gl_backend

    select_gl_backend()  # the videos need MUJOCO_GL chosen before mujoco's first import
    from twowheel_mj.paper.job import run_paper
    from twowheel_mj.utils.outputs import check_output_folder

    check_output_folder(args.out, what="--out")  # a bad --out fails before anything runs
    print(type_table())
    print()
    report = run_paper(args.out, quick=args.quick, videos=not args.no_video)
    print(f"done: open {report}")
    return 0
