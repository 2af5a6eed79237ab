"""Studies over many runs: slip metrics, sweep grids, the batch runner, sweeps and their files.

Holds `slip` (slip metrics and the closed-form limits they are compared with), `grid` (sweep axes
expanded into cases), `batch` (many cases stepped together by ``mujoco.batch``), `sweep` (a grid
run into one table), `sweep_result` (that table), `sweep_store` (its output file, written chunk
by chunk), `cluster` (sweep chunks on a Dask cluster) and `second_engine` (the vehicle in Drake,
an independent engine to check MuJoCo against; pydrake, the ``drake`` extra, on first use).

May import: `twowheel_mj.utils`, `analytic`, `physics`; not `control` (its peer) or above.
"""
