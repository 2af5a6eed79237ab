"""Fidelity table: MuJoCo physics against the closed form over the paper's settings.

Run:  python benchmarks/fidelity.py [--markdown]

Cases are the paper's (L = 1.8 m): Fig. 2 (V_R = 5 m/s, several V_L), Figs. 3/4/6 (V_L = 0, 2,
-2 with several V_R, heading pi/2), Figs. 8-12 (the summary items' examples). Each runs one
constant-speed segment; radius, yaw rate and centre speed are measured after the start
transient (twowheel_mj.physics.analysis.steady_state). A case is in the no-slip regime when its
lateral
acceleration V_P^2/|R| is below half the friction limit mu g (1 - f_c); the targets apply there.
Then spins, halt, straight, and the two paper paths open loop.
"""

from __future__ import annotations

import argparse
import math
import statistics

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import classify
from twowheel_mj.analytic.programs import bowtie, stadium
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics import analysis
from twowheel_mj.physics.sim import SimulationError, simulate
from twowheel_mj.physics.vehicle import Vehicle

FIG2 = [(v_left, 5.0) for v_left in (-2.0, 0.0, 2.0, 4.0, 4.5, 5.5, 6.0, 8.0)]
FIG3 = [(0.0, v_right) for v_right in (-5.0, -2.0, 2.0, 5.0)]
FIG4 = [(2.0, v_right) for v_right in (-1.0, 0.0, 1.0, 3.0, 5.0)]
FIG6 = [(-2.0, v_right) for v_right in (-5.0, -3.0, -1.0, 0.0, 1.0)]
FIG8_12 = [(-7.5, 5.0), (-7.5, -5.0), (7.5, 5.0), (7.5, -5.0)]
TURNS = {"Fig 2": FIG2, "Fig 3": FIG3, "Fig 4": FIG4, "Fig 6": FIG6, "Figs 8-9": FIG8_12}


def run_turn(vehicle: Vehicle, v_left: float, v_right: float, heading: float) -> dict:
    length = vehicle.geometry.half_width
    rate = float(kinematics.yaw_rate(v_left, v_right, length))
    speed = float(kinematics.center_speed(v_left, v_right))
    one_turn = 2 * math.pi / abs(rate)
    duration = min(40.0, max(12.0, one_turn + 2.0))
    program = Program((Segment(v_left, v_right, duration),), half_width=length,
                      pose0=(0.0, 0.0, heading))  # fmt: skip
    lateral = abs(speed * rate)
    # The CoM sits com_offset behind P, so it circles the centre C at |C - CoM|, not |R|: its
    # acceleration omega^2 |C - CoM| is what the tyres must hold, and exceeds V_P^2/|R| when
    # |R| is comparable to the offset (Figs 8-9's R = -0.36 m).
    com_lateral = float(
        kinematics.com_acceleration(v_left, v_right, length, vehicle.geometry.com_offset)
    )
    row = {
        "v_left": v_left,
        "v_right": v_right,
        "type": classify(v_left, v_right).roman,
        "lateral": lateral,
        "com_lateral": com_lateral,
        "no_slip": max(lateral, com_lateral) < 0.5 * vehicle.geometry.lateral_accel_limit,
    }
    try:
        # The paper's cases run whatever the servos hold (Figs. 8-9 ask 202 N m of 143).
        trajectory = simulate(program, vehicle=vehicle, allow_saturation=True)
    except SimulationError as error:
        row["error"] = str(error)
        return row
    steady = analysis.steady_state(trajectory, v_left, v_right)
    row.update(
        radius=steady.radius_analytic,
        radius_measured=steady.radius_measured,
        radius_err=abs(steady.radius_measured / steady.radius_analytic - 1),
        yaw_err=abs(steady.yaw_rate_measured / steady.yaw_rate_analytic - 1),
        speed_err=abs(steady.speed_measured / steady.speed_analytic - 1),
    )
    return row


