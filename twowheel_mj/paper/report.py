"""``report.md``'s text: the tables of the cases and paths, the figures, the paper beside them.

`report_text` writes the constant-speed table (analytic beside measured, per case), the paths'
closure table, the list of figures with their captions and each figure beside the paper's own
description (`twowheel_mj.paper.beside_paper`), from the results of `twowheel_mj.paper.runs`.
"""

from __future__ import annotations

import math
import sys

from twowheel_mj.analytic.motion import MotionType, classify
from twowheel_mj.paper.captions import case_radius, number_text
from twowheel_mj.paper.experiments import MAX_CASE_TIME
from twowheel_mj.paper.runs import MEASURED_TYPE_TOL

__all__ = ["report_text"]


def _regime(accel: float, limit: float) -> str:
    if accel <= 0.5 * limit:
        return "no-slip"
    if accel <= limit:
        return "near limit"
    return "**beyond friction limit**"


def report_text(vehicle, cases, paths, figures, *, quick: bool, elapsed: float) -> str:
    import mujoco

    geometry = vehicle.geometry
    limit = geometry.lateral_accel_limit
    roman = {m.value: m.roman for m in MotionType}
    lines = [
        "# Liaw et al., reproduced in MuJoCo physics" + (" (--quick)" if quick else ""),
        "",
        f"Written by `twowheel-mj paper{' --quick' if quick else ''}` in {elapsed:.1f} s "
        f"(MuJoCo {mujoco.__version__}, Python {sys.version.split()[0]}). Vehicle: the paper's "
        f"L = {geometry.half_width:g} m; wheel radius {geometry.wheel_radius:g} m, "
        f"{geometry.total_mass:g} kg, friction mu = {geometry.friction:g}, caster share "
        f"f_c = {geometry.caster_share:.3f} (docs/contact_model.md). Friction limit "
        f"mu g (1 - f_c) = {limit:.2f} m/s^2; no-slip regime up to half of it.",
        "",
        "Each case runs from P = (0, 0), heading pi/2, for one full turn of P (capped at "
        f"{MAX_CASE_TIME:g} s) or as the figure states. Analytic values: eqs (5)-(7), (15); "
        "measured: the steady window of `analysis.steady_state` (circle fit of P for R, slope "
        "of theta for omega, mean forward speed for V_P). Final pose error: measured minus "
        "the kinematics of the commands sent (`Trajectory.reference`) at the end. Measured "
        "type: Table 1 applied to V = V_P -+ omega L from "
        f"the measured V_P and omega (tolerance {MEASURED_TYPE_TOL} m/s). a: the plan's "
        "centripetal acceleration of the centre of mass, omega^2 sqrt(R^2 + x_cm^2) with "
        f"x_cm = {geometry.com_offset:.3f} m; regime: no-slip below {0.5 * limit:.2f} m/s^2, "
        f"near the limit up to {limit:.2f}, beyond it above. Each run starts from rest on an "
        "acceleration-limited ramp that keeps the wheel-speed ratio "
        "(`twowheel_mj.analytic.profiles`) "
        "and ends while it holds its speeds, so its command time equals the case's duration and "
        "P stays on the closed-form circle; the final errors grow with speed (about 9 ms of "
        "lag behind the command: the servo loop and contact creep, docs/motion_profiles.md). "
        "R, omega and V_P measure the cruise after the ramp. Captions cite the project's "
        "reading of the paper where it contradicts itself as paper_notes.md #N: item N of "
        "docs/paper_notes.md in the twowheel-mj repository.",
        "",
        "## Constant-speed cases (Figs. 2-12)",
        "",
        "| figure | V_L | V_R | type | measured type | R analytic (m) | R measured (m) "
        "| omega analytic (rad/s) | omega measured (rad/s) | V_P analytic (m/s) "
        "| V_P measured (m/s) | final pos err (m) | final heading err (rad) | a (m/s^2) "
        "| regime |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case in cases:
        run = case.run
        planned = classify(run.v_left, run.v_right)
        head = f"| {case.experiment} | {run.v_left:g} | {run.v_right:g} | {planned.roman} "
        if run.error:
            lines.append(
                head + f"| **stopped** | {number_text(case_radius(run, geometry.half_width))} "
                "| - | - | - | - | - | - "
                f"| - | {case.lateral_accel:.2f} | {_regime(case.lateral_accel, limit)}"
                f": {run.error} |"
            )
            continue
        steady, (distance, heading) = case.steady, case.final_error
        got = roman.get(case.measured_type, "?")
        got = got if case.measured_type == planned.value else f"**{got}**"
        if steady is None:  # halt
            cells = ["-", "-", "0", "-", "0", "-"]
        else:
            radius_measured = steady.radius_measured
            if steady.radius_analytic == 0.0 and steady.yaw_rate_measured != 0.0:  # spin
                radius_measured = steady.speed_measured / steady.yaw_rate_measured
            if math.isinf(steady.radius_analytic) and abs(radius_measured) > 1e6:
                radius_measured = math.copysign(math.inf, steady.speed_measured)  # straight
            cells = [
                number_text(steady.radius_analytic),
                number_text(radius_measured),
                number_text(steady.yaw_rate_analytic),
                number_text(steady.yaw_rate_measured),
                number_text(steady.speed_analytic),
                number_text(steady.speed_measured),
            ]
        lines.append(
            head
            + f"| {got} | "
            + " | ".join(cells)
            + f" | {distance:.3g} | {heading:.3g} | {case.lateral_accel:.2f} "
            f"| {_regime(case.lateral_accel, limit)} |"
        )
    lines += [
        "",
        "Spins: R measured is V_P / omega of the measured means (P barely moves, no circle to "
        "fit). Straight runs: R = V_P / omega of the means; |R| > 1e6 m is shown as inf.",
        "",
        "## Paths (Figs. 16, 18)",
        "",
        "| path | segments | duration (s) | path length (m) | closure error (m) "
        "| closure / length | worst segment-end error (m) | video |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for path in paths:
        program = path.program
        video = f"[{path.video.name}]({path.video.name})" if path.video else "-"
        if path.error:
            lines.append(
                f"| {program.name} | {len(program.segments)} | {program.duration:.2f} "
                f"| {program.path_length:.2f} | **stopped**: {path.error} | - | - "
                f"| {video} |"
            )
            continue
        lines.append(
            f"| {program.name} | {len(program.segments)} | {program.duration:.2f} "
            f"| {program.path_length:.2f} | {path.closure:.4f} "
            f"| {100 * path.closure / program.path_length:.3f}% | {path.worst_segment_end:.4f} "
            f"| {video} |"
        )
    lines += ["", "## Figures", ""]
    for name, caption, _ in figures:
        lines.append(f"- [{name}]({name}): {caption}")
    lines += [
        "",
        "## Beside the paper (Section IV)",
        "",
        "Each figure beside what the paper's text says of it: the paper's description in our "
        "words, what ours shows (measured, per case (V_L, V_R) m/s), and where the two differ "
        "and why.",
        "",
    ]
    for name, _, beside in figures:
        lines.append(f"- [{name}]({name}): {beside}")
    lines += [
        "",
        "Videos: the top camera, framed to the whole path; P solid, right wheel dash-dot, "
        "left wheel dashed, coloured by segment; the planned path of P a faint white line; a "
        "legend of the trails (bottom right) and a scale bar in metres (bottom left); overlay: "
        "time, segment, motion type, commanded V_L, V_R.",
        "",
    ]
    return "\n".join(lines)
