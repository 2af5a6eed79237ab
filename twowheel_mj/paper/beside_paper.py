"""Each figure of `twowheel-mj paper` beside the paper's own description of it (Section IV).

For every figure: what the paper's text says it shows (in our words), what ours shows (computed
from the runs it draws: the measured motion type, yaw rate, radius, how far P strayed, the path
closure), and where the two differ and why. The readings of the paper that the differences rest
on are items of ``docs/paper_notes.md``, cited as ``paper_notes.md #N``. `twowheel_mj.paper.report`
writes these lines into ``report.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from twowheel_mj.analytic.motion import MotionType, classify

if TYPE_CHECKING:
    from twowheel_mj.paper.runs import CaseResult, PathResult

__all__ = ["PAPER_SAYS", "beside_the_paper", "cases_shown", "path_shown"]

PAPER_SAYS: dict[str, tuple[str, str]] = {
    "fig02": (
        "P for V_R = 5 m/s and several V_L: a clockwise circle when V_R < V_L, a "
        "counterclockwise one when V_R > V_L, a straight line when they are equal, and the "
        "larger |V_R - V_L|, the faster it turns (eq. 15).",
        "The text names neither the V_L values, the duration nor the start heading; we take "
        "the seven V_L of the figure's legend, the duration in the caption, and heading pi/2 "
        "as from Fig. 3 on. The "
        "paper's runs are kinematics only (paper_notes.md #5): a case that asks more lateral "
        "acceleration than our vehicle's friction gives leaves the closed form or stops (a "
        "lifted wheel), which no figure of the paper can show.",
    ),
    "fig03": (
        "V_L = 0: P stands still when V_R = 0, and 'spins' counterclockwise or clockwise for "
        "V_R > 0 or < 0.",
        "Ours pivots about the stopped left wheel: P circles it at radius L, a turn (types I "
        "and VII), not a spin; a spin needs V_R = -V_L (paper_notes.md #2). The halt agrees.",
    ),
    "fig04": (
        "V_L = 2 m/s: straight at V_R = 2; V_R > V_L turns clockwise and V_R < V_L "
        "counterclockwise; V_R < 0 turns on a radius below L; V_R = -V_L spins clockwise.",
        "Ours turns counterclockwise for V_R > V_L, as Lemma 1, eq. (15) and the paper's own "
        "Fig. 2 text say: the Case 2 sentence has the two directions swapped (paper_notes.md "
        "#1). The radius below L for V_R < 0 and the clockwise spin agree.",
    ),
    "fig05": (
        "X-t and Y-t of both wheels and P at V_L = 2 m/s, V_R = -2, -1, 0.",
        "Same quantities; ours start from rest on an acceleration ramp that keeps the "
        "wheel-speed ratio, so each curve lies on the closed form's path but the physics runs "
        "a few ms behind the command (servo lag and contact creep; the final errors are in "
        "the table above). The paper starts at full speed.",
    ),
    "fig06": (
        "V_L = -2 m/s: the trajectories are opposite to those of Fig. 4.",
        "Ours are Fig. 4 mirrored, with the turn directions of Lemma 1 (paper_notes.md #1).",
    ),
    "fig07": (
        "X-t and Y-t at V_L = -2 m/s, V_R = 0, 1, 2: opposite to Fig. 5.",
        "As Fig. 5: from rest on a ramp, a few ms behind the command.",
    ),
    "fig08": (
        "Summary item (i), |V_R| < -V_L: a counterclockwise circle in the right half plane, at "
        "V_L = -7.5 and V_R = +-5 m/s.",
        "In the closed form both circles lie in the right half plane and run counterclockwise. "
        "The closed form knows no friction: a case whose centripetal acceleration passes the "
        "inner wheel's grip slides in physics, and its measured omega and R (ours) leave the "
        "closed form, which the paper's kinematics cannot show.",
    ),
    "fig09": (
        "Summary item (ii), |V_R| < V_L: a clockwise circle in the right half plane, at "
        "V_L = 7.5 and V_R = +-5 m/s.",
        "As Fig. 8: where a case slides, its measured omega and R leave the closed form, and "
        "where sliding changes the measured motion type, ours names the planned one beside it "
        "(and Fig. 14 marks it with a cross).",
    ),
    "fig10": (
        "Items (iii), (iv): V_R > |V_L| turns counterclockwise, -V_R > |V_L| clockwise, both in "
        "the left half plane, at V_L = 0, V_R = +-5 m/s.",
        "Agrees: P circles the stopped left wheel at (-L, 0), counterclockwise forward and "
        "clockwise reversing (the arrows tell them apart). 'Turn left backward' is read as "
        "centre on the left while reversing (paper_notes.md, Table 1).",
    ),
    "fig11": (
        "Items (v), (vi): V_R = -V_L spins counterclockwise (V_R > 0) or clockwise at the origin.",
        "Agrees; in physics P is not exactly still (the number above), the contact's creep "
        "and the centre of mass behind the axle.",
    ),
    "fig12": (
        "Items (vii), (viii): V_R = V_L moves straight along +y (forward) or -y (backward).",
        "Agrees; from rest on a ramp, as Fig. 5.",
    ),
    "fig14": (
        "The motion type (Table 1) over the (V_R, V_L) plane.",
        "The text gives only the figure's title. Ours draws Table 1's regions as the "
        "classifier computes them, the boundaries V_R = V_L and V_R = -V_L as lines and the "
        "halt as a point (exact speeds on them are rare), and marks every simulated case by "
        "the type its physics showed: a cross where sliding changed it.",
    ),
    "fig16": (
        "Example 1: two semicircles joined by straights, from (0, 0) at heading 0, in five "
        "segments by colour; P solid, right wheel dash-dot, left dashed; P follows the "
        "specified path of Fig. 15.",
        "Steps (v), (vi) are read as 'forwards to (0, 0)' and 'halts at (0, 0)', since "
        "(-5, 0) as printed would make step (v) empty (paper_notes.md #3); the halt is our "
        "sixth segment. The physics stops at each segment's end (ramps), so it takes longer "
        "than the plan; P closes the loop within the closure stated.",
    ),
    "fig18": (
        "Example 2: a bow-tie '8' with sharp corners from self-spins, from heading pi/4, nine "
        "segments by colour besides the halt; P follows the path of Fig. 17.",
        "Step (v) runs through the origin to (-5, 5), not to (-5, -5) as printed "
        "(paper_notes.md #4). Spins move no P, so their direction is shown by an arrow on the "
        "left wheel's circle. Timing and closure as Fig. 16.",
    ),
}
"""Per figure (file-name stem): what Section IV says it shows, and where ours differs and why."""


def _turn(rate: float) -> str:
    if abs(rate) < 1e-3:  # rad/s: a straight run's measured omega
        return "no turn"
    return "CCW" if rate > 0 else "CW"


def _mm(metres: float) -> str:
    return "0.01 mm" if metres < 1e-5 else f"{1000 * metres:.2g} mm"


def cases_shown(results: Sequence[CaseResult]) -> str:
    """What a case figure shows, from its runs: per case the measured type (and the planned one
    where they differ), omega with its direction and R, or why there is none."""
    parts = []
    for result in results:
        run, steady = result.run, result.steady
        head = f"({run.v_left:g}, {run.v_right:g})"
        planned = classify(run.v_left, run.v_right)
        if run.error:
            parts.append(f"{head} stopped: {run.error}")
            continue
        if steady is None:  # a halt: how far P crept
            parts.append(f"{head} halts, P within {_mm(result.drift)}")
            continue
        measured = MotionType(result.measured_type) if result.measured_type else None
        kind = "?" if measured is None else measured.roman
        if measured is not planned:
            kind += f" (planned {planned.roman})"
        radius = steady.radius_measured
        shape = "" if not math.isfinite(radius) else f", R {radius:.3g} m"
        if planned in (MotionType.IV, MotionType.VI):
            shape = f", P within {_mm(result.drift)}"
        rate, closed_form = steady.yaw_rate_measured, steady.yaw_rate_analytic
        off = result.slides
        rate_text = "0" if abs(rate) < 1e-6 else f"{rate:.3g}"  # a straight run's 1e-12
        parts.append(
            f"{head} type {kind}, omega {rate_text} rad/s {_turn(rate)}"
            + (f" (closed form {closed_form:.3g})" if off else "")
            + shape
        )
    return "; ".join(parts) + "."


def path_shown(path: PathResult) -> str:
    """What a path figure shows, from its run: segments, durations, closure."""
    program = path.program
    if path.error:
        return f"{len(program.segments)} segments planned; the physics stopped: {path.error}."
    trajectory = path.trajectory
    return (
        f"{len(program.segments)} segments over {float(trajectory.t[-1]):.1f} s of physics "
        f"({program.duration:.1f} s planned); P ends {1000 * path.closure:.2g} mm from the "
        f"planned end, at most {1000 * path.worst_segment_end:.2g} mm off at a segment end."
    )


def beside_the_paper(name: str, ours: str) -> str:
    """The report's line for figure file ``name``: the paper's description, ours, the
    difference."""
    says, differs = PAPER_SAYS[name.split("_", 1)[0]]
    return f"Paper: {says} Ours: {ours} Where they differ: {differs}"
