"""Step the vehicle yourself: reset to a pose, command wheel speeds or a twist, read the state.

`Stepper` is the library's control API, for a user's own controller (a path tracker, an RL policy
through `twowheel_mj.control.env`, a ``cmd_vel`` loop) and for the viewer. It drives the same
stepping core as `twowheel_mj.physics.sim.simulate` (`twowheel_mj.physics.loop.Loop` on a
`SingleEngine`): the same settling, servo model (load feedforward included), recording and fault
checks, so a command sequence held until each of a `Program`'s segment ends
(`Stepper.hold_until`, or `Stepper.step` with ``until``) gives that program's step-profile
trajectory bit for bit, whatever the control period: a segment whose duration is not a whole
number of periods ends with a shorter one. A period whose sample is its end (the default) runs
in one C call where the slide model's C loop builds (`twowheel_mj.physics.slide_native`:
command, steps, checks, sample and observation), the same numbers as the Python period.

Commands are held for one control period (an integer number of physics steps; periods tick
from the reset, ``until`` ends one early) and jump between periods, as a motor controller's
setpoints do; the servos' torque limit shapes each jump. Units:
wheel speeds are the paper's V_L, V_R, linear speeds of the wheel contacts (m/s); a twist is
(v m/s of P along its heading, omega rad/s CCW), V_L,R = v -+ omega L (eqs. 5-7 inverted).

Example::

    stepper = Stepper(VehicleParams.indoor(), control_period=0.02)
    obs = stepper.reset()
    for _ in range(100):
        obs = stepper.step_twist(0.1, 0.5)   # R = 0.2 m, CCW
    trajectory = stepper.trajectory()         # with the commands' kinematics as reference
"""

from __future__ import annotations

import math
import operator
from typing import NamedTuple

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.physics.assembly import build_trajectory
from twowheel_mj.physics.engines import SingleEngine
from twowheel_mj.physics.faults import MAX_WHEEL_LIFT, SimulationError
from twowheel_mj.physics.loop import Loop
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import check_record_every
from twowheel_mj.physics.slide_native import NativePeriod
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Vehicle, yaw_of_floats
from twowheel_mj.utils.inputs import choice, finite_number, integer
from twowheel_mj.utils.inputs import pose as inputs_pose

__all__ = ["Observation", "Stepper"]

_TWO_PI = 2.0 * math.pi


class Observation(NamedTuple):
    """The vehicle's state after a control period (sensors read one physics step late, as in
    every runner: see `twowheel_mj.physics.loop`).

    Attributes:
      time: the state's time (s) since the reset.
      pose: (x m, y m, theta rad) of P; theta continuous since the reset (not wrapped).
      twist: (v m/s forward along the heading, omega rad/s yaw rate) of P.
      wheel_angle: encoder angles (left, right) (rad).
      wheel_speed: wheel spin rates (left, right) (rad/s).
      normal_force: contact normal forces (left wheel, right wheel, caster) (N).
      lift: wheel centres' rise above their resting height (left, right) (m).
      command: the wheel speeds in force over the period (V_L, V_R) (m/s).
    """

    time: float
    pose: np.ndarray
    twist: np.ndarray
    wheel_angle: np.ndarray
    wheel_speed: np.ndarray
    normal_force: np.ndarray
    lift: np.ndarray
    command: np.ndarray


# The tuple's own constructor, as the NamedTuple's ``__new__`` calls it (without that Python
# frame: an observation is made every control period).
_new_observation = tuple.__new__


