"""Closure error of the paper's two programs: open loop vs closed loop (odometry, truth).

Run: ``python benchmarks/closed_loop_table.py`` (about 30 s on one core). Prints a Markdown table
of the distance between the planned and the measured final position of P (m), for each program
(stadium, bowtie) at the default friction mu = 1 and a slippery mu = 0.3, for

- open loop: each segment lasts its planned duration (the paper), under the ramp profile (the
  default: ramps that stop between segments) and under step commands;
- closed loop: each segment ends on its planned distance / heading change (measured from the
  plan), judged by odometry or by ground truth; with ramps that decelerate into the target
  (the default), and with step commands, bare and compensated by a 0.2 s stop lead and heading
  hold k = 2 1/s on straights (`twowheel_mj.control.closed_loop`).

The odometry is nominal (the vehicle is built as designed), so its only errors are slip.
"""

from __future__ import annotations

import dataclasses

from twowheel_mj.analytic.programs import bowtie, stadium
from twowheel_mj.control.closed_loop import simulate_closed_loop
from twowheel_mj.physics import analysis
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle

FRICTIONS = (1.0, 0.3)
LEAD, GAIN = 0.2, 2.0
VARIANTS = (  # (column, profile, stop lead s, heading gain 1/s)
    ("ramp", "ramp", 0.0, None),
    ("step", "step", 0.0, None),
    ("step + lead/hold", "step", LEAD, GAIN),
)


def main() -> None:
    closed = [f"{judge} {name}" for name, *_ in VARIANTS for judge in ("odometry", "truth")]
    print("| program | mu | open loop ramp | open loop step | " + " | ".join(closed) + " |")
    print("|---|---|---|---|" + "---|" * len(closed))
    for program in (stadium(), bowtie()):
        for mu in FRICTIONS:
            vehicle = Vehicle.build(dataclasses.replace(VehicleParams(), friction=mu))
            cells = [
                analysis.closure_error(simulate(program, vehicle=vehicle, profile=p), program)
                for p in ("ramp", "step")
            ]
            for _, profile, lead, gain in VARIANTS:
                for judge in ("odometry", "truth"):
                    run = simulate_closed_loop(
                        program, vehicle=vehicle, judge=judge, profile=profile, stop_lead=lead,
                        heading_gain=gain,
                    )  # fmt: skip
                    cells.append(analysis.closure_error(run.trajectory, program))
            print(f"| {program.name} | {mu:g} | " + " | ".join(f"{c:.4f}" for c in cells) + " |")


if __name__ == "__main__":
    main()
