"""`twowheel_mj.study.sweep_store.SweepStore` on its own, with hand-made rows (no physics): the
parts, the assembly in the cases' order, resume, and its refusals, in CSV and Parquet."""

from __future__ import annotations

import csv

import pytest

from twowheel_mj.study.sweep_store import KEY_COLUMN, SweepStore, csv_text, format_value

COLUMNS = ("case_key", "v_left", "cone", "radius")


def _row(key: str, v: float, cone: str = "elliptic") -> dict:
    return {"case_key": key, "v_left": v, "cone": cone, "radius": v / 3}


def _key(i: int) -> str:
    """A case key as `sweep.case_key` writes them: 16 hex digits."""
    return f"{0xC0FFEE00 + i:016x}"


ROWS = [_row(_key(i), 0.5 * i, "pyramidal" if i % 2 else "elliptic") for i in range(6)]
ORDER = [row["case_key"] for row in ROWS]
K0, K1, K2, K3, K4, K5 = ORDER


def _store(path, **kwargs):
    return SweepStore(path, COLUMNS, text_columns=("cone",), **kwargs)


def test_format_value_round_trips_floats_and_joins_tuples():
    assert format_value(0.1 + 0.2) == "0.30000000000000004"  # repr: every digit kept
    assert format_value((1.0, 2)) == "1.0 2"
    assert format_value(3) == "3" and format_value("x") == "x"
    assert csv_text(["a", "b"], [{"a": 1.5, "b": "z"}], header=True) == "a,b\n1.5,z\n"
    assert csv_text(["a"], [{"a": 1}], header=False) == "1\n"


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_chunks_are_parts_then_one_file_in_the_cases_order(tmp_path, suffix):
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")  # the test extra installs it
    out = tmp_path / f"map{suffix}"
    store = _store(out)
    assert store.parquet == (suffix == ".parquet")
    store.write_chunk(ROWS[3:])  # finished first
    store.write_chunk([])  # an empty chunk writes nothing
    store.write_chunk(ROWS[:3])
    parts = sorted(p.name for p in (tmp_path / f"map{suffix}.parts").iterdir())
    assert parts == [f"part-000001{suffix}", f"part-000002{suffix}"]
    assert store.stored_keys() == set()  # not resuming: the parts are this run's, not stored
    assert store.read_rows([K4, K0, _key(99)]) == {K4: ROWS[4], K0: ROWS[0]}
    assert store.finish(ORDER) == 6
    assert not (tmp_path / f"map{suffix}.parts").exists()
    resumed = _store(out, resume=True)
    assert resumed.stored_keys() == set(ORDER)
    assert list(resumed.read_rows(ORDER).values()) == ROWS  # numbers as numbers, names as text
    if suffix == ".csv":
        with out.open(newline="") as stream:
            cells = list(csv.reader(stream))
        assert cells[0] == list(COLUMNS)
        assert [c[0] for c in cells[1:]] == ORDER
        assert cells[2] == [K1, "0.5", "pyramidal", repr(0.5 / 3)]


def test_rows_of_other_cases_follow_the_grids_own(tmp_path):
    out = tmp_path / "map.csv"
    store = _store(out)
    store.write_chunk([ROWS[5], ROWS[1], ROWS[0]])
    assert store.finish([K0, K1]) == 3
    with out.open(newline="") as stream:
        assert [c[0] for c in list(csv.reader(stream))[1:]] == [K0, K1, K5]
    assert _store(tmp_path / "empty.csv").finish(ORDER) == 0  # nothing stored, nothing written
    assert not (tmp_path / "empty.csv").exists()


