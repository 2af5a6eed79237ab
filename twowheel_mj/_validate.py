"""Checks at the public boundary: each raises one ValueError line naming the input."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

MAX_MAGNITUDE = 1e150
"""Largest magnitude the kinematics take: the product of two such numbers (a speed times a time,
a rate times a radius) stays finite in float64 (1e300 < 1.8e308), so no result overflows."""


def finite_array(name: str, value: Any, unit: str = "") -> np.ndarray:
    """``value`` as a float array, or ValueError if it is not numeric, not finite, or beyond
    `MAX_MAGNITUDE`."""
    suffix = f" {unit}" if unit else ""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number{suffix}, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite{suffix}, got {_show(value)}")
    if np.any(np.abs(array) > MAX_MAGNITUDE):
        raise ValueError(
            f"{name} must be at most {MAX_MAGNITUDE:g} in magnitude{suffix} (larger values "
            f"overflow the arithmetic), got {_show(value)}"
        )
    return array


def finite_number(
    name: str, value: Any, unit: str = "", *, minimum: float | None = None, strict: bool = False
) -> float:
    """``value`` as a finite float (optionally >= or > ``minimum``), or ValueError."""
    suffix = f" {unit}" if unit else ""
    bound = ""
    if minimum is not None:
        bound = f" {'>' if strict else '>='} {minimum:g}"
    expected = f"{name} must be a finite number{bound}{suffix}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{expected}, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{expected}, got {value!r}")
    if minimum is not None and (number < minimum or (strict and number == minimum)):
        raise ValueError(f"{expected}, got {value!r}")
    return number


def positive_array(name: str, value: Any, unit: str = "") -> np.ndarray:
    """A finite array with every entry > 0, or ValueError."""
    array = finite_array(name, value, unit)
    if np.any(array <= 0.0):
        suffix = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be a finite number > 0{suffix}, got {_show(value)}")
    return array


def _show(value: Any) -> str:
    array = np.asarray(value)
    if array.ndim == 0 or array.size <= 6:
        return repr(value.tolist() if isinstance(value, np.ndarray) else value)
    bad = array[~np.isfinite(array.astype(float))] if array.dtype.kind == "f" else array.ravel()
    return f"an array of shape {array.shape} containing {bad.ravel()[:3].tolist()!r}"


def check_int(name: str, value: Any, *, minimum: int | None = None, note: str = "") -> int:
    """``value`` if it is an integer (not a bool), optionally >= ``minimum``, else ValueError
    naming it (``note`` is added in brackets, e.g. "0: all CPUs")."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | np.integer)
        or (minimum is not None and value < minimum)
    ):
        bound = "" if minimum is None else f" >= {minimum}"
        extra = f" ({note})" if note else ""
        raise ValueError(f"{name} must be an integer{bound}{extra}, got {value!r}")
    return int(value)
