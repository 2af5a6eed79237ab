"""``twowheel-mj program NAME|FILE``: a program's segments and planned waypoints (kinematics)."""

from __future__ import annotations

import argparse

from twowheel_mj.analytic.programs import resolve_program


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "program", help="segments and exact planned waypoints of a program (no physics)"
    )
    parser.add_argument("program", help="stadium, bowtie, or a JSON program file")
    parser.add_argument(
        "--half-width",
        type=float,
        default=None,
        metavar="L",
        help="plan for this L (m; default: the program's own)",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    program = resolve_program(args.program, half_width=args.half_width)
    print(format_program(program))
    return 0


def format_program(program) -> str:
    """A program as a table: per segment its type, speeds, duration and planned end pose."""
    waypoints = program.waypoints()
    lines = [
        f"{program.name or 'program'}: {len(program.segments)} segments, "
        f"{program.duration:.3f} s, path {program.path_length:.3f} m, L = {program.half_width:g} m",
        f"{'#':>2} {'type':<5} {'V_L':>7} {'V_R':>7} {'dur s':>8}   end (x m, y m, theta rad)",
    ]
    for i, (segment, end) in enumerate(zip(program.segments, waypoints[1:], strict=True)):
        lines.append(
            f"{i:>2} {segment.motion_type.roman:<5} {segment.v_left:>7.3f} {segment.v_right:>7.3f}"
            f" {segment.duration:>8.3f}   ({end[0]:8.3f}, {end[1]:8.3f}, {end[2]:8.4f})"
            + (f"  {segment.label}" if segment.label else "")
        )
    return "\n".join(lines)