def test_resume_reads_the_output_and_the_parts_of_an_interrupted_sweep(tmp_path):
    out = tmp_path / "map.csv"
    first = _store(out)
    first.write_chunk(ROWS[:2])
    first.finish(ORDER)
    killed = _store(out, resume=True)  # a second run, killed after one chunk: no finish
    killed.write_chunk(ROWS[2:4])
    with pytest.raises(ValueError, match=r"map\.csv\.parts' holds 1 finished chunks of an "
                       r"interrupted sweep: pass --resume \(resume=True\) to finish it, or "
                       r"delete the folder$"):  # fmt: skip
        _store(out)
    again = _store(out, resume=True)
    assert again.stored_keys() == {K0, K1, K2, K3}
    again.write_chunk(ROWS[4:])
    parts = sorted(p.name for p in (tmp_path / "map.csv.parts").iterdir())
    assert parts == ["part-000001.csv", "part-000002.csv"]  # numbering goes on from the parts
    assert again.finish(ORDER) == 6
    with out.open(newline="") as stream:
        assert [c[0] for c in list(csv.reader(stream))[1:]] == ORDER
    # Not resuming, the output is replaced when the sweep ends.
    fresh = _store(out)
    assert fresh.stored_keys() == set()
    fresh.write_chunk(ROWS[:1])
    assert fresh.finish(ORDER) == 1


def test_the_store_refuses_what_it_cannot_keep(tmp_path):
    with pytest.raises(ValueError, match=r"^a sweep store needs a 'case_key' column$"):
        SweepStore(tmp_path / "a.csv", ("v_left",))
    (tmp_path / "b.csv.parts").write_text("a file")
    with pytest.raises(ValueError, match=r"b\.csv\.parts' is in the way of the sweep's parts"):
        _store(tmp_path / "b.csv")
    other = tmp_path / "c.csv"
    other.write_text(f"case_key,speed\n{K0},1.0\n")
    with pytest.raises(ValueError, match=r"c\.csv' holds a table with other columns than this "
                       r"sweep's \(differing: cone, radius, speed, v_left\)"):  # fmt: skip
        _store(other, resume=True)
    reordered = tmp_path / "d.csv"
    reordered.write_text("v_left,case_key,cone,radius\n")
    with pytest.raises(ValueError, match=r"differing: their order"):
        _store(reordered, resume=True)
    assert KEY_COLUMN == "case_key"


def test_parquet_keeps_numbers_as_float64_and_names_as_strings(tmp_path):
    pyarrow = pytest.importorskip("pyarrow")
    from pyarrow import parquet

    out = tmp_path / "map.PARQUET"  # the suffix in any case
    store = _store(out)
    assert store.parquet and store.suffix == ".parquet"
    store.write_chunk(ROWS)
    store.finish(ORDER)
    table = parquet.read_table(out)
    assert table.schema.field("v_left").type == pyarrow.float64()
    assert table.schema.field("cone").type == pyarrow.string()
    assert table.schema.field("case_key").type == pyarrow.string()
    assert table.to_pylist() == ROWS
    bad = tmp_path / "bad.parquet"
    bad.write_text("not parquet")
    with pytest.raises(ValueError, match=r"bad\.parquet' is not a readable Parquet file"):
        _store(bad, resume=True)


def test_the_output_is_the_tables_own_text(tmp_path):
    """Assembled from the parts cell for cell, with the parts' Unix line ends."""
    out = tmp_path / "map.csv"
    store = _store(out)
    store.write_chunk(ROWS[:2])
    store.finish(ORDER)
    assert out.read_bytes() == csv_text(COLUMNS, ROWS[:2], header=True).encode()
    assert b"\r" not in out.read_bytes()


