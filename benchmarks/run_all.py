"""Every benchmark of the project in one go, as one table of ratios and figures.

Run:  python benchmarks/run_all.py [--quick] [--soak] [--show-output] [--only NAMES]

Each benchmark runs as a subprocess, exactly as a user would run it (``python benchmarks/X.py``),
one after the other so that they do not compete for the CPUs; this script reads their printed
output and collects the key figures:

- ``sim_speed.py``: the runner's real-time factor and its cost against bare ``mj_step`` loops;
- ``sweep_speed.py --parts 1,4``: the batched sweep's speed-up over the serial runner, the
  1,000-run slip map end to end and against a bare ``mujoco.rollout`` of its commands;
- ``slide_cost.py``: one chunk of the map with the Coulomb slide model, with the soft contact
  through the same C loop, and bare: the physics' cost apart from the runner's;
- ``render_speed.py``: the frame loop's fps against a bare ``Renderer``, video fps, the mp4
  encoder's speed and frame difference (PSNR), and the wall time of ``twowheel-mj paper`` (and
  ``--quick``) against its longest video plus its figures, each alone (target 1.2x);
- ``fidelity.py``: the summary table (physics against the closed form);
- ``closed_loop_table.py``: closure errors of the paper's programs, open and closed loop;
- ``tracker_table.py`` (not with ``--quick``): the tracker against open loop and segment ends;
- ``env_speed.py``: the step API's and the Gymnasium environment's cost per control period
  against the stepping core;
- ``soak.py`` (only with ``--soak``): an hour of simulated circling, memory and radius drift.

``--quick`` runs the smaller variants (``sweep_speed --quick``, ``render_speed --no-paper``,
``sim_speed --repeats 3``, ``soak --minutes 10``): a smoke test, not figures to quote. The table
is Markdown, headed by the machine it ran on; the exit status is 1 if any benchmark failed or
printed something this script could not read (named in the table), else 0.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

Row = tuple[str, str, str]  # (figure, value, target or note)


@dataclass
class Outcome:
    """One benchmark's run: its figures, wall time, and what went wrong (if anything)."""

    name: str
    command: list[str]
    wall: float = 0.0
    returncode: int = 0
    rows: list[Row] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    output: str = ""


# --- parsers: each takes a script's stdout and returns rows; a missing figure is a problem --------


class Missing(Exception):
    """A figure the parser expected was not in the output (the script's format changed)."""


def _search(pattern: str, text: str, what: str) -> re.Match[str]:
    match = re.search(pattern, text, flags=re.MULTILINE)
    if match is None:
        raise Missing(what)
    return match


def _table_row(text: str, first_cell: str, what: str) -> list[str]:
    """The cells of the Markdown table row whose first cell is ``first_cell``."""
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.lstrip().startswith("|") and cells and cells[0] == first_cell:
            return cells
    raise Missing(what)


def parse_sim_speed(text: str) -> list[Row]:
    workload = _search(r"^workload: (.*)$", text, "workload line").group(1)
    load = _search(r"load average ([\d.]+)", text, "load").group(1)
    ramp = _table_row(text, "simulate, ramp", "simulate ramp row")
    rows = []
    for label, target in (
        ("simulate ramp / bare mj_step nstep", "<= 1.05"),
        ("simulate step / bare mj_step nstep", "<= 1.03"),
        ("simulate ramp / simulate step", "<= 1.05"),
        ("simulate ramp / simulate step, per physics step", ""),
        ("simulate ramp / bare rollout of its commands", "the runner's own cost"),
    ):
        cells = _table_row(text, label, label)
        rows.append((f"{label} (wall; CPU)", f"{cells[1]}; {cells[2]}", f"{target}; load {load}"))
    stepper = _table_row(text, "Stepper.step", "Stepper.step row")
    return [
        ("simulate real-time factor (stadium, ramp profile)", ramp[3], workload),
        *rows,
        ("Stepper.step / bare mj_step(nstep=10), 20 ms period", stepper[2], "<= 1.15"),
    ]


