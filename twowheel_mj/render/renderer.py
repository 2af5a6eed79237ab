"""Frames of a recorded run: the MuJoCo scene posed from its `Trajectory`, trails and overlay on it.

A frame is the MuJoCo scene (``models/scene.xml``) posed from one trajectory sample, plus user
geoms drawn into the ``MjvScene``: the trails of P (solid), the right wheel (dash-dot) and the
left wheel (dashed), coloured per segment as in the paper's Figs 16 and 18; the planned kinematic
path of P as white dots (their geometry: `twowheel_mj.render.trails`); the ball caster (its
geom is in the hidden collision group 3); the closed form's "ghost", a translucent copy of the
vehicle at the reference pose of the commands sent (`Trajectory.reference`). A text box (time,
segment, motion type, commanded V_L and V_R, the ghost's distance), a legend of the trails and the
segment colours and, on the top view, a scale bar in metres are drawn into the pixels
(`twowheel_mj.render.overlay`). The ``top`` camera is moved over each run, high enough to frame
all of it; the ``chase`` view follows the vehicle close and low (`chase_camera`). A frame may hold
two views side by side (`VideoOptions.beside`), drawn by the same ``mujoco.Renderer``.
`twowheel_mj.render.video` writes the frames to a file.

OpenGL backend: importing this module calls `twowheel_mj.render.gl.select_gl_backend`
(``MUJOCO_GL=egl`` before mujoco's first import unless the user chose one), and `open_renderer`
calls `twowheel_mj.render.gl.headless_default_context` (EGL instead of a GLFW context no display
can hold); `twowheel_mj.render.gl` says which MuJoCo behaviour each works around. ``mujoco``
itself is imported lazily, so importing this module costs nothing at CLI start.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from twowheel_mj.analytic.motion import MotionType, classify_array
from twowheel_mj.physics.trajectory import Trajectory
from twowheel_mj.render.gl import gl_backend, headless_default_context, select_gl_backend
from twowheel_mj.render.options import VideoOptions
from twowheel_mj.render.overlay import Overlay
from twowheel_mj.render.trails import TRAIL_HEIGHT, Lines, plan_guide, run_trails
from twowheel_mj.utils import inputs

if TYPE_CHECKING:
    import mujoco

    from twowheel_mj.analytic.segments import Program
    from twowheel_mj.physics.vehicle import Vehicle

__all__ = ["GHOST_RGBA", "RenderError", "VideoRenderer", "chase_camera", "check_frame_size",
           "open_renderer"]  # fmt: skip

FRAME_MARGIN = 0.08
"""The `top` camera leaves this fraction of the program's extent free on each side."""

PLAN_SAMPLE = 0.05
"""Sample interval of the planned path (s) for the guide and the top view's framing."""

GHOST_RGBA = (1.0, 1.0, 1.0, 0.18)
"""The closed form's vehicle: white, 82% see-through, so the physics shows through it where the
two coincide (at 0.3 the vehicle's own colours were washed out)."""

GHOST_SCALE = 1.03
"""The ghost's parts are this much larger than the vehicle's: where the two coincide (most of a
run, to millimetres) it is a frosted shell around the vehicle instead of surfaces that fight
for the same depth."""

CHASE_DISTANCE = 4.0
"""The chase view's distance from the vehicle's centre of mass, in half track widths L (m / m)."""

CHASE_ELEVATION = -12.0
"""The chase view's elevation (deg below the horizon): low enough to see the caster under the
chassis plate (from -20 deg the plate's edge hides it), high enough to see the trails behind."""

CHASE_AZIMUTH = 60.0
"""The chase view's fixed azimuth (deg, MuJoCo's convention: the view direction, CCW from +x):
it follows the vehicle's position, not its heading, so the floor does not spin in self-spins."""

_GHOST_PARTS = 4  # chassis plate, two wheels, caster
_TRAIL_SLOTS = 3
"""Scene slots of the trails' moving pieces (P, left wheel, right wheel), one each."""

_DYNAMIC_SLOTS = 1 + _TRAIL_SLOTS + _GHOST_PARTS  # rewritten every frame: caster, trails, ghost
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


