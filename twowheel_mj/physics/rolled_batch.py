"""A batch's open-loop `Schedule` stepped in C, in chunks.

A batch under the Coulomb slide model whose C loop builds (`BatchEngine.native`,
`twowheel_mj.physics.slide_native`) has each chunk of every live run stepped there as the stepped
loop steps it: a stepping call to each sample step and piece end, the slide model's forces and
switches between (`_BatchRunner._native`); a run that warns or raises in it goes on the stepped
way from the chunk's start. Nothing is rolled out in vain. Every other batch (the soft contact,
or no C compiler) is rolled out by ``mujoco.batch.Batch.rollout``, as follows.

`run_batch_schedule` is `twowheel_mj.physics.loop.run` of a `Schedule` on a `BatchEngine`
(simulations that share one timing, each with its own commands), with the steps taken by
``Batch.rollout``: the servo command of every physics step of every simulation is computed up
front (`twowheel_mj.physics.rolled`'s plan), a chunk of them at a time is handed to one C call
on the batch's threads, which records each simulation's sensors and state after every step. The
batch keeps each simulation's whole integration state between calls (warm start included), so a
chunk continues where the last one ended, and the samples are those of the stepped loop bit for
bit (``tests/test_batch_rolled.py``): the same ``mj_step`` calls on the same inputs.

What a chunk cannot do in C, it does the stepped way, each simulation deciding for itself:

- a simulation in which MuJoCo warned or raised during the chunk is rewound to the chunk's first
  step (its state row set back) and stepped through the chunk by the engine's own
  `BatchEngine.step` and `BatchEngine.check`, which find the fault at the same sample with the
  same status and message as the stepped loop;
- one whose wheel would have started to slide under the Coulomb model
  (`twowheel_mj.physics.slide_friction`, judged from the recorded rows at every step where the
  stepped loop judges it: every sample and every piece end) keeps its rolled samples up to the
  last sample step before the slide and goes on the stepped way from its recorded state there
  (one physics step at a time while it slides, as always);
- one with a wheel sliding when the chunk starts is stepped through it the same way;
- a flip (chassis past 45 deg) is found in a rolled chunk's samples: the run stops at the first
  flipped sample, its time and the samples up to it those of the stepped loop.

Every other simulation keeps its rolled chunk. Where the time went on this path, on a tenth of
the slip map (100 runs of 10 s in one batch, 45 of which slide) under
``python -m cProfile -s tottime benchmarks/sweep_speed.py --parts 4 --quick --no-baselines``
(6.3 s in all, load 1.0-1.1, 2026-12-17): the rollout 2.45 s; the chunks' own Python (controls,
records, slide probe) 0.2 s; the stepped way 2.8 s (one ``Batch.step`` call per physics step
while any run of the batch slides, and a slide update after it: 3,369 calls, 0.84 s of them in
C; the updates 1.2 s); compiling and copying the models 0.1 s (they are built without the scene's
textures); the metrics 0.4 s. On the C loop's path the same tenth took 4.2 s under cProfile, 2.4 s
of it waiting for the C threads.
"""

from __future__ import annotations

import copy
import types
from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from twowheel_mj.physics import loop
from twowheel_mj.physics.faults import MIN_UPRIGHT
from twowheel_mj.physics.loop import Recording
from twowheel_mj.physics.rolled import _Plan, stretches
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.vehicle import upright_of

__all__ = [
    "BATCH_CHUNK_STEPS",
    "FIRST_CHUNK_STEPS",
    "run_batch_schedule",
]

BATCH_CHUNK_STEPS = 250
"""Most physics steps per ``Batch.rollout`` call (0.5 s at the 2 ms step; rounded down to a
sample boundary). A run whose wheel starts to slide in a chunk rolls the rest of that chunk out
in vain and steps it, and the slip map's runs slide again and again; shorter chunks cost more
calls. ``python benchmarks/sweep_speed.py --parts 4 --quick --no-baselines --chunk-steps N``,
N = 100, 250, 1000 twice in turn (load 5.8-7.3): 16.3 / 14.6, 14.6 / 14.6, 16.9 / 15.1 s. The
records of a chunk take nsim x steps x (nsensordata + integration state) x 8 bytes, 25 MB for
128 simulations of the paper car."""

