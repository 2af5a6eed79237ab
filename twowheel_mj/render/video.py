"""Offscreen videos of a run: the vehicle replayed from its `Trajectory`, with the paper's trails.

A frame is the MuJoCo scene (``models/scene.xml``) posed from one trajectory sample, plus user
geoms drawn into the ``MjvScene``: the trails of P (solid), the right wheel (dash-dot) and the
left wheel (dashed), coloured per segment as in the paper's Figs 16 and 18; the planned kinematic
path of P as a faint guide; the ball caster (its geom is in the hidden collision group 3). A text
box (time, segment, motion type, commanded V_L and V_R), a legend of the trails and, on the top
view, a scale bar in metres are drawn into the pixels with Pillow, since ``mujoco.Renderer`` has
no overlay API. The ``top`` camera is moved over each run, high enough to frame all of it.

OpenGL backend: importing this module calls `twowheel_mj.render.gl.select_gl_backend` (``MUJOCO_GL=egl``
before mujoco's first import unless the user chose one), and `open_renderer` calls
`twowheel_mj.render.gl.headless_default_context` (EGL instead of a GLFW context no display can hold);
`twowheel_mj.render.gl` says which MuJoCo behaviour each works around. ``mujoco`` itself is imported
lazily, so importing this module costs nothing at CLI start. The command-line options that
describe a video are in `twowheel_mj.commands._video`.

Videos are written with mediapy (ffmpeg from ``imageio-ffmpeg`` when none is on PATH) to a
temporary name in the target folder, renamed when complete: an interrupted render leaves no file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from twowheel_mj.analytic.motion import MotionType, classify_array
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.render.gl import gl_backend, headless_default_context, select_gl_backend
from twowheel_mj.render.palette import segment_rgba
from twowheel_mj.utils import inputs, outputs

if TYPE_CHECKING:
    import mujoco

    from twowheel_mj.analytic.segments import Program
    from twowheel_mj.physics.vehicle import Vehicle

__all__ = [
    "CAMERAS",
    "VIDEO_SUFFIXES",
    "RenderError",
    "VideoOptions",
    "VideoInfo",
    "VideoRenderer",
    "check_frame_size",
    "gl_backend",
    "open_renderer",
    "read_video",
    "render_video",
    "check_video_path",
]

CAMERAS = ("track", "top")
"""Cameras of ``models/scene.xml``: ``track`` follows the vehicle; ``top`` looks straight down,
moved over each run high enough to frame its whole extent (`VideoRenderer.top_position`)."""

VIDEO_SUFFIXES = (".mp4", ".gif")

TRAIL_HEIGHT = 0.01
"""Height of the trails above the floor (m): just clear of the floor plane, under the wheels."""

TRAIL_STEP = 0.1
"""Arc-length resolution of a trail (m); straight stretches are merged into single lines."""

DASH = ((0.45, 0.3),)
"""Left wheel pattern: (on m, off m) pairs repeated along the trail (the paper: dashed)."""

DASH_DOT = ((0.45, 0.2), (0.1, 0.2))
"""Right wheel pattern (the paper: dash-dot)."""

GUIDE_RGBA = (1.0, 1.0, 1.0, 0.45)
"""The planned kinematic path of P: a faint white line."""

FRAME_MARGIN = 0.08
"""The `top` camera leaves this fraction of the program's extent free on each side."""

SCALE_BAR_FRACTION = 0.2
"""The scale bar is the longest 1, 2 or 5 x 10^k m that fits in this fraction of the width."""

PLAN_SAMPLE = 0.05
"""Sample interval of the planned path (s) for the guide and the top view's framing."""

BOX_PAD = 6
"""Inner margin of the overlay, legend and scale-bar boxes (px)."""

LINE_SPACING, CHAR_WIDTH = 1.3, 0.62
"""Text line height and a character's width, in font sizes (DejaVu Sans Mono)."""

BOX_SHADE = 0.35
"""What of the scene shows through a text box (its brightness is multiplied by this)."""

LEGEND_ENTRIES = (
    ("P", None, 255),
    ("right wheel", DASH_DOT, 255),
    ("left wheel", DASH, 255),
    ("plan of P", None, int(255 * GUIDE_RGBA[3])),
)
"""The legend of the trails drawn in each frame: (label, pattern, grey level of the sample
line); the trails' colour is their segment's."""

_DYNAMIC_SLOTS = 4  # scene slots rewritten every frame: the caster, one piece per trail
_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()
_CASTER_RGBA = np.float32([0.75, 0.75, 0.75, 1.0])
_INVISIBLE = np.float32([0.0, 0.0, 0.0, 0.0])


