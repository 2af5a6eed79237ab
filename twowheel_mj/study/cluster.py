"""Sweep chunks on a Dask cluster: where `twowheel_mj.study.sweep.run_sweep` sends them with
``cluster=``.

A cluster is named as ``"local:N"`` (a `distributed.LocalCluster` of N single-threaded worker
processes on this machine, made and closed here), ``"tcp://HOST:PORT"`` (a running scheduler,
e.g. one that ``dask-jobqueue`` started on a SLURM cluster, docs/cluster.md) or a
`distributed.Client` the caller made (used as it is, left open).

`run_chunks` keeps a bounded number of chunks in flight, twice the cluster's worker threads at
the time (so the scheduler never holds the whole sweep, and its memory stays flat), and hands
each chunk's result to the caller as soon as it arrives. A worker that dies mid-chunk costs
nothing: the scheduler reruns its chunk elsewhere (``distributed.scheduler.allowed-failures``,
3 by default, before it gives up with ``KilledWorker``). A chunk that raises is not retried
(``retries=0``: a Python error in a chunk is the same on every worker) and is reported once.

A cluster that fails as a whole ends the sweep with `ClusterError` (the CLI's exit 1), the
finished rows kept: a worker that cannot import this package (checked when it joins, naming it
and its error; otherwise its chunks would vanish with it and the sweep wait forever), no worker
for `IDLE_LIMIT` seconds while chunks wait, or a lost scheduler. Dask's own log lines and
warnings (a busy dashboard port, a version table) are kept off stderr while a sweep runs.

Dask is optional: ``pip install 'twowheel-mj[cluster]'``; nothing here imports it until a
cluster is asked for.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import queue
import re
import time
import uuid
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Any

__all__ = ["CLUSTER_CHUNK", "ChunkFailure", "ClusterError", "check_workers", "connect",
           "parse_cluster", "require_distributed", "run_chunks"]  # fmt: skip

CLUSTER_CHUNK = 32
"""Cases per chunk on a cluster. On 2 single-threaded workers, 256 runs of 10 s ran equally fast
(26.7-28.5 runs/s) in chunks of 8 to 128 and at 21 runs/s in chunks of 4: each chunk pays a task,
its cases sent, its rows back, its models compiled and its batch settled (~0.1 s measured). 32
keeps that cost small, a chunk's work at seconds (32 runs of 10 s: 1.5-3.5 s of one core) and
its recordings at ~6 MB, and leaves several chunks per worker for the tail
(docs/cluster.md, benchmarks/cluster_speed.py)."""

_ADDRESS = re.compile(r"^(tcp|tls)://[^\s/:]+:\d{1,5}$")
_LOCAL = re.compile(r"^local:(\d{1,6})$")

CONNECT_TIMEOUT = 30.0
"""Seconds to wait for a scheduler address to answer (s)."""

MAX_LOCAL_WORKERS = 256
"""Most worker processes ``local:N`` starts (a typo such as ``local:4000`` would fork-bomb)."""

IDLE_LIMIT = 60.0
"""Seconds a sweep waits with chunks to run and no worker on the cluster before it gives up
(s): workers that all left (or never came) are reported within a minute, not waited for."""

PACKAGE = "twowheel_mj"
_PROBE = f"__import__({PACKAGE!r}).__file__"
"""What each worker is asked to evaluate when it joins: the builtin ``eval`` travels to a worker
that lacks the package, where this sweep's own functions would not even unpickle."""


class ClusterError(RuntimeError):
    """The cluster failed as a whole: a worker that cannot import the package, no worker for
    `IDLE_LIMIT` seconds, or a lost scheduler (one line; the sweep keeps its finished rows)."""


class ChunkFailure(RuntimeError):
    """A chunk that failed on the cluster: its index, its error text, its number of cases."""

    def __init__(self, index: int, error: str):
        super().__init__(error)
        self.index = index
        self.error = error