FIRST_CHUNK_STEPS = 50
"""Physics steps of a run's first chunk (0.1 s); each after it is twice the last, up to
`BATCH_CHUNK_STEPS`."""

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
_RECORD = ("sensordata", _STATE)


def run_batch_schedule(
    engine,
    schedule: Schedule,
    *,
    record_every: int,
    chunk_steps: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> Recording:
    """`twowheel_mj.physics.loop.run` of an open-loop ``schedule`` (commands (K, nsim, 2)) on a
    settled `BatchEngine`, the steps taken in C in chunks of about ``chunk_steps`` (by the
    slide model's C loop where the engine has it, else by ``Batch.rollout``); the same
    `Recording`, and the same ``status``, ``fail_time``, ``message`` and ``n_recorded`` on the
    engine.

    ``chunk_steps`` defaults to `BATCH_CHUNK_STEPS` (read at the call). ``progress`` is called
    with the physics steps of each chunk summed over the simulations.
    """
    if chunk_steps is None:
        chunk_steps = BATCH_CHUNK_STEPS
    if schedule.done:  # no step to run: the settled state alone, as `run` gives it
        return loop.run(engine, schedule, record_every=record_every)
    runner = _BatchRunner(engine, schedule, record_every, chunk_steps, progress)
    return runner.run()


class _BatchRunner:
    def __init__(self, engine, schedule, every, chunk_steps, progress):
        self.engine, self.every, self.progress = engine, every, progress
        self.plan = plan = _Plan(engine, schedule)
        self.accels = None
        if schedule.accels is not None:
            self.accels = np.asarray(schedule.accels, dtype=float)[plan.piece]
        self.chunk = max(every, chunk_steps - chunk_steps % every)
        # The first chunk is short and each after it twice the last, up to ``chunk``: a run's
        # progress (and a Ctrl-C in its callback) shows within its first half second.
        self.size = max(every, min(FIRST_CHUNK_STEPS, self.chunk))
        self.size -= self.size % every
        model = engine.model
        self.nq, self.nv, self.ns = model.nq, model.nv, model.nsensordata
        index = engine.vehicle.index
        self.motors = [index.left_motor, index.right_motor]
        self.quat = engine.vehicle.sensor_slices()["axle_quat"]
        self.dt = float(model.opt.timestep)
        batch = engine.batch
        self.ctrl = batch.bind("ctrl")
        # The samples `run` takes: the settled state, every record_every-th step, every step
        # that ends a segment (and the last).
        ends = plan.end[plan.ends_segment]
        self.samples = np.union1d(np.arange(0, plan.total + 1, every), ends)
        self.rows = np.empty((len(self.samples), engine.nsim, self.ns))
        self.rows[0] = engine.sensordata
        self.taken = 1  # samples recorded so far
        self.k = 0  # the piece running now
        self.step = 0
        engine.set_ctrl(plan.commands[0], self._accel(0))

    def _accel(self, k: int):
        return None if self.accels is None else self.accels[k]

    def run(self) -> Recording:
        plan, engine = self.plan, self.engine
        while self.step < plan.total and engine.active:
            end = min(self.step + self.size, plan.total)
            end -= end % self.every if end < plan.total else 0
            self._chunk(end)
            self.size = min(2 * self.size, self.chunk)
            if self.progress is not None:
                self.progress((end - self.step) * engine.nsim)
            self.step = end
        return self._recording()

    def _pieces(self, end: int) -> np.ndarray:
        """The pieces running in steps [step, end): k (sent) up to the one running at end - 1."""
        last = int(np.searchsorted(self.plan.start, end - 1, side="right")) - 1
        return np.arange(self.k, last + 1)

    def _chunk(self, end: int) -> None:
        engine, plan = self.engine, self.plan
        first = self.step
        alive = engine.alive.copy()
        j0 = self.taken
        j1 = int(np.searchsorted(self.samples, end, side="right"))
        if engine.native is not None:  # the slide model in C: every live run as the stepped
            ids = np.flatnonzero(alive)
            joins = self._native(ids, first, end, j0, j1) if ids.size else {}
        else:
            sliding = np.zeros(engine.nsim, dtype=bool)
            if engine.slide is not None:
                sliding = engine.slide.sliding.any(axis=1)
            # Each simulation the stepped way steps from its own sample step on (its rolled
            # samples before it kept): one sliding now from the chunk's start.
            joins = {int(sim): first for sim in np.flatnonzero(alive & sliding)}
            ids = np.flatnonzero(alive & ~sliding)
            if ids.size:
                joins.update(self._rolled(ids, first, end, j0, j1))
        if joins:
            self._stepped(joins, first, end, j0, j1)
        else:
            engine.skip(end - first, j1 - j0)
        self.taken = j1
        # Every piece that starts in (first, end] is sent (the last one runs on).
        pieces = self._pieces(end)
        ended = pieces[plan.end[pieces] <= end]
        if ended.size and ended[-1] + 1 < len(plan.start):
            self.k = int(ended[-1]) + 1
            engine.set_ctrl(plan.commands[self.k], self._accel(self.k))

    def _rolled(self, ids: np.ndarray, first: int, end: int, j0: int, j1: int) -> dict:
        """Roll the simulations ``ids`` through steps [first, end) in C; keep the samples of
        each up to where it ran as the stepped loop would (a flip stops it there); returns, for
        each that must go on the stepped way, the sample step from which it does (its state row
        set to its record there): the chunk's first step after a warning or an error, the last
        sample step before a slide starts."""
        engine, plan, batch = self.engine, self.plan, self.engine.batch
        n, m, every = end - first, len(ids), self.every
        pieces = self._pieces(end)
        lengths = np.minimum(plan.end[pieces], end) - np.maximum(plan.start[pieces], first)
        control = np.repeat(self.ctrl[ids][:, None], n, axis=1)  # (m, n, nu)
        servo = np.repeat(plan.servo[pieces][:, ids], lengths, axis=0)  # (n, m, 2)
        control[:, :, self.motors] = servo.transpose(1, 0, 2)
        saved = batch.state[ids].copy()
        out = {"sensordata": np.empty((m, n, self.ns)), _STATE: np.empty((m, n, batch.nstate))}
        bad = np.zeros(m, dtype=bool)
        try:
            batch.rollout(n, control, record=_RECORD, ids=ids, out=out)
        except mjbatch.SimulationError as error:  # those kept their state; the rest ran
            bad |= np.isin(ids, error.ids)
        bad |= np.any(batch.warning[ids][..., 1] > 0, axis=1)
        # Where each simulation's samples stop being the stepped loop's: the chunk's end, its
        # first step after a warning or error, the last sample step before a slide starts.
        until = np.where(bad, first, end)
        slide = engine.slide
        if slide is not None:
            judge = ~bad & slide.enabled[ids]
            if judge.any():
                # The stepped loop judges a slide after every stepping call: every sample
                # step and every piece end.
                piece_ends = plan.end[pieces]
                judged = np.union1d(np.arange(first - first % every + every, end + 1, every),
                                    piece_ends[piece_ends <= end])  # fmt: skip
                rows = np.ix_(np.flatnonzero(judge), judged - first - 1)
                state = out[_STATE][rows]  # (judged simulations, judged steps, nstate)
                start = _first_slide(
                    slide, ids[judge], judged, state[..., 1 : 1 + self.nq],
                    state[..., 1 + self.nq : 1 + self.nq + self.nv], out["sensordata"][rows],
                )  # fmt: skip
                slid = start >= 0
                clean = first + (start[slid] - 1 - first) // every * every
                until[np.flatnonzero(judge)[slid]] = clean
        rewound = until < end
        if bad.any():
            batch.state[ids[bad]] = saved[bad]
            batch.warning[ids[bad]] = 0  # as before the chunk: a live run has none (`check`)
        for i in np.flatnonzero(rewound & ~bad & (until > first)):
            batch.state[ids[i]] = out[_STATE][i, until[i] - first - 1]
        for i in np.flatnonzero(rewound & ~bad & (until == first)):
            batch.state[ids[i]] = saved[i]
        # The samples each ran through, and a flip among them.
        at = self.samples[j0:j1] - first - 1
        kept = self.samples[j0:j1][None, :] <= until[:, None]  # (m, samples)
        return self._keep(ids, out["sensordata"][:, at], kept, rewound, until, j0, j1)

    def _native(self, ids: np.ndarray, first: int, end: int, j0: int, j1: int) -> dict:
        """Step the simulations ``ids`` through steps [first, end) in C, slide model included,
        as `_stepped` steps them (`twowheel_mj.physics.slide_native`: a stepping call to each
        sample step and piece end, its servo command sent at its start); keep their samples
        as `_rolled` does; returns {simulation: first} for each that warned or raised (left as
        it was at ``first``), to go on the stepped way."""
        engine, plan = self.engine, self.plan
        samples = self.samples[j0:j1]
        ends, pieces, record_row = stretches(plan, first, end, self.every, samples)
        ctrl = np.ascontiguousarray(plan.servo[pieces][:, ids].transpose(1, 0, 2))  # (m, J, 2)
        rows, status, _ = engine.native.chunk(
            ids, engine.batch, engine.sensordata, (ends, ctrl, record_row, len(samples)), first
        )
        rewound = status != 0
        until = np.where(rewound, first, end)
        kept = np.broadcast_to(~rewound[:, None], (len(ids), len(samples)))
        return self._keep(ids, rows, kept, rewound, until, j0, j1)

    def _keep(self, ids, rows, kept, rewound, until, j0: int, j1: int) -> dict:
        """Keep the sample ``rows`` (m, samples, ns) of ``ids`` for samples j0..j1 (the
        ``kept`` ones, (m, samples)) and stop each at a flip among them, as the stepped loop
        would; returns {simulation: until} of the ``rewound`` ones (to the stepped way)."""
        engine, m = self.engine, len(ids)
        # (past a simulation's own end, the stepped way writes its samples over these)
        self.rows[j0:j1, ids] = rows.transpose(1, 0, 2)
        flipped = kept & (upright_of(rows[..., self.quat]) < MIN_UPRIGHT)
        joins = {}
        for i in range(m):
            sim = int(ids[i])
            if flipped[i].any():
                j = j0 + int(np.argmax(flipped[i]))
                engine.alive[sim] = False
                engine.status[sim] = "flipped"
                engine.message[sim] = "chassis tilted beyond 45 deg"
                engine.fail_time[sim] = float(max(int(self.samples[j]) - 1, 0)) * self.dt
                engine.n_recorded[sim] = j + 1
            elif rewound[i]:
                joins[sim] = int(until[i])
        engine.active = bool(engine.alive.any())
        return joins

    def _stepped(self, joins: dict, first: int, end: int, j0: int, j1: int) -> None:
        """The stepped loop's own sequence for the simulations in ``joins`` through steps
        [first, end), each from its own sample step on: the engine steps only them, samples
        and checks them."""
        engine, plan, every = self.engine, self.plan, self.every
        others = engine.alive.copy()
        for sim in joins:
            others[sim] = False
        engine.alive[:] = False
        step = min(joins.values())
        j = int(np.searchsorted(self.samples, step, side="right"))
        engine.skip(step - first, j - j0)
        k = int(np.searchsorted(plan.start, step, side="right")) - 1
        pending = sorted(joins.items(), key=lambda item: item[1])

        def join() -> None:
            while pending and pending[0][1] == step:
                engine.alive[pending.pop(0)[0]] = True
            engine.active = bool(engine.alive.any())

        def sample() -> None:
            nonlocal j
            live = np.flatnonzero(engine.alive)
            self.rows[j, live] = engine.sensordata[live]
            before = max(step - 1, 0)
            engine.check(self.rows[j : j + 1], np.array([float(before) * self.dt]), None, None)
            j += 1

        join()
        engine.set_ctrl(plan.commands[k], self._accel(k))
        while engine.active or pending:
            stop = min(int(plan.end[k]), end)
            sampled = False
            while step < stop and (engine.active or pending):  # `Loop.advance`
                nstep = min(every - step % every, stop - step)
                if engine.active:
                    engine.step(nstep)
                else:
                    engine.skip(nstep, 0)
                step += nstep
                sampled = step % every == 0
                if sampled:
                    sample()
                    join()
            if not (engine.active or pending) or step < plan.end[k]:
                break  # stopped, or the chunk ends inside the piece
            done, ends = k + 1 == len(plan.start), plan.ends_segment[k]
            if not done:
                k += 1
                engine.set_ctrl(plan.commands[k], self._accel(k))
            if (done or ends) and not sampled:
                sample()
            if done or step >= end:
                break
        # Stepped simulations that all stopped before the chunk's end skip what is left.
        engine.skip(end - step, j1 - j)
        engine.alive |= others
        engine.active = bool(engine.alive.any())

    def _recording(self) -> Recording:
        plan, n = self.plan, self.taken
        steps = self.samples[:n].astype(np.int64)
        before = np.maximum(steps - 1, 0)
        piece = np.searchsorted(plan.start, before, side="right") - 1
        commands = np.asarray(plan.commands, dtype=float)
        sliding = None
        if self.engine.slide is not None:
            sliding = self.engine.slide.flags(steps)
        return Recording(
            steps=steps,
            sensors=self.rows[:n].copy(),
            ctrl=commands[piece],
            segment=plan.segment[piece].astype(np.int64),
            timestep=self.dt,
            command_steps=plan.start.astype(np.int64),
            commands=commands,
            sliding=sliding,
        )


def _first_slide(slide, sims: np.ndarray, steps: np.ndarray, qpos, qvel, sensors) -> np.ndarray:
    """For each of ``sims`` (rolled out, every wheel gripping), the first of ``steps`` (J,) at
    which `SlideFriction.update`, on its records there (qpos (k, J, nq), qvel (k, J, nv),
    sensors (k, J, ns)), would start a slide; -1 where at none, shape (k,). The slide model's
    own state is not touched: a scratch copy judges every (simulation, step) row as its own
    simulation, every wheel gripping."""
    k, count = len(sims), len(sims) * len(steps)
    probe = copy.copy(slide)
    probe.nsim = count
    probe.enabled = np.repeat(slide.enabled[sims], len(steps))
    probe.sliding = np.zeros((count, 2), dtype=bool)
    probe.calm = np.zeros((count, 2), dtype=np.int64)
    probe.last_slip = np.zeros((count, 2, 2))
    probe.mu = np.repeat(slide.mu[sims], len(steps), axis=0)
    scratch = types.SimpleNamespace(geom_condim=np.zeros(int(slide.geoms.max()) + 1, np.int32))
    probe.models = [scratch] * count
    probe.events = []
    switched = probe.update(np.tile(steps, k), qpos.reshape(count, -1), qvel.reshape(count, -1),
                            sensors.reshape(count, -1))  # fmt: skip
    started = np.zeros(count, dtype=bool)
    started[switched] = True
    started = started.reshape(k, len(steps))  # rows are simulation-major
    return np.where(started.any(axis=1), steps[np.argmax(started, axis=1)], -1)
