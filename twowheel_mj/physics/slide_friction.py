"""Coulomb friction for a sliding wheel: the contact model under which a slide stays on the floor.

Why (docs/contact_model.md, "Sliding"): MuJoCo's contacts are soft and convex. A contact's
friction rows aim at a reference acceleration that stops the slip within about one contact time
constant; once the friction force reaches its cone (|F_t| = mu N) that aim cannot be met, and the
convex solver meets part of it in the normal direction instead: "the only way to initiate slip is
to generate some motion in the normal direction" (MuJoCo's Computation chapter). Measured on the
paper car, a wheel sliding at slip speed s leaves the floor at about mu s (0.8 m/s at a 2.2 m/s
slip, mu = 0.3), flies 50-100 ms and lands at 40-60 times its static load: the wheels hop.
No setting of the soft contact removes it without turning Coulomb friction into viscous drag
(the one-variable scans in docs/contact_model.md).

So the model switches a wheel between two regimes, each where it is right:

- gripping (the default state): MuJoCo's own contact, condim 3 with the stiff solref/solimp and
  impratio that keep rolling exact (0.000% median radius error);
- sliding: the wheel-floor contact becomes normal-only (condim 1) and Coulomb friction
  F = -mu N v_t / |v_t| is applied at the contact point as an external force, N the wheel's
  normal force (its contact sensor's, one physics step old) and v_t the slip velocity of the
  wheel's contact point, computed from qpos and qvel.

A wheel starts to slide when its contact point slips faster than `SLIDE_SPEED` with its friction
on the cone (the contact sensor's tangential force within `ON_CONE` of mu N) or with the wheel
off the floor (it lands sliding); beside a wheel that still grips with room, only once its slip
passes `LONE_SLIDE_SPEED`. It grips again when its slip turns back, or has stayed below
`GRIP_SPEED` for `GRIP_CHECKS` checks. The same arithmetic serves one simulation or a batch: all
arrays have a leading simulation axis, and each element is computed with the same elementwise
operations in both (so a batch equals the single runs bit for bit); up to `FEW_ROWS` simulations
(a single run, a batch's sliding few) are judged in Python floats, the same operations in the
same order.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import mujoco
import numpy as np

from twowheel_mj.physics.vehicle import Vehicle

__all__ = [
    "GRIP_CHECKS", "GRIP_SPEED", "LONE_SLIDE_SPEED", "ON_CONE", "SLIDE_SPEED", "SlideFriction",
]  # fmt: skip

GRIP_CONDIM = 3
"""The wheels' contact dimension while they grip: normal and two friction directions, as
``models/twowheel.xml`` compiles them (no torsional or rolling friction)."""

SLIDE_SPEED = 0.01
"""Slip speed of a wheel's contact point above which a wheel whose friction is on its cone (or
that is off the floor) slides (m/s). The cone test tells a slide from the creep of a gripping
contact; this speed only gives the slip a direction. Lower is better, since the soft contact's
hop starts as soon as its friction saturates: on the paper car's (1, 7) m/s turn at mu = 1 the
wheels lifted in 18 samples before and after the switch at 0.05 m/s, in none at 0.01 (0.005
switches at the same step). Judged at the end of every stepping call (at most `record_every`
steps, 10 ms at the defaults)."""

LONE_SLIDE_SPEED = 0.1
"""Slip speed (m/s) above which a wheel on its cone slides while the other wheel still grips
with room (below it, both must be saturated, or the other off the floor or sliding).

MuJoCo shares a turn's lateral force equally between the wheels, so the lighter inner wheel
reaches its cone first; a tyre's share follows its load (cornering stiffness ~ load), and so
does Drake's (docs/cross_engine.md): both wheels saturate together. Switching the inner wheel
alone made the paper car at mu = 1 let go at 5.42 m/s^2, against Drake's 7.05; waiting for the
other wheel, at 6.91 (-2%). A wheel spinning up on its own (a start on ice) still slides: its
slip passes 0.1 m/s within milliseconds."""

ON_CONE = 1e-3
"""A wheel's friction is on its cone when |F_t| >= (1 - ON_CONE) mu N: MuJoCo's elliptic cone
puts a saturated contact's force on the cone to solver precision, while a gripping contact
under a violent transient can creep faster than `SLIDE_SPEED` with its force well inside
(a step command to (0, 9) m/s does at 20 ms): that creep is no slide."""

GRIP_SPEED = 0.05
"""A sliding wheel grips again once its slip has stayed below this (m/s) for `GRIP_CHECKS`
checks in a row, or at once when its slip turned back since the last check. Explicit Coulomb
friction cannot stick, so both rules hand a wheel that could grip back to the contact's own
friction (one whose friction is still on its cone slides again at the next check):

