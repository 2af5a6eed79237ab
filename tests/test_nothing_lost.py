"""Nothing lost, nothing clobbered: outputs over links and special files, a second writer,
an output over an input, resumes from damaged files, and the signal exit codes.

Each case is one of issue 24's exact findings, run through the command line in process
(``twowheel_mj.cli.main``): a refusal is exit 2, one stderr line naming the file, and the files
there left byte for byte as they were. The sweeps drive 0.2 s (3 cases: well under a second).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from twowheel_mj.cli import main
from twowheel_mj.commands import sweep as sweep_command
from twowheel_mj.utils import outputs

SWEEP = ["sweep", "--quiet", "--grid", "friction=0.5,0.75,1", "--duration", "0.2"]
"""Three cases of 0.2 s: each makes one row (~1,700 characters)."""


def run(argv: list[str], capfd: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capfd.readouterr()
    status = main([str(a) for a in argv])
    out, err = capfd.readouterr()
    return status, out, err


def one_line(status: int, err: str, *pieces: str, code: int = 2) -> None:
    assert status == code, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    for piece in pieces:
        assert piece in err, err


def files(folder: Path) -> dict[str, bytes | str]:
    """Every entry under ``folder``: a file's bytes, a link's target (a link stays a link)."""
    found: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        name = str(path.relative_to(folder))
        if path.is_symlink():
            found[name] = "-> " + os.readlink(path)
        elif path.is_file():
            found[name] = path.read_bytes()
    return found


@pytest.fixture(scope="module")
def table(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The three-case sweep's CSV, written once."""
    out = tmp_path_factory.mktemp("table") / "out.csv"
    assert main([*SWEEP, "-o", str(out)]) == 0
    return out.read_bytes()


# --- outputs that are not regular files -----------------------------------------------------


def test_an_output_linked_to_a_stream_is_refused_not_renamed_over(tmp_path, capfd, monkeypatch):
    # `-o /dev/stdout`: /dev/stdout -> /proc/self/fd/1; before the fix the temporary was renamed
    # onto the link (here a link of our own to the same place, so /dev is never at risk)
    monkeypatch.chdir(tmp_path)
    Path("stdout").symlink_to("/proc/self/fd/1")
    before = files(tmp_path)
    status, out, err = run([*SWEEP, "-o", "stdout"], capfd)
    one_line(status, err, "'stdout' is ", "give a regular file or a new name")
    assert files(tmp_path) == before


def test_an_output_through_a_link_writes_the_file_it_names(tmp_path, capfd, monkeypatch, table):
    monkeypatch.chdir(tmp_path)
    Path("real.csv").write_text("old\n")
    Path("link.csv").symlink_to("real.csv")
    status, out, err = run([*SWEEP, "-o", "link.csv"], capfd)
    assert status == 0, err
    assert os.readlink("link.csv") == "real.csv" and Path("real.csv").read_bytes() == table


def test_an_output_ending_in_a_slash_is_refused(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)  # before the fix, -o newdir/ wrote a file named newdir
    status, out, err = run([*SWEEP, "-o", "newdir/"], capfd)
    one_line(status, err, "'newdir/' names a folder (it ends in '/')")
    assert files(tmp_path) == {}


# --- a second writer ------------------------------------------------------------------------

HOLDER = """
import sys, time
from twowheel_mj.utils.outputs import locked
with locked(sys.argv[1]):
    print("holding", flush=True)
    time.sleep(60)
"""


def test_a_second_writer_is_refused_naming_the_first(tmp_path, capfd, table):
    out = tmp_path / "o.csv"
    environment = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, env=environment
    )
    try:
        assert holder.stdout.readline() == b"holding\n"
        status, _, err = run([*SWEEP, "-o", out], capfd)
        one_line(status, err, f"'{out}' is being written by another process (pid {holder.pid}")
        assert not out.exists()
    finally:
        holder.kill()  # kill -9: the lock goes with the process
        holder.wait()
    status, _, err = run([*SWEEP, "-o", out], capfd)
    assert status == 0 and out.read_bytes() == table, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.csv"]  # no lock file left


