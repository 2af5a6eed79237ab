"""The engines that hold the physics state: one ``MjData`` (`SingleEngine`) or a batch.

`SingleEngine` raises `SimulationError` on a fault; `BatchEngine` (``mujoco.batch.Batch``) stops
a faulty simulation alone and keeps what it recorded. Both settle the vehicle, command its wheels
through `ServoFeedforward`, step in C and check the samples the loop hands them.
"""

from __future__ import annotations

import copy
import math
import types
from collections.abc import Callable, Sequence

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics import slide_native
from twowheel_mj.physics.faults import (
    CHECK_BLOCK,
    MAX_WHEEL_LIFT,
    MIN_UPRIGHT,
    LiftCheck,
    SimulationError,
    raise_on_warning,
)
from twowheel_mj.physics.feedforward import ServoFeedforward
from twowheel_mj.physics.slide_friction import SlideFriction
from twowheel_mj.physics.vehicle import Vehicle, place, upright_of, yaw_of

__all__ = [
    "SETTLE_TIME",
    "BatchEngine",
    "SingleEngine",
]

SETTLE_TIME = 0.3
"""Seconds the vehicle rests with zero commands before the run starts (s).

The model starts with its wheels exactly touching the floor; the soft contacts then sink to
their equilibrium depth within a few contact time constants (4 ms), so 0.3 s is ample."""


