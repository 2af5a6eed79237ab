"""Motion-profile fidelity: ramped and step commands against the paper's closed form.

Run:  python benchmarks/profile_fidelity.py [--repeats 5]

For the no-slip cases of the paper's Figs 2, 4, 6 and 10 (L = 1.8 m; lateral acceleration, at
P and at the centre of mass, below half the friction limit mu g (1 - f_c), as in
benchmarks/fidelity.py), one constant-speed segment from rest, each with the ramp profile (the
default) and the step profile side by side:

- path: P's largest distance over the whole run from the closed-form circle (centre
  `kinematics.circle_center` of the initial pose, radius |R|), in % of |R|; target 0.5% of
  |R|, or 1 cm when |R| < 2 m (then shown in mm);
- final: the final pose against `Trajectory.reference` (the kinematics of the commands sent),
  measured at the two wheel ground points (P's error plus L times the heading error), in % of
  the distance travelled ((|V_L| + |V_R|) / 2 times the commanded time); target 0.5%.

Then the paper's paths open loop (ramp with stop and blend transitions, the S-curve, and step):
closure in % of the path length (target 0.1%), the worst segment end against its planned
waypoint (target 2 cm; for blends against the blended command's own, its corners into spins
being cut by design) and how close the command passes each waypoint. Then the S-curve beside
the ramp on a 5 s straight (5 m at 1 m/s, 25 m at 5 m/s): how far P runs ahead of the wheels'
odometry (the start creep) and how far the rims' acceleration strays from the command's (the servo's
transients: ramp up, and braking). Last, the wall time of `simulate` on the stadium with the
ramp profile over the step profile (interleaved in this process, median of the repeats), beside
the time spent building the profile and its staircase.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.programs import bowtie, stadium
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics import analysis
from twowheel_mj.physics.sim import SimulationError, plan_run, simulate
from twowheel_mj.physics.vehicle import Vehicle

FIG2 = [(v_left, 5.0) for v_left in (-2.0, 0.0, 2.0, 4.0, 4.5, 5.5, 6.0, 8.0)]
FIG4 = [(2.0, v_right) for v_right in (-1.0, 0.0, 1.0, 3.0, 5.0)]
FIG6 = [(-2.0, v_right) for v_right in (-5.0, -3.0, -1.0, 0.0, 1.0)]
FIG10 = [(0.0, 5.0), (0.0, -5.0)]
TURNS = {"Fig 2": FIG2, "Fig 4": FIG4, "Fig 6": FIG6, "Fig 10": FIG10}
PROFILES = ("ramp", "step")
PATH_TARGET, SMALL_RADIUS, SMALL_TARGET = 0.005, 2.0, 0.01
POSE_TARGET, CLOSURE_TARGET, WAYPOINT_TARGET = 0.005, 0.001, 0.02
BLEND_FOLLOW_TARGET = 0.02  # physics within 2 cm of the blended command at the segment ends


def wheel_point_error(a: np.ndarray, b: np.ndarray, half_width: float) -> float:
    """Largest distance between the wheel ground points of poses a and b (m)."""
    left_a, right_a = kinematics.wheel_points(a, half_width)
    left_b, right_b = kinematics.wheel_points(b, half_width)
    return float(max(np.linalg.norm(left_a - left_b), np.linalg.norm(right_a - right_b)))


def worst_path_distance(xy: np.ndarray, pose0, v_left: float, v_right: float, length: float):
    """P's largest distance (m) from the closed-form circle (P itself in a spin) or line."""
    radius = float(kinematics.turning_radius(v_left, v_right, length))
    if math.isinf(radius):
        normal = np.array([-math.sin(pose0[2]), math.cos(pose0[2])])
        return float(np.max(np.abs((xy - np.asarray(pose0[:2])) @ normal)))
    centre = kinematics.circle_center(pose0, v_left, v_right, length)
    return float(np.max(np.abs(np.linalg.norm(xy - centre, axis=1) - abs(radius))))


