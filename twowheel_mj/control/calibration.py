"""Odometry calibration: UMBmark (Borenstein & Feng 1996) and a least-squares fit from logs.

UMBmark (J. Borenstein, L. Feng, "Measurement and Correction of Systematic Odometry Errors in
Mobile Robots", IEEE Trans. Robotics and Automation 12(6):869-880, 1996, Sections 4-5): the
robot drives a square of side s (4 m in the paper) by its own odometry, clockwise and
counterclockwise, and the end-position errors eps = (x, y)_true - (x, y)_odometry are averaged
per direction into centroids (x_cw, y_cw), (x_ccw, y_ccw); E_max,syst = max(|c_cw|, |c_ccw|) is
the benchmark. Two systematic errors explain them:

- type A, the wheelbase: every nominal 90 deg turn is really 90 deg - alpha, both directions;
- type B, the wheel diameter ratio: every nominal straight leg is really an arc turning by beta.

To first order (the paper's formulas; frame: start at the origin heading +x, CCW = left turns,
alpha > 0 = under-turn, beta > 0 = curving left; checked numerically in tests/test_calibration.py):

    alpha = (x_cw + x_ccw) / (-4 s)      alpha = (y_cw - y_ccw) / (-4 s)
    beta  = (x_cw - x_ccw) / (-4 s)      beta  = (y_cw + y_ccw) / (-4 s)

in rad (the paper multiplies by 180/pi for degrees); we average each pair, which cancels part of
the second-order cross-talk. Then

    R = (s / 2) / sin(beta / 2)                     (radius of the curved legs)
    E_d = D_R / D_L = (R + b / 2) / (R - b / 2)     (b = 2 L, the believed wheelbase)
    E_b = b_actual / b_nominal = 90 deg / (90 deg - alpha)

and the corrected odometry uses D_L' = c_L D_L, D_R' = c_R D_R with c_L = 2 / (E_d + 1),
c_R = 2 / (1/E_d + 1) (the mean diameter unchanged) and b' = E_b b. We evaluate E_d as
(s/2 + (b/2) sin(beta/2)) / (s/2 - (b/2) sin(beta/2)), the same expression multiplied through by
sin(beta/2), which stays finite at beta = 0. The equation numbers of the published paper are not
quoted because this text was checked against implementations of it and rederived, not against a
scan of the printed page.

`fit_odometry` is the other calibration: least squares over logged runs (encoder increments
against ground-truth motion) for the effective wheel radii and half width, reported as ROS
``diff_drive_controller`` multipliers. UMBmark cannot see a common scale error of both wheels
(it cancels in a closed square); the fit can.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.control.closed_loop import simulate_closed_loop
from twowheel_mj.control.odometry import OdometryParams
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.physics.vehicle import Geometry, Vehicle
from twowheel_mj.utils.inputs import choice, finite_array, finite_number, integer

__all__ = [
    "TRACK_BELIEF",
    "UMBMARK_SIDE",
    "CalibrationReport",
    "UMBmarkCorrection",
    "UMBmarkResult",
    "apply_correction",
    "calibrate",
    "fit_odometry",
    "run_umbmark",
    "square_program",
    "umbmark_correction",
]

UMBMARK_SIDE = 4.0
"""Side of the UMBmark square (m), as Borenstein & Feng."""

TRACK_BELIEF = 0.97
"""Default believed L / true L of `calibrate`: a 3% wheelbase error for UMBmark's type A."""

MAX_SIDE = 100.0
"""Largest square side accepted (m): 25x Borenstein & Feng's; a 100 m lap at 1 m/s is 400 s."""


def _side(side: float) -> float:
    return finite_number("side", side, "m", minimum=0.0, maximum=MAX_SIDE, strict=True)


def square_program(
    direction: str,
    *,
    side: float = UMBMARK_SIDE,
    speed: float = 1.0,
    wheel_speed: float = 1.0,
    half_width: float,
) -> Program:
    """The UMBmark square: four legs of ``side`` m, each followed by a 90 deg spin in place.

    Args:
      direction: "cw" (right turns) or "ccw" (left turns).
      side: leg length (m).
      speed: V_P on the legs (m/s).
      wheel_speed: |V| of each wheel in the spins (m/s).
      half_width: L the program is planned for (m).
    """
    choice("direction", direction, ("cw", "ccw"))
    side = _side(side)
    turn = math.pi / 2 if direction == "ccw" else -math.pi / 2
    segments: list[Segment] = []
    for k in range(4):
        segments.append(Segment.straight(side, speed=speed, label=f"leg {k + 1}"))
        segments.append(
            Segment.spin(turn, wheel_speed=wheel_speed, half_width=half_width, label="turn")
        )
    return Program(tuple(segments), half_width=half_width, name=f"umbmark-{direction}")


