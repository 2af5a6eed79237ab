"""The stepping core's loop: commands sent, physics stepped, samples recorded and checked.

Every runner of the project is this one loop with a different command source
(`twowheel_mj.physics.sources`):

- `Schedule`: open-loop commands fixed in advance per range of physics steps (a `Program`'s
  segments, a motion profile's ramps, one schedule per simulation of a batch);
- `ControllerSource`: a `Controller` that sees the sensors after every physics step and decides
  the next command and when a segment ends (closed-loop segments, a user's controller).

An engine (`twowheel_mj.physics.engines`) holds the physics state: `SingleEngine` (one ``MjData``,
faults raise `SimulationError`) or `BatchEngine` (``mujoco.batch.Batch``, a faulty simulation is
stopped alone and keeps what it recorded). `run` asks the source how many steps its command holds,
steps the engine that far in C (``nstep``), records a sample every ``record_every`` steps and at
every step that ends a segment, and checks the samples for faults in blocks
(`twowheel_mj.physics.faults`). `twowheel_mj.physics.assembly.build_trajectory` turns the recording
into a `Trajectory`.

Timing: MuJoCo computes the sensors at the start of ``mj_step``, before it integrates, so a row
read after step s holds the state at step s - 1; `Trajectory.t` carries that state's own time.
A command source sees the same rows: a one-step (2 ms by default) sensor latency.
"""

from __future__ import annotations

import bisect
import dataclasses

import numpy as np

from twowheel_mj.physics.sources import CommandSource

__all__ = [
    "Loop",
    "Recording",
    "run",
]


@dataclasses.dataclass(frozen=True)
class Recording:
    """The samples `run` took.

    Attributes:
      steps: physics steps run before each sample (0 = the settled start), shape (N,) int.
      sensors: sensordata rows, shape (N, nsensordata), or (N, nsim, nsensordata).
      ctrl: commands in effect up to each sample (rad/s), shape (N, 2) or (N, nsim, 2).
      segment: segment that ran up to each sample, shape (N,) int.
      timestep: physics timestep (s).
      command_steps: first step of each command sent, shape (P,) int, increasing from 0.
      commands: each command sent (rad/s), shape (P, 2) or (P, nsim, 2); the last one runs to
        the final sample.
      sliding: whether each wheel (left, right) slid under the Coulomb model during the step
        that ended at each sample, shape (N, 2) or (N, nsim, 2) bool; None when the engine had
        no slide model (`twowheel_mj.physics.slide_friction`).
    """

    steps: np.ndarray
    sensors: np.ndarray
    ctrl: np.ndarray
    segment: np.ndarray
    timestep: float
    command_steps: np.ndarray
    commands: np.ndarray
    sliding: np.ndarray | None = None

    @property
    def times(self) -> np.ndarray:
        """Time of the state each sample holds (s), as `Trajectory.t`."""
        return np.maximum(self.steps - 1, 0) * self.timestep


class _Rows:
    """A growing array of rows (amortised doubling: no per-row Python object is kept)."""

    def __init__(self, first: np.ndarray, capacity: int = 1024):
        first = np.asarray(first)
        self.data = np.empty((capacity, *first.shape), dtype=first.dtype)
        self.data[0] = first
        self.n = 1

    def grow(self) -> None:
        self.data = np.concatenate([self.data, np.empty_like(self.data)])

    def since(self, first: int) -> np.ndarray:
        return self.data[first : self.n]

    def array(self) -> np.ndarray:
        return self.data[: self.n].copy()


