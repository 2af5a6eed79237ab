"""``docs/gallery.md``: every figure of `twowheel-mj paper` and a frame of each video, browsable
without running anything.

`write_gallery` reads a paper job's output folder (its PNGs, its videos and the captions in its
``report.md``) and writes a copy of each figure scaled to `GALLERY_WIDTH` pixels, a still of each
video (the frame at `FRAME_AT` of its length, read from the video file the job wrote, so the
gallery shows what the videos show) and the page listing them. ``scripts/make_gallery.py`` runs
the job and this in one command.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np

from twowheel_mj.utils.outputs import atomic_write

__all__ = ["FRAME_AT", "GALLERY_WIDTH", "captions_of", "video_frame", "write_gallery"]

GALLERY_WIDTH = 1600
"""Width (px) of the gallery's figure copies: legible on a screen, a seventh of the 300 dpi
originals' bytes, so the repository stays small."""

FRAME_AT = 0.6
"""Where in a video its gallery still is taken (fraction of its frames): past the middle, so
the trails show most of the path."""


def captions_of(report: str) -> dict[str, str]:
    """Figure file name -> caption, from a ``report.md`` written by `twowheel_mj.paper.report`
    (its '### name' headings, each followed by the image and the caption)."""
    found = {}
    for name, body in re.findall(r"^### (\S+\.png)\n\n(.*?)(?=^### |^## |\Z)", report, re.M | re.S):
        paragraphs = [p.strip() for p in body.split("\n\n") if p.strip()]
        text = [p for p in paragraphs if not p.startswith("![")]
        found[name] = text[0] if text else ""
    return found


def video_frame(path: str | Path, at: float = FRAME_AT) -> np.ndarray:
    """The frame at fraction ``at`` of video ``path`` (mp4 or gif), uint8 RGB (H, W, 3).

    Raises:
      ValueError: the file does not exist or holds no frame.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"video file {str(path)!r} does not exist")
    if path.suffix == ".gif":
        from PIL import Image

        with Image.open(path) as image:
            image.seek(int(at * (image.n_frames - 1)))
            return np.asarray(image.convert("RGB"))
    from twowheel_mj.render.video import video_frames

    meta, frames = video_frames(path)
    count = max(1, int(round(meta.get("duration", 0) * meta.get("fps", 0))))
    target = int(at * (count - 1))
    frame = None
    try:
        for k, each in enumerate(frames):  # the last if the file holds fewer than it says
            frame = each
            if k >= target:
                break
    finally:
        frames.close()
    if frame is None:
        raise ValueError(f"video file {str(path)!r} holds no frame")
    return frame


def _png(image) -> bytes:
    buffer = io.BytesIO()
    image.save(buffer, format="png", optimize=True)
    return buffer.getvalue()


def write_gallery(
    results: str | Path, docs: str | Path, *, folder: str = "figures/gallery"
) -> Path:
    """Write ``docs/gallery.md`` and the images under ``docs/<folder>/`` from a paper job's
    output folder ``results``.

    Returns:
      The path of ``gallery.md``.

    Raises:
      ValueError: ``results`` holds no ``report.md`` or no figure.
    """
    from PIL import Image

    from twowheel_mj.render.video import VIDEO_SUFFIXES

    results, docs = Path(results), Path(docs)
    report = results / "report.md"
    if not report.is_file():
        raise ValueError(f"results folder {str(results)!r} holds no report.md")
    captions = captions_of(report.read_text())
    figures = sorted(p for p in results.glob("fig*.png"))
    if not figures:
        raise ValueError(f"results folder {str(results)!r} holds no figure")
    target = docs / folder
    target.mkdir(parents=True, exist_ok=True)
    for old in target.glob("*.png"):  # a figure the job no longer makes leaves the gallery
        old.unlink()
    lines = [
        "# Gallery: the paper job's figures and videos",
        "",
        "Every figure `twowheel-mj paper` writes, and a frame of each video it renders, as the "
        "job wrote them (figures scaled to "
        f"{GALLERY_WIDTH} px wide; the job's own PNGs are 300 dpi, with an SVG beside each). "
        "Regenerate with `python scripts/make_gallery.py` (runs the paper job, about a "
        "minute, then rewrites this page and `docs/figures/gallery/`).",
        "",
        "## Figures",
        "",
    ]
    for path in figures:
        with Image.open(path) as image:
            image = image.convert("RGB")
            if image.width > GALLERY_WIDTH:
                height = round(image.height * GALLERY_WIDTH / image.width)
                image = image.resize((GALLERY_WIDTH, height), Image.Resampling.LANCZOS)
            atomic_write(target / path.name, _png(image))
        lines += [f"### {path.stem}", "", f"![{path.stem}]({folder}/{path.name})", ""]
        if captions.get(path.name):
            lines += [captions[path.name], ""]
    videos = sorted(p for p in results.iterdir() if p.suffix in VIDEO_SUFFIXES)
    lines += ["## Videos", ""]
    if not videos:
        lines += ["The job that made this gallery rendered no video (`--no-video`).", ""]
    for path in videos:
        still = f"{path.stem}_frame.png"
        atomic_write(target / still, _png(Image.fromarray(video_frame(path))))
        lines += [
            f"### {path.name}",
            "",
            f"![a frame of {path.name}]({folder}/{still})",
            "",
            f"The frame at {100 * FRAME_AT:.0f}% of `{path.name}`, read from the file the job "
            "wrote.",
            "",
        ]
    page = docs / "gallery.md"
    atomic_write(page, "\n".join(lines).encode())
    return page
