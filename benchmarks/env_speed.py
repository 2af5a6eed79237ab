"""Step overhead of the control API and the Gymnasium environment, as ratios to a bare mj_step.

Run:  python benchmarks/env_speed.py [--periods 2000] [--repeats 7] [--vector 8]

All at a 20 ms control period (10 physics steps of 2 ms) on the paper vehicle, interleaved in
one process, min over the repeats of the time per control period:

- core: the stepping core's own loop (`twowheel_mj.physics.loop.run`) driving a `Schedule` whose
  command changes every period, recording every period: what `simulate` pays for the same
  commands (settling excluded);
- bare mj_step: ``mj_step(model, data, nstep=10)`` alone on a settled ``MjData``, driven by the
  same commands as the stepper (each written into ``data.ctrl`` before its period), no servo
  feedforward, recording or checks: the same physics, so the ratios measure only our Python.
  The former baseline (an unsettled ``MjData`` at rest, whose contacts cost the solver less:
  0.87-0.88x the driven one's time in two runs of this script) is printed below it for comparison;
- stepper: `twowheel_mj.control.stepper.Stepper.step` (commands checked, sample and fault check
  every period, an `Observation` built);
- env: `twowheel_mj.control.env.TrackEnv.step` (the stepper's period, reading its floats
  without the `Observation` arrays, plus the reference, observation vector, reward, info), and
  through ``gymnasium.make`` (its order-enforcing and checking wrappers, and the TimeLimit of
  the registered spec).

The table's ratios are to the bare ``mj_step`` (the issue's targets: Stepper <= 1.15, TrackEnv
<= 1.3) and to the core. ``--vector N`` adds the throughput of N environments (steps per second
of all of them together, CPU time) through ``gymnasium.make_vec`` (the id's vector entry point,
`twowheel_mj.control.vector.TrackVectorEnv`) beside ``SyncVectorEnv``, the same actions.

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
from twowheel_mj.physics.sim import settled_data
from twowheel_mj.physics.sources import Schedule
from twowheel_mj.physics.vehicle import Vehicle

STEPS_PER_PERIOD = 10


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--vector", type=int, default=0, help="also time N vector environments")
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
        # The same physics as the stepper's: settled, then the same commands (as plain servo
        # targets), one write of each wheel's ctrl and one mj_step(nstep) per period.
        data = settled_data(vehicle, (0.0, 0.0, 0.0))
        ctrl, left, right = data.ctrl, vehicle.index.left_motor, vehicle.index.right_motor
        rows = (speeds / radius).tolist()
        start = time.process_time()
        for a, b in rows:
            ctrl[left] = a
            ctrl[right] = b
            mujoco.mj_step(vehicle.model, data, nstep=STEPS_PER_PERIOD)
        return time.process_time() - start

    def bare_at_rest() -> None:
        # The former baseline: an unsettled MjData at rest (zero commands), cheaper physics.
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
                environment = gymnasium.make(track.ENV_ID, program="stadium", random_start=False)
            else:
                environment = track.TrackEnv(program="stadium", random_start=False)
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

    runners: dict = {
        "core (run, 20 ms commands)": core,
        "bare mj_step(nstep=10)": bare,
        "bare mj_step(nstep=10), at rest (former baseline)": bare_at_rest,
        "Stepper.step": stepper,
        "TrackEnv.step": env_run(False),
        "gymnasium.make(...).step": env_run(True),
    }
    if args.vector:
        runners.update(vector_runners(args.vector, speeds, gymnasium, track.ENV_ID))
    best = {name: float("inf") for name in runners}
    for _ in range(args.repeats):
        for name, runner in runners.items():
            best[name] = min(best[name], runner())
    base = best["core (run, 20 ms commands)"]
    bare_time = best["bare mj_step(nstep=10)"]
    print(f"{n} control periods of 20 ms, min of {args.repeats} repeats, interleaved")
    print("| path | us per period | / bare mj_step | / core |")
    print("|---|---|---|---|")
    for name, seconds in best.items():
        if not name.startswith("vector"):
            print(f"| {name} | {seconds / n * 1e6:.1f} | {seconds / bare_time:.2f} | "
                  f"{seconds / base:.2f} |")  # fmt: skip
    if args.vector:
        print()
        print(f"{args.vector} environments, {n} steps each: throughput (env steps per CPU second)")
        print("| vector env | steps/s | / SyncVectorEnv |")
        print("|---|---|---|")
        sync = best["vector: SyncVectorEnv"]
        for name, seconds in best.items():
            if name.startswith("vector"):
                rate = args.vector * n / seconds
                print(f"| {name.removeprefix('vector: ')} | {rate:.0f} | {sync / seconds:.2f} |")


def vector_runners(count: int, speeds: np.ndarray, gymnasium, env_id: str) -> dict:
    """Timed runs of ``count`` environments through make_vec's two modes, the same actions."""
    actions = [np.repeat(row[None].astype(np.float32), count, axis=0) for row in speeds]

    def timed(mode: str):
        def run() -> float:
            vector = gymnasium.make_vec(env_id, num_envs=count, vectorization_mode=mode)
            vector.reset(seed=0)
            start = time.process_time()
            for action in actions:
                vector.step(action)
            elapsed = time.process_time() - start
            vector.close()
            return elapsed

        return run

    return {"vector: SyncVectorEnv": timed("sync"),
            "vector: make_vec (TrackVectorEnv)": timed("vector_entry_point")}  # fmt: skip


if __name__ == "__main__":
    main()
