"""Creep of a gripping wheel: how far P runs from the commands' kinematics while the wheels grip.

Run:  python benchmarks/creep.py [--markdown] [--mechanism]

Every number is P's distance from the exact kinematics of the commands sent
(`Trajectory.reference`), on the paper car (mu = 1), for MuJoCo's ``implicitfast`` integrator
(the former default) and ``discrete`` (the default), each at the default contact time constant
solref 0.004 s and MuJoCo's own default 0.02 s:

- **start**: a 1 m/s straight from rest on the default ramp (1.78 m/s^2); P's lead (+) or lag (-)
  along the heading after the ramp, in mm, and the wheels' rolled distance r * angle against the
  command (the servo's own error);
- **short drive**: ``drive --vl 1.1 --vr 3.7 --duration 1`` (the issue's case: ramped up, ending at
  speed), the final pose's distance from the closed form as a share of the distance driven
  (target 0.5%);
- **turn drift**: the 5.4 m stadium turn (V_L = 2, V_R = 1 m/s) held 11.3 s: P's drift rate away
  from the reference (mm/s) while the turn is steady: lateral creep under the centripetal load;
- **paths**: the stadium's and the bow-tie's final distance from the reference (mm): they stop
  between segments, and a stop's deceleration creeps back what the start crept ahead.

Beside them, what a pneumatic tyre would do at the same loads (`tyre_estimate`): a tyre's force
grows linearly with its slip near zero slip, F_x = C_x kappa with slip ratio kappa = (omega r -
v) / v and F_y = C_y alpha with slip angle alpha. For a passenger-car tyre both stiffnesses are of
the order of 15 to 20 times the tyre's load per unit slip (per radian for C_y) (H. B. Pacejka,
*Tire and Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann 2012, ch. 1 and 4: the Magic
Formula's slope at the origin, BCD; the same order in J. Y. Wong, *Theory of Ground Vehicles*,
4th ed., Wiley 2008, ch. 1). We take 17 F_z for both.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import mujoco
import numpy as np

from twowheel_mj.analytic.programs import bowtie, stadium
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import settled_data, simulate
from twowheel_mj.physics.vehicle import Vehicle

TYRE_STIFFNESS = 17.0
"""A tyre's slip stiffness per unit load (1 per unit slip, 1/rad for cornering): the middle of
Pacejka's 15-20 for passenger-car tyres (docstring)."""


def start_creep(vehicle: Vehicle) -> tuple[float, float]:
    """P's lead along x, and the wheels' rolled distance minus the command's (m), at 1 m/s."""
    program = Program((Segment(1.0, 1.0, 2.0),), half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, end="at-speed")
    rolled = (trajectory.wheel_angle.mean(axis=1) - trajectory.wheel_angle[0].mean()) * (
        trajectory.wheel_radius
    )
    lead = trajectory.pose[-1, 0] - trajectory.reference[-1, 0]
    return float(lead), float(rolled[-1] - trajectory.reference[-1, 0])


def short_drive(vehicle: Vehicle) -> float:
    """The issue's 1 s drive: final distance from the closed form / distance driven."""
    program = Program((Segment(1.1, 3.7, 1.0),), half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, end="at-speed")  # as `drive` runs it
    miss = np.hypot(*(trajectory.pose[-1, :2] - trajectory.reference[-1, :2]))
    path = np.sum(np.hypot(*np.diff(trajectory.reference[:, :2], axis=0).T))
    return float(miss / path)


def turn_drift(vehicle: Vehicle) -> float:
    """P's drift rate from the reference in the steady stadium turn (m/s)."""
    program = Program((Segment(2.0, 1.0, 11.3),), half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle, end="at-speed")
    error = np.hypot(*(trajectory.pose[:, :2] - trajectory.reference[:, :2]).T)
    steady = (trajectory.t > 2.0) & (trajectory.t < 11.0)
    rate = np.polyfit(trajectory.t[steady], error[steady], 1)[0]
    return float(rate)


def path_miss(vehicle: Vehicle, program: Program) -> float:
    trajectory = simulate(program, vehicle=vehicle)
    return float(np.hypot(*(trajectory.pose[-1, :2] - trajectory.reference[-1, :2])))


def tyre_estimate(params: VehicleParams) -> dict:
    """A tyre's slip at the same loads (module docstring), from the vehicle's statics."""
    vehicle = Vehicle.build(params)
    geometry = vehicle.geometry
    mass = geometry.total_mass
    wheel_load = mass * geometry.gravity * (1.0 - geometry.caster_share)  # both wheels (N)
    accel = params.accel_limit if params.max_accel is None else params.max_accel
    kappa = mass * accel / (TYRE_STIFFNESS * wheel_load)
    ramp_distance = 1.0**2 / (2 * accel)  # 1 m/s reached at accel
    # a 5.4 m turn at V_P = 1.5 m/s
    lateral = mass * 1.5**2 / 5.4
    alpha = lateral / (TYRE_STIFFNESS * wheel_load)
    return {
        "start": -kappa * ramp_distance,  # the wheel spins ahead: P lags
        "turn_drift": alpha * 1.5,
        "kappa": kappa,
        "alpha": alpha,
    }