@dataclasses.dataclass(frozen=True)
class UMBmarkResult:
    """End-position errors of UMBmark runs (true minus odometry, m).

    Attributes:
      errors_cw: one row (x, y) per clockwise run, shape (n, 2).
      errors_ccw: the same counterclockwise, shape (n, 2).
      side: square side s (m).
      trajectories: the runs (cw then ccw), for `fit_odometry`.
    """

    errors_cw: np.ndarray
    errors_ccw: np.ndarray
    side: float
    trajectories: tuple[Trajectory, ...]

    @property
    def centroid_cw(self) -> np.ndarray:
        """(x_cw, y_cw): mean clockwise error (m)."""
        return self.errors_cw.mean(axis=0)

    @property
    def centroid_ccw(self) -> np.ndarray:
        """(x_ccw, y_ccw): mean counterclockwise error (m)."""
        return self.errors_ccw.mean(axis=0)

    @property
    def e_max(self) -> float:
        """E_max,syst = max(|centroid_cw|, |centroid_ccw|) (m), Borenstein & Feng's measure."""
        return float(max(np.hypot(*self.centroid_cw), np.hypot(*self.centroid_ccw)))


def run_umbmark(
    vehicle: Vehicle,
    odometry: OdometryParams,
    *,
    side: float = UMBMARK_SIDE,
    runs: int = 1,
    speed: float = 1.0,
    wheel_speed: float = 1.0,
    stop_lead: float = 0.0,
    heading_gain: float | None = 2.0,
    profile: str = "ramp",
    seed: int = 0,
) -> UMBmarkResult:
    """Drive the square both ways by odometry (as a real robot would) and record eps.

    Each leg ends on its odometry distance and each spin on its odometry heading, measured
    against the plan (`twowheel_mj.control.closed_loop`); the straights hold their heading by
    odometry (``heading_gain``) and each segment ramps down into its target (``profile``
    "ramp"; with "step" commands, ``stop_lead`` anticipates the coast instead), so that the
    driven path is the square the robot believes in. Runs differ only in the
    encoder-noise seed (the physics is deterministic), so ``runs`` > 1 matters with noise.

    Args:
      vehicle: the real vehicle (its wheels may be mis-built).
      odometry: what the robot believes (radii, L, encoders).
      side: square side (m).
      runs: runs per direction (the paper uses 5).
      speed, wheel_speed: leg speed and spin wheel speed (m/s).
      stop_lead, heading_gain, profile: as `twowheel_mj.control.closed_loop.simulate_closed_loop`.
      seed: first encoder-noise seed; run i uses seed + i.
    """
    side = _side(side)
    runs = integer("runs", runs, minimum=1)
    errors: dict[str, list[np.ndarray]] = {"cw": [], "ccw": []}
    trajectories = []
    for direction in ("cw", "ccw"):
        program = square_program(
            direction,
            side=side,
            speed=speed,
            wheel_speed=wheel_speed,
            half_width=vehicle.geometry.half_width,
        )
        for i in range(runs):
            run = simulate_closed_loop(
                program,
                vehicle=vehicle,
                judge="odometry",
                odometry=odometry,
                heading_gain=heading_gain,
                stop_lead=stop_lead,
                profile=profile,
                seed=seed + i,
            )
            trajectory = run.trajectory
            errors[direction].append(trajectory.pose[-1, :2] - trajectory.odometry[-1, :2])
            trajectories.append(trajectory)
    return UMBmarkResult(np.array(errors["cw"]), np.array(errors["ccw"]), side, tuple(trajectories))


@dataclasses.dataclass(frozen=True)
class UMBmarkCorrection:
    """The two systematic errors and the correction factors (Borenstein & Feng, Section 5).

    Attributes:
      alpha: type A orientation error per 90 deg turn (rad, > 0 = under-turn).
      beta: type B heading change per leg (rad, > 0 = curving left).
      radius: R of the curved legs (m; inf when beta = 0).
      e_d: E_d = D_R / D_L, the wheel diameter ratio.
      e_b: E_b = b_actual / b_nominal, the wheelbase factor.
      c_left, c_right: factors for the left and right wheel diameters.
    """

    alpha: float
    beta: float
    radius: float
    e_d: float
    e_b: float
    c_left: float
    c_right: float


