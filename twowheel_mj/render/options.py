"""How a run becomes a video: `VideoOptions` (frame size, frame rate, time-lapse, camera, extras).

The options are checked when they are made, before any rendering; `VideoOptions.frame_times` says
which simulated times become frames. `twowheel_mj.render.renderer` draws the frames and
`twowheel_mj.render.video` writes them to a file. The command-line options that describe a video
are in `twowheel_mj.commands._video`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twowheel_mj.utils import inputs

__all__ = ["CAMERAS", "VideoOptions"]

CAMERAS = ("track", "top", "chase")
"""Views of a run: ``track`` and ``top`` are the cameras of ``models/scene.xml`` (``track``
follows the vehicle from 12 m; ``top`` looks straight down, moved over each run high enough to
frame its whole extent, `twowheel_mj.render.renderer.VideoRenderer.top_position`); ``chase`` is a
perspective view close to the vehicle, low enough to see the chassis, both wheels and the caster
under the plate (`twowheel_mj.render.renderer.chase_camera`)."""

MIN_FPS, MAX_FPS = 1.0, 240.0
"""Frame rates accepted for videos (frames/s)."""

MIN_SPEED, MAX_SPEED = 1e-3, 1e4
"""Playback speeds accepted (x real time): from 1000x slow motion to a 10^4 time-lapse."""


@dataclasses.dataclass(frozen=True)
class VideoOptions:
    """How a run becomes a video.

    The defaults render a 60 s run as 300 frames in about 25 s on a 2-core CPU with Mesa
    llvmpipe (measured: ``twowheel-mj path bowtie --video b.mp4``, a 72 s run, 362 frames: the
    whole command 27.5 s wall, at load 0.8; the render alone 28.7 s in a second run).

    Attributes:
      width: frame width (px), even, at most the framebuffer's 1920 (models/scene.xml).
      height: frame height (px), even, at most 1080.
      fps: video frames per second.
      speed: playback speed, simulated seconds per video second (4: a 4x time-lapse).
      camera: 'track' (follows the vehicle), 'top' (looks straight down on the whole run,
        framed to its extent, with a scale bar in metres) or 'chase' (close perspective view of
        the vehicle: chassis, wheels, caster).
      beside: a second view drawn to the right of ``camera``'s (one of `CAMERAS`), each half the
        frame's width; None: one view.
      duration: simulated seconds to render from t = 0 (s); None renders the whole run.
      trails: draw the trails and the planned path.
      overlay: draw the text box (time, segment, motion type, V_L, V_R), the legend of the
        trails and segment colours (with ``trails``) and, on the top view, the scale bar.
      ghost: draw the closed form beside the physics: a translucent vehicle at the reference
        pose of the commands sent (`Trajectory.reference`), when the run has one.
      reflection: draw the floor's faint mirror image (its material's 0.1 reflectance in
        ``models/scene.xml``). Off by default: MuJoCo draws the scene a second time, mirrored,
        for a reflective floor; on a CPU (Mesa llvmpipe) a two-view 960x360 frame costs 0.59x
        the CPU without it, and differs only where the reflection was: 45.3 dB from the frame
        with it, 1.0% of pixels (the mirror images of the wheels and trails) off by more than 8
        levels (``python benchmarks/frame_settings.py``, load 0.9).
    """

    width: int = 640
    height: int = 360
    fps: float = 20.0
    speed: float = 4.0
    camera: str = "track"
    duration: float | None = None
    trails: bool = True
    overlay: bool = True
    beside: str | None = None
    ghost: bool = True
    reflection: bool = False

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = inputs.integer(name, getattr(self, name), "px", minimum=16)
            inputs.require(value % 2 == 0, name, value, "an even number of pixels")
        if self.beside is not None:
            inputs.choice("beside", self.beside, CAMERAS)
            # each view is half the frame, and H.264 wants even sizes
            inputs.require(self.width % 4 == 0, "width", self.width, "a multiple of 4 with beside")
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

    @property
    def views(self) -> tuple[str, ...]:
        """The cameras of a frame, left to right."""
        return (self.camera,) if self.beside is None else (self.camera, self.beside)

    def view_size(self) -> tuple[int, int]:
        """Width and height of one view (px): the frame, or half its width with ``beside``."""
        return (self.width // len(self.views), self.height)