def chase_camera(model: mujoco.MjModel, body: int, half_width: float):
    """The ``chase`` view: a ``mujoco.MjvCamera`` tracking ``body`` from `CHASE_DISTANCE` L away,
    at `CHASE_ELEVATION` and `CHASE_AZIMUTH`."""
    import mujoco

    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = body
    camera.distance = CHASE_DISTANCE * half_width
    camera.elevation = CHASE_ELEVATION
    camera.azimuth = CHASE_AZIMUTH
    return camera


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
        self._trails = run_trails(trajectory) if options.trails else []
        lines = Lines.concat(self._trails)
        self._lines = lines.take(np.argsort(lines.t_end, kind="stable"))
        self._guide = plan_guide(self._plan) if (options.trails and program is not None) else None
        n_static = 0 if self._guide is None else len(self._guide.start)
        self._n_static = n_static
        max_geom = model.ngeom + 16 + _DYNAMIC_SLOTS + n_static + len(self._lines.start)
        view_width, view_height = options.view_size()
        self._renderer = open_renderer(model, view_width, view_height, max_geom=max_geom)
        scene = self._renderer.scene
        # The floor's mirror pass (VideoOptions.reflection); the flag is the scene's, read by
        # mjr_render at every frame, so setting it once holds for the renderer's life.
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = bool(options.reflection)
        self._geoms = scene.geoms  # views into the scene's geom buffer, fetched once
        self._views = [self._view(name) for name in options.views]
        self._camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "top")
        self.top_position: np.ndarray | None = None
        """Where the `top` camera is put (m): over the middle of the run, high enough that the
        whole run fits the frame (None for the other cameras)."""
        self.metres_per_pixel: float | None = None
        """Size of a pixel on the floor (m): the top view looks straight down, so it is the
        same over the whole frame (None for the perspective `track` camera)."""
        self._base = -1  # ngeom that mjv_updateScene produced when the trails were written
        self._caster = vehicle.index.caster_geom
        self._ghost = (
            None
            if not options.ghost or trajectory.reference is None
            else self._ghost_parts(vehicle)
        )
        wheel_radius = trajectory.wheel_radius
        self._speeds = trajectory.ctrl * wheel_radius  # commanded (V_L, V_R), m/s
        self._types = classify_array(self._speeds[:, 0], self._speeds[:, 1])
        self._n_segments = (
            len(program.segments) if program is not None else int(trajectory.segment.max()) + 1
        )
        if "top" in options.views:
            fovy = math.radians(float(model.cam_fovy[self._camera]))
            self.top_position, metres_per_pixel = self._frame_extent(fovy)
            # the scale bar is drawn bottom left: only true when the top view is on the left
            self.metres_per_pixel = metres_per_pixel if options.camera == "top" else None
        self.overlay = Overlay(
            options.width,
            options.height,
            self.metres_per_pixel,
            text=options.overlay,
            segments=self._n_segments,
            ghost=self._ghost is not None,
            legend_top=options.views[-1] == "chase",  # the chase view's sky, not the vehicle
        )
        """The text box, legend and scale bar drawn over the frames (their boxes, in pixels)."""

    def _view(self, name: str):
        """What ``update_scene`` gets for view ``name``: a model camera's id or an MjvCamera."""
        import mujoco

        if name == "chase":
            return chase_camera(self._model, self.vehicle.index.chassis_body,
                                self.trajectory.half_width)  # fmt: skip
        camera = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_CAMERA, name)
        if camera < 0:
            raise ValueError(f"camera {name!r} is not in the model")
        return camera

    def _ghost_parts(self, vehicle: Vehicle) -> list[tuple[int, int]]:
        """(geom id, mjtGeom type) of what the ghost draws: the chassis plate and the wheels
        (the model's visual geoms, group 2, on the vehicle's bodies) and the caster."""
        model = self._model
        visual = [
            g for g in range(model.ngeom) if model.geom_group[g] == 2 and model.geom_bodyid[g] > 0
        ][: _GHOST_PARTS - 1]
        return [(g, int(model.geom_type[g])) for g in (*visual, vehicle.index.caster_geom)]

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
        width, height = self.options.view_size()
        metres_per_pixel = float(max(span[0] / width, span[1] / height))
        # Pinhole: the floor's visible height is 2 h tan(fovy / 2) at height h over it.
        above = metres_per_pixel * height / (2.0 * math.tan(fovy / 2)) + TRAIL_HEIGHT
        middle = 0.5 * (low + high)
        return np.array([middle[0], middle[1], above]), metres_per_pixel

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
        ghost, the guide, then the finished trail pieces in the order they were completed.
        With two views, both are drawn by the same renderer, one after the other.
        """
        i = self.sample_index(t)
        self._pose(i)
        images = [self._render_view(view, i) for view in self._views]
        image = images[0] if len(images) == 1 else np.concatenate(images, axis=1)
        if self.overlay.font is not None:
            self.overlay.draw(image, self.overlay_lines(i), legend=self.options.trails)
        return image

    def _render_view(self, view, i: int) -> np.ndarray:
        import mujoco

        renderer = self._renderer
        renderer.update_scene(self._data, camera=view)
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
        for k in range(_TRAIL_SLOTS):  # the piece each trail is drawing now
            slot = base + 1 + k
            trail = self._trails[k] if k < len(self._trails) else Lines.concat([])
            j = int(np.searchsorted(trail.t_end, t_now, side="right"))
            if j < len(trail.t_end) and trail.t_start[j] < t_now:
                frac = (t_now - trail.t_start[j]) / (trail.t_end[j] - trail.t_start[j])
                end = trail.start[j] + frac * (trail.end[j] - trail.start[j])
                self._line(slot, trail.start[j], end, trail.rgba[j], trail.width[j])
            else:
                self._line(slot, _ZERO3, _ZERO3, _INVISIBLE, 1.0)
        self._draw_ghost(base + 1 + _TRAIL_SLOTS, i)
        shown = int(np.searchsorted(self._lines.t_end, t_now, side="right"))
        scene.ngeom = base + _DYNAMIC_SLOTS + self._n_static + shown
        return renderer.render()

    def _draw_ghost(self, slot: int, i: int) -> None:
        """The ghost's parts at sample ``i``'s reference pose (invisible without a ghost): each
        part's pose relative to the chassis, as the physics has it now, moved onto the
        reference pose of P (x_ref, y_ref, theta_ref) on flat ground."""
        import mujoco

        geoms = self._geoms
        if self._ghost is None:
            for k in range(_GHOST_PARTS):
                mujoco.mjv_initGeom(geoms[slot + k], mujoco.mjtGeom.mjGEOM_SPHERE, _ZERO3,
                                    _ZERO3, _EYE9, _INVISIBLE)  # fmt: skip
            return
        data, body = self._data, self.vehicle.index.chassis_body
        origin, frame = data.xpos[body], data.xmat[body].reshape(3, 3)
        x, y, theta = self.trajectory.reference[i]
        c, s = math.cos(theta), math.sin(theta)
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        place = np.array([x, y, self.trajectory.wheel_radius])
        rgba = np.float32(GHOST_RGBA)
        for k, (geom, kind) in enumerate(self._ghost):
            local = frame.T @ (data.geom_xpos[geom] - origin)
            orient = turn @ (frame.T @ data.geom_xmat[geom].reshape(3, 3))
            size = GHOST_SCALE * self._model.geom_size[geom]
            mujoco.mjv_initGeom(geoms[slot + k], kind, size, place + turn @ local,
                                orient.ravel(), rgba)  # fmt: skip
            geoms[slot + k].category = mujoco.mjtCatBit.mjCAT_DECOR

    def frames(self, times: np.ndarray | None = None) -> Iterator[np.ndarray]:
        """Frames at ``times`` (s; default: the options' frame times over the whole run)."""
        times = self.options.frame_times(float(self.trajectory.t[-1])) if times is None else times
        for t in times:
            yield self.frame(float(t))

    def overlay_lines(self, i: int) -> list[str]:
        """The text box of sample ``i``: time, segment and its `MotionType`, commanded V_L, V_R,
        and (with a ghost) P's distance from the closed form's P."""
        tr = self.trajectory
        v_left, v_right = self._speeds[i]
        segment = int(tr.segment[i])
        motion = MotionType(int(self._types[i]))
        speed = self.options.speed
        lines = [
            f"t = {tr.t[i]:6.2f} s" + (f"   ({speed:g}x)" if speed != 1 else ""),
            f"segment {segment + 1}/{self._n_segments}: {motion}",
            f"V_L = {v_left:+.2f} m/s   V_R = {v_right:+.2f} m/s",
        ]
        if self._ghost is not None:
            gap = math.dist(tr.pose[i, :2], tr.reference[i, :2])
            lines.append(f"P from the closed form: {_length(gap)}")
        return lines

    def frame_size(self) -> tuple[int, int]:
        return (self.options.width, self.options.height)

    def close(self) -> None:
        """Free the OpenGL context."""
        self._renderer.close()

    def __enter__(self) -> VideoRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _length(metres: float) -> str:
    """A distance with a unit that keeps 3 significant figures readable: mm below 1 m."""
    return f"{1000 * metres:.1f} mm" if metres < 1.0 else f"{metres:.2f} m"
