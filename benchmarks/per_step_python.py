"""Where Python runs once per physics step: closed-loop segments, sliding wheels, and building an
environment's reference, each against MuJoCo's bare loop on the same steps.

- closed loop: ``simulate_closed_loop`` of the bow-tie (odometry-judged, step profile: the
  controller sees the sensors after every physics step) against a bare ``mj_step`` called once
  per step from Python, and against ``mj_step(nstep=N)``, for the run's own number of steps;
- sliding: ``simulate`` of a 6 s turn (V_L, V_R) = (2, 6) m/s on mu = 0.3, which slides about
  half the time (the Coulomb model steps a sliding wheel one physics step at a time), against a
  bare ``mj_step(nstep=N)`` of the same step count with the turn's command;
- an environment: ``TrackEnv()`` construction time (s), most of it the reference's poses.

Median of ``--repeats`` interleaved rounds. Run it at another commit (a git worktree) to compare
code versions on the same machine; the ratios to the bare loop are what to quote.

Usage::

    python benchmarks/per_step_python.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import mujoco
import numpy as np

from twowheel_mj.analytic.programs import bowtie
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.control.closed_loop import simulate_closed_loop
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import settled_data, simulate
from twowheel_mj.physics.vehicle import Vehicle


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    vehicle = Vehicle.build()
    program = bowtie(half_width=vehicle.geometry.half_width)
    closed = simulate_closed_loop(program, vehicle=vehicle, judge="odometry", profile="step")
    closed_steps = int(round(float(closed.trajectory.t[-1]) / vehicle.model.opt.timestep)) + 1
    slippery = Vehicle.build(dataclasses.replace(VehicleParams(), friction=0.3))
    turn = Program((Segment(2.0, 6.0, 6.0),))
    sliding = simulate(turn, vehicle=slippery, allow_saturation=True)
    slide_steps = int(round(float(sliding.t[-1]) / slippery.model.opt.timestep)) + 1
    slid = float(np.mean(sliding.sliding.any(axis=1))) if sliding.sliding is not None else 0.0

    def bare(v: Vehicle, steps: int, command: tuple[float, float], one_at_a_time: bool):
        def run() -> None:
            data = settled_data(v, (0.0, 0.0, 0.0))
            data.ctrl[:] = np.array(command) / v.geometry.wheel_radius
            if one_at_a_time:
                for _ in range(steps):
                    mujoco.mj_step(v.model, data)
            else:
                mujoco.mj_step(v.model, data, nstep=steps)

        return run

    from twowheel_mj.control.env import TrackEnv

    runs = {
        "closed loop, bow-tie": lambda: simulate_closed_loop(
            program, vehicle=vehicle, judge="odometry", profile="step"
        ),
        "bare mj_step once per step (closed loop's N)": bare(vehicle, closed_steps, (1, 1), True),
        "bare mj_step(nstep) (closed loop's N)": bare(vehicle, closed_steps, (1, 1), False),
        "simulate, sliding turn": lambda: simulate(turn, vehicle=slippery, allow_saturation=True),
        "bare mj_step(nstep) (sliding turn's N)": bare(slippery, slide_steps, (2, 6), False),
        "TrackEnv()": TrackEnv,
    }
    wall: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(args.repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            wall[name].append(time.perf_counter() - start)
    w = {name: statistics.median(v) for name, v in wall.items()}
    print(f"load average {os.getloadavg()[0]:.2f}; median of {args.repeats}; closed loop "
          f"{closed_steps} steps, sliding turn {slide_steps} steps ({slid:.0%} of samples "
          "sliding)")  # fmt: skip
    print()
    print("| run | wall (s) | / bare mj_step(nstep) on the same steps |")
    print("|---|---|---|")
    for name, base in (
        ("closed loop, bow-tie", "bare mj_step(nstep) (closed loop's N)"),
        ("bare mj_step once per step (closed loop's N)", "bare mj_step(nstep) (closed loop's N)"),
        ("bare mj_step(nstep) (closed loop's N)", "bare mj_step(nstep) (closed loop's N)"),
        ("simulate, sliding turn", "bare mj_step(nstep) (sliding turn's N)"),
        ("bare mj_step(nstep) (sliding turn's N)", "bare mj_step(nstep) (sliding turn's N)"),
    ):
        print(f"| {name} | {w[name]:.3f} | {w[name] / w[base]:.2f} |")
    print(f"| TrackEnv() | {w['TrackEnv()']:.3f} | |")


if __name__ == "__main__":
    main()
