"""The paper's cases and paths run in physics and measured against the closed form.

`run_case` drives one constant-speed case (V_L, V_R) from rest and measures it
(`twowheel_mj.physics.analysis`: steady-state R, omega and V_P, the final pose error, the
measured motion type) into a `CaseResult`; `run_path` drives a program and measures its closure
into a `PathResult`. A case the physics cannot finish (`SimulationError`, e.g. a lifted wheel) is
kept in its result as stopped; it does not raise.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from twowheel_mj.analytic import kinematics
from twowheel_mj.analytic.motion import MotionType, classify, classify_array
from twowheel_mj.analytic.segments import Program, Segment
from twowheel_mj.paper.experiments import HEADING0
from twowheel_mj.physics import analysis
from twowheel_mj.physics.trajectory import Trajectory

__all__ = [
    "MEASURED_TYPE_TOL",
    "SLIDE_REL",
    "CaseResult",
    "PathResult",
    "measured_type",
    "run_case",
    "run_path",
]

MEASURED_TYPE_TOL = 0.05
"""Tolerance (m/s) when classifying the *measured* motion: the equivalent wheel speeds
V = v -+ omega L from the measured V_P and omega; 0.05 m/s is 1% of the paper's 5 m/s, well above
the measured steady errors (< 0.1%) and below the smallest commanded speed difference (1 m/s)."""

SLIDE_REL = 0.05
"""A case slides when its measured omega is off the closed form's by more than 5% (captions
say so, and ours names the closed form's beside it): 70x the no-slip regime's worst (0.07%,
test_paper), well below the sliding cases' 10% and more (Figs 8-9, R = -0.36 m)."""


@dataclasses.dataclass(frozen=True)
class CaseResult:
    """A constant-speed case, run and measured.

    Attributes:
      experiment: the figure it belongs to (e.g. 'Fig. 4').
      run: plan, physics (None if stopped) and error text, as the figures take it.
      steady: steady-state measurement (None if stopped or too short).
      final_error: (|P_meas - P_plan| m, theta_meas - theta_plan rad) at the end (None if
        stopped).
      measured_type: motion type number from the measured V_P and omega (0 if unknown).
      lateral_accel: the plan's centripetal acceleration of the centre of mass (m/s^2),
        omega^2 times its distance from the centre of rotation: what wheel friction must give.
    """

    experiment: str
    run: analysis.CaseRun
    steady: analysis.SteadyState | None
    final_error: tuple[float, float] | None
    measured_type: int
    lateral_accel: float

    @property
    def drift(self) -> float | None:
        """How far the measured P strays from its start (m), the farthest sample; None if the
        run stopped before any physics."""
        pose = None if self.run.physics is None else self.run.physics.pose
        return None if pose is None else float(np.max(np.linalg.norm(pose[:, :2] - pose[0, :2],
                                                                      axis=1)))  # fmt: skip

    @property
    def slides(self) -> bool:
        """The measured omega is off the closed form's by more than `SLIDE_REL` (a turning
        case only: a straight or a halt has no relative error)."""
        steady = self.steady
        if steady is None or steady.yaw_rate_analytic == 0:
            return False
        return abs(steady.yaw_rate_measured / steady.yaw_rate_analytic - 1) > SLIDE_REL


@dataclasses.dataclass(frozen=True)
class PathResult:
    """A built-in path, run and measured.

    Attributes:
      program: the plan.
      trajectory: the physics (None if stopped).
      error: the `SimulationError` text, or "".
      closure: distance of the measured final P from the planned one (m); nan if stopped.
      worst_segment_end: largest position error over the segment ends (m); nan if stopped.
      video: the video file written (None if none).
    """

    program: Program
    trajectory: Trajectory | None
    error: str
    closure: float
    worst_segment_end: float
    video: Path | None = None


def measured_type(speed: float, yaw_rate: float, half_width: float) -> int:
    """Motion type of a measured (V_P m/s, omega rad/s): classified through V = v -+ omega L."""
    v_left, v_right = speed - yaw_rate * half_width, speed + yaw_rate * half_width
    return int(classify_array(v_left, v_right, tol=MEASURED_TYPE_TOL))


def run_case(
    vehicle, v_left: float, v_right: float, duration: float, *, experiment: str = ""
) -> CaseResult:
    """Run (V_L, V_R) for ``duration`` s from (0, 0, pi/2) and measure it against the plan.

    A `SimulationError` is caught and kept in the result (``run.error``); other errors raise.
    """
    from twowheel_mj.physics.sim import SimulationError, simulate

    length = vehicle.geometry.half_width
    program = Program(
        (Segment(v_left, v_right, duration),), half_width=length, pose0=(0.0, 0.0, HEADING0)
    )
    plan = program.sample(0.02)
    accel = float(kinematics.com_acceleration(v_left, v_right, length, vehicle.geometry.com_offset))
    try:
        # Ramped from rest, ending while it still holds its speeds, as the paper's runs: the
        # physics is compared with the kinematics of the commands it was sent.
        # The paper's cases run whatever the servos can hold: some ask more steady torque than
        # the limit (Fig. 9's (7.5, -5) m/s, 202 N m of 143): the report shows what happened.
        trajectory = simulate(program, vehicle=vehicle, end="at-speed", allow_saturation=True)
    except SimulationError as error:
        run = analysis.CaseRun(v_left, v_right, plan, None, str(error))
        return CaseResult(experiment, run, None, None, 0, accel)
    run = analysis.CaseRun(v_left, v_right, analysis.reference_trajectory(trajectory), trajectory)
    distance, heading = analysis.reference_errors(trajectory)
    steady = None
    kind = classify(v_left, v_right)
    if kind is not MotionType.V:  # a halt has no rate or radius to measure
        steady = analysis.steady_state(trajectory, v_left, v_right)
        measured = measured_type(steady.speed_measured, steady.yaw_rate_measured, length)
    else:
        drift = float(np.max(distance))
        measured = MotionType.V.value if drift < MEASURED_TYPE_TOL * duration else 0
    return CaseResult(
        experiment, run, steady, (float(distance[-1]), float(heading[-1])), measured, accel
    )


def run_path(vehicle, program: Program) -> PathResult:
    """Run a program and measure closure and segment-end errors (a `SimulationError` is kept)."""
    from twowheel_mj.physics.sim import SimulationError, simulate

    try:
        trajectory = simulate(program, vehicle=vehicle)
    except SimulationError as error:
        return PathResult(program, None, str(error), math.nan, math.nan)
    planned, measured = analysis.segment_ends(trajectory, program)
    worst = float(np.max(np.linalg.norm(measured[:, :2] - planned[:, :2], axis=1)))
    return PathResult(program, trajectory, "", analysis.closure_error(trajectory, program), worst)