class Loop:
    """The loop's state for one engine: the commands sent, the samples taken, the fault checks.

    `run` drives it from a `CommandSource`; `twowheel_mj.control.stepper.Stepper` drives it one
    control period per call. Both send commands with `send`, step with `advance` (a sample after
    every ``record_every``-th step) and take the extra samples a segment end asks for with `sample`,
    so a user's commands meet the same servo model, recording and fault checks as a program's; a
    stepper's period is `hold`, those three in one call that reads MuJoCo's sensors once.

    Args:
      engine: a settled `SingleEngine` or `BatchEngine`.
      record_every: sample period (physics steps, >= 1).
    """

    def __init__(self, engine, *, record_every: int):
        self.engine = engine
        self.record_every = record_every
        self.dt = float(engine.model.opt.timestep)
        self.rows = _Rows(engine.sensordata)
        self.steps = [0]
        self.step = 0
        self.change_steps: list[int] = []
        self.change_ctrl: list[np.ndarray] = []
        self.change_segment: list[int] = []
        self._unchecked = 0

    def send(self, ctrl: np.ndarray, accel: np.ndarray | None, segment: int) -> None:
        """Command ``ctrl`` (rad/s) changing at ``accel`` (rad/s^2, or None) from this step on."""
        self.engine.set_ctrl(ctrl, accel)
        self.change_steps.append(self.step)
        self.change_ctrl.append(ctrl)
        self.change_segment.append(segment)

    def advance(self, nstep: int) -> bool:
        """Step ``nstep`` steps with the command sent last (fewer if the engine stops); True when
        the last step taken was sampled (a multiple of ``record_every``)."""
        engine, every, sampled = self.engine, self.record_every, False
        while nstep and engine.active:
            n = every - self.step % every
            if nstep < n:
                n = nstep
            engine.step(n)
            self.step += n
            nstep -= n
            sampled = self.step % every == 0
            if sampled:
                self.sample()
        return sampled

    def hold(self, ctrl: tuple[float, float], segment: int, nstep: int) -> list[float]:
        """`send` ``ctrl`` (left, right) (rad/s, floats; no rate), `advance` ``nstep`` steps, take
        the sample the end asks for if `advance` did not, and `check`: one control period of a
        `SingleEngine` (`twowheel_mj.control.stepper.Stepper`). Returns the sensors after the
        last step as Python floats (``sensordata.tolist()``).

        A period that ends at or before the next ``record_every``-th step is one stepping call,
        after which MuJoCo's sensors are read once, as a list: the slide check, the fault check
        and the caller's observation all read it (the same floats the array path reads, so the
        same decisions, samples and recording bit for bit)."""
        engine, step, every = self.engine, self.step, self.record_every
        engine.set_ctrl(ctrl)
        self.change_steps.append(step)
        self.change_ctrl.append(ctrl)
        self.change_segment.append(segment)
        if nstep > every - step % every or self._unchecked:  # samples inside: the general path
            self.advance(nstep)
            if self.step % every:
                self.sample()
            self.check()
            return engine.sensordata.tolist()
        values = engine.step_and_read(nstep)
        self.step += nstep
        self._record()  # `sample`, whose check of this one row is `fine` on the floats below
        if not engine.fine(values):
            self._unchecked = 1
            self.check()
        return values

    def hold_in_c(self, ctrl: tuple[float, float], segment: int, nstep: int, period) -> bool:
        """`hold` with its fast path's steps, sample row and fault check in C (``period``, a
        `twowheel_mj.physics.slide_native.NativePeriod`, whose ``block.state`` then holds the
        observation's numbers): True when it ran there; False when `hold`'s general path is
        needed (a sample inside the period, unchecked samples, a longer period): the caller
        calls `hold`. The same samples, sends, checks and recording bit for bit."""
        step, every = self.step, self.record_every
        if nstep > every - step % every or self._unchecked or nstep > period.max_steps:
            return False
        engine = self.engine
        self.change_steps.append(step)
        self.change_ctrl.append(ctrl)
        self.change_segment.append(segment)
        rows = self.rows
        if rows.n == len(rows.data):
            rows.grow()
        block = period.block
        block.ctrl[0], block.ctrl[1] = ctrl  # sent through the servo model in C (`set_ctrl`)
        fine = period.run(nstep, engine.steps_run, rows)
        engine.steps_run += nstep
        self.step += nstep
        rows.n += 1
        self.steps.append(self.step)
        if not fine:
            self._unchecked = 1
            self.check()
        return True

    def sample(self) -> None:
        """Record the sensors now; check the unchecked samples once a block is full."""
        self._record()
        self._unchecked += 1
        if self._unchecked >= self.engine.check_every:
            self.check()

    def _record(self) -> None:
        """Append the sensors now and the step they follow to the recording."""
        rows = self.rows
        if rows.n == len(rows.data):
            rows.grow()
        rows.data[rows.n] = self.engine.sensordata
        rows.n += 1
        self.steps.append(self.step)

    def check(self) -> None:
        """Check the samples not yet checked (a `SingleEngine` raises on a fault)."""
        count, self._unchecked = self._unchecked, 0
        if not count:
            return
        engine, rows, changes = self.engine, self.rows, self.change_steps
        if count == 1 and engine.fine(rows.data[rows.n - 1]):  # a stepper's every period
            return
        # The state a sample holds is one step old: its command is the last sent before that.
        before = [max(step - 1, 0) for step in self.steps[-count:]]
        piece = [bisect.bisect_right(changes, step) - 1 for step in before]
        times = np.array(before, dtype=float) * self.dt
        # Only a single run judges a lift by its command; a batch checks flips every sample.
        ctrl = None
        if engine.judges_lift:
            ctrl = np.array([self.change_ctrl[k] for k in piece], dtype=float)
        segments = np.array([self.change_segment[k] for k in piece])
        engine.check(rows.since(rows.n - count), times, segments, ctrl)

    def forget(self) -> None:
        """Keep only the latest sample and command: a stepper that records nothing grows not."""
        rows = self.rows
        if rows.n > 1:
            rows.data[0] = rows.data[rows.n - 1]
            rows.n = 1
        del self.steps[:-1]
        del self.change_steps[:-1]
        del self.change_ctrl[:-1]
        del self.change_segment[:-1]
        slide = self.engine.slide
        if slide is not None and slide.events:  # nothing to forget without a switch
            slide.forget()

    def recording(self) -> Recording:
        """What was recorded so far."""
        sample_steps = np.array(self.steps, dtype=np.int64)
        # The command (and segment) in effect up to a sample is the last one set before its step.
        piece = _piece_of(self.change_steps, sample_steps)
        commands = np.array(self.change_ctrl, dtype=float)
        sliding = None
        if self.engine.slide is not None:
            sliding = self.engine.slide.flags(sample_steps)
            if self.rows.data.ndim == 2:  # one simulation
                sliding = sliding[:, 0]
        return Recording(
            steps=sample_steps,
            sensors=self.rows.array(),
            ctrl=commands[piece],
            segment=np.array(self.change_segment, dtype=np.int64)[piece],
            timestep=self.dt,
            command_steps=np.array(self.change_steps, dtype=np.int64),
            commands=commands,
            sliding=sliding,
        )

    def add_samples(self, steps: np.ndarray, sensors: np.ndarray) -> None:
        """Record samples taken elsewhere (``sensors[i]``: the sensors after step ``steps[i]``,
        e.g. a ``mujoco.rollout``'s), as `sample` would one at a time; the blocks of
        ``engine.check_every`` samples they fill are checked in one `check` call."""
        rows, every = self.rows, self.engine.check_every
        while rows.n + len(steps) > len(rows.data):
            rows.grow()
        pending = self._unchecked + len(steps)
        filled = max(len(steps) - pending % every, 0)  # those up to the last full block's end
        for part in (slice(0, filled), slice(filled, len(steps))):
            count = part.stop - part.start
            rows.data[rows.n : rows.n + count] = sensors[part]
            rows.n += count
            self.steps.extend(steps[part].tolist())
            self._unchecked += count
            if part.start == 0 and pending >= every:
                self.check()


