"""Closure error of the paper's two programs: open loop vs closed loop (odometry, truth).

Run: ``python benchmarks/closed_loop_table.py`` (about 5 s on one core). Prints a Markdown table
of the distance between the planned and the measured final position of P (m), for each program
(stadium, bowtie) at the default friction mu = 1 and a slippery mu = 0.3, for

- open loop: each segment lasts its planned duration (the paper);
- closed loop, pure: each segment ends on its planned distance / heading change (measured from
  the plan), judged by odometry or by ground truth, at constant wheel speeds;
- closed loop, compensated: the same with a 0.2 s stop lead and heading hold k = 2 1/s on
  straights (`twowheel_mj.closed_loop`).

The odometry is nominal (the vehicle is built as designed), so its only errors are slip.
"""

from __future__ import annotations

import dataclasses

from twowheel_mj import analysis
from twowheel_mj.closed_loop import simulate_closed_loop
from twowheel_mj.programs import bowtie, stadium
from twowheel_mj.sim import simulate
from twowheel_mj.vehicle import Vehicle, VehicleParams

FRICTIONS = (1.0, 0.3)
LEAD, GAIN = 0.2, 2.0


def main() -> None:
    print(
        "| program | mu | open loop | odometry | truth | odometry + lead/hold | truth + lead/hold |"
    )
    print("|---|---|---|---|---|---|---|")
    for program in (stadium(), bowtie()):
        for mu in FRICTIONS:
            vehicle = Vehicle.build(dataclasses.replace(VehicleParams(), friction=mu))
            cells = [analysis.closure_error(simulate(program, vehicle=vehicle), program)]
            for lead, gain in ((0.0, None), (LEAD, GAIN)):
                for judge in ("odometry", "truth"):
                    run = simulate_closed_loop(
                        program, vehicle=vehicle, judge=judge, stop_lead=lead, heading_gain=gain
                    )
                    cells.append(analysis.closure_error(run.trajectory, program))
            print(f"| {program.name} | {mu:g} | " + " | ".join(f"{c:.4f}" for c in cells) + " |")


if __name__ == "__main__":
    main()