def test_an_empty_output_is_refused_naming_it(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(ValueError, match=r"empty\.csv'"):  # a one-line error naming it
        _store(empty, resume=True)


def test_parquet_without_pyarrow_names_the_extra(tmp_path, monkeypatch):
    import sys

    from twowheel_mj.study.sweep_store import require_pyarrow

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now raises ImportError
    message = r"^Parquet output needs pyarrow: pip install 'twowheel-mj\[cluster\]' \(or write"
    with pytest.raises(ImportError, match=message):
        require_pyarrow()
    with pytest.raises(ImportError, match=message):
        _store(tmp_path / "map.parquet")


def test_only_finished_parts_count_and_the_folder_always_goes(tmp_path):
    """A temporary (".part-...") or another file in the parts folder is not a part; finishing
    removes the folder, also when it holds no part (made for a chunk that never came) or does
    not exist (a resume with nothing left to run)."""
    out = tmp_path / "map.csv"
    parts = tmp_path / "map.csv.parts"
    parts.mkdir()
    (parts / ".part-000001.csv").write_text("half a chunk")
    (parts / "part-000002.txt").write_text("not a part")
    (parts / "notes.csv").write_text("not a part either")
    store = _store(out)  # no finished part: not an interrupted sweep
    assert store.stored_keys() == set()
    assert store.finish(ORDER) == 0 and not parts.exists() and not out.exists()
    store = _store(out)
    store.write_chunk(ROWS)
    store.finish(ORDER)
    resumed = _store(out, resume=True)
    assert resumed.stored_keys() == set(ORDER)
    assert resumed.finish(ORDER) == 6 and not parts.exists()


STATUS_COLUMNS = ("case_key", "v_left", "status")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_the_rows_not_ok_are_counted_once_each(tmp_path, suffix):
    """`stopped`: the assembled rows whose status is not "ok" (a row stored twice, once)."""
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    rows = [
        {"case_key": key, "v_left": 0.5, "status": status}
        for key, status in zip(ORDER, ["ok", "slid", "ok", "ok", "fell", "ok"], strict=True)
    ]
    with SweepStore(tmp_path / f"s{suffix}", STATUS_COLUMNS, text_columns=("status",)) as store:
        assert store.stopped == 0  # before any finish
        store.write_chunk(rows)
        store.write_chunk(rows[1:2])  # K1 again: its first row is the one assembled
        assert store.finish(ORDER) == 6
        assert store.stopped == 2  # (and 4 ok)
    with _store(tmp_path / f"n{suffix}") as store:  # no status column: none stopped
        store.write_chunk(ROWS)
        assert store.finish(ORDER) == 6 and store.stopped == 0


def test_many_parts_are_assembled_with_a_few_files_open_at_once(tmp_path):
    """Twenty parts of two rows, the order taking each part's first row, then each second: the
    first parts are closed (at most 16 open) and opened again."""
    keys = [_key(i) for i in range(40)]
    rows = [_row(key, float(i)) for i, key in enumerate(keys)]
    out = tmp_path / "map.csv"
    with _store(out) as store:
        for i in range(20):
            store.write_chunk([rows[i], rows[i + 20]])
        assert store.finish(keys) == 40
    assert out.read_bytes() == csv_text(COLUMNS, rows, header=True).encode()


def test_keys_over_two_to_the_63_keep_every_digit(tmp_path):
    """Keys above 2**63 (8-byte unsigned), beside small ones and an empty part: no key is
    rounded into its neighbour (a float64 holds 53 bits)."""
    high = [f"{0xFFFFFFFFFFFFFF00 + i:016x}" for i in range(4)]
    low = [_key(i) for i in range(2)]
    order = [high[2], low[1], high[0], high[3], low[0], high[1]]
    out = tmp_path / "map.csv"
    out.write_text(",".join(COLUMNS) + "\n")  # a stored output with no row
    with _store(out, resume=True) as store:
        store.write_chunk([_row(k, 1.0) for k in low])
        store.write_chunk([_row(k, 2.0) for k in high])
        assert store.finish(order) == 6
    with out.open(newline="") as stream:
        assert [c[0] for c in list(csv.reader(stream))[1:]] == order


def test_format_value_writes_a_numpy_float_as_its_number():
    import numpy as np

    assert format_value(np.float64(0.1)) == "0.1"  # not "np.float64(0.1)" (its repr)
