"""The main job: every experiment of the paper's Section IV in physics, as figures, videos, report.

`run_paper` runs the constant-speed cases of Figs 2-12 and the two example paths of Figs 16 and
18 on the MuJoCo vehicle, measures each against the closed form (`twowheel_mj.physics.analysis`), draws
the figures (`twowheel_mj.paper.plots`), renders a video of each path (`twowheel_mj.render.video`) and writes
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

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import MotionType, classify, classify_array
from twowheel_mj.analytic.programs import BUILTIN_PROGRAMS, resolve_program
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.paper import plots
from twowheel_mj.paper.beside_paper import SLIDE_REL, beside_the_paper, cases_shown, path_shown
from twowheel_mj.physics import analysis
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.render.options import VideoOptions
from twowheel_mj.render.video import render_video
from twowheel_mj.utils import outputs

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

PATH_VIDEO = VideoOptions(width=640, height=360, fps=20, speed=4.0, camera="top")
"""Videos of the built-in paths: the whole path in view (top camera), 4x time-lapse."""

QUICK_VIDEO = VideoOptions(width=320, height=180, fps=8, speed=12.0, camera="top")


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


def experiments(*, quick: bool = False) -> tuple[Experiment, ...]:
    """The figures of Section IV.A and their cases (a reduced set when ``quick``).

    Captions name the facts they state as fields (``{L}``, ``{V_R}``, ``{drift}``...), which
    `caption_facts` computes from the runs the figure draws: a caption cannot say what the
    physics did not do.
    """
    fig2 = (0.0, 2.5, 4.0, 5.0, 6.0, 7.5, 10.0)
    fig4 = (-2.0, -1.0, 0.0, 1.0, 2.0, 3.0)
    if quick:
        return (
            Experiment(
                "fig02_p_paths",
                "Fig. 2",
                "p",
                tuple((vl, 5.0) for vl in (0.0, 2.5, 5.0)),
                "Paper Fig. 2 (reduced, --quick): P for V_R = {V_R} m/s, V_L in {V_L} m/s, "
                "L = {L} m, {duration} s.",
                6.0,
            ),
            Experiment(
                "fig04_wheels_vl2",
                "Fig. 4",
                "wheels",
                tuple((2.0, vr) for vr in (-2.0, 0.0, 3.0)),
                "Paper Fig. 4 (reduced, --quick): V_L = {V_L} m/s, V_R in {V_R} m/s. V_R > V_L "
                "turns CCW (Lemma 1; paper_notes.md #1).",
            ),
            Experiment(
                "fig10_vl0",
                "Fig. 10",
                "case",
                ((0.0, 5.0), (0.0, -5.0)),
                "Paper Fig. 10: V_L = {V_L}, V_R in {V_R} m/s: pivots about the left wheel "
                "(|R| = L = {L} m, paper_notes.md #2).",
                STRAIGHT_TIME,
            ),
            Experiment(  # one case that slides: its measured values leave the closed form
                "fig09_vl7.5",
                "Figs. 8-9",
                "case",
                ((7.5, -5.0),),
                "Paper Fig. 9 (reduced, --quick): V_L = {V_L}, V_R = {V_R} m/s: {kinematics}. "
                "{slides}",
                3.0,
            ),
            Experiment(
                "fig11_spins",
                "Fig. 11",
                "case",
                ((-5.0, 5.0), (5.0, -5.0)),
                "Paper Fig. 11 (reduced, --quick): self-spins V_R = -V_L in {V_R} m/s: P stays "
                "within {drift} of its start, the wheels circle it at radius L = {L} m.",
                3.0,
            ),
        )
    return (
        Experiment(
            "fig02_p_paths",
            "Fig. 2",
            "p",
            tuple((vl, 5.0) for vl in fig2),
            "Paper Fig. 2: motion of P for V_R = {V_R} m/s and V_L in {V_L} m/s, L = {L} m, "
            "{duration} s from heading pi/2. V_R > V_L: CCW, V_R < V_L: CW, V_R = V_L: straight "
            "(Lemmas 1-2). {stopped} Physics starts from rest on ramps that keep the "
            "wheel-speed ratio, so P is on the closed-form circle from the start; the dotted "
            "kinematics is that of the commands sent.",
            8.0,
        ),
        Experiment(
            "fig03_wheels_vl0",
            "Fig. 3",
            "wheels",
            tuple((0.0, vr) for vr in (-2.0, -1.0, 0.0, 1.0, 2.0)),
            "Paper Fig. 3: wheel trajectories for V_L = {V_L} m/s and V_R in {V_R} m/s, "
            "heading pi/2. V_R != 0 pivots about the stopped left wheel (P on a circle of radius "
            "L = {L} m), not a spin as the text says (paper_notes.md #2); V_R = 0 halts.",
        ),
        Experiment(
            "fig04_wheels_vl2",
            "Fig. 4",
            "wheels",
            tuple((2.0, vr) for vr in fig4),
            "Paper Fig. 4: V_L = {V_L} m/s, V_R in {V_R} m/s. V_R > V_L turns "
            "counterclockwise (Lemma 1, eq. 15), not clockwise as Section IV.A Case 2 says "
            "(paper_notes.md #1); V_R < 0 gives |R| < L; V_R = -V_L spins clockwise.",
        ),
        Experiment(
            "fig05_time_vl2",
            "Fig. 5",
            "time",
            tuple((2.0, vr) for vr in (-2.0, -1.0, 0.0)),
            "Paper Fig. 5: X-t (a, c, e) and Y-t (b, d, f) of P and both wheels at V_L = {V_L} "
            "m/s, V_R in {V_R} m/s, one full turn each.",
        ),
        Experiment(
            "fig06_wheels_vl-2",
            "Fig. 6",
            "wheels",
            tuple((-2.0, vr) for vr in (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0)),
            "Paper Fig. 6: V_L = {V_L} m/s, V_R in {V_R} m/s: the mirror of Fig. 4 "
            "(Lemma 1 directions, paper_notes.md #1).",
        ),
        Experiment(
            "fig07_time_vl-2",
            "Fig. 7",
            "time",
            tuple((-2.0, vr) for vr in (0.0, 1.0, 2.0)),
            "Paper Fig. 7: X-t and Y-t at V_L = {V_L} m/s, V_R in {V_R} m/s.",
        ),
        Experiment(
            "fig08_vl-7.5",
            "Fig. 8",
            "case",
            ((-7.5, 5.0), (-7.5, -5.0)),
            "Paper Fig. 8: V_L = {V_L} m/s, V_R in {V_R} m/s, summary item (i) |V_R| < -V_L: "
            "{kinematics}. {limit_note} {slides}",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig09_vl7.5",
            "Fig. 9",
            "case",
            ((7.5, 5.0), (7.5, -5.0)),
            "Paper Fig. 9: V_L = {V_L} m/s, V_R in {V_R} m/s, summary item (ii) |V_R| < V_L: "
            "{kinematics}. {limit_note} {slides}",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig10_vl0",
            "Fig. 10",
            "case",
            ((0.0, 5.0), (0.0, -5.0)),
            "Paper Fig. 10: V_L = {V_L}, V_R in {V_R} m/s, items (iii), (iv): pivots about the "
            "stopped left wheel (|R| = L = {L} m, paper_notes.md #2); 'turn left backward' read "
            "as centre on the left while reversing (paper_notes.md, Table 1).",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig11_spins",
            "Fig. 11",
            "case",
            ((-5.0, 5.0), (5.0, -5.0)),
            "Paper Fig. 11: self-spins V_R = -V_L in {V_R} m/s, items (v), (vi): P stays within "
            "{drift} of its start, the wheels circle it at radius L = {L} m.",
            STRAIGHT_TIME,
        ),
        Experiment(
            "fig12_straight",
            "Fig. 12",
            "case",
            ((5.0, 5.0), (-5.0, -5.0)),
            "Paper Fig. 12: straight runs V_R = V_L in {V_R} m/s from heading pi/2, items (vii), "
            "(viii): along +y and -y.",
            STRAIGHT_TIME,
        ),
    )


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
        f"({run.v_left:g}, {run.v_right:g}): R = {_num(_radius(run, half_width), 2)} m, omega = "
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

    @property
    def drift(self) -> float | None:
        """How far the measured P strays from its start (m), the farthest sample; None if the
        run stopped before any physics."""
        pose = None if self.run.physics is None else self.run.physics.pose
        return None if pose is None else float(np.max(np.linalg.norm(pose[:, :2] - pose[0, :2],
                                                                      axis=1)))  # fmt: skip

    @property
    def slides(self) -> bool:
        """The measured omega is off the closed form's by more than `SLIDE_REL` (a turning
        case only: a straight or a halt has no relative error)."""
        steady = self.steady
        if steady is None or steady.yaw_rate_analytic == 0:
            return False
        return abs(steady.yaw_rate_measured / steady.yaw_rate_analytic - 1) > SLIDE_REL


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
    from twowheel_mj.physics.sim import SimulationError, simulate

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
    from twowheel_mj.physics.sim import SimulationError, simulate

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
        written (`twowheel_mj.utils.outputs.OutputError`, e.g. a full disk). A folder this call
        created is removed again if the job fails before writing into it.
      RenderError: no OpenGL context for the videos.
    """
    with outputs.created_folder(out) as folder:
        return _write_paper(folder, quick=quick, videos=videos, log=log)


