"""Cross-engine tables: the MuJoCo vehicle against the same vehicle in Drake, a second engine.

The Drake model is `twowheel_mj.study.second_engine` (``pip install 'twowheel-mj[drake]'``); the
MuJoCo side is the project's runner with the vehicle's default contact model
(``slide_model="coulomb"``: a sliding wheel gets a normal-only contact plus explicit Coulomb
friction) unless ``--slide-model soft`` asks for the former soft contact. The results are written
up in ``docs/cross_engine.md``.

Run from the repository root (one core, about 4 minutes; ``--quick``: mu = 0.6 only)::

    python benchmarks/cross_engine.py [--quick] [--parts 0abcde] [--slide-model soft]
                                      [--json out.json]

Parts (markdown tables on stdout):

(0) model check: masses, inertias and contact loads of the Drake plant against MuJoCo's compiled
    model (``body_mass``, ``body_inertia``, ``body_ipos``) and its settled contact forces.
(a) no-slip radii: (V_L, V_R) = (2, 5), (0, 5), (-2, 5) on the paper car at mu = 1 (and the same
    scaled by 0.22/5 on the indoor robot): radius (circle fit), yaw rate and centre speed after the
    start ramp, against the closed form.
(b) slide onset: at fixed R = 2L the wheel speeds ramp slowly (ratio-preserving) to 1.6x the
    inner-wheel prediction; the measured lateral acceleration V_P omega at which each wheel's
    contact slip speed first passes `SLIP_THRESHOLD` (the same formula for both engines), mu in
    {0.3, 0.6, 1.0}, paper and indoor; beside it, where MuJoCo's own slide flag
    (``Trajectory.sliding``: the Coulomb model switched the wheel to sliding) first rose.
(c) steady sliding: wheel speeds held at lateral demand 1.2x to 3x the load-proportional slide
    limit mu g (1 - f_c) (R = 2L, ramped up over `RAMP_C` s, held `HOLD_C` s); yaw rate (slope of
    the heading) and centre speed (path speed of P) over the last `STEADY_WINDOW` s.
(d) lateral-force split below the onset: at `SPLIT_FRACTION` x the lower of the two engines'
    first-wheel onsets of (b), started in the steady motion and held; each wheel's |F_t| / (mu N)
    averaged over the last second.
(e) the first (c) case on four Drake contact approximations: kLagged and TAMSI (no relaxation
    of the normal/tangential coupling) against kSimilar and kSap (convex, with "gliding").

MuJoCo runs go through ``twowheel_mj.physics.sim.simulate`` (a Program of one constant-speed
segment, ramp profile, ``end="at-speed"``, ``max_wheel_lift=None``), except (d), which needs the
contact forces: ``twowheel_mj.physics.engines.SingleEngine`` (set in the steady motion, stepped
one physics step at a time; a wheel's friction is its contact's, ``mj_contactForce``, while it
grips and the Coulomb force of the slide model, ``xfrc_applied``, while it slides). Every vehicle
gets ``max_wheel_speed = 80 rad/s`` so the sliding grid fits (the indoor robot's real 6.67 rad/s
cannot reach its slide limit at any radius it can drive).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

from twowheel_mj.study import second_engine as se

GRAVITY = se.GRAVITY
SLIP_THRESHOLD = 0.05
"""Contact slip speed (m/s) above which a wheel counts as sliding: 3x the largest creep measured
below the onset (MuJoCo's indoor outer wheel, 0.015 m/s; paper car <= 0.007 in both engines,
Drake <= its stiction tolerance 1e-3 m/s + the ramp), and far below the slip of a sliding wheel,
which grows from 0.05 to 0.5 m/s within a few % of demand."""
MAX_WHEEL_SPEED = 80.0
"""Servo range given to every vehicle (rad/s): the sliding grid needs up to 49 rad/s on the
indoor robot (7x its real 6.67 rad/s: a what-if robot) and 26 rad/s on the paper car."""
ONSET_RAMP = {"paper": 12.0, "indoor": 6.0}
"""Ramp time (s) of (b): the command rises from 0 to `ONSET_TOP` x the prediction over it, slowly
enough for a quasi-static onset (the demand grows by < 0.6 m/s^2 per second)."""
ONSET_TOP = 1.6
"""Where (b)'s ramp ends, times the inner-wheel prediction: past every measured onset."""
RAMP_C = 2.0
"""Ramp time of (c) (s)."""
HOLD_C = {"paper": 18.0, "indoor": 10.0}
"""Hold time (s) of (c): a sliding paper car takes ~15 s to settle into its final state."""
CASES_C = [("paper", 0.3, 1.2), ("paper", 0.3, 3.0), ("paper", 0.6, 1.2), ("paper", 0.6, 2.0),
           ("paper", 0.6, 3.0), ("paper", 1.0, 1.2), ("paper", 1.0, 3.0), ("indoor", 0.6, 1.2),
           ("indoor", 0.6, 3.0)]  # fmt: skip
