"""``report.md``'s text: the tables of the cases and paths, the figures, the paper beside them.

`report_text` writes the constant-speed table (analytic beside measured, per case), every case
placed against the slide and tip limits of the slip study's model (`captions.slip_limits`), the
mirror cases that behave differently and what was measured of them (`mirror_pairs`), the paths'
closure table, every figure embedded with its caption, and each figure beside the paper's own
description (`twowheel_mj.paper.beside_paper`), from the results of `twowheel_mj.paper.runs`.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from twowheel_mj.analytic.motion import MotionType, classify
from twowheel_mj.paper.captions import (
    SlipLimits,
    case_radius,
    limits_sentence,
    number_text,
    slip_limits,
)
from twowheel_mj.paper.experiments import MAX_CASE_TIME
from twowheel_mj.paper.runs import MEASURED_TYPE_TOL, SLIDE_REL, departure

__all__ = ["measured_regime", "mirror_pairs", "report_text"]


def measured_regime(case) -> str:
    """What the physics of ``case`` (`CaseResult`) did: 'stopped'; 'grips' (on its plan);
    where it left its plan (measured omega or V_P off the closed form by more than
    `SLIDE_REL`, or another type): 'slides' (a wheel slid in the steady window), 'on its ramp'
    (never held its full speeds, `runs.Departure.reached_speed`) or 'off plan, no slide'."""
    if case.run.error:
        return "stopped"
    left = departure(case.run)
    if left is None:
        return "grips"
    if not left.reached_speed:
        return "on its ramp"
    return "slides" if not left.sliding <= 0 else "off plan, no slide"


def _agrees(predicted: str, measured: str) -> str:
    """'yes' when a case grips below the inner wheel's limit or slides (or stops) above it;
    'not judged' for a run measured on its ramp (its speeds never held); else 'no'."""
    if measured == "on its ramp":
        return "not judged"
    slid = measured in ("slides", "stopped")
    return "yes" if (predicted == "grips") == (not slid) else "no"


def _regime_section(cases, limits: SlipLimits) -> list[str]:
    placed = sorted(cases, key=lambda case: case.lateral_accel)
    verdicts = [_agrees(limits.regime(c.lateral_accel), measured_regime(c)) for c in placed]
    judged = [v for v in verdicts if v != "not judged"]
    lines = [
        "## Regimes: every case against the slip study's limits",
        "",
        limits_sentence(limits)
        + " h is the whole vehicle's centre of mass height, L the half track. The inner-wheel "
        "limit is the slide onset: the contact solver shares the lateral force about equally "
        "between the wheels, and the roll moment m a h / L unloads the inner one, so it "
        "saturates first; the slip study measured the paper car letting go between it and "
        "mu g (1 - f_c) (6.91 m/s^2 on a slow ramp, docs/slip_study.md). a is the plan's "
        "centripetal acceleration of the centre of mass; measured: 'slides' where omega or V_P "
        f"is more than {100 * SLIDE_REL:g}% off the closed form or the type differs (as the "
        "figures' panel titles say).",
        "",
        f"{judged.count('yes')} of {len(judged)} judged cases do what the model predicts "
        f"(grip below {limits.inner:.2f} m/s^2, slide above it)"
        + (
            f"; {len(verdicts) - len(judged)} not judged: measured on their ramp, their "
            "commanded speeds never held (the ramp planner slows a ramp whose end would pass "
            "the servo's torque limit)"
            if len(judged) < len(verdicts)
            else ""
        )
        + ".",
        "",
        "| V_L | V_R | figure | a (m/s^2) | a / inner-wheel limit | model | measured | agrees |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case, verdict in zip(placed, verdicts, strict=True):
        run = case.run
        predicted, measured = limits.regime(case.lateral_accel), measured_regime(case)
        verdict = "**no**" if verdict == "no" else verdict
        lines.append(
            f"| {run.v_left:g} | {run.v_right:g} | {case.experiment} "
            f"| {case.lateral_accel:.2f} | {case.lateral_accel / limits.inner:.2f} "
            f"| {predicted} | {measured} | {verdict} |"
        )
    return lines + [""]


def mirror_pairs(cases) -> list[tuple[object, object]]:
    """The pairs of cases (V_L, V_R) and (-V_L, -V_R), the same path run backwards in the closed
    form, whose measured |omega| or |V_P| differ by more than `SLIDE_REL` of the closed form's."""
    by_speeds = {(c.run.v_left, c.run.v_right): c for c in cases if c.steady is not None}
    pairs = []
    for (vl, vr), case in by_speeds.items():
        other = by_speeds.get((-vl, -vr))
        if other is None or (vl, vr) <= (-vl, -vr):
            continue  # each pair once; a halt is its own mirror
        a, b = case.steady, other.steady
        scale_rate = max(abs(a.yaw_rate_analytic), 1e-9)
        scale_speed = max(abs(a.speed_analytic), 1e-9)
        rate_gap = abs(abs(a.yaw_rate_measured) - abs(b.yaw_rate_measured)) / scale_rate
        speed_gap = abs(abs(a.speed_measured) - abs(b.speed_measured)) / scale_speed
        if (a.yaw_rate_analytic and rate_gap > SLIDE_REL) or (
            a.speed_analytic and speed_gap > SLIDE_REL
        ):
            pairs.append((case, other))
    return pairs


