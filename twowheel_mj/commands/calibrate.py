"""``twowheel-mj calibrate``: UMBmark and a least-squares fit on a mis-built vehicle."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from twowheel_mj.commands._common import add_vehicle_options, dumps, vehicle_params

if TYPE_CHECKING:  # calibration imports mujoco: not at CLI start
    from twowheel_mj.control.calibration import CalibrationReport


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "calibrate",
        help="UMBmark + least-squares odometry calibration of a vehicle with unequal wheels",
    )
    parser.add_argument(
        "--left-scale", type=float, default=0.995, help="built left radius / nominal (0.995)"
    )
    parser.add_argument(
        "--right-scale", type=float, default=1.005, help="built right radius / nominal (1.005)"
    )
    parser.add_argument(
        "--track-belief",
        type=float,
        default=0.97,
        help="the robot's believed L / true L: a planted wheelbase error (0.97)",
    )
    parser.add_argument("--side", type=float, default=4.0, help="UMBmark square side (m; 4)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_vehicle_options(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from twowheel_mj.control.calibration import calibrate
    from twowheel_mj.physics.vehicle import Vehicle
    from twowheel_mj.utils.inputs import finite_number

    params = dataclasses.replace(
        vehicle_params(args),
        left_wheel_radius_scale=args.left_scale,
        right_wheel_radius_scale=args.right_scale,
    )
    report = calibrate(
        Vehicle.build(params),
        track_belief=finite_number("--track-belief", args.track_belief, "", minimum=0, strict=True),
        side=args.side,
    )
    if args.json:
        print(dumps(_summary(report)))
    else:
        _print(report)
    return 0


def _summary(report: CalibrationReport) -> dict:
    g, before, correction, fitted = report.geometry, report.before, report.correction, report.fitted
    return {
        "planted": {
            "left_wheel_radius": g.left_wheel_radius,
            "right_wheel_radius": g.right_wheel_radius,
            "half_width": g.half_width,
            "believed_half_width": report.believed.half_width,
            "e_d": report.planted_e_d,
            "e_b": report.planted_e_b,
        },
        "umbmark": {
            "before": {
                "centroid_cw": before.centroid_cw,
                "centroid_ccw": before.centroid_ccw,
                "e_max": before.e_max,
            },
            "alpha": correction.alpha,
            "beta": correction.beta,
            "e_d": correction.e_d,
            "e_b": correction.e_b,
            "after_e_max": report.after_umbmark.e_max,
        },
        "least_squares": {
            "left_wheel_radius": fitted.left_wheel_radius,
            "right_wheel_radius": fitted.right_wheel_radius,
            "half_width": fitted.half_width,
            **report.ros_multipliers,
            "after_e_max": report.after_fit.e_max,
        },
    }


def _print(report: CalibrationReport) -> None:
    g, before, correction, fitted = report.geometry, report.before, report.correction, report.fitted
    multipliers = report.ros_multipliers
    print(
        f"vehicle: wheels built r_L = {g.left_wheel_radius:.5f} m, r_R = {g.right_wheel_radius:.5f}"
        f" m (nominal {g.wheel_radius:g}); L = {g.half_width:g} m, believed "
        f"{report.believed.half_width:.5g} m"
    )
    print(f"UMBmark, {before.side:g} m square, driven by odometry, error = true - odometry:")
    print(
        f"  before: cw centroid ({before.centroid_cw[0]:+.4f}, {before.centroid_cw[1]:+.4f}) m, "
        f"ccw ({before.centroid_ccw[0]:+.4f}, {before.centroid_ccw[1]:+.4f}) m, "
        f"E_max = {before.e_max:.4f} m"
    )
    print(
        f"  alpha = {correction.alpha:+.5f} rad, beta = {correction.beta:+.5f} rad -> "
        f"E_d = {correction.e_d:.5f} (planted {report.planted_e_d:.5f}), "
        f"E_b = {correction.e_b:.5f} (planted {report.planted_e_b:.5f})"
    )
    print(f"  after UMBmark correction: E_max = {report.after_umbmark.e_max:.4f} m")
    print("Least squares over the same runs (encoder increments vs true motion):")
    print(
        f"  r_L = {fitted.left_wheel_radius:.5f} m, r_R = {fitted.right_wheel_radius:.5f} m, "
        f"L = {fitted.half_width:.5f} m"
    )
    print(
        "  ROS: wheel_separation_multiplier = "
        f"{multipliers['wheel_separation_multiplier']:.5f}, left_wheel_radius_multiplier = "
        f"{multipliers['left_wheel_radius_multiplier']:.5f}, right_wheel_radius_multiplier = "
        f"{multipliers['right_wheel_radius_multiplier']:.5f}"
    )
    print(f"  after least-squares fit: E_max = {report.after_fit.e_max:.4f} m")
