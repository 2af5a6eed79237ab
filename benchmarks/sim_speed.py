"""Speed of the open-loop runner against MuJoCo's own loop, as ratios measured side by side.

Run:  python benchmarks/sim_speed.py [--repeats 9]

Times, interleaved in one process on the same compiled model (the paper vehicle) and the same
stadium program (44.6 s planned; the ramp profile's run 48.6 s):

- bare ``mj_step(model, data, nstep=N)``: the baseline of every ratio, a constant command (the
  stadium's turn) for as many steps as the run it is compared with;
- bare ``mujoco.rollout`` of the stadium's own per-step servo commands (ramp profile): what the
  physics of this program costs by itself in C, with nothing of the runner's;
- `simulate` with the ramp profile (the default) and the step profile: planning, settling,
  the rolled-out steps (`twowheel_mj.physics.rolled`), recording 100 Hz, fault checks, the
  slide model's checks, the `Trajectory`;
- `simulate` stepped the former way (``run_plan(..., rolled=False)``: one stepping call per
  piece and sample), ramp profile.

Then the step API: `Stepper.step` at a 20 ms period (10 physics steps; recording, fault checks,
servo feedforward and the slide model's check, with ``record=True`` and ``record=False``) against a
bare ``mj_step(model, data, nstep=10)`` on its own settled ``MjData``, one call of each in turn
``--periods`` times (the paper car driving a gentle turn); medians of the per-call wall times.

Every loop of the runner's table includes building an ``MjData`` and settling it (0.3 s, as
`simulate` does). Wall time (``perf_counter``) and CPU time (``process_time``, less disturbed by
other processes on a shared machine) are both reported: medians over the repeats, each repeat
running every loop once in turn. MuJoCo runs on one thread.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

from twowheel_mj.analytic.programs import stadium
from twowheel_mj.physics.engines import SingleEngine
from twowheel_mj.physics.sim import plan_run, run_plan, settled_data, simulate
from twowheel_mj.physics.vehicle import Vehicle


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--periods", type=int, default=3000)
    args = parser.parse_args()
    vehicle = Vehicle.build()
    model = vehicle.model
    program = stadium()
    ramp_plan = plan_run(program, vehicle)
    step_plan = plan_run(program, vehicle, profile="step")
    ramp_steps, step_steps = ramp_plan.total_steps, step_plan.total_steps
    turn = step_plan.commands[1]  # a turn: contacts and servos all busy
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS

    def per_step(plan):
        """A plan's servo commands, one row per physics step, as the runner sends them."""
        servo = SingleEngine(vehicle).servo_rows(plan.commands, plan.accels)
        return np.repeat(servo, np.diff(plan.starts), axis=0)[None]

    def bare(steps: int):
        def run() -> None:
            data = settled_data(vehicle, program.pose0)
            data.ctrl[:] = turn
            mujoco.mj_step(model, data, nstep=steps)

        return run

    def bare_rollout(commands: np.ndarray):
        def run() -> None:
            data = settled_data(vehicle, program.pose0)
            state = np.empty((1, mujoco.mj_stateSize(model, spec)))
            mujoco.mj_getState(model, data, state[0], spec)
            rollout.rollout(model, data, state, commands,
                            initial_warmstart=data.qacc_warmstart[None].copy())  # fmt: skip

        return run

    runs = {
        "bare mj_step nstep (ramp's N)": bare(ramp_steps),
        "bare mj_step nstep (step's N)": bare(step_steps),
        "bare rollout of the ramp commands": bare_rollout(per_step(ramp_plan)),
        "bare rollout of the step commands": bare_rollout(per_step(step_plan)),
        "simulate, ramp": lambda: simulate(program, vehicle=vehicle),
        "simulate, step": lambda: simulate(program, vehicle=vehicle, profile="step"),
        "simulate, ramp, stepped (former)": lambda: run_plan(ramp_plan, vehicle, rolled=False),
    }
    wall = {name: [] for name in runs}
    cpu = {name: [] for name in runs}
    for _ in range(args.repeats):
        for name, run in runs.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            run()
            wall[name].append(time.perf_counter() - start)
            cpu[name].append(time.process_time() - start_cpu)
    w = {name: statistics.median(v) for name, v in wall.items()}
    c = {name: statistics.median(v) for name, v in cpu.items()}
    load = os.getloadavg()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, MuJoCo {mujoco.__version__}; load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end")  # fmt: skip
    dt = float(model.opt.timestep)
    print(f"workload: stadium, ramp {ramp_steps} steps ({ramp_steps * dt:.1f} s simulated), "
          f"step {step_steps} steps; median of {args.repeats}")  # fmt: skip
    print()
    print("| loop | wall (s) | CPU (s) | real-time factor (wall) |")
    print("|---|---|---|---|")
    for name in runs:
        steps = (
            step_steps
            if name
            in (
                "bare mj_step nstep (step's N)",
                "simulate, step",
                "bare rollout of the step commands",
            )  # fmt: skip
            else (ramp_steps)
        )
        print(f"| {name} | {w[name]:.4f} | {c[name]:.4f} | {steps * dt / w[name]:.0f}x |")
    print()
    rows = [
        ("simulate ramp / bare mj_step nstep", "simulate, ramp", "bare mj_step nstep (ramp's N)",
         1.05),
        ("simulate step / bare mj_step nstep", "simulate, step", "bare mj_step nstep (step's N)",
         1.03),
        ("simulate ramp / simulate step", "simulate, ramp", "simulate, step", 1.05),
        ("bare rollout of the ramp commands / bare mj_step nstep",
         "bare rollout of the ramp commands", "bare mj_step nstep (ramp's N)", None),
        # the same work in MuJoCo's C loop (run_all.py reads the first label)
        ("simulate ramp / bare rollout of its commands", "simulate, ramp",
         "bare rollout of the ramp commands", None),
        ("simulate step / bare rollout of its commands", "simulate, step",
         "bare rollout of the step commands", None),
        ("simulate ramp, stepped (former) / rolled", "simulate, ramp, stepped (former)",
         "simulate, ramp", None),
    ]  # fmt: skip
    print("| ratio | wall | CPU | target |")
    print("|---|---|---|---|")
    for label, top, bottom, target in rows:
        ratio_w, ratio_c = w[top] / w[bottom], c[top] / c[bottom]
        goal = "" if target is None else f"<= {target}"
        print(f"| {label} | {ratio_w:.3f} | {ratio_c:.3f} | {goal} |")
    # The ramp profile's run is longer (its ramps add time): per physics step as well.
    scale = step_steps / ramp_steps
    per_w = w["simulate, ramp"] / w["simulate, step"] * scale
    per_c = c["simulate, ramp"] / c["simulate, step"] * scale
    print(f"| simulate ramp / simulate step, per physics step | {per_w:.3f} | {per_c:.3f} | |")
    print()
    stepper_table(vehicle, args.periods)


