"""The slide model's loop in C (`twowheel_mj.physics.slide_native`) equals its Python loop.

Bit for bit, not close: the C file computes every force, servo hold and grip / slide switch with
the same IEEE operations in the same order as `SlideFriction`'s Python floats, compiled without
fused multiply-adds. The single runs here slide, grip and slide again (the paper car at
mu = 0.3 and 0.47, step and ramp profiles, rolled and stepped); the batch's are in
``tests/test_batch_rolled.py``, which runs each case with both loops. A MuJoCo error inside the
C loop is a Python exception with MuJoCo's message, as in the Python loop, and a machine that
cannot build the C file runs the Python loop.
"""

from __future__ import annotations

import dataclasses
import os

import mujoco
import numpy as np
import pytest
from conftest import python_slide_loop, require_c_slide_loop

from twowheel_mj.physics import loop, rolled_batch, slide_native
from twowheel_mj.physics.engines import BatchEngine, SingleEngine
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import plan_run, run_plan
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.study import sweep

SLIPPERY = dataclasses.replace(VehicleParams.paper(), friction=0.3)
LONE = dataclasses.replace(VehicleParams.paper(), friction=0.47)  # the inner wheel lets go first


@pytest.fixture
def c_loop():
    require_c_slide_loop()


python_loop = python_slide_loop


@pytest.mark.parametrize("rolled", [True, False], ids=["rolled", "stepped"])
@pytest.mark.parametrize(
    ("case", "profile"),
    [
        (sweep.Case(1.0, 5.0, 2.0, SLIPPERY), "step"),  # slides at its start, grips, slides
        (sweep.Case(-1.0, 4.0, 2.0, SLIPPERY), "step"),
        (sweep.Case(2.0, 5.0, 3.0, LONE), "step"),
        (sweep.Case(2.0, 6.0, 3.0, SLIPPERY, ramp=1.0), "step"),  # slides during a staircase
        (sweep.Case(1.0, 6.0, 3.0, SLIPPERY), "ramp"),  # slides on the way up the ramp
    ],
    ids=["start", "backward-left", "lone-wheel", "staircase", "ramp"],
)
def test_a_sliding_run_in_c_equals_the_python_loop(case, profile, rolled, monkeypatch, c_loop):
    def run():
        vehicle = Vehicle.build(case.params)
        plan = plan_run(case.program(), vehicle, profile=profile, allow_saturation=True)
        return run_plan(plan, vehicle, max_wheel_lift=None, rolled=rolled)

    in_c = run()
    python_loop(monkeypatch)
    reference = run()
    assert reference.sliding.any() and not reference.sliding.all()  # it slides and grips
    for field in dataclasses.fields(Trajectory):
        x, y = getattr(reference, field.name), getattr(in_c, field.name)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(y, x, err_msg=field.name, strict=True)
        else:
            assert y == x, field.name


def test_a_mujoco_error_in_the_c_loop_is_a_python_error_with_mujocos_message(monkeypatch, c_loop):
    # An invalid integrator makes mj_step call mju_error; the C loop catches it per thread as
    # MuJoCo's bindings do (planted: no catch, and the process aborts).
    messages = []
    for native in (True, False):
        if not native:
            python_loop(monkeypatch)
        vehicle = Vehicle.build()
        engine = SingleEngine(vehicle)
        engine.settle((0.0, 0.0, 0.0))
        engine.slide.sliding[0, 0] = True  # the sliding branch: in C where it builds
        assert (engine.native is not None) == native
        vehicle.model.opt.integrator = 99
        with pytest.raises(mujoco.FatalError) as raised:
            engine.step(10)
        messages.append(str(raised.value))
    assert messages == ["mj_step: invalid integrator"] * 2