class SingleEngine:
    """One simulation on one ``MjData``; a fault raises `SimulationError`.

    Args:
      vehicle: the built vehicle.
      max_wheel_lift: stop when a wheel centre rises more than this (m) above rest; None: never.
    """

    check_every = CHECK_BLOCK
    judges_lift = True

    def __init__(self, vehicle: Vehicle, *, max_wheel_lift: float | None = MAX_WHEEL_LIFT):
        self.vehicle = vehicle
        self.model = vehicle.model
        self.data = mujoco.MjData(self.model)
        self._faults = LiftCheck(vehicle, max_wheel_lift)
        self.motors = [vehicle.index.left_motor, vehicle.index.right_motor]
        # The motors' controls as a view when they sit side by side (a slice is written in a
        # third of the time of an index list), else a write-through of the index list.
        left = self.motors[0]
        self._ctrl = (self.data.ctrl[left : left + 2] if self.motors == [left, left + 1]
                      else _Indexed(self.data.ctrl, self.motors))  # fmt: skip
        self._servo = ServoFeedforward(vehicle, enabled=vehicle.params.servo_feedforward)
        self._data_ctrl = self.data.ctrl  # MuJoCo's array (data.ctrl makes a view per read)
        self.sensordata = self.data.sensordata
        self._warnings = self.data.warning.number  # a live view of MuJoCo's counters
        # The same counters as a memoryview, and none counted: `fine` compares the two.
        self._warning_view = memoryview(self._warnings)
        self._no_warning = memoryview(np.zeros_like(self._warnings))
        self.active = True
        self.steps_run = 0
        self.slide = None
        self.native = None
        """The slide model's steps in C (`slide_native.NativeSlide`), where it builds."""
        if vehicle.params.slide_model == "coulomb":
            self.slide = SlideFriction(vehicle, [self.model])
            lib = slide_native.library()
            if lib is not None:
                self.native = slide_native.NativeSlide(self.slide, lib)
        self._probe = None

    def settle(self, pose0: tuple[float, float, float]) -> None:
        """P at ``pose0`` (x m, y m, theta rad), `SETTLE_TIME` at rest, time 0, sensors fresh.

        The wheels start exactly touching the floor; the soft contacts sink to equilibrium.
        """
        model, data = self.model, self.data
        if self.slide is not None:
            self.slide.reset()
            data.xfrc_applied[:] = 0.0  # a run that ended sliding leaves its last force
        place(data.qpos, self.vehicle.index.root_qpos_adr, pose0)
        mujoco.mj_forward(model, data)
        mujoco.mj_step(model, data, nstep=max(1, int(round(SETTLE_TIME / model.opt.timestep))))
        raise_on_warning(data, time=0.0, segment=0)
        data.time = 0.0
        mujoco.mj_forward(model, data)
        self.steps_run = 0
        self._faults.rest_height = self.sensordata[self._faults.lift_index].copy()

    def set_motion(self, v_left: float, v_right: float) -> None:
        """Put the settled vehicle in the steady motion of wheel speeds (V_L, V_R) (m/s).

        P moves at V_P along its heading and the chassis yaws at omega (eqs. 5-7); each wheel
        spins at V / r about its axle; the servos are commanded the same, so they hold it. The
        contacts keep their settled depth; the caster is frictionless, so it needs no spin.
        """
        model, data, index = self.model, self.data, self.vehicle.index
        geometry = self.vehicle.geometry
        speed = float(kinematics.center_speed(v_left, v_right))
        rate = float(kinematics.yaw_rate(v_left, v_right, geometry.half_width))
        heading = float(yaw_of(data.qpos[index.root_qpos_adr + 3 : index.root_qpos_adr + 7]))
        # Free joint: linear velocity of the body origin (the axle midpoint P, world frame),
        # then angular velocity in the body frame (level: a pure yaw rate).
        root = index.root_qvel_adr
        data.qvel[root : root + 6] = (speed * math.cos(heading), speed * math.sin(heading), 0.0,
                                      0.0, 0.0, rate)  # fmt: skip
        data.qvel[index.left_wheel_qvel_adr] = v_left / geometry.wheel_radius
        data.qvel[index.right_wheel_qvel_adr] = v_right / geometry.wheel_radius
        self.set_ctrl(np.array([v_left, v_right]) / geometry.wheel_radius)
        mujoco.mj_forward(model, data)

    def set_ctrl(self, ctrl: np.ndarray, accel: np.ndarray | None = None) -> None:
        """Command wheel speeds ``ctrl`` (left, right) (rad/s), changing at ``accel``
        (rad/s^2, or None), through the servo model."""
        servo = self._servo
        if servo.enabled:  # plain floats, each written in place: a stepper sends one a period
            left, right = servo.one(float(ctrl[0]), float(ctrl[1]), accel)
            array, (i, j) = self._data_ctrl, self.motors
            array[i] = left
            array[j] = right
        else:
            self._ctrl[:] = ctrl

    def servo_rows(self, ctrl: np.ndarray, accel: np.ndarray | None) -> np.ndarray:
        """The servo commands `set_ctrl` sends for each row of ``ctrl`` (K, 2) (rad/s) at
        ``accel`` (K, 2) (rad/s^2, or None), bit for bit, shape (K, 2)."""
        return self._servo.rows(ctrl, accel)

    def sliding(self) -> bool:
        """True while a wheel slides under the Coulomb model (stepped one step at a time)."""
        return self.slide is not None and bool(self.slide.sliding.any())

    def warned(self) -> bool:
        """True once MuJoCo has counted a warning."""
        return bool(np.count_nonzero(self._warnings))

    def first_slide(
        self, steps: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray
    ) -> int | None:
        """The first of ``steps`` at which `step`'s slide check, made there with every wheel
        gripping on the state rows ``qpos`` (k, nq), ``qvel`` (k, nv) and ``sensordata``
        (k, ns) after those steps, would start a slide; None if at none (the state of the slide
        model is not touched)."""
        if self.slide is None or not len(steps):
            return None
        if self._probe is None:
            self._probe = copy.copy(self.slide)
        probe = _slide_probe(self._probe, self.slide, len(steps))
        started = probe.update(steps, qpos, qvel, sensordata)
        return int(steps[started[0]]) if started.size else None

    def step(self, nstep: int) -> None:
        """``nstep`` physics steps: in C while every wheel grips, one at a time while a wheel
        slides (its Coulomb force is set before each step, `SlideFriction`)."""
        model, data, slide = self.model, self.data, self.slide
        if slide is None:
            mujoco.mj_step(model, data, nstep=nstep)
            self.steps_run += nstep
            return
        if not (slide.sliding[0, 0] or slide.sliding[0, 1]):
            self._step_gripping(nstep)
            return
        if self.native is not None:  # the loop below, in C
            self.native.step(model, data, nstep, self.steps_run)
            self.steps_run += nstep
            return
        qpos, qvel, wheels = data.qpos[None], data.qvel[None], slide.bodies
        motors, command = slide.motors, data.ctrl[slide.motors].copy()
        while nstep:
            n = nstep
            if slide.sliding.any():
                data.xfrc_applied[wheels] = slide.forces(qpos, qvel, self.sensordata[None])[0]
                data.ctrl[motors] = slide.servo_ctrl(command[None], qvel)[0]
                n = 1
            else:
                data.ctrl[motors] = command
            mujoco.mj_step(model, data, nstep=n)
            self.steps_run += n
            nstep -= n
            if slide.update(self.steps_run, qpos, qvel, self.sensordata[None]).size and not (
                slide.sliding.any()
            ):
                data.xfrc_applied[wheels] = 0.0
        data.ctrl[motors] = command

    def fine(self, row: np.ndarray) -> bool:
        """True when no warning was counted and ``row`` is upright, both wheels down (cheap)."""
        # Two memoryviews compared, no numpy call: a tenth of count_nonzero's time on MuJoCo's
        # few warning counters, and this runs once per control period
        return self._warning_view == self._no_warning and self._faults.fine(row)

    def check(
        self, rows: np.ndarray, times: np.ndarray, segments: np.ndarray, ctrl: np.ndarray
    ) -> None:
        """Warnings counted so far, then flips/lifts among ``rows``; raises on the first."""
        if self.data.warning.number.any():
            # MuJoCo resets the state (time included) when it diverges: name the window.
            raise_on_warning(
                self.data, time=float(times[0]), segment=int(segments[0]),
                until=float(times[-1]),
            )  # fmt: skip
        fault = self._faults.first_fault(rows, ctrl)
        if fault is not None:
            i, message = fault
            raise SimulationError(message, time=float(times[i]), segment=int(segments[i]))

    def step_and_read(self, nstep: int) -> list[float]:
        """`step`, then the sensors as Python floats (``sensordata.tolist()``), which the slide
        check after a call in C reads too: MuJoCo's array read once per call (a stepper's
        control period, whose observation and fault check read the same list)."""
        slide = self.slide
        if slide is None or slide.sliding[0, 0] or slide.sliding[0, 1]:
            self.step(nstep)
            return self.sensordata.tolist()
        return self._step_gripping(nstep)

    def _step_gripping(self, nstep: int) -> list[float]:
        """`step` while every wheel grips: ``nstep`` steps in C, then one slide check on the
        sensors, which it returns as Python floats."""
        data, slide = self.data, self.slide
        mujoco.mj_step(self.model, data, nstep=nstep)
        self.steps_run += nstep
        values = self.sensordata.tolist()
        if slide.judges(values):
            slide.update(self.steps_run, data.qpos[None], data.qvel[None], self.sensordata[None])
        return values


