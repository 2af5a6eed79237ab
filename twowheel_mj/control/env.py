"""``twowheel_mj/Track-v0``: follow a program's reference path, as a Gymnasium environment.

The task: drive the MuJoCo vehicle along the reference of a `Program` (default the paper's
stadium) by choosing, every control period, the wheel speeds (``action="wheels"``), a body
twist (``action="twist"``) or a correction to the reference's own twist
(``action="residual"``). The reference is the program under the default motion profile
(`twowheel_mj.analytic.profiles`: acceleration-limited ramps that stop between segments), the path
a torque-limited vehicle can follow; its no-slip kinematics (eqs. 5-7) give the pose and the
feed-forward twist at every instant. The physics is `twowheel_mj.control.stepper.Stepper`: the
project's stepping core, servo model and fault checks.

Registration: ``import twowheel_mj`` registers the id (without importing MuJoCo or this module),
and so does Gymnasium's plugin entry point (``gymnasium.envs`` in pyproject.toml), whichever of
gymnasium and twowheel_mj is imported first::

    import gymnasium as gym
    import twowheel_mj  # registers twowheel_mj/Track-v0 (and `gym.make` alone finds it too)

    env = gym.make("twowheel_mj/Track-v0", program="bowtie", action="twist")

The registered spec has ``max_episode_steps`` = `MAX_EPISODE_STEPS` (the longest built-in at
20 ms); the environment truncates at its program's end itself, so that is only a cap (pass
``max_episode_steps`` to `gymnasium.make` for a longer program or a shorter period).

Spaces (float32; ``V_max`` is the servo range in m/s, ``L`` the half track width):

- action ``"wheels"``: (V_L, V_R) in m/s, each in [-V_max, V_max];
  ``"twist"``: (v m/s, omega rad/s) in [-V_max / 2, V_max / 2] x [-V_max / (2 L), V_max / (2 L)],
  the largest box whose every twist the servos can do (|v| + |omega| L <= V_max);
  ``"residual"``: (dv, domega) in [-1, 1]^2, added to the reference's twist as fractions
  ``residual_scale`` of that twist box, the sum clipped to the box: zero is the feed-forward.
  ``normalize=True`` gives "wheels" and "twist" in [-1, 1]^2 too (mapped linearly onto the box).
  An action outside the box is clipped to it (``strict=True``: a ValueError instead, but the
  last ulp of a rescaling wrapper, `ROUNDING`); one of another shape, not finite or not
  numbers is always a ValueError.
- observation, float32, shape (10,):

  ====  ===========  ====  ===========================================================
  #     name         unit  meaning
  ====  ===========  ====  ===========================================================
  0     e_x          m     reference position minus P's, along P's heading
  1     e_y          m     the same, to P's left
  2     e_theta      rad   reference heading minus P's, wrapped to (-pi, pi]
  3     v            m/s   P's measured speed along its heading
  4     omega        rad/s measured yaw rate (CCW > 0)
  5     v_ref        m/s   the reference's speed over the period ahead (feed-forward: its
                           value at the period's middle)
  6     omega_ref    rad/s the same for the reference's yaw rate
  7     V_L          m/s   left wheel contact speed (spin rate times radius)
  8     V_R          m/s   right wheel contact speed
  9     time_left    s     until the program's end
  ====  ===========  ====  ===========================================================

- reward (``reward="tracking"``, docs/rl.md gives the reasoning), per step:
  ``exp(-|e| / position_scale - |e_theta| / heading_scale) - effort_weight * effort``, with
  |e| the position error (m), effort = (a_L^2 + a_R^2) / 2 of the wheel speeds sent over V_max
  (dimensionless, in [0, 1]); minus ``terminal_penalty`` on the step that terminates. Every
  step on the path earns up to 1, so staying and tracking well is worth most; leaving forfeits
  the rest and pays the penalty. ``reward="legacy"``: the former
  ``-(|e| + heading_weight |e_theta| + effort_weight effort)``, which pays for getting lost early.
- terminated: the physics faulted (a wheel lifted, the vehicle flipped, MuJoCo diverged), or the
  position error passed ``max_error`` (m). truncated: the program's end was reached.
- ``info``, the same keys at reset and at every step: ``position_error`` (m),
  ``heading_error`` (rad), ``time`` (s along the program), ``fault`` (the message, or None),
  ``friction`` (the wheels' mu this episode), ``reward_tracking``, ``reward_effort``,
  ``reward_terminal`` (the reward's terms; they sum to it; 0 at reset).

Resets: by default each seeded reset starts at a random period along the reference
(``random_start``), moving at the reference's wheel speeds there, with a uniform pose offset
(``start_noise``: position m, heading rad). ``random_start=False, start_noise=(0, 0)`` starts every
episode at the program's start, at rest. ``reset(options={"start": k})`` starts at period k
(0: the program's start) and ``{"pose": (x, y, theta)}`` at a chosen pose (the noise adds to
both). ``friction_range`` randomises the wheel friction (a uniform mu, written into the wheel
geoms of the one compiled model). The reference is planned once, for the vehicle's nominal
friction.

A vehicle whose L is not the paper's gets the built-in programs (``"stadium"``, ``"bowtie"``)
scaled to it (`scaled_builtin`); a `Program` or file it cannot drive is refused with the hint.
"""

