"""The shadow map's size against frame cost and frame difference (`models/scene.xml` quality).

Renders frames of the paper job's bow-tie video (two views, 960 x 360, `PATH_VIDEO`) with the
directional light's shadow map at 4096 (MuJoCo's default), 2048 and 1024 pixels a side, and
prints each size's CPU time per frame (llvmpipe's threads included: ``process_time``) and the
PSNR of its frames against the 4096 ones, with the share of pixels that differ by more than 8
levels (shadow edges). On llvmpipe (software GL) the shadow pass's cost is fixed per frame,
whatever the viewport, so the map's size matters most for small frames.

Usage::

    python benchmarks/shadow_size.py [--frames 6] [--repeats 3]
"""

from __future__ import annotations

import argparse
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

SIZES = (4096, 2048, 1024)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    vehicle = Vehicle.build()
    program = bowtie(half_width=vehicle.geometry.half_width)
    trajectory = simulate(program, vehicle=vehicle)
    times = np.linspace(1.0, float(trajectory.t[-1]) - 1.0, args.frames)
    frames: dict[int, np.ndarray] = {}
    cpu: dict[int, list[float]] = {size: [] for size in SIZES}
    for _ in range(args.repeats):  # sizes alternate, so a background burst favours none
        for size in SIZES:
            vehicle.model.vis.quality.shadowsize = size
            with VideoRenderer(trajectory, vehicle, program=program, options=PATH_VIDEO) as r:
                r.frame(float(times[0]))  # the renderer's first frame: context set-up
                start = time.process_time()
                frames[size] = np.array([r.frame(float(t)) for t in times])
                cpu[size].append((time.process_time() - start) / len(times))
    load = os.getloadavg()[0]
    print(f"bow-tie frames, {PATH_VIDEO.width}x{PATH_VIDEO.height} (top + chase), {args.frames} "
          f"frames, median of {args.repeats}; load average {load:.2f}")  # fmt: skip
    print()
    print("| shadowsize | CPU ms per frame | / 4096 | PSNR vs 4096 (dB) | pixels off by > 8 |")
    print("|---|---|---|---|---|")
    base = statistics.median(cpu[SIZES[0]])
    for size in SIZES:
        ms = statistics.median(cpu[size])
        diff = frames[size].astype(float) - frames[SIZES[0]]
        mse = float((diff**2).mean())
        psnr = "identical" if mse == 0 else f"{10 * np.log10(255**2 / mse):.1f}"
        off = float((np.abs(diff).max(axis=-1) > 8).mean())
        print(f"| {size} | {ms * 1e3:.0f} | {ms / base:.2f} | {psnr} | {off:.3%} |")


if __name__ == "__main__":
    main()
