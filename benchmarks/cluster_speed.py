"""The sweep on a Dask cluster against the local batch: scale-out, chunk size, memory.

    . .venv/bin/activate
    python benchmarks/cluster_speed.py            # about 10 min on 2 cores
    python benchmarks/cluster_speed.py --quick    # smaller, for a smoke test

Part 1 runs the 1,000-run slip map of benchmarks/sweep_speed.py (10 s runs) side by side in one
process, interleaved, best of 2: the local batch on 2 threads (``run_sweep(nthread=2)``) and a
``LocalCluster`` of 2 single-threaded worker processes (``run_sweep(cluster=client)``, the
default chunk size). The cluster is started before the clock starts (its start-up is printed
apart). Target: the cluster >= 0.85 of the local throughput.
Part 2 times a 256-run slice of the map on that cluster at several chunk sizes: runs per second,
and the cost per chunk that the smallest chunks reveal; then each worker's resident memory, now
and at its peak.
Part 3 runs 20,000 short runs (1 s simulated each: 20,000 runs of 10 s would take 8-12 min on
2 cores at 28-40 runs/s) on a scheduler and 2 workers started as their own processes
(``dask scheduler``, ``dask worker``, reached at their tcp:// address as on a real cluster),
written to a Parquet file chunk by chunk, and samples the scheduler's and this client's resident
memory (MiB) every 2 s. The rows are not held by the client while it runs (they are in the
file); the table it returns is read back at the end, and its size printed after.
Part 4 sends 5 x 500 chunk-sized tasks (32 cases out, 32 rows back, no physics) through the same
loop to such a scheduler and prints its memory after each 500: where it levels off.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sweep_speed import MAP_GRID  # noqa: E402

from twowheel_mj.physics.params import VehicleParams  # noqa: E402
from twowheel_mj.study import sweep  # noqa: E402
from twowheel_mj.study.cluster import CLUSTER_CHUNK  # noqa: E402

MIB = 2**20


def _rss() -> float:
    import psutil

    return psutil.Process().memory_info().rss / MIB


def _peak_rss() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux


def _timed(cases, **options) -> float:
    start = time.perf_counter()
    sweep.run_sweep(cases, **options)
    return time.perf_counter() - start


def part1(client, cases) -> None:
    times: dict[str, list[float]] = {"local": [], "cluster": []}
    for _ in range(2):  # interleaved: the machine may be shared; the best run is least disturbed
        times["local"].append(_timed(cases, nthread=2))
        times["cluster"].append(_timed(cases, cluster=client))
    local, cluster = min(times["local"]), min(times["cluster"])
    print(f"part 1: {len(cases)} runs x {cases[0].duration:g} s, chunks of {CLUSTER_CHUNK}")
    print(f"  local batch, 2 threads       {local:6.1f} s  {len(cases) / local:6.1f} runs/s")
    print(f"  LocalCluster, 2 x 1 thread   {cluster:6.1f} s  {len(cases) / cluster:6.1f} runs/s")
    ratio = local / cluster
    print(f"  scale-out efficiency: {ratio:.3f} of the local throughput (target >= 0.85): "
          f"{'met' if ratio >= 0.85 else 'MISSED'}")  # fmt: skip


def part2(client, cases, sizes) -> None:
    print(f"part 2: {len(cases)} runs x {cases[0].duration:g} s on the cluster, by chunk size")
    rates = {}
    for size in sizes:
        seconds = _timed(cases, cluster=client, chunk_size=size)
        rates[size] = len(cases) / seconds
        chunks = len(sweep.plan_chunks(cases, size))
        print(f"  chunk {size:4d}: {chunks:4d} chunks  {seconds:6.1f} s  {rates[size]:6.1f} runs/s")
    best = max(rates, key=rates.get)
    small = min(sizes)
    n_small, n_best = (len(sweep.plan_chunks(cases, s)) for s in (small, best))
    if n_small > n_best:  # 2 workers share the extra chunks' cost
        extra = 2 * (len(cases) / rates[small] - len(cases) / rates[best]) / (n_small - n_best)
        print(f"  cost per chunk (chunk {small} vs {best}): {1000 * extra:.0f} ms")
    print(f"  best: chunk {best} ({rates[best]:.1f} runs/s); default {CLUSTER_CHUNK}: "
          f"{rates.get(CLUSTER_CHUNK, float('nan')):.1f} runs/s")  # fmt: skip
    rss = sorted(client.run(_rss).values())
    peak = sorted(client.run(_peak_rss).values())
    print(f"  worker RSS after these chunks (up to {max(sizes)} runs of "
          f"{cases[0].duration:g} s each): {', '.join(f'{m:.0f}' for m in rss)} MiB; "
          f"peak {', '.join(f'{m:.0f}' for m in peak)} MiB")  # fmt: skip


@contextlib.contextmanager
def scheduler_and_workers(folder: Path):
    """A scheduler and 2 single-threaded workers as their own processes (``dask scheduler``,
    ``dask worker``, as on a real cluster), on localhost; yields the scheduler's address."""
    file = folder / "scheduler.json"
    python = sys.executable
    scheduler = subprocess.Popen(
        [python, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(file)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    workers = None
    try:
        for _ in range(300):
            if file.exists() and file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        workers = subprocess.Popen(
            [python, "-m", "distributed.cli.dask_worker", address, "--nworkers", "2",
             "--nthreads", "1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        yield address
    finally:
        for process in (workers, scheduler):
            if process is not None:
                process.terminate()
                process.wait(timeout=30)


def part3(count: int) -> None:
    import distributed

    speeds = int(round(count / 200))
    grid = {"com_height": list(np.linspace(0.4, 3.1, 10)),
            "friction": list(np.linspace(0.2, 1.55, 20)), "radius": [3.6],
            "speed": list(np.linspace(1.0, 6.9, speeds))}  # fmt: skip
    cases = sweep.expand_grid(grid, base=VehicleParams.plain_servo(), duration=1.0)
    import pyarrow.parquet  # noqa: F401  (imported before the first sample, not during)

    with (
        tempfile.TemporaryDirectory() as name,
        scheduler_and_workers(Path(name)) as address,
        distributed.Client(address) as client,
    ):
        client.wait_for_workers(2, timeout=60)
        samples: list[tuple[float, float, float]] = []  # (steps done, scheduler, client) MiB
        last = [0.0]

        def sample(done: float, total: int) -> None:
            now = time.perf_counter()
            if now - last[0] >= 2.0 or done >= total:
                last[0] = now
                samples.append((done, client.run_on_scheduler(_rss), _rss()))

        began = time.perf_counter()
        output = Path(name) / "map.parquet"
        result = sweep.run_sweep(cases, cluster=address, output=output, progress=sample)
        wall = time.perf_counter() - began
        size = os.path.getsize(output) / MIB
    total = samples[-1][0]
    marks = [next(s for s in samples if s[0] >= share * total) for share in (0.1, 0.5, 1.0)]
    peak = [max(s[k] for s in samples) for k in (1, 2)]
    row_bytes = sum(
        sys.getsizeof(row) + sum(sys.getsizeof(v) for v in row.values()) for row in result.rows
    )
    print(f"part 3: {len(result)} runs x 1 s on a scheduler and 2 workers (own processes) in "
          f"{wall:.0f} s ({len(result) / wall:.0f} runs/s), {size:.1f} MiB of Parquet")  # fmt: skip
    for k, name in ((1, "scheduler"), (2, "client")):
        values = " -> ".join(f"{m[k]:.0f}" for m in marks)
        print(f"  {name + ' RSS:':<15}{values} MiB at 10%, 50%, 100% of the runs "
              f"(peak {peak[k - 1]:.0f})")  # fmt: skip
    print(f"  after it, the table it returns (read back from the Parquet file): "
          f"{_rss():.0f} MiB client RSS, {row_bytes / MIB:.0f} MiB of rows")  # fmt: skip


def _rows_like(cases: list[sweep.Case]) -> list[dict]:
    """A chunk's worth of rows of the table's size, without running anything."""
    row = dict.fromkeys(sweep.CASE_COLUMNS + sweep.slip.METRIC_COLUMNS + sweep.RUN_COLUMNS, 0.5)
    return [dict(row, case_key=sweep.case_key(case)) for case in cases]


def part4(rounds: int, chunks: int) -> None:
    """The scheduler's memory over many chunk-sized tasks (cases out, rows back, no physics)."""
    import distributed

    from twowheel_mj.study.cluster import run_chunks

    cases = sweep.expand_grid({"v_left": list(np.linspace(0, 1, CLUSTER_CHUNK)), "friction":
                               [0.5]}, duration=1.0)  # fmt: skip
    with (
        tempfile.TemporaryDirectory() as name,
        scheduler_and_workers(Path(name)) as address,
        distributed.Client(address) as client,
    ):
        client.wait_for_workers(2, timeout=60)
        marks = [client.run_on_scheduler(_rss)]
        for _ in range(rounds):
            run_chunks(client, _rows_like, [(cases,)] * chunks, on_result=lambda i, r: None,
                       on_failure=print)  # fmt: skip
            marks.append(client.run_on_scheduler(_rss))
    print(f"part 4: scheduler RSS over {rounds} x {chunks} tasks of {CLUSTER_CHUNK} cases each "
          f"(no physics): {' -> '.join(f'{m:.0f}' for m in marks)} MiB")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer and shorter runs")
    parser.add_argument("--parts", default="1234", help="which parts to run (default 1234)")
    args = parser.parse_args()
    import distributed

    duration = 3.0 if args.quick else 10.0
    cases = sweep.expand_grid(
        MAP_GRID, base=VehicleParams.plain_servo(), duration=duration, ramp=min(4.0, duration / 2)
    )
    if args.quick:
        cases = cases[::5]
    if set("12") & set(args.parts):
        began = time.perf_counter()
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                silence_logs=logging.ERROR,
            ) as cluster,
            distributed.Client(cluster) as client,
        ):  # fmt: skip
            print(f"LocalCluster of 2 x 1 thread started in {time.perf_counter() - began:.1f} s, "
                  f"{os.cpu_count()} CPUs")  # fmt: skip
            if "1" in args.parts:
                part1(client, cases)
            if "2" in args.parts:
                sizes = (2, 8, 32, 128) if args.quick else (4, 8, 16, 32, 64, 128)
                part2(client, cases[:: max(1, len(cases) // 256)][:256], sizes)
    if "3" in args.parts:
        part3(2_000 if args.quick else 20_000)
    if "4" in args.parts:
        part4(2 if args.quick else 5, 500)


if __name__ == "__main__":
    main()