def pct(value: float) -> str:
    return f"{100 * value:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args()
    vehicle = Vehicle.build()
    geometry = vehicle.geometry
    print(f"paper vehicle: L = {geometry.half_width} m, r = {geometry.wheel_radius} m, "
          f"mu = {geometry.friction}, f_c = {geometry.caster_share:.3f}, friction limit "
          f"mu g (1 - f_c) = {geometry.lateral_accel_limit:.2f} m/s^2")  # fmt: skip
    print()
    print(
        "| figure | V_L | V_R | type | R (m) | R measured (m) | V_P^2/R (m/s^2) | a_CoM (m/s^2) "
        "| regime | R err % | omega err % | V_P err % |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for figure, cases in TURNS.items():
        heading = 0.0 if figure == "Fig 2" else math.pi / 2
        for v_left, v_right in cases:
            row = run_turn(vehicle, v_left, v_right, heading)
            rows.append(row)
            regime = "no-slip" if row["no_slip"] else "beyond half limit"
            head = f"| {figure} | {v_left:g} | {v_right:g} | {row['type']} |"
            accel = f"{row['lateral']:.2f} | {row['com_lateral']:.2f} | {regime}"
            if "error" in row:
                print(f"{head} | | {accel} | stopped: {row['error']} | | |")
                continue
            errors = f"{pct(row['radius_err'])} | {pct(row['yaw_err'])} | {pct(row['speed_err'])}"
            print(
                f"{head} {row['radius']:.4f} | {row['radius_measured']:.4f} | {accel} | {errors} |"
            )

    good = [r for r in rows if r["no_slip"] and "error" not in r]
    radius_errors = [r["radius_err"] for r in good]
    print()
    print(f"no-slip turns: {len(good)} of {len(rows)}")
    summary = [
        ("radius error, median", statistics.median(radius_errors), 0.002),
        ("radius error, worst", max(radius_errors), 0.005),
        ("yaw-rate error, worst", max(r["yaw_err"] for r in good), 0.005),
        ("centre-speed error, worst", max(r["speed_err"] for r in good), 0.005),
    ]

    # Spins: yaw rate within 1%; P drift per turn once spinning (after the start transient),
    # and, separately, how far the spin-up moves P once.
    for wheel in (1.0, 5.0):
        duration = 3 * 2 * math.pi * geometry.half_width / wheel + 2.0
        program = Program((Segment(-wheel, wheel, duration),), half_width=geometry.half_width)
        trajectory = simulate(program, vehicle=vehicle)
        steady = analysis.steady_state(trajectory, -wheel, wheel)
        window = (trajectory.t >= steady.window[0]) & (trajectory.t <= steady.window[1])
        xy, theta = trajectory.pose[window, :2], trajectory.theta[window]
        turns = abs(theta[-1] - theta[0]) / (2 * math.pi)
        drift = float(np.max(np.linalg.norm(xy - xy[0], axis=1)))
        spin_up = float(np.linalg.norm(xy[0]))
        yaw_error = abs(steady.yaw_rate_measured / steady.yaw_rate_analytic - 1)
        summary.append((f"spin at {wheel:g} m/s: yaw-rate error", yaw_error, 0.01))
        summary.append(
            (f"spin at {wheel:g} m/s: P drift per turn, steady (m)", drift / turns, 0.01)
        )
        summary.append((f"spin at {wheel:g} m/s: P moved by the spin-up, once (m)", spin_up, None))
    halt = simulate(Program((Segment.halt(10.0),)), vehicle=vehicle)
    summary.append(("halt: P drift in 10 s (m)",
                    float(np.max(np.linalg.norm(halt.pose[:, :2], axis=1))), 1e-3))  # fmt: skip
    straight = simulate(Program((Segment.straight(20.0, speed=1.0),)), vehicle=vehicle)
    summary.append(("straight 20 m: heading drift (deg)",
                    abs(math.degrees(straight.theta[-1])), 0.1))  # fmt: skip
    for make in (stadium, bowtie):
        program = make()
        trajectory = simulate(program, vehicle=vehicle)
        closure = analysis.closure_error(trajectory, program) / program.path_length
        summary.append((f"{program.name}: closure / path length", closure, 0.01))

    print()
    print("| quantity | measured | target | met |")
    print("|---|---|---|---|")
    for name, value, target in summary:
        percent = "error" in name or "closure / path" in name  # the rest are in m or deg
        shown = f"{100 * value:.3f}%" if percent else f"{value:.3g}"
        if target is None:
            print(f"| {name} | {shown} | (no target) | |")
            continue
        bound = f"{100 * target:g}%" if percent else f"{target:g}"
        print(f"| {name} | {shown} | < {bound} | {'yes' if value < target else 'NO'} |")


if __name__ == "__main__":
    main()
