"""A sweep's output file, written chunk by chunk so that nothing finished is lost.

While a sweep runs, every finished chunk of rows is written whole to its own file in a folder
beside the output, ``NAME.parts/part-000001.csv`` (or ``.parquet``), under a temporary name that
is renamed when complete (`twowheel_mj.utils.outputs.writing`): a crash, a lost worker, Ctrl-C or
``kill -9`` can cost only the chunks still running. When the sweep ends, or is interrupted, the
parts and any rows already in the output are assembled into ``NAME`` (again written whole, then
renamed) in the order of the cases, and the folder is removed. A sweep killed before that keeps
its parts folder; ``resume`` reads it.

Rows are matched by their ``case_key`` column, a digest of the case's full parameter set
(`twowheel_mj.study.sweep.case_key`), never by row number: a resumed sweep skips exactly the cases
whose rows exist, whatever order or grid they came from, and rows of other cases are kept
after the grid's own.

CSV is the table's own text (`twowheel_mj.study.sweep.SweepResult.to_csv`); Parquet needs pyarrow
(``pip install 'twowheel-mj[cluster]'``), with numbers as float64 and names as strings.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from twowheel_mj.utils.outputs import atomic_write, check_output_file, created_folder

__all__ = ["KEY_COLUMN", "PARTS_SUFFIX", "SweepStore", "format_value", "require_pyarrow"]

KEY_COLUMN = "case_key"
"""The column that identifies a row's case (a digest of its full parameter set)."""

PARTS_SUFFIX = ".parts"
"""Folder of finished chunks beside the output: ``results.csv`` -> ``results.csv.parts``."""


def format_value(value: Any) -> str:
    """A cell as CSV text: floats round-trip (``repr``, 17 significant digits), tuples as
    space-separated numbers."""
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value)
    return repr(value) if isinstance(value, float) else str(value)


def csv_text(columns: Sequence[str], rows: Iterable[Mapping[str, Any]], *, header: bool) -> str:
    """Rows as CSV text, the header first when asked."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if header:
        writer.writerow(columns)
    for row in rows:
        writer.writerow([format_value(row[name]) for name in columns])
    return buffer.getvalue()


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
        self.text_columns = frozenset(text_columns) | {KEY_COLUMN}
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
            p for p in self.parts.iterdir()
            if p.suffix == self.suffix and p.name.startswith("part-")  # temporaries start "."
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
        with open(source, newline="") as stream:
            return tuple(next(csv.reader(stream), ()))

    def _read_cells(self, source: Path) -> list[list[str]]:
        """A CSV file's rows (header left out) as text cells."""
        with open(source, newline="") as stream:
            rows = list(csv.reader(stream))
        return rows[1:]

    def stored_keys(self) -> set[str]:
        """The case keys of every row already stored (the output when resuming, and parts)."""
        keys: set[str] = set()
        for source in self._sources:
            if self.parquet:
                _, parquet = require_pyarrow()
                column = parquet.read_table(source, columns=[KEY_COLUMN])[KEY_COLUMN]
                keys.update(column.to_pylist())
            else:
                at = self.columns.index(KEY_COLUMN)
                keys.update(cells[at] for cells in self._read_cells(source))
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
        for cells in self._read_cells(source):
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
        order, then any others as found; remove the parts folder. Returns the rows written."""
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

    def _ordered(self, keys: Sequence[str], order: Sequence[str]) -> list[int]:
        """Indices into ``keys`` (the first row of each key): those of ``order``, in its order,
        then the others as found."""
        first: dict[str, int] = {}
        for i, key in enumerate(keys):
            first.setdefault(key, i)
        wanted = set(order)
        ours = [k for k in order if k in first]  # a case given twice has its row twice
        others = [k for k in first if k not in wanted]
        return [first[k] for k in (*ours, *others)]

    def _finish_csv(self, sources: list[Path], order: Sequence[str]) -> int:
        cells = [row for source in sources for row in self._read_cells(source)]
        at = self.columns.index(KEY_COLUMN)
        picked = self._ordered([row[at] for row in cells], order)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.columns)
        writer.writerows(cells[i] for i in picked)  # the parts' own text, cell for cell
        atomic_write(self.path, buffer.getvalue().encode())
        return len(picked)

    def _finish_parquet(self, sources: list[Path], order: Sequence[str]) -> int:
        pyarrow, parquet = require_pyarrow()
        table = pyarrow.concat_tables(parquet.read_table(source) for source in sources)
        picked = self._ordered(table[KEY_COLUMN].to_pylist(), order)
        atomic_write(self.path, self._parquet_bytes(table.take(pyarrow.array(picked))))
        return len(picked)
