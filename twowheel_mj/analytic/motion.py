"""The nine motion types of Table 1 / Figs. 13-14, and the rule that sorts wheel speeds into them.

Rows are the sign of V_P = (V_R + V_L)/2 (forward, none, backward); columns the side of the centre
of rotation (left, none, right); a spin takes the left column when CCW. See docs/paper_notes.md.

    |         | centre left        | none               | centre right        |
    | V_P > 0 | I   turn left fwd  | II   straight fwd  | III  turn right fwd |
    | V_P = 0 | IV  CCW self-spin  | V    halt          | VI   CW self-spin   |
    | V_P < 0 | VII turn left back | VIII straight back | IX   turn right back|

"Turn left backward" (VII) means the path bends to the vehicle's left while reversing: centre on
the left, R > 0, omega < 0. A pivot on one stopped wheel is a turn with |R| = L, not a spin.
"""

from __future__ import annotations

import enum
import math

import numpy as np
import numpy.typing as npt

from twowheel_mj.utils.inputs import finite_array, finite_number

__all__ = ["DEFAULT_TOL", "MotionType", "classified_radius", "classify", "classify_array"]

DEFAULT_TOL = 1e-9
"""Default boundary tolerance, m/s.

Two wheel speeds closer than this count as equal (V_R = V_L: straight), opposite (V_R = -V_L:
spin) or zero (halt). 1e-9 m/s is far below any speed a controller commands and far above the
rounding of sums of O(10) m/s speeds (~1e-15 m/s), so it only absorbs floating-point noise such
as 0.1 + 0.2 - 0.3.
"""


class MotionType(enum.IntEnum):
    """Motion type of Table 1; the value is the type's number (I = 1 ... IX = 9)."""

    I = 1  # noqa: E741 - the paper's Roman numeral
    II = 2
    III = 3
    IV = 4
    V = 5
    VI = 6
    VII = 7
    VIII = 8
    IX = 9

    @property
    def description(self) -> str:
        """Table 1's description of the type."""
        return _DESCRIPTIONS[self]

    @property
    def roman(self) -> str:
        """The type's Roman numeral, e.g. 'VII'."""
        return self.name

    def __str__(self) -> str:
        return f"Type {self.name} ({self.description})"


_DESCRIPTIONS = {
    MotionType.I: "turn left forward",
    MotionType.II: "straight forward",
    MotionType.III: "turn right forward",
    MotionType.IV: "counterclockwise self-spin",
    MotionType.V: "halt",
    MotionType.VI: "clockwise self-spin",
    MotionType.VII: "turn left backward",
    MotionType.VIII: "straight backward",
    MotionType.IX: "turn right backward",
}


def _check_tol(tol: float) -> float:
    return finite_number("tol", tol, "m/s", minimum=0.0)


def classify_array(
    v_left: npt.ArrayLike, v_right: npt.ArrayLike, *, tol: float = DEFAULT_TOL
) -> np.ndarray:
    """Motion type numbers (1..9) for arrays of wheel speeds, vectorised `classify`.

    Args:
      v_left: V_L (m/s), finite.
      v_right: V_R (m/s), finite.
      tol: boundary tolerance (m/s): |V_R - V_L| <= tol is straight, |V_R + V_L| <= tol a spin,
        both a halt.

    Returns:
      int array of the broadcast shape with values `MotionType` numbers.

    Raises:
      ValueError: for non-finite speeds or a negative tolerance.
    """
    tol = _check_tol(tol)
    vl = finite_array("v_left", v_left, "m/s")
    vr = finite_array("v_right", v_right, "m/s")
    total, difference = vr + vl, vr - vl  # 2 V_P and 2 L omega
    no_travel = np.abs(total) <= tol
    no_turn = np.abs(difference) <= tol
    row = np.where(no_travel, 1, np.where(total > 0, 0, 2))  # 0 forward, 1 none, 2 backward
    # Column: 0 centre left, 1 none, 2 centre right. Forward: omega > 0 is left. Backward:
    # omega < 0 is left (R = V_P / omega > 0). Spin: CCW (omega > 0) takes the left column.
    left = np.where(row == 2, difference < 0, difference > 0)
    column = np.where(no_turn, 1, np.where(left, 0, 2))
    return (3 * row + column + 1).astype(int)


def classify(v_left: float, v_right: float, *, tol: float = DEFAULT_TOL) -> MotionType:
    """Motion type of constant wheel speeds (V_L, V_R), following Table 1 (docs/paper_notes.md).

    Args:
      v_left: V_L (m/s).
      v_right: V_R (m/s).
      tol: boundary tolerance in m/s (see `DEFAULT_TOL`).

    Returns:
      The `MotionType`.

    Raises:
      ValueError: for non-finite or non-scalar speeds, or a negative tolerance.
    """
    for name, value in (("v_left", v_left), ("v_right", v_right)):
        if np.ndim(value) != 0:
            raise ValueError(f"{name} must be a single number (m/s), got {value!r}")
    return MotionType(int(classify_array(v_left, v_right, tol=tol)))


def classified_radius(
    v_left: float, v_right: float, half_width: float, *, tol: float = DEFAULT_TOL
) -> float:
    """The signed turning radius R = L (V_R + V_L)/(V_R - V_L) (m) as its motion type reads it.

    On a boundary of Table 1 within ``tol`` (the one `classify` uses) R takes the boundary's
    value: +inf straight forward (II), -inf straight backward (VIII), 0 a self-spin (IV, VI),
    nan a halt (V); elsewhere the closed form. So a type and its radius never disagree, as
    (1, 1 + 1e-10) would, typed straight with R = 3.6e10 m.
    """
    kind = classify(v_left, v_right, tol=tol)
    if kind is MotionType.II:
        return math.inf
    if kind is MotionType.VIII:
        return -math.inf
    if kind in (MotionType.IV, MotionType.VI):
        return 0.0
    if kind is MotionType.V:
        return math.nan
    from twowheel_mj.analytic import kinematics

    return float(kinematics.turning_radius(v_left, v_right, half_width))