- turned back: the full mu N overshot the slip, so less holds it. On the plain servo's gentle
  (2 m/s, R = 5.4 m) turn at mu = 1 a staircase jump put both wheels on the cone; their 5 kg of
  spin inertia then overshot by 0.3 m/s every step and the yaw rate ended 29% off, against the
  servo floor (0.015%) with the rule;
- calm: a slip of a few cm/s that circles without turning back (the paper car's (2, 5) m/s turn
  at mu = 0.47 after its staircase start) held the yaw rate 0.3% off for good."""

_FIRST = np.zeros(1, dtype=np.int64)  # simulation 0, the single run's

FEW_ROWS = 8
"""Judged simulations up to which `SlideFriction.update` runs row by row in Python floats (a
single run's every sliding step, a batch's few sliding runs) rather than in numpy arrays, whose
forty-odd calls cost more than that many rows of floats."""

GRIP_CHECKS = 10
"""Checks in a row (physics steps, while a wheel slides) below `GRIP_SPEED` before it grips:
20 ms, so that a slip passing near zero in a spin-out does not regrip (and hop) on the way."""


class SlideFriction:
    """The gripping / sliding state of each wheel of ``nsim`` simulations, and its forces.

    Args:
      vehicle: the built vehicle (one structure for all simulations).
      models: the model each simulation steps on (its wheels' condim is switched in place).
      enabled: which simulations use the model, shape (nsim,) bool (the others' wheels never
        slide here: their vehicles have ``slide_model="soft"``); None: all.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        models: Sequence[mujoco.MjModel],
        *,
        enabled: np.ndarray | None = None,
    ):
        model, index = vehicle.model, vehicle.index
        self.models = list(models)
        self.geoms = np.array([index.left_wheel_geom, index.right_wheel_geom])
        # Not read from the model: a run that ended sliding leaves condim 1 there.
        self.grip_condim = np.full(2, GRIP_CONDIM)
        self.bodies = model.geom_bodyid[self.geoms].copy()
        if np.any(model.body_ipos[self.bodies] != 0.0):
            raise ValueError("slide friction needs each wheel's centre of mass at its centre")
        self.root_qpos = index.root_qpos_adr
        self.root_qvel = index.root_qvel_adr
        self.spin_qvel = np.array([index.left_wheel_qvel_adr, index.right_wheel_qvel_adr])
        # Wheel centres and spin axes in the chassis frame (the wheels hang off the chassis).
        self.offset = model.body_pos[self.bodies].copy()  # (2, 3)
        joints = model.body_jntadr[self.bodies]
        axes = np.empty((2, 3))
        for k, (joint, body) in enumerate(zip(joints, self.bodies, strict=True)):
            mujoco.mju_rotVecQuat(axes[k], model.jnt_axis[joint], model.body_quat[body])
        self.axis = axes
        self._offsets, self._axes = self.offset.tolist(), axes.tolist()  # `_contact_slip_one`
        self.floor_z = float(model.geom_pos[index.floor_geom][2])
        self.motors = np.array([index.left_motor, index.right_motor])
        self.kv = np.array([m.actuator_gainprm[self.motors, 0] for m in self.models])  # (nsim, 2)
        self.torque = np.array([m.actuator_forcerange[self.motors, 1] for m in self.models])
        slices = vehicle.sensor_slices()
        self.contact = np.array(
            [slices["left_wheel_contact"].start, slices["right_wheel_contact"].start]
        )
        self.nsim = len(self.models)
        # Each wheel's contact sensor (normal, tangent, tangent), for `judges`.
        self._cone_rows = np.concatenate([self.contact + i for i in range(3)]).reshape(3, 2).T
        self._cone_rows = self._cone_rows.ravel()
        self._cone_values = operator.itemgetter(*self._cone_rows.tolist())
        self.enabled = np.ones(self.nsim, dtype=bool) if enabled is None else np.asarray(enabled)
        self.sliding = np.zeros((self.nsim, 2), dtype=bool)
        self.calm = np.zeros((self.nsim, 2), dtype=np.int64)  # checks in a row below GRIP_SPEED
        self.last_slip = np.zeros((self.nsim, 2, 2))  # each contact's slip at the last check
        self.mu = np.zeros((self.nsim, 1))
        self._fresh: tuple | None = None  # (qpos, qvel, slip, simulations) last, `_slip_of`
        self.events: list[tuple[int, int, int, bool]] = []
        """Each switch: (physics step after which it happened, simulation, wheel 0 left / 1
        right, True when the wheel started to slide, False when it gripped again)."""

    def reset(self) -> None:
        """Every wheel gripping, its contact as compiled; friction read from the models."""
        self.sliding[:] = False
        self.calm[:] = 0
        self.last_slip[:] = 0.0
        self._fresh = None
        self.events.clear()
        for model in self.models:
            model.geom_condim[self.geoms] = self.grip_condim
        self.mu = np.array([[m.geom_friction[self.geoms[0], 0]] for m in self.models])
        right = np.array([m.geom_friction[self.geoms[1], 0] for m in self.models])
        if np.any(right != self.mu[:, 0]):
            raise ValueError("slide friction needs the same friction on both wheels")

    def contact_slip(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, ...]:
        """Horizontal slip velocity of each wheel's contact point (m/s), and its centre's height.

        The contact point of a sphere wheel on the floor lies straight below its centre; its
        velocity is the wheel centre's (P's velocity plus the chassis rotation about P) plus the
        wheel's whole angular velocity (the chassis' and its spin about the axle) crossed with
        the lever from the centre down to the floor.

        Args:
          qpos: positions, shape (nsim, nq).
          qvel: velocities, shape (nsim, nv).

        Returns:
          (slip_x, slip_y, height): each shape (nsim, 2), world frame (m/s, m/s, m).
        """
        if 0 < len(qpos) <= FEW_ROWS:  # a single run's or a few runs' sliding steps: floats
            if len(qpos) == 1:
                return self._contact_slip_one(qpos[0], qvel[0])
            rows = [self._contact_slip_one(q, v) for q, v in zip(qpos, qvel, strict=True)]
            return tuple(np.concatenate(part) for part in zip(*rows, strict=True))
        q = qpos[:, self.root_qpos + 3 : self.root_qpos + 7]
        w, x, y, z = (q[:, i : i + 1] for i in range(4))
        rot = (  # rows of the chassis rotation matrix, each (nsim, 1)
            (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
        )

        def world(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            """Chassis-frame vectors v (k, 3) or (nsim, 3)-like columns into world components."""
            return tuple(r[0] * v[..., 0] + r[1] * v[..., 1] + r[2] * v[..., 2] for r in rot)

        root = self.root_qvel
        lin = [qvel[:, root + i : root + i + 1] for i in range(3)]
        omega = world(qvel[:, None, root + 3 : root + 6])  # (nsim, 1) each
        ox, oy, oz = world(self.offset[None])  # (nsim, 2) each
        ax, ay, _ = world(self.axis[None])
        spin = qvel[:, self.spin_qvel]
        # Wheel centre: P plus the offset; its velocity v_P + omega x offset.
        height = qpos[:, self.root_qpos + 2 : self.root_qpos + 3] + oz - self.floor_z
        vx = lin[0] + omega[1] * oz - omega[2] * oy
        vy = lin[1] + omega[2] * ox - omega[0] * oz
        # Whole wheel angular velocity Omega; contact point velocity v + Omega x (0, 0, -h).
        big_x = omega[0] + spin * ax
        big_y = omega[1] + spin * ay
        return vx - height * big_y, vy + height * big_x, height

    def _slip_of(
        self, qpos: np.ndarray, qvel: np.ndarray, ids: np.ndarray | None = None
    ) -> tuple[np.ndarray, ...]:
        """`contact_slip` of the simulations ``ids`` (their rows ``qpos``, ``qvel``; None: all),
        computed again only when the simulations or their state differ from the last call's:
        it is a function of qpos and qvel alone, and the force before a sliding step reads the
        state the slide update after the last step read (one `contact_slip` a sliding step
        instead of two, the same numbers)."""
        key = () if ids is None or len(ids) == self.nsim else tuple(ids.tolist())
        last = self._fresh
        if (
            last is not None
            and last[3] == key
            and np.array_equal(last[0], qpos)
            and np.array_equal(last[1], qvel)
        ):
            return last[2]
        slip = self.contact_slip(qpos, qvel)
        self._fresh = (qpos.copy(), qvel.copy(), slip, key)
        return slip

    def _contact_slip_one(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, ...]:
        """`contact_slip` of one simulation (qpos (nq,), qvel (nv,)) in Python floats: the same
        operations in the same order (no fused multiply-add on either side), so the same numbers
        bit for bit, at a tenth of the cost of some sixty numpy calls on (1, 1) columns."""
        r = self.root_qpos
        w, x, y, z = qpos[r + 3 : r + 7].tolist()
        rot = (
            (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
        )

        def world(v0: float, v1: float, v2: float) -> tuple[float, float, float]:
            return tuple(a * v0 + b * v1 + c * v2 for a, b, c in rot)

        root = self.root_qvel
        lin_x, lin_y, _, *chassis_rate = qvel[root : root + 6].tolist()
        om_x, om_y, om_z = world(*chassis_rate)
        centre_z = float(qpos[r + 2])
        spins = qvel[self.spin_qvel].tolist()
        slip_x, slip_y, heights = [], [], []
        for offset, axis, spin in zip(self._offsets, self._axes, spins, strict=True):
            ox, oy, oz = world(*offset)
            ax, ay, _ = world(*axis)
            height = centre_z + oz - self.floor_z
            vx = lin_x + om_y * oz - om_z * oy
            vy = lin_y + om_z * ox - om_x * oz
            big_x = om_x + spin * ax
            big_y = om_y + spin * ay
            slip_x.append(vx - height * big_y)
            slip_y.append(vy + height * big_x)
            heights.append(height)
        return np.array([slip_x]), np.array([slip_y]), np.array([heights])

    def update(
        self,
        step: int | np.ndarray,
        qpos: np.ndarray,
        qvel: np.ndarray,
        sensordata: np.ndarray,
        *,
        among: np.ndarray | None = None,
    ) -> np.ndarray:
        """Switch wheels between gripping and sliding by their slip now; the simulations whose
        wheels switched (their condim was edited), shape (k,) int.

        Args:
          step: physics steps run so far (one number, or one per simulation, (nsim,)).
          qpos: positions, shape (nsim, nq).
          qvel: velocities, shape (nsim, nv).
          sensordata: the sensors of the step just taken, shape (nsim, nsensordata).
          among: the simulations to judge, shape (nsim,) bool; None: all.
        """
        if self.nsim == 1 and among is None:  # a single run, at every sliding step
            return self._update_rows(_FIRST, step, qpos, qvel, sensordata)
        judged = self.enabled if among is None else self.enabled & among
        # Only the judged simulations' rows are computed: every operation is elementwise, so
        # each row's numbers are those of the whole batch's arrays.
        ids = np.flatnonzero(judged)
        if ids.size <= FEW_ROWS:  # a single run, or a batch's few sliding runs: plain floats
            return self._update_rows(ids, step, qpos, qvel, sensordata)
        sensors = sensordata[ids]
        normal = sensors[:, self.contact]
        t1, t2 = sensors[:, self.contact + 1], sensors[:, self.contact + 2]
        on_cone = t1 * t1 + t2 * t2 >= ((1 - ON_CONE) * self.mu[ids] * normal) ** 2
        # Off the floor (no contact force) a wheel whose rim outruns the ground lands sliding.
        airborne = normal <= 0.0
        sliding = self.sliding[ids]
        busy = on_cone | airborne | sliding
        if not busy.any():
            return np.zeros(0, dtype=np.int64)  # every wheel grips with room: nothing to judge
        every = ids.size == self.nsim
        rows = slice(None) if every else ids
        sx, sy, _ = self._slip_of(qpos[rows], qvel[rows], None if every else ids)
        speed = np.sqrt(sx * sx + sy * sy)
        # A wheel on its cone beside one with room left slides only once its slip runs away.
        partner = busy[:, ::-1]
        start = (~sliding & (on_cone | airborne) & (speed > SLIDE_SPEED)
                 & (partner | (speed > LONE_SLIDE_SPEED)))  # fmt: skip
        calm = np.where(sliding & (speed < GRIP_SPEED), self.calm[ids] + 1, 0)
        self.calm[ids] = calm
        # A slip that turned back since the last check overshot: mu N against it was more than
        # the grip needs, which explicit Coulomb friction cannot hold (the wheel sticks).
        last = self.last_slip[ids]
        turned = sx * last[..., 0] + sy * last[..., 1] < 0.0
        self.last_slip[ids] = np.stack([sx, sy], axis=-1)
        stop = sliding & ((calm >= GRIP_CHECKS) | turned)
        switched = start | stop
        if not switched.any():
            return np.zeros(0, dtype=np.int64)
        self.sliding[ids] = sliding ^ switched
        steps = np.broadcast_to(step, (self.nsim,))
        for row, wheel in zip(*np.nonzero(switched), strict=True):  # simulations in order
            sim = int(ids[row])
            self.calm[sim, wheel] = 0
            state = bool(self.sliding[sim, wheel])
            self.models[sim].geom_condim[self.geoms[wheel]] = (
                1 if state else self.grip_condim[wheel]
            )
            self.events.append((int(steps[sim]), sim, int(wheel), state))
        return ids[switched.any(axis=1)]

    def _update_rows(self, ids, step, qpos, qvel, sensordata) -> np.ndarray:
        """`update` of the judged simulations ``ids`` (at most `FEW_ROWS`) in Python floats and
        bools, row by row: the same comparisons on the same numbers (``x ** 2`` of a float
        array is ``x * x``), so the same switches and events as the array path. A row none of
        whose wheels is busy (sliding, on its cone or off the floor) is left as it is: its slip
        is read only once a wheel slides, and the check that starts a slide writes it."""
        judged = []
        for sim in ids.tolist():
            if not self.enabled[sim]:
                continue
            cone, air = self._contacts_one(sensordata[sim], sim)
            sliding = (bool(self.sliding[sim, 0]), bool(self.sliding[sim, 1]))
            busy = (cone[0] or air[0] or sliding[0], cone[1] or air[1] or sliding[1])
            if busy[0] or busy[1]:
                judged.append((sim, cone, air, sliding, busy))
        if not judged:
            return np.zeros(0, dtype=np.int64)  # every wheel grips with room: nothing to judge
        if len(judged) == self.nsim:
            slips = self._slip_of(qpos, qvel)
        else:
            busy = np.array([row[0] for row in judged])
            slips = self._slip_of(qpos[busy], qvel[busy], busy)
        slips_x, slips_y = slips[0].tolist(), slips[1].tolist()
        switched_sims = []
        for (sim, cone, air, sliding, busy), slip_x, slip_y in zip(
            judged, slips_x, slips_y, strict=True
        ):
            calm, last = self.calm[sim].tolist(), self.last_slip[sim].tolist()
            switched = []
            for k in (0, 1):
                sx, sy = slip_x[k], slip_y[k]
                speed = math.sqrt(sx * sx + sy * sy)
                start = (not sliding[k] and (cone[k] or air[k]) and speed > SLIDE_SPEED
                         and (busy[1 - k] or speed > LONE_SLIDE_SPEED))  # fmt: skip
                calm[k] = calm[k] + 1 if sliding[k] and speed < GRIP_SPEED else 0
                turned = sx * last[k][0] + sy * last[k][1] < 0.0
                last[k] = [sx, sy]
                stop = sliding[k] and (calm[k] >= GRIP_CHECKS or turned)
                switched.append(start or stop)
            self.calm[sim] = calm
            self.last_slip[sim] = last
            if not (switched[0] or switched[1]):
                continue
            at = int(np.broadcast_to(step, (self.nsim,))[sim])
            for wheel in (0, 1):
                if switched[wheel]:
                    state = not sliding[wheel]
                    self.sliding[sim, wheel] = state
                    self.calm[sim, wheel] = 0
                    self.models[sim].geom_condim[self.geoms[wheel]] = (
                        1 if state else self.grip_condim[wheel]
                    )
                    self.events.append((at, sim, wheel, state))
            switched_sims.append(sim)
        return np.array(switched_sims, dtype=np.int64)

    def judges(self, row: np.ndarray | list[float]) -> bool:
        """Whether `update` of a single run (simulation 0) would judge anything on its sensors
        ``row`` (nsensordata,), an array or its ``tolist()``: False exactly where it returns at
        once (no wheel sliding, on its cone or off the floor), in plain floats, for the check
        after every stepping call."""
        if not self.enabled[0]:
            return False
        if self.sliding[0, 0] or self.sliding[0, 1]:
            return True
        (cone_left, cone_right), (air_left, air_right) = self._contacts_one(row)
        return cone_left or cone_right or air_left or air_right

    def _contacts_one(self, row, sim: int = 0) -> tuple[tuple[bool, bool], tuple[bool, bool]]:
        """Each wheel of simulation ``sim`` on its friction cone, and off the floor, read from
        its sensors ``row`` (nsensordata,), an array or its ``tolist()``, in plain floats:
        `update`'s ``on_cone`` and ``airborne`` (``((1 - ON_CONE) mu N) ** 2`` is ``c * c``)."""
        n0, a0, b0, n1, a1, b1 = self._cone_values(row if type(row) is list else row.tolist())
        share = (1 - ON_CONE) * float(self.mu[sim, 0])
        c0, c1 = share * n0, share * n1
        return (a0 * a0 + b0 * b0 >= c0 * c0, a1 * a1 + b1 * b1 >= c1 * c1), (n0 <= 0.0, n1 <= 0.0)

    def forces(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        sensordata: np.ndarray,
        ids: np.ndarray | None = None,
    ) -> np.ndarray:
        """``xfrc_applied`` rows of the two wheel bodies: Coulomb friction on each sliding wheel
        at its contact point, zero on a gripping one, shape (k, 2, 6) (N, N m; world frame,
        about the wheel's centre of mass), for the simulations ``ids`` whose rows ``qpos``,
        ``qvel`` and ``sensordata`` are (None: all nsim)."""
        sx, sy, height = self._slip_of(qpos, qvel, ids)
        sliding, mu = (self.sliding, self.mu) if ids is None else (self.sliding[ids], self.mu[ids])
        speed = np.sqrt(sx * sx + sy * sy)
        normal = np.maximum(sensordata[:, self.contact], 0.0)
        scale = np.where(sliding & (speed > 0.0), mu * normal, 0.0)
        scale = scale / np.where(speed > 0.0, speed, 1.0)
        fx, fy = -scale * sx, -scale * sy
        out = np.zeros((len(sx), 2, 6))
        out[..., 0], out[..., 1] = fx, fy
        # Torque of a force at (0, 0, -h) from the centre: (h F_y, -h F_x, 0).
        out[..., 3], out[..., 4] = height * fy, -height * fx
        return out

    def flags(self, steps: np.ndarray) -> np.ndarray:
        """Whether each wheel slid during the physics step that ended after ``steps`` steps,
        shape (len(steps), nsim, 2) bool (False at step 0, the settled start)."""
        steps = np.asarray(steps)
        out = np.zeros((len(steps), self.nsim, 2), dtype=bool)
        switches: dict[tuple[int, int], tuple[list[int], list[bool]]] = {}
        for step, sim, wheel, state in self.events:  # in order: each wheel's in time order
            at, states = switches.setdefault((sim, wheel), ([], []))
            at.append(step)
            states.append(state)
        for (sim, wheel), (at, states) in switches.items():
            # A sample after step s shows the wheel's last switch made at a step before s.
            last = np.searchsorted(np.array(at), steps, side="left") - 1
            out[:, sim, wheel] = np.where(last >= 0, np.array(states)[last], False)
        return out

    def forget(self) -> None:
        """Keep only each wheel's last switch (all that `flags` needs from now on)."""
        last = {(sim, wheel): (step, sim, wheel, state) for step, sim, wheel, state in self.events}
        self.events[:] = sorted(last.values())

    def servo_ctrl(
        self, ctrl: np.ndarray, qvel: np.ndarray, ids: np.ndarray | None = None
    ) -> np.ndarray:
        """The servo commands (rad/s) to send for ``ctrl`` (k, 2) so that a sliding wheel's
        servo torque kv (ctrl - w) stays inside its limit: the command moved to within
        limit / kv of the wheel's speed w. MuJoCo clamps the torque itself otherwise, and a
        clamped velocity servo is no longer integrated implicitly: on a free-spinning (sliding)
        wheel, kv dt / I_w = 4.6 on the paper car and 65 on the plain servo, far past the explicit
        limit 2, so the torque flipped between its limits every step and the slip never
        settled. A gripping wheel's command is left as it is. ``ctrl`` and ``qvel`` are the rows
        of the simulations ``ids`` (None: all nsim)."""
        rows = slice(None) if ids is None else ids
        spin = qvel[:, self.spin_qvel]
        reach = self.torque[rows] / self.kv[rows]
        held = np.clip(ctrl, spin - reach, spin + reach)
        return np.where(self.sliding[rows], held, ctrl)
