"""``twowheel-mj path``: a program in physics, planned vs measured at every segment end."""

from __future__ import annotations

import argparse

import numpy as np

from twowheel_mj.commands._common import (
    add_motion_options,
    add_vehicle_options,
    check_outputs,
    dumps,
    motion_options,
    note,
    slide_fields,
    slide_line,
    vehicle_params,
)
from twowheel_mj.commands._video import add_video_options, video_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "path", help="run a program (stadium, bowtie, FILE.json) in physics; closure error"
    )
    parser.add_argument("program", help="stadium, bowtie, or a JSON program file")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--csv", metavar="FILE", help="write the trajectory as CSV")
    parser.add_argument(
        "--closed-loop",
        choices=("odometry", "truth"),
        default=None,
        help="end each segment on its planned distance/heading judged from odometry or ground "
        "truth, instead of its duration (default: open loop, as the paper)",
    )
    parser.add_argument(
        "--stop-lead",
        type=float,
        default=0.0,
        help="closed loop with --profile step: end segments this early (s)",
    )
    parser.add_argument(
        "--heading-gain", type=float, default=None, help="closed loop: heading hold k (1/s)"
    )
    add_vehicle_options(parser)
    add_motion_options(parser, transitions=True)
    add_video_options(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from twowheel_mj.analytic.programs import plan_for
    from twowheel_mj.physics import analysis
    from twowheel_mj.physics.sim import plan_run, run_plan
    from twowheel_mj.physics.vehicle import Vehicle

    vehicle = Vehicle.build(vehicle_params(args))
    check_outputs(args, vehicle)
    length = vehicle.geometry.half_width
    program, written_for = plan_for(args.program, half_width=length)  # the vehicle owns L
    if written_for is not None:
        note(
            f"{args.program} is planned for L = {written_for:g} m; its segments were "
            f"re-planned for this vehicle's L = {length:g} m (wheel-speed segments keep their "
            "speeds, so their path changes)"
        )
    timed_out: tuple[bool, ...] = (False,) * len(program.segments)
    motion = motion_options(args, vehicle, program)
    plan = None
    if args.closed_loop is None:  # `simulate`'s two steps, so the profile is built once
        plan = plan_run(program, vehicle, **motion)
        trajectory = run_plan(plan, vehicle)
    else:
        from twowheel_mj.control.closed_loop import simulate_closed_loop

        if args.start != "rest" or args.transition != "stop":
            raise ValueError("--closed-loop runs start at rest and stop between segments")
        if not args.allow_saturation:
            from twowheel_mj.physics.servo import check_holdable

            check_holdable(vehicle.params, program.segments)
        run = simulate_closed_loop(
            program,
            vehicle=vehicle,
            judge=args.closed_loop,
            stop_lead=args.stop_lead,
            heading_gain=args.heading_gain,
            profile=args.profile,
            max_accel=motion["max_accel"],
        )
        trajectory, timed_out = run.trajectory, run.timed_out
    planned, measured = analysis.segment_ends(trajectory, program)
    closure = analysis.closure_error(trajectory, program)
    slide = analysis.slide_of(trajectory)
    cuts = None
    if plan is not None and args.transition == "blend":  # corners cut by design
        cuts = plan.profile.closest_approach(planned[:, :2])
    if args.csv is not None:
        trajectory.to_csv(args.csv)
    video_from_args(args, trajectory, vehicle=vehicle, program=program)
    if args.json:
        print(
            dumps(
                {
                    "segments": [
                        {"planned_end": p, "measured_end": m}
                        for p, m in zip(planned, measured, strict=True)
                    ],
                    "final_pose_planned": planned[-1],
                    "final_pose_measured": measured[-1],
                    "closure_error": closure,
                    "path_length": program.path_length,
                    "timed_out_segments": [i for i, late in enumerate(timed_out) if late],
                    "closed_loop": args.closed_loop,
                    "blend_passes_waypoints_within": cuts,
                    **slide_fields(slide),
                    **motion,
                }
            )
        )
        return 0
    print(
        f"{program.name or args.program}: {len(program.segments)} segments, "
        f"{program.duration:.2f} s, path {program.path_length:.3f} m"
    )
    print(
        f"{'#':>2} {'type':<5} {'planned end (x, y, theta)':>30} {'measured end':>30} "
        f"{'error m':>8}"
    )
    for i, (segment, p, m) in enumerate(zip(program.segments, planned, measured, strict=True)):
        error = float(np.linalg.norm(m[:2] - p[:2]))
        print(
            f"{i:>2} {segment.motion_type.roman:<5} ({p[0]:8.3f}, {p[1]:8.3f}, {p[2]:7.3f})"
            f"   ({m[0]:8.3f}, {m[1]:8.3f}, {m[2]:7.3f}) {error:8.4f}"
        )
    ends = np.linalg.norm(measured[:, :2] - planned[:, :2], axis=1)
    share = (
        f" = {100 * closure / program.path_length:.3f}% of the path"
        if program.path_length > 0
        else " (the program does not travel)"
    )
    print(f"closure error {closure:.4f} m{share}; worst segment end {ends.max():.4f} m")
    if cuts is not None:
        worst = int(np.argmax(cuts))
        print(
            f"blend: the blended command passes every waypoint within {cuts.max():.4f} m "
            f"(segment {worst}'s end); a blend into a spin cuts its corner by design "
            "(docs/motion_profiles.md)"
        )
    late = [i for i, flag in enumerate(timed_out) if flag]
    if late:
        print(f"segments {late} ended on their timeout, not on their condition")
    if slide is not None:
        print(slide_line(slide, measured=False))
    return 0
