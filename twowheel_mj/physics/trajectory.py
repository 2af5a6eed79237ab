"""The measured trajectory of a physics run, and its CSV / npz forms."""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

import numpy as np

from twowheel_mj.analytic.segments import PoseColumns
from twowheel_mj.utils.outputs import atomic_write

__all__ = [
    "CSV_COLUMNS", "META_COLUMNS", "ODOMETRY_COLUMNS", "REFERENCE_COLUMNS", "SLIDING_COLUMNS",
    "Trajectory",
]  # fmt: skip

# First columns fixed by the CSV contract; the rest follow in this order.
CSV_COLUMNS = (
    "t", "x", "y", "theta", "x_left", "y_left", "x_right", "y_right", "segment",
    "x_com", "y_com", "z_com", "v_forward", "yaw_rate",
    "wheel_speed_left", "wheel_speed_right", "wheel_angle_left", "wheel_angle_right",
    "ctrl_left", "ctrl_right", "normal_force_left", "normal_force_right", "normal_force_caster",
    "lift_left", "lift_right",
)  # fmt: skip
ODOMETRY_COLUMNS = ("x_odom", "y_odom", "theta_odom")
"""Appended after `CSV_COLUMNS` when the trajectory carries odometry."""
SLIDING_COLUMNS = ("sliding_left", "sliding_right")
"""Appended after odometry when the run had the Coulomb slide model: 1 while the wheel slid."""
REFERENCE_COLUMNS = ("x_ref", "y_ref", "theta_ref")
"""Appended last when the trajectory carries the kinematics of its commands."""
_OPTIONAL = {
    "odometry": ODOMETRY_COLUMNS, "sliding": SLIDING_COLUMNS, "reference": REFERENCE_COLUMNS,
}  # fmt: skip
META_COLUMNS = ("wheel_radius", "half_width", "timestep")
"""The run's constants, repeated on every row (last), so that the header is the first line and
`csv.DictReader`, spreadsheets and ``pandas.read_csv`` read the file as it is."""

