"""The scene's render settings against frame cost and frame difference: shadow map, reflection.

Renders frames of the paper job's bow-tie video (two views, 960 x 360, `PATH_VIDEO`) under each
setting and prints its CPU time per frame (llvmpipe's threads included: ``process_time``) and the
PSNR of its frames against a reference, with the share of pixels that differ by more than 8
levels:

- the directional light's shadow map at 4096 (MuJoCo's default), 2048 and 1024 pixels a side
  (``models/scene.xml`` quality), each with the floor's reflection, against 4096. On llvmpipe
  (software GL) the shadow pass's cost is fixed per frame whatever the viewport, so the map's
  size matters most for small frames;
- the floor's reflection off (`VideoOptions.reflection`, the videos' default), at the scene's
  1024 px map, against the same map with the reflection: MuJoCo draws a reflective plane's
  scene a second time, mirrored, to fill the reflection.

Usage::

    python benchmarks/frame_settings.py [--frames 6] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from twowheel_mj.analytic.programs import bowtie
from twowheel_mj.paper.experiments import PATH_VIDEO
from twowheel_mj.physics.sim import simulate
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.render.video import VideoRenderer

# (name, shadow map px, reflection, the setting its frames are compared with)
SETTINGS = (
    ("shadow 4096, reflection", 4096, True, None),
    ("shadow 2048, reflection", 2048, True, "shadow 4096, reflection"),
    ("shadow 1024, reflection", 1024, True, "shadow 4096, reflection"),
    ("shadow 1024, no reflection", 1024, False, "shadow 1024, reflection"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    vehicle = Vehicle.build()
    program = bowtie(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle)
    times = np.linspace(1.0, float(trajectory.t[-1]) - 1.0, args.frames)
    frames: dict[str, np.ndarray] = {}
    cpu: dict[str, list[float]] = {name: [] for name, *_ in SETTINGS}
    for _ in range(args.repeats):  # settings alternate, so a background burst favours none
        for name, size, reflection, _against in SETTINGS:
            vehicle.model.vis.quality.shadowsize = size
            options = dataclasses.replace(PATH_VIDEO, reflection=reflection)
            with VideoRenderer(trajectory, vehicle, program=program, options=options) as r:
                r.frame(float(times[0]))  # the renderer's first frame: context set-up
                start = time.process_time()
                frames[name] = np.array([r.frame(float(t)) for t in times])
                cpu[name].append((time.process_time() - start) / len(times))
    load = os.getloadavg()[0]
    print(f"bow-tie frames, {PATH_VIDEO.width}x{PATH_VIDEO.height} (top + chase), {args.frames} "
          f"frames, median of {args.repeats}; load average {load:.2f}")  # fmt: skip
    print()
    print("| setting | CPU ms per frame | / compared | compared with | PSNR (dB) | "
          "pixels off by > 8 |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for name, _size, _reflection, against in SETTINGS:
        ms = statistics.median(cpu[name])
        if against is None:
            print(f"| {name} | {ms * 1e3:.0f} | 1.00 | - | - | - |")
            continue
        diff = frames[name].astype(float) - frames[against]
        mse = float((diff**2).mean())
        psnr = "identical" if mse == 0 else f"{10 * np.log10(255**2 / mse):.1f}"
        off = float((np.abs(diff).max(axis=-1) > 8).mean())
        ratio = ms / statistics.median(cpu[against])
        print(f"| {name} | {ms * 1e3:.0f} | {ratio:.2f} | {against} | {psnr} | {off:.3%} |")


if __name__ == "__main__":
    main()