class Stepper:
    """One vehicle, stepped a control period at a time.

    Args:
      params: vehicle parameters (default the paper's); give this or ``vehicle``.
      vehicle: a prebuilt `Vehicle` (skips compiling).
      control_period: how long each command is held (s); a whole number of physics steps.
      record_every: sample period of `trajectory` (physics steps); default one control period.
      max_wheel_lift: the lift fault threshold (m), as in `twowheel_mj.physics.sim.simulate`; None
        records lift without faulting.
      record: False keeps only the latest sample (a long ``cmd_vel`` loop: memory stays flat);
        `trajectory` is then unavailable.
      hold: ``"step"`` (default): each command from the period's first physics step, as a
        setpoint jumps; ``"ramp"``: the command moves linearly from the last one to the new
        one over the period (a step at a time, with its rate in the servo's feedforward), so
        the wheels never see a jump: a period's lag for no slip from the jumps.

    Raises:
      ValueError: a control period that is not a positive whole number of timesteps, or (as
        ``record_every``) so long that the fastest spin turns pi in it.
    """

    def __init__(
        self,
        params: VehicleParams | None = None,
        *,
        vehicle: Vehicle | None = None,
        control_period: float = 0.02,
        record_every: int | None = None,
        max_wheel_lift: float | None = MAX_WHEEL_LIFT,
        record: bool = True,
        hold: str = "step",
    ):
        if vehicle is None:
            vehicle = Vehicle.build(params)
        elif params is not None:
            raise ValueError("give params or vehicle, not both")
        self.vehicle = vehicle
        timestep = float(vehicle.model.opt.timestep)
        period = finite_number("control_period", control_period, "s", minimum=0.0, strict=True)
        steps = round(period / timestep)
        if steps < 1 or not math.isclose(steps * timestep, period, rel_tol=1e-9):
            raise ValueError(
                f"control_period must be a whole number of {timestep:g} s timesteps, got "
                f"{control_period!r} s"
            )
        self.control_steps = steps
        self.control_period = steps * timestep
        self.record_every = steps if record_every is None else check_record_every(record_every)
        self.max_wheel_lift = max_wheel_lift
        geometry = vehicle.geometry
        self.half_width = geometry.half_width
        self.wheel_radius = geometry.wheel_radius
        self.max_wheel_speed = geometry.max_wheel_speed * geometry.wheel_radius  # m/s
        self._limit = self.max_wheel_speed * (1 + 1e-12)  # as `_checked_speeds` allows
        # The heading is unwrapped between observations (and samples): neither may be long
        # enough for the fastest spin, omega = V_max / L, to turn half a revolution.
        longest = math.pi * self.half_width / self.max_wheel_speed
        for name, steps_apart in (("control_period", steps), ("record_every", self.record_every)):
            if steps_apart * timestep >= longest:
                raise ValueError(
                    f"{name} spans {steps_apart * timestep:g} s: the fastest spin of this vehicle "
                    f"({self.max_wheel_speed / self.half_width:.3g} rad/s) would turn pi in it "
                    f"and the heading could not be followed; use less than {longest:.3g} s"
                )
        self.record = record
        self.hold = choice("hold", hold, ("step", "ramp"))
        s = vehicle.sensor_slices()
        # What an observation reads of the sensors (``sensordata.tolist()``, read once per
        # period): x y, quaternion w x y z, linear velocity x y, yaw rate, wheel angles, wheel
        # speeds, normal forces L R caster, wheel centre heights L R.
        self._pick = operator.itemgetter(
            s["axle_pos"].start, s["axle_pos"].start + 1, *range(s["axle_quat"].start,
            s["axle_quat"].stop), s["axle_linvel"].start, s["axle_linvel"].start + 1,
            s["axle_angvel"].start + 2, s["left_wheel_angle"].start,
            s["right_wheel_angle"].start, s["left_wheel_speed"].start,
            s["right_wheel_speed"].start, s["left_wheel_touch"].start,
            s["right_wheel_touch"].start, s["caster_touch"].start,
            s["left_wheel_pos"].start + 2, s["right_wheel_pos"].start + 2,
        )  # fmt: skip
        self._rest = (0.0, 0.0)  # the wheel centres' rest heights (m), set at the reset
        self._engine: SingleEngine | None = None
        self._period: NativePeriod | None = None
        self._loop: Loop | None = None
        self.fault: SimulationError | None = None
        self._pose0 = (0.0, 0.0, 0.0)
        self._heading = 0.0
        self._command = (0.0, 0.0)
        self._segment = 0

    # Reset ---------------------------------------------------------------------------------

    def reset(
        self,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        *,
        speeds: tuple[float, float] = (0.0, 0.0),
    ) -> Observation:
        """Place P at ``pose`` (x m, y m, theta rad), settle at rest, and optionally put the
        vehicle in the steady motion of wheel speeds ``speeds`` (V_L, V_R) (m/s), held until the
        first step. Clears the recording and the fault.

        Raises:
          ValueError: a pose or speeds that are not finite numbers, speeds beyond the servos.
          SimulationError: MuJoCo warned while settling.
        """
        pose = _pair_or_triple("pose", pose, 3, "(m, m, rad)")
        pose = inputs_pose("pose", pose)  # the one bound on poses (utils.inputs.pose)
        pair = _pair_or_triple("speeds", speeds, 2, "(V_L, V_R) m/s")
        v_left, v_right = self._checked_speeds(*pair, "speeds")
        engine = SingleEngine(self.vehicle, max_wheel_lift=self.max_wheel_lift)
        engine.settle(pose)
        if v_left or v_right:
            engine.set_motion(v_left, v_right)
        self._engine = engine
        self._rest = engine._faults.rest_floats
        self._period = None  # the control period in C, where the slide model's C loop builds
        if engine.native is not None:
            picked = self._pick(range(engine.model.nsensordata))  # the indices it reads
            self._period = NativePeriod(engine.native, engine, picked, self.control_steps,
                                        _TWO_PI)  # fmt: skip
        # The first command is the first step's: the motion set here is the state, not a command.
        self._loop = Loop(engine, record_every=self.record_every)
        self._command = (v_left, v_right)
        self._pose0 = pose
        self._heading = pose[2]
        self._segment = 0
        self.fault = None
        return self.observation()

    # Step ----------------------------------------------------------------------------------

    def step(
        self,
        v_left: float,
        v_right: float,
        *,
        segment: int | None = None,
        until: float | None = None,
    ) -> Observation:
        """Hold wheel speeds (V_L, V_R) (m/s) for one control period.

        Periods end on the control clock, every ``control_period`` from the reset, or earlier
        at ``until``: a command can be held for a time that is not a whole number of periods
        (the last period is shorter), and the next period runs to the clock's next tick.

        Args:
          v_left, v_right: the commands (m/s), within +-``max_wheel_speed``.
          segment: label the period with a segment index (for `trajectory`); default the last.
          until: end the period at this time (s since the reset, on the nearest physics step,
            as `twowheel_mj.physics.sim.simulate` places a segment boundary) if it comes first;
            it must lie at least one physics step ahead. Holding a program's segments until
            their ends (``program.start_times()[1:]``) gives its step-profile run bit for bit.

        Returns:
          The observation at the period's end. A fault (lift, flip, MuJoCo warning) ends the
          episode: ``fault`` holds the `SimulationError` and further steps raise.

        Raises:
          ValueError: a command that is not a finite number or beyond the servo range (named),
            an ``until`` not ahead of the current step, stepping before `reset` or after a fault.
        """
        return self._observation(self._step(v_left, v_right, segment, until, array=True))

    def _step(self, v_left, v_right, segment, until, *, array: bool = False):
        """`step`'s period; the observation as `_state`'s floats (what `TrackEnv` reads), or
        with ``array`` possibly as a fresh array of them (for `step`'s `Observation`)."""
        loop = self._loop
        if loop is None or self.fault is not None:
            loop = self._ready()  # raises
        limit = self._limit
        # Floats within the servo range pass at once (a NaN fails the comparison and, with an
        # int or a numpy number, meets the named checks).
        fast = type(v_left) is float and type(v_right) is float
        if not (fast and -limit <= v_left <= limit and -limit <= v_right <= limit):
            v_left, v_right = self._checked_speeds(v_left, v_right, "wheel speed command")
        if segment is not None:
            self._segment = integer("segment", segment, minimum=0)
        steps = self.control_steps
        n = steps - loop.step % steps  # to the clock's next tick
        if until is not None:
            n = min(n, self._steps_until(until))
        previous, self._command = self._command, (v_left, v_right)
        values = state = None
        try:
            if self.hold == "step":  # a setpoint jump: one stepping call in C, one read after it
                r = self.wheel_radius
                period = self._period
                if period is not None:  # the whole period in C, observation and all
                    block = period.block
                    block.heading = self._heading
                    block.command[0], block.command[1] = v_left, v_right
                if period is not None and loop.hold_in_c(
                    (v_left / r, v_right / r), self._segment, n, period
                ):
                    state = period.state.copy() if array else period.state.tolist()  # fine
                    self._heading = block.heading
                else:
                    values = loop.hold((v_left / r, v_right / r), self._segment, n)
            else:  # a straight line from the last setpoint to this one over the period
                start = np.array(previous) / self.wheel_radius
                change = np.array((v_left, v_right)) / self.wheel_radius - start
                accel = change / (n * loop.dt)  # rad/s^2, for the servo's feedforward
                for i in range(1, n + 1):
                    loop.send(start + change * (i / n), accel, self._segment)
                    loop.advance(1)
                if loop.step % self.record_every:
                    loop.sample()  # a period end is always a sample
                loop.check()
        except SimulationError as error:
            self.fault = error
        if not self.record:
            loop.forget()
        if state is not None:
            return state
        if values is None:
            values = self._engine.sensordata.tolist()
        return self._state(values)

    def step_twist(
        self, v: float, omega: float, *, segment: int | None = None, until: float | None = None
    ) -> Observation:
        """Hold the body twist (v m/s, omega rad/s) for one control period: V_L,R = v -+ omega L.

        Raises:
          ValueError: as `step`, naming v or omega when not finite.
        """
        v_left, v_right = kinematics.from_twist(v, omega, self.half_width)  # checks v, omega
        return self.step(v_left, v_right, segment=segment, until=until)

    def hold_until(
        self, v_left: float, v_right: float, until: float, *, segment: int | None = None
    ) -> Observation:
        """Hold wheel speeds (V_L, V_R) (m/s) period after period until ``until`` (s since the
        reset, on the nearest physics step), the last period shorter if it must be: `step`
        with ``until`` repeated. Stops early on a fault (``fault`` is set).

        Raises:
          ValueError: as `step`.
        """
        observation = self.step(v_left, v_right, segment=segment, until=until)
        end = round(until / self._loop.dt)
        while self.fault is None and self._loop.step < end:
            observation = self.step(v_left, v_right, segment=segment, until=until)
        return observation

    # Read ----------------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Time of the state the last observation holds (s)."""
        loop = self._require_reset()
        return max(loop.step - 1, 0) * loop.dt

    @property
    def data(self):
        """The ``mujoco.MjData`` being stepped (to render or inspect; do not step it yourself)."""
        self._require_reset()
        return self._engine.data

    @property
    def steps(self) -> int:
        """Physics steps run since the reset."""
        return self._require_reset().step

    def observation(self) -> Observation:
        """The state now (see `Observation`)."""
        return self._observation(self._state_now())

    def _state_now(self) -> list[float]:
        """`_state` of the sensors now."""
        self._require_reset()
        return self._state(self._engine.sensordata.tolist())

    def _state(self, values: list[float]) -> list[float]:
        """The observation's 16 numbers, in its fields' order, from the sensors ``values``
        (``sensordata.tolist()``): plain floats, the heading followed from the last one."""
        (
            x,
            y,
            w,
            qx,
            qy,
            qz,
            vx,
            vy,
            rate,
            angle_left,
            angle_right,
            spin_left,
            spin_right,
            normal_left,
            normal_right,
            normal_caster,
            height_left,
            height_right,
        ) = self._pick(values)
        yaw = yaw_of_floats(w, qx, qy, qz)
        # Continuous heading: the branch nearest the previous observation's (a period turns
        # less than pi, checked at construction).
        heading = yaw + _TWO_PI * round((self._heading - yaw) / _TWO_PI)
        self._heading = heading
        speed = vx * math.cos(heading) + vy * math.sin(heading)
        rest_left, rest_right = self._rest
        command_left, command_right = self._command
        return [x, y, heading, speed, rate, angle_left, angle_right, spin_left, spin_right,
                normal_left, normal_right, normal_caster, height_left - rest_left,
                height_right - rest_right, command_left, command_right]  # fmt: skip

    def _observation(self, state: list[float]) -> Observation:
        """`_state`'s numbers (a list, or a fresh array of them) as an `Observation`: one
        array, each field a view of its part."""
        loop = self._loop
        out = state if type(state) is np.ndarray else np.array(state)
        return _new_observation(
            Observation,
            (max(loop.step - 1, 0) * loop.dt, out[0:3], out[3:5], out[5:7], out[7:9], out[9:12],
             out[12:14], out[14:16]),
        )  # fmt: skip

    def trajectory(self) -> Trajectory:
        """Everything recorded since the reset, with ``reference`` = the kinematics of the
        commands sent (eqs. 5-7 composed exactly), as `twowheel_mj.physics.sim.simulate` gives."""
        loop = self._require_reset()
        if not self.record:
            raise ValueError("this stepper was made with record=False: it keeps no trajectory")
        if not loop.change_ctrl:
            raise ValueError("nothing was stepped since the reset: step before asking for it")
        return build_trajectory(self.vehicle, loop.recording(), self._pose0)

    # Helpers -------------------------------------------------------------------------------

    def _require_reset(self) -> Loop:
        if self._loop is None:
            raise ValueError("call reset() before stepping or reading the stepper")
        return self._loop

    def _ready(self) -> Loop:
        loop = self._require_reset()
        if self.fault is not None:
            raise ValueError(f"the episode ended on a fault ({self.fault}); call reset()")
        return loop

    def _steps_until(self, until) -> int:
        """Physics steps from now to ``until`` (s since the reset, on the nearest step), >= 1."""
        loop = self._loop
        until = finite_number("until", until, "s")
        steps = round(until / loop.dt) - loop.step
        if steps < 1:
            raise ValueError(
                f"until = {until:g} s is not ahead of the current step (t = "
                f"{loop.step * loop.dt:g} s, steps of {loop.dt:g} s)"
            )
        return steps

    def _checked_speeds(self, v_left, v_right, name: str) -> tuple[float, float]:
        """(V_L, V_R) as floats within the servo range, else ValueError naming ``name``."""
        limit = self.max_wheel_speed
        values = []
        for side, value in (("V_L", v_left), ("V_R", v_right)):
            if type(value) is not float or not math.isfinite(value):  # the fast path: floats
                value = finite_number(f"{name} {side}", value, "m/s")
            values.append(value)
            if abs(value) > limit * (1 + 1e-12):
                raise ValueError(
                    f"{name} {side} = {value:g} m/s is beyond the wheel servo range +-{limit:.4g} "
                    f"m/s of this vehicle"
                )
        return values[0], values[1]


def _pair_or_triple(name: str, value, size: int, unit: str) -> tuple[float, ...]:
    """``value`` as ``size`` finite floats, else ValueError naming ``name``."""
    array = np.asarray(value, dtype=object)
    if array.shape != (size,):
        raise ValueError(f"{name} must be {size} numbers {unit}, got {value!r}")
    return tuple(finite_number(f"{name}[{i}]", v) for i, v in enumerate(array))
