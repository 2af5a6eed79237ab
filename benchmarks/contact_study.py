"""Measures how closely the MuJoCo vehicle follows the paper's kinematics under contact choices.

For each contact configuration (wheel collision shape, friction cone, impratio, solref/solimp,
timestep) it drives the paper's constant-speed cases with a plain loop (ctrl = V / r on both
servos), fits a circle to the axle midpoint after the start transient and compares radius, yaw
rate and centre speed with eqs (5)-(7). It also measures spin-in-place drift, straight-line
heading drift, halt drift, rest penetration, MuJoCo warnings and the bare ``mj_step`` speed.

Run from the repository root::

    python benchmarks/contact_study.py            # all configurations, ~1 min on one core
    python benchmarks/contact_study.py --detail   # also the per-case table of every config

The results are written up in ``docs/contact_model.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import mujoco
import numpy as np

from twowheel_mj.physics.names import VehicleIndex
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.spec import make_model
from twowheel_mj.physics.vehicle import read_geometry

# The paper's cases (V_L, V_R) in m/s: section IV with L = 1.8 m.
TURNS = [(-2.0, 5.0), (0.0, 5.0), (2.0, 5.0), (4.0, 5.0), (4.5, 5.0)]
TURNS += [(2.0, -1.0), (2.0, 0.0), (2.0, 1.0), (2.0, 3.0)]
SPIN = (1.0, -1.0)  # V_L = 1, V_R = -1: clockwise spin in place.
SPIN_TOO = (2.0, -2.0)  # V_L = 2, V_R = -2 from the V_L = 2 series: also a spin.
STRAIGHT = (1.0, 1.0)

SETTLE_S = 0.5  # at rest before the servos start: lets the contacts reach equilibrium.
TRANSIENT_S = 3.0  # speed-loop transient (time constant ~0.07 s) plus the turn-in; excluded.
MIN_FIT_S = 12.0  # shortest fitted window: several radians on every paper turn but the widest.
MAX_FIT_S = 40.0  # longest window: ~0.9 turn of the widest paper circle (R = 34.2 m).
SAMPLE_EVERY = 5  # record every 5th step (10 ms at 2 ms): ample for a circle fit.


@dataclasses.dataclass(frozen=True)
class Run:
    """Samples of one run. Shapes (n,): t (s), x, y (axle midpoint, m), yaw (rad, unwrapped)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    warnings: int
    penetration: float  # deepest wheel/caster penetration seen after settling (m)


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def drive(model: mujoco.MjModel, v_l: float, v_r: float, duration: float) -> Run:
    """Settles at rest, then drives both servos at ctrl = V / r for ``duration`` seconds."""
    ix = VehicleIndex.from_model(model)
    r = read_geometry(model).wheel_radius
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=round(SETTLE_S / model.opt.timestep))
    data.ctrl[ix.left_motor] = v_l / r
    data.ctrl[ix.right_motor] = v_r / r
    n = round(duration / model.opt.timestep) // SAMPLE_EVERY
    t, x, y, yaw = (np.empty(n) for _ in range(4))
    qa = ix.root_qpos_adr
    pen = 0.0
    t0 = data.time
    for k in range(n):
        mujoco.mj_step(model, data, nstep=SAMPLE_EVERY)
        t[k] = data.time - t0
        x[k], y[k] = data.site_xpos[ix.axle_site, :2]
        yaw[k] = _yaw(data.qpos[qa + 3 : qa + 7])
        if data.ncon:
            pen = max(pen, -float(data.contact.dist[: data.ncon].min()))
    warnings = sum(int(w.number) for w in data.warning)
    return Run(t, x, y, np.unwrap(yaw), warnings, pen)


def fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Algebraic (Kasa) circle fit. Returns centre x, centre y, radius (m), RMS radial residual."""
    a = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    c, *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = c[0] / 2, c[1] / 2
    radius = math.sqrt(c[2] + cx * cx + cy * cy)
    resid = np.hypot(x - cx, y - cy) - radius
    return cx, cy, radius, float(np.sqrt(np.mean(resid**2)))


@dataclasses.dataclass(frozen=True)
class TurnResult:
    v_l: float
    v_r: float
    r_analytic: float
    radius_err: float  # |R_meas / R_analytic - 1|
    yaw_rate_err: float  # |omega_meas / omega - 1|
    speed_err: float  # |V_meas / |V_P| - 1|
    residual: float  # RMS radial residual of the circle fit (m)
    lat_accel: float  # V_P^2 / |R| (m/s^2)
    no_slip: bool  # lat_accel below half of mu g (1 - f_c)
    warnings: int


def turn(model: mujoco.MjModel, v_l: float, v_r: float) -> TurnResult:
    g = read_geometry(model)
    half = g.half_width
    v_p, omega = (v_r + v_l) / 2, (v_r - v_l) / (2 * half)
    r_an = v_p / omega
    fit_s = min(max(2 * math.pi / abs(omega), MIN_FIT_S), MAX_FIT_S)
    run = drive(model, v_l, v_r, TRANSIENT_S + fit_s)
    keep = run.t >= TRANSIENT_S
    t, x, y, yaw = run.t[keep], run.x[keep], run.y[keep], run.yaw[keep]
    omega_meas = float(np.polyfit(t, yaw, 1)[0])
    _, _, radius, resid = fit_circle(x, y)
    path = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    speed = path / (t[-1] - t[0])
    lat = v_p * v_p / abs(r_an)
    return TurnResult(
        v_l=v_l,
        v_r=v_r,
        r_analytic=r_an,
        radius_err=abs(math.copysign(radius, omega_meas) / r_an - 1),
        yaw_rate_err=abs(omega_meas / omega - 1),
        speed_err=abs(speed / abs(v_p) - 1),
        residual=resid,
        lat_accel=lat,
        no_slip=lat < 0.5 * g.lateral_accel_limit,
        warnings=run.warnings,
    )


def spin(model: mujoco.MjModel, v_l: float, v_r: float) -> tuple[float, float, int]:
    """Spin in place. Returns yaw-rate error, axle-point drift per turn (m), warnings."""
    half = read_geometry(model).half_width
    omega = (v_r - v_l) / (2 * half)
    period = 2 * math.pi / abs(omega)
    run = drive(model, v_l, v_r, TRANSIENT_S + 2 * period)
    keep = run.t >= TRANSIENT_S
    t, x, y, yaw = run.t[keep], run.x[keep], run.y[keep], run.yaw[keep]
    omega_meas = float(np.polyfit(t, yaw, 1)[0])
    k1 = int(np.searchsorted(t, t[0] + period))
    drift = float(np.hypot(x[k1] - x[0], y[k1] - y[0]))
    return abs(omega_meas / omega - 1), drift, run.warnings


def straight(model: mujoco.MjModel) -> tuple[float, float, float, int]:
    """20 m at 1 m/s. Returns heading drift (deg), lateral drift (m), speed error, warnings."""
    v = STRAIGHT[0]
    run = drive(model, v, v, 20.0 / v + 1.0)
    keep = run.t >= TRANSIENT_S
    speed = float(np.polyfit(run.t[keep], run.x[keep], 1)[0])
    return (
        math.degrees(abs(run.yaw[-1] - run.yaw[0])),
        float(abs(run.y[-1] - run.y[0])),
        abs(speed / v - 1),
        run.warnings,
    )


def halt(model: mujoco.MjModel) -> tuple[float, int]:
    """10 s with ctrl = 0 from the compiled pose. Returns xy drift of the axle point (m)."""
    ix = VehicleIndex.from_model(model)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    p0 = data.site_xpos[ix.axle_site, :2].copy()
    mujoco.mj_step(model, data, nstep=round(10.0 / model.opt.timestep))
    drift = float(np.linalg.norm(data.site_xpos[ix.axle_site, :2] - p0))
    return drift, sum(int(w.number) for w in data.warning)


def rest_penetration(model: mujoco.MjModel) -> float:
    """Mean wheel-floor penetration after 2 s at rest (m)."""
    ix = VehicleIndex.from_model(model)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=round(2.0 / model.opt.timestep))
    wheels = {ix.left_wheel_geom, ix.right_wheel_geom}
    d = [-c.dist for c in data.contact[: data.ncon] if {c.geom1, c.geom2} & wheels]
    return float(np.mean(d))


def realtime_factor(model: mujoco.MjModel, *, steps: int = 20000) -> float:
    """Simulated / wall time of a bare Python ``mj_step`` loop while turning (one core)."""
    ix = VehicleIndex.from_model(model)
    data = mujoco.MjData(model)
    r = read_geometry(model).wheel_radius
    data.ctrl[ix.left_motor], data.ctrl[ix.right_motor] = 2.0 / r, 5.0 / r
    mujoco.mj_step(model, data, nstep=500)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps * model.opt.timestep / (time.perf_counter() - start)


DEFAULT = VehicleParams.paper()
MUJOCO_SOLREF, MUJOCO_SOLIMP = (0.02, 1.0), (0.9, 0.95, 0.001)
CONFIGS: dict[str, VehicleParams] = {
    "default (sphere, elliptic, impratio 10, solref 0.004, kv 2e4)": DEFAULT,
    "kv 200": dataclasses.replace(DEFAULT, actuator_kv=200.0),
    "kv 2000": dataclasses.replace(DEFAULT, actuator_kv=2000.0),
    "cylinder wheel": dataclasses.replace(DEFAULT, wheel_geom="cylinder"),
    "ellipsoid wheel": dataclasses.replace(DEFAULT, wheel_geom="ellipsoid"),
    "pyramidal cone": dataclasses.replace(DEFAULT, cone="pyramidal"),
    "pyramidal, impratio 1": dataclasses.replace(DEFAULT, cone="pyramidal", impratio=1.0),
    "elliptic, impratio 1": dataclasses.replace(DEFAULT, impratio=1.0),
    "elliptic, impratio 100": dataclasses.replace(DEFAULT, impratio=100.0),
    "MuJoCo solref/solimp": dataclasses.replace(
        DEFAULT, solref=MUJOCO_SOLREF, solimp=MUJOCO_SOLIMP
    ),
    "solref 0.01": dataclasses.replace(DEFAULT, solref=(0.01, 1.0)),
    "timestep 1 ms": dataclasses.replace(DEFAULT, timestep=0.001),
    "timestep 4 ms, solref 0.008": dataclasses.replace(
        DEFAULT, timestep=0.004, solref=(0.008, 1.0)
    ),
    "friction 0.4 (slip regime)": dataclasses.replace(DEFAULT, friction=0.4),
    "all MuJoCo defaults (cylinder, kv 2e4)": dataclasses.replace(
        DEFAULT,
        wheel_geom="cylinder",
        cone="pyramidal",
        impratio=1.0,
        solref=MUJOCO_SOLREF,
        solimp=MUJOCO_SOLIMP,
    ),
}


def _pct(v: float) -> str:
    return f"{100 * v:.3f}"


def study(name: str, params: VehicleParams, *, detail: bool) -> list[str]:
    model = make_model(params)
    turns = [turn(model, v_l, v_r) for v_l, v_r in TURNS]
    ok = [r for r in turns if r.no_slip]
    spins = [spin(model, *SPIN), spin(model, *SPIN_TOO)]
    head, lat, sp_err, w_straight = straight(model)
    halt_drift, w_halt = halt(model)
    warnings = sum(r.warnings for r in turns) + sum(s[2] for s in spins) + w_straight + w_halt
    radius = [r.radius_err for r in ok]
    row = [
        name,
        _pct(float(np.median(radius))),
        _pct(max(radius)),
        _pct(max(r.yaw_rate_err for r in ok)),
        _pct(max(r.speed_err for r in ok)),
        f"{1000 * max(r.residual for r in ok):.2f}",
        _pct(max(s[0] for s in spins)),
        f"{100 * max(s[1] for s in spins):.3f}",
        f"{head:.4f}",
        f"{1000 * halt_drift:.4f}",
        f"{1e6 * rest_penetration(model):.1f}",
        str(warnings),
        f"{realtime_factor(model):.0f}",
    ]
    lines = ["| " + " | ".join(row) + " |"]
    if detail:
        lines.append(f"\n{name}: per case (no-slip: V_P^2/|R| < 0.5 mu g (1 - f_c))\n")
        lines.append(
            "| V_L | V_R | R (m) | V_P^2/R (m/s^2) | no-slip | radius err % | yaw-rate err % "
            "| speed err % |"
        )
        lines.append("|---|---|---|---|---|---|---|---|")
        for r in turns:
            lines.append(
                f"| {r.v_l:g} | {r.v_r:g} | {r.r_analytic:.3f} | {r.lat_accel:.2f} | "
                f"{'yes' if r.no_slip else 'no'} | {_pct(r.radius_err)} | "
                f"{_pct(r.yaw_rate_err)} | {_pct(r.speed_err)} |"
            )
        for (v_l, v_r), (yerr, drift, _) in zip((SPIN, SPIN_TOO), spins, strict=True):
            lines.append(
                f"| {v_l:g} | {v_r:g} | 0 (spin) | - | - | drift {100 * drift:.3f} cm/turn | "
                f"{_pct(yerr)} | - |"
            )
        lines.append(
            f"| 1 | 1 | inf | 0 | yes | heading {head:.4f} deg, lateral {1000 * lat:.3f} mm "
            f"over 20 m | - | {_pct(sp_err)} |\n"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--detail", action="store_true", help="per-case table for every config")
    parser.add_argument("--only", help="run only configs whose name contains this text")
    args = parser.parse_args()
    print(f"MuJoCo {mujoco.__version__}; paper vehicle L = {DEFAULT.half_width} m;")
    print("errors in %, over the no-slip turns (spins and straight separately).\n")
    header = [
        "config",
        "radius err median %",
        "radius err max %",
        "yaw-rate err max %",
        "speed err max %",
        "circle resid max (mm)",
        "spin yaw-rate err %",
        "spin drift (cm/turn)",
        "straight heading drift (deg/20 m)",
        "halt drift (mm/10 s)",
        "rest penetration (um)",
        "warnings",
        "real-time factor",
    ]
    details: list[str] = []
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for name, params in CONFIGS.items():
        if args.only and args.only not in name:
            continue
        lines = study(name, params, detail=args.detail or name.startswith(("default", "friction")))
        print(lines[0], flush=True)
        details += lines[1:]
    print("\n".join(details))


if __name__ == "__main__":
    main()
