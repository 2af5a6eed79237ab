"""What the Coulomb slide model costs MuJoCo, apart from the runner: one chunk of the slip map.

    . .venv/bin/activate
    python benchmarks/slide_cost.py            # chunk 4 of the map (128 runs of 10 s), ~1 min
    python benchmarks/slide_cost.py --chunk 0

The slip map's target compares its sweep with a bare ``mujoco.rollout`` of the same commands,
which has no slide model: there, a sliding wheel's soft contact hops it off the floor, and a
wheel in the air has no contact to collide and solve. This script runs one chunk three ways,
in turn, twice: ``run_cases`` as the map runs it (the Coulomb model's loop in C,
`twowheel_mj.physics.slide_native`); the same C loop with every wheel's switch to sliding
turned off (the soft contact: the bare rollout's physics through our loop); and the bare
rollout. The first against the second is the physics' cost; the second against the third is
the loop's. It then counts MuJoCo's contacts and solver iterations per step on one sliding run
of the chunk under each model (Python loop, one step at a time).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np
from sweep_speed import MAP_GRID, rollout_of

from twowheel_mj.physics import engines
from twowheel_mj.physics.engines import SingleEngine
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import plan_run
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.study import batch, sweep


def run_chunk(chunk: list[sweep.Case], *, switches: bool) -> tuple[float, int]:
    """Wall time of ``run_cases(chunk)`` and its sliding samples; ``switches=False`` keeps
    every wheel on MuJoCo's soft contact inside the same C loop."""
    build = engines.BatchEngine.__init__

    def soft(self, *args, **kwargs):
        build(self, *args, **kwargs)
        if self.slide is not None:
            self.slide.enabled[:] = False  # the loop never switches a wheel

    if not switches:
        engines.BatchEngine.__init__ = soft
    try:
        start = time.perf_counter()
        runs = batch.run_cases(chunk)
        wall = time.perf_counter() - start
    finally:
        engines.BatchEngine.__init__ = build
    slid = sum(int(r.trajectory.sliding.sum()) for r in runs if r.trajectory is not None)
    return wall, slid


def per_step(case: sweep.Case, model: str) -> tuple[float, float]:
    """Mean contacts and solver iterations per physics step of ``case`` under ``model``."""
    params = dataclasses.replace(case.params, slide_model=model)
    vehicle = Vehicle.build(params, textures=False)
    plan = plan_run(dataclasses.replace(case, params=params).program(), vehicle, profile="step",
                    allow_saturation=True)  # fmt: skip
    engine = SingleEngine(vehicle, max_wheel_lift=None)
    engine.settle(plan.pose0)
    servo = engine.servo_rows(plan.commands, plan.accels)
    contacts, iterations = [], []
    for k in range(len(plan.commands)):
        engine.data.ctrl[engine.motors] = servo[k]
        for _ in range(int(plan.starts[k + 1] - plan.starts[k])):
            engine.step(1)
            contacts.append(engine.data.ncon)
            iterations.append(engine.data.solver_niter[0])
    return float(np.mean(contacts)), float(np.mean(iterations))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chunk", type=int, default=4, help="which chunk of the map (0-7)")
    args = parser.parse_args()
    cases = sweep.expand_grid(MAP_GRID, base=VehicleParams.plain_servo(), duration=10.0, ramp=4.0)
    chunks = [[cases[i] for i in chunk] for chunk in sweep.plan_chunks(cases, sweep.MAX_BATCH)]
    chunk = chunks[args.chunk]
    print(f"chunk {args.chunk}: {len(chunk)} runs of 10 s, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}, {os.cpu_count()} CPUs")  # fmt: skip
    times: dict[str, list[float]] = {"coulomb": [], "soft in our loop": [], "bare": []}
    for _ in range(2):
        wall, slid = run_chunk(chunk, switches=True)
        times["coulomb"].append(wall)
        times["soft in our loop"].append(run_chunk(chunk, switches=False)[0])
        times["bare"].append(rollout_of(chunk))
    best = {name: min(values) for name, values in times.items()}
    for name, values in times.items():
        print(f"  {name}: {' / '.join(f'{v:.2f}' for v in values)} s")
    print(f"  Coulomb model / soft contact, both in our C loop: "
          f"{best['coulomb'] / best['soft in our loop']:.2f}x (the physics); soft in our loop / "
          f"bare mujoco.rollout: {best['soft in our loop'] / best['bare']:.2f}x (the loop, with "
          f"compiling, settling and recording, which the bare rollout does not time); "
          f"{slid} sliding samples")  # fmt: skip
    runs = batch.run_cases(chunk)
    sliding = max(range(len(runs)), key=lambda i: runs[i].trajectory.sliding.sum()
                  if runs[i].trajectory is not None else -1)  # fmt: skip
    case = chunk[sliding]
    for model in ("coulomb", "soft"):
        contacts, iterations = per_step(case, model)
        print(f"  the most sliding run (mu = {case.params.friction:.2f}, h = "
              f"{case.params.com_height:.2f} m, {case.v_left:.2f} / {case.v_right:.2f} m/s), "
              f"{model}: {contacts:.2f} contacts and {iterations:.2f} solver iterations per "
              f"step")  # fmt: skip
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the end")


if __name__ == "__main__":
    main()
