"""The figures' captions: their facts computed from the runs each figure draws.

A case figure's caption template (`twowheel_mj.paper.experiments`) names the facts it states as
fields, which `caption_facts` fills from the figure's runs; `path_caption` writes a path figure's
caption from its program and run. A caption cannot say what the physics did not do.
`number_text` and `case_radius` format the numbers the captions and `twowheel_mj.paper.report`
share.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import MotionType

if TYPE_CHECKING:
    from twowheel_mj.analytic.segments import Program
    from twowheel_mj.paper.runs import CaseResult, PathResult
    from twowheel_mj.physics import analysis

__all__ = ["caption_facts", "case_radius", "number_text", "path_caption"]


def _speed_set(values: Sequence[float | str]) -> str:
    """'5' for one value, '{-2, 0, 3}' for several (in the given order, each once)."""
    distinct = [v if isinstance(v, str) else f"{v:g}" for v in dict.fromkeys(values)]
    return distinct[0] if len(distinct) == 1 else "{" + ", ".join(distinct) + "}"


def caption_facts(
    results: Sequence[CaseResult], geometry, durations: Sequence[float]
) -> dict[str, str]:
    """The facts a case figure's caption may state, computed from the runs it draws.

    Keys: ``V_L``, ``V_R`` (the speeds, m/s), ``L`` (m), ``duration`` (the cases' command
    time, ``durations``, s),
    ``kinematics`` (R and omega of the closed form per case), ``drift`` (how far the measured P
    strays from its start, the farthest of the cases), ``slides`` (each case whose measured
    omega is off the closed form by more than `SLIDE_REL`, with both), ``stopped`` (each case
    the physics could not finish, with the acceleration it asked), ``limit_note``.
    """
    half_width, limit = geometry.half_width, geometry.lateral_accel_limit
    runs = [result.run for result in results]
    kinematics_text = "; ".join(
        f"({run.v_left:g}, {run.v_right:g}): "
        f"R = {number_text(case_radius(run, half_width), 2)} m, omega = "
        f"{float(kinematics.yaw_rate(run.v_left, run.v_right, half_width)):.3g} rad/s"
        for run in runs
    )
    drifts = [result.drift for result in results if result.drift is not None]
    slides = []
    for result in results:
        steady, run = result.steady, result.run
        if result.slides:
            slides.append(
                f"({run.v_left:g}, {run.v_right:g}) asks {result.lateral_accel:.2f} m/s^2 of the "
                f"centre of mass and slides: omega {steady.yaw_rate_measured:.3g} rad/s "
                f"measured against {steady.yaw_rate_analytic:.3g}."
            )
    stopped = [
        f"V_L = {r.run.v_left:g} asks {r.lateral_accel:.1f} m/s^2 of the centre of mass, more "
        f"than the friction limit {limit:.1f}: the physics stopped (report.md)."
        for r in results
        if r.run.error
    ]
    return {
        "V_L": _speed_set([run.v_left for run in runs]),
        "V_R": _speed_set([run.v_right for run in runs]),
        "L": f"{half_width:g}",
        "duration": _speed_set(durations),
        "kinematics": kinematics_text,
        "drift": f"{1000 * max(drifts):.2g} mm" if drifts else "- (no physics)",
        "slides": " ".join(slides) or "No case slides (measured omega within 5% of eq. 15).",
        "stopped": " ".join(stopped),
        "limit_note": (
            f"The vehicle's friction limit is mu g (1 - f_c) = {limit:.1f} m/s^2, its no-slip "
            f"regime up to {0.5 * limit:.1f}."
        ),
    }


def _pi_multiple(angle: float) -> str:
    """An angle (rad) as the paper writes it: 'pi/4', '3pi/4', '0' (to the nearest pi/12)."""
    twelfths = round(abs(angle) / (math.pi / 12))
    if twelfths == 0:
        return "0"
    whole = math.gcd(twelfths, 12)
    top, bottom = twelfths // whole, 12 // whole
    text = ("" if top == 1 else str(top)) + "pi" + ("" if bottom == 1 else f"/{bottom}")
    return ("-" if angle < 0 else "") + text


def path_caption(program: Program, result: PathResult, number: str) -> str:
    """The caption of a path figure, its numbers taken from the program and the run drawn."""
    half_width = program.half_width
    moving = [s for s in program.segments if s.motion_type is not MotionType.V]
    turns = [s for s in moving if s.motion_type not in (MotionType.II, MotionType.VIII)]
    straights = [s for s in moving if s.motion_type in (MotionType.II, MotionType.VIII)]
    heading = _pi_multiple(program.pose0[2])
    closure = (
        "the physics stopped"
        if result.error
        else f"the measured P ends {1000 * result.closure:.2g} mm from the planned end"
    )
    straight_speed = _speed_set([s.center_speed() for s in straights])
    if program.name == "stadium":
        (turn_speeds,) = {(s.v_left, s.v_right) for s in turns}
        radius = float(kinematics.turning_radius(*turn_speeds, half_width))
        swept = _speed_set([_pi_multiple(abs(s.yaw_rate(half_width)) * s.duration) for s in turns])
        return (
            f"Paper Fig. {number}: Example 1, {len(turns)} turns of {swept} rad "
            f"(V_L = {turn_speeds[0]:g}, "
            f"V_R = {turn_speeds[1]:g} m/s, R = {radius:.3g} m) joined by straights at "
            f"{straight_speed} m/s, from heading {heading}; {closure}. (a) trajectory by "
            "segment, P solid, right wheel dash-dot, left wheel dashed, kinematics dotted, an "
            "arrow per segment; (b) X-t, Y-t of P. Step (v) read as 'forwards to (0, 0)' and "
            "(vi) 'halts at (0, 0)' (paper_notes.md #3)."
        )
    spins = [s for s in turns if s.motion_type in (MotionType.IV, MotionType.VI)]
    angles = _speed_set([_pi_multiple(abs(s.yaw_rate(half_width)) * s.duration) for s in spins])
    clockwise = sum(s.motion_type is MotionType.VI for s in spins)
    return (
        f"Paper Fig. {number}: Example 2, the bow-tie '8' with {len(spins)} self-spins of "
        f"{angles} rad ({clockwise} clockwise, {len(spins) - clockwise} counterclockwise) "
        f"between straights at {straight_speed} m/s, from heading {heading}; "
        f"{closure}. (a) by segment, an arrow per segment (a spin's on its left wheel); (b) "
        "X-t, Y-t of P. Step (v) runs through the origin to (-5, 5), not to (-5, -5) as printed "
        "(paper_notes.md #4)."
    )


def number_text(value: float | None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:.{digits}g}"


def case_radius(run: analysis.CaseRun, half_width: float) -> float:
    return float(kinematics.turning_radius(run.v_left, run.v_right, half_width))
