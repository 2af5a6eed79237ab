"""Video files of a run: `render_video` writes the renderer's frames to an mp4 or gif, `read_video`.

Videos are written with mediapy (ffmpeg from ``imageio-ffmpeg`` when none is on PATH) to a
temporary name in the target folder, renamed when complete: an interrupted render leaves no file.
The frames are `twowheel_mj.render.renderer.VideoRenderer`'s, drawn as `VideoOptions` say
(`twowheel_mj.render.options`); importing this module chooses the OpenGL backend as the
renderer's does.
"""

from __future__ import annotations

import contextlib
import dataclasses
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Generator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from twowheel_mj.render.options import VideoOptions
from twowheel_mj.render.renderer import RenderError, VideoRenderer
from twowheel_mj.utils import outputs

if TYPE_CHECKING:
    from twowheel_mj.analytic.segments import Program
    from twowheel_mj.physics.trajectory import Trajectory
    from twowheel_mj.physics.vehicle import Vehicle

__all__ = ["H264_CRF", "H264_PRESET", "VIDEO_SUFFIXES", "VideoInfo", "check_video_path",
           "read_video", "render_video", "video_frames"]  # fmt: skip

VIDEO_SUFFIXES = (".mp4", ".gif")

H264_PRESET, H264_CRF = "ultrafast", 18
"""libx264's settings for mp4: the fastest preset at constant quality 18. Measured on 40 frames
of the paper job's bow-tie video (960x360, two views; ``python benchmarks/render_speed.py``,
load average 10-15): a PSNR of 35.83 dB against the rendered frames, as good as mediapy's
default up to 640x480 (preset medium, qp 20: 35.77 dB; above 640x480 it picks qp 28, 34.16 dB),
in a tenth of the encoding time (9.8 against 110 ms a frame), for files 2.2x larger. What
limits the PSNR is yuv420p's halved colour resolution on the thin trails, not the preset."""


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
    """``path`` as a Path after checking it as `twowheel_mj.utils.outputs.check_output_file` does,
    and its suffix (before any rendering).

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
      progress: True prints a progress line to stderr about every 2 s when stderr is a
        terminal (nothing otherwise); a callable gets (frames done, frames total, seconds
        elapsed) after each frame.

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
    quality = {} if codec == "gif" else {"crf": H264_CRF, "ffmpeg_args": ["-preset", H264_PRESET]}
    started = time.perf_counter()
    with (
        outputs.writing(target, what="video file") as temporary,
        VideoRenderer(trajectory, vehicle, program=program, options=options) as renderer,
    ):
        shape = (options.height, options.width)
        writer = mediapy.VideoWriter(temporary, shape, codec=codec, fps=options.fps, **quality)
        try:
            with _signals_held():  # ffmpeg started and the writer knowing it, or neither
                writer.__enter__()
            try:
                for k, image in enumerate(renderer.frames(times)):
                    writer.add_image(image)
                    if report is not None:
                        report(k + 1, len(times), time.perf_counter() - started)
            finally:
                writer.close()  # as ``with writer`` would: ffmpeg finishes (or fails) first
        except RuntimeError as error:  # mediapy's ffmpeg failures
            interrupt = _interrupt_behind(error)
            if interrupt is not None:  # ffmpeg died of the same Ctrl-C or SIGTERM
                raise interrupt from None
            detail = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
            raise RenderError(f"ffmpeg could not write {str(target)!r}: {detail}") from None
        except BaseException:  # a Ctrl-C or SIGTERM: no ffmpeg may outlive the temporary
            _stop_ffmpeg(writer)
            raise
    return VideoInfo(target, len(times), float(options.fps), time.perf_counter() - started)


@contextlib.contextmanager
def _signals_held():
    """Ctrl-C and SIGTERM held back while the block runs, then delivered (in the main thread;
    elsewhere no signal lands): mediapy's writer starts ffmpeg in ``__enter__``, which cleans
    up after an ``Exception`` only, so a signal landing there left an ffmpeg nobody knew of,
    which wrote the temporary again after it was deleted, once this process's exit closed its
    input (a ``.part.mp4`` left by a SIGTERM, one CI run in five)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {number: signal.signal(number, lambda n, frame: caught.append(n)) for number in held}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if caught:
            signal.raise_signal(caught[0])  # to the handler it was sent to


def _stop_ffmpeg(writer) -> None:
    """Kill and reap the ffmpeg ``writer`` (a ``mediapy.VideoWriter``) started but did not
    close (a signal that landed while ``close`` waited for it): left alone, it would write the
    temporary again after it was deleted."""
    process = getattr(writer, "_proc", None) or getattr(writer, "_popen", None)
    if process is not None and hasattr(process, "poll") and process.poll() is None:
        process.kill()
        process.wait()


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
    isatty = getattr(sys.stderr, "isatty", None)
    terminal = callable(isatty) and bool(isatty())

    def report(done: int, total: int, elapsed: float) -> None:
        if terminal and (done == total or elapsed - last[0] >= 2.0):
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
    meta, reader = video_frames(path)
    width, height = meta["size"]
    frames = list(reader)
    return np.stack(frames) if frames else np.zeros((0, height, width, 3), dtype=np.uint8)


def video_frames(path: str | Path) -> tuple[dict, Generator[np.ndarray, None, None]]:
    """`read_video` one frame at a time: the mp4's metadata (imageio-ffmpeg's: ``size``,
    ``fps``, ``duration``...) and a generator of its frames, uint8 RGB (height, width, 3);
    closing the generator stops ffmpeg.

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

    def frames() -> Generator[np.ndarray, None, None]:
        try:
            for frame in reader:
                yield np.frombuffer(frame, dtype=np.uint8).reshape(height, width, 3)
        finally:
            reader.close()

    return meta, frames()