"""(vehicle, mu, demand / load-split limit) of (c)."""
STEADY_WINDOW = 3.0
"""Averaging window at the end of each (c) run (s)."""
FRICTIONS = (0.3, 0.6, 1.0)
SPLIT_FRACTION = 0.8
"""(d)'s demand, times the lower measured first-wheel onset of (b): started in the steady motion,
the load transfer overshoots; at 0.9x Drake's indoor robot (mu = 0.3) and MuJoCo's (mu = 1)
spun out from that transient and stayed in the spin."""
SLIDE_MODEL = "coulomb"
"""The MuJoCo vehicle's slide model: the project's default; ``--slide-model soft`` sets the
former soft contact (the numbers in docs/cross_engine.md's "soft" columns)."""


# Vehicles and predictions ------------------------------------------------------------------------


def vehicle(name: str, mu: float):
    """The preset ``name`` with friction ``mu``, `MAX_WHEEL_SPEED` and the MuJoCo slide model
    `SLIDE_MODEL` (Drake ignores the slide model)."""
    from twowheel_mj.physics.params import VehicleParams

    base = getattr(VehicleParams, name)()
    return dataclasses.replace(base, friction=mu, max_wheel_speed=MAX_WHEEL_SPEED,
                               slide_model=SLIDE_MODEL)  # fmt: skip


def com_height(p) -> float:
    return (p.chassis_mass * p.com_height + 2 * p.wheel_mass * p.wheel_radius) / p.total_mass


def load_limit(p) -> float:
    """mu g (1 - f_c): both wheels at the cone's edge, lateral forces split by load (m/s^2)."""
    return p.friction * GRAVITY * (1 - p.caster_weight_share)


def inner_limit(p) -> float:
    """mu g (1 - f_c) / (1 + mu h / L): equal lateral split, the inner wheel saturates first."""
    return load_limit(p) / (1 + p.friction * com_height(p) / p.half_width)


def speeds_for(p, accel: float) -> tuple[float, float]:
    """(V_L, V_R) (m/s) of a left turn of R = 2L with lateral acceleration ``accel``."""
    v_p = math.sqrt(accel * 2 * p.half_width)
    return 0.5 * v_p, 1.5 * v_p


# Common samples --------------------------------------------------------------------------------


@dataclasses.dataclass
class Samples:
    """What both engines report, on their own time grids (SI units)."""

    t: np.ndarray
    pose: np.ndarray
    v_forward: np.ndarray
    v_lateral: np.ndarray
    yaw_rate: np.ndarray
    wheel_speed: np.ndarray
    normal_force: np.ndarray
    lift: np.ndarray
    radius: float
    half_width: float
    sliding: np.ndarray | None = None
    """MuJoCo's own slide flags (left, right), shape (N, 2) bool; None for Drake and for the
    soft model."""

    def slip(self) -> np.ndarray:
        """Contact slip speed of each wheel (m/s), shape (N, 2): the ground-relative velocity of
        the rigid wheel's lowest point, from P's velocity, the yaw rate and the wheel speed."""
        off = self.yaw_rate * self.half_width
        lon = np.column_stack(
            [
                self.v_forward - off - self.radius * self.wheel_speed[:, 0],
                self.v_forward + off - self.radius * self.wheel_speed[:, 1],
            ]
        )
        return np.hypot(lon, self.v_lateral[:, None])

    @property
    def lateral_accel(self) -> np.ndarray:
        return self.yaw_rate * self.v_forward


