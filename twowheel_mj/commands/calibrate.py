"""``twowheel-mj calibrate``: UMBmark and a least-squares fit on a mis-built vehicle."""

from __future__ import annotations

import argparse

from twowheel_mj.commands._common import add_vehicle_options, dumps, vehicle_params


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

    from twowheel_mj import calibration
    from twowheel_mj.inputs import finite_number
    from twowheel_mj.odometry import OdometryParams
    from twowheel_mj.vehicle import Vehicle

    belief = finite_number("--track-belief", args.track_belief, "", minimum=0.0, strict=True)
    params = dataclasses.replace(
        vehicle_params(args),
        left_wheel_radius_scale=args.left_scale,
        right_wheel_radius_scale=args.right_scale,
    )
    vehicle = Vehicle.build(params)
    g = vehicle.geometry
    believed = OdometryParams.nominal(g.wheel_radius, g.half_width * belief)
    before = calibration.run_umbmark(vehicle, believed, side=args.side)
    correction = calibration.umbmark_correction(
        before.centroid_cw, before.centroid_ccw, side=before.side, half_width=believed.half_width
    )
    after_umbmark = calibration.run_umbmark(
        vehicle, calibration.apply_correction(believed, correction), side=args.side
    )
    fitted = calibration.fit_odometry(before.trajectories, believed)
    after_fit = calibration.run_umbmark(vehicle, fitted, side=args.side)
    planted_e_d = g.right_wheel_radius / g.left_wheel_radius
    planted_e_b = g.half_width / believed.half_width
    multipliers = fitted.ros_multipliers(g.wheel_radius, g.half_width)
    result = {
        "planted": {
            "left_wheel_radius": g.left_wheel_radius,
            "right_wheel_radius": g.right_wheel_radius,
            "half_width": g.half_width,
            "believed_half_width": believed.half_width,
            "e_d": planted_e_d,
            "e_b": planted_e_b,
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
            "after_e_max": after_umbmark.e_max,
        },
        "least_squares": {
            "left_wheel_radius": fitted.left_wheel_radius,
            "right_wheel_radius": fitted.right_wheel_radius,
            "half_width": fitted.half_width,
            **multipliers,
            "after_e_max": after_fit.e_max,
        },
    }
    if args.json:
        print(dumps(result))
        return 0
    print(
        f"vehicle: wheels built r_L = {g.left_wheel_radius:.5f} m, r_R = {g.right_wheel_radius:.5f}"
        f" m (nominal {g.wheel_radius:g}); L = {g.half_width:g} m, believed "
        f"{believed.half_width:.5g} m"
    )
    print(f"UMBmark, {before.side:g} m square, driven by odometry, error = true - odometry:")
    print(
        f"  before: cw centroid ({before.centroid_cw[0]:+.4f}, {before.centroid_cw[1]:+.4f}) m, "
        f"ccw ({before.centroid_ccw[0]:+.4f}, {before.centroid_ccw[1]:+.4f}) m, "
        f"E_max = {before.e_max:.4f} m"
    )
    print(
        f"  alpha = {correction.alpha:+.5f} rad, beta = {correction.beta:+.5f} rad -> "
        f"E_d = {correction.e_d:.5f} (planted {planted_e_d:.5f}), "
        f"E_b = {correction.e_b:.5f} (planted {planted_e_b:.5f})"
    )
    print(f"  after UMBmark correction: E_max = {after_umbmark.e_max:.4f} m")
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
    print(f"  after least-squares fit: E_max = {after_fit.e_max:.4f} m")
    return 0
