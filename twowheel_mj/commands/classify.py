"""``twowheel-mj classify VL VR``: the motion type of two wheel speeds, with R and omega."""

from __future__ import annotations

import argparse

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import DEFAULT_TOL, classified_radius, classify
from twowheel_mj.analytic.segments import PAPER_HALF_WIDTH


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "classify", help="motion type (Table 1) of wheel speeds, with R and omega"
    )
    parser.add_argument("v_left", type=float, metavar="VL", help="left wheel speed V_L (m/s)")
    parser.add_argument("v_right", type=float, metavar="VR", help="right wheel speed V_R (m/s)")
    parser.add_argument(
        "--half-width",
        type=float,
        default=PAPER_HALF_WIDTH,
        metavar="L",
        help=f"L, half the track width (m; default {PAPER_HALF_WIDTH})",
    )
    parser.add_argument(
        "--tol",
        type=float,
        default=DEFAULT_TOL,
        help=f"boundary tolerance (m/s; default {DEFAULT_TOL:g})",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    motion = classify(args.v_left, args.v_right, tol=args.tol)
    radius = classified_radius(args.v_left, args.v_right, args.half_width, tol=args.tol)
    rate = kinematics.yaw_rate(args.v_left, args.v_right, args.half_width)
    speed = kinematics.center_speed(args.v_left, args.v_right)
    print(f"Type {motion.roman}: {motion.description}")
    print(
        f"R = {radius:.6g} m  omega = {rate:.6g} rad/s  V_P = {speed:.6g} m/s  "
        f"(L = {args.half_width:g} m)"
    )
    return 0
