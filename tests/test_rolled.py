"""Open-loop runs rolled out in C (`twowheel_mj.physics.rolled`) equal the stepped loop bit for bit.

The stepped loop (`twowheel_mj.physics.loop.run`, ``run_plan(..., rolled=False)``) is the
reference: every field of the `Trajectory` must be equal, not close (the same ``mj_step`` calls
on the same inputs, warm start included), on the stadium and the bow-tie (ramp profile: a
command per physics step during the ramps), on a sliding turn (the chunks in which a wheel
starts to slide are rewound and stepped) and on runs that fault inside a chunk (the same sample
and message). Each test runs with the Coulomb slide model's loop in C (every chunk stepped
there as the stepped loop steps it, slides included) and in Python (``mujoco.rollout``, a
chunk in which a slide starts rewound and stepped); the reference is the Python stepped loop.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from conftest import python_slide_loop

from twowheel_mj.analytic.programs import bowtie, stadium
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics import rolled
from twowheel_mj.physics.engines import SingleEngine
from twowheel_mj.physics.loop import run
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import SimulationError, plan_run, run_plan
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle


def assert_same(stepped: Trajectory, rolled_out: Trajectory) -> None:
    for field in dataclasses.fields(Trajectory):
        a, b = getattr(stepped, field.name), getattr(rolled_out, field.name)
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            np.testing.assert_array_equal(b, a, err_msg=field.name, strict=True)
        else:
            assert b == a, field.name


def both(plan, vehicle, **kwargs) -> tuple[Trajectory, Trajectory]:
    """The stepped loop's trajectory with the slide model in Python (the reference), and the
    rolled-out one with the slide loop the test runs (`slide_loop`: in C or in Python)."""
    with pytest.MonkeyPatch.context() as patch:
        python_slide_loop(patch)
        reference = run_plan(plan, vehicle, rolled=False, **kwargs)
    return reference, run_plan(plan, vehicle, **kwargs)


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle.build()


@pytest.mark.parametrize(
    ("program", "options"),
    [
        (stadium(), {}),
        (stadium(), {"profile": "step"}),
        (bowtie(), {}),
        (bowtie(), {"record_every": 7}),
    ],  # fmt: skip
    ids=["stadium-ramp", "stadium-step", "bowtie-ramp", "bowtie-record-7"],
)
def test_rolled_out_equals_stepped(vehicle, program, options, slide_loop):
    record_every = options.pop("record_every", 5)
    plan = plan_run(program, vehicle, record_every=record_every, **options)
    assert_same(*both(plan, vehicle, record_every=record_every))


def test_a_sliding_turn_is_rewound_and_equals_stepped(monkeypatch, slide_loop):
    # The paper car at mu = 0.3 into a (1, 5) m/s turn on a step command: its staircase start
    # passes the torque a wheel's friction holds and both wheels slide (324 of 201 x 2 samples),
    # grip again and slide again. Every chunk in which a slide starts is rewound and stepped.
    params = dataclasses.replace(VehicleParams.paper(), friction=0.3)
    vehicle = Vehicle.build(params)
    program = Program((Segment(1.0, 5.0, 2.0),), half_width=params.half_width)
    plan = plan_run(program, vehicle, profile="step", allow_saturation=True)
    rewound = []
    stepped = rolled._Runner._stepped

    def counting(self, end):
        rewound.append(end)
        return stepped(self, end)

    monkeypatch.setattr(rolled._Runner, "_stepped", counting)
    reference, rolled_out = both(plan, vehicle, max_wheel_lift=None)
    assert reference.sliding.sum() == 324  # it slides
    if slide_loop == "Python":
        assert len(rewound) >= 1  # and the slide was stepped, not rolled
    else:  # in C, slides and all: nothing rewound
        assert not rewound
    assert_same(reference, rolled_out)


def test_a_slide_starting_late_in_a_chunk_is_rewound_there(monkeypatch, slide_loop):
    # A 10 ms chunk at a time: many chunks, the slide starting in one that began gripping.
    params = dataclasses.replace(VehicleParams.paper(), friction=0.3)
    vehicle = Vehicle.build(params)
    program = Program((Segment(0.0, 0.0, 0.3), Segment(1.0, 5.0, 1.0)),
                      half_width=params.half_width)  # fmt: skip
    plan = plan_run(program, vehicle, profile="step", allow_saturation=True)
    with pytest.MonkeyPatch.context() as patch:
        python_slide_loop(patch)
        reference = run_plan(plan, vehicle, rolled=False, max_wheel_lift=None)
    engine_run = rolled.run_schedule

    def small_chunks(engine, schedule, *, record_every):
        return engine_run(engine, schedule, record_every=record_every, chunk_steps=40)

    monkeypatch.setattr("twowheel_mj.physics.sim.run_schedule", small_chunks)
    rolled_out = run_plan(plan, vehicle, max_wheel_lift=None)
    assert reference.sliding.any()
    assert_same(reference, rolled_out)


def test_a_slide_starting_during_a_ramp_equals_stepped(slide_loop):
    # A ramp into twice the slide limit mu g (1 - f_c) at R = 2L (the paper car at mu = 0.3,
    # test_slide_friction's turn, from rest): the wheels let go during the ramp, where the
    # stepped loop judges the slide after every one-step piece, between samples (413 sliding
    # wheel-samples of 570; 420 under the former implicitfast integrator).
    params = dataclasses.replace(VehicleParams.paper(), friction=0.3)
    limit = 2.0 * 0.3 * 9.81 * (1.0 - params.caster_weight_share)
    radius = 2.0 * params.half_width
    speed = math.sqrt(limit * radius)
    rate = speed / radius
    turn = Segment(speed - rate * params.half_width, speed + rate * params.half_width, 3.0)
    vehicle = Vehicle.build(params)
    plan = plan_run(Program((turn,), half_width=params.half_width), vehicle, end="at-speed",
                    allow_saturation=True)  # fmt: skip
    reference, rolled_out = both(plan, vehicle, max_wheel_lift=None)
    assert reference.sliding.sum() == 413
    assert_same(reference, rolled_out)


def outcome(plan, vehicle, *, rolled_out: bool) -> tuple[str, float, int]:
    with pytest.raises(SimulationError) as caught:
        run_plan(plan, vehicle, rolled=rolled_out)
    return str(caught.value), caught.value.time, caught.value.segment


@pytest.mark.parametrize("slide_model", ["soft", "coulomb"])
def test_a_lift_inside_a_chunk_stops_at_the_same_sample_with_the_same_message(
    slide_model, slide_loop
):
    # The tipping vehicle of test_sim: the inner wheel lifts during the ramp, inside the first
    # 2 s chunk. Under the soft contact the rolled chunk's own check finds it; under the
    # Coulomb model the lifted wheel starts a slide first (it lands sliding), so that chunk is
    # rewound and the stepped loop finds it.
    vehicle = Vehicle.build(VehicleParams(com_height=4.0, slide_model=slide_model))
    plan = plan_run(Program((Segment(0.0, 7.0, 6.0),), half_width=1.8), vehicle)
    stepped = outcome(plan, vehicle, rolled_out=False)
    assert "left the ground" in stepped[0]
    assert outcome(plan, vehicle, rolled_out=True) == stepped


def test_a_warning_inside_a_chunk_stops_at_the_same_block_with_the_same_message(slide_loop):
    # A NaN command from step 600 (1.2 s, the middle of the first 2 s chunk): MuJoCo counts
    # BADCTRL there; the chunk is rewound and stepped, so the warning is named with the window
    # of the stepped loop's check block (1.008 to 1.498 s), not the chunk's.
    schedule = Schedule(np.array([0, 600, 1700]), np.array([[1.0, 1.0], [np.nan, np.nan]]),
                        np.array([0, 1]))  # fmt: skip
    outcomes = []
    vehicle = Vehicle.build()
    for drive in (run, rolled.run_schedule):
        engine = SingleEngine(vehicle)
        engine.settle((0.0, 0.0, 0.0))
        with pytest.raises(SimulationError) as caught:
            drive(engine, dataclasses.replace(schedule), record_every=5)
        outcomes.append((str(caught.value), caught.value.time, caught.value.segment))
    assert "BADCTRL (between t = 1.008 and 1.498 s)" in outcomes[0][0]
    assert outcomes[1] == outcomes[0]


def test_a_mujoco_error_inside_a_chunk_raises_as_the_stepped_loop_does(slide_loop):
    # An invalid integrator: every mj_step calls mju_error. The chunk is set back and the
    # stepped way raises MuJoCo's own error, as the stepped loop does (planted: the C loop's
    # "raised" taken for a finished chunk; the run came back with zero sensors).
    outcomes = []
    for drive in (run, rolled.run_schedule):
        vehicle = Vehicle.build()
        engine = SingleEngine(vehicle)
        engine.settle((0.0, 0.0, 0.0))
        vehicle.model.opt.integrator = 99
        schedule = Schedule(np.array([0, 600, 1700]), np.array([[1.0, 1.0], [2.0, 2.0]]),
                            np.array([0, 1]))  # fmt: skip
        with pytest.raises(mujoco.FatalError) as caught:
            drive(engine, schedule, record_every=5)
        outcomes.append(str(caught.value))
    assert outcomes == ["mj_step: invalid integrator"] * 2