def parse_sweep_speed(text: str) -> list[Row]:
    head = _search(r"^part 1: (.*)$", text, "part 1 line").group(1)
    one = _search(r"batch, 1 thread\s.*?([\d.]+)x serial", text, "1-thread row").group(1)
    speedup = _search(
        r"throughput vs serial: ([\d.]+)x \(target >= ([\d.]+)x\): (\w+)", text, "speed-up line"
    )
    part2 = re.search(
        r"^part 2: slip map of (\d+) runs x ([\d.]+) s: ([\d.]+) s wall \((\d+) stopped.*?"
        r"target <= (\d+) s: (\w+)",
        text,
        flags=re.MULTILINE,
    )
    part4 = re.search(
        r"^part 4: (\d+) runs of 10 s in .*?run_sweep \(run and metrics\) ([\d.]+) s; .*?"
        r"commands ([\d.]+) s before it and ([\d.]+) s after .*?run_sweep / rollout ([\d.]+)x "
        r"\(target <= 1.1x\): (\w+); .*?\(run_cases\(rolled=False\), then measured\) ([\d.]+) s"
        r".*?the map end to end ([\d.]+) s",
        text,
        flags=re.MULTILINE,
    )
    rows = [
        ("batch (1 thread) / serial simulate throughput", f"{one}x", head),
        (
            "batch (all CPUs) / serial simulate throughput",
            f"{speedup.group(1)}x",
            f">= {speedup.group(2)}x: {speedup.group(3)}",
        ),
    ]
    if part2 is not None:
        runs, seconds, wall, stopped, target, met = part2.groups()
        rows.append((f"slip map, {runs} runs x {seconds} s", f"{wall} s",
                     f"<= {target} s: {met}; {stopped} stopped early"))  # fmt: skip
    if part4 is not None:
        runs, rolled, before, after, ratio, met, stepped, end = part4.groups()
        rows += [
            (f"slip map, {runs} runs of 10 s, end to end (run_sweep)", f"{end} s", "<= 60 s"),
            ("slip map run_sweep / bare mujoco.rollout of its commands, all CPUs",
             f"{ratio}x", f"{rolled} s / {before} and {after} s; <= 1.1x: {met}"),
            ("slip map stepped the former way / run_sweep",
             f"{float(stepped) / float(rolled):.2f}", f"{stepped} s / {rolled} s"),
        ]  # fmt: skip
    if part2 is None and part4 is None:
        raise Missing("part 2 or part 4 line")
    return rows


def parse_render_speed(text: str) -> list[Row]:
    head = _search(r"^MuJoCo .*MUJOCO_GL=([^,]+), (\d+x\d+)", text, "header line")
    bare = _table_row(text, "bare update_scene + render", "bare render row")
    frame = _table_row(
        text, "VideoRenderer.frame (replay, trails, overlay)", "VideoRenderer.frame row"
    )
    video = next(
        (
            cells
            for line in text.splitlines()
            if (cells := [c.strip() for c in line.strip().strip("|").split("|")])[0].startswith(
                "render_video to mp4"
            )
        ),
        None,
    )
    if video is None:
        raise Missing("render_video row")
    note = f"{head.group(2)}, MUJOCO_GL={head.group(1)}"
    rows = [
        ("bare Renderer fps", bare[1], note),
        ("VideoRenderer.frame fps / bare fps", frame[2], f"{frame[1]}; target >= 0.9"),
        ("render_video (mp4) fps / bare fps", video[2], f"{video[1]}, {video[0]}"),
    ]
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0].startswith("encode ") and "render_video's" in cells[0]:
            rows.append((f"mp4 {cells[0][len('encode ') :]}", cells[1], f"PSNR {cells[2]}"))
    for label in ("twowheel-mj paper --quick", "twowheel-mj paper --no-video (the figures)",
                  "twowheel-mj paper"):  # fmt: skip
        try:
            cells = _table_row(text, label, label)
        except Missing:
            continue  # --no-paper
        rows.append((f"{label} wall time", cells[1], cells[2]))
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0].endswith("video alone") or " video alone (" in cells[0]:
            rows.append((cells[0], cells[1], cells[2]))
    try:
        cells = _table_row(text, "paper / (longest video + figures)", "paper ratio")
        rows.append(("paper job / (longest video alone + figures alone)", cells[1], cells[2]))
    except Missing:
        pass  # --no-paper
    return rows


def parse_fidelity(text: str) -> list[Row]:
    turns = _search(r"^no-slip turns: (\d+) of (\d+)", text, "no-slip turns line")
    rows: list[Row] = [("no-slip turns measured", turns.group(1), f"of {turns.group(2)}")]
    lines = text.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.startswith("| quantity |"))
    except StopIteration:
        raise Missing("summary table") from None
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        name, measured, target, met = (c.strip() for c in line.strip().strip("|").split("|"))
        note = target if not met else f"{target}: {met}"
        rows.append((name, measured, note))
    if len(rows) == 1:
        raise Missing("summary rows")
    stopped = len(re.findall(r"\| stopped: ", text))
    if stopped:
        rows.append(("turns stopped by the physics", str(stopped), "beyond the limits"))
    return rows


