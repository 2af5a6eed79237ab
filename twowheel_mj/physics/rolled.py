"""An open-loop `Schedule` stepped in C, in chunks.

Under the Coulomb slide model (the default) where its C loop builds (`SingleEngine.native`,
`twowheel_mj.physics.slide_native`), each chunk is stepped there as the stepped loop steps it:
a stepping call to each sample step and piece end, each piece's servo command sent at its
start, the slide model's forces and switches between, and only the samples recorded
(`_Runner._native`); a chunk in which MuJoCo warns or raises is set back and stepped the
stepped way, which names the fault. Nothing is rolled out in vain. Otherwise (the soft contact,
or no C compiler) the chunks are rolled out by ``mujoco.rollout``, as follows.

A `Schedule`'s commands are known before the run starts (the servo feedforward reads only the
commanded values and constants), so `run_schedule` computes the servo command of every physics
step up front and hands a chunk of them at a time to ``mujoco.rollout`` (one C call, recording
the state and the sensors after every step). From those records it takes the samples, the
segment ends and the fault checks exactly where `twowheel_mj.physics.loop.run` takes them, so
the `Recording` is the stepped one bit for bit (``tests/test_rolled.py``): the same
``mj_step`` calls on the same inputs, warm start included.

What a chunk cannot do in C, it does the stepped way: a chunk whose steps raised a MuJoCo
warning, or in which a wheel would have started to slide under the Coulomb model
(`twowheel_mj.physics.slide_friction`, judged from the recorded state at every step where the
stepped loop judges it), is rewound to its first step (its integration state set back): the
steps before the last sample ahead of the slide's start are rolled out again, and the rest is
run by the stepped loop, which then steps one step at a time while a wheel slides, as it
always did. A chunk that starts with a wheel sliding is stepped from the start. A flip or a
lifted wheel is found in the samples, in the same check blocks: the run stops at the same sample
with the same message, at most a chunk later in wall time.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import rollout as mjrollout

from twowheel_mj.physics.loop import Loop, Recording
from twowheel_mj.physics.sources import Schedule

__all__ = [
    "CHUNK_STEPS",
    "run_schedule",
    "stretches",
]

CHUNK_STEPS = 4000
"""Most physics steps per ``mujoco.rollout`` call (8 s at the 2 ms step; rounded down to a
sample boundary): a chunk's own cost (the call, its slide and fault checks, about 1 ms on a
loaded machine) is then under 2% of its stepping. The first chunk, and the first after a
rewind, is `REWOUND_CHUNK_STEPS` long, and each clean chunk after it twice the last, so that a
run that slides early, or slides and grips again often, rolls little out in vain."""

REWOUND_CHUNK_STEPS = 250
"""Physics steps of the first chunk, and of the first rolled after a rewind (0.5 s)."""

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_WHOLE = mujoco.mjtState.mjSTATE_INTEGRATION
"""What a rewound chunk restores: everything ``mj_step`` reads (warm start, controls, applied
forces included), so the stepped run from it takes the same steps."""


class _Plan:
    """The schedule's pieces that run (at least one step), with their servo commands."""

    def __init__(self, engine, schedule: Schedule):
        starts = np.asarray(schedule.starts, dtype=np.int64)
        # Empty pieces never run (`Schedule._next_piece`), nor send; the last is kept as the
        # schedule keeps it, so a schedule of one empty piece is a run of none.
        runs = np.flatnonzero(starts[1:] > starts[:-1])
        if runs.size == 0:
            runs = np.array([len(starts) - 2])
        self.piece = runs
        self.start = starts[runs]
        self.end = starts[runs + 1]
        self.total = int(starts[-1])
        commands = np.asarray(schedule.commands, dtype=float)[runs]
        accels = None if schedule.accels is None else np.asarray(schedule.accels, float)[runs]
        self.commands = commands
        self.segment = np.asarray(schedule.segment, dtype=np.int64)[runs]
        self.servo = engine.servo_rows(commands, accels)
        # A piece ends its segment when the next one belongs to another (or it is the last).
        self.ends_segment = np.append(self.segment[1:] != self.segment[:-1], True)