class RenderError(ValueError):
    """No OpenGL context could be opened, or the video could not be encoded.

    A ValueError so that the command line reports it as one line (exit status 2): the fix is in
    the environment (``MUJOCO_GL``, the Mesa/EGL libraries, ffmpeg), and the message names it.
    """


select_gl_backend()  # before anything imports mujoco: MUJOCO_GL is read at its first import

MIN_FPS, MAX_FPS = 1.0, 240.0
"""Frame rates accepted for videos (frames/s)."""

MIN_SPEED, MAX_SPEED = 1e-3, 1e4
"""Playback speeds accepted (x real time): from 1000x slow motion to a 10^4 time-lapse."""


def open_renderer(model: mujoco.MjModel, width: int, height: int, *, max_geom: int = 10000):
    """A ``mujoco.Renderer`` of ``width`` x ``height`` pixels, or a one-line error saying why not.

    Raises:
      ValueError: width or height beyond the model's offscreen framebuffer (names which, and the
        limit from ``models/scene.xml``).
      RenderError: no OpenGL context (names the backend and the fix).
    """
    import mujoco

    check_frame_size(model, width, height)
    headless_default_context()
    try:
        return mujoco.Renderer(model, height, width, max_geom=max_geom)
    except Exception as error:  # the GL stack raises many types; all mean "no context"
        detail = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise RenderError(
            f"cannot open an OpenGL context with MUJOCO_GL={gl_backend()!r} ({detail}); install "
            "Mesa's EGL (e.g. apt install libegl1) or OSMesa (libosmesa6, then MUJOCO_GL=osmesa)"
        ) from None


def check_frame_size(model: mujoco.MjModel, width: int, height: int) -> None:
    """Refuse a frame size ``model``'s offscreen framebuffer cannot hold (before any work).

    Raises:
      ValueError: width or height not a whole number >= 1, or beyond the framebuffer (names
        which, and the limit from ``models/scene.xml``).
    """
    for name, value, limit in (
        ("width", width, int(model.vis.global_.offwidth)),
        ("height", height, int(model.vis.global_.offheight)),
    ):
        inputs.integer(name, value, "px", minimum=1)
        if value > limit:
            raise ValueError(
                f"{name} {value} px exceeds the offscreen framebuffer's {limit} px "
                f"(models/scene.xml <global off{name}>); use {name} <= {limit}"
            )


# --- options -------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class VideoOptions:
    """How a run becomes a video.

    The defaults render a 60 s run as 300 frames in about 35 s on a 2-core CPU with Mesa
    llvmpipe (measured: ``twowheel-mj path bowtie --video b.mp4``, a 67 s run, 337 frames, 37 s
    wall; ~10 frames/s in ``benchmarks/render_speed.py``).

    Attributes:
      width: frame width (px), even, at most the framebuffer's 1920 (models/scene.xml).
      height: frame height (px), even, at most 1080.
      fps: video frames per second.
      speed: playback speed, simulated seconds per video second (4: a 4x time-lapse).
      camera: 'track' (follows the vehicle) or 'top' (looks straight down on the whole run,
        framed to its extent, with a scale bar in metres).
      duration: simulated seconds to render from t = 0 (s); None renders the whole run.
      trails: draw the trails and the planned path.
      overlay: draw the text box (time, segment, motion type, V_L, V_R), the legend of the
        trails (with ``trails``) and, on the top view, the scale bar.
    """

    width: int = 640
    height: int = 360
    fps: float = 20.0
    speed: float = 4.0
    camera: str = "track"
    duration: float | None = None
    trails: bool = True
    overlay: bool = True

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = inputs.integer(name, getattr(self, name), "px", minimum=16)
            inputs.require(value % 2 == 0, name, value, "an even number of pixels")
        # ffmpeg's encoders take 1..240 frames/s; beyond, frame_times would ask for an absurd
        # frame count (or ffmpeg fails after the whole run)
        inputs.finite_number("fps", self.fps, "frames/s", minimum=MIN_FPS, maximum=MAX_FPS)
        inputs.finite_number(
            "speed", self.speed, "x real time", minimum=MIN_SPEED, maximum=MAX_SPEED
        )
        inputs.choice("camera", self.camera, CAMERAS)
        if self.duration is not None:
            inputs.positive("duration", self.duration, "s")

    def frame_times(self, end: float) -> np.ndarray:
        """Simulated time of every frame (s): 0, speed/fps, ... up to ``end`` (or `duration`)."""
        stop = end if self.duration is None else min(end, self.duration)
        step = self.speed / self.fps
        return np.arange(int(math.floor(stop / step + 1e-9)) + 1) * step