def stepper_table(vehicle: Vehicle, periods: int) -> None:
    """`Stepper.step` against a bare ``mj_step(nstep)`` of its period, interleaved per call."""
    from twowheel_mj.control.stepper import Stepper

    recording = Stepper(vehicle=vehicle, control_period=0.02)
    lean = Stepper(vehicle=vehicle, control_period=0.02, record=False)
    recording.reset()
    lean.reset()
    command = (1.0, 1.2)  # m/s: a gentle turn, R = 11 L
    nstep = recording.control_steps
    data = settled_data(vehicle, (0.0, 0.0, 0.0))
    data.ctrl[:] = np.array(command) / vehicle.geometry.wheel_radius
    model = vehicle.model
    times: dict[str, list[float]] = {"Stepper.step": [], "Stepper.step, record=False": [],
                                     f"bare mj_step(nstep={nstep})": []}  # fmt: skip
    clock = time.perf_counter
    for _ in range(periods):
        start = clock()
        recording.step(*command)
        middle = clock()
        mujoco.mj_step(model, data, nstep=nstep)
        end = clock()
        lean.step(*command)
        times["Stepper.step"].append(middle - start)
        times[f"bare mj_step(nstep={nstep})"].append(end - middle)
        times["Stepper.step, record=False"].append(clock() - end)
    median = {name: statistics.median(v) for name, v in times.items()}
    bare_time = median[f"bare mj_step(nstep={nstep})"]
    print(f"step API: {periods} periods of {nstep} steps (20 ms), median per call")
    print()
    print(f"| call | us per period | / bare mj_step(nstep={nstep}) | target |")
    print("|---|---|---|---|")
    for name, value in median.items():
        goal = "<= 1.15" if name == "Stepper.step" else ""
        print(f"| {name} | {value * 1e6:.1f} | {value / bare_time:.3f} | {goal} |")


if __name__ == "__main__":
    main()
