"""The orange target sphere in a rendered `twowheel_mj.control.env.TrackEnv` frame: drawn, and
drawn where the reference is (its centre projected through the frame's own camera).

The vehicle starts 4 m to the side of the reference (``options["start"]`` and ``["pose"]``), so
the target sits on the floor beside it, clear of the chassis and wheels (3.6 m apart on the
paper car; where the vehicle is on the reference, its chassis hides the sphere, 0.15 L in
radius). ``max_error=None``: nothing ends the episode at that distance.
"""

import math

import mujoco
import numpy as np
import pytest

pytest.importorskip("gymnasium")
from twowheel_mj.control import env as track  # noqa: E402

WIDTH, HEIGHT = 320, 240
MARKER_RADIUS = 0.15
"""The target sphere's radius, in half widths L (`TrackEnv._draw_reference` draws it so, its
centre one radius above the floor)."""

ASIDE = 4.0
"""How far to the side of the reference the vehicle starts (m)."""

LATER = 100
"""The second frame's period (2 s in: the reference has moved on from its start)."""


def _orange(frame: np.ndarray) -> np.ndarray:
    """Pixels of the sphere's colour (rgba 1, 0.3, 0.1), lit: strong red, little blue. Nothing
    else in the scene is so (blue floor and chassis, cyan path, dark wheels)."""
    red, green, blue = (frame[..., i].astype(int) for i in range(3))
    return (red > 150) & (red - green > 80) & (blue < 100)


def _pixel(environment: track.TrackEnv, point: np.ndarray) -> tuple[float, float, float]:
    """(column, row, radius per metre) of a world point in the last rendered frame: the
    pinhole projection through the scene's camera, as ``mjr_render`` sets up its frustum
    (the two eyes averaged; a half width from the viewport's aspect when the camera has none)."""
    scene = environment._renderer.scene
    camera = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
    forward, up = np.array(camera.forward), np.array(camera.up)
    right = np.cross(forward, up)
    offset = np.asarray(point) - np.array(camera.pos)
    depth = offset @ forward
    u = camera.frustum_near * (offset @ right) / depth
    v = camera.frustum_near * (offset @ up) / depth
    half_height = 0.5 * (camera.frustum_top - camera.frustum_bottom)
    half_width = camera.frustum_width or half_height * WIDTH / HEIGHT
    column = (u - camera.frustum_center + half_width) / (2 * half_width) * WIDTH
    row = (camera.frustum_top - v) / (2 * half_height) * HEIGHT
    per_metre = camera.frustum_near / depth / (2 * half_height) * HEIGHT
    return column, row, per_metre


def _frame_and_target(environment: track.TrackEnv, period: int, aside: float):
    """The frame after a reset at ``period`` with the vehicle ``aside`` m to the right of the
    reference there (< 0: to its left), heading as it does; and the target's disc in the frame:
    (frame, centre column, centre row, radius), in pixels."""
    x, y, theta = environment.reference_pose[period]
    pose = (x + aside * math.sin(theta), y - aside * math.cos(theta), theta)
    environment.reset(seed=0, options={"start": period, "pose": pose})
    frame = environment.render()
    radius = MARKER_RADIUS * environment.program.half_width
    column, row, per_metre = _pixel(environment, np.array([x, y, radius]))
    return frame, column, row, radius * per_metre


def _disc(column: float, row: float, radius: float) -> np.ndarray:
    rows, columns = np.mgrid[0:HEIGHT, 0:WIDTH] + 0.5  # pixel centres
    return (columns - column) ** 2 + (rows - row) ** 2 <= radius**2


@pytest.fixture
def environment():
    environment = track.TrackEnv(
        render_mode="rgb_array", width=WIDTH, height=HEIGHT, random_start=False,
        start_noise=(0.0, 0.0), max_error=None,
    )  # fmt: skip
    yield environment
    environment.close()


def _check_marker(frame: np.ndarray, column: float, row: float, radius: float) -> np.ndarray:
    """Assert the orange is the projected sphere: most of its disc, its centroid at the disc's
    centre, nothing outside; return the disc (with its rim)."""
    orange = _orange(frame)
    near = _disc(column, row, radius + 2.0)  # + 2 px: the rim's antialiasing and rounding
    inside = np.count_nonzero(orange & near)
    # measured 64 of the disc's 76 px (radius 4.9 px) on either side: its darker shaded rim is
    # not orange
    assert inside >= 0.5 * np.count_nonzero(_disc(column, row, radius))
    rows, columns = np.nonzero(orange)
    centroid = np.array([columns.mean(), rows.mean()]) + 0.5
    # measured 0.4 px from the projected centre
    assert np.hypot(*(centroid - [column, row])) < 1.5
    assert not np.any(orange & ~near)
    return near


def test_the_target_marker_is_orange_where_the_reference_is(environment):
    """Orange fills the projected sphere's disc and nothing outside it; later along the
    reference, with the vehicle on its other side, the disc moves and the orange goes with it.
    (Planted: the sphere not drawn, `_draw_reference` ending after the path's lines; the sphere
    drawn 0.3 m off the reference; drawn at the first period's reference: each fails.)"""
    frame, column, row, radius = _frame_and_target(environment, 0, ASIDE)
    left = _check_marker(frame, column, row, radius)
    assert column < WIDTH / 2  # the vehicle's left (measured 88 of 320 px)

    moved, column2, row2, radius2 = _frame_and_target(environment, LATER, -ASIDE)
    right = _check_marker(moved, column2, row2, radius2)
    assert column2 > WIDTH / 2  # its right (measured 232 px)
    assert not np.any(_orange(moved) & left)  # none left where it was
    assert not np.any(_orange(frame) & right)


def test_no_orange_without_the_marker(environment, monkeypatch):
    """With the reference's drawing switched off the same frame holds no orange pixel at all:
    the orange above is the marker's, not the scene's (measured: the rest of the frame's most
    red-over-green pixel has red - green = 0, against the threshold 80). (Planted: the
    chassis in the marker's colour, models/twowheel.xml: fails.)"""
    monkeypatch.setattr(track.TrackEnv, "_draw_reference", lambda self, scene: None)
    frame, *_ = _frame_and_target(environment, 0, ASIDE)
    assert not np.any(_orange(frame))
