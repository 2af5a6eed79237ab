"""The reference tracker against open loop and closed-loop segment ends: closure and deviation.

Run: ``python benchmarks/tracker_table.py`` (156 s on the 2-core CPU machine; the runtime is
printed at the end). Prints a Markdown table, one row per way of driving the program, one column
per case: the paper vehicle on the stadium and the bow-tie at mu = 1, at mu = 0.3, and at
mu = 0.3 with the ramps planned for mu = 1 (the floor is slipperier than the planner thinks:
1.78 m/s^2 ramps, where friction at 0.3 makes the derived limit 1.11 m/s^2). Each cell is

    closure error / worst path deviation   (mm)

- closure error: |final P - planned final P| (`twowheel_mj.physics.analysis.closure_error`);
- worst path deviation: the largest distance of P, over every sample, from the nearest point of
  the planned path (exact lines, arcs and points; `twowheel_mj.control.tracker.path_deviation`). A
  spatial measure, not time-aligned, so that variants whose segments end on their conditions
  (and so run late or early) are measured on the same footing.

Rows: open loop (ramp, step), the closed-loop segment ends of benchmarks/closed_loop_table.py
(ramp, step, step with a 0.2 s stop lead and a heading hold k = 2 1/s; judged by odometry or
truth), and the Kanayama tracker (`twowheel_mj.control.tracker.track`, default gains) fed the true
pose or its odometry, at its default 10 ms control period and at 20 ms, and fed the true pose at
4 ms. Odometry is nominal (the vehicle built as designed), so its only errors are slip. The
open-loop and segment-end runs are sampled every 10 ms, the tracker every control period.

A second table runs the same on the indoor preset (TurtleBot3-sized, L = 0.08 m) with both
programs scaled to it (`scaled`: lengths by 0.08 / 1.8, wheel speeds by a tenth, so the paper's
2 m/s wheel becomes 0.2 m/s, within its 0.22 m/s servos). "fault" is a run the physics stopped
(a wheel left the ground).
"""

from __future__ import annotations

import dataclasses
import time

from twowheel_mj.analytic.programs import bowtie, scaled, stadium
from twowheel_mj.analytic.segments import Program
from twowheel_mj.control.closed_loop import simulate_closed_loop
from twowheel_mj.control.tracker import path_deviation, track
from twowheel_mj.physics import analysis
from twowheel_mj.physics.faults import SimulationError
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle

CASES = (  # (column, friction, ramps planned for this friction instead of the floor's)
    ("mu 1", 1.0, None),
    ("mu 0.3", 0.3, None),
    ("mu 0.3, ramps for mu 1", 0.3, 1.0),
)
INDOOR_SPEED_SCALE = 0.1
"""Wheel speeds of the programs on the indoor preset: a tenth of the paper's (its arcs' 2 m/s
wheel becomes 0.2 m/s, within the 0.22 m/s servos)."""
LEAD, GAIN = 0.2, 2.0
SEGMENT_ENDS = (  # (row, profile, stop lead s, heading gain 1/s), as closed_loop_table.py
    ("ramp", "ramp", 0.0, None),
    ("step", "step", 0.0, None),
    ("step + lead/hold", "step", LEAD, GAIN),
)

TRACKER_RUNS = (  # (control period s, pose sources, how each command is held)
    (0.01, ("truth", "odometry"), "step"),  # the default
    (0.02, ("truth", "odometry"), "step"),  # the step API's default: ramps slip at mu = 0.3
    (0.004, ("truth",), "step"),  # finer command steps: less slip where the ramps exceed
    (0.02, ("truth", "odometry"), "ramp"),  # each command ramped over its period: no jumps
)


def variants():
    """(row name, run(program, vehicle, max_accel) -> Trajectory) for every way of driving."""
    rows = [
        ("open loop ramp", lambda p, v, a: simulate(p, vehicle=v, max_accel=a)),
        ("open loop step", lambda p, v, a: simulate(p, vehicle=v, profile="step")),
    ]
    for name, profile, lead, gain in SEGMENT_ENDS:
        for judge in ("odometry", "truth"):
            rows.append(
                (f"segment ends, {judge}, {name}", _segment_ends(judge, profile, lead, gain))
            )
    for period, sources, hold in TRACKER_RUNS:
        for source in sources:
            held = "" if hold == "step" else f", {hold} hold"
            rows.append(
                (f"tracker, {source}, {period * 1e3:g} ms{held}", _tracker(source, period, hold))
            )
    return rows


def _segment_ends(judge, profile, lead, gain):
    def run(program, vehicle, accel):
        return simulate_closed_loop(
            program, vehicle=vehicle, judge=judge, profile=profile, stop_lead=lead,
            heading_gain=gain, max_accel=accel if profile == "ramp" else None,
        ).trajectory  # fmt: skip

    return run


def _tracker(source, period, hold):
    def run(program, vehicle, accel):
        result = track(
            program, vehicle=vehicle, pose_source=source, control_period=period, max_accel=accel,
            hold=hold,
        )  # fmt: skip
        if result.fault is not None:  # the tracker keeps what it ran; the table shows a fault
            raise result.fault
        return result.trajectory

    return run


def table(params: VehicleParams, programs: tuple[Program, ...], title: str) -> None:
    """Print one table: every variant on ``programs`` in every case of `CASES`."""
    columns = [(program, case) for program in programs for case in CASES]
    vehicles = {
        mu: Vehicle.build(dataclasses.replace(params, friction=mu))
        for mu in {case[1] for case in CASES}
    }
    print(f"closure error / worst path deviation (mm), {title}\n")
    print("| variant | " + " | ".join(f"{p.name}, {c[0]}" for p, c in columns) + " |")
    print("|---|" + "---|" * len(columns))
    for name, run in variants():
        cells = []
        for program, (_, mu, planned_mu) in columns:
            accel = None
            if planned_mu is not None:
                accel = dataclasses.replace(params, friction=planned_mu).accel_limit
            try:
                trajectory = run(program, vehicles[mu], accel)
            except SimulationError as error:  # a lifted wheel or a flip: the run has no end
                cells.append(f"fault at {error.time:.1f} s")
                continue
            closure = analysis.closure_error(trajectory, program)
            deviation = path_deviation(trajectory.pose[:, :2], program)
            cells.append(f"{closure * 1e3:.2f} / {deviation * 1e3:.2f}")
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
    print()


def main() -> None:
    began = time.perf_counter()
    table(VehicleParams.paper(), (stadium(), bowtie()), "paper vehicle")
    indoor = VehicleParams.indoor()
    programs = tuple(
        scaled(p, indoor.half_width, INDOOR_SPEED_SCALE) for p in (stadium(), bowtie())
    )
    table(indoor, programs, f"indoor preset, programs scaled to L = {indoor.half_width:g} m")
    print(f"{time.perf_counter() - began:.0f} s")


if __name__ == "__main__":
    main()