def _window(case) -> np.ndarray:
    t = case.run.physics.t
    return (t >= case.steady.window[0]) & (t <= case.steady.window[1])


def _measured(case, params) -> dict:
    """What the steady window of one case of a mirror pair measured, and its ramp."""
    from twowheel_mj.analytic.segments import Segment
    from twowheel_mj.physics import servo

    run = case.run
    physics, window = run.physics, _window(case)
    command = np.array([run.v_left, run.v_right]) / physics.wheel_radius
    full = np.all(np.isclose(physics.ctrl, command, rtol=1e-9, atol=1e-12), axis=1)
    sliding = None if physics.sliding is None else physics.sliding[window].mean(axis=0)
    return {
        "ramp": servo.program_accel(params, [Segment(run.v_left, run.v_right, 1.0)]),
        "at_speed": float(physics.t[full][0]) if full.any() else math.nan,
        "end": float(physics.t[-1]),
        "sliding": sliding,
        "rim": (physics.wheel_speed[window] - physics.ctrl[window]).mean(axis=0)
        * physics.wheel_radius,
        "normal": physics.normal_force[window].mean(axis=0),
        "torques": servo.steady_torques(params, run.v_left, run.v_right),
        "limit": servo.servo_torque_limit(params),
    }


def _mechanism(facts: dict) -> str:
    at_speed = (
        f"at full speed from {facts['at_speed']:.2f} s of {facts['end']:.2f} s"
        if math.isfinite(facts["at_speed"])
        else f"never at full speed in its {facts['end']:.2f} s (measured on its ramp)"
    )
    sliding = facts["sliding"]
    slid = "-" if sliding is None else f"{100 * sliding[0]:.0f}% / {100 * sliding[1]:.0f}%"
    rim, normal = facts["rim"], facts["normal"]
    return (
        f"ramp {facts['ramp']:.2f} m/s^2, commands {at_speed}; wheels sliding (left / right) "
        f"{slid} of the window; rims {rim[0]:+.2f} / {rim[1]:+.2f} m/s off their commands; "
        f"mean normal forces {normal[0]:.0f} / {normal[1]:.0f} / {normal[2]:.0f} N (left / "
        "right / caster)"
    )


def _mirror_section(cases, params) -> list[str]:
    pairs = mirror_pairs(cases)
    lines = [
        "## Mirror cases that behave differently",
        "",
        "(V_L, V_R) and (-V_L, -V_R) trace the same closed-form path in opposite directions, "
        "and a rigid vehicle rolling without slip asks the same wheel torques of both (they "
        "depend on omega^2 and omega V_P, `twowheel_mj.physics.servo.steady_torques`). Pairs "
        f"whose measured |omega| or |V_P| differ by more than {100 * SLIDE_REL:g}% of the "
        "closed form's, with what each one's steady window measured:",
        "",
    ]
    if not pairs:
        return lines + ["None: every mirror pair agrees to that tolerance.", ""]
    for pair in pairs:
        facts = [_measured(one, params) for one in pair]
        names = [f"({one.run.v_left:g}, {one.run.v_right:g})" for one in pair]
        for one, fact in zip(pair, facts, strict=True):
            run, steady = one.run, one.steady
            lines.append(
                f"- ({run.v_left:g}, {run.v_right:g}), {one.experiment}: omega "
                f"{steady.yaw_rate_measured:.3g} rad/s (closed form "
                f"{steady.yaw_rate_analytic:.3g}), V_P {steady.speed_measured:.3g} m/s "
                f"({steady.speed_analytic:.3g}), R {number_text(steady.radius_measured, 3)} m; "
                + _mechanism(fact)
                + "."
            )
        torques, limit = facts[0]["torques"], facts[0]["limit"]
        lines += ["", f"What differs between {names[0]} and {names[1]}:"]
        ramped = [k for k in (0, 1) if not math.isfinite(facts[k]["at_speed"])]
        if ramped:
            lines.append(
                "- " + ", ".join(names[k] for k in ramped) + " never reaches its commanded "
                "speeds: the ramp planner (`servo.program_accel`) lowers a ramp where its torque "
                "adds to the steady torque near the servo limit, which happens in one direction "
                f"only ({facts[0]['ramp']:.2f} against {facts[1]['ramp']:.2f} m/s^2), so the "
                "two are compared in different states."
            )
        slides = [f["sliding"] is not None and f["sliding"].max() > 0.5 for f in facts]
        if slides[0] != slides[1]:
            sliding, gripping = (0, 1) if slides[0] else (1, 0)
            rim = facts[gripping]["rim"]
            lines.append(
                f"- {names[sliding]} slides; {names[gripping]} grips and its rims fall "
                f"{rim[0]:+.2f} / {rim[1]:+.2f} m/s off their commands: its servos saturate "
                f"(the steady torques {torques[0]:.0f} / {torques[1]:.0f} N m against the "
                f"{limit:.0f} N m limit). Both ask the same torques; which of the two ways "
                "each goes follows its direction of travel. Whether the ramp picks it: "
                "`python benchmarks/mirror_ramps.py` runs each with the other's ramp. Why "
                "the direction of travel decides between sliding and saturating is not "
                "derived here: open."
            )
        elif not ramped:
            lines.append(
                "- both slide or both grip; sliding friction opposes the slip velocity, which "
                "the direction of travel reverses, so a sliding run is not time-reversible. "
                "Why they settle apart: open."
            )
    lines.append("")
    return lines


