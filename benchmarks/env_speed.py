"""Step overhead of the control API and the Gymnasium environment, as ratios to the bare core.

Run:  python benchmarks/env_speed.py [--periods 2000] [--repeats 7]

All at a 20 ms control period (10 physics steps of 2 ms) on the paper vehicle, interleaved in
one process, min over the repeats of the time per control period:

- core: the stepping core's own loop (`twowheel_mj.physics.loop.run`) driving a `Schedule` whose
  command changes every period, recording every period: what `simulate` pays for the same
  commands (settling excluded);
- bare mj_step: ``mj_step(model, data, nstep=10)`` alone, no servo model, recording or checks;
- stepper: `twowheel_mj.control.stepper.Stepper.step` (commands checked, sample and fault check
  every period, an `Observation` built);
- env: `twowheel_mj.control.env.TrackEnv.step` (the above plus the reference, observation vector,
  reward), and through ``gymnasium.make`` (its order-enforcing and checking wrappers).

The machine is noisy: only the ratios measured side by side mean anything, and the times are
this process's CPU time (``time.process_time``), which other processes on a shared machine
disturb less than the wall clock (MuJoCo steps on this thread).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from twowheel_mj.control.stepper import Stepper
from twowheel_mj.physics.engines import SingleEngine
from twowheel_mj.physics.loop import run
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.vehicle import Vehicle

STEPS_PER_PERIOD = 10


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    import gymnasium

    from twowheel_mj.control import env as track

    n = args.periods
    vehicle = Vehicle.build(VehicleParams.paper())
    radius = vehicle.geometry.wheel_radius
    rng = np.random.default_rng(0)
    speeds = rng.uniform(0.8, 1.2, size=(n, 2))  # m/s, a gentle wander: no fault, no reset

    def core() -> None:
        engine = SingleEngine(vehicle)
        engine.settle((0.0, 0.0, 0.0))
        schedule = Schedule(np.arange(n + 1) * STEPS_PER_PERIOD, speeds / radius, np.zeros(n, int))
        start = time.process_time()
        run(engine, schedule, record_every=STEPS_PER_PERIOD)
        return time.process_time() - start

    def bare() -> None:
        data = mujoco.MjData(vehicle.model)
        start = time.process_time()
        for _ in range(n):
            mujoco.mj_step(vehicle.model, data, nstep=STEPS_PER_PERIOD)
        return time.process_time() - start

    def stepper() -> None:
        s = Stepper(vehicle=vehicle, control_period=0.02)
        s.reset()
        rows = [(float(a), float(b)) for a, b in speeds]
        start = time.process_time()
        for v_left, v_right in rows:
            s.step(v_left, v_right)
        return time.process_time() - start

    def env_run(made: bool):
        def timed() -> None:
            if made:
                environment = gymnasium.make(track.ENV_ID, program="stadium")
            else:
                environment = track.TrackEnv(program="stadium")
            environment.reset(seed=0)
            actions = [np.array(row) for row in speeds]
            start = time.process_time()
            for action in actions:
                *_, terminated, truncated, _ = environment.step(action)
                if terminated or truncated:
                    environment.reset()
            elapsed = time.process_time() - start
            environment.close()
            return elapsed

        return timed

    runners = {
        "core (run, 20 ms commands)": core,
        "bare mj_step(nstep=10)": bare,
        "Stepper.step": stepper,
        "TrackEnv.step": env_run(False),
        "gymnasium.make(...).step": env_run(True),
    }
    best = {name: float("inf") for name in runners}
    for _ in range(args.repeats):
        for name, runner in runners.items():
            best[name] = min(best[name], runner())
    base = best["core (run, 20 ms commands)"]
    print(f"{n} control periods of 20 ms, min of {args.repeats} repeats, interleaved")
    print("| path | us per period | / core |")
    print("|---|---|---|")
    for name, seconds in best.items():
        print(f"| {name} | {seconds / n * 1e6:.1f} | {seconds / base:.2f} |")


if __name__ == "__main__":
    main()
