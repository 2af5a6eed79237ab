"""The main job: every experiment of the paper's Section IV in physics, as figures, videos, report.

`run_paper` runs the constant-speed cases of Figs 2-12 and the two example paths of Figs 16 and
18 on the MuJoCo vehicle (`twowheel_mj.paper.experiments`, `twowheel_mj.paper.runs`), draws the
figures (`twowheel_mj.paper.plots`) with their captions (`twowheel_mj.paper.captions`), renders a
video of each path and writes ``report.md`` (`twowheel_mj.paper.report`). The paths run first,
so that their videos render in worker processes (`twowheel_mj.render.parallel`) while this one
draws the figures: the job takes about as long as its longest video plus the figures'
share of the CPUs (``python benchmarks/render_speed.py`` measures it). Progress goes to a line on
a terminal (`twowheel_mj.paper.progress`). Every file is written to a temporary name and
renamed, so a failure leaves only whole files. A case the physics cannot finish
(`SimulationError`, e.g. a lifted wheel) is kept and reported as stopped; it does not stop the
job.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from twowheel_mj.analytic.motion import classify
from twowheel_mj.analytic.programs import BUILTIN_PROGRAMS, resolve_program
from twowheel_mj.paper import plots
from twowheel_mj.paper.beside_paper import beside_the_paper, cases_shown, path_shown
from twowheel_mj.paper.captions import caption_facts, path_caption, type_map_caption
from twowheel_mj.paper.experiments import PATH_VIDEO, QUICK_VIDEO, case_duration, experiments
from twowheel_mj.paper.progress import PaperProgress
from twowheel_mj.paper.report import report_text
from twowheel_mj.paper.runs import CaseResult, PathResult, run_case, run_path
from twowheel_mj.physics import analysis
from twowheel_mj.render.parallel import VideoJob, VideoWorkers
from twowheel_mj.utils import outputs

__all__ = ["run_paper"]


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
      quick: a reduced set (fewer figures of cases, both paths, small videos, draft figures:
        100 dpi PNGs without SVG) for tests.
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

    started = time.perf_counter()
    vehicle = Vehicle.build()
    geometry = vehicle.geometry
    plan = experiments(quick=quick)
    progress = PaperProgress(len(plan) + 1 + len(BUILTIN_PROGRAMS))
    say = progress.log(log or (lambda line: print(line, flush=True)))

    # With videos, the paths first: their videos render in other processes while the figures
    # are drawn. Without, they run after the cases' figures, as they are drawn.
    def path_run(name: str, number: str):
        t0 = time.perf_counter()
        program = resolve_program(name, half_width=geometry.half_width)
        return name, number, program, run_path(vehicle, program), time.perf_counter() - t0

    names = list(zip(BUILTIN_PROGRAMS, ("16", "18"), strict=True))
    path_runs = [path_run(*pair) for pair in names] if videos else []
    jobs = [
        VideoJob(
            result.trajectory,
            folder / f"{name}.mp4",
            vehicle.params,
            program,
            QUICK_VIDEO if quick else PATH_VIDEO,
        )  # fmt: skip
        for name, _, program, result, _ in path_runs
        if videos and result.trajectory is not None
    ]
    with progress, VideoWorkers(jobs) as workers:
        progress.videos = lambda: [
            (job.path.name, done, total)
            for job, (done, total) in zip(workers.jobs, workers.progress(), strict=True)
        ]
        figures, cases = _case_figures(folder, vehicle, plan, say, progress, draft=quick)
        paths: list[PathResult] = []
        runs = path_runs or (path_run(*pair) for pair in names)  # without videos: run them now
        for name, number, program, result, seconds in runs:
            t0 = time.perf_counter()
            caption = path_caption(program, result, number)
            png = f"fig{number}_{name}.png"
            plots.save(
                plots.path_figure(program, result.trajectory, caption=caption, error=result.error),
                folder / png,
                draft=quick,
            )
            figures.append((png, caption, beside_the_paper(png, path_shown(result))))
            progress.figures_done += 1
            paths.append(result)
            closure = "stopped" if result.error else f"closure {result.closure:.4f} m"
            say(f"Fig. {number}  {name}: {closure} -> {png} "
                f"({seconds + time.perf_counter() - t0:.1f} s)")  # fmt: skip
        progress.step = "videos"
        infos = {info.path: info for info in workers.wait()}
        for job in jobs:
            info = infos[job.path]
            size = f"{job.options.width}x{job.options.height}, " + " + ".join(job.options.views)
            say(f"video    {info.path.name}: {info.frames} frames, {size} "
                f"({info.seconds:.1f} s in its worker)")  # fmt: skip
        for k, (name, _) in enumerate(names):
            video = folder / f"{name}.mp4"
            paths[k] = dataclasses.replace(paths[k], video=video if video in infos else None)
        progress.step = "report"
        elapsed = time.perf_counter() - started
        text = report_text(vehicle, cases, paths, figures, quick=quick, elapsed=elapsed)
        report = folder / "report.md"
        outputs.atomic_write(report, text.encode())
    say(f"report   -> {report} ({elapsed:.1f} s in all)")
    return report


def _case_figures(folder: Path, vehicle, plan, say, progress: PaperProgress, *, draft: bool):
    """Figs 2-12 (the constant-speed cases) and Fig. 14 (their measured types): the figures'
    (file, caption, beside the paper) and every case run, in order."""
    geometry = vehicle.geometry
    figures: list[tuple[str, str, str]] = []  # file, caption, beside the paper
    cases: list[CaseResult] = []
    runs: dict[tuple[float, float, float | None], CaseResult] = {}

    for experiment in plan:
        t0 = time.perf_counter()
        results, durations = [], []
        for v_left, v_right in experiment.cases:
            duration = case_duration(v_left, v_right, geometry.half_width, experiment.duration)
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
        plots.save(figure, folder / name, draft=draft)
        figures.append((name, caption, beside_the_paper(name, cases_shown(results))))
        progress.figures_done += 1
        stopped = sum(1 for r in results if r.run.error)
        say(
            f"{experiment.figure:<8} {len(results)} cases"
            + (f", {stopped} stopped" if stopped else "")
            + f" -> {name} ({time.perf_counter() - t0:.1f} s)"
        )

    t0 = time.perf_counter()
    measured = [(r.run.v_left, r.run.v_right, r.measured_type) for r in cases]  # 0: stopped
    slid = [(r.run.v_left, r.run.v_right) for r in cases if r.measured_type and r.slides]
    caption = type_map_caption(measured, plots.map_limit(measured), slid)
    figure = plots.motion_type_map(measured, slid=slid, caption=caption)
    plots.save(figure, folder / "fig14_motion_types.png", draft=draft)
    missed = [(vl, vr) for vl, vr, got in measured if got and got != int(classify(vl, vr))]
    shown = f"{len(measured) - len(missed)} of {len(measured)} simulated cases showed their " + (
        "planned type."
        if not missed
        else "planned type; not " + ", ".join(f"({vl:g}, {vr:g})" for vl, vr in missed) + "."
    )
    figures.append(("fig14_motion_types.png", caption, beside_the_paper("fig14", shown)))
    progress.figures_done += 1
    say(
        f"Fig. 14  {len(measured)} cases classified -> fig14_motion_types.png "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    return figures, cases


def _draw(kind: str, runs: Sequence[analysis.CaseRun], caption: str):
    drawers = {
        "p": plots.trajectories_p,
        "wheels": plots.wheel_trajectories,
        "time": plots.time_responses,
        "case": plots.case_responses,
    }
    return drawers[kind](runs, caption=caption)
