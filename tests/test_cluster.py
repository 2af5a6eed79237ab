"""Sweeps in chunks: on a Dask cluster, written chunk by chunk, resumed, and nothing lost.

The cluster is a `distributed.LocalCluster` of two single-threaded worker processes on this
machine (no network beyond localhost), started once for the module and closed after it.
"""

from __future__ import annotations

import csv
import os
import signal
import sys
import time

import pytest

from twowheel_mj import cli
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.study import sweep, sweep_result

distributed = pytest.importorskip("distributed")  # the test extra installs it

GRID = {"v_left": [1.0, 2.0, 3.0], "v_right": [2.5, 4.0], "friction": [0.4, 1.0],
        "cone": ["elliptic", "pyramidal"]}  # fmt: skip
"""24 cases over 8 vehicle variants (cone is structural: each compiles its own model)."""

DURATION = 0.4
"""Seconds each case drives: short, every row still measured (the tests compare rows, not
physics, with the local run's)."""


@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
            silence_logs=50,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):  # fmt: skip
        yield client


@pytest.fixture(scope="module")
def cases() -> list[sweep.Case]:
    return sweep.expand_grid(GRID, duration=DURATION)


@pytest.fixture(scope="module")
def local(cases) -> sweep_result.SweepResult:
    return sweep.run_sweep(cases, nthread=2)


def _cells(path) -> list[list[str]]:
    with open(path, newline="") as stream:
        return list(csv.reader(stream))


@pytest.mark.parametrize("chunk_size", [1, 5])
def test_cluster_rows_are_bit_identical_to_the_local_run(client, cases, local, chunk_size):
    count = 8 if chunk_size == 1 else len(cases)  # a chunk per case: 8 cases (4 variants) do
    result = sweep.run_sweep(cases[:count], cluster=client, chunk_size=chunk_size)
    assert result.columns == local.columns
    # CSV text holds every float with 17 digits, so equal text is equal bits (NaN included).
    assert result.to_csv() == sweep_result.SweepResult(local.columns, local.rows[:count]).to_csv()
    assert [row["case_key"] for row in result.rows] == [sweep.case_key(c) for c in cases[:count]]
    assert len({row["case_key"] for row in result.rows}) == count


def test_local_chunk_size_changes_no_bit(cases, local):
    assert sweep.run_sweep(cases, chunk_size=3).to_csv() == local.to_csv()


def test_a_failing_chunk_is_reported_once_and_the_rest_is_kept(client, cases, local, tmp_path):
    log = tmp_path / "calls.log"

    def break_rows(path: str) -> None:  # runs in each worker process
        from twowheel_mj.study import sweep as worker_sweep

        original = worker_sweep._row

        def row(run):
            if run.case.v_left == 3.0 and run.case.params.cone == "pyramidal":
                with open(path, "a") as stream:
                    stream.write(f"{os.getpid()}\n")
                raise ZeroDivisionError("planted failure")
            return original(run)

        worker_sweep._row, worker_sweep._original_row = row, original

    def mend_rows() -> None:
        from twowheel_mj.study import sweep as worker_sweep

        worker_sweep._row = getattr(worker_sweep, "_original_row", worker_sweep._row)

    out = tmp_path / "map.csv"
    client.run(break_rows, str(log))
    try:
        with pytest.raises(sweep.SweepFailed) as failed:
            sweep.run_sweep(cases, cluster=client, chunk_size=2, output=out)
    finally:
        client.run(mend_rows)
    # the four v_left = 3 pyramidal cases make two chunks of 2; each ran once (no retries)
    assert len(log.read_text().splitlines()) == 2
    message = str(failed.value)
    assert message.startswith("2 chunk(s) failed and were not retried")
    assert "ZeroDivisionError: planted failure" in message and "('v_left', 3.0)" not in message
    assert message.count("cone='pyramidal'") == 4 and "20 of 24 rows finished" in message
    assert len(failed.value.failures) == 2 and len(failed.value.table) == 20
    assert len(_cells(out)) == 1 + 20
    # resumed, only the four failed cases run, and the file is the whole sweep, bit for bit
    resumed = sweep.run_sweep(cases, cluster=client, chunk_size=2, output=out, resume=True)
    assert resumed.skipped == 20
    assert out.read_text() == local.to_csv()