def run(engine, source: CommandSource, *, record_every: int) -> Recording:
    """Drive a settled ``engine`` with ``source`` until it is done; sample and check on the way.

    The source is consulted only when the hold of its last command runs out: it then sees the
    sensors (`CommandSource.observe`) and gives the next command. A sample is taken after every
    ``record_every``-th step, after every step that ended a segment and at the end; the first
    sample is the settled state. Faults are checked every ``engine.check_every`` samples and at
    the end.

    Raises:
      SimulationError: from a `SingleEngine` (or the source) on a fault.
    """
    loop = Loop(engine, record_every=record_every)
    ctrl, accel, segment, hold = source.command()
    loop.send(ctrl, accel, segment)
    done = source.done
    while not done and engine.active:
        sampled = loop.advance(hold)
        if not engine.active:
            break
        ended = source.observe(loop.step, engine.sensordata)
        done = source.done
        if not done:
            ctrl, accel, segment, hold = source.command()
            loop.send(ctrl, accel, segment)
        if (ended or done) and not sampled:
            loop.sample()
    loop.check()
    return loop.recording()


def _piece_of(change_steps: list[int], sample_steps: np.ndarray) -> np.ndarray:
    """Index of the command that ran the step before each sample (the first for sample 0)."""
    before = np.maximum(sample_steps - 1, 0)
    return np.searchsorted(np.array(change_steps), before, side="right") - 1