class BatchEngine:
    """Simulations of several vehicle models stepped together by ``mujoco.batch.Batch``.

    A simulation that faults (a MuJoCo warning, a flip, an error raised inside MuJoCo) is stopped
    alone: its ``status``, ``fail_time``, ``message`` and ``n_recorded`` say where. Wheel lift is
    not a fault here (a sweep measures it).

    Args:
      vehicles: one per simulation, all of one vehicle structure and timestep.
      nthread: batch threads (0: all CPUs).
      progress: called with the number of physics steps just run, summed over simulations.
    """

    check_every = 1
    judges_lift = False

    def __init__(
        self,
        vehicles: Sequence[Vehicle],
        *,
        nthread: int = 0,
        progress: Callable[[int], None] | None = None,
    ):
        first = vehicles[0]
        self.vehicle = first
        self.model = first.model
        self.nsim = len(vehicles)
        self.batch = mjbatch.Batch(first.model, self.nsim, nthread)
        self.slide = None
        models = [v.model for v in vehicles]
        coulomb = np.array([v.params.slide_model == "coulomb" for v in vehicles])
        if coulomb.any():  # each simulation switches its own wheels' contact: its own model
            # A model given for several simulations is copied for each after the first (with
            # the scene's textures a copy carries 5 MB of them: the sweep's models are built
            # without, `Vehicle.build(textures=False)`); the wheels' contact is reset at
            # `settle`.
            seen: set[int] = set()
            models = [copy.copy(m) if id(m) in seen else seen.add(id(m)) or m for m in models]
            self.slide = SlideFriction(first, models, enabled=coulomb)
        self.native = None
        """The slide model's steps in C (`slide_native.NativeBatch`), where it builds."""
        if self.slide is not None and (lib := slide_native.library()) is not None:
            self.native = slide_native.NativeBatch(self.slide, lib, first.model, nthread)
        self.batch.set_models(models)
        self._qpos, self._qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self._xfrc = self.batch.bind("xfrc_applied")
        # Derived fields must be bound before the calls that fill them.
        self.sensordata = self.batch.bind("sensordata")
        self._ctrl = self.batch.bind("ctrl")
        self._motors = [first.index.left_motor, first.index.right_motor]
        self._servos = [ServoFeedforward(v, enabled=v.params.servo_feedforward) for v in vehicles]
        self._quat = first.sensor_slices()["axle_quat"]
        self._progress = progress
        self._dt = float(first.model.opt.timestep)
        self._step = 0
        self._samples = 0
        self.status = ["ok"] * self.nsim
        self.fail_time = [math.nan] * self.nsim
        self.message = [""] * self.nsim
        self.n_recorded = np.zeros(self.nsim, dtype=np.int64)
        self.alive = np.ones(self.nsim, dtype=bool)
        self.active = True

    def _stop(self, sims, kind: str, time: float, text: str) -> None:
        for sim in sims:
            if self.alive[sim]:
                self.alive[sim] = False
                self.status[sim], self.fail_time[sim], self.message[sim] = kind, time, text
                self.n_recorded[sim] = self._samples
        self.active = bool(self.alive.any())

    def _call(
        self, method: Callable[..., None], time: float, among: np.ndarray | None = None, **kwargs
    ) -> None:
        """``method`` on the live simulations (of ``among``, a mask, when given)."""
        live = self.alive if among is None else self.alive & among
        ids = np.flatnonzero(live).astype(np.int32)
        if ids.size == 0:
            return
        try:
            method(ids=ids if ids.size < self.nsim else None, **kwargs)
        except mjbatch.SimulationError as error:
            for sim in error.ids:
                self._stop([int(sim)], "error", time, self.batch.error(int(sim)))

    def _check_state(self, time: float) -> None:
        counts = self.batch.warning[:, :, 1]
        for sim in np.flatnonzero(self.alive & np.any(counts > 0, axis=1)):
            kinds = [mujoco.mjtWarning(k).name.removeprefix("mjWARN_") for k in
                     np.flatnonzero(counts[sim])]  # fmt: skip
            self._stop([int(sim)], "warning", time, f"MuJoCo warning {', '.join(kinds)}")
        flipped = np.flatnonzero(self.alive & (upright_of(self.sensordata[:, self._quat]) <
                                               MIN_UPRIGHT))  # fmt: skip
        self._stop(flipped.tolist(), "flipped", time, "chassis tilted beyond 45 deg")

    def settle(self, poses: Sequence[tuple[float, float, float]]) -> None:
        """As `SingleEngine.settle`, each simulation at its own pose."""
        batch = self.batch
        if self.slide is not None:
            self.slide.reset()
            self.batch.set_models(self.slide.models)
            self._xfrc[:] = 0.0
        batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        qpos = batch.bind("qpos")
        root = self.vehicle.index.root_qpos_adr
        for sim, pose in enumerate(poses):
            place(qpos[sim], root, pose)
        self._call(batch.forward, 0.0)
        self._call(batch.step, 0.0, nstep=max(1, int(round(SETTLE_TIME / self._dt))))
        self._check_state(0.0)
        batch.bind("time")[:] = 0.0
        self._call(batch.forward, 0.0)
        self._step = 0
        self._samples = 1  # the settled state is the first sample

    @property
    def steps_run(self) -> int:
        """Physics steps the batch has run since settling."""
        return self._step

    def servo_rows(self, ctrl: np.ndarray, accel: np.ndarray | None) -> np.ndarray:
        """The servo commands `set_ctrl` sends for each row of ``ctrl`` (K, nsim, 2) (rad/s) at
        ``accel`` (K, nsim, 2) (rad/s^2, or None), bit for bit, shape (K, nsim, 2)."""
        out = np.empty((len(ctrl), self.nsim, 2))
        for sim, servo in enumerate(self._servos):
            out[:, sim] = servo.rows(ctrl[:, sim], None if accel is None else accel[:, sim])
        return out

    def skip(self, nstep: int, samples: int) -> None:
        """Count ``nstep`` physics steps and ``samples`` samples taken outside `step` and
        `check` (a rollout of the batch, `twowheel_mj.physics.rolled_batch`)."""
        self._step += nstep
        self._samples += samples

    def set_ctrl(self, ctrl: np.ndarray, accel: np.ndarray | None = None) -> None:
        """Command wheel speeds ``ctrl`` (nsim, 2) (rad/s), each through its servo model."""
        accels = [None] * self.nsim if accel is None else accel
        sims = zip(self._servos, ctrl, accels, strict=True)
        self._ctrl[:, self._motors] = [servo(c, a) for servo, c, a in sims]

    def step(self, nstep: int) -> None:
        """``nstep`` physics steps of every live simulation, each as `SingleEngine.step` takes
        them: in C while its wheels grip, one at a time while one slides."""
        slide, end = self.slide, (self._step + nstep) * self._dt
        if slide is None:
            self._call(self.batch.step, end, nstep=nstep)
        elif self.native is not None:  # each live simulation as below, in C
            live = np.flatnonzero(self.alive)
            before = len(slide.events)
            ctrl = self._ctrl[live][:, slide.motors]
            errors = self.native.step(live, self.batch, self.sensordata, ctrl, nstep, self._step)
            for sim, message in errors.items():
                self._stop([sim], "error", end, message)
            if len(slide.events) > before:
                self.batch.set_models(slide.models)
        else:
            left = np.full(self.nsim, nstep)
            command = self._ctrl[:, slide.motors].copy()
            while True:
                going = self.alive & (left > 0)
                if not going.any():
                    break
                single = going & slide.sliding.any(axis=1)
                for n in np.unique(left[going & ~single]):  # the gripping: all they have left
                    bulk = going & ~single & (left == n)
                    self._call(self.batch.step, end, among=bulk, nstep=int(n))
                    left[bulk] = 0
                    self._switch(bulk, nstep - left)
                if single.any():  # their rows only: the same numbers, row by row
                    ids = np.flatnonzero(single)
                    wheels, motors = np.ix_(ids, slide.bodies), np.ix_(ids, slide.motors)
                    qvel = self._qvel[ids]
                    self._xfrc[wheels] = slide.forces(
                        self._qpos[ids], qvel, self.sensordata[ids], ids
                    )
                    self._ctrl[motors] = slide.servo_ctrl(command[ids], qvel, ids)
                    self._call(self.batch.step, end, among=single, nstep=1)
                    self._ctrl[motors] = command[ids]
                    left[single] -= 1
                    self._switch(single, nstep - left)
        self._step += nstep
        if self._progress is not None:
            self._progress(nstep * self.nsim)

    def _switch(self, sims: np.ndarray, done: np.ndarray) -> None:
        """Grip or slide the wheels of ``sims`` (a mask) by their slip, ``done`` steps into
        this call; their models are set again where a wheel switched."""
        slide = self.slide
        switched = slide.update(
            self._step + done, self._qpos, self._qvel, self.sensordata, among=sims
        )
        if switched.size:
            gripping = ~slide.sliding.any(axis=1)
            self._xfrc[np.ix_(gripping, slide.bodies)] = 0.0
            self.batch.set_models(slide.models)

    def fine(self, row: np.ndarray) -> bool:
        """Never: a batch counts every sample in `check`."""
        return False

    def check(
        self, rows: np.ndarray, times: np.ndarray, segments: np.ndarray, ctrl: np.ndarray
    ) -> None:
        """Stop the simulations that faulted at the latest sample (one sample at a time)."""
        self._samples += len(rows)
        self._check_state(float(times[-1]))


class _Indexed:
    """``array[index] = value`` as ``view[:] = value`` (for motors that are not side by side)."""

    def __init__(self, array: np.ndarray, index: list[int]):
        self._array, self._index = array, index

    def __setitem__(self, key: slice, value) -> None:
        self._array[self._index] = value


def _slide_probe(probe, slide, count: int):
    """``probe`` (a shallow copy of ``slide``) made a scratch `SlideFriction` judging ``count``
    rows as if each were its own simulation, every wheel gripping: `SlideFriction.update` on it
    says which rows start a slide, without touching the real one's state or models."""
    probe.nsim = count
    probe.enabled = np.broadcast_to(slide.enabled, (count,)).copy()
    probe.sliding = np.zeros((count, 2), dtype=bool)
    probe.calm = np.zeros((count, 2), dtype=np.int64)
    probe.last_slip = np.zeros((count, 2, 2))
    probe.mu = np.broadcast_to(slide.mu, (count, 1)).copy()
    scratch = types.SimpleNamespace(geom_condim=np.zeros(int(slide.geoms.max()) + 1, np.int32))
    probe.models = [scratch] * count
    probe.events = []
    return probe
