"""A sweep's output file, written chunk by chunk so that nothing finished is lost.

While a sweep runs, every finished chunk of rows is written whole to its own file in a folder
beside the output, ``NAME.parts/part-000001.csv`` (or ``.parquet``), under a temporary name that
is renamed when complete (`twowheel_mj.utils.outputs.writing`): a crash, a lost worker, Ctrl-C or
``kill -9`` can cost only the chunks still running. When the sweep ends, or is interrupted, the
parts and any rows already in the output are assembled into ``NAME`` (again written whole, then
renamed) in the order of the cases, and the folder is removed. A sweep killed before that keeps
its parts folder; ``resume`` reads it.

A store holds the output's write lock (`twowheel_mj.utils.outputs.locked`) from its making to
`close`: a second sweep on the same output is refused, naming the first.

Resuming trusts a stored row only if it is whole (every cell, a line end, numbers that parse, a
16-digit key) and, for a case of this sweep, its parameters are the case's: anything else is
refused in one line naming the file and the line, before any run, and nothing is rewritten.
The output is assembled by streaming: a pass records where each row is (8-byte key, file,
offset), a second copies the rows' own text in order, so memory grows by ~30 bytes a row,
never by the rows' cells.

Rows are matched by their ``case_key`` column, a digest of the case's full parameter set
(`twowheel_mj.study.sweep.case_key`), never by row number: a resumed sweep skips exactly the cases
whose rows exist, whatever order or grid they came from, and rows of other cases are kept
after the grid's own.

CSV is the table's own text (`twowheel_mj.study.sweep.SweepResult.to_csv`); Parquet needs pyarrow
(``pip install 'twowheel-mj[cluster]'``), with numbers as float64 and names as strings.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import re
import shutil
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from twowheel_mj.utils.outputs import (
    atomic_write,
    check_output_file,
    created_folder,
    locked,
    writing,
)

__all__ = ["KEY_COLUMN", "PARTS_SUFFIX", "SweepStore", "format_value", "require_pyarrow"]

KEY_COLUMN = "case_key"
"""The column that identifies a row's case (a digest of its full parameter set)."""

PARTS_SUFFIX = ".parts"
"""Folder of finished chunks beside the output: ``results.csv`` -> ``results.csv.parts``."""


def format_value(value: Any) -> str:
    """A cell as CSV text: floats round-trip (``str`` is the shortest text that reads back as
    the same float, a numpy float's too), tuples as space-separated numbers."""
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value)
    return str(value)


def csv_text(columns: Sequence[str], rows: Iterable[Mapping[str, Any]], *, header: bool) -> str:
    """Rows as CSV text, the header first when asked."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if header:
        writer.writerow(columns)
    for row in rows:
        writer.writerow([format_value(row[name]) for name in columns])
    return buffer.getvalue()


_KEY = re.compile(r"^[0-9a-f]{16}$")
"""A case key as `twowheel_mj.study.sweep.case_key` writes it."""

Expected = Callable[[str], Mapping[str, Any] | None]
"""A case key -> the parameter cells its row must hold (None: not a case of this sweep)."""


def _number(cell: str) -> int | float:
    """A number cell as written (`format_value`): an int's digits, or a float's repr."""
    try:
        return int(cell)
    except ValueError:
        return float(cell)


def require_pyarrow():
    """``pyarrow`` and ``pyarrow.parquet``, or an ImportError that names the extra."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise ImportError(
            "Parquet output needs pyarrow: pip install 'twowheel-mj[cluster]' (or write .csv)"
        ) from None
    return pyarrow, pyarrow.parquet