def parse_closed_loop(text: str) -> list[Row]:
    header = _table_row(text, "program", "table header")
    columns = header[2:]
    rows: list[Row] = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or cells[0] in ("program", "---") or len(cells) != len(header):
            continue
        values = ", ".join(f"{c} {v}" for c, v in zip(columns, cells[2:], strict=True))
        rows.append((f"closure error (m), {cells[0]}, mu = {cells[1]}", cells[2], values))
    if not rows:
        raise Missing("table rows")
    return rows


def parse_env_speed(text: str) -> list[Row]:
    rows = []
    for name, target in (("Stepper.step", ""), ("TrackEnv.step", "<= 1.3"),
                         ("gymnasium.make(...).step", "<= 1.3")):  # fmt: skip
        cells = _table_row(text, name, name)
        rows.append((f"{name} / core at a 20 ms period (CPU time)", cells[2], target))
    return rows


def parse_tracker(text: str) -> list[Row]:
    rows = []
    for name in ("tracker, truth, 10 ms", "tracker, odometry, 10 ms", "open loop ramp"):
        cells = _table_row(text, name, name)
        rows.append((f"{name}: closure / deviation (mm), stadium under slip", cells[3],
                     f"bow-tie under slip {cells[6]}"))  # fmt: skip
    return rows


def parse_soak(text: str) -> list[Row]:
    cont = _search(
        r"^continuous: (\d+) s simulated in ([\d.]+) s wall \((\d+)x\); RSS ([\d.]+) -> ([\d.]+) "
        r"MiB; radius error worst ([\d.]+)%.*?\(bound ([\d.]+)%: (\w+)\)",
        text,
        "continuous line",
    )
    simulated, wall, factor, rss0, rss1, worst, bound, met = cont.groups()
    runner = _search(r"^runner: (.*): RSS ([\d.]+) -> ([\d.]+) MiB", text, "runner line")
    return [
        (f"{simulated} s of circling, real-time factor", f"{factor}x", f"{wall} s wall"),
        ("resident memory (MiB)", f"{rss0} -> {rss1}", "continuous run on one MjData"),
        ("worst per-minute radius error", f"{worst}%", f"<= {bound}%: {met}"),
        (
            "resident memory over repeated simulate (MiB)",
            f"{runner.group(2)} -> {runner.group(3)}",
            runner.group(1),
        ),
    ]


def parse_slide_cost(text: str) -> list[Row]:
    head = _search(r"^(chunk \d+: \d+ runs of 10 s)", text, "chunk line").group(1)
    ratios = _search(
        r"both in our C loop: ([\d.]+)x \(the physics\); soft in our loop / bare "
        r"mujoco.rollout: ([\d.]+)x",
        text,
        "ratios line",
    )
    counts = re.findall(
        r"(coulomb|soft): ([\d.]+) contacts and ([\d.]+) solver iterations per step", text
    )
    if len(counts) != 2:
        raise Missing("contacts lines")
    (_, c1, i1), (_, c2, i2) = counts
    return [
        (f"slip map {head}: Coulomb model / soft contact, both in our C loop", f"{ratios[1]}x",
         "what the Coulomb model costs MuJoCo"),
        ("soft contact in our C loop / bare mujoco.rollout (same physics)", f"{ratios[2]}x",
         "the runner's own cost"),
        ("the chunk's most sliding run: contacts; solver iterations per step, Coulomb (soft)",
         f"{c1}; {i1} ({c2}; {i2})", "a soft sliding wheel hops off the floor"),
    ]  # fmt: skip


# --- running -------------------------------------------------------------------------------------


def plan(args: argparse.Namespace) -> list[tuple[str, list[str], Callable[[str], list[Row]]]]:
    quick = args.quick
    jobs = [
        ("sim_speed", ["--repeats", "3"] if quick else [], parse_sim_speed),
        # parts 1 and 4: the ramped sweep against serial, the 1,000-run map against rollout
        ("sweep_speed", ["--quick"] if quick else ["--parts", "1,4"], parse_sweep_speed),
        # what the slip map's remaining cost over the bare rollout is: physics or runner
        ("slide_cost", [], parse_slide_cost),
        ("render_speed", ["--no-paper"] if quick else [], parse_render_speed),
        ("fidelity", [], parse_fidelity),
        ("closed_loop_table", [], parse_closed_loop),
        ("env_speed", ["--repeats", "3"] if quick else [], parse_env_speed),
    ]
    if not quick:  # ~10 min: the tracker against every open-loop and segment-end variant
        jobs.append(("tracker_table", [], parse_tracker))
    if args.soak:
        jobs.append(("soak", ["--minutes", "10"] if quick else [], parse_soak))
    if args.only is not None:
        known = [name for name, _, _ in jobs]
        chosen = args.only.split(",")
        unknown = [name for name in chosen if name not in known]
        if unknown:
            raise ValueError(f"--only: no benchmark {unknown[0]!r} (one of {', '.join(known)})")
        jobs = [job for job in jobs if job[0] in chosen]
    return [
        (name, [sys.executable, str(HERE / f"{name}.py"), *extra], parser)
        for name, extra, parser in jobs
    ]


