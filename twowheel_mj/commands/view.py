"""``twowheel-mj view``: run a program live in MuJoCo's interactive viewer, in real time.

The program's motion profile is sampled once per control period (at the period's middle) and
held for that period by the step API (`twowheel_mj.control.stepper.Stepper`), the way a user's own
controller would drive it; the viewer shows the physics as it runs, with P's trail. Needs a
display: without one it ends with one line and exit status 2 (use ``twowheel-mj path PROGRAM
--video FILE`` to film it offscreen instead).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator

from twowheel_mj.commands._common import (
    add_motion_options,
    add_vehicle_options,
    motion_options,
    vehicle_params,
)

TRAIL_EVERY = 5
"""Control periods between trail points (0.1 s at 20 ms): the viewer's user scene holds
``maxgeom`` geoms (100,000 in MuJoCo 4.1's viewer), 10,000 s of trail; past that the trail stops
growing."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "view", help="run a program live in the MuJoCo viewer (needs a display)"
    )
    parser.add_argument("program", help="a built-in (stadium, bowtie) or a program .json file")
    parser.add_argument(
        "--speed", type=float, default=1.0, help="playback speed (x real time, default 1)"
    )
    parser.add_argument(
        "--control-period", type=float, default=0.02, help="command period (s, default 0.02)"
    )
    add_vehicle_options(parser)
    add_motion_options(parser, transitions=True)
    parser.set_defaults(handler=run)


def has_display() -> bool:
    """False where no window can open: Linux (and BSD) without X11 or Wayland."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd")):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def drive(stepper, profile, *, stop: Callable[[], bool] = lambda: False) -> Iterator[int]:
    """Hold the ``profile``'s wheel speeds (sampled at each period's middle) period by period;
    yields the period index after each step, until the profile ends, a fault, or ``stop()``."""
    period = stepper.control_period
    periods = max(1, math.ceil(profile.duration / period - 1e-9))
    for k in range(periods):
        if stop() or stepper.fault is not None:
            return
        v_left, v_right = profile.speeds_at((k + 0.5) * period)
        stepper.step(float(v_left), float(v_right))
        yield k


def run(args: argparse.Namespace) -> int:
    from twowheel_mj.analytic.profiles import profile_program
    from twowheel_mj.analytic.programs import plan_for
    from twowheel_mj.control.stepper import Stepper
    from twowheel_mj.physics.sim import check_program
    from twowheel_mj.physics.vehicle import Vehicle
    from twowheel_mj.utils.inputs import finite_number

    speed = finite_number("--speed", args.speed, "x real time", minimum=0.0, strict=True)
    vehicle = Vehicle.build(vehicle_params(args))
    program, _ = plan_for(args.program, half_width=vehicle.geometry.half_width)
    check_program(program, vehicle)  # speeds beyond the servos: refused before any window
    motion = motion_options(args, vehicle, program)
    if not motion.pop("allow_saturation"):
        from twowheel_mj.physics.servo import check_holdable

        check_holdable(vehicle.params, program.segments)
    profile = profile_program(program, **motion)
    stepper = Stepper(vehicle=vehicle, control_period=args.control_period)
    if not has_display():  # every input checked first
        raise ValueError(
            "no display to open the viewer on (DISPLAY and WAYLAND_DISPLAY are unset); film the "
            f"program offscreen instead: twowheel-mj path {args.program} --video run.mp4"
        )
    stepper.reset(program.pose0, speeds=profile.initial_speeds)
    import mujoco
    import mujoco.viewer

    before = set(threading.enumerate())
    try:
        viewer = mujoco.viewer.launch_passive(
            vehicle.model, stepper.data, show_left_ui=False, show_right_ui=False
        )
    except Exception as error:  # GLFW raises several types; all mean "no window"
        raise ValueError(f"cannot open the MuJoCo viewer: {error}") from None
    half_width = vehicle.geometry.half_width
    with viewer.lock():  # follow the vehicle from behind and above, at its own scale
        viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        viewer.cam.trackbodyid = vehicle.index.chassis_body
        viewer.cam.distance = 8.0 * half_width
        viewer.cam.elevation = -35.0
        viewer.cam.azimuth = 225.0
    start = time.perf_counter()
    with viewer:
        for k in drive(stepper, profile, stop=lambda: not viewer.is_running()):
            if k % TRAIL_EVERY == 0:
                _trail_point(viewer.user_scn, stepper.data.qpos[:3], 0.03 * half_width, mujoco)
            viewer.sync()
            ahead = (k + 1) * stepper.control_period / speed - (time.perf_counter() - start)
            if ahead > 0:
                time.sleep(ahead)
    _wait_closed(set(threading.enumerate()) - before)
    if stepper.fault is not None:
        raise ValueError(f"the run stopped: {stepper.fault}")
    return 0


def _wait_closed(threads, timeout: float = 5.0) -> None:
    """Join the viewer's render ``threads`` (up to ``timeout`` s): a process that exits while
    that thread still tears its window down crashes in GLFW (seen with MuJoCo 4.1 on X11); the
    handle's ``is_running()`` turns False before the thread ends."""
    deadline = time.monotonic() + timeout
    for thread in threads:
        thread.join(max(0.0, deadline - time.monotonic()))


def _trail_point(scene, position, radius: float, mujoco) -> None:
    """Add a sphere of ``radius`` m on the floor under P to the viewer's user scene (while it
    has room)."""
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        mujoco.mjtGeom.mjGEOM_SPHERE,
        [radius, 0.0, 0.0],
        [float(position[0]), float(position[1]), radius],
        [1, 0, 0, 0, 1, 0, 0, 0, 1],
        [0.95, 0.45, 0.1, 0.9],  # orange: apart from the blue chassis and floor
    )
    scene.ngeom += 1
