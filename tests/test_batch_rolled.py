"""The batch runner rolled out in C (`twowheel_mj.physics.rolled_batch`) equals the stepped batch.

The stepped batch (`twowheel_mj.physics.loop.run` on a `BatchEngine`, ``run_cases(...,
rolled=False)``) is the reference, and ``tests/test_sweep.py`` ties it to `simulate`: every
field of every `RunResult` must be equal, not close (the same ``mj_step`` calls on the same
inputs, warm start included). One batch holds normal runs, a run that slides (its chunks in
which a slide starts go on the stepped way from their last clean sample), runs that flip inside
a chunk (found in the rolled samples under the soft contact, by the stepped way under the
Coulomb model, whose lifted wheel lands sliding first) and, at the engine, a run in which MuJoCo
warns inside a chunk (the same sample, status and message).

Each test runs twice: with the slide model's loop in C (`twowheel_mj.physics.slide_native`: a
chunk of every run stepped as the stepped loop steps it) and in Python (``mujoco.batch``'s
rollout, slides stepped from their last clean sample); the reference is the stepped batch of the
Python loop in both.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import python_slide_loop

from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.physics import loop, rolled_batch
from twowheel_mj.physics.engines import BatchEngine
from twowheel_mj.physics.loop import Recording
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import plan_run
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.study import batch, sweep


def assert_same_runs(stepped, rolled_out) -> None:
    assert len(rolled_out) == len(stepped)
    for a, b in zip(stepped, rolled_out, strict=True):
        assert (b.case, b.status, b.message) == (a.case, a.status, a.message)
        assert b.fail_time == a.fail_time or (math.isnan(a.fail_time) and math.isnan(b.fail_time))
        assert (a.trajectory is None) == (b.trajectory is None)
        if a.trajectory is None:
            continue
        for field in dataclasses.fields(Trajectory):
            x, y = getattr(a.trajectory, field.name), getattr(b.trajectory, field.name)
            if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
                np.testing.assert_array_equal(y, x, err_msg=field.name, strict=True)
            else:
                assert y == x, field.name


@pytest.fixture(scope="module")
def cases() -> list[sweep.Case]:
    slippery = dataclasses.replace(VehicleParams.paper(), friction=0.3)
    tall = VehicleParams(com_height=3.0, friction=2.0)  # flips: at 2.958 s, 2.848 s if soft
    return [
        sweep.Case(2.0, 5.0, 3.0, VehicleParams()),
        sweep.Case(1.0, 5.0, 3.0, slippery),  # slides at its start, grips, slides again
        sweep.Case(0.0, 9.0, 3.0, tall),
        sweep.Case(0.0, 9.0, 3.0, dataclasses.replace(tall, slide_model="soft")),
        sweep.Case(-1.0, 4.0, 3.0, VehicleParams(wheel_geom="cylinder")),
        sweep.Case(1.0, 3.0, 3.0, VehicleParams(), ramp=1.0),  # a staircase: 20 pieces
        sweep.Case(2.0, 6.0, 3.0, slippery, ramp=1.0),  # slides during the ramp
    ]


@pytest.fixture(scope="module")
def stepped(cases):
    runs = {}

    def reference(every: int):
        if every not in runs:
            with pytest.MonkeyPatch.context() as patch:
                python_slide_loop(patch)
                runs[every] = batch.run_cases(cases, nthread=2, rolled=False, record_every=every)
        return runs[every]

    return reference


@pytest.mark.parametrize(
    ("chunk_steps", "record_every"), [(rolled_batch.BATCH_CHUNK_STEPS, 5), (40, 7)]
)
def test_a_rolled_batch_equals_the_stepped_one(
    monkeypatch, cases, stepped, chunk_steps, record_every, slide_loop
):
    # 40 steps: many chunks, slides starting and flips found in chunks that began clean; every
    # 7 steps, the staircase's 25-step pieces end between samples (slides judged there too).
    stepped = stepped(record_every)
    calls = {"rolled": 0, "joined": 0, "rolled_flip": 0}
    rolled, stepped_way = rolled_batch._BatchRunner._rolled, rolled_batch._BatchRunner._stepped
    run = rolled_batch.run_batch_schedule

    def counting_rolled(self, ids, *args):
        calls["rolled"] += 1
        alive = self.engine.alive[ids].copy()
        joins = rolled(self, ids, *args)
        calls["rolled_flip"] += int(np.sum(alive & ~self.engine.alive[ids]))
        return joins

    def counting_stepped(self, joins, *args):
        calls["joined"] += sum(step > args[0] for step in joins.values())
        return stepped_way(self, joins, *args)

    def chunked(engine, schedule, **kwargs):
        return run(engine, schedule, **kwargs, chunk_steps=chunk_steps)

    def counting_native(self, ids, *args):
        calls["native"] += 1
        alive = self.engine.alive[ids].copy()
        joins = native(self, ids, *args)
        calls["native_flip"] += int(np.sum(alive & ~self.engine.alive[ids]))
        return joins

    calls.update(native=0, native_flip=0)
    native = rolled_batch._BatchRunner._native
    monkeypatch.setattr(rolled_batch._BatchRunner, "_native", counting_native)
    monkeypatch.setattr(rolled_batch._BatchRunner, "_rolled", counting_rolled)
    monkeypatch.setattr(rolled_batch._BatchRunner, "_stepped", counting_stepped)
    monkeypatch.setattr(batch, "run_batch_schedule", chunked)
    rolled_out = batch.run_cases(cases, nthread=2, record_every=record_every)
    # The soft-contact tall car flips (and the Coulomb one at 5-step samples: at 7 its wheels
    # are judged elsewhere, land sliding and it rides the turn out).
    assert stepped[3].status == "flipped" and (record_every != 5 or stepped[2].status == "flipped")
    assert stepped[1].trajectory.sliding.any() and stepped[6].trajectory.sliding.any()
    if slide_loop == "Python":
        # Both ways ran: chunks rolled out, a soft-contact flip found in a rolled chunk,
        # simulations gone on the stepped way from a clean sample inside a chunk.
        assert calls["rolled"] >= 2 and calls["rolled_flip"] >= 1 and calls["joined"] >= 1
    else:  # every chunk in C, the flips found in its samples, nothing rolled in vain
        assert calls["native"] >= 2 and calls["native_flip"] >= 1 and calls["rolled"] == 0
    assert_same_runs(stepped, rolled_out)


def test_a_warning_inside_a_chunk_stops_that_run_at_the_same_sample_with_the_same_message(
    slide_loop,
):
    # Three simulations; the second gets a NaN command from step 630 (1.26 s, inside a chunk):
    # MuJoCo counts BADCTRL there, the chunk is rolled back for that run and stepped, and the
    # batch stops it at the next sample, as the stepped batch does (step 635, whose row holds
    # the state at 1.268 s).
    vehicle = Vehicle.build()
    commands = np.array([[[1.0, 1.0], [1.0, 2.0], [2.0, 1.0]],
                         [[1.0, 1.0], [np.nan, np.nan], [2.0, 1.0]]])  # fmt: skip
    schedule = Schedule(np.array([0, 630, 1700]), commands, np.array([0, 1]))
    outcomes = []
    for drive in (loop.run, rolled_batch.run_batch_schedule):
        engine = BatchEngine([vehicle] * 3, nthread=2)
        engine.settle([(0.0, 0.0, 0.0)] * 3)
        recording = drive(engine, dataclasses.replace(schedule), record_every=5)
        outcomes.append((engine, recording))
    (stepped, reference), (rolled_out, recording) = outcomes
    assert stepped.status == ["ok", "warning", "ok"]
    assert stepped.message[1] == "MuJoCo warning BADCTRL" and stepped.fail_time[1] == 634 * 0.002
    assert rolled_out.status == stepped.status and rolled_out.message == stepped.message
    assert rolled_out.fail_time[1] == stepped.fail_time[1]
    np.testing.assert_array_equal(rolled_out.n_recorded, stepped.n_recorded)
    count = int(stepped.n_recorded[1])
    for field in ("steps", "ctrl", "segment", "command_steps", "commands", "sliding"):
        np.testing.assert_array_equal(getattr(recording, field), getattr(reference, field))
    np.testing.assert_array_equal(recording.sensors[:, [0, 2]], reference.sensors[:, [0, 2]])
    np.testing.assert_array_equal(recording.sensors[:count, 1], reference.sensors[:count, 1])


def test_a_slide_starting_between_samples_during_a_ramp_equals_the_stepped_batch(slide_loop):
    # test_rolled's ramp into twice the slide limit at R = 2L (the paper car at mu = 0.3): the
    # ramp profile is a piece per physics step, and the wheels let go during it, judged after a
    # one-step piece between samples; beside it the same turn at a third of the speeds, which
    # grips. Planned accelerations go to the servo feedforward of each simulation.
    params = dataclasses.replace(VehicleParams.paper(), friction=0.3)
    radius = 2.0 * params.half_width
    speed = math.sqrt(2.0 * 0.3 * 9.81 * (1.0 - params.caster_weight_share) * radius)
    rate = speed / radius
    turn = Segment(speed - rate * params.half_width, speed + rate * params.half_width, 3.0)
    vehicle = Vehicle.build(params)
    plan = plan_run(Program((turn,), half_width=params.half_width), vehicle, end="at-speed",
                    allow_saturation=True)  # fmt: skip
    scale = np.array([1.0, 1.0 / 3.0])[None, :, None]
    schedule = Schedule(plan.starts, plan.commands[:, None] * scale, plan.segment,
                        plan.accels[:, None] * scale)  # fmt: skip
    recordings = []
    for drive in (loop.run, rolled_batch.run_batch_schedule):
        engine = BatchEngine([vehicle] * 2, nthread=2)
        engine.settle([plan.pose0] * 2)
        recordings.append(drive(engine, dataclasses.replace(schedule), record_every=5))
        assert engine.status == ["ok", "ok"]
    reference, recording = recordings
    assert reference.sliding[:, 0].sum() == 413 and not reference.sliding[:, 1].any()
    for field in dataclasses.fields(Recording):
        np.testing.assert_array_equal(
            getattr(recording, field.name), getattr(reference, field.name), err_msg=field.name
        )


def test_a_run_that_slides_then_warns_inside_a_chunk_is_set_back_whole(slide_loop):
    # The paper car at mu = 0.3 on a command far past its grip: both runs slide from step 5,
    # grip and slide again every few steps from step 609; the second gets a NaN command from
    # step 630, inside the chunk [600, 850). The C loop sets that run back to the chunk's
    # start, switches, slide state and condim included (planted: not restored; this test
    # failed), and the stepped way replays it to the warning, as the Python stepped batch does.
    params = dataclasses.replace(VehicleParams.paper(), friction=0.3)
    vehicle = Vehicle.build(params)
    fast = np.array([1.0, 5.0]) / vehicle.geometry.wheel_radius
    commands = np.array([[fast, fast], [fast, [np.nan, np.nan]]])
    schedule = Schedule(np.array([0, 630, 1500]), commands, np.array([0, 1]))
    outcomes = []
    for drive in (loop.run, rolled_batch.run_batch_schedule):
        with pytest.MonkeyPatch.context() as patch:
            if drive is loop.run:
                python_slide_loop(patch)
            engine = BatchEngine([vehicle] * 2, nthread=2)
            engine.settle([(0.0, 0.0, 0.0)] * 2)
            outcomes.append((engine, drive(engine, dataclasses.replace(schedule), record_every=5)))
    (reference, expected), (rolled_out, recording) = outcomes
    assert reference.status == ["ok", "warning"] and expected.sliding[:, 1].sum() > 50
    assert any(step in range(600, 630) for step, sim, _, _ in reference.slide.events if sim == 1)
    assert rolled_out.status == reference.status and rolled_out.message == reference.message
    assert rolled_out.fail_time == reference.fail_time
    np.testing.assert_array_equal(rolled_out.n_recorded, reference.n_recorded)
    count = int(reference.n_recorded[1])
    np.testing.assert_array_equal(recording.sensors[:, 0], expected.sensors[:, 0])
    np.testing.assert_array_equal(recording.sensors[:count, 1], expected.sensors[:count, 1])
    np.testing.assert_array_equal(recording.sliding[:, 0], expected.sliding[:, 0])
    np.testing.assert_array_equal(recording.sliding[:count, 1], expected.sliding[:count, 1])