def umbmark_correction(
    centroid_cw: Sequence[float], centroid_ccw: Sequence[float], *, side: float, half_width: float
) -> UMBmarkCorrection:
    """alpha, beta, R, E_d, E_b, c_L, c_R from the two error centroids (module docstring).

    Args:
      centroid_cw: (x_cw, y_cw) (m).
      centroid_ccw: (x_ccw, y_ccw) (m).
      side: square side s (m).
      half_width: believed L (m); the wheelbase b = 2 L.

    Raises:
      ValueError: a non-finite centroid, or errors so large that alpha >= 90 deg or the legs
        curve tighter than the wheelbase (not a small systematic error).
    """
    points = []
    for name, centroid in (("centroid_cw", centroid_cw), ("centroid_ccw", centroid_ccw)):
        point = finite_array(name, centroid, "m")
        if point.shape != (2,):
            raise ValueError(f"{name} must be (x, y) in m, got {centroid!r}")
        points.append(point)
    (x_cw, y_cw), (x_ccw, y_ccw) = points
    side = _side(side)
    half_width = finite_number("half_width", half_width, "m", minimum=0.0, strict=True)
    alpha = 0.5 * ((x_cw + x_ccw) + (y_cw - y_ccw)) / (-4.0 * side)
    beta = 0.5 * ((x_cw - x_ccw) + (y_cw + y_ccw)) / (-4.0 * side)
    chord = half_width * math.sin(beta / 2)  # (b / 2) sin(beta / 2)
    if abs(alpha) >= math.pi / 2 or abs(chord) >= side / 2:
        raise ValueError(
            f"UMBmark errors too large for a first-order correction (alpha = {alpha:.3g} rad, "
            f"beta = {beta:.3g} rad); check the run or correct in steps"
        )
    e_d = (side / 2 + chord) / (side / 2 - chord)
    radius = math.inf if beta == 0 else (side / 2) / math.sin(beta / 2)
    return UMBmarkCorrection(
        alpha=float(alpha),
        beta=float(beta),
        radius=float(radius),
        e_d=float(e_d),
        e_b=float((math.pi / 2) / (math.pi / 2 - alpha)),
        c_left=float(2.0 / (e_d + 1.0)),
        c_right=float(2.0 / (1.0 / e_d + 1.0)),
    )


def apply_correction(odometry: OdometryParams, correction: UMBmarkCorrection) -> OdometryParams:
    """The odometry with D_L, D_R scaled by c_L, c_R and the wheelbase by E_b."""
    if not isinstance(odometry, OdometryParams):
        raise ValueError(f"odometry must be an OdometryParams, got {type(odometry).__name__}")
    if not isinstance(correction, UMBmarkCorrection):
        raise ValueError(
            f"correction must be an UMBmarkCorrection, got {type(correction).__name__}"
        )
    return dataclasses.replace(
        odometry,
        left_wheel_radius=odometry.left_wheel_radius * correction.c_left,
        right_wheel_radius=odometry.right_wheel_radius * correction.c_right,
        half_width=odometry.half_width * correction.e_b,
    )


def fit_odometry(trajectories: Sequence[Trajectory], odometry: OdometryParams) -> OdometryParams:
    """Least-squares effective wheel radii and half width from logged runs.

    Over every sample interval k of every run, with encoder increments dphi_L, dphi_R (rad) and
    the true motion of P - travel ds_k along the mid-interval heading and heading change
    dtheta_k - the model (eqs. 5-7 over an interval) is

        ds = (r_L dphi_L + r_R dphi_R) / 2,   dtheta = (r_R dphi_R - r_L dphi_L) / (2 L).

    The first is linear in (r_L, r_R) (least squares); given them, the second is linear in 1/L.
    Wheel slip violates the model, so fit on no-slip runs. The encoder model (ticks, noise) of
    ``odometry`` is kept; the true angles are used.

    Args:
      trajectories: runs with ``wheel_angle`` and ground-truth ``pose``.
      odometry: the current beliefs (for the encoder settings).

    Returns:
      The fitted parameters (see `OdometryParams.ros_multipliers` for the ROS form).

    Raises:
      ValueError: no trajectories, or runs that do not excite both wheels and turning.
    """
    if isinstance(trajectories, Trajectory) or not trajectories:
        raise ValueError("trajectories must be a non-empty list of Trajectory runs")
    for i, trajectory in enumerate(trajectories):
        if not isinstance(trajectory, Trajectory):
            raise ValueError(f"trajectories[{i}] must be a Trajectory, got {trajectory!r}")
    if not isinstance(odometry, OdometryParams):
        raise ValueError(f"odometry must be an OdometryParams, got {type(odometry).__name__}")
    d_phi, d_s, d_theta = [], [], []
    for trajectory in trajectories:
        pose = trajectory.pose
        step = np.diff(pose, axis=0)
        mid = pose[:-1, 2] + 0.5 * step[:, 2]
        d_s.append(step[:, 0] * np.cos(mid) + step[:, 1] * np.sin(mid))
        d_theta.append(step[:, 2])
        d_phi.append(np.diff(trajectory.wheel_angle, axis=0))
    phi, s, theta = np.concatenate(d_phi), np.concatenate(d_s), np.concatenate(d_theta)
    design = 0.5 * phi
    if np.linalg.matrix_rank(design) < 2:
        raise ValueError("the runs do not move both wheels independently; cannot fit two radii")
    (r_left, r_right), *_ = np.linalg.lstsq(design, s, rcond=None)
    u = 0.5 * (r_right * phi[:, 1] - r_left * phi[:, 0])
    if not np.any(theta) or float(u @ u) == 0.0:
        raise ValueError("the runs do not turn; cannot fit the half width")
    inverse_width = float(u @ theta) / float(u @ u)
    if not (r_left > 0 and r_right > 0 and inverse_width > 0):
        raise ValueError(
            f"fit gave non-physical values (r_L = {r_left:.4g}, r_R = {r_right:.4g} m, "
            f"1/L = {inverse_width:.4g} 1/m); the runs may slip"
        )
    return dataclasses.replace(
        odometry,
        left_wheel_radius=float(r_left),
        right_wheel_radius=float(r_right),
        half_width=1.0 / inverse_width,
    )