def stretches(plan: _Plan, first: int, end: int, every: int, samples: np.ndarray):
    """The stepping calls the stepped loop (`twowheel_mj.physics.loop.run`) makes in steps
    [first, end): each ends at the next sample step (a multiple of ``every``), piece end or
    ``end``. Returns (each call's end step (J,) int64, the piece each runs (J,), the index of
    each call's end among ``samples`` (J,) int32, -1 where it takes none), as the C loop of
    `twowheel_mj.physics.slide_native` takes them."""
    grid = np.arange(first - first % every + every, end + 1, every)
    inside = plan.end[(plan.end > first) & (plan.end <= end)]
    ends = np.union1d(np.union1d(grid, inside), [end]).astype(np.int64)
    starts = np.concatenate([[first], ends[:-1]])
    pieces = np.searchsorted(plan.start, starts, side="right") - 1
    record_row = np.full(len(ends), -1, dtype=np.int32)
    record_row[np.searchsorted(ends, samples)] = np.arange(len(samples), dtype=np.int32)
    return ends, pieces, record_row


def run_schedule(
    engine, schedule: Schedule, *, record_every: int, chunk_steps: int = CHUNK_STEPS
) -> Recording:
    """`twowheel_mj.physics.loop.run` of an open-loop ``schedule`` on a `SingleEngine`, the
    steps taken by ``mujoco.rollout`` in chunks of about ``chunk_steps``; the same `Recording`.

    Raises:
      SimulationError: as `run`, at the same sample with the same message.
    """
    loop = Loop(engine, record_every=record_every)
    if schedule.done:  # no step to run: the settled state alone, as `run` gives it
        loop.send(schedule.commands[0], None, int(schedule.segment[0]))
        loop.check()
        return loop.recording()
    runner = _Runner(engine, loop, _Plan(engine, schedule), chunk_steps)
    runner.run()
    return loop.recording()