def report_text(vehicle, cases, paths, figures, *, quick: bool, elapsed: float) -> str:
    import mujoco

    geometry = vehicle.geometry
    limits = slip_limits(geometry)
    roman = {m.value: m.roman for m in MotionType}
    lines = [
        "# Liaw et al., reproduced in MuJoCo physics" + (" (--quick)" if quick else ""),
        "",
        f"Written by `twowheel-mj paper{' --quick' if quick else ''}` in {elapsed:.1f} s "
        f"(MuJoCo {mujoco.__version__}, Python {sys.version.split()[0]}). Vehicle: the paper's "
        f"L = {geometry.half_width:g} m; wheel radius {geometry.wheel_radius:g} m, "
        f"{geometry.total_mass:g} kg, friction mu = {geometry.friction:g}, caster share "
        f"f_c = {geometry.caster_share:.3f}, centre of mass h = {geometry.com_height:.3f} m "
        f"high (docs/contact_model.md). " + limits_sentence(limits),
        "",
        "Each case runs from P = (0, 0), heading pi/2, for one full turn of P (capped at "
        f"{MAX_CASE_TIME:g} s) or as the figure states. Analytic values: eqs (5)-(7), (15); "
        "measured: the steady window of `analysis.steady_state` (circle fit of P for R, slope "
        "of theta for omega, mean forward speed for V_P). Final pose error: measured minus "
        "the kinematics of the commands sent (`Trajectory.reference`) at the end. Measured "
        "type: Table 1 applied to V = V_P -+ omega L from "
        f"the measured V_P and omega (tolerance {MEASURED_TYPE_TOL} m/s). a: the plan's "
        "centripetal acceleration of the centre of mass, omega^2 sqrt(R^2 + x_cm^2) with "
        f"x_cm = {geometry.com_offset:.3f} m; regime: where a lies against the slip study's "
        "limits (the section after the table). Each run starts from rest on an "
        "acceleration-limited ramp that keeps the wheel-speed ratio "
        "(`twowheel_mj.analytic.profiles`) "
        "and ends while it holds its speeds, so its command time equals the case's duration and "
        "P stays on the closed-form circle; the final errors grow with the turn's centripetal "
        "acceleration a_c (the contact's lateral creep: a gripping wheel slides outwards at "
        "a_c (timeconst / 2 + dt), docs/contact_model.md). "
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
                f"| - | {case.lateral_accel:.2f} | {limits.regime(case.lateral_accel)}"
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
            f"| {limits.regime(case.lateral_accel)} |"
        )
    lines += [
        "",
        "Spins: R measured is V_P / omega of the measured means (P barely moves, no circle to "
        "fit). Straight runs: R = V_P / omega of the means; |R| > 1e6 m is shown as inf.",
        "",
        *_regime_section(cases, limits),
        *_mirror_section(cases, vehicle.params),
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
    lines += [
        "",
        "## Figures",
        "",
        "Each x-y panel: the physics as a thin line over the closed form as a light band, and "
        "beside it the distance of P and the wheels from the closed form at the same instant "
        "(mm). "
        + (
            "These are drafts (`--quick`: 100 dpi PNGs, no SVG)."
            if quick
            else "Each figure is also written as SVG beside its PNG."
        ),
        "",
    ]
    for name, caption, _ in figures:
        lines += [f"### {name}", "", f"![{name}]({name})", "", caption, ""]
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
