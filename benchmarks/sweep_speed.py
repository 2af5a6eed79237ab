"""Throughput of the batched sweep engine against the serial runner, and a 1,000-run slip map.

    . .venv/bin/activate
    python benchmarks/sweep_speed.py               # parts 1-3, a few minutes on 2 cores
    python benchmarks/sweep_speed.py --parts 1,4   # the README's sweep rows: 11 min at load 5
    python benchmarks/sweep_speed.py --quick       # smaller, for a smoke test

Part 1 runs the same cases (10 s each, 100 Hz samples, a slice of the slip map) three ways in
one process, side by side, best of 3 interleaved: the serial runner (`simulate`, one MjData, a
Python loop), the batch on one thread and the batch on every CPU. Each timing includes compiling
the vehicle variants.
Part 2 times the whole 1,000-simulation slip map (10 CoM heights x 10 frictions x 10 speeds,
10 s each): grid, compile, settle, run, metrics. Targets: batch >= 1.8x serial on this
2-core machine; the map in <= 60 s.
Part 4 (``--rollout``, or ``--parts 4``) runs the whole map (or, with ``--quick``, a tenth: its
slowest speed only, 1 m/s, whose runs slide only in short bursts) through `run_sweep` as it runs
(compile, settle, run, metrics; each chunk measured while the next one runs), between two bare
``mujoco.rollout`` passes of the same chunks' per-step servo commands on every CPU from the same
settled states (compiling and settling not timed there; no slide model, no recording beyond
rollout's own, no checks): the sweep's cost over MuJoCo's own batched loop (against the two
passes' mean), target <= 1.1x; and the map's end-to-end wall time (grid included), target
<= 60 s. Then the chunks the former stepped way (``run_cases(..., rolled=False)``, then
measured). ``--no-baselines`` times `run_sweep` alone; ``--chunk-steps`` sets the rolled-out
chunk of batches that do not slide under the Coulomb model's C loop.
Part 3 times half the map (500 runs) through `run_sweep` as it runs now, in chunks of
`MAX_BATCH` cases (checked up front; no output file, so the rows stay in memory) against the same
cases in one `run_cases` call measured after it (the sweep before chunking), interleaved, best
of 2. Target: the chunked path >= 0.97 of the one-call throughput.
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np

from twowheel_mj.physics import rolled_batch
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.study import batch, sweep

MAP_GRID = {
    "com_height": list(np.linspace(0.4, 3.1, 10)),
    "friction": list(np.linspace(0.2, 1.55, 10)),
    "radius": [3.6],
    "speed": list(np.linspace(1.0, 6.9, 10)),
}
"""The slip map: inner-wheel lift vs slide over h and mu, a = V^2 / 3.6 from 0.28 to 13.2 m/s^2."""


def serial(cases: list[sweep.Case]) -> float:
    start = time.perf_counter()
    vehicles: dict = {}
    for case in cases:
        if case.params not in vehicles:
            vehicles[case.params] = Vehicle.build(case.params)
        try:
            simulate(
                case.program(), vehicle=vehicles[case.params], max_wheel_lift=None, profile="step"
            )
        except ValueError:
            pass  # a flip stops the run, as it stops that simulation in the batch
    return time.perf_counter() - start


def batched(cases: list[sweep.Case], nthread: int) -> float:
    start = time.perf_counter()
    sweep.run_cases(cases, nthread=nthread)
    return time.perf_counter() - start


def one_call(cases: list[sweep.Case]) -> float:
    """The sweep before chunking: every case in one `run_cases`, then every row measured."""
    start = time.perf_counter()
    [sweep._row(run) for run in sweep.run_cases(cases)]
    return time.perf_counter() - start


def chunked(cases: list[sweep.Case]) -> float:
    start = time.perf_counter()
    sweep.run_sweep(cases)
    return time.perf_counter() - start


def rollout_of(cases: list[sweep.Case], *, chunk: int = 1000) -> float:
    """Wall time of ``mujoco.rollout`` stepping ``cases``' per-step servo commands on every CPU,
    in groups of `MAX_BATCH` cases and chunks of ``chunk`` steps (as the runner holds them)."""
    from mujoco import rollout

    from twowheel_mj.physics.engines import SingleEngine
    from twowheel_mj.physics.sim import plan_run

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    built: dict = {}
    groups = []
    for start in range(0, len(cases), sweep.MAX_BATCH):
        models, states, warm, controls = [], [], [], []
        for case in cases[start : start + sweep.MAX_BATCH]:
            vehicle = batch._build(case.params, built)
            plan = plan_run(case.program(), vehicle, profile="step", allow_saturation=True)
            engine = SingleEngine(vehicle, max_wheel_lift=None)
            engine.settle(plan.pose0)
            state = np.empty(mujoco.mj_stateSize(vehicle.model, spec))
            mujoco.mj_getState(vehicle.model, engine.data, state, spec)
            servo = engine.servo_rows(plan.commands, plan.accels)
            models.append(vehicle.model)
            states.append(state)
            warm.append(engine.data.qacc_warmstart.copy())
            controls.append(np.repeat(servo, np.diff(plan.starts), axis=0))
        steps = min(len(c) for c in controls)
        groups.append((models, np.array(states), np.array(warm),
                       np.array([c[:steps] for c in controls])))  # fmt: skip
    nthread = os.cpu_count()
    datas = [mujoco.MjData(groups[0][0][0]) for _ in range(nthread)]
    with rollout.Rollout(nthread=nthread) as pool:
        begin = time.perf_counter()
        for models, states, warm, controls in groups:
            for first in range(0, controls.shape[1], chunk):
                part = controls[:, first : first + chunk]
                state, _ = pool.rollout(models, datas, states, part, initial_warmstart=warm)
                states = state[:, -1]
        return time.perf_counter() - begin


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer and shorter runs")
    parser.add_argument("--rollout", action="store_true",
                        help="only part 4: the runner against mujoco.rollout")  # fmt: skip
    parser.add_argument("--parts", default="1,2,3", help="parts to run, e.g. 1,4 (default 1,2,3)")
    parser.add_argument("--chunk-steps", type=int, default=None,
                        help="the rolled batch's chunk (physics steps; default "
                             f"{rolled_batch.BATCH_CHUNK_STEPS})")  # fmt: skip
    parser.add_argument("--no-baselines", action="store_true",
                        help="part 4 times the rolled runner only")  # fmt: skip
    args = parser.parse_args()
    if args.chunk_steps is not None:
        rolled_batch.BATCH_CHUNK_STEPS = args.chunk_steps
    print(f"rolled batch chunks of up to {rolled_batch.BATCH_CHUNK_STEPS} steps")
    parts = {"4"} if args.rollout else set(args.parts.split(","))
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {os.cpu_count()} CPUs")
    if "1" in parts or "2" in parts or "3" in parts:
        compare_serial(args.quick, parts)
    if "4" in parts:
        compare_rollout(args.quick, baselines=not args.no_baselines)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end")


def compare_serial(quick: bool, parts: set[str]) -> None:
    duration = 3.0 if quick else 10.0
    cpus = os.cpu_count()
    # the slip study's vehicle (docs/slip_study.md), as the map was measured
    cases = sweep.expand_grid(
        MAP_GRID, base=VehicleParams.plain_servo(), duration=duration, ramp=min(4.0, duration / 2)
    )
    sample = cases[:: 50 if quick else 20]  # a slice across h, mu and speed
    if "1" in parts:
        part_1(sample, duration, cpus)
    if "2" in parts:
        part_2(cases, duration, quick)
    if "3" in parts:
        part_3(cases, quick)


def part_1(sample: list[sweep.Case], duration: float, cpus: int) -> None:
    steps = sum(round(c.duration / c.params.timestep) for c in sample)
    print(f"part 1: {len(sample)} runs of {duration:g} s ({steps} steps), {cpus} CPUs")
    # Best of 3, interleaved: the machine may be shared; the fastest run is the least disturbed.
    times: dict[str, list[float]] = {"serial": [], "one": [], "all": []}
    for _ in range(3):
        times["serial"].append(serial(sample))
        times["one"].append(batched(sample, 1))
        times["all"].append(batched(sample, 0))
    t_serial, t_one, t_all = (min(times[k]) for k in ("serial", "one", "all"))
    for name, seconds in (("serial simulate", t_serial), ("batch, 1 thread", t_one),
                          (f"batch, {cpus} threads", t_all)):  # fmt: skip
        rate, per_step = len(sample) / seconds, 1e6 * seconds / steps
        print(f"  {name:<18} {seconds:7.2f} s  {rate:7.1f} runs/s  {per_step:6.2f} us/step  "
              f"{t_serial / seconds:5.2f}x serial")  # fmt: skip
    target = t_serial / t_all
    print(f"  throughput vs serial: {target:.2f}x (target >= 1.8x): "
          f"{'met' if target >= 1.8 else 'MISSED'}")  # fmt: skip


def part_2(cases: list[sweep.Case], duration: float, quick: bool) -> None:
    grid_cases = cases if not quick else cases[::10]
    start = time.perf_counter()
    result = sweep.run_sweep(grid_cases)
    wall = time.perf_counter() - start
    stopped = sum(row["status"] != "ok" for row in result.rows)
    print(f"part 2: slip map of {len(result)} runs x {duration:g} s: {wall:.1f} s wall "
          f"({stopped} stopped early by a flip), target <= 60 s: "
          f"{'met' if wall <= 60 else 'MISSED'}")  # fmt: skip


def part_3(cases: list[sweep.Case], quick: bool) -> None:
    half = cases[::2] if not quick else cases[::20]
    pair: dict[str, list[float]] = {"one": [], "chunked": []}
    for _ in range(2):
        pair["one"].append(one_call(half))
        pair["chunked"].append(chunked(half))
    t_one, t_chunked = min(pair["one"]), min(pair["chunked"])
    ratio = t_one / t_chunked
    print(f"part 3: {len(half)} runs: one run_cases call {t_one:.1f} s, run_sweep in chunks of "
          f"{sweep.MAX_BATCH} {t_chunked:.1f} s: {ratio:.3f} of the one-call throughput "
          f"(target >= 0.97): {'met' if ratio >= 0.97 else 'MISSED'}")  # fmt: skip


def compare_rollout(quick: bool, *, baselines: bool = True) -> None:
    start = time.perf_counter()
    cases = sweep.expand_grid(MAP_GRID, base=VehicleParams.plain_servo(), duration=10.0, ramp=4.0)
    cases = cases[::10] if quick else cases
    chunks = [[cases[i] for i in chunk] for chunk in sweep.plan_chunks(cases, sweep.MAX_BATCH)]
    grid = time.perf_counter() - start
    if baselines:  # MuJoCo's own loop before and after ours: the machine may be shared
        bare = [sum(rollout_of(chunk) for chunk in chunks)]
    begin = time.perf_counter()
    sweep.run_sweep(cases)  # the map as it runs: each chunk measured while the next one runs
    rolled = time.perf_counter() - begin
    if not baselines:
        print(f"part 4: {len(cases)} runs of 10 s: run_sweep (run and metrics) {rolled:.1f} s; "
              f"the map end to end {grid + rolled:.1f} s")  # fmt: skip
        return
    bare.append(sum(rollout_of(chunk) for chunk in chunks))
    stepped = 0.0
    for chunk in chunks:
        begin = time.perf_counter()
        runs = batch.run_cases(chunk, rolled=False)
        [sweep._row(run) for run in runs]  # the metrics, as run_sweep's chunks take them
        stepped += time.perf_counter() - begin
    ratio = rolled / np.mean(bare)
    print(
        f"part 4: {len(cases)} runs of 10 s in {len(chunks)} chunks of <= {sweep.MAX_BATCH}, "
        f"{os.cpu_count()} CPUs: run_sweep (run and metrics) {rolled:.1f} s; a bare "
        f"mujoco.rollout of the same chunks' commands {bare[0]:.1f} s before it and "
        f"{bare[1]:.1f} s after (its setup not timed): run_sweep / rollout {ratio:.2f}x (target "
        f"<= 1.1x): {'met' if ratio <= 1.1 else 'MISSED'}; the chunks stepped the former way "
        f"(run_cases(rolled=False), then measured) {stepped:.1f} s ({stepped / rolled:.2f}x); "
        f"the map end to end {grid + rolled:.1f} s (target <= 60 s)"
    )


if __name__ == "__main__":
    main()