def from_trajectory(traj) -> Samples:
    velocity = np.gradient(traj.pose[:, :2], traj.t, axis=0)
    theta = traj.pose[:, 2]
    lateral = -np.sin(theta) * velocity[:, 0] + np.cos(theta) * velocity[:, 1]
    return Samples(traj.t, traj.pose, traj.v_forward, lateral, traj.yaw_rate, traj.wheel_speed,
                   traj.normal_force, traj.lift, traj.wheel_radius, traj.half_width,
                   traj.sliding)  # fmt: skip


def from_drake(run, p) -> Samples:
    return Samples(run.t, run.pose, run.speed, run.lateral_speed, run.yaw_rate, run.wheel_speed,
                   run.normal_force, run.lift, p.wheel_radius, p.half_width)  # fmt: skip


def run_mujoco(p, v_left: float, v_right: float, duration: float, ramp: float,
               record_every: int = 2) -> Samples:  # fmt: skip
    """One constant-speed segment through the project's runner, ramped up over ``ramp`` s and
    held to ``duration`` s (physical time)."""
    from twowheel_mj.analytic.segments import Program, Segment
    from twowheel_mj.physics.sim import simulate

    program = Program((Segment(v_left, v_right, duration - ramp / 2),), half_width=p.half_width)
    top = max(abs(v_left), abs(v_right))
    # allow_saturation: the fastest slides ask more steady torque than the servos give, in both
    # engines alike (the comparison is of what each does then).
    traj = simulate(program, p, max_wheel_lift=None, record_every=record_every, end="at-speed",
                    max_accel=top / ramp, allow_saturation=True)  # fmt: skip
    return from_trajectory(traj)


def drake_key(p, *extra) -> tuple:
    """Cache key of a built Drake plant: the parameters (Drake ignores the slide model)."""
    return (dataclasses.astuple(dataclasses.replace(p, slide_model="soft")), *extra)


def run_both(p, v_left, v_right, duration, ramp, cache):
    key = drake_key(p)
    if key not in cache:
        cache[key] = se.DrakeVehicle.build(p)
    mj = run_mujoco(p, v_left, v_right, duration, ramp)
    dr = se.run_drake(p, v_left, v_right, float(mj.t[-1]), ramp=ramp, vehicle=cache[key])
    return mj, from_drake(dr, p), dr


# (0) model check -------------------------------------------------------------------------------


def model_check(names=("paper", "indoor")) -> list[str]:
    import mujoco

    from twowheel_mj.physics.sim import settled_data
    from twowheel_mj.physics.vehicle import Vehicle

    lines = ["| vehicle | quantity | MuJoCo | Drake | rel. diff |", "|---|---|---|---|---|"]
    worst = {"mass": 0.0, "load": 0.0}
    for name in names:
        p = vehicle(name, 1.0)
        mjv = Vehicle.build(p)
        m = mjv.model
        dv = se.DrakeVehicle.build(p)
        plant = dv.plant
        ctx = plant.CreateDefaultContext()
        rows = []
        for body in ("chassis", "left_wheel", "right_wheel"):
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
            db = dv.bodies[{"chassis": "chassis", "left_wheel": "left",
                            "right_wheel": "right"}[body]]  # fmt: skip
            spatial = db.CalcSpatialInertiaInBodyFrame(ctx)
            com = spatial.get_com()
            central = spatial.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
            rows.append((f"{body} mass (kg)", m.body_mass[bid], spatial.get_mass()))
            rows.append((f"{body} inertia diag (kg m^2)", m.body_inertia[bid], np.diag(central)))
            rows.append((f"{body} com (m, body frame)", m.body_ipos[bid], com))
        data = settled_data(mjv, (0.0, 0.0, 0.0))
        forces = {}
        for i in range(data.ncon):
            c = data.contact[i]
            f = np.zeros(6)
            mujoco.mj_contactForce(m, data, i, f)
            other = m.geom(c.geom[1] if m.geom(c.geom[0]).name == "floor" else c.geom[0]).name
            forces[other] = (f[0], -c.dist)
        run = se.run_drake(p, 0.0, 0.0, 0.01, vehicle=dv)
        for k, geom in enumerate(("left_wheel_collision", "right_wheel_collision", "caster")):
            rows.append((f"{geom} rest normal force (N)", forces[geom][0], run.normal_force[-1, k]))
            rows.append((f"{geom} rest penetration (um)", 1e6 * forces[geom][1],
                         1e6 * run.penetration[-1, k]))  # fmt: skip
        for label, a, b in rows:
            a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
            scale = np.maximum(np.abs(a), 1e-12)
            diff = float(np.max(np.abs(a - b) / scale)) if np.any(a) else float(np.max(np.abs(b)))
            if "penetration" not in label and "com" not in label:
                kind = "load" if "force" in label else "mass"
                worst[kind] = max(worst[kind], diff)
            fmt = lambda v: ", ".join(f"{x:.6g}" for x in v)  # noqa: E731
            lines.append(f"| {name} | {label} | {fmt(a)} | {fmt(b)} | {diff:.1e} |")
    lines.append(
        f"\nworst relative difference: masses and inertias {worst['mass']:.1e}, rest "
        f"normal forces {worst['load']:.1e}"
    )
    return lines


