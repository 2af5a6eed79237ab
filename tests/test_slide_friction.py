"""Sliding wheels stay on the floor, their friction on the cone; a slide is a result.

The targets of `benchmarks/sliding.py` on one small case each (the benchmark runs the grid):
the paper car in a sliding R = 2L turn at mu = 0.3, started in its commanded motion.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest

from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.cli import main
from twowheel_mj.physics import slide_friction
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.study import sweep

GRAVITY = 9.81
MU = 0.3


def sliding_turn(model: str, duration: float = 2.0):
    """Twice the slide limit mu g (1 - f_c) at R = 2L, recorded every step."""
    params = dataclasses.replace(VehicleParams.paper(), friction=MU, slide_model=model)
    demand = 2.0 * MU * GRAVITY * (1.0 - params.caster_weight_share)
    radius = 2.0 * params.half_width
    speed = math.sqrt(demand * radius)
    rate = speed / radius
    segment = Segment(speed - rate * params.half_width, speed + rate * params.half_width, duration)
    vehicle = Vehicle.build(params)
    trajectory = simulate(
        Program((segment,), half_width=params.half_width), vehicle=vehicle, start="at-speed",
        end="at-speed", record_every=1, max_wheel_lift=None,
    )  # fmt: skip
    return vehicle, trajectory


@pytest.fixture(scope="module")
def coulomb():
    return sliding_turn("coulomb")


def test_sliding_wheels_stay_on_the_floor(coulomb):
    vehicle, trajectory = coulomb
    late = trajectory.t >= 0.5
    assert trajectory.sliding[late].all()  # it slides throughout
    normal = trajectory.normal_force[late]
    # Each wheel's normal force above zero in every sample (measured 100%; target 99%).
    assert np.all(normal[:, :2] > 0.0)
    # The three add up to m g within 2% in every sample (measured 1e-5 at worst).
    weight = vehicle.geometry.total_mass * GRAVITY
    assert np.all(np.abs(normal.sum(axis=1) / weight - 1.0) < 0.02)
    assert trajectory.lift[late].max() < 1e-4  # measured 0.2 um: no hop


def test_a_sliding_wheels_friction_is_on_its_cone(coulomb):
    # The Coulomb force is mu N of the step before: on the cone of the step's own N within 3%
    # (measured 0.9999-1.0001, 5th-95th percentile, and 0.9995-1.0005 at the extremes).
    _, trajectory = coulomb
    normal = trajectory.normal_force
    use = trajectory.sliding[1:] & (trajectory.t[1:, None] >= 0.5)
    assert np.all(normal[1:, :2][use] > 0.0)
    ratio = normal[:-1, :2][use] / normal[1:, :2][use]
    assert use.sum() > 1000
    assert np.all(np.abs(ratio - 1.0) < 0.03)


def test_the_soft_contact_hops_where_the_coulomb_model_holds():
    # The former model, on the same case: the sliding wheels leave the floor (measured: down in
    # 2.5% of the samples, 35 mm up), the failure the Coulomb model exists for.
    _, trajectory = sliding_turn("soft")
    late = trajectory.t >= 0.5
    assert trajectory.sliding is None
    assert np.mean(trajectory.normal_force[late, :2] > 0.0) < 0.5
    assert trajectory.lift[late].max() > 5e-3


def test_a_vehicle_reused_after_a_slide_grips_again(coulomb):
    # A run that ends sliding leaves its wheels' contact normal-only in the model; the next run
    # on the same vehicle must start gripping (it once inherited condim 1: no friction at all).
    vehicle, _ = coulomb
    program = Program((Segment(1.0, 1.0, 2.0),), half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle)
    assert not trajectory.sliding.any()
    assert trajectory.pose[-1, 0] == pytest.approx(2.0, abs=0.01)  # measured 2.0002 m


@pytest.mark.parametrize("few_rows", [slide_friction.FEW_ROWS, 0], ids=["floats", "arrays"])
def test_a_batch_slides_as_the_single_runs_do(few_rows, monkeypatch):
    # Bit for bit: the batch steps a sliding simulation one step at a time, as the single
    # engine does, and judges each simulation's wheels only at its own checks; the batch in the
    # slide model's few-rows float path and in its array path alike, against single runs in
    # the float path (planted: the array path's lone-slide rule reading a wheel's own state
    # for its partner's, or the float path's cone test on the other wheel's load: both fail).
    slippery = dataclasses.replace(VehicleParams.paper(), friction=MU)
    # The fourth: a turn whose inner wheel saturates first (the lone-slide rule decides).
    lone = dataclasses.replace(VehicleParams.paper(), friction=0.47)
    cases = [sweep.Case(1.0, 5.0, 2.0, slippery), sweep.Case(2.0, 2.5, 2.0, slippery),
             sweep.Case(-1.0, 4.0, 2.0, slippery), sweep.Case(2.0, 5.0, 3.0, lone)]  # fmt: skip
    alone = [simulate(case.program(), case.params, max_wheel_lift=None, profile="step",
                      allow_saturation=True) for case in cases]  # fmt: skip
    monkeypatch.setattr(slide_friction, "FEW_ROWS", few_rows)
    runs = sweep.run_cases(cases, nthread=2)
    # The first three slide at their staircase start (143 N m passes the 86 N m a wheel's
    # friction holds at mu = 0.3); all four at different times: the batch's per-simulation
    # stepping is used.
    assert all(run.trajectory.sliding.any() for run in runs)
    assert len({run.trajectory.sliding.sum() for run in runs}) == 4
    for run, single in zip(runs, alone, strict=True):
        np.testing.assert_array_equal(run.trajectory.pose, single.pose)
        np.testing.assert_array_equal(run.trajectory.sliding, single.sliding)


def test_drive_reports_a_slide_with_exit_0(tmp_path, capsys):
    vehicle = tmp_path / "mu03.json"
    vehicle.write_text(json.dumps({"friction": 0.3}))
    argv = ["drive", "--vehicle", str(vehicle), "--vl", "1", "--vr", "7", "--duration", "6"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    # measured: both wheels at 3.48 s (the right alone first under implicitfast)
    assert re.search(r"slid: (the (left|right) wheel|both wheels) at t = ", out)
    assert "run longer" not in out
    assert main([*argv, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["slid"] is True and result["slide"]["first"] in ("left", "right", "both")
    assert 3.0 < result["slide"]["time"] < 4.0  # measured 3.44 s: the ramp reaches the limit
    assert result["radius_measured"] > 3 * result["radius_analytic"]  # measured 12.2 for 2.4


def test_a_steady_torque_beyond_the_servo_limit_is_refused(capsys):
    # A 6 m/s spin needs 156 N m of steady wheel torque (m omega^2 d r / 2), the limit is 143.
    assert main(["drive", "--vl", "-6", "--vr", "6", "--duration", "3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "segments[0]" in err and "155.6 N m" in err and "143.1 N m" in err
    assert "--allow-saturation" in err
    argv = ["drive", "--vl", "-6", "--vr", "6", "--duration", "3", "--allow-saturation"]
    assert main([*argv, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["saturated"] is True and result["steady_torque"] == pytest.approx(155.56, 1e-3)
    assert main(argv) == 0
    assert "sat at their torque limit" in capsys.readouterr().out


def test_a_fast_spin_ramps_inside_the_servo_limit():
    # A 5.5 m/s spin holds 131 N m of the 143: the derived ramp (0.63 m/s^2, not 1.78) leaves
    # the end of the ramp room, so P stays put (measured 0.35 mm; 13 mm when the ramp
    # saturated both servos for 0.7 s).
    program = Program((Segment(-5.5, 5.5, 12.0),), half_width=1.8)
    trajectory = simulate(program, VehicleParams.paper(), end="at-speed")
    assert np.hypot(*trajectory.pose[-1, :2]) < 2e-3


def test_slip_and_force_against_mujocos_own_kinematics():
    # The slip velocity is worked out from qpos and qvel by hand (rotation, lever, spin): compare
    # it with MuJoCo's own velocity of the wheel's point on the floor (mj_jac), on a state with
    # every term awake (heading, roll and pitch, yaw, spin off the rolling speed). Then the
    # force: mu N against that slip, its torque that of the force at the contact point.
    import mujoco

    from twowheel_mj.physics.engines import SingleEngine

    params = dataclasses.replace(VehicleParams.paper(), friction=MU)
    vehicle = Vehicle.build(params)
    engine = SingleEngine(vehicle, max_wheel_lift=None)
    engine.settle((0.3, -0.2, 0.7))
    engine.set_motion(2.0, 5.0)
    model, data, index, slide = vehicle.model, engine.data, vehicle.index, engine.slide
    root = index.root_qvel_adr
    data.qvel[root + 3 : root + 5] = (0.05, -0.03)  # roll and pitch rates
    data.qvel[index.left_wheel_qvel_adr] += 1.5  # spinning 0.5 m/s faster than it rolls
    mujoco.mj_step(model, data, nstep=3)
    mujoco.mj_forward(model, data)
    sx, sy, height = slide.contact_slip(data.qpos[None], data.qvel[None])
    jacp = np.zeros((3, model.nv))
    for wheel, body in enumerate(slide.bodies):
        point = data.xpos[body] - np.array([0.0, 0.0, height[0, wheel]])
        mujoco.mj_jac(model, data, jacp, None, point, body)
        expected = jacp @ data.qvel
        np.testing.assert_allclose([sx[0, wheel], sy[0, wheel]], expected[:2], atol=1e-12)
    # Not a trivial zero: the spun wheel still slips 0.022 m/s after the servo's 3 steps (0.11
    # under implicitfast, whose contact solver did not see the servo's damping).
    assert np.hypot(sx[0, 0], sy[0, 0]) > 0.01
    slide.sliding[:] = True
    forces = slide.forces(data.qpos[None], data.qvel[None], data.sensordata[None])[0]
    normal = data.sensordata[slide.contact]
    for wheel in range(2):
        force, torque = forces[wheel, :3], forces[wheel, 3:]
        slip = np.array([sx[0, wheel], sy[0, wheel], 0.0])
        np.testing.assert_allclose(np.linalg.norm(force), MU * normal[wheel], rtol=1e-12)
        np.testing.assert_allclose(force, -MU * normal[wheel] * slip / np.linalg.norm(slip),
                                   rtol=1e-12, atol=1e-9)  # fmt: skip
        lever = np.array([0.0, 0.0, -height[0, wheel]])
        np.testing.assert_allclose(torque, np.cross(lever, force), rtol=1e-12, atol=1e-9)
