"""Sliding turns: does a sliding wheel stay on the floor, with its friction on the cone?

Usage::

    python benchmarks/sliding.py            # the full grid, both slide models (~4 min)
    python benchmarks/sliding.py --quick    # mu = 0.6 only

Grid: the paper car and the indoor robot; friction mu 0.3, 0.6, 1.0; lateral demand
k = 1.2, 2, 3 times the slide limit mu g (1 - f_c) (f_c the caster's weight share); left turns
at R = 2L started in their commanded steady motion (``start="at-speed"``), held 4 s and recorded
at every physics step. Both vehicles get ``max_wheel_speed`` 80 rad/s: the indoor robot's own
6.67 rad/s (a TurtleBot3) cannot reach its slide limit at all. Each case runs under the Coulomb
slide model (the default) and the former soft contact (``slide_model="soft"``).

Columns (targets of the sliding issue in brackets), over the samples from 0.5 s on:

- down: the smaller of the two wheels' shares of samples with a normal force > 0 [>= 99%];
- sum: share of samples whose three normal forces add up to m g within 2%, and the worst
  deviation [every sample];
- cone: a sliding wheel's friction over mu N, 5th-95th percentile [within 3%]. The Coulomb
  model applies mu N of the step before, so this is N_(k-1) / N_k: how much the normal force
  moves in a step. The soft model's friction is not recorded (a dash);
- dt: change of the mean yaw rate and centre speed from a 2 ms to a 1 ms step [<= 2%];
- onset: the lateral acceleration V_P omega of the command when the first wheel slides, on a
  slow ramp (0.2 m/s^2) into R = 2L, at 2 ms and 1 ms [within 2%] (Coulomb model only: the
  soft contact has no slide flag);
- tip: the demand passes the static tip limit (1 - f_c) g L / h: a lift is the roll's, and the
  targets are not judged.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics.faults import SimulationError
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle

GRAVITY = 9.81
SPEED_LIMIT = 80.0  # rad/s for both vehicles (see the module docstring)
SKIP = 0.5  # s of each run left out (the switch into the slide)
ONSET_ACCEL = 0.2  # m/s^2 at the faster wheel: slow enough to be quasi-steady


def turn(params: VehicleParams, lateral: float) -> tuple[float, float]:
    """(V_L, V_R) of the R = 2L left turn whose V_P omega is ``lateral`` (m/s^2)."""
    radius = 2.0 * params.half_width
    speed = math.sqrt(lateral * radius)
    rate = speed / radius
    return speed - rate * params.half_width, speed + rate * params.half_width


def measure(params: VehicleParams, v_left: float, v_right: float) -> dict:
    vehicle = Vehicle.build(params)
    program = Program((Segment(v_left, v_right, 4.0),), half_width=params.half_width)
    try:
        trajectory = simulate(
            program, vehicle=vehicle, start="at-speed", end="at-speed", record_every=1,
            max_wheel_lift=None, allow_saturation=True,
        )  # fmt: skip
    except SimulationError as error:  # a tip case may roll over: reported, not judged
        return {"flipped": error.time}
    late = trajectory.t >= SKIP
    normal = trajectory.normal_force
    weight = vehicle.geometry.total_mass * GRAVITY
    total = np.abs(normal[late].sum(axis=1) / weight - 1.0)
    row = {
        "down": float(np.min(np.mean(normal[late, :2] > 0.0, axis=0))),
        "sum_ok": float(np.mean(total <= 0.02)),
        "sum_worst": float(total.max()),
        "yaw": float(np.mean(trajectory.yaw_rate[late])),
        # The first two samples share t = 0 (the settled state, then the first step's).
        "speed": float(
            np.mean(
                np.hypot(*np.gradient(trajectory.pose[1:, :2], trajectory.t[1:], axis=0).T)[
                    late[1:]
                ]
            )
        ),  # fmt: skip
        "lift": float(trajectory.lift[late].max()),
        "cone": None,
    }
    if trajectory.sliding is not None:
        ratios = []
        for wheel in range(2):
            both = trajectory.sliding[1:, wheel] & late[1:] & (normal[1:, wheel] > 0.0)
            ratios.append(normal[:-1, wheel][both] / normal[1:, wheel][both])
        ratios = np.concatenate(ratios)
        row["cone"] = tuple(np.percentile(ratios, [5, 95])) if ratios.size else None
    return row


def onset(params: VehicleParams, limit: float) -> float:
    """V_P omega (m/s^2) of the command when the first wheel slides on a slow ramp into the
    R = 2L turn of 1.6 times the slide limit (NaN if none slid)."""
    v_left, v_right = turn(params, 1.6 * limit)
    vehicle = Vehicle.build(dataclasses.replace(params, max_accel=ONSET_ACCEL))
    ramp = max(abs(v_left), abs(v_right)) / ONSET_ACCEL  # s to reach the turn's speeds
    program = Program((Segment(v_left, v_right, 0.6 * ramp),), half_width=params.half_width)
    trajectory = simulate(program, vehicle=vehicle, end="at-speed", max_wheel_lift=None,
                          allow_saturation=True)  # fmt: skip
    hits = np.flatnonzero(trajectory.sliding.any(axis=1))
    if not hits.size:
        return math.nan
    left, right = trajectory.ctrl[hits[0]] * params.wheel_radius
    rate = (right - left) / (2.0 * params.half_width)
    return rate * 0.5 * (left + right)


def percent(new: float, old: float) -> str:
    return f"{100.0 * (new / old - 1.0):+.2f}" if old else "-"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="mu = 0.6 only")
    args = parser.parse_args()
    frictions = (0.6,) if args.quick else (0.3, 0.6, 1.0)
    started = time.perf_counter()
    print(
        "| vehicle | mu | k | model | tip | down % | sum within 2 % | worst sum % | cone p5-p95 "
        "| max lift mm | dt: yaw % / V_P % | onset 2 ms / 1 ms (m/s^2) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in ("paper", "indoor"):
        base = dataclasses.replace(VehicleParams.resolve(name), max_wheel_speed=SPEED_LIMIT)
        for mu in frictions:
            params = dataclasses.replace(base, friction=mu)
            limit = mu * GRAVITY * (1.0 - params.caster_weight_share)
            height = (
                params.chassis_mass * params.com_height
                + 2 * params.wheel_mass * params.wheel_radius
            ) / params.total_mass
            tip = (1.0 - params.caster_weight_share) * GRAVITY * params.half_width / height
            starts = {dt: onset(dataclasses.replace(params, timestep=dt), limit)
                      for dt in (0.002, 0.001)}  # fmt: skip
            for k in (1.2, 2.0, 3.0):
                v_left, v_right = turn(params, k * limit)
                for model in ("coulomb", "soft"):
                    rows = {
                        dt: measure(dataclasses.replace(params, timestep=dt, slide_model=model),
                                    v_left, v_right)
                        for dt in (0.002, 0.001)
                    }  # fmt: skip
                    r, fine = rows[0.002], rows[0.001]
                    if "flipped" in r or "flipped" in fine:
                        when = r.get("flipped", fine.get("flipped"))
                        print(f"| {name} | {mu:g} | {k:g} | {model} | yes | flipped over at "
                              f"{when:.3f} s |", flush=True)  # fmt: skip
                        continue
                    cone = "-" if r["cone"] is None else f"{r['cone'][0]:.4f}-{r['cone'][1]:.4f}"
                    onset_text = "-"
                    if model == "coulomb":
                        onset_text = f"{starts[0.002]:.3f} / {starts[0.001]:.3f}"
                    print(
                        f"| {name} | {mu:g} | {k:g} | {model} | "
                        f"{'yes' if k * limit > tip else 'no'} | {100 * r['down']:.1f} | "
                        f"{100 * r['sum_ok']:.1f} | {100 * r['sum_worst']:.2g} | {cone} | "
                        f"{1000 * r['lift']:.3g} | {percent(fine['yaw'], r['yaw'])} / "
                        f"{percent(fine['speed'], r['speed'])} | {onset_text} |",
                        flush=True,
                    )
    print(f"\n{time.perf_counter() - started:.0f} s; {sys.platform}, numpy {np.__version__}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