# --- trails --------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Lines:
    """Straight pieces of trail, ordered in time.

    Attributes:
      start, end: end points (m), shape (M, 3).
      t_start, t_end: when the traced point passed them (s), shape (M,).
      rgba: colour, shape (M, 4) float32.
      width: line width (px), shape (M,).
    """

    start: np.ndarray
    end: np.ndarray
    t_start: np.ndarray
    t_end: np.ndarray
    rgba: np.ndarray
    width: np.ndarray

    def take(self, order: np.ndarray) -> _Lines:
        return _Lines(**{f.name: getattr(self, f.name)[order] for f in dataclasses.fields(self)})

    @classmethod
    def concat(cls, parts: list[_Lines]) -> _Lines:
        fields = [f.name for f in dataclasses.fields(cls)]
        if not parts:
            shapes = {"start": (0, 3), "end": (0, 3), "rgba": (0, 4)}
            return cls(**{f: np.zeros(shapes.get(f, (0,)), dtype=float) for f in fields})
        return cls(**{f: np.concatenate([getattr(p, f) for p in parts]) for f in fields})


def _on(s: np.ndarray, pattern: tuple[tuple[float, float], ...] | None) -> np.ndarray:
    """Whether arc length ``s`` (m) falls in an 'on' stretch of ``pattern`` (None: solid)."""
    if pattern is None:
        return np.ones(s.shape, dtype=bool)
    period = sum(on + off for on, off in pattern)
    phase = np.mod(s, period)
    on_mask = np.zeros(s.shape, dtype=bool)
    offset = 0.0
    for on, off in pattern:
        on_mask |= (phase >= offset) & (phase < offset + on)
        offset += on + off
    return on_mask


def _trail(
    t: np.ndarray,
    points: np.ndarray,
    segment: np.ndarray,
    pattern: tuple[tuple[float, float], ...] | None,
    *,
    width: float,
    alpha: float,
    step: float = TRAIL_STEP,
) -> _Lines:
    """Line pieces tracing ``points`` (N, 2) over times ``t``, coloured by ``segment``.

    The polyline is resampled every ``step`` m of arc length, pieces in the pattern's gaps are
    dropped, and runs of pieces turning by less than 1 deg in total are merged into one line.
    """
    ds = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    if s[-1] < step / 2:
        return _Lines.concat([])
    moving = np.concatenate([[True], ds > 1e-9])  # np.interp needs increasing s
    s_m, t_m, p_m, seg_m = s[moving], t[moving], points[moving], segment[moving]
    grid = np.append(np.arange(0.0, s[-1], step), s[-1])
    x, y = np.interp(grid, s_m, p_m[:, 0]), np.interp(grid, s_m, p_m[:, 1])
    tg = np.interp(grid, s_m, t_m)
    seg = seg_m[np.clip(np.searchsorted(s_m, grid, side="left"), 0, len(s_m) - 1)]
    mid = 0.5 * (grid[:-1] + grid[1:])
    keep = _on(mid, pattern)
    pieces_seg = seg[1:]
    direction = np.arctan2(np.diff(y), np.diff(x))
    starts, ends, t0, t1, segs = [], [], [], [], []
    i, n = 0, len(mid)
    while i < n:
        if not keep[i]:
            i += 1
            continue
        j = i + 1
        while (
            j < n
            and keep[j]
            and pieces_seg[j] == pieces_seg[i]
            and abs(math.remainder(direction[j] - direction[i], 2 * math.pi)) < math.radians(1.0)
        ):
            j += 1
        starts.append((x[i], y[i]))
        ends.append((x[j], y[j]))
        t0.append(tg[i])
        t1.append(tg[j])
        segs.append(int(pieces_seg[i]))
        i = j
    m = len(starts)
    if m == 0:
        return _Lines.concat([])
    z = np.full((m, 1), TRAIL_HEIGHT)
    return _Lines(
        start=np.hstack([np.array(starts), z]),
        end=np.hstack([np.array(ends), z]),
        t_start=np.array(t0),
        t_end=np.array(t1),
        rgba=np.array([segment_rgba(k, alpha) for k in segs], dtype=np.float32),
        width=np.full(m, float(width)),
    )


# --- the renderer --------------------------------------------------------------------------------