def _write_paper(
    folder: Path, *, quick: bool, videos: bool, log: Callable[[str], None] | None
) -> Path:
    from twowheel_mj.physics.vehicle import Vehicle

    say = log or (lambda line: print(line, flush=True))
    started = time.perf_counter()
    vehicle = Vehicle.build()
    geometry = vehicle.geometry
    figures: list[tuple[str, str, str]] = []  # file, caption, beside the paper
    cases: list[CaseResult] = []
    runs: dict[tuple[float, float, float | None], CaseResult] = {}

    for experiment in experiments(quick=quick):
        t0 = time.perf_counter()
        results, durations = [], []
        for v_left, v_right in experiment.cases:
            duration = _duration(v_left, v_right, geometry.half_width, experiment.duration)
            key = (v_left, v_right, duration)
            durations.append(duration)
            if key not in runs:
                runs[key] = run_case(
                    vehicle, v_left, v_right, duration, experiment=experiment.figure
                )
                cases.append(runs[key])
            results.append(runs[key])
        caption = experiment.caption.format_map(caption_facts(results, geometry, durations))
        figure = _draw(experiment.kind, [r.run for r in results], caption)
        name = f"{experiment.name}.png"
        plots.save(figure, folder / name)
        figures.append((name, caption, beside_the_paper(name, cases_shown(results))))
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
    missed = [(vl, vr) for vl, vr, got in measured if got != int(classify(vl, vr))]
    shown = f"{len(measured) - len(missed)} of {len(measured)} simulated cases showed their " + (
        "planned type."
        if not missed
        else "planned type; not " + ", ".join(f"({vl:g}, {vr:g})" for vl, vr in missed) + "."
    )
    figures.append(("fig14_motion_types.png", caption, beside_the_paper("fig14", shown)))
    say(
        f"Fig. 14  {len(measured)} cases classified -> fig14_motion_types.png "
        f"({time.perf_counter() - t0:.1f} s)"
    )

    paths: list[PathResult] = []
    for name, number in zip(BUILTIN_PROGRAMS, ("16", "18"), strict=True):
        t0 = time.perf_counter()
        program = resolve_program(name, half_width=geometry.half_width)
        result = run_path(vehicle, program)
        caption = _path_caption(program, result, number)
        png = f"fig{number}_{name}.png"
        plots.save(
            plots.path_figure(program, result.trajectory, caption=caption, error=result.error),
            folder / png,
        )
        figures.append((png, caption, beside_the_paper(png, path_shown(result))))
        video = None
        if videos and result.trajectory is not None:
            video = folder / f"{name}.mp4"
            render_video(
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


def _pi_multiple(angle: float) -> str:
    """An angle (rad) as the paper writes it: 'pi/4', '3pi/4', '0' (to the nearest pi/12)."""
    twelfths = round(abs(angle) / (math.pi / 12))
    if twelfths == 0:
        return "0"
    whole = math.gcd(twelfths, 12)
    top, bottom = twelfths // whole, 12 // whole
    text = ("" if top == 1 else str(top)) + "pi" + ("" if bottom == 1 else f"/{bottom}")
    return ("-" if angle < 0 else "") + text


def _path_caption(program: Program, result: PathResult, number: str) -> str:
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
        "acceleration-limited ramp that keeps the wheel-speed ratio (`twowheel_mj.analytic.profiles`) "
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