def no_slip(vehicle: Vehicle, v_left: float, v_right: float) -> bool:
    g = vehicle.geometry
    lateral = abs(kinematics.center_speed(v_left, v_right)
                  * kinematics.yaw_rate(v_left, v_right, g.half_width))  # fmt: skip
    com = float(kinematics.com_acceleration(v_left, v_right, g.half_width, g.com_offset))
    return max(lateral, com) < 0.5 * g.lateral_accel_limit


def run_turn(vehicle: Vehicle, v_left: float, v_right: float, heading: float) -> dict:
    length = vehicle.geometry.half_width
    rate = float(kinematics.yaw_rate(v_left, v_right, length))
    one_turn = 2 * math.pi / abs(rate) if rate else math.inf
    duration = min(40.0, max(12.0, one_turn + 2.0))
    pose0 = (0.0, 0.0, heading)
    program = Program((Segment(v_left, v_right, duration),), half_width=length, pose0=pose0)
    radius = float(kinematics.turning_radius(v_left, v_right, length))
    distance = 0.5 * (abs(v_left) + abs(v_right)) * duration
    row = {"radius": radius, "duration": duration}
    for profile in PROFILES:
        try:
            trajectory = simulate(
                program, vehicle=vehicle, profile=profile, allow_saturation=True
            )  # the paper's cases, as they are
        except SimulationError as error:
            row[profile] = {"error": str(error)}
            continue
        path = worst_path_distance(trajectory.pose[:, :2], pose0, v_left, v_right, length)
        final = wheel_point_error(trajectory.pose[-1], trajectory.reference[-1], length)
        row[profile] = {"path": path, "final": final / distance}
    return row


def path_cell(path: float, radius: float) -> tuple[str, bool]:
    """(shown, met) for P's worst distance from the circle."""
    if abs(radius) < SMALL_RADIUS or math.isinf(radius):
        return f"{1000 * path:.2f} mm", path <= SMALL_TARGET
    return f"{100 * path / abs(radius):.3f}%", path <= PATH_TARGET * abs(radius)