def test_the_lock_is_held_for_the_whole_sweep(tmp_path, capfd, monkeypatch):
    out = tmp_path / "o.csv"
    seen = []

    def progress(self, done, total):
        if done >= total / 3 and not seen:  # a chunk is written: others find the output locked
            probe = subprocess.run(
                [sys.executable, "-c", HOLDER.replace("time.sleep(60)", "pass"), str(out)],
                capture_output=True, text=True,
                env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])},
            )  # fmt: skip
            seen.append(probe.stderr.strip().splitlines()[-1])

    monkeypatch.setattr(sweep_command.ProgressBar, "__call__", progress)
    argv = [a for a in SWEEP if a != "--quiet"]
    status, _, err = run([*argv, "--chunk-size", "1", "-o", out], capfd)
    assert status == 0, err
    assert seen and "is being written by another process" in seen[0], seen


def test_the_lock_outlives_the_first_of_two_blocks_that_end_out_of_order(tmp_path):
    """Two holders of one output in one process (a store made inside another's life) may end in
    any order: the file stays locked against other processes until the last ends (planted:
    the first block made releasing it, KeyError at the second's end, the lock gone early)."""
    from twowheel_mj.utils.outputs import locked

    out = tmp_path / "o.csv"
    first, second = contextlib.ExitStack(), contextlib.ExitStack()
    first.enter_context(locked(out))
    second.enter_context(locked(out))
    first.close()  # the one made first ends first
    probe = subprocess.run(
        [sys.executable, "-c", HOLDER.replace("time.sleep(60)", "pass"), str(out)],
        capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])},
    )  # fmt: skip
    assert "is being written by another process" in probe.stderr, probe.stderr
    second.close()
    assert not outputs._HELD and list(tmp_path.iterdir()) == []  # let go, no lock file left


# --- an output over an input or another output ----------------------------------------------