class _Runner:
    def __init__(self, engine, loop: Loop, plan: _Plan, chunk_steps: int):
        self.engine, self.loop, self.plan = engine, loop, plan
        every = loop.record_every
        self.chunk = max(every, chunk_steps - chunk_steps % every)
        # The next chunk's length: short at the start and after a rewind, doubling while clean.
        self.first = max(every, min(REWOUND_CHUNK_STEPS, self.chunk))
        self.first -= self.first % every
        self.size = self.first
        self._slide_at: int | None = None  # the step at which the last rewound chunk slid
        self.k = 0  # the piece running now (index into the plan)
        model = engine.model
        self.nq, self.nv = model.nq, model.nv
        self.nstate = mujoco.mj_stateSize(model, _STATE)
        self._pool = mjrollout.Rollout(nthread=0)
        self._saved = np.empty(mujoco.mj_stateSize(model, _WHOLE))
        # One set of record buffers for every chunk (no fresh pages per chunk).
        self._state0 = np.empty((1, self.nstate))
        self._state = np.empty((1, self.chunk, self.nstate))
        self._sensors = np.empty((1, self.chunk, model.nsensordata))
        # Room for every sample up front (a sample per record_every steps and per segment end).
        rows = loop.rows
        need = plan.total // every + int(plan.ends_segment.sum()) + 2
        if len(rows.data) < need:
            data = np.empty((need, *rows.data.shape[1:]), dtype=rows.data.dtype)
            data[: rows.n] = rows.data[: rows.n]
            rows.data = data
        self._send(0)

    def _send(self, k: int) -> None:
        """`Loop.send` of piece k, its servo command as `SingleEngine.set_ctrl` makes it."""
        plan, loop = self.plan, self.loop
        self.k = k
        loop.change_steps.append(loop.step)
        loop.change_ctrl.append(plan.commands[k])
        loop.change_segment.append(int(plan.segment[k]))
        self.engine.data.ctrl[self.engine.motors] = plan.servo[k]

    def run(self) -> None:
        plan, loop, engine = self.plan, self.loop, self.engine
        done = False
        while not done:
            end = min(loop.step + self.size, plan.total)
            end -= end % loop.record_every if end < plan.total else 0
            if engine.native is not None and not engine.warned():
                if self._native(end):  # the slide model's own loop in C: nothing in vain
                    self.size = min(2 * self.size, self.chunk)
                    done = loop.step >= plan.total
                    continue
                self.size = self.first  # a warning or an error: the stepped way names it
            elif not (engine.sliding() or engine.warned()):
                if self._rolled(end):
                    self.size = min(2 * self.size, self.chunk)
                    done = loop.step >= plan.total
                    continue
                self.size = self.first
                if self._slide_at is not None:  # roll the clean steps before it out again
                    every = loop.record_every
                    clean = loop.step + (self._slide_at - 1 - loop.step) // every * every
                    if clean > loop.step:
                        self._rolled(clean)
            done = self._stepped(end)
        loop.check()

    # The stepped way: `loop.run`'s own sequence, from piece k's current step to ``end``.

    def _stepped(self, end: int) -> bool:
        plan, loop = self.plan, self.loop
        while True:
            k = self.k
            stop = min(int(plan.end[k]), end)
            sampled = loop.advance(stop - loop.step)
            if loop.step < plan.end[k]:  # the chunk ends inside the piece, on a sample
                return False
            done = k + 1 == len(plan.start)
            if not done:
                self._send(k + 1)
            if (done or plan.ends_segment[k]) and not sampled:
                loop.sample()
            if done or loop.step >= end:
                return done

    # In C with the slide model (`twowheel_mj.physics.slide_native`).

    def _native(self, end: int) -> bool:
        """Step [step, end) in C as the stepped loop steps it (a stepping call to each sample
        step and piece end, each piece's servo command sent at its start, the slide model's
        forces and switches between), take its samples; False (and the data as it was) when
        MuJoCo warned or raised, for the stepped way to name it."""
        plan, loop, engine = self.plan, self.loop, self.engine
        first, every = loop.step, loop.record_every
        data, model = engine.data, engine.model
        last = int(np.searchsorted(plan.start, end - 1, side="right")) - 1
        pieces = np.arange(self.k, last + 1)
        # Samples: every sample step, and the end of a segment or of the run off them.
        ended = pieces[plan.end[pieces] <= end]
        extra = plan.end[ended[plan.ends_segment[ended] | (ended == len(plan.start) - 1)]]
        grid = np.arange(first - first % every + every, end + 1, every)
        steps = np.union1d(grid, extra).astype(np.int64)
        stretch_end, piece_of, record_row = stretches(plan, first, end, every, steps)
        ctrl = np.ascontiguousarray(plan.servo[piece_of])
        mujoco.mj_getState(model, data, self._saved, _WHOLE)
        sensors0 = data.sensordata.copy()
        rows, status, _ = engine.native.run(
            model, data, (stretch_end, ctrl, record_row, len(steps)), first
        )
        if status:
            if status == 2:  # MuJoCo raised mid-step: its data's stack is left as it was
                mujoco.mj_resetData(model, data)
            mujoco.mj_setState(model, data, self._saved, _WHOLE)
            data.sensordata[:] = sensors0
            data.warning.number[:] = 0  # a chunk starts with none (`run`)
            data.warning.lastinfo[:] = 0
            return False
        engine.steps_run += end - first
        self._sent(pieces, end)
        loop.step = end
        loop.add_samples(steps, rows)
        return True

    def _sent(self, pieces: np.ndarray, end: int) -> None:
        """`Loop.send`'s records of every piece of ``pieces`` that starts in (step, end], and
        the last one's servo command set."""
        plan, loop, engine = self.plan, self.loop, self.engine
        ended = pieces[plan.end[pieces] <= end]
        starts = ended + 1
        starts = starts[starts < len(plan.start)]
        if starts.size:
            loop.change_steps.extend(plan.start[starts].tolist())
            loop.change_ctrl.extend(list(plan.commands[starts]))
            loop.change_segment.extend(plan.segment[starts].tolist())
            self.k = int(starts[-1])
            engine.data.ctrl[engine.motors] = plan.servo[self.k]

    # The rolled-out way.

    def _rolled(self, end: int) -> bool:
        """Roll steps [step, end) out in C and take what the stepped loop would have taken;
        False (and the data as it was) when a warning or a slide start asks for the stepped."""
        plan, loop, engine = self.plan, self.loop, self.engine
        first, n = loop.step, end - loop.step
        data, model = engine.data, engine.model
        # Pieces running in the chunk: k (already sent) up to the one running at end - 1.
        last = int(np.searchsorted(plan.start, end - 1, side="right")) - 1
        pieces = np.arange(self.k, last + 1)
        lengths = np.minimum(plan.end[pieces], end) - np.maximum(plan.start[pieces], first)
        control = np.repeat(data.ctrl[None], n, axis=0)
        control[:, engine.motors] = np.repeat(plan.servo[pieces], lengths, axis=0)
        mujoco.mj_getState(model, data, self._saved, _WHOLE)
        sensors0 = data.sensordata.copy()
        state0 = self._state0
        mujoco.mj_getState(model, data, state0[0], _STATE)
        state, sensors = self._state[:, :n], self._sensors[:, :n]
        self._pool.rollout(
            [model], [data], state0, control[None], skip_checks=True, nstep=n,
            initial_warmstart=data.qacc_warmstart[None].copy(), state=state, sensordata=sensors,
        )  # fmt: skip
        state, sensors = state[0], sensors[0]
        every = loop.record_every
        # The stepped loop judges the slide after every stepping call: at every sample step and
        # every piece end.
        piece_ends = plan.end[pieces]
        piece_ends = piece_ends[piece_ends <= end]
        samples = np.arange(first - first % every + every, end + 1, every)
        marks = np.zeros(n, dtype=bool)
        marks[samples - first - 1] = True
        marks[piece_ends - first - 1] = True
        rows = np.flatnonzero(marks)
        self._slide_at = None
        if not engine.warned():
            self._slide_at = engine.first_slide(
                rows + first + 1, state[rows, 1 : 1 + self.nq],
                state[rows, 1 + self.nq : 1 + self.nq + self.nv], sensors[rows],
            )  # fmt: skip
        if engine.warned() or self._slide_at is not None:
            mujoco.mj_setState(model, data, self._saved, _WHOLE)
            data.sensordata[:] = sensors0
            data.warning.number[:] = 0  # a rolled chunk starts with none (`run`)
            data.warning.lastinfo[:] = 0
            return False
        engine.steps_run += n
        # Sends, in order: every piece that starts in (first, end] (and is not past the end).
        self._sent(pieces, end)
        ended = pieces[plan.end[pieces] <= end]
        # Samples: every sample step, and the end of a segment or of the run off them.
        extra = plan.end[ended[plan.ends_segment[ended] | (ended == len(plan.start) - 1)]]
        marks[:] = False
        marks[samples - first - 1] = True
        marks[extra - first - 1] = True
        steps = np.flatnonzero(marks) + first + 1
        loop.step = end
        # The full blocks in one check: its first faulty sample (time, segment, message) is
        # the first faulty block's, as block by block; a rolled chunk has no MuJoCo warning to
        # name a block by (a chunk that warned was rewound above).
        loop.add_samples(steps, sensors[steps - first - 1])
        return True