def parse_cluster(cluster: Any) -> tuple[str, Any]:
    """``("local", N)``, ``("address", "tcp://HOST:PORT")`` or ``("client", client)``.

    Raises:
      ValueError: anything else (the message shows the accepted forms).
    """
    if isinstance(cluster, str):
        text = cluster.strip()
        shown = repr(cluster if len(cluster) <= 60 else cluster[:57] + "...")
        local = _LOCAL.match(text)
        if local or text.startswith("local:"):
            count = int(local.group(1)) if local else 0  # local:, local:x, local: + 5000 digits
            if not 1 <= count <= MAX_LOCAL_WORKERS:
                raise ValueError(
                    f"cluster {shown}: local:N needs 1 <= N <= {MAX_LOCAL_WORKERS} workers"
                )
            return "local", count
        if _ADDRESS.match(text):
            return "address", text
        raise ValueError(
            f"cluster must be 'local:N' or a scheduler address 'tcp://HOST:PORT', got {shown}"
        )
    if hasattr(cluster, "submit") and hasattr(cluster, "nthreads"):
        return "client", cluster
    raise ValueError(
        "cluster must be 'local:N', 'tcp://HOST:PORT' or a distributed.Client, "
        f"got {type(cluster).__name__}"
    )


def require_distributed():
    """The ``distributed`` module, or an ImportError that names the extra to install."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "a sweep on a cluster needs dask.distributed: pip install 'twowheel-mj[cluster]'"
        ) from None
    return distributed


@contextlib.contextmanager
def connect(cluster: Any) -> Iterator[Any]:
    """A `distributed.Client` for ``cluster`` (see `parse_cluster`), closed afterwards if made
    here (a client given by the caller is left open).

    Raises:
      ValueError: a bad cluster, or a scheduler that cannot be reached (one line, its address).
      ImportError: dask.distributed is not installed.
    """
    kind, value = parse_cluster(cluster)
    if kind == "client":
        yield value
        return
    distributed = require_distributed()
    with contextlib.ExitStack() as stack:
        stack.enter_context(quiet_dask())
        if kind == "local":
            local = distributed.LocalCluster(
                # port 0: no "Port 8787 is already in use" when another Dask holds it
                n_workers=value, threads_per_worker=1, processes=True,
                dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL,
            )  # fmt: skip
            stack.enter_context(local)
            client = stack.enter_context(distributed.Client(local))
        else:
            try:
                client = distributed.Client(value, timeout=CONNECT_TIMEOUT)
            except OSError as error:  # TimeoutError included
                raise ValueError(
                    f"cannot reach the Dask scheduler at {value}: {error or type(error).__name__}"
                ) from None
            stack.enter_context(client)
        yield client


@contextlib.contextmanager
def quiet_dask() -> Iterator[None]:
    """Keep Dask's log lines and warnings off stderr for the block (the sweep says, in one line,
    what went wrong): its loggers at CRITICAL, its warnings (a version table, a busy port)
    ignored."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", module=r"distributed(\.|$)")
            warnings.filterwarnings("ignore", message=r"(?s).*(Mismatched versions|Port \d+ is)")
            yield
    finally:
        logger.setLevel(level)


def check_workers(client: Any, addresses: Sequence[str] | None = None) -> None:
    """Refuse a cluster whose workers (``addresses``; None: all) cannot import the package.

    Raises:
      ClusterError: naming the first such worker and its error (and how many more).
    """
    try:
        answers = client.run(eval, _PROBE, workers=addresses, on_error="return")
    except OSError as error:
        raise ClusterError(f"lost the Dask scheduler ({_error_text(error)})") from None
    bad = sorted((a, e) for a, e in answers.items() if isinstance(e, BaseException))
    if bad:
        address, error = bad[0]
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise ClusterError(
            f"Dask worker {address}{more} cannot import {PACKAGE} ({_error_text(error)}): "
            "install twowheel-mj in the workers' environment"
        )