def test_a_killed_worker_loses_no_row(client, cases, local, tmp_path):
    pids = client.run(os.getpid)  # worker address -> its process
    killed = []

    def kill_a_busy_worker(done: float, total: int) -> None:
        if killed or done == 0:
            return
        busy = [address for address, keys in client.processing().items() if keys]
        if busy:  # the other chunks of that worker go back to the scheduler
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(busy[0])

    out = tmp_path / "map.parquet"
    result = sweep.run_sweep(
        cases, cluster=client, chunk_size=2, output=out, progress=kill_a_busy_worker
    )
    assert killed, "no worker was busy when the first chunk came back"
    assert pids[killed[0]] not in client.run(os.getpid).values()  # it did die
    assert result.to_csv() == local.to_csv()
    pyarrow = pytest.importorskip("pyarrow.parquet")
    table = pyarrow.read_table(out)
    assert table.num_rows == len(cases)
    assert table["case_key"].to_pylist() == [row["case_key"] for row in local.rows]
    assert table["yaw_rate_measured"].to_pylist() == list(local.column("yaw_rate_measured"))


STEPS = round(DURATION / VehicleParams().timestep)
"""Physics steps of one case (progress counts them)."""


def _interrupt_after(rows: int):
    def progress(done: float, total: int) -> None:
        if done >= rows * STEPS:
            raise KeyboardInterrupt

    return progress