def turn_table(vehicle: Vehicle) -> None:
    print("| figure | V_L | V_R | R (m) | run (s) | ramp: path | step: path | ramp: final | "
          "step: final | ramp meets both |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    skipped, worst = 0, {p: [0.0, 0.0] for p in PROFILES}
    for figure, cases in TURNS.items():
        heading = 0.0 if figure == "Fig 2" else math.pi / 2
        for v_left, v_right in cases:
            if not no_slip(vehicle, v_left, v_right):
                skipped += 1
                continue
            row = run_turn(vehicle, v_left, v_right, heading)
            cells, met = [], True
            for profile in PROFILES:
                result = row[profile]
                if "error" in result:
                    cells.append(f"stopped: {result['error']}")
                    met &= profile != "ramp"
                    continue
                shown, ok = path_cell(result["path"], row["radius"])
                cells.append(shown)
                share = result["path"] / (SMALL_TARGET if shown.endswith("mm") else
                                          PATH_TARGET * abs(row["radius"]))  # fmt: skip
                worst[profile][0] = max(worst[profile][0], share)
                worst[profile][1] = max(worst[profile][1], result["final"] / POSE_TARGET)
                if profile == "ramp":
                    met &= ok and result["final"] <= POSE_TARGET
            finals = [f"{100 * row[p]['final']:.3f}%" if "final" in row[p] else "" for p in
                      PROFILES]  # fmt: skip
            print(f"| {figure} | {v_left:g} | {v_right:g} | {row['radius']:.3f} | "
                  f"{row['duration']:.1f} | {cells[0]} | {cells[1]} | {finals[0]} | "
                  f"{finals[1]} | {'yes' if met else 'NO'} |")  # fmt: skip
    print()
    print(
        f"({skipped} cases of these figures are beyond half the friction limit: left out.) "
        "Worst share of the target (path; final): "
        + "; ".join(f"{p} {worst[p][0]:.2f}; {worst[p][1]:.2f}" for p in PROFILES)
    )


def path_table(vehicle: Vehicle) -> None:
    print("| path | profile | transition | closure % of length | worst segment end vs plan (m) | "
          "physics vs command at segment ends (m) | command passes each waypoint within (m) | "
          "meets |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    cases = (("ramp", "stop"), ("ramp", "blend"), ("scurve", "stop"), ("step", "stop"))
    for make in (stadium, bowtie):
        program = make()
        for profile, transition in cases:
            trajectory = simulate(program, vehicle=vehicle, profile=profile,
                                  transition=transition)  # fmt: skip
            closure = analysis.closure_error(trajectory, program) / program.path_length
            planned, measured = analysis.segment_ends(trajectory, program)
            worst = float(np.max(np.linalg.norm(measured[:, :2] - planned[:, :2], axis=1)))
            ends = trajectory.segment_end_indices(len(program.segments))
            follow = float(np.max(np.linalg.norm(
                measured[:, :2] - trajectory.reference[ends, :2], axis=1)))  # fmt: skip
            passes = ""
            if profile != "step":
                command = plan_command(program, vehicle, profile, transition)
                passes = f"{np.max(command.closest_approach(program.waypoints()[1:, :2])):.4f}"
            if transition == "blend":  # the plan's corners into spins are cut by design
                met = closure <= CLOSURE_TARGET and follow <= BLEND_FOLLOW_TARGET
            else:
                met = closure <= CLOSURE_TARGET and worst <= WAYPOINT_TARGET
            shown_transition = transition if profile != "step" else "(none)"
            verdict = "yes" if met else "no"
            print(f"| {program.name} | {profile} | {shown_transition} | {100 * closure:.4f} | "
                  f"{worst:.4f} | {follow:.4f} | {passes} | {verdict} |")  # fmt: skip
    print()
    print(
        "Targets: closure 0.1% of the path; segment ends within 2 cm of the plan's waypoints "
        "(stop transitions), or, for blends, of the blended command's own (its kinematics at "
        "the segment ends). A blend into a spin cuts the corner by design: the last column "
        "is how close the blended command passes each waypoint. Step: the paper's jumps."
    )


def plan_command(program: Program, vehicle: Vehicle, profile: str, transition: str):
    """The command profile `simulate` drives (the same acceleration limit)."""
    from twowheel_mj.analytic.profiles import profile_program
    from twowheel_mj.physics.servo import program_accel

    accel = program_accel(vehicle.params, program.segments)
    return profile_program(program, profile=profile, transition=transition, max_accel=accel)


def scurve_table(vehicle: Vehicle) -> None:
    """Start creep and servo transients of a 5 s straight at 1 and 5 m/s: ramp vs S-curve."""
    print("| straight | profile | P ahead of the wheels' odometry: most / at the end (mm) | "
          "rim accel minus command's, ramp up: most (m/s^2) | the same, braking |")  # fmt: skip
    print("|---|---|---|---|---|")
    radius = vehicle.geometry.wheel_radius
    for speed in (1.0, 5.0):
        program = Program((Segment.straight(5.0 * speed, speed=speed),),
                          half_width=vehicle.geometry.half_width)  # fmt: skip
        for profile in ("ramp", "scurve"):
            run = simulate(program, vehicle=vehicle, profile=profile, record_every=1)
            odometry = radius * (run.wheel_angle - run.wheel_angle[0]).mean(axis=1)
            lead = (run.x - run.x[0]) - odometry
            keep = np.diff(run.t) > 0
            t = run.t[1:][keep]
            dt = np.diff(run.t)[keep][:, None]
            miss = np.abs(np.diff(run.wheel_speed * radius, axis=0)[keep] / dt
                          - np.diff(run.ctrl * radius, axis=0)[keep] / dt).max(axis=1)  # fmt: skip
            ramp_up = t < 5.0  # the cruise starts within 3 s at 5 m/s; braking after 5 s
            print(f"| {5 * speed:g} m at {speed:g} m/s | {profile} | {1000 * lead.max():.2f} / "
                  f"{1000 * lead[-1]:.2f} | {miss[ramp_up].max():.3f} | "
                  f"{miss[~ramp_up].max():.3f} |")  # fmt: skip


def timing(vehicle: Vehicle, repeats: int) -> None:
    program = stadium()
    runs = {
        "simulate, ramp": lambda: simulate(program, vehicle=vehicle),
        "simulate, step": lambda: simulate(program, vehicle=vehicle, profile="step"),
        "plan_run, ramp (profile + staircase)": lambda: plan_run(program, vehicle),
        "plan_run, step": lambda: plan_run(program, vehicle, profile="step"),
    }
    times = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    median = {name: statistics.median(values) for name, values in times.items()}
    timestep = float(vehicle.model.opt.timestep)
    steps = {p: plan_run(program, vehicle, profile=p).total_steps for p in PROFILES}
    pieces = {p: len(plan_run(program, vehicle, profile=p).commands) for p in PROFILES}
    print("| run | median wall (s) | simulated (s) | command pieces |")
    print("|---|---|---|---|")
    for name, wall in median.items():
        profile = "step" if "step" in name else "ramp"
        simulated = f"{steps[profile] * timestep:.1f}" if name.startswith("simulate") else ""
        print(f"| {name} | {wall:.4f} | {simulated} | {pieces[profile]} |")
    ramp, step = median["simulate, ramp"], median["simulate, step"]
    per_step = (ramp / steps["ramp"]) / (step / steps["step"])
    build = median["plan_run, ramp (profile + staircase)"]
    print()
    print(f"ramp / step wall time: {ramp / step:.3f} ({100 * (ramp / step - 1):+.1f}%), of which "
          f"the stop ramps add {steps['ramp'] / steps['step'] - 1:+.1%} simulated time; per "
          f"physics step {per_step:.3f} ({100 * (per_step - 1):+.1f}%); building the ramp "
          f"profile and its staircase: {100 * build / ramp:.2f}% of simulate (target <= 5%). "
          f"Median of {repeats}, interleaved.")  # fmt: skip


def blend_figure(vehicle: Vehicle, path: str) -> None:
    """The bow-tie planned, blended (the command's kinematics) and in physics, with a close-up
    of one spin corner and the cut written on it (docs/figures/bowtie_blend.png)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    program = bowtie()
    command = plan_command(program, vehicle, "ramp", "blend")
    physics = simulate(program, vehicle=vehicle, transition="blend")
    t = np.linspace(0.0, command.duration, 6001)
    blended = command.pose(t)
    waypoints = program.waypoints()
    cuts = command.closest_approach(waypoints[1:, :2])
    figure, axes = plt.subplots(1, 2, figsize=(11, 5))
    for ax in axes:
        ax.plot(waypoints[:, 0], waypoints[:, 1], color="0.6", lw=3, label="planned (stop)")
        ax.plot(blended[:, 0], blended[:, 1], color="C0", lw=1.5, label="blended command")
        ax.plot(physics.x, physics.y, color="C3", lw=1, ls="--", label="physics, blended")
        ax.plot(waypoints[1:, 0], waypoints[1:, 1], "k.", ms=6)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    axes[0].set_title(
        f"bow-tie, blend: closure {1000 * analysis.closure_error(physics, program):.1f} mm"
    )
    axes[0].legend(loc="upper center", fontsize=8)
    corner = waypoints[1, :2]
    axes[1].set_xlim(corner[0] - 0.5, corner[0] + 0.15)
    axes[1].set_ylim(corner[1] - 0.5, corner[1] + 0.15)
    axes[1].set_title(f"the (5, 5) spin corner: cut by {1000 * cuts[0]:.1f} mm by design")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    print(f"wrote {path} (corners cut by {1000 * cuts.max():.1f} mm at most)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (median)")
    parser.add_argument("--blend-figure", metavar="PNG", help="draw the bow-tie's blend only")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    vehicle = Vehicle.build()
    if args.blend_figure:
        blend_figure(vehicle, args.blend_figure)
        return
    g = vehicle.geometry
    print(f"paper vehicle: L = {g.half_width} m, r = {g.wheel_radius} m, accel_limit = "
          f"{vehicle.params.accel_limit:.4g} m/s^2, servo kv = {vehicle.params.servo_gain:.5g} "
          f"N m s/rad, torque limit {vehicle.params.servo_torque_limit:.4g} N m, friction "
          f"limit {g.lateral_accel_limit:.2f} m/s^2")  # fmt: skip
    print()
    turn_table(vehicle)
    print()
    path_table(vehicle)
    print()
    scurve_table(vehicle)
    print()
    timing(vehicle, args.repeats)


if __name__ == "__main__":
    main()