@pytest.mark.parametrize("drive", [loop.run, rolled_batch.run_batch_schedule])
def test_a_batch_run_that_raises_in_c_stops_alone_as_in_python(drive, monkeypatch, c_loop):
    outcomes = []
    for native in (True, False):
        if not native:
            python_loop(monkeypatch)
        engine = BatchEngine([Vehicle.build()] * 3, nthread=2)
        assert (engine.native is not None) == native
        engine.settle([(0.0, 0.0, 0.0)] * 3)
        engine.slide.models[1].opt.integrator = 99
        engine.batch.set_models(engine.slide.models)
        commands = np.array([[[1.0, 1.0], [1.0, 2.0], [2.0, 1.0]]])
        recording = drive(engine, Schedule(np.array([0, 500]), commands, np.array([0])),
                          record_every=5)  # fmt: skip
        outcomes.append((engine, recording))
    (in_c, recording), (reference, expected) = outcomes
    assert reference.status == ["ok", "error", "ok"]
    assert reference.message[1] == "mj_step: invalid integrator"
    assert in_c.status == reference.status and in_c.message == reference.message
    assert in_c.fail_time == reference.fail_time
    np.testing.assert_array_equal(in_c.n_recorded, reference.n_recorded)
    np.testing.assert_array_equal(recording.sensors[:, [0, 2]], expected.sensors[:, [0, 2]])


def test_without_a_compiler_the_python_loop_runs(monkeypatch, tmp_path, capfd):
    monkeypatch.setattr(slide_native, "_LOADED", [])
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("CC", "false")  # a compiler that fails
    assert slide_native.library() is None
    err = capfd.readouterr().err
    assert err.startswith("twowheel_mj: the C slide loop did not build") and err.count("\n") == 1
    assert not list(tmp_path.rglob("*.so"))  # nothing half-built left in the cache
    engine = SingleEngine(Vehicle.build(SLIPPERY))
    assert engine.native is None and engine.slide is not None


def test_the_c_loop_builds_into_an_empty_cache_and_can_be_turned_off(monkeypatch, tmp_path):
    if slide_native.compiler() is None and os.environ.get("TWOWHEEL_MJ_REQUIRE_NATIVE") != "1":
        pytest.skip("no C compiler here")
    monkeypatch.setattr(slide_native, "_LOADED", [])
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert slide_native.library() is not None
    assert len(list((tmp_path / "twowheel_mj").glob("slide_native_*.so"))) == 1
    monkeypatch.setattr(slide_native, "_LOADED", [])
    monkeypatch.setenv("TWOWHEEL_MJ_NATIVE", "0")
    assert slide_native.library() is None


def test_mujocos_warnings_still_reach_its_handler_from_the_c_loop(monkeypatch, c_loop):
    # A NaN command while a wheel slides: MuJoCo counts BADCTRL and passes its warning to the
    # process's handler (its console line and MUJOCO_LOG.TXT by default; here a recorder, as
    # the CLI installs a silent one) from inside the C loop as from the Python one (planted:
    # warnings not passed on by the C loop's log handler; the C run's was missing).
    seen: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(seen.append)
    try:
        for native in (True, False):
            if not native:
                python_loop(monkeypatch)
            engine = SingleEngine(Vehicle.build())
            engine.settle((0.0, 0.0, 0.0))
            engine.slide.sliding[0, 0] = True
            engine.set_ctrl(np.array([np.nan, 1.0]))
            engine.step(5)
            assert engine.data.warning.number[mujoco.mjtWarning.mjWARN_BADCTRL] == 5
            assert sum("Nan, Inf or huge value in CTRL" in line for line in seen) == (
                1 if native else 2
            )
    finally:
        mujoco.set_mju_user_warning(previous)


def test_a_missing_c_file_runs_the_python_loop(monkeypatch, tmp_path, capfd):
    from pathlib import Path

    monkeypatch.setattr(slide_native, "_LOADED", [])
    monkeypatch.setattr(slide_native, "_SOURCE", Path(tmp_path / "gone" / "slide_native.c"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert slide_native.library() is None
    assert capfd.readouterr().err.startswith("twowheel_mj: the C slide loop cannot be built")