def test_ctrl_c_on_a_cluster_keeps_the_finished_chunks_and_cancels_the_rest(
    client, cases, local, tmp_path
):
    out = tmp_path / "map.csv"
    with pytest.raises(sweep.SweepInterrupted) as stop:
        sweep.run_sweep(cases, cluster=client, chunk_size=4, output=out,
                        progress=_interrupt_after(4))  # fmt: skip
    kept = _cells(out)[1:]
    assert 4 <= len(kept) == len(stop.value.table) < len(cases)
    expected = {row["case_key"]: row for row in local.rows}
    table = sweep_result.SweepResult(local.columns, tuple(expected[c[-1]] for c in kept))
    assert out.read_text() == table.to_csv()  # each kept row is the local run's, whole
    # the chunks in flight were cancelled: a running one ends (a thread cannot be stopped),
    # none starts; the wait is bounded, not timed
    deadline = time.monotonic() + 30
    while any(client.processing().values()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(client.processing().values())
    resumed = sweep.run_sweep(cases, cluster=client, chunk_size=4, output=out, resume=True)
    assert resumed.skipped == len(kept) and out.read_text() == local.to_csv()


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_an_interrupted_sweep_resumed_equals_an_uninterrupted_one(cases, local, tmp_path, suffix):
    whole, part = tmp_path / f"whole{suffix}", tmp_path / f"part{suffix}"
    sweep.run_sweep(cases, output=whole, chunk_size=4)
    with pytest.raises(sweep.SweepInterrupted) as stop:
        sweep.run_sweep(cases, output=part, chunk_size=4, progress=_interrupt_after(12))
    assert len(stop.value.table) == 12 and part.exists()  # the finished rows, already written
    resumed = sweep.run_sweep(cases, output=part, chunk_size=4, resume=True)
    assert resumed.skipped == 12 and len(resumed) == len(cases)
    assert part.read_bytes() == whole.read_bytes()
    assert resumed.to_csv() == local.to_csv()  # the table read back holds the same numbers


def test_a_crash_keeps_the_finished_chunks_for_resume(cases, local, tmp_path):
    out = tmp_path / "map.csv"

    def crash(done: float, total: int) -> None:  # no clean-up runs, as after kill -9
        if done >= 8 * STEPS:
            raise SystemError("crash")

    with pytest.raises(SystemError):
        sweep.run_sweep(cases, output=out, chunk_size=4, progress=crash)
    parts = sorted(p.name for p in (tmp_path / "map.csv.parts").iterdir())
    assert parts == ["part-000001.csv", "part-000002.csv"] and not out.exists()
    with pytest.raises(ValueError, match="holds 2 finished chunks of an interrupted sweep"):
        sweep.run_sweep(cases, output=out, chunk_size=4)  # not resuming: refuse, touch nothing
    resumed = sweep.run_sweep(cases, output=out, resume=True)
    assert resumed.skipped == 8
    assert out.read_text() == local.to_csv()
    assert not (tmp_path / "map.csv.parts").exists()


def test_resume_matches_rows_by_parameters_not_by_position(cases, local, tmp_path):
    out = tmp_path / "map.csv"
    sweep.run_sweep(cases[::-1][:10], output=out)  # other order, other subset
    resumed = sweep.run_sweep(cases, output=out, resume=True)
    assert resumed.skipped == 10
    assert out.read_text() == local.to_csv()  # rows in the grid's order
    # another vehicle (same columns, other servo) is another case: nothing is skipped
    other = sweep.expand_grid(GRID, base=VehicleParams.plain_servo(), duration=DURATION)
    assert sweep.case_key(other[0]) != sweep.case_key(cases[0])
    again = sweep.run_sweep(other[:2], output=out, resume=True)
    assert again.skipped == 0 and len(_cells(out)) == 1 + len(cases) + 2


def test_resume_refuses_a_table_with_other_columns(tmp_path):
    out = tmp_path / "map.csv"
    sweep.run_sweep({"v_left": [1.0], "v_right": [2.0]}, duration=DURATION, output=out)
    with pytest.raises(
        ValueError, match=r"other columns than this sweep's \(differing: radius, speed\)"
    ):
        sweep.run_sweep({"speed": [1.0], "radius": [3.0]}, duration=DURATION, output=out,
                        resume=True)  # fmt: skip


def test_cli_resume_says_how_many_it_skipped(tmp_path, capsys):
    out = tmp_path / "map.csv"
    options = ["--grid", "v_right=3", "--duration", "0.4", "-o", str(out), "--quiet"]
    assert cli.main(["sweep", "--grid", "v_left=1", *options]) == 0
    capsys.readouterr()
    # v_left = 1 is there already; v_left = 2 is new
    assert cli.main(["sweep", "--grid", "v_left=1,2", *options, "--resume"]) == 0
    err = capsys.readouterr().err
    assert "resuming: 1 of 2 cases are already in" in err and "running 1" in err
    assert len(_cells(out)) == 3


def test_cluster_and_parquet_need_their_extra_named_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    grid = ["sweep", "--grid", "v_left=1", "--duration", "0.4", "--quiet"]
    for extra, message in (
        (["--cluster", "local:2"], "needs dask.distributed: pip install 'twowheel-mj[cluster]'"),
        (["-o", str(tmp_path / "m.parquet")], "needs pyarrow: pip install 'twowheel-mj[cluster]'"),
    ):
        assert cli.main([*grid, *extra]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
    # the core sweep needs neither
    assert cli.main([*grid, "-o", str(tmp_path / "m.csv")]) == 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--cluster", "local:0"], "local:N needs 1 <= N <= 256"),
        (["--cluster", "8786"], "cluster must be 'local:N' or a scheduler address"),
        (["--chunk-size", "0"], "--chunk-size must be >= 1"),
        (["--resume"], "--resume needs -o FILE"),
        (["--cluster", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler at tcp://127"),
    ],
)
def test_cli_bad_cluster_options_exit_2_with_one_line(argv, message, capsys, monkeypatch):
    monkeypatch.setattr("twowheel_mj.study.cluster.CONNECT_TIMEOUT", 1.0)  # nothing listens on 9
    assert cli.main(["sweep", "--grid", "v_left=1", "--duration", "0.4", "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_cli_failed_chunks_exit_1_with_one_line(monkeypatch, capsys):
    def run_sweep(cases, **options):
        table = sweep_result.SweepResult(("a",), ())
        raise sweep.SweepFailed("1 chunk(s) failed and were not retried: ...", table, [])

    monkeypatch.setattr(sweep, "run_sweep", run_sweep)
    assert cli.main(["sweep", "--grid", "v_left=1", "--duration", "0.4", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err == "twowheel-mj sweep: error: 1 chunk(s) failed and were not retried: ...\n"
