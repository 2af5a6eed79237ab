"""Speed of the physics runner: recording overhead and real-time factor, as ratios.

Run:  python benchmarks/sim_speed.py [--repeats 7]

Times, interleaved in one process on the same compiled model (the paper vehicle) and the same
stadium program (44.6 s simulated): `simulate` (settling, segment switching, recording 100 Hz,
checks), a bare `mj_step(model, data)` Python loop of single steps, and a bare
`mj_step(model, data, nstep=N)` call (the loop in C). Medians over the repeats; the machine is
noisy, so only the ratios measured side by side mean anything. MuJoCo runs on one thread.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import mujoco

from twowheel_mj.analytic.programs import stadium
from twowheel_mj.physics.sim import plan_run, settled_data, simulate
from twowheel_mj.physics.vehicle import Vehicle


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    vehicle = Vehicle.build()
    program = stadium()
    # The core's overhead is measured on the step profile (one command per segment, as the bare
    # loops); the ramp profile's extra cost per physics step is its own row.
    plan = plan_run(program, vehicle, profile="step")
    steps = int(plan.starts[-1])
    ramp_steps = plan_run(program, vehicle).total_steps
    model = vehicle.model
    command = plan.commands[1]  # a turn: contacts and servos all busy

    def run_simulate() -> None:
        simulate(program, vehicle=vehicle, profile="step")

    def run_simulate_ramp() -> None:
        simulate(program, vehicle=vehicle)

    def run_python_loop() -> None:
        data = settled_data(vehicle, program.pose0)
        data.ctrl[:] = command
        for _ in range(steps):
            mujoco.mj_step(model, data)

    def run_c_loop() -> None:
        data = settled_data(vehicle, program.pose0)
        data.ctrl[:] = command
        mujoco.mj_step(model, data, nstep=steps)

    runs = {"simulate": run_simulate, "bare Python loop": run_python_loop,
            "bare mj_step nstep": run_c_loop,
            "simulate, ramp profile": run_simulate_ramp}  # fmt: skip
    times = {name: [] for name in runs}
    for _ in range(args.repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    median = {name: statistics.median(values) for name, values in times.items()}
    simulated = steps * float(model.opt.timestep)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, MuJoCo {mujoco.__version__}")  # fmt: skip
    print(
        f"workload: stadium, {steps} steps of {model.opt.timestep * 1000:g} ms "
        f"({simulated:.1f} s simulated), median of {args.repeats}"
    )
    print()
    print("| loop | wall (s) | steps/s | real-time factor | simulate cost vs this loop |")
    print("|---|---|---|---|---|")
    ramp = median.pop("simulate, ramp profile")
    for name, wall in median.items():
        ratio = median["simulate"] / wall
        print(f"| {name} | {wall:.4f} | {steps / wall:,.0f} | {simulated / wall:.0f}x | "
              f"{ratio:.3f} ({100 * (ratio - 1):+.1f}%) |")  # fmt: skip
    print()
    per_step = (ramp / ramp_steps) / (median["simulate"] / steps)
    ramp_time = ramp_steps * float(model.opt.timestep)
    print(
        f"ramp profile: {ramp:.4f} s for {ramp_steps} steps ({ramp_time:.1f} s simulated, "
        f"{ramp_time / ramp:.0f}x real time); "
        f"wall / step profile {ramp / median['simulate']:.3f}, per physics step {per_step:.3f}"
    )
    print()
    print(
        "simulate includes 150 settling steps (0.3 s) the bare loops also run, and records "
        "a sample every 5 steps plus every segment end."
    )


if __name__ == "__main__":
    main()