@dataclasses.dataclass(frozen=True)
class CalibrationReport:
    """Both calibrations of one vehicle, each judged by re-running UMBmark with its result.

    Attributes:
      geometry: the vehicle as built (its possibly unequal wheel radii, its true L).
      believed: the robot's odometry before calibration: nominal radii, L scaled by the belief.
      before: UMBmark driven with ``believed``.
      correction: Borenstein & Feng's correction from ``before``'s centroids.
      after_umbmark: UMBmark driven with ``believed`` corrected by ``correction``.
      fitted: the least-squares fit over ``before``'s runs (`fit_odometry`).
      after_fit: UMBmark driven with ``fitted``.
    """

    geometry: Geometry
    believed: OdometryParams
    before: UMBmarkResult
    correction: UMBmarkCorrection
    after_umbmark: UMBmarkResult
    fitted: OdometryParams
    after_fit: UMBmarkResult

    @property
    def planted_e_d(self) -> float:
        """The true wheel diameter ratio D_R / D_L, for comparison with ``correction.e_d``."""
        return self.geometry.right_wheel_radius / self.geometry.left_wheel_radius

    @property
    def planted_e_b(self) -> float:
        """The true wheelbase over the believed one, for comparison with ``correction.e_b``."""
        return self.geometry.half_width / self.believed.half_width

    @property
    def ros_multipliers(self) -> dict[str, float]:
        """``fitted`` as ROS ``diff_drive_controller`` multipliers of the nominal radius and L."""
        return self.fitted.ros_multipliers(self.geometry.wheel_radius, self.geometry.half_width)


def calibrate(
    vehicle: Vehicle, *, track_belief: float = TRACK_BELIEF, side: float = UMBMARK_SIDE
) -> CalibrationReport:
    """UMBmark, its correction, the least-squares fit, and UMBmark again with each result.

    The robot believes its wheels are nominal and its half width is ``track_belief`` times the
    true one, so a mis-built ``vehicle`` (unequal wheel radii) gives UMBmark both of its error
    types to find. Five square runs in all (both directions each time).

    Args:
      vehicle: the real vehicle, e.g. built with unequal ``left_wheel_radius_scale`` and
        ``right_wheel_radius_scale``.
      track_belief: believed L / true L (> 0).
      side: UMBmark square side (m).

    Returns:
      A `CalibrationReport`.

    Raises:
      ValueError: a bad ``track_belief`` or ``side``, or UMBmark errors too large to correct.
    """
    belief = finite_number("track_belief", track_belief, "", minimum=0.0, strict=True)
    side = _side(side)
    geometry = vehicle.geometry
    believed = OdometryParams.nominal(geometry.wheel_radius, geometry.half_width * belief)
    before = run_umbmark(vehicle, believed, side=side)
    correction = umbmark_correction(
        before.centroid_cw, before.centroid_ccw, side=before.side, half_width=believed.half_width
    )
    after_umbmark = run_umbmark(vehicle, apply_correction(believed, correction), side=side)
    fitted = fit_odometry(before.trajectories, believed)
    after_fit = run_umbmark(vehicle, fitted, side=side)
    return CalibrationReport(
        geometry=geometry,
        believed=believed,
        before=before,
        correction=correction,
        after_umbmark=after_umbmark,
        fitted=fitted,
        after_fit=after_fit,
    )