class SweepStore:
    """The output of one sweep: finished chunks as part files, assembled at the end.

    Args:
      path: the output file; ``.parquet`` writes Parquet, any other name CSV.
      columns: the table's columns, `KEY_COLUMN` among them.
      text_columns: the columns that hold names (strings in Parquet; the others are float64).
      resume: keep the rows already in ``path`` and its parts folder (their cases are skipped);
        without it an existing ``path`` is replaced when the sweep ends.

    Raises:
      ValueError: ``path`` cannot be written (`check_output_file`); a parts folder of an
        interrupted sweep exists and ``resume`` is off; or, resuming, the stored rows have other
        columns than this sweep's.
      ImportError: Parquet without pyarrow.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        columns: Sequence[str],
        *,
        text_columns: Iterable[str] = (),
        resume: bool = False,
    ):
        self.path = check_output_file(path)
        self.columns = tuple(columns)
        if KEY_COLUMN not in self.columns:
            raise ValueError(f"a sweep store needs a {KEY_COLUMN!r} column")
        self._lock = contextlib.ExitStack()
        self._lock.enter_context(locked(self.path, what="sweep output"))
        try:
            self._open(text_columns, resume)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Let go of the output's write lock (the files stay as they are)."""
        self._lock.close()

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _open(self, text_columns: Iterable[str], resume: bool) -> None:
        self.stopped = 0
        """Rows of the assembled output whose ``status`` is not ``"ok"`` (after `finish`)."""
        self._index = {name: i for i, name in enumerate(self.columns)}
        self._key_at = self._index[KEY_COLUMN]
        self.text_columns = frozenset(text_columns) | {KEY_COLUMN}
        self._number_at = [i for i, n in enumerate(self.columns) if n not in self.text_columns]
        self.parquet = self.path.suffix.lower() == ".parquet"
        self.suffix = ".parquet" if self.parquet else ".csv"
        if self.parquet:
            require_pyarrow()
        self.parts = self.path.with_name(self.path.name + PARTS_SUFFIX)
        if self.parts.exists() and not self.parts.is_dir():
            raise ValueError(f"{str(self.parts)!r} is in the way of the sweep's parts folder")
        found = self._part_files()
        if found and not resume:
            raise ValueError(
                f"{str(self.parts)!r} holds {len(found)} finished chunks of an interrupted sweep:"
                " pass --resume (resume=True) to finish it, or delete the folder"
            )
        self._sources = ([self.path] if resume and self.path.exists() else []) + found
        for source in self._sources:
            stored = self._read_columns(source)
            if stored != self.columns:
                extra = sorted(set(stored) ^ set(self.columns))
                raise ValueError(
                    f"{str(source)!r} holds a table with other columns than this sweep's "
                    f"(differing: {', '.join(extra) or 'their order'}); write to a new file"
                )
        self._count = max((int(p.stem.split("-")[-1]) for p in found), default=0)

    # -- reading ---------------------------------------------------------------------------

    def _part_files(self) -> list[Path]:
        if not self.parts.is_dir():
            return []
        return sorted(
            p for p in self.parts.iterdir()  # temporaries start "."; other names are not ours
            if p.suffix == self.suffix and re.fullmatch(r"part-\d{1,12}", p.stem)
        )  # fmt: skip

    def _read_columns(self, source: Path) -> tuple[str, ...]:
        if self.parquet:
            _, parquet = require_pyarrow()
            try:
                return tuple(parquet.read_schema(source).names)
            except Exception as error:  # pyarrow's own errors: not Parquet, truncated
                raise ValueError(
                    f"{str(source)!r} is not a readable Parquet file: {error}"
                ) from None
        if os.path.getsize(source) == 0:
            raise ValueError(f"cannot resume from {str(source)!r}: the file is empty")
        for _, cells in self._csv_rows(source):
            return tuple(cells)
        return ()

    def _csv_rows(self, source: Path, offsets: bool = False) -> Iterator[tuple[int, Any]]:
        """(line number, cells) of a CSV file, the header first; with ``offsets``, (line
        number, (byte offset, cells)). A line that is not whole (no line end), not UTF-8 or not
        CSV, or a cell holding a line break, is refused naming the line."""
        at = {"number": 0}  # and "offset", set with each line before it is read

        def lines() -> Iterator[str]:
            with open(source, "rb") as stream:
                offset = 0
                for raw in stream:
                    at["number"] += 1
                    at["offset"] = offset
                    offset += len(raw)
                    try:
                        text = raw.decode("utf-8")
                    except UnicodeDecodeError:  # (a binary file: say so, not "cut short")
                        raise ValueError(
                            self._refusal(source, at["number"], "is not UTF-8 text")
                        ) from None
                    if not raw.endswith(b"\n"):
                        raise ValueError(self._refusal(source, at["number"], "is cut short "
                                                       "(no line end)"))  # fmt: skip
                    yield text

        reader = csv.reader(lines())
        previous = 0
        while True:
            try:
                cells = next(reader)
            except StopIteration:
                return
            except csv.Error as error:
                raise ValueError(
                    self._refusal(source, at["number"], f"is not CSV ({error})")
                ) from None
            if at["number"] != previous + 1:  # a quoted cell ran over a line end
                raise ValueError(self._refusal(source, at["number"], "ends a cell that holds a "
                                               "line break"))  # fmt: skip
            previous = at["number"]
            yield previous, ((at["offset"], cells) if offsets else cells)

    def _refusal(self, source: Path, line: int, problem: str, unit: str = "line") -> str:
        return (
            f"cannot resume from {str(source)!r}: {unit} {line} {problem}; nothing was changed "
            "(mend or delete that line, or write to a new file)"
        )

    def _row_problem(self, cells: Sequence[str], expected: Expected | None) -> str | None:
        """What makes a stored row untrustworthy, or None."""
        if len(cells) != len(self.columns):
            return (
                f"has {len(cells)} cells where the header has {len(self.columns)} (a row cut "
                "short or not of this table)"
            )
        key = cells[self._key_at]
        if not _KEY.match(key):
            return f"has {KEY_COLUMN} {key[:40]!r}, not 16 hex digits (a row cut short?)"
        for i in self._number_at:
            try:
                float(cells[i])
            except ValueError:
                return f"has {self.columns[i]} = {cells[i][:40]!r}, not a number"
        wanted = expected(key) if expected is not None else None
        for name, value in (wanted or {}).items():
            if name not in self._index:
                continue
            cell = cells[self._index[name]]
            if name in self.text_columns or isinstance(value, str | tuple):
                same = cell == format_value(value)
            else:
                same = float(cell) == float(value)
            if not same:
                return (
                    f"has {name} = {cell[:40]!r} where its {KEY_COLUMN} {key} is the case of "
                    f"{name} = {format_value(value)} (the key does not match the row)"
                )
        return None

    def stored_keys(self, expected: Expected | None = None) -> set[str]:
        """The case keys of every row already stored (the output when resuming, and parts),
        each row checked first (`expected`: a key -> the parameters its row must hold).

        Raises:
          ValueError: a row that is not whole or whose key does not match it, naming the file
            and the line; nothing is changed.
        """
        keys: set[str] = set()
        for source in self._sources:
            if self.parquet:
                keys.update(self._parquet_keys(source, expected))
                continue
            at = self.columns.index(KEY_COLUMN)
            for number, cells in self._csv_rows(source):
                if number == 1:
                    continue  # the header, checked on opening
                problem = self._row_problem(cells, expected)
                if problem is not None:
                    raise ValueError(self._refusal(source, number, problem))
                keys.add(cells[at])
        return keys

    def _parquet_keys(self, source: Path, expected: Expected | None) -> set[str]:
        pyarrow, parquet = require_pyarrow()
        keys: set[str] = set()
        try:
            stream = parquet.ParquetFile(source)
            schema = stream.schema_arrow
            for name in self.columns:
                kind = schema.field(name).type
                want = pyarrow.string() if name in self.text_columns else pyarrow.float64()
                if kind != want:
                    raise ValueError(
                        f"cannot resume from {str(source)!r}: column {name} is {kind}, not {want}"
                    )
            number = 0
            for batch in stream.iter_batches(batch_size=4096):
                for row in batch.to_pylist():
                    number += 1
                    cells = [format_value(row[name]) for name in self.columns]
                    problem = self._row_problem(cells, expected)
                    if problem is not None:
                        raise ValueError(self._refusal(source, number, problem, "row"))
                    keys.add(row[KEY_COLUMN])
        except ValueError:
            raise
        except Exception as error:  # pyarrow's own errors: truncated, not Parquet
            raise ValueError(f"cannot resume from {str(source)!r}: {error}") from None
        return keys

    def read_rows(self, keys: Iterable[str]) -> dict[str, dict[str, Any]]:
        """The stored rows of these case keys, as the table holds them (numbers as float)."""
        wanted = set(keys)
        found: dict[str, dict[str, Any]] = {}
        for source in self._all_sources():
            for row in self._rows_of(source):
                key = row[KEY_COLUMN]
                if key in wanted and key not in found:
                    found[key] = row
        return found

    def _all_sources(self) -> list[Path]:
        return [*self._sources, *(p for p in self._part_files() if p not in self._sources)]

    def _rows_of(self, source: Path) -> Iterable[dict[str, Any]]:
        if self.parquet:
            _, parquet = require_pyarrow()
            yield from parquet.read_table(source).to_pylist()
            return
        for number, cells in self._csv_rows(source):
            if number > 1:
                yield {
                    name: cell if name in self.text_columns else _number(cell)
                    for name, cell in zip(self.columns, cells, strict=True)
                }

    # -- writing ---------------------------------------------------------------------------

    def write_chunk(self, rows: Sequence[Mapping[str, Any]]) -> None:
        """Write one chunk's rows as a new part file, whole or not at all."""
        if not rows:
            return
        # the first chunk makes the folder; it goes again if that chunk cannot be written
        with created_folder(self.parts, what="sweep parts folder"):
            self._count += 1
            target = self.parts / f"part-{self._count:06d}{self.suffix}"
            if self.parquet:
                atomic_write(target, self._parquet_bytes(self._arrow(rows)))
            else:
                atomic_write(target, csv_text(self.columns, rows, header=True).encode())

    def _parquet_bytes(self, table) -> bytes:
        pyarrow, parquet = require_pyarrow()
        sink = pyarrow.BufferOutputStream()
        parquet.write_table(table, sink)
        return sink.getvalue().to_pybytes()

    def _arrow(self, rows: Sequence[Mapping[str, Any]]):
        pyarrow, _ = require_pyarrow()
        arrays = {}
        for name in self.columns:
            if name in self.text_columns:
                values, kind = [format_value(r[name]) for r in rows], pyarrow.string()
            else:
                values, kind = [float(r[name]) for r in rows], pyarrow.float64()
            arrays[name] = pyarrow.array(values, kind)
        return pyarrow.table(arrays)

    def finish(self, order: Sequence[str]) -> int:
        """Assemble every stored row into the output, the keys of ``order`` first and in that
        order, then any others as found; remove the parts folder. Returns the rows written.

        The counts of `stopped` (rows whose ``status`` is not ``"ok"``) are kept."""
        sources = self._all_sources()
        if not sources:
            shutil.rmtree(self.parts, ignore_errors=True)  # made for a chunk that never came
            return 0
        if self.parquet:
            count = self._finish_parquet(sources, order)
        else:
            count = self._finish_csv(sources, order)
        shutil.rmtree(self.parts, ignore_errors=True)
        self._sources = [self.path]
        return count

    def _finish_csv(self, sources: list[Path], order: Sequence[str]) -> int:
        at = self.columns.index(KEY_COLUMN)
        status = self.columns.index("status") if "status" in self.columns else None
        keys, files, offsets, stopped = [], [], [], []
        for index, source in enumerate(sources):  # pass 1: where each row is, 8 bytes a key
            found, places, flags = [], [], []
            for number, (offset, cells) in self._csv_rows(source, offsets=True):
                if number == 1:
                    continue
                found.append(int(cells[at], 16))
                places.append(offset)
                flags.append(status is not None and cells[status] != "ok")
            keys.append(np.array(found, dtype=np.uint64))
            files.append(np.full(len(found), index, dtype=np.int32))
            offsets.append(np.array(places, dtype=np.int64))
            stopped.append(np.array(flags, dtype=bool))
        picked = _ordered_rows(np.concatenate(keys), order)
        files_all, offsets_all = np.concatenate(files), np.concatenate(offsets)
        self.stopped = int(np.count_nonzero(np.concatenate(stopped)[picked]))
        with writing(self.path, what="sweep output") as temporary, open(temporary, "wb") as out:
            text = io.StringIO()
            csv.writer(text, lineterminator="\n").writerow(self.columns)
            out.write(text.getvalue().encode())
            handles: dict[int, Any] = {}
            try:
                for i in picked:  # pass 2: each row's own bytes, in order
                    index = int(files_all[i])
                    if index not in handles:
                        if len(handles) >= 16:  # parts are read in runs: keep a few open
                            handles.pop(next(iter(handles))).close()
                        handles[index] = open(sources[index], "rb")
                    stream = handles[index]
                    stream.seek(int(offsets_all[i]))
                    out.write(stream.readline())
            finally:
                for stream in handles.values():
                    stream.close()
        return len(picked)

    def _finish_parquet(self, sources: list[Path], order: Sequence[str]) -> int:
        pyarrow, parquet = require_pyarrow()
        table = pyarrow.concat_tables(parquet.read_table(source) for source in sources)
        keys = (int(key, 16) for key in table[KEY_COLUMN].to_pylist())
        picked = _ordered_rows(np.fromiter(keys, dtype=np.uint64, count=len(table)), order)
        if "status" in self.columns:
            statuses = table["status"].to_pylist()
            self.stopped = sum(statuses[i] != "ok" for i in picked)
        atomic_write(self.path, self._parquet_bytes(table.take(pyarrow.array(picked))))
        return len(picked)


def _ordered_rows(keys: np.ndarray, order: Sequence[str]) -> np.ndarray:
    """Indices into ``keys`` (64-bit case keys, the first row of each): those of ``order`` in
    its order (a key given twice, twice), then the others as found."""
    unique, first = np.unique(keys, return_index=True)
    wanted = np.fromiter((int(key, 16) for key in order), dtype=np.uint64, count=len(order))
    at = np.minimum(np.searchsorted(unique, wanted), max(len(unique) - 1, 0))
    hit = unique[at] == wanted if len(unique) else np.zeros(len(wanted), dtype=bool)
    ours = first[at[hit]]
    others = np.sort(first[~np.isin(unique, wanted)])
    return np.concatenate([ours, others]).astype(np.int64)
