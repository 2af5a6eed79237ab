"""Clusters that fail as a whole: a worker that cannot import the package, no worker at all, a
lost scheduler; and Dask's own output kept off stderr.

Each ends the sweep with exit 1 and one stderr line that names what failed, how many rows
finished and how to resume; the finished rows stay whole in the output. The clusters are
local (a scheduler and single-threaded workers on this machine, localhost only); each case
runs a few 0.2 s cases, and `SIGALRM` bounds it so that a hang (the fault before the fix) fails
instead of waiting forever.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import socket
import subprocess
import sys
import time
import warnings

import pytest

from twowheel_mj.cli import main
from twowheel_mj.commands import sweep as sweep_command

distributed = pytest.importorskip("distributed")  # the test extra installs it

SWEEP = ["sweep", "--quiet", "--grid", "friction=0.5,0.75,1", "--duration", "0.2"]

BOUND = 120
"""Seconds a case may take before it counts as hung (each takes 5-15 s: processes start)."""

BREAK_IMPORT = 'import sys\nsys.modules["twowheel_mj"] = None  # as if not installed here\n'
"""A worker preload that makes ``import twowheel_mj`` fail as on a worker without it."""


@contextlib.contextmanager
def bounded(seconds: float = BOUND):
    def hung(signum, frame):
        raise TimeoutError(f"still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run(argv, capfd) -> tuple[int, str]:
    capfd.readouterr()
    with bounded():
        status = main([str(a) for a in argv])
    return status, capfd.readouterr().err


def dask(*arguments: str) -> subprocess.Popen:
    """``dask scheduler`` or ``dask worker`` as its own process, its output dropped."""
    return subprocess.Popen(
        [sys.executable, "-m", *arguments], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


def stop(*processes: subprocess.Popen) -> None:
    for process in processes:
        process.kill()
        process.wait()


def test_a_worker_that_cannot_import_the_package_is_named_exit_1(tmp_path, capfd):
    preload = tmp_path / "break_import.py"
    preload.write_text(BREAK_IMPORT)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, dashboard_address="127.0.0.1:0",
            silence_logs=logging.CRITICAL,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):  # fmt: skip
        bad = dask("distributed.cli.dask_worker", cluster.scheduler_address, "--nthreads", "1",
                   "--no-dashboard", "--no-nanny", "--preload", str(preload))  # fmt: skip
        try:
            with bounded():
                client.wait_for_workers(2)
            good = set(client.nthreads()) - {
                a for a, r in client.run(eval, "__import__('twowheel_mj')", on_error="return")
                .items() if not isinstance(r, BaseException)
            }  # fmt: skip
            status, err = run([*SWEEP, "--cluster", cluster.scheduler_address,
                               "-o", tmp_path / "o.csv"], capfd)  # fmt: skip
        finally:
            stop(bad)
    assert status == 1, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    (address,) = good
    assert f"Dask worker {address} cannot import twowheel_mj (ModuleNotFoundError" in err, err
    assert "0 of 3 rows finished" in err and not (tmp_path / "o.csv").exists()


def test_no_worker_for_the_idle_limit_ends_the_sweep_exit_1(tmp_path, capfd, monkeypatch):
    monkeypatch.setattr("twowheel_mj.study.cluster.IDLE_LIMIT", 1.0)  # (60 s by default)
    with distributed.LocalCluster(
        n_workers=0, dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL
    ) as cluster:
        status, err = run([*SWEEP, "--cluster", cluster.scheduler_address], capfd)
    assert status == 1 and err.count("\n") == 1, err
    assert "no Dask worker for 1 s while 1 chunks wait" in err, err


def test_a_lost_scheduler_keeps_the_finished_rows_exit_1(tmp_path, capfd, monkeypatch):
    address_file = tmp_path / "scheduler.json"
    scheduler = dask("distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                     "--no-dashboard", "--scheduler-file", str(address_file))  # fmt: skip
    worker = None
    try:
        with bounded():
            while not address_file.exists() or not address_file.read_text().strip():
                time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        worker = dask("distributed.cli.dask_worker", address, "--nthreads", "1",
                      "--no-dashboard")  # fmt: skip

        def progress(self, done, total):
            if done >= total / 3 and scheduler.poll() is None:  # a chunk is in the output
                scheduler.kill()

        monkeypatch.setattr(sweep_command.ProgressBar, "__call__", progress)
        out = tmp_path / "o.csv"
        argv = [a for a in SWEEP if a != "--quiet"]
        status, err = run([*argv, "--cluster", address, "--chunk-size", "1", "-o", out], capfd)
    finally:
        stop(scheduler, *([worker] if worker else []))
    assert status == 1, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert "lost the Dask scheduler" in err and "--resume runs the rest" in err, err
    kept = len(out.read_text().splitlines()) - 1
    assert 1 <= kept < 3 and f"{kept} of 3 rows finished, written to {out}" in err, err


def test_a_local_cluster_says_one_line_though_port_8787_is_taken(tmp_path, capfd):
    holder = socket.socket()
    with contextlib.suppress(OSError):  # taken already (another Dask): the same condition
        holder.bind(("0.0.0.0", 8787))
        holder.listen()
    try:  # a warning counts as a stderr line, as the command line would print it
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            status, err = run([*SWEEP, "--cluster", "local:1", "-o", tmp_path / "o.csv"], capfd)
    finally:
        holder.close()
    err += "".join(f"{w.category.__name__}: {w.message}\n" for w in caught)
    assert status == 0 and err == f"wrote 3 rows (0 stopped early) to {tmp_path / 'o.csv'}\n"


def test_a_local_spec_of_5000_digits_is_one_short_line(capfd):
    status, err = run([*SWEEP, "--cluster", "local:" + "9" * 5000], capfd)
    assert status == 2 and err.count("\n") == 1 and "local:N needs 1 <= N <= 256" in err, err
    assert "int_max_str_digits" not in err and len(err) < 300, err


def test_sigterm_during_a_sweep_on_a_local_cluster_exits_143(tmp_path, capfd, monkeypatch):
    def progress(self, done, total):
        if done >= total / 3:  # a chunk is in the output
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(sweep_command.ProgressBar, "__call__", progress)
    out = tmp_path / "o.csv"
    argv = [a for a in SWEEP if a != "--quiet"]
    status, err = run([*argv, "--cluster", "local:1", "--chunk-size", "1", "-o", out], capfd)
    assert status == 143 and err.count("\n") == 1, err
    assert err.startswith("twowheel-mj: terminated; ") and "--resume finishes it" in err, err
    kept = len(out.read_text().splitlines()) - 1
    assert 1 <= kept < 3 and f"holds the {kept} finished rows of 3" in err, err


@pytest.mark.parametrize("loss", ["closed", "cancelled"])
def test_rows_lost_on_their_way_back_are_a_lost_scheduler(loss):
    """A chunk that finished but whose rows cannot be fetched (the scheduler killed between
    the two: ``gather`` raises CommClosedError, or the client's reconnect cancelled every
    future) is the lost scheduler's one line, not the connection's (planted: the result read
    unguarded; the CLI then said 'error: in <TCP (closed) ConnectionPool.gather ...>' with exit
    2, as a full CI run once did)."""
    import concurrent.futures

    from distributed.comm.core import CommClosedError

    from twowheel_mj.study import cluster as dask_cluster

    class Client:
        status = "running"

        def nthreads(self):
            return {"tcp://w": 1}

        def submit(self, *args, **kwargs):
            return Gone()

        def cancel(self, futures):
            pass

    client = Client()

    class Gone:
        status = "finished"

        def add_done_callback(self, callback):
            callback(self)

        def result(self):
            if loss == "closed":
                raise CommClosedError("in <TCP (closed) ConnectionPool.gather>: reset by peer")
            client.status = "connecting"
            raise concurrent.futures.CancelledError()

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(dask_cluster, "check_workers", lambda client, joined: None)
        with pytest.raises(dask_cluster.ClusterError, match="^lost the Dask scheduler"):
            dask_cluster.run_chunks(client, print, [(1,)], on_result=lambda i, r: None,
                                    on_failure=lambda failure: None)  # fmt: skip