_ARRAY_FIELDS = (
    "t", "pose", "left", "right", "segment", "com", "v_forward", "yaw_rate", "wheel_speed",
    "wheel_angle", "ctrl", "normal_force", "lift",
)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Trajectory(PoseColumns):
    """Samples of a simulated run (N samples, SI units).

    Attributes:
      t: time since the program started (s), shape (N,): the time of the state the sample
        holds. MuJoCo computes sensors at the start of a step, so a sample read after physics
        step s shows the state at (s - 1) dt; a segment's last sample is thus one step (2 ms
        by default) before its boundary.
      pose: (x m, y m, theta rad) of P, the axle midpoint; theta unwrapped, shape (N, 3).
      left: left wheel ground point (x, y) (m): the wheel centre's ground projection, (N, 2).
      right: right wheel ground point (m), shape (N, 2).
      segment: index of the segment that ran up to this sample (0 at t = 0), shape (N,) int.
        The last sample of segment k is the measured end of segment k.
      com: centre of mass of the whole vehicle (m), shape (N, 3).
      v_forward: velocity of P along the heading (m/s, < 0 reversing), shape (N,).
      yaw_rate: chassis yaw rate (rad/s, CCW > 0), shape (N,).
      wheel_speed: measured wheel joint speeds (left, right) (rad/s), shape (N, 2).
      wheel_angle: wheel joint angles (left, right) (rad), the encoders, shape (N, 2).
      ctrl: commanded wheel speeds (left, right) (rad/s), shape (N, 2).
      normal_force: contact normal force on (left, right, caster) (N), shape (N, 3).
      lift: wheel centre height above its resting height (left, right) (m), shape (N, 2).
      wheel_radius: nominal wheel radius used for commands (m).
      half_width: L of the simulated vehicle, read from the compiled model (m).
      timestep: physics timestep (s).
      odometry: the robot's own dead-reckoned pose of P (x m, y m, theta rad), shape (N, 3),
        beside the ground truth ``pose``; None when the run kept no odometry
        (`twowheel_mj.control.odometry`, `twowheel_mj.control.closed_loop`).
      reference: the kinematics of the commands actually sent (eqs. 5-7 composed exactly over
        the per-step command staircase, `twowheel_mj.analytic.kinematics.integrate_pieces`): where P
        would be (x m, y m, theta rad) rolling without slip, shape (N, 3); None if not known.
      sliding: whether each wheel (left, right) slid during the step that ended at the sample,
        shape (N, 2) bool: the Coulomb slide model had switched its contact to sliding
        (`twowheel_mj.physics.slide_friction`); None for a run without that model.
    """

    t: np.ndarray
    pose: np.ndarray
    left: np.ndarray
    right: np.ndarray
    segment: np.ndarray
    com: np.ndarray
    v_forward: np.ndarray
    yaw_rate: np.ndarray
    wheel_speed: np.ndarray
    wheel_angle: np.ndarray
    ctrl: np.ndarray
    normal_force: np.ndarray
    lift: np.ndarray
    wheel_radius: float
    half_width: float
    timestep: float
    odometry: np.ndarray | None = None
    sliding: np.ndarray | None = None
    reference: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.t)

    def segment_end_indices(self, n_segments: int) -> np.ndarray:
        """Sample index of each segment's measured end, shape (n_segments,).

        A segment too short to get a physics step ends where the one before it ended.
        """
        ends = np.zeros(n_segments, dtype=int)
        last = 0
        for k in range(n_segments):
            hits = np.flatnonzero(self.segment == k)
            if hits.size:
                last = int(hits[-1])
            ends[k] = last
        return ends

    def _columns(self) -> tuple[str, ...]:
        optional = sum(
            (cols for name, cols in _OPTIONAL.items() if getattr(self, name) is not None), ()
        )
        return CSV_COLUMNS + optional + META_COLUMNS

    def _table(self) -> np.ndarray:
        extra = [getattr(self, name) for name in _OPTIONAL if getattr(self, name) is not None]
        meta = np.broadcast_to([self.wheel_radius, self.half_width, self.timestep], (len(self), 3))
        return np.column_stack([
            self.t, self.pose, self.left, self.right, self.segment, self.com, self.v_forward,
            self.yaw_rate, self.wheel_speed, self.wheel_angle, self.ctrl, self.normal_force,
            self.lift, *extra, meta,
        ])  # fmt: skip

    def to_csv(self, path: str | Path) -> None:
        """Write the samples as CSV: the header first, then one row per sample (columns
        `CSV_COLUMNS`, `ODOMETRY_COLUMNS` and `REFERENCE_COLUMNS` where present, then
        `META_COLUMNS`), every float with 17 significant digits (exact)."""
        buffer = io.StringIO()
        np.savetxt(buffer, self._table(), delimiter=",", header=",".join(self._columns()),
                   comments="", fmt="%.17g")  # fmt: skip
        atomic_write(path, buffer.getvalue().encode())

    def to_pandas(self):
        """The samples as a ``pandas.DataFrame`` with the CSV's columns (pandas is optional:
        ``pip install twowheel-mj[pandas]``).

        Raises:
          ImportError: pandas is not installed (the message says how to install it).
        """
        try:
            import pandas
        except ImportError:
            raise ImportError("to_pandas needs pandas: pip install 'twowheel-mj[pandas]'") from None
        frame = pandas.DataFrame(self._table(), columns=list(self._columns()))
        frame["segment"] = frame["segment"].astype(int)
        if self.sliding is not None:
            frame[list(SLIDING_COLUMNS)] = frame[list(SLIDING_COLUMNS)].astype(int)
        return frame

    def to_npz(self, path: str | Path) -> None:
        """Write every field to an ``.npz`` file (no pickled objects)."""
        buffer = io.BytesIO()
        arrays = {name: getattr(self, name) for name in _ARRAY_FIELDS}
        for name in _OPTIONAL:
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        meta = np.array([self.wheel_radius, self.half_width, self.timestep])
        np.savez(buffer, meta=meta, **arrays)
        atomic_write(path, buffer.getvalue())

    @classmethod
    def from_npz(cls, path: str | Path) -> Trajectory:
        """Load a trajectory saved by `to_npz` (``allow_pickle=False``)."""
        if not Path(path).is_file():
            raise ValueError(f"trajectory file {str(path)!r} does not exist")
        with np.load(path, allow_pickle=False) as data:
            missing = [name for name in (*_ARRAY_FIELDS, "meta") if name not in data]
            if missing:
                raise ValueError(f"{str(path)!r} is not a twowheel-mj trajectory: no {missing}")
            arrays = {name: data[name] for name in _ARRAY_FIELDS}
            optional = {name: data[name] if name in data else None for name in _OPTIONAL}
            radius, width, step = (float(v) for v in data["meta"])
        return cls(**arrays, wheel_radius=radius, half_width=width, timestep=step, **optional)

    @classmethod
    def from_csv(cls, path: str | Path) -> Trajectory:
        """Load a trajectory saved by `to_csv`."""
        file = Path(path)
        if not file.is_file():
            raise ValueError(f"trajectory file {str(file)!r} does not exist")
        with file.open(encoding="utf-8") as handle:
            header = handle.readline().strip().split(",")
        if header[: len(CSV_COLUMNS)] != list(CSV_COLUMNS) or header[-3:] != list(META_COLUMNS):
            raise ValueError(f"{str(file)!r} is not a twowheel-mj trajectory CSV")
        table = np.loadtxt(file, delimiter=",", skiprows=1, ndmin=2)
        meta = dict(zip(META_COLUMNS, table[0, -3:], strict=True))
        extra = header[len(CSV_COLUMNS) : -3]
        present = {name: cols for name, cols in _OPTIONAL.items() if set(cols) <= set(extra)}
        if len(extra) != sum(len(cols) for cols in present.values()):
            raise ValueError(f"{str(file)!r} has unknown columns {extra}")
        column = {name: table[:, i] for i, name in enumerate(header)}

        def stack(*names: str) -> np.ndarray:
            return np.column_stack([column[name] for name in names])

        return cls(
            t=column["t"],
            pose=stack("x", "y", "theta"),
            left=stack("x_left", "y_left"),
            right=stack("x_right", "y_right"),
            segment=column["segment"].astype(int),
            com=stack("x_com", "y_com", "z_com"),
            v_forward=column["v_forward"],
            yaw_rate=column["yaw_rate"],
            wheel_speed=stack("wheel_speed_left", "wheel_speed_right"),
            wheel_angle=stack("wheel_angle_left", "wheel_angle_right"),
            ctrl=stack("ctrl_left", "ctrl_right"),
            normal_force=stack("normal_force_left", "normal_force_right", "normal_force_caster"),
            lift=stack("lift_left", "lift_right"),
            wheel_radius=float(meta["wheel_radius"]),
            half_width=float(meta["half_width"]),
            timestep=float(meta["timestep"]),
            **{name: _read(name, stack(*cols)) if name in present else None
               for name, cols in _OPTIONAL.items()},
        )  # fmt: skip


def _read(name: str, columns: np.ndarray) -> np.ndarray:
    """An optional field as read from its CSV columns (the sliding flags as bool)."""
    return columns != 0.0 if name == "sliding" else columns