def run_one(
    name: str, command: list[str], parse: Callable[[str], list[Row]], timeout: float | None
) -> Outcome:
    outcome = Outcome(name, command)
    started = time.perf_counter()
    try:
        done = subprocess.run(
            command, cwd=ROOT, capture_output=True, text=True, timeout=timeout, check=False
        )
    except subprocess.TimeoutExpired:
        outcome.wall = time.perf_counter() - started
        outcome.returncode = -1
        outcome.problems.append(f"timed out after {timeout:g} s")
        return outcome
    outcome.wall = time.perf_counter() - started
    outcome.returncode = done.returncode
    outcome.output = done.stdout + (f"\n[stderr]\n{done.stderr}" if done.stderr.strip() else "")
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["(no stderr)"])[-1]
        outcome.problems.append(f"exit status {done.returncode}: {last}")
        return outcome
    try:
        outcome.rows = parse(done.stdout)
    except Missing as missing:
        outcome.problems.append(f"output not understood: no {missing}")
    return outcome


def machine() -> list[str]:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    try:
        mujoco_version = metadata.version("mujoco")
    except metadata.PackageNotFoundError:
        mujoco_version = "not installed"
    now = datetime.datetime.now(datetime.UTC).astimezone()
    return [
        f"machine: {cpu}, {os.cpu_count()} CPUs ({usable} usable), {platform.system()} "
        f"{platform.release()}",
        f"Python {platform.python_version()}, MuJoCo {mujoco_version}, "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '(unset: render.py picks egl/osmesa)')}",
        f"date: {now:%Y-%m-%d %H:%M %Z}",
    ]


def table(outcomes: list[Outcome], total: float, quick: bool) -> str:
    lines = machine()
    lines.append(
        f"run: benchmarks/run_all.py{' --quick' if quick else ''}, {total:.0f} s wall in all"
    )
    lines.append("")
    lines.append("| benchmark | figure | value | target / note |")
    lines.append("|---|---|---|---|")
    for outcome in outcomes:
        for figure, value, note in outcome.rows:
            lines.append(f"| {outcome.name} | {figure} | {value} | {note} |")
        status = "; ".join(outcome.problems) if outcome.problems else "ok"
        wall = f"{outcome.wall:.1f} s"
        lines.append(f"| {outcome.name} | wall time of the script | {wall} | {status} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller variants (a smoke test)")
    parser.add_argument("--soak", action="store_true", help="include benchmarks/soak.py")
    parser.add_argument(
        "--show-output", action="store_true", help="print each benchmark's own output too"
    )
    parser.add_argument(
        "--timeout", type=float, default=None, help="seconds each benchmark may run (default none)"
    )
    parser.add_argument(
        "--only", metavar="NAMES", help="comma-separated benchmarks to run (default: all)"
    )
    args = parser.parse_args(argv)
    if args.timeout is not None and not args.timeout > 0:
        parser.error(f"--timeout must be > 0 s, got {args.timeout!r}")
    try:
        jobs = plan(args)
    except ValueError as error:
        parser.error(str(error))
    outcomes = []
    started = time.perf_counter()
    for name, command, parse in jobs:
        print(f"running {name} ...", file=sys.stderr, flush=True)
        outcome = run_one(name, command, parse, args.timeout)
        print(
            f"  {name}: {outcome.wall:.1f} s, "
            f"{'; '.join(outcome.problems) if outcome.problems else 'ok'}",
            file=sys.stderr,
            flush=True,
        )
        if args.show_output:
            print(f"--- {' '.join(command[1:])}\n{outcome.output.rstrip()}\n")
        outcomes.append(outcome)
    print(table(outcomes, time.perf_counter() - started, args.quick))
    return 1 if any(outcome.problems for outcome in outcomes) else 0


if __name__ == "__main__":
    sys.exit(main())
