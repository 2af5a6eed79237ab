"""Soak run: one hour of simulated continuous circling; memory and radius drift.

Run:  python benchmarks/soak.py [--minutes 60]

Part 1 drives the paper vehicle at (V_L, V_R) = (2, 1) m/s (R = -5.4 m) for an hour of
simulated time without a break, on one MjData, and every simulated minute prints the process's
resident memory and the radius of a circle fitted to that minute of P positions (sampled at
10 Hz from the same sensors `simulate` records). Part 2 calls `simulate` repeatedly on one
Vehicle (a leak in the runner would grow the resident memory run after run).
Bound on the radius: the fidelity target, |R_measured / R - 1| <= 0.5% in every minute.
"""

from __future__ import annotations

import argparse
import resource
import time

import mujoco
import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics.analysis import fit_circle
from twowheel_mj.physics.engines import SingleEngine
from twowheel_mj.physics.sim import raise_on_warning, simulate
from twowheel_mj.physics.vehicle import Vehicle

V_LEFT, V_RIGHT = 2.0, 1.0


def rss_mib() -> float:
    """Current resident set size (MiB), from /proc (peak from getrusage as a fallback)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * resource.getpagesize() / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=int, default=60)
    args = parser.parse_args()
    vehicle = Vehicle.build()
    model, geometry = vehicle.model, vehicle.geometry
    radius = float(kinematics.turning_radius(V_LEFT, V_RIGHT, geometry.half_width))
    pos = vehicle.sensor_slices()["axle_pos"]
    engine = SingleEngine(vehicle)
    engine.settle((0.0, 0.0, 0.0))
    data = engine.data
    # through the runner's servo model (the load feedforward), as `simulate` drives the wheels
    engine.set_ctrl(np.array([V_LEFT, V_RIGHT]) / geometry.wheel_radius)
    per_sample = int(round(0.1 / model.opt.timestep))
    samples = 600  # one simulated minute at 10 Hz
    mujoco.mj_step(model, data, nstep=int(round(2.0 / model.opt.timestep)))  # start transient
    start_rss, start = rss_mib(), time.perf_counter()
    errors = []
    print("| minute | RSS (MiB) | R measured (m) | R error % |")
    print("|---|---|---|---|")
    for minute in range(1, args.minutes + 1):
        xy = np.empty((samples, 2))
        for i in range(samples):
            mujoco.mj_step(model, data, nstep=per_sample)
            xy[i] = data.sensordata[pos][:2]
        raise_on_warning(data, time=float(data.time), segment=0)
        fit = fit_circle(xy)
        errors.append(abs(fit.radius / abs(radius) - 1))
        if minute in (1, 2, 5) or minute % 10 == 0:
            print(f"| {minute} | {rss_mib():.1f} | {fit.radius:.5f} | {100 * errors[-1]:.4f} |")
    wall = time.perf_counter() - start
    simulated = args.minutes * 60.0
    print()
    print(
        f"continuous: {simulated:.0f} s simulated in {wall:.1f} s wall ({simulated / wall:.0f}x); "
        f"RSS {start_rss:.1f} -> {rss_mib():.1f} MiB; radius error worst "
        f"{100 * max(errors):.4f}%, first minute {100 * errors[0]:.4f}%, last "
        f"{100 * errors[-1]:.4f}% (bound 0.5%: {'met' if max(errors) <= 0.005 else 'MISSED'})"
    )

    program = Program((Segment(V_LEFT, V_RIGHT, 120.0),), half_width=geometry.half_width)
    simulate(program, vehicle=vehicle)  # warm-up: first-call allocations
    before = rss_mib()
    for _ in range(20):
        simulate(program, vehicle=vehicle)
    print(f"runner: 20 x simulate(120 s): RSS {before:.1f} -> {rss_mib():.1f} MiB")


if __name__ == "__main__":
    main()