def test_an_output_that_is_the_input_is_refused(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("p.json").write_text('{"segments": [{"kind": "halt", "duration": 0.1}]}')
    Path("alias.json").symlink_to("p.json")
    before = files(tmp_path)
    for output in ("p.json", "alias.json", "./p.json"):
        status, out, err = run(["path", "p.json", "--csv", output], capfd)
        one_line(status, err, f"--csv '{output}' is the same file as the input program 'p.json'")
    assert files(tmp_path) == before


def test_two_outputs_of_one_command_on_one_file_are_refused(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["drive", "--vl", "1", "--vr", "1", "--duration", "0.1", "--csv", "v.mp4"]
    status, out, err = run([*argv, "--video", "v.mp4"], capfd)
    one_line(status, err, "--video 'v.mp4' is the same file as the output --csv 'v.mp4'")
    assert files(tmp_path) == {}


def test_a_sweep_output_over_its_grid_file_is_refused(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("g.json").write_text('{"grid": {"friction": [1]}, "duration": 0.2}')
    before = files(tmp_path)
    status, out, err = run(["sweep", "--file", "g.json", "-o", "g.json"], capfd)
    one_line(status, err, "-o 'g.json' is the same file as the input --file 'g.json'")
    assert files(tmp_path) == before


# --- resuming from damaged files ------------------------------------------------------------


def _cut_last_row(text: str, keep) -> str:
    head, last = text[:-1].rsplit("\n", 1)
    return head + "\n" + keep(last)


DAMAGE = {
    # the cases: (what the file holds, the line the refusal names, what it says)
    "last row cut to 200 characters": (
        lambda t: _cut_last_row(t, lambda row: row[:200]),
        "line 4",
        "no line end",
    ),
    "last row cut to 200 characters, line end kept": (
        lambda t: _cut_last_row(t, lambda row: row[:200] + "\n"),
        "line 4",
        "cells where",
    ),
    "last row cut inside its case_key": (
        lambda t: _cut_last_row(t, lambda row: row[:-3] + "\n"),
        "line 4",
        "not 16 hex digits",
    ),
    "a cell edited to abc": (
        lambda t: t.replace(",0.75,", ",abc,", 1),
        "line 3",
        "friction = 'abc', not a number",
    ),
    "a key that is another case's": (
        lambda t: t.replace(",0.75,", ",0.5,", 1),
        "line 3",
        "the key does not match the row",
    ),
    "a binary file": (lambda t: "\udcff\udcfe\x00{", "line 1", "not UTF-8 text"),
    "an empty file": (lambda t: "", "", "the file is empty"),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_resume_from_a_damaged_file_is_refused_and_rewrites_nothing(
    damage, tmp_path, capfd, table
):
    change, line, problem = DAMAGE[damage]
    out = tmp_path / "out.csv"
    out.write_bytes(change(table.decode()).encode("utf-8", "surrogateescape"))
    before = files(tmp_path)
    status, _, err = run([*SWEEP, "-o", out, "--resume"], capfd)
    one_line(status, err, f"cannot resume from '{out}': {line}", problem)
    assert files(tmp_path) == before


def test_a_part_file_with_a_bad_row_is_refused_naming_it(tmp_path, capfd, table):
    out = tmp_path / "out.csv"
    parts = tmp_path / "out.csv.parts"
    parts.mkdir()
    header = table.decode().split("\n", 1)[0]
    (parts / "part-000001.csv").write_text(header + "\n1,2,3\n")
    before = files(tmp_path)
    status, _, err = run([*SWEEP, "-o", out, "--resume"], capfd)
    one_line(status, err, f"'{parts / 'part-000001.csv'}': line 2 has 3 cells")
    assert files(tmp_path) == before


def test_a_whole_file_resumes_to_the_same_bytes(tmp_path, capfd, table):
    out = tmp_path / "out.csv"
    first_two = "".join(table.decode().splitlines(keepends=True)[:3])
    out.write_text(first_two)
    status, _, err = run([*SWEEP, "-o", out, "--resume"], capfd)
    assert status == 0 and "resuming: 2 of 3" in err, err
    assert out.read_bytes() == table


# --- signals --------------------------------------------------------------------------------


SIGNALS = [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")]


@pytest.mark.parametrize(("signum", "code", "word"), SIGNALS)
def test_a_signal_in_a_sweep_gives_its_own_exit_code_and_keeps_the_rows(
    signum, code, word, tmp_path, capfd, monkeypatch
):
    def progress(self, done, total):
        if done >= total / 3:  # the first case's chunk is written (done counts steps)
            os.kill(os.getpid(), signum)

    monkeypatch.setattr(sweep_command.ProgressBar, "__call__", progress)
    out = tmp_path / "out.csv"
    argv = [a for a in SWEEP if a != "--quiet"]
    # Python's own Ctrl-C handler, as a terminal's program has it (a shell's background job
    # starts with SIGINT ignored, and pytest inherits that)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        status, _, err = run([*argv, "--chunk-size", "1", "-o", out], capfd)
    finally:
        signal.signal(signal.SIGINT, previous)
    one_line(status, err, f"twowheel-mj: {word}; ", "holds the 1 finished rows of 3; --resume",
             code=code)  # fmt: skip
    assert len(out.read_text().splitlines()) == 2

    assert not outputs._HELD  # the sweep let go of its lock


def test_a_resume_from_a_truncated_parquet_file_is_refused_naming_it(tmp_path, capfd):
    pytest.importorskip("pyarrow")
    out = tmp_path / "out.parquet"
    assert main([*SWEEP, "-o", str(out)]) == 0
    out.write_bytes(out.read_bytes()[:-100])  # the footer cut off
    before = files(tmp_path)
    status, _, err = run([*SWEEP, "-o", out, "--resume"], capfd)
    one_line(status, err, f"'{out}'")
    assert files(tmp_path) == before


# A sweep measures each chunk's runs on a thread of its own while the next chunk runs
# (`sweep._run_here`): whatever stops it, every chunk whose runs finished is taken, in order.
# The runs and their measuring are faked; the first was planted with the chunk's runs dropped
# while the measuring of the one before was awaited (it failed: chunk [2, 3] lost).


def _pipelined(monkeypatch, run_cases, measure):
    from twowheel_mj.study import sweep

    monkeypatch.setattr(sweep, "run_cases", run_cases)
    monkeypatch.setattr(sweep, "_keyed_rows", measure)
    taken = []
    chunks = [[0, 1], [2, 3], [4, 5]]
    with pytest.raises(BaseException) as stopped:
        sweep._run_here(list(range(6)), chunks, lambda chunk, rows: taken.append((chunk, rows)),
                        5, 1, 10, None, lambda chunk: (0, len(chunk), 6))  # fmt: skip
    return stopped.value, taken


def test_a_ctrl_c_while_a_chunk_is_measured_keeps_the_chunk_that_ran_after_it(monkeypatch):
    import _thread
    import threading
    import time

    second_ran = threading.Event()

    def run_cases(cases, **kwargs):
        if cases[0] == 2:
            second_ran.set()
        return [f"run {case}" for case in cases]

    def measure(runs, record_every):
        if runs[0] == "run 0":  # the main thread is waiting for these rows by now
            second_ran.wait(10)
            time.sleep(0.2)
            _thread.interrupt_main()
            time.sleep(0.2)
        return [{"run": run} for run in runs]

    stopped, taken = _pipelined(monkeypatch, run_cases, measure)
    assert isinstance(stopped, KeyboardInterrupt)
    assert [chunk for chunk, _ in taken] == [[0, 1], [2, 3]]
    assert taken[1][1] == [{"run": "run 2"}, {"run": "run 3"}]


def test_a_chunk_that_fails_to_run_keeps_the_chunk_measured_before_it(monkeypatch):
    def run_cases(cases, **kwargs):
        if cases[0] == 2:
            raise MemoryError("chunk 2 does not fit")
        return [f"run {case}" for case in cases]

    stopped, taken = _pipelined(monkeypatch, run_cases, lambda runs, every: list(runs))
    assert isinstance(stopped, MemoryError)
    assert taken == [([0, 1], ["run 0", "run 1"])]


def test_a_measuring_that_fails_raises_and_keeps_the_chunks_after_it(monkeypatch):
    def measure(runs, record_every):
        if runs[0] == "run 0":
            raise ValueError("the metrics of chunk 0 failed")
        return list(runs)

    stopped, taken = _pipelined(
        monkeypatch, lambda cases, **kwargs: [f"run {case}" for case in cases], measure
    )
    assert isinstance(stopped, ValueError) and "chunk 0" in str(stopped)
    assert taken == [([2, 3], ["run 2", "run 3"])]  # the one that had run when it surfaced


def test_a_second_ctrl_c_keeps_the_chunks_in_their_order(monkeypatch):
    # The third chunk is interrupted (a sweep's Ctrl-C, its finished runs kept) while the
    # second is still measured, and a second Ctrl-C lands in that wait: the chunks are taken
    # in their order all the same (planted: the interrupted chunk taken before the one still
    # measured; this test failed with [0, 1], [4, 5], [2, 3]).
    import _thread
    import time

    from twowheel_mj.study.sweep import SweepInterrupted

    def run_cases(cases, **kwargs):
        if cases[0] == 4:
            raise SweepInterrupted([f"run {case}" for case in cases[:1]])
        return [f"run {case}" for case in cases]

    def measure(runs, record_every):
        if runs and runs[0] == "run 2":
            time.sleep(0.2)
            _thread.interrupt_main()
            time.sleep(0.2)
        return list(runs)

    stopped, taken = _pipelined(monkeypatch, run_cases, measure)
    assert isinstance(stopped, KeyboardInterrupt)
    assert [chunk for chunk, _ in taken] == [[0, 1], [2, 3], [4, 5]]
    assert taken[2][1] == ["run 4"]