from __future__ import annotations

import math
import os
import sys

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from twowheel_mj.analytic.profiles import profile_program
from twowheel_mj.analytic.programs import BUILTIN_PROGRAMS, plan_for, resolve_program, scaled
from twowheel_mj.analytic.segments import PAPER_HALF_WIDTH, Program
from twowheel_mj.control.registration import ENV_ID, MAX_EPISODE_STEPS, register
from twowheel_mj.control.stepper import Stepper
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import check_program
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.render.renderer import check_frame_size
from twowheel_mj.utils.inputs import choice, finite_number, integer
from twowheel_mj.utils.inputs import pose as inputs_pose

__all__ = ["ENV_ID", "INFO_KEYS", "MAX_EPISODE_STEPS", "TrackEnv", "register", "scaled_builtin"]


MEASURED_SPEED_BOUND = 100.0
"""Bound of the measured speeds in the observation (v, omega, V_L, V_R), in servo ranges.
Random full-range actions every 20 ms measured (3,000 steps each): the paper car 0.26 of its
range, the indoor robot 28 on its wheels and 2.9 on omega: its 30 g wheels overshoot when the
torque-limited servo clamps a full-range jump (the clamp-then-implicit effect of
docs/motion_profiles.md), a wheel in the air spinning up."""

ROUNDING = 1 + 1e-6
"""In strict mode, an action this close outside the box (relative) is its edge:
``RescaleAction`` maps 1.0 to ``high * (1 + ulp)``, and a float32 policy output rounds (float32's
ulp is 1.2e-7 relative). Anything further is refused."""

SCALE_OF_PAPER = 0.1
"""``position_scale`` default on the paper car (m): the issue's 10 cm target; other vehicles get
it times L / 1.8 m (the indoor robot 4.4 mm)."""

MAX_ERROR_OF_PAPER = 1.0
"""``max_error`` default on the paper car (m), times L / 1.8 m on others: off the path (10
position scales, where the tracking term is exp(-10) = 4.5e-5 of its best)."""


def scaled_builtin(name: str, params: VehicleParams) -> Program:
    """The built-in program ``name`` for the vehicle ``params``: the paper's own on a paper-sized
    vehicle; else every length scaled by L / 1.8 m and every wheel speed so that the fastest is
    a third of the servo range (the paper car's stadium uses 0.19 of its 10.5 m/s), with
    `twowheel_mj.analytic.programs.scaled` (each segment keeps its shape and motion type)."""
    if math.isclose(params.half_width, PAPER_HALF_WIDTH, rel_tol=1e-9):
        return resolve_program(name, half_width=params.half_width)
    program = resolve_program(name)
    fastest = max(max(abs(s.v_left), abs(s.v_right)) for s in program.segments)
    limit = params.max_wheel_speed * params.wheel_radius
    return scaled(program, params.half_width, min(1.0, limit / (3.0 * fastest)))


