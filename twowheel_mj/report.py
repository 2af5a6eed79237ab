"""The main job: every experiment of the paper's Section IV in physics, as figures, videos, report.

`run_paper` runs the constant-speed cases of Figs 2-12 and the two example paths of Figs 16 and
18 on the MuJoCo vehicle, measures each against the closed form (`twowheel_mj.analysis`), draws
the figures (`twowheel_mj.plots`), renders a video of each path (`twowheel_mj.render`) and writes
``report.md``. Every file is written to a temporary name and renamed, so a failure leaves only
whole files. A case the physics cannot finish (`SimulationError`, e.g. a lifted wheel) is kept
and reported as stopped; it does not stop the job.

Conventions (docs/paper_notes.md): L = 1.8 m; Section IV.A starts every case at P = (0, 0) with
heading pi/2 (the paper states it from Fig 3 on; we use it for Fig 2 too); V_R > V_L turns CCW
(Lemma 1). Captions cite that page's items as ``paper_notes.md #N``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from twowheel_mj import analysis, kinematics, outputs, plots, render
from twowheel_mj.motion import MotionType, classify, classify_array
from twowheel_mj.programs import BUILTIN_PROGRAMS, resolve_program
from twowheel_mj.segments import Program, Segment
from twowheel_mj.trajectory import Trajectory

__all__ = [
    "CaseResult",
    "Experiment",
    "PathResult",
    "experiments",
    "measured_type",
    "run_case",
    "run_paper",
]

HEADING0 = math.pi / 2
"""Initial heading of Section IV.A's cases (rad): the paper's 'initial heading pi/2'."""

MEASURED_TYPE_TOL = 0.05
"""Tolerance (m/s) when classifying the *measured* motion: the equivalent wheel speeds
V = v -+ omega L from the measured V_P and omega; 0.05 m/s is 1% of the paper's 5 m/s, well above
the measured steady errors (< 0.1%) and below the smallest commanded speed difference (1 m/s)."""

MAX_CASE_TIME = 24.0
"""Longest constant-speed case (s): one full turn of P, capped here (slow turns, R up to 16 m)."""

STRAIGHT_TIME = 10.0
"""Duration of straight, halt and Figs 8-12 cases (s)."""

PATH_VIDEO = render.VideoOptions(width=640, height=360, fps=20, speed=4.0, camera="top")
"""Videos of the built-in paths: the whole path in view (top camera), 4x time-lapse."""

QUICK_VIDEO = render.VideoOptions(width=320, height=180, fps=8, speed=12.0, camera="top")


@dataclasses.dataclass(frozen=True)
class Experiment:
    """One figure of the paper: its cases and how it is drawn.

    Attributes:
      name: file stem, e.g. 'fig04_wheels_vl2'.
      figure: the paper's figure, e.g. 'Fig. 4'.
      kind: 'p' (Fig 2), 'wheels' (Figs 3, 4, 6), 'time' (Figs 5, 7), 'case' (Figs 8-12).
      cases: (V_L, V_R) pairs (m/s).
      caption: the caption (paper figure, the docs/paper_notes.md reading, physics remarks).
      duration: seconds per case; None: one full turn capped at `MAX_CASE_TIME`.
    """

    name: str
    figure: str
    kind: str
    cases: tuple[tuple[float, float], ...]
    caption: str
    duration: float | None = None


_LIMIT_NOTE = (
    "The vehicle's friction limit is mu g (1 - f_c) = {limit:.1f} m/s^2 (half of it is the no-slip "
    "regime); cases beyond it slide: that is physics, not a bug. The R = -0.36 m cases need "
    "6.2 m/s^2 at the centre of mass: the wheels slip and the measured R and omega depart from "
    "the closed form (report.md)."
)


def experiments(*, quick: bool = False) -> tuple[Experiment, ...]:
    """The figures of Section IV.A and their cases (a reduced set when ``quick``)."""
    fig2 = (0.0, 2.5, 4.0, 5.0, 6.0, 7.5, 10.0)
    fig4 = (-2.0, -1.0, 0.0, 1.0, 2.0, 3.0)
    if quick:
        return (
            Experiment(
                "fig02_p_paths",
                "Fig. 2",
                "p",
                tuple((vl, 5.0) for vl in (0.0, 2.5, 5.0)),
                "Paper Fig. 2 (reduced, --quick): P for V_R = 5 m/s, L = 1.8 m.",
                6.0,
            ),
            Experiment(
                "fig04_wheels_vl2",
                "Fig. 4",
                "wheels",
                tuple((2.0, vr) for vr in (-2.0, 0.0, 3.0)),
                "Paper Fig. 4 (reduced, --quick): V_L = 2 m/s. V_R > V_L turns CCW "
                "(Lemma 1; paper_notes.md #1).",
            ),
            Experiment(
                "fig10_vl0",
                "Fig. 10",
                "case",
                ((0.0, 5.0), (0.0, -5.0)),
                "Paper Fig. 10: V_L = 0, V_R = +-5 m/s: pivots about the left wheel "
                "(|R| = L, paper_notes.md #2).",
                STRAIGHT_TIME,
            ),
            Experiment(  # one case that slides: its measured values leave the closed form
                "fig09_vl7.5",
                "Figs. 8-9",
                "case",
                ((7.5, -5.0),),
                "Paper Fig. 9 (reduced, --quick): V_L = 7.5, V_R = -5 m/s, R = -0.36 m: the "
                "6.2 m/s^2 it asks of the centre of mass is past the inner wheel's grip, and it "
                "slides.",
                3.0,
            ),
        )
    return (
        Experiment(
            "fig02_p_paths",
            "Fig. 2",
            "p",
            tuple((vl, 5.0) for vl in fig2),
            "Paper Fig. 2: motion of P for V_R = 5 m/s and V_L in {0, 2.5, 4, 5, 6, 7.5, 10} m/s, "
            "L = 1.8 m, 8 s from heading pi/2. V_R > V_L: CCW, V_R < V_L: CW, V_R = V_L: straight "
            "(Lemmas 1-2). V_L = 10 asks more lateral acceleration than friction gives; "
            "report.md says what the physics did. Physics starts from rest on ramps that keep "
            "the wheel-speed ratio, so P is on the closed-form circle from the start; the dotted "
            "kinematics is that of the commands sent.",
            8.0,
        ),
        Experiment(
            "fig03_wheels_vl0",
            "Fig. 3",
            "wheels",
            tuple((0.0, vr) for vr in (-2.0, -1.0, 0.0, 1.0, 2.0)),
            "Paper Fig. 3: wheel trajectories for V_L = 0 and V_R in {-2, -1, 0, 1, 2} m/s, "
            "heading pi/2. V_R != 0 pivots about the stopped left wheel (P on a circle of radius "
            "L), not a spin as the text says (paper_notes.md #2); V_R = 0 halts.",
        ),
        Experiment(
            "fig04_wheels_vl2",
            "Fig. 4",
            "wheels",
            tuple((2.0, vr) for vr in fig4),
            "Paper Fig. 4: V_L = 2 m/s, V_R in {-2, ..., 3} m/s. V_R > V_L turns "
            "counterclockwise (Lemma 1, eq. 15), not clockwise as Section IV.A Case 2 says "
            "(paper_notes.md #1); V_R < 0 gives |R| < L; V_R = -V_L spins clockwise.",
        ),
        Experiment(
            "fig05_time_vl2",
            "Fig. 5",
            "time",
            tuple((2.0, vr) for vr in (-2.0, -1.0, 0.0)),
            "Paper Fig. 5: X-t (a, c, e) and Y-t (b, d, f) of P and both wheels at V_L = 2 m/s, "
            "V_R = -2, -1, 0 m/s, one full turn each.",
        ),
        Experiment(
            "fig06_wheels_vl-2",
            "Fig. 6",
            "wheels",
            tuple((-2.0, vr) for vr in (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0)),
            "Paper Fig. 6: V_L = -2 m/s, V_R in {-3, ..., 2} m/s: the mirror of Fig. 4 "
            "(Lemma 1 directions, paper_notes.md #1).",
        ),
        Experiment(
            "fig07_time_vl-2",
            "Fig. 7",
            "time",
            tuple((-2.0, vr) for vr in (0.0, 1.0, 2.0)),
            "Paper Fig. 7: X-t and Y-t at V_L = -2 m/s, V_R = 0, 1, 2 m/s.",
        ),
        Experiment(
            "fig08_vl-7.5",
            "Fig. 8",
            "case",
            ((-7.5, 5.0), (-7.5, -5.0)),
            "Paper Fig. 8: V_L = -7.5 m/s, V_R = +-5 m/s, summary item (i) |V_R| < -V_L. "
            "R = -0.36 m at omega = 3.47 rad/s and R = -9 m at 0.69 rad/s. "
            "{limit_note}",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig09_vl7.5",
            "Fig. 9",
            "case",
            ((7.5, 5.0), (7.5, -5.0)),
            "Paper Fig. 9: V_L = 7.5 m/s, V_R = +-5 m/s, summary item (ii) |V_R| < V_L. "
            "{limit_note}",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig10_vl0",
            "Fig. 10",
            "case",
            ((0.0, 5.0), (0.0, -5.0)),
            "Paper Fig. 10: V_L = 0, V_R = +-5 m/s, items (iii), (iv): pivots about the stopped "
            "left wheel (|R| = L, paper_notes.md #2); 'turn left backward' read as centre on the "
            "left while reversing (paper_notes.md, Table 1).",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig11_spins",
            "Fig. 11",
            "case",
            ((-5.0, 5.0), (5.0, -5.0)),
            "Paper Fig. 11: self-spins V_R = -V_L = +-5 m/s, items (v), (vi): P stays at the "
            "origin, the wheels circle it at radius L.",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig12_straight",
            "Fig. 12",
            "case",
            ((5.0, 5.0), (-5.0, -5.0)),
            "Paper Fig. 12: straight runs V_R = V_L = +-5 m/s from heading pi/2, items (vii), "
            "(viii): along +y and -y.",
            STRAIGHT_TIME,
        ),
    )


@dataclasses.dataclass(frozen=True)
class CaseResult:
    """A constant-speed case, run and measured.

    Attributes:
      experiment: the figure it belongs to (e.g. 'Fig. 4').
      run: plan, physics (None if stopped) and error text, as the figures take it.
      steady: steady-state measurement (None if stopped or too short).
      final_error: (|P_meas - P_plan| m, theta_meas - theta_plan rad) at the end (None if
        stopped).
      measured_type: motion type number from the measured V_P and omega (0 if unknown).
      lateral_accel: the plan's centripetal acceleration of the centre of mass (m/s^2),
        omega^2 times its distance from the centre of rotation: what wheel friction must give.
    """

    experiment: str
    run: analysis.CaseRun
    steady: analysis.SteadyState | None
    final_error: tuple[float, float] | None
    measured_type: int
    lateral_accel: float


@dataclasses.dataclass(frozen=True)
class PathResult:
    """A built-in path, run and measured.

    Attributes:
      program: the plan.
      trajectory: the physics (None if stopped).
      error: the `SimulationError` text, or "".
      closure: distance of the measured final P from the planned one (m); nan if stopped.
      worst_segment_end: largest position error over the segment ends (m); nan if stopped.
      video: the video file written (None if none).
    """

    program: Program
    trajectory: Trajectory | None
    error: str
    closure: float
    worst_segment_end: float
    video: Path | None = None


def _duration(v_left: float, v_right: float, half_width: float, fixed: float | None) -> float:
    if fixed is not None:
        return fixed
    rate = abs(v_right - v_left) / (2 * half_width)
    if rate == 0:
        return STRAIGHT_TIME
    return min(2 * math.pi / rate, MAX_CASE_TIME)


def measured_type(speed: float, yaw_rate: float, half_width: float) -> int:
    """Motion type of a measured (V_P m/s, omega rad/s): classified through V = v -+ omega L."""
    v_left, v_right = speed - yaw_rate * half_width, speed + yaw_rate * half_width
    return int(classify_array(v_left, v_right, tol=MEASURED_TYPE_TOL))


def run_case(
    vehicle, v_left: float, v_right: float, duration: float, *, experiment: str = ""
) -> CaseResult:
    """Run (V_L, V_R) for ``duration`` s from (0, 0, pi/2) and measure it against the plan.

    A `SimulationError` is caught and kept in the result (``run.error``); other errors raise.
    """
    from twowheel_mj.sim import SimulationError, simulate

    length = vehicle.geometry.half_width
    program = Program(
        (Segment(v_left, v_right, duration),), half_width=length, pose0=(0.0, 0.0, HEADING0)
    )
    plan = program.sample(0.02)
    accel = float(kinematics.com_acceleration(v_left, v_right, length, vehicle.geometry.com_offset))
    try:
        # Ramped from rest, ending while it still holds its speeds, as the paper's runs: the
        # physics is compared with the kinematics of the commands it was sent.
        trajectory = simulate(program, vehicle=vehicle, end="at-speed")
    except SimulationError as error:
        run = analysis.CaseRun(v_left, v_right, plan, None, str(error))
        return CaseResult(experiment, run, None, None, 0, accel)
    run = analysis.CaseRun(v_left, v_right, analysis.reference_trajectory(trajectory), trajectory)
    distance, heading = analysis.reference_errors(trajectory)
    steady = None
    kind = classify(v_left, v_right)
    if kind is not MotionType.V:  # a halt has no rate or radius to measure
        steady = analysis.steady_state(trajectory, v_left, v_right)
        measured = measured_type(steady.speed_measured, steady.yaw_rate_measured, length)
    else:
        drift = float(np.max(distance))
        measured = MotionType.V.value if drift < MEASURED_TYPE_TOL * duration else 0
    return CaseResult(
        experiment, run, steady, (float(distance[-1]), float(heading[-1])), measured, accel
    )


def run_path(vehicle, program: Program) -> PathResult:
    """Run a program and measure closure and segment-end errors (a `SimulationError` is kept)."""
    from twowheel_mj.sim import SimulationError, simulate

    try:
        trajectory = simulate(program, vehicle=vehicle)
    except SimulationError as error:
        return PathResult(program, None, str(error), math.nan, math.nan)
    planned, measured = analysis.segment_ends(trajectory, program)
    worst = float(np.max(np.linalg.norm(measured[:, :2] - planned[:, :2], axis=1)))
    return PathResult(program, trajectory, "", analysis.closure_error(trajectory, program), worst)


# --- the job -------------------------------------------------------------------------------------


def run_paper(
    out: str | Path,
    *,
    quick: bool = False,
    videos: bool = True,
    log: Callable[[str], None] | None = None,
) -> Path:
    """Run every experiment, write the figures, the path videos and ``report.md`` into ``out``.

    Args:
      out: the output folder (created if missing).
      quick: a reduced set (three figures of cases, both paths, small videos) for tests.
      videos: render the path videos.
      log: where progress lines go (default: print to stdout).

    Returns:
      The path of ``report.md``.

    Raises:
      ValueError: ``out`` is not a writable folder (before anything runs); a file cannot be
        written (`twowheel_mj.outputs.OutputError`, e.g. a full disk). A folder this call
        created is removed again if the job fails before writing into it.
      RenderError: no OpenGL context for the videos.
    """
    with outputs.created_folder(out) as folder:
        return _write_paper(folder, quick=quick, videos=videos, log=log)


def _write_paper(
    folder: Path, *, quick: bool, videos: bool, log: Callable[[str], None] | None
) -> Path:
    from twowheel_mj.vehicle import Vehicle

    say = log or (lambda line: print(line, flush=True))
    started = time.perf_counter()
    vehicle = Vehicle.build()
    geometry = vehicle.geometry
    limit = geometry.lateral_accel_limit
    figures: list[tuple[str, str]] = []
    cases: list[CaseResult] = []
    runs: dict[tuple[float, float, float | None], CaseResult] = {}

    for experiment in experiments(quick=quick):
        t0 = time.perf_counter()
        results = []
        for v_left, v_right in experiment.cases:
            duration = _duration(v_left, v_right, geometry.half_width, experiment.duration)
            key = (v_left, v_right, duration)
            if key not in runs:
                runs[key] = run_case(
                    vehicle, v_left, v_right, duration, experiment=experiment.figure
                )
                cases.append(runs[key])
            results.append(runs[key])
        caption = experiment.caption.replace("{limit_note}", _LIMIT_NOTE.format(limit=limit))
        figure = _draw(experiment.kind, [r.run for r in results], caption)
        name = f"{experiment.name}.png"
        plots.save(figure, folder / name)
        figures.append((name, caption))
        stopped = sum(1 for r in results if r.run.error)
        say(
            f"{experiment.figure:<8} {len(results)} cases"
            + (f", {stopped} stopped" if stopped else "")
            + f" -> {name} ({time.perf_counter() - t0:.1f} s)"
        )

    t0 = time.perf_counter()
    measured = [(r.run.v_left, r.run.v_right, r.measured_type) for r in cases if r.measured_type]
    caption = (
        "Paper Fig. 14: the nine motion types of Table 1 over the (V_R, V_L) plane; the "
        "boundaries V_R = V_L (II, VIII), V_R = -V_L (IV, VI) and the halt V at the origin are "
        "lines and a point. 'Turn left backward' (VII) = centre on the left while reversing "
        "(paper_notes.md). Markers: every simulated case, classified from the measured V_P and "
        f"omega with tolerance {MEASURED_TYPE_TOL} m/s."
    )
    plots.save(plots.motion_type_map(measured, caption=caption), folder / "fig14_motion_types.png")
    figures.append(("fig14_motion_types.png", caption))
    say(
        f"Fig. 14  {len(measured)} cases classified -> fig14_motion_types.png "
        f"({time.perf_counter() - t0:.1f} s)"
    )

    paths: list[PathResult] = []
    for name, number in zip(BUILTIN_PROGRAMS, ("16", "18"), strict=True):
        t0 = time.perf_counter()
        program = resolve_program(name, half_width=geometry.half_width)
        result = run_path(vehicle, program)
        caption = _path_caption(name, number)
        png = f"fig{number}_{name}.png"
        plots.save(
            plots.path_figure(program, result.trajectory, caption=caption, error=result.error),
            folder / png,
        )
        figures.append((png, caption))
        video = None
        if videos and result.trajectory is not None:
            video = folder / f"{name}.mp4"
            render.render_video(
                result.trajectory,
                video,
                vehicle=vehicle,
                program=program,
                options=QUICK_VIDEO if quick else PATH_VIDEO,
                progress=not quick,
            )
        paths.append(dataclasses.replace(result, video=video))
        closure = "stopped" if result.error else f"closure {result.closure:.4f} m"
        say(
            f"Fig. {number}  {name}: {closure} -> {png}"
            + (f", {video.name}" if video else "")
            + f" ({time.perf_counter() - t0:.1f} s)"
        )

    elapsed = time.perf_counter() - started
    text = _report(vehicle, cases, paths, figures, quick=quick, elapsed=elapsed)
    report = folder / "report.md"
    outputs.atomic_write(report, text.encode())
    say(f"report   -> {report} ({elapsed:.1f} s in all)")
    return report


def _draw(kind: str, runs: Sequence[analysis.CaseRun], caption: str):
    drawers = {
        "p": plots.trajectories_p,
        "wheels": plots.wheel_trajectories,
        "time": plots.time_responses,
        "case": plots.case_responses,
    }
    return drawers[kind](runs, caption=caption)


def _path_caption(name: str, number: str) -> str:
    if name == "stadium":
        return (
            "Paper Fig. 16: Example 1, two semicircles (V_L = 2, V_R = 1, R = -5.4 m) joined by "
            "straights at 1 m/s, from heading 0; (a) trajectory by segment, P solid, right wheel "
            "dash-dot, left wheel dashed, kinematics dotted; (b) X-t, Y-t of P. Step (v) read as "
            "'forwards to (0, 0)' and (vi) 'halts at (0, 0)' (paper_notes.md #3)."
        )
    return (
        f"Paper Fig. {number}: Example 2, the bow-tie '8' with four 3pi/4 self-spins, from "
        "heading pi/4; (a) by segment, (b) X-t, Y-t of P. Step (v) runs through the origin to "
        "(-5, 5), not to (-5, -5) as printed (paper_notes.md #4)."
    )


def _num(value: float | None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:.{digits}g}"


def _radius(run: analysis.CaseRun, half_width: float) -> float:
    return float(kinematics.turning_radius(run.v_left, run.v_right, half_width))


def _regime(accel: float, limit: float) -> str:
    if accel <= 0.5 * limit:
        return "no-slip"
    if accel <= limit:
        return "near limit"
    return "**beyond friction limit**"


def _report(vehicle, cases, paths, figures, *, quick: bool, elapsed: float) -> str:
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
        "acceleration-limited ramp that keeps the wheel-speed ratio (`twowheel_mj.profiles`) "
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
                head + f"| **stopped** | {_num(_radius(run, geometry.half_width))} "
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
                _num(steady.radius_analytic),
                _num(radius_measured),
                _num(steady.yaw_rate_analytic),
                _num(steady.yaw_rate_measured),
                _num(steady.speed_analytic),
                _num(steady.speed_measured),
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
    for name, caption in figures:
        lines.append(f"- [{name}]({name}): {caption}")
    lines += [
        "",
        "Videos: top camera, P solid, right wheel dash-dot, left wheel dashed, coloured by "
        "segment; the planned path of P a faint white line; overlay: time, segment, motion "
        "type, commanded V_L, V_R.",
        "",
    ]
    return "\n".join(lines)
