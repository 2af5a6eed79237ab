"""The Drake second engine against MuJoCo and the closed form, on a no-slip turn and a slide.

Skipped without pydrake (the optional extra ``twowheel-mj[drake]``, not in the ``test`` extra: too
heavy for CI); the message of the missing extra is checked either way. The full comparison is
``benchmarks/cross_engine.py`` (docs/cross_engine.md).
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
import pytest

from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics.analysis import fit_circle
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import simulate
from twowheel_mj.study import second_engine

SKIP_REASON = "the Drake second engine needs pydrake: pip install 'twowheel-mj[drake]'"

NO_SLIP_TOLERANCE = 1e-3
"""No-slip radius against the closed form (relative): docs/cross_engine.md's target; both
engines measure <= 0.035% (Drake's regularised friction creeps up to v_s = 1 mm/s)."""

SLIDE_TOLERANCE = 0.10
"""Steady sliding yaw rate, MuJoCo against Drake (relative): docs/cross_engine.md's target."""


@pytest.fixture(scope="module")
def drake():
    return pytest.importorskip("pydrake", reason=SKIP_REASON)


def mujoco_run(params: VehicleParams, v_left: float, v_right: float, hold: float, ramp: float):
    """MuJoCo: ramp to (V_L, V_R) (m/s) over ``ramp`` s and hold about ``hold`` s more."""
    program = Program((Segment(v_left, v_right, hold + ramp / 2),), half_width=params.half_width)
    top = max(abs(v_left), abs(v_right))
    return simulate(program, params, max_wheel_lift=None, end="at-speed", max_accel=top / ramp)


def steady(t: np.ndarray, pose: np.ndarray, start: float) -> tuple[float, float]:
    """(signed circle-fit radius m, yaw rate rad/s) of the samples from ``start`` s on."""
    w = t >= start
    rate = float(np.polyfit(t[w], pose[w, 2], 1)[0])
    return math.copysign(float(fit_circle(pose[w, :2]).radius), rate), rate


def test_missing_pydrake_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pydrake", None)  # import pydrake -> ImportError
    with pytest.raises(ImportError, match=r"pip install 'twowheel-mj\[drake\]'"):
        second_engine.DrakeVehicle.build(VehicleParams.paper())


def test_no_slip_turn_both_engines_on_the_closed_form(drake):
    """The paper car's (0, 5) m/s turn at mu = 1: R = L (V_R + V_L) / (V_R - V_L) = L."""
    params = VehicleParams.paper()
    v_left, v_right, ramp, hold = 0.0, 5.0, 1.0, 3.0
    radius = params.half_width * (v_right + v_left) / (v_right - v_left)
    mj = mujoco_run(params, v_left, v_right, hold, ramp)
    dr = second_engine.run_drake(params, v_left, v_right, float(mj.t[-1]), ramp=ramp)
    r_mj, _ = steady(mj.t, mj.pose, ramp + 1.0)
    r_dr, _ = steady(dr.t, dr.pose, ramp + 1.0)
    assert r_mj == pytest.approx(radius, rel=NO_SLIP_TOLERANCE)
    assert r_dr == pytest.approx(radius, rel=NO_SLIP_TOLERANCE)
    assert np.max(dr.slip_speed[dr.t > ramp + 1.0]) < 0.01  # gripping: creep, no slide


def test_sliding_spin_yaw_rate_agrees(drake):
    """The indoor robot at 3x its slide limit mu g (1 - f_c), mu = 0.6, R = 2L: both engines end
    spinning about a point near P, the servos at their torque limit (docs/cross_engine.md (c):
    9.77 against 9.79 rad/s over a 10 s hold; here a shorter one)."""
    params = dataclasses.replace(VehicleParams.indoor(), friction=0.6, max_wheel_speed=80.0)
    limit = params.friction * second_engine.GRAVITY * (1 - params.caster_weight_share)
    v_p = math.sqrt(3.0 * limit * 2 * params.half_width)  # a = V_P^2 / R, R = 2L
    v_left, v_right, ramp, hold = 0.5 * v_p, 1.5 * v_p, 2.0, 4.0
    mj = mujoco_run(params, v_left, v_right, hold, ramp)
    dr = second_engine.run_drake(params, v_left, v_right, float(mj.t[-1]), ramp=ramp)
    start = float(mj.t[-1]) - 2.0
    rate_mj = float(np.polyfit(mj.t[mj.t >= start], mj.pose[mj.t >= start, 2], 1)[0])
    rate_dr = float(np.polyfit(dr.t[dr.t >= start], dr.pose[dr.t >= start, 2], 1)[0])
    kinematic = (v_right - v_left) / (2 * params.half_width)
    assert mj.sliding[mj.t >= start].all()  # MuJoCo's Coulomb model: both wheels slide
    assert rate_mj > 1.1 * kinematic  # a slide, not the commanded turn
    assert rate_mj == pytest.approx(rate_dr, rel=SLIDE_TOLERANCE)
    # Coulomb: a sliding wheel's friction is mu N (Drake's regularisation: slip >> v_s).
    use = dr.friction_use[dr.t >= start]
    assert np.median(use, axis=0) == pytest.approx([1.0, 1.0], abs=0.01)