def lateral_slip(params: VehicleParams, seconds: float = 6.0) -> float:
    """Sideways speed (m/s, outwards > 0) of the left wheel's contact point over the floor in the
    stadium's steady 5.4 m turn (V_L = 2, V_R = 1 m/s, plain servo commands ramped over 1 s),
    read with ``mj_objectVelocity`` at the contact, under ``params.integrator`` (the model's
    own is ``discrete``, models/twowheel.xml; `mechanism_rows` names each row's).

    Not `SlideFriction.contact_slip` (physics/slide_friction.py), though both give the wheel's
    slip: that is the project's own kinematics of the floor point straight below the wheel
    centre, this MuJoCo's own velocity at MuJoCo's contact point (half the penetration below
    the floor): an independent reading of what that kinematics assumes, close to it but not
    the same numbers, and what docs/contact_model.md says was measured."""
    params = dataclasses.replace(params, servo_feedforward=False)
    vehicle = Vehicle.build(params)
    model = vehicle.model
    data = settled_data(vehicle, (0.0, 0.0, 0.0))
    r = vehicle.geometry.wheel_radius
    for k in range(int(round(seconds / model.opt.timestep))):
        share = min(k * model.opt.timestep, 1.0)
        data.ctrl[:2] = np.array([2.0, 1.0]) * share / r
        mujoco.mj_step(model, data)
    geom = vehicle.index.left_wheel_geom
    velocity = np.zeros(6)
    for contact in data.contact[: data.ncon]:
        if geom in (contact.geom1, contact.geom2):
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, geom, velocity, 0)
            point = velocity[3:] + np.cross(velocity[:3], contact.pos - data.geom_xpos[geom])
            chassis = data.xmat[vehicle.index.chassis_body].reshape(3, 3)
            return float((chassis.T @ point)[1])  # body y points left: outwards in this right turn
    raise RuntimeError("the left wheel has no contact")


def mechanism_rows(paper: VehicleParams) -> list[tuple[str, str]]:
    """The measurements behind docs/contact_model.md's "Creep" mechanism: the start leads
    under ``implicitfast`` (the former default; the model's own is ``discrete``), the lateral
    slip under the integrator each row names."""
    old = dataclasses.replace(paper, integrator="implicitfast")
    rows = []
    for label, params in (
        ("implicitfast (as is)", old),
        ("impratio 1", dataclasses.replace(old, impratio=1.0)),
        ("impratio 100", dataclasses.replace(old, impratio=100.0)),
        ("wheel mass 40 kg", dataclasses.replace(old, wheel_mass=40.0)),
        ("actuator_kv 2e5", dataclasses.replace(old, actuator_kv=2e5)),
    ):
        rows.append(
            (f"start lead, {label}", f"{start_creep(Vehicle.build(params))[0] * 1e3:+.3f} mm")
        )
    vehicle = Vehicle.build(old)
    vehicle.model.opt.noslip_iterations = 20
    rows.append(("start lead, implicitfast, 20 noslip iterations",
                 f"{start_creep(vehicle)[0] * 1e3:+.3f} mm"))  # fmt: skip
    for integrator, dt, tc in (("implicitfast", 0.002, 0.004), ("discrete", 0.002, 0.004),
                               ("discrete", 0.001, 0.004), ("discrete", 0.001, 0.002),
                               ("implicitfast", 0.001, 0.002)):  # fmt: skip
        params = dataclasses.replace(paper, integrator=integrator, timestep=dt, solref=(tc, 1.0))
        slip = lateral_slip(params)
        rows.append((f"turn: wheel contact's sideways slip, {integrator}, dt {dt * 1e3:g} ms, "
                     f"timeconst {tc * 1e3:g} ms", f"{slip * 1e3:.3f} mm/s = a_c x "
                     f"{slip / (1.5**2 / 5.4) * 1e3:.2f} ms"))  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", action="store_true", help="print a markdown table")
    parser.add_argument("--mechanism", action="store_true",
                        help="also the variants behind the mechanism (impratio, noslip, wheel "
                        "mass, kv; the lateral slip against step and time constant)")  # fmt: skip
    args = parser.parse_args()
    paper = VehicleParams.paper()
    rows = []
    for integrator in ("implicitfast", "discrete"):
        for solref in ((0.004, 1.0), (0.02, 1.0)):
            params = dataclasses.replace(paper, integrator=integrator, solref=solref)
            vehicle = Vehicle.build(params)
            lead, rolled = start_creep(vehicle)
            rows.append((
                f"{integrator}, solref {solref[0]:g}", f"{lead * 1e3:+.3f}", f"{rolled * 1e3:+.3f}",
                f"{short_drive(vehicle) * 100:.3f}%", f"{turn_drift(vehicle) * 1e3:.3f}",
                f"{path_miss(vehicle, stadium()) * 1e3:.3f}",
                f"{path_miss(vehicle, bowtie()) * 1e3:.3f}",
            ))  # fmt: skip
    tyre = tyre_estimate(paper)
    rows.append((
        f"pneumatic tyre, {TYRE_STIFFNESS:g} F_z per unit slip (estimate)",
        f"{tyre['start'] * 1e3:+.1f}", "-", "-", f"{tyre['turn_drift'] * 1e3:.1f}", "-", "-",
    ))  # fmt: skip
    header = ("model", "start: P lead (mm)", "start: rolled - command (mm)",
              "1 s drive miss / distance", "turn drift (mm/s)", "stadium end (mm)",
              "bow-tie end (mm)")  # fmt: skip
    if args.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for row in rows:
            print("| " + " | ".join(row) + " |")
    else:
        for row in [header, *rows]:
            print("  ".join(f"{cell:>28}" if i == 0 else f"{cell:>14}" for i, cell in
                            enumerate(row)))  # fmt: skip
    if args.mechanism:
        print()
        print("| mechanism measurement | value |")
        print("|---|---|")
        for name, value in mechanism_rows(paper):
            print(f"| {name} | {value} |")
    print(
        f"tyre slip at these loads: kappa = {tyre['kappa'] * 100:.2f}% at the ramp's "
        f"{paper.accel_limit:.2f} m/s^2, alpha = {math.degrees(tyre['alpha']):.2f} deg in the turn"
    )


if __name__ == "__main__":
    main()
