"""Segment colours, the same in the videos' trails and in the figures (`twowheel_mj.paper.plots`).

Plain data and no imports beyond the standard library, so a module that only needs a colour does
not load the renderer (or choose an OpenGL backend).
"""

from __future__ import annotations

__all__ = ["PALETTE", "segment_rgba"]

PALETTE = (
    (0.122, 0.467, 0.706), (1.000, 0.498, 0.055), (0.173, 0.627, 0.173), (0.839, 0.153, 0.157),
    (0.580, 0.404, 0.741), (0.549, 0.337, 0.294), (0.890, 0.467, 0.761), (0.498, 0.498, 0.498),
    (0.737, 0.741, 0.133), (0.090, 0.745, 0.812),
)  # fmt: skip
"""RGB in [0, 1] of matplotlib's tab10, repeated for programs of more than ten segments."""


def segment_rgba(index: int, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """Colour of segment ``index`` (0-based) as RGBA in [0, 1], with opacity ``alpha``."""
    red, green, blue = PALETTE[index % len(PALETTE)]
    return (red, green, blue, alpha)