# (a) no-slip radii -----------------------------------------------------------------------------


def steady(s: Samples, start: float) -> dict:
    from twowheel_mj.physics.analysis import fit_circle

    w = s.t >= start
    rate = float(np.polyfit(s.t[w], s.pose[w, 2], 1)[0])
    fit = fit_circle(s.pose[w, :2])
    return {"radius": math.copysign(float(fit.radius), rate), "yaw_rate": rate,
            "speed": float(np.mean(s.v_forward[w]))}  # fmt: skip


def part_a(cache) -> tuple[list[str], list[dict]]:
    lines = ["| vehicle (V_L, V_R) m/s | R closed form (m) | R MuJoCo | R Drake | err MuJoCo % "
             "| err Drake % | MuJoCo vs Drake % | omega err MJ / DR % | V_P err MJ / DR % |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    out = []
    scale = 0.22 / 5.0  # the indoor robot's top speed over the paper's
    cases = [("paper", vl, vr) for vl, vr in ((2.0, 5.0), (0.0, 5.0), (-2.0, 5.0))]
    cases += [("indoor", scale * vl, scale * vr) for _, vl, vr in cases]
    for name, vl, vr in cases:
        p = vehicle(name, 1.0)
        radius = p.half_width * (vr + vl) / (vr - vl)
        rate = (vr - vl) / (2 * p.half_width)
        speed = (vr + vl) / 2
        ramp = max(abs(vl), abs(vr)) / p.accel_limit
        mj, dr, _ = run_both(p, vl, vr, ramp + 10.0, ramp, cache)
        a, b = steady(mj, ramp + 2.0), steady(dr, ramp + 2.0)
        e = lambda x, y: 100 * (x / y - 1)  # noqa: E731
        out.append({"vehicle": name, "v": (vl, vr), "mujoco": a, "drake": b, "radius": radius})
        lines.append(
            f"| {name} ({vl:.3g}, {vr:.3g}) | {radius:.4f} | {a['radius']:.4f} | "
            f"{b['radius']:.4f} | "
            f"{e(a['radius'], radius):+.3f} | {e(b['radius'], radius):+.3f} | "
            f"{e(a['radius'], b['radius']):+.3f} | {e(a['yaw_rate'], rate):+.3f} / "
            f"{e(b['yaw_rate'], rate):+.3f} | {e(a['speed'], speed):+.3f} / "
            f"{e(b['speed'], speed):+.3f} |"
        )  # fmt: skip
    return lines, out


# (b) slide onset -------------------------------------------------------------------------------


def onset(s: Samples, after: float = 0.5) -> list[tuple[float, float]]:
    """(time s, measured lateral acceleration m/s^2) when each wheel's slip first passes
    SLIP_THRESHOLD; the acceleration is the mean over the 5 samples up to the crossing (still
    gripping). (NaN, NaN) if never."""
    return _first_events(s, s.slip() > SLIP_THRESHOLD, after)


def flag_onset(s: Samples, after: float = 0.5) -> list[tuple[float, float]]:
    """As `onset`, at MuJoCo's own slide flag (``Trajectory.sliding``) instead of the slip
    threshold: where the Coulomb model first switched each wheel to sliding. Empty for a run
    without flags (Drake, the soft model)."""
    if s.sliding is None:
        return []
    return _first_events(s, s.sliding, after)


def _first_events(s: Samples, events: np.ndarray, after: float) -> list[tuple[float, float]]:
    """Per wheel, (time, lateral acceleration) of its first event (``events`` (N, 2) bool)
    after ``after`` s, the acceleration averaged over the 6 samples up to it; NaNs if none."""
    out = []
    for k in range(2):
        hits = np.flatnonzero(events[:, k] & (s.t > after))
        if not hits.size:
            out.append((math.nan, math.nan))
            continue
        i = int(hits[0])
        out.append((float(s.t[i]), float(np.mean(s.lateral_accel[max(i - 5, 0) : i + 1]))))
    return out


def first_onset(wheels: list[tuple[float, float]]) -> float:
    """Measured lateral acceleration at the earlier of the two wheels' crossings."""
    times = [t if math.isfinite(t) else math.inf for t, _ in wheels]
    k = int(np.argmin(times))
    return wheels[k][1]


def part_b(cache, names, frictions) -> tuple[list[str], dict]:
    lines = ["| vehicle | mu | inner-wheel pred. | load-split pred. | MuJoCo inner / outer | "
             "Drake inner / outer | first slide MJ / DR | MJ vs DR first (%) | "
             "MuJoCo slide flag inner / outer | MJ / DR max lift (mm) |",
             "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    out = {}
    for name in names:
        for mu in frictions:
            p = vehicle(name, mu)
            ramp = ONSET_RAMP[name]
            top = ONSET_TOP * inner_limit(p)
            vl, vr = speeds_for(p, top)
            mj, dr, _ = run_both(p, vl, vr, ramp, ramp, cache)
            a, b, flags = onset(mj), onset(dr), flag_onset(mj)
            out[(name, mu)] = {"mujoco": a, "drake": b, "mujoco_flag": flags}
            fa, fb = first_onset(a), first_onset(b)

            def cell(w):
                t, acc = w
                late = "" if not math.isfinite(t) else f" (t {t:.2f})"
                return f"{acc:.3f}{late}"

            lines.append(
                f"| {name} | {mu:g} | {inner_limit(p):.3f} | {load_limit(p):.3f} | "
                f"{cell(a[0])} / {cell(a[1])} | {cell(b[0])} / {cell(b[1])} | "
                f"{fa:.3f} / {fb:.3f} | {100 * (fa / fb - 1):+.1f} | "
                f"{' / '.join(cell(w) for w in flags) if flags else '-'} | "
                f"{1e3 * np.max(mj.lift):.1f} / {1e3 * np.max(dr.lift):.2f} |"
            )  # fmt: skip
    return lines, out


# (c) steady sliding ----------------------------------------------------------------------------


def part_c(cache, cases) -> tuple[list[str], list[dict]]:
    lines = ["| vehicle | mu | demand / mu g (1-f_c) | kinematic omega (rad/s) / V_P (m/s) | "
             "MuJoCo omega / V_P | Drake omega / V_P | omega MJ vs DR % | V_P MJ - DR (m/s) | "
             "V_P MJ vs DR % | MuJoCo flagged sliding L / R (share of window) | "
             "max lift MJ / DR (mm) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    out = []
    for name, mu, k in cases:
        p = vehicle(name, mu)
        vl, vr = speeds_for(p, k * load_limit(p))
        duration = RAMP_C + HOLD_C[name]
        mj, dr, _ = run_both(p, vl, vr, duration, RAMP_C, cache)

        def measure(s: Samples) -> tuple[float, float]:
            w = s.t >= s.t[-1] - STEADY_WINDOW
            rate = float(np.polyfit(s.t[w], s.pose[w, 2], 1)[0])
            path = np.sum(np.linalg.norm(np.diff(s.pose[w, :2], axis=0), axis=1))
            return rate, float(path / (s.t[w][-1] - s.t[w][0]))

        a, b = measure(mj), measure(dr)
        rate0, speed0 = (vr - vl) / (2 * p.half_width), (vr + vl) / 2
        window = mj.t >= mj.t[-1] - STEADY_WINDOW
        share = (np.mean(mj.sliding[window], axis=0) if mj.sliding is not None
                 else np.full(2, np.nan))  # fmt: skip
        out.append({"case": (name, mu, k), "mujoco": a, "drake": b, "kinematic": (rate0, speed0),
                    "mujoco_sliding_share": share})  # fmt: skip
        lines.append(
            f"| {name} | {mu:g} | {k:g} | {rate0:.3f} / {speed0:.3f} | {a[0]:.3f} / {a[1]:.3f} | "
            f"{b[0]:.3f} / {b[1]:.3f} | {100 * (a[0] / b[0] - 1):+.1f} | {a[1] - b[1]:+.3f} | "
            f"{100 * (a[1] / b[1] - 1):+.1f} | {share[0]:.2f} / {share[1]:.2f} | "
            f"{1e3 * np.max(mj.lift):.1f} / {1e3 * np.max(dr.lift):.2f} |"
        )  # fmt: skip
    return lines, out


# (d) lateral split ---------------------------------------------------------------------------


def mujoco_split(p, v_left, v_right, hold=3.0, window=1.0) -> dict:
    """Held at speed on MuJoCo: each wheel's mean (N, |F_t|, |F_t| / (mu N)) over the last
    ``window`` s, after every 2 ms physics step, and the share of those steps it was flagged
    sliding. A gripping wheel's friction is its contact's (``mj_contactForce``), a sliding one's
    the slide model's Coulomb force (``xfrc_applied``; its contact is then normal-only)."""
    import mujoco

    from twowheel_mj.physics.engines import SingleEngine
    from twowheel_mj.physics.vehicle import Vehicle

    veh = Vehicle.build(p)
    engine = SingleEngine(veh, max_wheel_lift=None)
    engine.settle((0.0, 0.0, 0.0))
    engine.set_motion(v_left, v_right)
    model, data = veh.model, engine.data
    geoms = [model.geom("left_wheel_collision").id, model.geom("right_wheel_collision").id]
    ids = {g: k for k, g in enumerate(geoms)}
    bodies = model.geom_bodyid[geoms]
    n = int(round(hold / model.opt.timestep))
    keep = int(round(window / model.opt.timestep))
    normal, tangent, lateral = np.zeros((keep, 2)), np.zeros((keep, 2)), np.zeros((keep, 2))
    sliding = np.zeros((keep, 2), dtype=bool)
    f = np.zeros(6)
    for step in range(n):
        engine.step(1)
        if step < n - keep:
            continue
        row = step - (n - keep)
        quat = data.qpos[3:7]
        theta = 2 * math.atan2(quat[3], quat[0])
        left_dir = np.array([-math.sin(theta), math.cos(theta), 0.0])
        world = np.zeros((2, 3))
        for i in range(data.ncon):
            c = data.contact[i]
            k = ids.get(int(c.geom[1]), ids.get(int(c.geom[0])))
            if k is None:
                continue
            mujoco.mj_contactForce(model, data, i, f)
            sign = 1.0 if int(c.geom[1]) in ids else -1.0  # force on geom[1] from geom[0]
            frame = c.frame.reshape(3, 3).T
            world[k] += sign * (frame[:, : c.dim] @ f[: c.dim])
        if engine.slide is not None:
            flags = engine.slide.sliding[0]
            sliding[row] = flags
            # The Coulomb force applied through the step just taken (zero on a gripping wheel).
            world[flags, :2] += data.xfrc_applied[bodies[flags], :2]
        normal[row] = world[:, 2]
        tangent[row] = np.linalg.norm(world[:, :2], axis=1)
        lateral[row] = world @ left_dir
    n_mean, t_mean = normal.mean(axis=0), tangent.mean(axis=0)
    return {"normal": n_mean, "friction": t_mean, "lateral": lateral.mean(axis=0),
            "use": t_mean / (p.friction * n_mean), "sliding": sliding.mean(axis=0)}  # fmt: skip


def drake_split(p, v_left, v_right, cache, hold=3.0, window=1.0, **kwargs) -> dict:
    key = drake_key(p, tuple(sorted(kwargs.items())))
    if key not in cache:
        cache[key] = se.DrakeVehicle.build(p, **kwargs)
    run = se.run_drake(p, v_left, v_right, hold, vehicle=cache[key], at_speed=True,
                       record_every=1)  # fmt: skip
    w = run.t >= hold - window
    normal = run.normal_force[w, :2].mean(axis=0)
    tangent = run.friction_magnitude[w].mean(axis=0)
    return {"normal": normal, "friction": tangent,
            "lateral": run.friction_force[w, :, 1].mean(axis=0),
            "use": tangent / (p.friction * normal), "sliding": np.full(2, np.nan)}  # fmt: skip


def part_d(cache, onsets, names, frictions) -> tuple[list[str], list[dict]]:
    lines = ["| vehicle | mu | demand (m/s^2) | engine | N inner / outer (N) "
             "| F_lat inner / outer (N) | F_lat inner share | use inner / outer "
             "| MuJoCo flagged sliding inner / outer |"
             " statics: equal split / load split use (inner) |",
             "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    out = []
    for name in names:
        for mu in frictions:
            p = vehicle(name, mu)
            measured = [first_onset(onsets[(name, mu)][e]) for e in ("mujoco", "drake")]
            measured = [v for v in measured if math.isfinite(v)]
            demand = SPLIT_FRACTION * (min(measured) if measured else inner_limit(p))
            vl, vr = speeds_for(p, demand)
            # Statics of the rigid vehicle: total lateral m a, load transfer m a h / (2L).
            m, h, L = p.total_mass, com_height(p), p.half_width
            n_in = p.wheel_load - m * demand * h / (2 * L)
            equal = m * demand / 2 / (mu * n_in)
            load_split = m * demand / (mu * 2 * p.wheel_load)
            results = {"MuJoCo": mujoco_split(p, vl, vr), "Drake": drake_split(p, vl, vr, cache)}
            if name == "paper" and mu == 0.6:
                results["Drake v_s=1e-4"] = drake_split(p, vl, vr, cache,
                                                        stiction_tolerance=1e-4)  # fmt: skip
            for engine, r in results.items():
                # Left turn: the left wheel (index 0) is the inner one.
                share = r["lateral"][0] / (r["lateral"][0] + r["lateral"][1])
                flagged = ("-" if np.isnan(r["sliding"]).all()
                           else f"{r['sliding'][0]:.2f} / {r['sliding'][1]:.2f}")  # fmt: skip
                out.append({"case": (name, mu, demand), "engine": engine,
                            **{k: np.asarray(v).tolist() for k, v in r.items()}})  # fmt: skip
                lines.append(
                    f"| {name} | {mu:g} | {demand:.3f} | {engine} | {r['normal'][0]:.4g} / "
                    f"{r['normal'][1]:.4g} | {r['lateral'][0]:.4g} / {r['lateral'][1]:.4g} | "
                    f"{share:.3f} | {r['use'][0]:.3f} / {r['use'][1]:.3f} | {flagged} | "
                    f"{equal:.3f} / {load_split:.3f} |"
                )  # fmt: skip
    return lines, out


def part_e(cache) -> list[str]:
    """Third opinion on (c)'s first case: Drake's TAMSI (non-convex, no relaxation) with the
    servo applied explicitly at a 0.25 ms step, beside kLagged (implicit servo, 1 ms)."""
    name, mu, k = CASES_C[0]
    p = vehicle(name, mu)
    vl, vr = speeds_for(p, k * load_limit(p))
    duration = RAMP_C + HOLD_C[name]
    lines = ["| Drake variant | step (ms) | omega (rad/s) | V_P (m/s) | max lift (mm) |",
             "|---|---|---|---|---|"]  # fmt: skip
    for label, kwargs in (("kLagged, implicit PD servo", {}),
                          ("TAMSI, explicit servo", dict(approximation="tamsi",
                                                         explicit_servo=True, timestep=2.5e-4)),
                          ("kSimilar, implicit PD servo", dict(approximation="similar")),
                          ("kSap, implicit PD servo", dict(approximation="sap"))):  # fmt: skip
        veh = se.DrakeVehicle.build(p, **kwargs)
        run = se.run_drake(p, vl, vr, duration, ramp=RAMP_C, vehicle=veh,
                           record_every=int(round(0.01 / veh.timestep)))  # fmt: skip
        s = from_drake(run, p)
        w = s.t >= s.t[-1] - STEADY_WINDOW
        rate = float(np.polyfit(s.t[w], s.pose[w, 2], 1)[0])
        path = np.sum(np.linalg.norm(np.diff(s.pose[w, :2], axis=0), axis=1)) / STEADY_WINDOW
        lines.append(f"| {label} | {veh.timestep * 1e3:g} | {rate:.3f} | {path:.3f} | "
                     f"{1e3 * np.max(run.lift):.2f} |")  # fmt: skip
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="mu = 0.6 only in (b)-(d)")
    parser.add_argument("--json", help="write the raw numbers here")
    parser.add_argument("--parts", default="0abcde", help="which parts to run (default all)")
    parser.add_argument(
        "--slide-model",
        choices=("coulomb", "soft"),
        default="coulomb",
        help="the MuJoCo vehicle's slide model (default the project's)",
    )
    args = parser.parse_args()
    global SLIDE_MODEL
    SLIDE_MODEL = args.slide_model
    frictions = (0.6,) if args.quick else FRICTIONS
    names = ("paper", "indoor")
    cache: dict = {}
    raw: dict = {}
    started = time.time()
    import mujoco

    print(f"MuJoCo {mujoco.__version__} (slide_model={SLIDE_MODEL!r}), Drake {_drake_version()}, "
          f"Drake step "
          f"{se.DEFAULT_TIMESTEP * 1e3:g} ms ({se.APPROXIMATION}), stiction tolerance "
          f"{se.DEFAULT_STICTION:g} m/s, slip threshold {SLIP_THRESHOLD:g} m/s\n")  # fmt: skip
    if "0" in args.parts:
        print("## (0) model check\n")
        print("\n".join(model_check()), "\n", flush=True)
    if "a" in args.parts:
        lines, raw["a"] = part_a(cache)
        print("## (a) no-slip radii, mu = 1 (errors in %)\n")
        print("\n".join(lines), "\n", flush=True)
    onsets = {}
    if "b" in args.parts or "d" in args.parts:
        lines, onsets = part_b(cache, names, frictions)
        raw["b"] = {f"{k[0]} {k[1]}": v for k, v in onsets.items()}
        print(f"## (b) slide onset: measured V_P omega (m/s^2) when a wheel's slip first passes "
              f"{SLIP_THRESHOLD:g} m/s (R = 2L, left turn: inner = left)\n")  # fmt: skip
        print("\n".join(lines), "\n", flush=True)
    if "c" in args.parts:
        cases = [c for c in CASES_C if c[1] in frictions]
        lines, raw["c"] = part_c(cache, cases)
        print(f"## (c) steady sliding (R = 2L; ramp {RAMP_C:g} s, mean over the last "
              f"{STEADY_WINDOW:g} s)\n")  # fmt: skip
        print("\n".join(lines), "\n", flush=True)
    if "d" in args.parts:
        lines, raw["d"] = part_d(cache, onsets, names, frictions)
        print(f"## (d) lateral-force split at {SPLIT_FRACTION:g}x the measured onset (steady, held "
              "3 s, mean of the last 1 s; use = |F_t| / (mu N))\n")  # fmt: skip
        print("\n".join(lines), "\n", flush=True)
    if "e" in args.parts:
        name, mu, k = CASES_C[0]
        print(f"## (e) Drake's contact approximations on (c)'s {name} mu = {mu:g}, {k:g}x case\n")
        print("\n".join(part_e(cache)), "\n", flush=True)
    print(f"total wall time {time.time() - started:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(raw, indent=1, default=_jsonable))


def _drake_version() -> str:
    try:
        from importlib.metadata import version

        return version("drake")
    except Exception:  # noqa: BLE001
        return "?"


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return str(value)


if __name__ == "__main__":
    main()