def _wrap(angle: float) -> float:
    """``angle`` (rad) wrapped to (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


INFO_KEYS = ("position_error", "heading_error", "time", "fault", "friction",
              "reward_tracking", "reward_effort", "reward_terminal")  # fmt: skip


class TrackEnv(gymnasium.Env):
    """Follow a program's reference with the MuJoCo vehicle (see the module docstring).

    Args:
      program: a built-in name (``"stadium"``, ``"bowtie"``), a JSON program file, or a
        `Program` planned for the vehicle's L.
      vehicle: a preset (``"paper"``, ``"indoor"``, ``"plain_servo"``), a JSON vehicle file or a
        `VehicleParams`.
      action: ``"wheels"`` (V_L, V_R m/s), ``"twist"`` (v m/s, omega rad/s) or ``"residual"``
        (a correction of the reference's twist, in [-1, 1]^2).
      normalize: "wheels" and "twist" actions in [-1, 1]^2 instead of SI units.
      strict: an action outside the box is a ValueError instead of clipped.
      residual_scale: the residual's reach, a fraction of the twist box (0 < s <= 2).
      control_period: how long each action is held (s), whole physics steps.
      reward: ``"tracking"`` (bounded, positive; default) or ``"legacy"`` (negative error).
      position_scale: the tracking term's position scale (m); default 0.1 m x L / 1.8 m.
      heading_scale: its heading scale (rad).
      effort_weight: weight of the effort (per step).
      terminal_penalty: paid once on terminating (``"tracking"`` only).
      heading_weight: the legacy reward's heading weight (m per rad).
      max_error: terminate when the position error passes this (m); default 1 m x L / 1.8 m;
        None never (the observation's error bounds are then infinite).
      random_start: start seeded resets at a random period along the reference.
      start_noise: (position m, heading rad) half-ranges of the seeded start offset; default
        (position_scale / 2, 0.05).
      friction_range: (low, high) of a seeded uniform wheel friction; None keeps the vehicle's.
      render_mode: None, ``"rgb_array"`` or ``"human"`` (MuJoCo's passive viewer; refused
        without a display).
      width, height: rendered frame size (px).
      camera: ``"follow"`` (behind and above the vehicle, at its scale), or a camera of the
        scene (``"track"``, ``"top"``).
      hold: how each action is held over its period: ``"step"`` (a setpoint jump) or
        ``"ramp"`` (linear from the last action; `twowheel_mj.control.stepper.Stepper`).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

    def __init__(
        self,
        program: str | Program = "stadium",
        vehicle: str | VehicleParams = "paper",
        *,
        action: str = "wheels",
        normalize: bool = False,
        strict: bool = False,
        residual_scale: float = 0.25,
        control_period: float = 0.02,
        reward: str = "tracking",
        position_scale: float | None = None,
        heading_scale: float = 0.5,
        effort_weight: float = 0.01,
        terminal_penalty: float = 100.0,
        heading_weight: float = 0.5,
        max_error: float | None | str = "default",
        random_start: bool = True,
        start_noise: tuple[float, float] | None = None,
        friction_range: tuple[float, float] | None = None,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
        camera: str = "follow",
        hold: str = "step",
    ):
        self._params = (
            vehicle if isinstance(vehicle, VehicleParams) else VehicleParams.resolve(vehicle)
        )
        half_width = self._params.half_width
        size = half_width / PAPER_HALF_WIDTH  # the vehicle's scale against the paper car
        if isinstance(program, str) and program in BUILTIN_PROGRAMS:
            program = scaled_builtin(program, self._params)
        elif not isinstance(program, Program):  # a Program planned for another L: check_program
            program = plan_for(program, half_width=half_width)[0]
        self.program = program
        self.action_kind = choice("action", action, ("wheels", "twist", "residual"))
        self.normalize = bool(choice("normalize", normalize, (True, False)))
        self.strict = bool(choice("strict", strict, (True, False)))
        self.residual_scale = finite_number(
            "residual_scale", residual_scale, minimum=0, strict=True
        )
        if self.residual_scale > 2:
            raise ValueError(f"residual_scale must be in (0, 2], got {residual_scale!r}")
        self.reward_kind = choice("reward", reward, ("tracking", "legacy"))
        if position_scale is None:
            position_scale = SCALE_OF_PAPER * size
        self.position_scale = finite_number("position_scale", position_scale, "m", minimum=0,
                                            strict=True)  # fmt: skip
        self.heading_scale = finite_number("heading_scale", heading_scale, "rad", minimum=0,
                                           strict=True)  # fmt: skip
        self.effort_weight = finite_number("effort_weight", effort_weight, minimum=0)
        self.terminal_penalty = finite_number("terminal_penalty", terminal_penalty, minimum=0)
        self.heading_weight = finite_number("heading_weight", heading_weight, "m/rad", minimum=0)
        if isinstance(max_error, str) and max_error == "default":
            max_error = MAX_ERROR_OF_PAPER * size
        self.max_error = None
        if max_error is not None:
            self.max_error = finite_number("max_error", max_error, "m", minimum=0, strict=True)
        self.random_start = bool(choice("random_start", random_start, (True, False)))
        if start_noise is None:
            start_noise = (0.5 * self.position_scale, 0.05)
        noise = tuple(start_noise) if np.ndim(start_noise) == 1 else ()
        if len(noise) != 2:
            raise ValueError(f"start_noise must be (position m, heading rad), got {start_noise!r}")
        self.start_noise = (
            finite_number("start_noise[0]", noise[0], "m", minimum=0),
            finite_number("start_noise[1]", noise[1], "rad", minimum=0),
        )
        self.friction_range = None
        if friction_range is not None:
            if np.ndim(friction_range) != 1 or len(friction_range) != 2:
                raise ValueError(
                    f"friction_range must be (low, high) or None, got {friction_range!r}"
                )
            low = finite_number("friction_range[0]", friction_range[0], minimum=0, strict=True)
            high = finite_number("friction_range[1]", friction_range[1], minimum=low)
            self.friction_range = (low, high)
        _check_render_mode(render_mode)
        self.render_mode = render_mode

        vehicle_model = Vehicle.build(self._params)
        try:  # a reference the servos can drive
            check_program(self.program, vehicle_model)
        except ValueError as error:
            raise ValueError(
                f"{error}; scale the program to this vehicle with "
                "twowheel_mj.analytic.programs.scaled(program, half_width, speed_scale), as a "
                "built-in given by name is (TrackEnv('stadium', vehicle=...))"
            ) from None
        check_frame_size(vehicle_model.model, width, height)
        self._camera_id = -1
        if camera != "follow":
            self._camera_id = mujoco.mj_name2id(
                vehicle_model.model, mujoco.mjtObj.mjOBJ_CAMERA, camera
            ) if isinstance(camera, str) else -1  # fmt: skip
            if self._camera_id < 0:
                raise ValueError(
                    f"camera must be 'follow' or a camera of the scene (top, track), got {camera!r}"
                )
        self.width, self.height, self.camera = width, height, camera
        wheels = vehicle_model.index
        self._wheel_geoms = [wheels.left_wheel_geom, wheels.right_wheel_geom]
        self._stepper = Stepper(vehicle=vehicle_model, control_period=control_period, hold=hold)
        self._wheel_radius = self._stepper.wheel_radius
        self.control_period = self._stepper.control_period
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.control_period}
        self._reference(vehicle_model)

        v_max = self._stepper.max_wheel_speed
        self._v_max = v_max
        twist_high = (v_max / 2.0, v_max / (2.0 * half_width))
        self._twist_high = twist_high
        if self.action_kind == "wheels":
            box = (v_max, v_max)
        else:
            box = twist_high
        # The SI box the action lands in, and the scale from the action space onto it.
        self._box = box
        if self.action_kind == "residual" or self.normalize:
            high = np.ones(2, dtype=np.float32)
        else:
            high = np.array(box, dtype=np.float32)
        self.action_space = spaces.Box(-high, high, dtype=np.float32)
        self._high = (float(high[0]), float(high[1]))
        if self.action_kind == "residual":
            self._gain = (self.residual_scale * box[0], self.residual_scale * box[1])
        elif self.normalize:
            self._gain = box
        else:
            self._gain = (1.0, 1.0)
        # Bounds: the errors stay within max_error (the episode ends beyond it) plus what one
        # period can add; the reference within the servo range (check_program); time within
        # the program. The measured speeds within MEASURED_SPEED_BOUND times the servo range.
        reach = (math.inf if self.max_error is None else self.max_error) + 2 * v_max * (
            self.control_period
        )
        rate = v_max / half_width
        fast = MEASURED_SPEED_BOUND
        high = np.array([reach, reach, math.pi, fast * v_max, fast * rate, v_max, rate,
                         fast * v_max, fast * v_max, self.reference_duration],
                        dtype=np.float32)  # fmt: skip
        low = -high
        low[-1] = 0.0
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._renderer = None
        self._viewer = None
        self._scene_extras = None
        self._period = 0
        self._friction = self._params.friction

    @property
    def dt(self) -> float:
        """Simulated time per `step` (s): the control period."""
        return self.control_period

    # The reference ------------------------------------------------------------------------

    def _reference(self, vehicle: Vehicle) -> None:
        """The reference pose and twist at every observation's time (one step late)."""
        profile = profile_program(self.program, max_accel=vehicle.params.accel_limit)
        steps = self._stepper.control_steps
        dt = float(vehicle.model.opt.timestep)
        self.n_periods = max(1, math.ceil(profile.duration / self.control_period - 1e-9))
        k = np.arange(self.n_periods + 1)
        times = np.maximum(k * steps - 1, 0) * dt  # the state an observation holds
        # Python floats, one row per period: indexing them is cheaper than numpy's per step.
        self._ref_pose = profile.pose(times)
        self._ref_rows = self._ref_pose.tolist()
        # The feed-forward for the period ahead: the reference's speeds at its middle, the
        # single command that best holds a ramping reference over the period.
        speeds = profile.speeds_at((k + 0.5) * self.control_period)
        half_width = self._params.half_width
        self._ref_twist = np.column_stack(
            [0.5 * (speeds[:, 0] + speeds[:, 1]), (speeds[:, 1] - speeds[:, 0]) / (2 * half_width)]
        )
        self._ref_twist_rows = self._ref_twist.tolist()
        self._ref_speeds = profile.speeds_at(k * self.control_period)  # to start moving at k
        self.reference_duration = profile.duration
        self._time_left = np.maximum(profile.duration - k * self.control_period, 0.0).tolist()

    # Gymnasium API ------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = {} if options is None else options
        unknown = sorted(set(options) - {"pose", "start"}) if isinstance(options, dict) else None
        if unknown is None or unknown:
            raise ValueError(f"options may hold only 'pose' and 'start', got {options!r}")
        friction = self._params.friction
        if self.friction_range is not None:
            friction = float(self.np_random.uniform(*self.friction_range))
        # The wheels' contacts take the wheel's friction (priority 1): one compiled model, its
        # friction written in place, as MuJoCo domain randomisation does (compiling per reset
        # would cost 20 ms, measured, and a model each). The reference keeps the nominal mu.
        self._stepper.vehicle.model.geom_friction[self._wheel_geoms, 0] = friction
        self._friction = friction
        start = 0
        if "start" in options:
            start = integer("options['start']", options["start"], minimum=0)
            if start >= self.n_periods:
                raise ValueError(
                    f"options['start'] must be a period before the end ({self.n_periods}), "
                    f"got {start}"
                )
        elif self.random_start:
            start = int(self.np_random.integers(0, self.n_periods))
        x0, y0, theta0 = self._ref_rows[start] if start else self.program.pose0
        if "pose" in options:  # a chosen start, e.g. to test a recovery
            pose = options["pose"]
            if np.ndim(pose) != 1 or len(pose) != 3:
                raise ValueError(f"options['pose'] must be (x m, y m, theta rad), got {pose!r}")
            x0, y0, theta0 = inputs_pose("options['pose']", pose)  # utils.inputs.pose
        position_noise, heading_noise = self.start_noise
        if position_noise or heading_noise:
            dx, dy = self.np_random.uniform(-position_noise, position_noise, size=2)
            x0, y0 = x0 + float(dx), y0 + float(dy)
            theta0 += float(self.np_random.uniform(-heading_noise, heading_noise))
        speeds = (0.0, 0.0)
        if start:  # moving as the reference does there
            speeds = tuple(float(v) for v in self._ref_speeds[start])
        self._stepper.reset((x0, y0, theta0), speeds=speeds)
        self._period = start
        observation, error, heading = self._observe(self._stepper._state_now())
        info = dict.fromkeys(INFO_KEYS, 0.0)
        info.update(position_error=error, heading_error=heading, time=start * self.control_period,
                    fault=None, friction=friction)  # fmt: skip
        return observation, info

    def step(self, action):
        if type(action) is not np.ndarray or action.shape != (2,) or action.dtype.kind != "f":
            if np.shape(action) != (2,):
                raise ValueError(f"action must have shape (2,), got {np.shape(action)}")
            # lists, tuples, integer arrays: each entry a real number (no str, bool, None)
            action = [finite_number(f"action[{i}]", v) for i, v in enumerate(action)]
        if type(action) is np.ndarray:
            action = action.tolist()  # one read of the array: its numbers as Python scalars
        a, b = float(action[0]), float(action[1])
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ValueError(f"action must be finite, got {[a, b]}")
        high_a, high_b = self._high
        if abs(a) > high_a or abs(b) > high_b:  # the Box's own test, on floats: cheaper
            if self.strict and (abs(a) > high_a * ROUNDING or abs(b) > high_b * ROUNDING):
                raise ValueError(
                    f"action {[a, b]} is outside the action space [{self.action_space.low}, "
                    f"{self.action_space.high}] ({self.action_kind}); strict=True clips nothing"
                )
            a = max(-high_a, min(high_a, a))
            b = max(-high_b, min(high_b, b))
        gain_a, gain_b = self._gain
        a, b = a * gain_a, b * gain_b
        period = self._period
        if self.action_kind == "wheels":
            v_left, v_right = a, b
        else:
            if self.action_kind == "residual":  # the reference's twist, corrected, in the box
                v_ref, omega_ref = self._ref_twist_rows[period]
                box_v, box_omega = self._box
                a = max(-box_v, min(box_v, v_ref + a))
                b = max(-box_omega, min(box_omega, omega_ref + b))
            turn = b * self._params.half_width
            v_left, v_right = a - turn, a + turn
        v_max = self._v_max  # a twist in the box is in the servo range; guard the last ulp
        if not (-v_max <= v_left <= v_max and -v_max <= v_right <= v_max):
            v_left = max(-v_max, min(v_max, v_left))
            v_right = max(-v_max, min(v_max, v_right))
        state = self._stepper._step(v_left, v_right, None, None)  # the observation's floats
        self._period = period + 1
        observation, error, heading = self._observe(state)
        effort = 0.5 * ((v_left / v_max) ** 2 + (v_right / v_max) ** 2)
        fault = self._stepper.fault
        terminated = fault is not None or (self.max_error is not None and error > self.max_error)
        truncated = not terminated and self._period >= self.n_periods
        if self.reward_kind == "tracking":
            tracking = math.exp(-error / self.position_scale - abs(heading) / self.heading_scale)
            terminal = -self.terminal_penalty if terminated else 0.0
        else:
            tracking = -(error + self.heading_weight * abs(heading))
            terminal = 0.0
        effort_term = -self.effort_weight * effort
        info = {
            "position_error": error,
            "heading_error": heading,
            "time": self._period * self.control_period,
            "fault": None if fault is None else str(fault),
            "friction": self._friction,
            "reward_tracking": tracking,
            "reward_effort": effort_term,
            "reward_terminal": terminal,
        }
        return observation, tracking + effort_term + terminal, terminated, truncated, info

    def _observe(self, state: list[float]) -> tuple[np.ndarray, float, float]:
        """The observation vector, the position error (m) and the heading error (rad), from the
        stepper's observation as floats (`Stepper` ``_state``: pose, twist, wheel angles,
        wheel speeds, ...; no arrays made)."""
        k, last = self._period, self.n_periods
        if k > last:
            k = last
        x, y, theta, v, omega = state[0], state[1], state[2], state[3], state[4]
        rx, ry, rtheta = self._ref_rows[k]
        c, s = math.cos(theta), math.sin(theta)
        dx, dy = rx - x, ry - y
        r = self._wheel_radius
        w_left, w_right = state[7] * r, state[8] * r
        v_ref, omega_ref = self._ref_twist_rows[k]
        heading = _wrap(rtheta - theta)
        observation = np.array(
            [
                c * dx + s * dy,
                -s * dx + c * dy,
                heading,
                v, omega, v_ref, omega_ref, w_left, w_right,
                self._time_left[k],
            ],
            dtype=np.float32,
        )  # fmt: skip
        return observation, math.hypot(dx, dy), heading

    @property
    def stepper(self) -> Stepper:
        """The physics (read its `trajectory` after an episode)."""
        return self._stepper

    @property
    def reference_pose(self) -> np.ndarray:
        """The reference pose (x m, y m, theta rad) at every period's observation, (n + 1, 3)."""
        return self._ref_pose

    # Rendering ----------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            return None
        if self.render_mode == "human":
            return self._render_human()
        from twowheel_mj.render.renderer import open_renderer

        if self._renderer is None:
            self._renderer = open_renderer(self._stepper.vehicle.model, self.width, self.height)
        self._renderer.update_scene(self._stepper.data, camera=self._view_camera())
        self._draw_reference(self._renderer.scene)
        return self._renderer.render()

    def _view_camera(self):
        """The scene camera's id, or a free camera following the chassis at the vehicle's
        scale: 9 half widths away, 35 degrees above the floor, looking along its heading."""
        if self._camera_id >= 0:
            return self._camera_id
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        x, y, theta = self._stepper.observation().pose.tolist()
        camera.lookat[:] = (x, y, 0.0)
        camera.distance = 9.0 * self._params.half_width
        camera.elevation = -35.0
        camera.azimuth = math.degrees(theta)
        return camera

    def _draw_reference(self, scene) -> None:
        """Add the reference path (a polyline, at most 400 pieces) and the target point (a
        sphere where the reference is now) to ``scene``'s geoms."""
        if self._scene_extras is None:
            pose = self._ref_pose
            every = max(1, len(pose) // 400)
            points = np.column_stack([pose[::every, :2], np.full(len(pose[::every]), 0.005)])
            self._scene_extras = points
        points = self._scene_extras
        line = mujoco.mjtGeom.mjGEOM_LINE
        rgba = np.array([0.1, 0.6, 1.0, 1.0], np.float32)
        zero3, eye9 = np.zeros(3), np.eye(3).ravel()
        for start, end in zip(points[:-1], points[1:], strict=True):
            if scene.ngeom >= scene.maxgeom:
                return
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(geom, line, zero3, zero3, eye9, rgba)
            mujoco.mjv_connector(geom, line, 3.0, start, end)
            scene.ngeom += 1
        if scene.ngeom < scene.maxgeom:
            rx, ry, _ = self._ref_rows[min(self._period, self.n_periods)]
            size = np.full(3, 0.15 * self._params.half_width)
            mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, size,
                                np.array([rx, ry, size[0]]), eye9,
                                np.array([1.0, 0.3, 0.1, 0.9], np.float32))  # fmt: skip
            scene.ngeom += 1

    def _render_human(self) -> None:
        """Show the state in MuJoCo's passive viewer (opened on the first call)."""
        if self._viewer is None:
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(
                self._stepper.vehicle.model, self._stepper.data
            )
        with self._viewer.lock():
            self._viewer.user_scn.ngeom = 0
            self._draw_reference(self._viewer.user_scn)
        self._viewer.sync()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        super().close()


def _check_render_mode(render_mode) -> None:
    """Refuse, in one line, a render mode this machine cannot give."""
    if render_mode is None or render_mode == "rgb_array":
        return
    if render_mode != "human":
        raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise ValueError(
            "render_mode='human' opens MuJoCo's viewer, which needs a display (DISPLAY is "
            "unset); use render_mode='rgb_array' for frames"
        )


register()