class VideoRenderer:
    """Renders frames of a recorded run: pose replayed from the trajectory, trails, overlay.

    The vehicle is posed from each sample's P (x, y, theta), the roll implied by the two wheels'
    lift and the wheel encoder angles, then ``mj_kinematics``: no physics runs, so any
    `Trajectory` (open loop, closed loop, loaded from CSV) replays exactly as recorded. Pitch is
    not recorded and is drawn as zero.

    Trail geoms are written once into the scene's spare geom slots; each frame only sets how many
    of them are shown (plus the piece still being drawn), so a frame costs about what a bare
    ``update_scene`` + ``render`` costs.

    Use as a context manager (it holds an OpenGL context)::

        with VideoRenderer(trajectory, vehicle, program=program) as renderer:
            image = renderer.frame(10.0)   # (height, width, 3) uint8
    """

    def __init__(
        self,
        trajectory: Trajectory,
        vehicle: Vehicle,
        *,
        program: Program | None = None,
        options: VideoOptions | None = None,
    ):
        """Args:
        trajectory: the run to show (N >= 1 samples).
        vehicle: the `twowheel_mj.physics.vehicle.Vehicle` it ran on.
        program: its program, for the planned-path guide and the segment count (optional).
        options: size, camera, trails, overlay (default `VideoOptions()`).

        Raises:
          ValueError: bad options, or a width/height beyond the framebuffer.
          RenderError: no OpenGL context.
        """
        import mujoco

        options = VideoOptions() if options is None else options
        if not isinstance(options, VideoOptions):
            raise ValueError(f"options must be a VideoOptions, got {type(options).__name__}")
        if not isinstance(trajectory, Trajectory) or len(trajectory) < 1:
            raise ValueError("trajectory must be a non-empty Trajectory")
        self.trajectory, self.vehicle, self.program, self.options = (
            trajectory,
            vehicle,
            program,
            options,
        )
        model = vehicle.model
        self._model = model
        self._data = mujoco.MjData(model)
        self._plan = None if program is None else program.sample(PLAN_SAMPLE)  # guide, framing
        self._trails = self._build_trails() if options.trails else []
        lines = _Lines.concat(self._trails)
        self._lines = lines.take(np.argsort(lines.t_end, kind="stable"))
        self._guide = self._build_guide() if (options.trails and program is not None) else None
        n_static = 0 if self._guide is None else len(self._guide.start)
        self._n_static = n_static
        max_geom = model.ngeom + 16 + _DYNAMIC_SLOTS + n_static + len(self._lines.start)
        self._renderer = open_renderer(model, options.width, options.height, max_geom=max_geom)
        scene = self._renderer.scene
        self._geoms = scene.geoms  # views into the scene's geom buffer, fetched once
        self._camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, options.camera)
        if self._camera < 0:
            raise ValueError(f"camera {options.camera!r} is not in the model")
        self.top_position: np.ndarray | None = None
        """Where the `top` camera is put (m): over the middle of the run, high enough that the
        whole run fits the frame (None for the other cameras)."""
        self.metres_per_pixel: float | None = None
        """Size of a pixel on the floor (m): the top view looks straight down, so it is the
        same over the whole frame (None for the perspective `track` camera)."""
        self._base = -1  # ngeom that mjv_updateScene produced when the trails were written
        self._caster = vehicle.index.caster_geom
        wheel_radius = trajectory.wheel_radius
        self._speeds = trajectory.ctrl * wheel_radius  # commanded (V_L, V_R), m/s
        self._types = classify_array(self._speeds[:, 0], self._speeds[:, 1])
        self._n_segments = (
            len(program.segments) if program is not None else int(trajectory.segment.max()) + 1
        )
        self._font = _font(max(11, options.height // 28)) if options.overlay else None
        if options.camera == "top":
            fovy = math.radians(float(model.cam_fovy[self._camera]))
            self.top_position, self.metres_per_pixel = self._frame_extent(fovy)
        # What every frame draws the same, worked out once: the scale bar and the legend's
        # sample lines (a dash of the trail as half a sample line, 3 font sizes long).
        self._bar_box, self._bar_pixels = self.scale_bar_box(), self.scale_bar_pixels()
        metres = self.scale_bar_metres()
        self._bar_label = "" if metres is None else f"{metres:g} m"
        sample = 3 * self._font_size()
        along = np.arange(sample) * DASH[0][0] / (sample / 2)
        self._legend_lit = [np.flatnonzero(_on(along, pattern)) for _, pattern, _ in LEGEND_ENTRIES]

    def _frame_extent(self, fovy: float) -> tuple[np.ndarray, float]:
        """Camera position (m) and metres per pixel at the floor for a top view with vertical
        field of view ``fovy`` (rad) that holds every point of the run, the wheels and the plan,
        with the vehicle's size and `FRAME_MARGIN` around them.

        The run fills the frame; the darkened, see-through text boxes may lie over its corners
        (keeping it clear of them would shrink the stadium 1.56x in a 640x360 frame)."""
        tr = self.trajectory
        points = [tr.pose[:, :2], tr.left, tr.right]
        if self._plan is not None:
            plan = self._plan
            points += [plan.pose[:, :2], plan.left, plan.right]
        points = np.concatenate(points)
        low, high = points.min(axis=0), points.max(axis=0)
        body = 2.0 * (tr.half_width + tr.wheel_radius)  # room for the chassis around the wheels
        span = np.maximum(high - low, 2.0 * body) * (1 + 2 * FRAME_MARGIN) + body
        width, height = self.frame_size()
        metres_per_pixel = float(max(span[0] / width, span[1] / height))
        # Pinhole: the floor's visible height is 2 h tan(fovy / 2) at height h over it.
        above = metres_per_pixel * height / (2.0 * math.tan(fovy / 2)) + TRAIL_HEIGHT
        middle = 0.5 * (low + high)
        return np.array([middle[0], middle[1], above]), metres_per_pixel

    def scale_bar_metres(self) -> float | None:
        """Length of the scale bar (m): 1, 2 or 5 x 10^k, the longest within
        `SCALE_BAR_FRACTION` of the frame's width (None without a top view)."""
        if self.metres_per_pixel is None:
            return None
        room = SCALE_BAR_FRACTION * self.options.width * self.metres_per_pixel
        power = 10.0 ** math.floor(math.log10(room))
        return max(step * power for step in (1.0, 2.0, 5.0) if step * power <= room)

    # Building the static geometry ----------------------------------------------------------

    def _build_trails(self) -> list[_Lines]:
        tr = self.trajectory
        return [
            _trail(tr.t, tr.pose[:, :2], tr.segment, None, width=3.0, alpha=1.0),
            _trail(tr.t, tr.right, tr.segment, DASH_DOT, width=2.0, alpha=1.0),
            _trail(tr.t, tr.left, tr.segment, DASH, width=2.0, alpha=1.0),
        ]

    def _build_guide(self) -> _Lines:
        assert self._plan is not None
        plan = self._plan
        lines = _trail(plan.t, plan.pose[:, :2], plan.segment, None, width=1.0, alpha=0.45)
        white = np.tile(np.float32(GUIDE_RGBA), (len(lines.rgba), 1))
        return dataclasses.replace(lines, rgba=white)

    # Frames ----------------------------------------------------------------------------------

    def sample_index(self, t: float) -> int:
        """Index of the sample shown at simulated time ``t`` (s): the last one at or before it."""
        index = int(np.searchsorted(self.trajectory.t, t + 1e-9, side="right")) - 1
        return min(max(index, 0), len(self.trajectory) - 1)

    def _pose(self, i: int) -> None:
        import mujoco

        tr, index, data = self.trajectory, self.vehicle.index, self._data
        x, y, theta = tr.pose[i]
        lift_left, lift_right = tr.lift[i]
        roll = math.asin(max(-1.0, min(1.0, (lift_left - lift_right) / (2 * tr.half_width))))
        cy, sy = math.cos(theta / 2), math.sin(theta / 2)
        cr, sr = math.cos(roll / 2), math.sin(roll / 2)
        root = index.root_qpos_adr
        data.qpos[root : root + 3] = (x, y, tr.wheel_radius + 0.5 * (lift_left + lift_right))
        data.qpos[root + 3 : root + 7] = (cy * cr, cy * sr, sy * sr, sy * cr)  # yaw * roll
        data.qpos[index.left_wheel_qpos_adr] = tr.wheel_angle[i, 0]
        data.qpos[index.right_wheel_qpos_adr] = tr.wheel_angle[i, 1]
        mujoco.mj_kinematics(self._model, data)
        mujoco.mj_comPos(self._model, data)  # subtree centres of mass, for the tracking camera
        mujoco.mj_camlight(self._model, data)  # camera and light poses
        if self.top_position is not None:  # the top camera, moved over this run (world-fixed)
            data.cam_xpos[self._camera] = self.top_position

    def _write_static(self, base: int) -> None:
        """Write the guide and every trail piece into the slots after the dynamic ones."""
        slot = base + _DYNAMIC_SLOTS
        for lines in filter(None, (self._guide, self._lines)):
            for k in range(len(lines.start)):
                self._line(slot, lines.start[k], lines.end[k], lines.rgba[k], lines.width[k])
                slot += 1
        self._base = base

    def _line(self, slot: int, start: np.ndarray, end: np.ndarray, rgba, width: float) -> None:
        import mujoco

        geom = self._geoms[slot]
        line = mujoco.mjtGeom.mjGEOM_LINE
        mujoco.mjv_initGeom(geom, line, _ZERO3, _ZERO3, _EYE9, np.asarray(rgba, np.float32))
        mujoco.mjv_connector(geom, line, float(width), start, end)
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR

    def frame(self, t: float) -> np.ndarray:
        """The image at simulated time ``t`` (s), shape (height, width, 3) uint8 (a new array).

        Slots after the model's own geoms: the caster, one piece in progress per trail, the
        guide, then the finished trail pieces in the order they were completed.
        """
        import mujoco

        i = self.sample_index(t)
        self._pose(i)
        renderer = self._renderer
        renderer.update_scene(self._data, camera=self._camera)
        scene = renderer.scene
        base = scene.ngeom
        if base != self._base:
            self._write_static(base)
        caster = self._geoms[base]
        mujoco.mjv_initGeom(
            caster,
            mujoco.mjtGeom.mjGEOM_SPHERE,
            self._model.geom_size[self._caster],
            self._data.geom_xpos[self._caster],
            self._data.geom_xmat[self._caster],
            _CASTER_RGBA,
        )
        t_now = float(self.trajectory.t[i]) + 1e-9
        for k in range(_DYNAMIC_SLOTS - 1):  # the piece each trail is drawing now
            slot = base + 1 + k
            trail = self._trails[k] if k < len(self._trails) else _Lines.concat([])
            j = int(np.searchsorted(trail.t_end, t_now, side="right"))
            if j < len(trail.t_end) and trail.t_start[j] < t_now:
                frac = (t_now - trail.t_start[j]) / (trail.t_end[j] - trail.t_start[j])
                end = trail.start[j] + frac * (trail.end[j] - trail.start[j])
                self._line(slot, trail.start[j], end, trail.rgba[j], trail.width[j])
            else:
                self._line(slot, _ZERO3, _ZERO3, _INVISIBLE, 1.0)
        shown = int(np.searchsorted(self._lines.t_end, t_now, side="right"))
        scene.ngeom = base + _DYNAMIC_SLOTS + self._n_static + shown
        image = renderer.render()
        if self._font is not None:
            self._overlay(image, i)
            if self.options.trails:
                self._legend(image)
            self._scale_bar(image)
        return image

    def frames(self, times: np.ndarray | None = None) -> Iterator[np.ndarray]:
        """Frames at ``times`` (s; default: the options' frame times over the whole run)."""
        times = self.options.frame_times(float(self.trajectory.t[-1])) if times is None else times
        for t in times:
            yield self.frame(float(t))

    def overlay_lines(self, i: int) -> list[str]:
        """The text box of sample ``i``: time, segment and its `MotionType`, commanded V_L, V_R."""
        tr = self.trajectory
        v_left, v_right = self._speeds[i]
        segment = int(tr.segment[i])
        motion = MotionType(int(self._types[i]))
        speed = self.options.speed
        return [
            f"t = {tr.t[i]:6.2f} s" + (f"   ({speed:g}x)" if speed != 1 else ""),
            f"segment {segment + 1}/{self._n_segments}: {motion}",
            f"V_L = {v_left:+.2f} m/s   V_R = {v_right:+.2f} m/s",
        ]

    def _overlay(self, image: np.ndarray, i: int) -> None:

        lines = self.overlay_lines(i)
        size = self._font_size()
        pad, step = BOX_PAD, int(size * LINE_SPACING)
        box_w = min(image.shape[1], int(size * CHAR_WIDTH * max(map(len, lines))) + 2 * pad)
        box_h = min(image.shape[0], step * len(lines) + 2 * pad)
        with _text_box(image, (0, 0, box_w, box_h)) as draw:
            for k, text in enumerate(lines):
                draw.text((pad, pad + k * step), text, fill=(255, 255, 255), font=self._font)

    def _legend_size(self) -> tuple[int, int]:
        size = self._font_size()
        pad, step = BOX_PAD, int(size * LINE_SPACING)
        text = int(size * CHAR_WIDTH * max(len(label) for label, _, _ in LEGEND_ENTRIES))
        return (3 * size + text + 3 * pad, step * len(LEGEND_ENTRIES) + 2 * pad)

    def legend_box(self) -> tuple[int, int, int, int]:
        """Pixel box (left, top, right, bottom) of the trail legend: the bottom-right corner."""
        width, height = self._legend_size()
        width, height = min(self.options.width, width), min(self.options.height, height)
        return (self.options.width - width, self.options.height - height, *self.frame_size())

    def scale_bar_box(self) -> tuple[int, int, int, int] | None:
        """Pixel box (left, top, right, bottom) of the scale bar and its label, bottom left
        (None without a top view). The bar itself is its bottom row band, `scale_bar_pixels`
        long."""
        metres = self.scale_bar_metres()
        if metres is None:
            return None
        width, height = self._scale_bar_size(self.scale_bar_pixels())
        bottom = self.options.height
        return (0, bottom - height, min(self.options.width, width), bottom)

    def _scale_bar_size(self, length: float) -> tuple[int, int]:
        """Size (px) of the scale bar's box for a bar ``length`` px long."""
        label = int(self._font_size() * CHAR_WIDTH * 6)  # '500 m'
        return (int(max(length, label)) + 2 * BOX_PAD,
                int(self._font_size() * LINE_SPACING) + 3 * BOX_PAD)  # fmt: skip

    def scale_bar_pixels(self) -> int:
        """The scale bar's length (px): `scale_bar_metres` / `metres_per_pixel`, rounded."""
        metres = self.scale_bar_metres()
        return 0 if metres is None else round(metres / self.metres_per_pixel)

    def frame_size(self) -> tuple[int, int]:
        return (self.options.width, self.options.height)

    def _font_size(self) -> int:
        font = self._font
        return font.size if hasattr(font, "size") else 11

    def _legend(self, image: np.ndarray) -> None:
        """What each trail is, bottom right: a sample of its line pattern and its name."""

        size = self._font_size()
        pad, step = BOX_PAD, int(size * LINE_SPACING)
        with _text_box(image, self.legend_box()) as draw:
            for k, ((label, _, grey), lit) in enumerate(zip(LEGEND_ENTRIES, self._legend_lit,
                                                            strict=True)):  # fmt: skip
                y = pad + k * step + step // 2
                for x in lit:
                    draw.line([(pad + x, y - 1), (pad + x, y + 1)], fill=(grey, grey, grey))
                draw.text((2 * pad + 3 * size, pad + k * step), label, fill=(255, 255, 255),
                          font=self._font)  # fmt: skip

    def _scale_bar(self, image: np.ndarray) -> None:
        """A white bar of `scale_bar_metres` on the floor's scale, its length written above it,
        bottom left (top view only: the track camera's perspective has no single scale)."""

        box = self._bar_box
        if box is None:
            return
        left, top, right, bottom = box
        pad, length = BOX_PAD, self._bar_pixels
        with _text_box(image, box) as draw:
            y = bottom - top - pad - 2
            draw.rectangle([(pad, y - 1), (pad + length - 1, y + 1)], fill=(255, 255, 255))
            for x in (pad, pad + length - 1):  # end ticks
                draw.line([(x, y - 4), (x, y + 1)], fill=(255, 255, 255))
            draw.text((pad, pad), self._bar_label, fill=(255, 255, 255), font=self._font)

    def close(self) -> None:
        """Free the OpenGL context."""
        self._renderer.close()

    def __enter__(self) -> VideoRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow < 10.1 or no FreeType: the fixed bitmap font
        return ImageFont.load_default()


# --- videos --------------------------------------------------------------------------------------


def _ffmpeg_ready() -> None:
    import mediapy

    if shutil.which("ffmpeg") is None:
        try:
            import imageio_ffmpeg
        except ImportError:
            raise RenderError(
                "no ffmpeg on PATH and imageio-ffmpeg is not installed; pip install imageio-ffmpeg"
            ) from None
        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


def check_video_path(path: str | Path) -> Path:
    """``path`` as a Path after checking it as `twowheel_mj.utils.outputs.check_output_file` does, and
    its suffix (before any rendering).

    Raises:
      ValueError: suffix not .mp4/.gif, folder missing or not writable, a folder or a special
        file (names the path).
    """
    return outputs.check_output_file(path, what="video file", suffixes=VIDEO_SUFFIXES)


@dataclasses.dataclass(frozen=True)
class VideoInfo:
    """What `render_video` wrote.

    Attributes:
      path: the video file.
      frames: number of frames.
      fps: frames per second of the file.
      seconds: wall time of rendering and encoding (s).
    """

    path: Path
    frames: int
    fps: float
    seconds: float


def render_video(
    trajectory: Trajectory,
    path: str | Path,
    *,
    vehicle: Vehicle,
    program: Program | None = None,
    options: VideoOptions | None = None,
    progress: bool | Callable[[int, int, float], None] = False,
) -> VideoInfo:
    """Render ``trajectory`` to an mp4 (H.264) or gif file, chosen by ``path``'s suffix.

    The file appears only when complete: frames stream to ffmpeg writing a temporary file in the
    same folder, which is renamed to ``path`` at the end and deleted on any error or interrupt.

    Args:
      trajectory: the run.
      path: the video file, ``.mp4`` or ``.gif``.
      vehicle: the `twowheel_mj.physics.vehicle.Vehicle` it ran on.
      program: its program (planned-path guide, segment count); optional.
      options: `VideoOptions` (size, fps, time-lapse, camera, duration).
      progress: True prints a progress line to stderr about every 2 s; a callable gets
        (frames done, frames total, seconds elapsed) after each frame.

    Returns:
      A `VideoInfo`.

    Raises:
      ValueError: bad path or options (before rendering).
      RenderError: no OpenGL context, or ffmpeg failed.
    """
    import mediapy

    options = VideoOptions() if options is None else options
    target = check_video_path(path)
    times = options.frame_times(float(trajectory.t[-1]))
    report = _progress_printer(target.name) if progress is True else (progress or None)
    _ffmpeg_ready()
    codec = "gif" if target.suffix.lower() == ".gif" else "h264"
    started = time.perf_counter()
    with (
        outputs.writing(target, what="video file") as temporary,
        VideoRenderer(trajectory, vehicle, program=program, options=options) as renderer,
    ):
        shape = (options.height, options.width)
        try:
            with mediapy.VideoWriter(temporary, shape, codec=codec, fps=options.fps) as writer:
                for k, image in enumerate(renderer.frames(times)):
                    writer.add_image(image)
                    if report is not None:
                        report(k + 1, len(times), time.perf_counter() - started)
        except RuntimeError as error:  # mediapy's ffmpeg failures
            interrupt = _interrupt_behind(error)
            if interrupt is not None:  # ffmpeg died of the same Ctrl-C or SIGTERM
                raise interrupt from None
            detail = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
            raise RenderError(f"ffmpeg could not write {str(target)!r}: {detail}") from None
    return VideoInfo(target, len(times), float(options.fps), time.perf_counter() - started)


def _interrupt_behind(error: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C (or SIGTERM, as `twowheel_mj.utils.outputs.Terminated`) that ``error`` replaced.

    A signal sent to the process group stops ffmpeg too; mediapy's writer, closing, then raises
    a RuntimeError ("ffmpeg failed") over the KeyboardInterrupt it was unwinding from.
    """
    seen = error.__context__
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return seen
        seen = seen.__context__
    return None


def _progress_printer(name: str) -> Callable[[int, int, float], None]:
    last = [0.0]

    def report(done: int, total: int, elapsed: float) -> None:
        if done == total or elapsed - last[0] >= 2.0:
            last[0] = elapsed
            rate = done / elapsed if elapsed > 0 else 0.0
            left = (total - done) / rate if rate > 0 else 0.0
            print(
                f"  {name}: frame {done}/{total} ({100 * done // total}%), {elapsed:.0f} s, "
                f"~{left:.0f} s left",
                file=sys.stderr,
                flush=True,
            )

    return report


def read_video(path: str | Path) -> np.ndarray:
    """The frames of an mp4 this module wrote, as uint8 RGB, shape (frames, height, width, 3).

    ``mediapy.read_video`` cannot read them with the ffmpeg that imageio-ffmpeg bundles:
    mediapy 1.2.7 passes ``-vsync``, which ffmpeg 7 removed ("Unrecognized option 'vsync'").
    This reads through imageio-ffmpeg's own frame reader, with the same binary.

    Raises:
      ValueError: the file does not exist (names it).
    """
    import imageio_ffmpeg

    file = Path(path)
    if not file.is_file():
        raise ValueError(f"video file {str(file)!r} does not exist")
    reader = imageio_ffmpeg.read_frames(str(file), pix_fmt="rgb24")
    meta = next(reader)  # the first item is the metadata
    width, height = meta["size"]
    frames = [np.frombuffer(frame, dtype=np.uint8).reshape(height, width, 3) for frame in reader]
    return np.stack(frames) if frames else np.zeros((0, height, width, 3), dtype=np.uint8)


@contextlib.contextmanager
def _text_box(image: np.ndarray, box: tuple[int, int, int, int]):
    """A Pillow ``ImageDraw`` on ``image``'s pixel box (left, top, right, bottom), the scene
    darkened to `BOX_SHADE` behind it; written back into ``image`` when the block ends."""
    from PIL import Image, ImageDraw

    left, top, right, bottom = box
    region = image[top:bottom, left:right]
    region[...] = (region * BOX_SHADE).astype(np.uint8)
    patch = Image.fromarray(region)
    yield ImageDraw.Draw(patch)
    region[...] = np.asarray(patch)