def _error_text(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def run_chunks(
    client: Any,
    function: Callable[..., Any],
    chunks: Sequence[tuple],
    *,
    on_result: Callable[[int, Any], None],
    on_failure: Callable[[ChunkFailure], None],
    poll: float = 0.5,
    idle_limit: float | None = None,
) -> None:
    """Run ``function(*chunks[i])`` for every chunk on the cluster; a bounded number in flight.

    ``on_result(i, result)`` is called in this thread as each chunk finishes (in any order),
    ``on_failure(ChunkFailure)`` once for each chunk that raised or whose workers kept dying.
    On KeyboardInterrupt the chunks in flight are cancelled and the interrupt goes on.

    Raises:
      ClusterError: a worker that cannot import the package (each is asked as it joins), no
        worker for ``idle_limit`` s (default `IDLE_LIMIT`) while chunks wait, or a lost
        scheduler.
    """
    idle_limit = IDLE_LIMIT if idle_limit is None else idle_limit
    finished: queue.SimpleQueue = queue.SimpleQueue()
    token = uuid.uuid4().hex[:8]
    waiting = list(range(len(chunks)))[::-1]  # popped from the end: chunk 0 first
    in_flight: dict[Any, int] = {}
    asked = [-poll, 0]  # when the scheduler was last asked for the thread count, and its answer
    known: set[str] = set()  # workers already checked
    staffed = [time.monotonic()]  # when a worker was last seen

    def ask() -> int:
        try:
            threads = client.nthreads()
        except OSError as error:  # CommClosedError: the scheduler is gone
            raise ClusterError(f"lost the Dask scheduler ({_error_text(error)})") from None
        joined = sorted(set(threads) - known)
        if joined:
            check_workers(client, joined)
            known.update(joined)
        now = time.monotonic()
        if threads:
            staffed[0] = now
        elif now - staffed[0] > idle_limit:
            raise ClusterError(
                f"no Dask worker for {idle_limit:g} s while {len(waiting) + len(in_flight)} "
                "chunks wait (the workers left, or never joined)"
            )
        return sum(threads.values())

    def top_up() -> None:
        now = time.monotonic()
        if now - asked[0] >= poll:  # at most every poll s: each ask is a trip to the scheduler
            asked[:] = [now, ask()]
        window = max(2 * asked[1], 2)
        while waiting and len(in_flight) < window:
            index = waiting.pop()
            try:
                future = client.submit(
                    function, *chunks[index], key=f"twowheel-chunk-{token}-{index}", retries=0,
                )  # fmt: skip
            except OSError as error:
                raise ClusterError(f"lost the Dask scheduler ({_error_text(error)})") from None
            in_flight[future] = index
            future.add_done_callback(finished.put)

    try:
        top_up()
        while in_flight:
            try:
                future = finished.get(timeout=poll)
            except queue.Empty:
                top_up()  # workers may have joined (an adaptive cluster, a SLURM queue)
                continue
            index = in_flight.pop(future)
            if future.status in ("lost", "pending"):  # its worker died holding the result:
                in_flight[future] = index  # the scheduler computes it again
                future.add_done_callback(finished.put)
                continue
            if future.status == "cancelled" and client.status != "running":
                raise ClusterError(f"lost the Dask scheduler (the client is {client.status})")
            if future.status == "finished":
                try:  # the rows come from the worker through the scheduler's connections
                    result = future.result()
                except OSError as error:  # CommClosedError: the scheduler went meanwhile
                    raise ClusterError(f"lost the Dask scheduler ({_error_text(error)})") from None
                except concurrent.futures.CancelledError:  # a reconnect cancelled every future
                    if client.status == "running":
                        raise
                    raise ClusterError(
                        f"lost the Dask scheduler (the client is {client.status})"
                    ) from None
                future.release()
                on_result(index, result)
            else:
                error = _failure_text(future)
                future.release()
                on_failure(ChunkFailure(index, error))
            top_up()
    except BaseException:
        if in_flight:
            with contextlib.suppress(Exception):
                client.cancel(list(in_flight))
        raise


def _failure_text(future: Any) -> str:
    if future.status == "cancelled":
        return "cancelled (the scheduler lost it)"
    try:
        error = future.exception()
    except Exception as lost:  # the future cannot even say why
        return f"{type(lost).__name__}: {lost}"
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}" if text else type(error).__name__
