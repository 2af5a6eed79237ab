"""What `twowheel_mj.study.sweep_store.SweepStore` trusts when resuming, on hand-written files (no
physics): each refusal's whole message (the file, the line or row, the problem), the checks of a
row against its case's parameters, in CSV and Parquet, and the messages that name the store's own
outputs (the output's lock, the parts folder, the output in the way at the end)."""

from __future__ import annotations

import os

import pytest

from twowheel_mj.study.sweep_store import SweepStore

COLUMNS = ("case_key", "v_left", "cone", "radius")
HEADER = "case_key,v_left,cone,radius\n"
K0, K1, K2 = (f"{0xC0FFEE00 + i:016x}" for i in range(3))
GOOD = f"{K0},0.0,elliptic,0.0\n"
TAIL = "; nothing was changed (mend or delete that line, or write to a new file)"
"""How every refusal of a stored row ends (`SweepStore._refusal`)."""


def _store(path, **kwargs):
    return SweepStore(path, COLUMNS, text_columns=("cone",), **kwargs)


def _refused(path, expected=None) -> str:
    """The message of resuming from ``path`` (opening it, then checking its rows)."""
    with pytest.raises(ValueError) as caught, _store(path, resume=True) as store:
        store.stored_keys(expected)
    return str(caught.value)


# --- CSV: rows that are not whole ---------------------------------------------------------

NOT_WHOLE = {
    "cut short": (HEADER + GOOD + f"{K1},0.5,pyr", "line 3 is cut short (no line end)"),
    "not UTF-8": (HEADER + GOOD + "\udcff\udcfe,1\n", "line 3 is not UTF-8 text"),
    "header not UTF-8": ("\udcffcase_key\n", "line 1 is not UTF-8 text"),
    "not CSV": (
        HEADER + GOOD + "x" * 140_000 + "\n",  # over the csv module's field limit (131072)
        "line 3 is not CSV (field larger than field limit (131072))",
    ),
    "a cell over a line end": (
        HEADER + GOOD + f'{K1},0.5,"ellip\ntic",0.0\n',
        "line 4 ends a cell that holds a line break",
    ),
    "too few cells": (
        HEADER + f"{K0},0.0\n",
        "line 2 has 2 cells where the header has 4 (a row cut short or not of this table)",
    ),
    "a key of 50 letters": (  # the message shows its first 40
        HEADER + "z" * 50 + ",0.0,elliptic,0.0\n",
        f"line 2 has case_key {'z' * 40!r}, not 16 hex digits (a row cut short?)",
    ),
    "a number of 50 characters that is not one": (
        HEADER + f"{K0},{'9' * 45}x9999,elliptic,0.0\n",
        f"line 2 has v_left = {'9' * 40!r}, not a number",
    ),
}


@pytest.mark.parametrize("damage", list(NOT_WHOLE))
def test_a_row_that_is_not_whole_is_refused_naming_the_file_and_line(tmp_path, damage):
    text, problem = NOT_WHOLE[damage]
    out = tmp_path / "map.csv"
    out.write_bytes(text.encode("utf-8", "surrogateescape"))
    before = out.read_bytes()
    assert _refused(out) == f"cannot resume from {str(out)!r}: {problem}{TAIL}"
    assert out.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["map.csv"]


def test_an_empty_or_one_byte_output_is_refused_saying_which(tmp_path):
    empty, one = tmp_path / "empty.csv", tmp_path / "one.csv"
    empty.write_text("")
    one.write_text("c")
    assert _refused(empty) == f"cannot resume from {str(empty)!r}: the file is empty"
    assert _refused(one) == (
        f"cannot resume from {str(one)!r}: line 1 is cut short (no line end){TAIL}"
    )


def test_a_header_alone_resumes_to_a_header_alone(tmp_path):
    """An output with no row (a sweep whose rows were all deleted): nothing stored, and the
    assembled output is the header again, whatever the cases asked for."""
    out = tmp_path / "map.csv"
    out.write_text(HEADER)
    with _store(out, resume=True) as store:
        assert store.stored_keys() == set()
        assert store.finish([K0, K1]) == 0 and store.stopped == 0
    assert out.read_text() == HEADER


# --- CSV: rows against their cases' parameters -----------------------------------------------


def _cases(**parameters):
    """An ``expected`` callable: K0's parameters as given, every other key not of the sweep."""
    return {K0: parameters}.get


def test_a_row_whose_key_is_another_cases_is_refused(tmp_path):
    out = tmp_path / "map.csv"
    long_zero = "0." + "0" * 43 + "1"  # a number, 46 characters: the message shows 40
    out.write_text(HEADER + f"{K1},0.5,elliptic,0.0\n{K0},{long_zero},elliptic,0.0\n")
    with _store(out, resume=True) as store:
        assert store.stored_keys() == {K0, K1}  # unchecked: both stored
    # a name that is not a column is passed over; the next one is checked
    message = _refused(out, _cases(speed=3.0, v_left=1.0))
    assert message == (
        f"cannot resume from {str(out)!r}: line 3 has v_left = {long_zero[:40]!r} where its "
        f"case_key {K0} is the case of v_left = 1.0 (the key does not match the row){TAIL}"
    )
    message = _refused(out, _cases(cone="pyramidal"))
    assert message.endswith(
        f"line 3 has cone = 'elliptic' where its case_key {K0} is the case of cone = pyramidal "
        f"(the key does not match the row){TAIL}"
    )


def test_names_compare_as_text_and_numbers_as_numbers(tmp_path):
    out = tmp_path / "map.csv"
    out.write_text(HEADER + f"{K0},0.50,1.50,1.0\n{K1},0.5,1 2,0.0\n")
    # number columns compare as numbers: 0.50 is the case's 0.5, 1.0 its int 1; a tuple in a
    # name column is its numbers' text
    cases = {K0: {"v_left": 0.5, "radius": 1}, K1: {"cone": (1, 2)}}
    with _store(out, resume=True) as store:
        assert store.stored_keys(cases.get) == {K0, K1}
    # a name column compares the text: 1.50 is not the case's 1.5
    assert "has cone = '1.50' where its" in _refused(out, _cases(cone=1.5))


# --- Parquet ---------------------------------------------------------------------------------


def _parquet(path, rows, kinds=None):
    """Rows written as a Parquet file by pyarrow itself (numbers float64, names strings)."""
    pyarrow = pytest.importorskip("pyarrow")
    from pyarrow import parquet

    kinds = {"case_key": pyarrow.string(), "cone": pyarrow.string(), **(kinds or {})}
    arrays = {
        name: pyarrow.array([row[name] for row in rows], kinds.get(name, pyarrow.float64()))
        for name in COLUMNS
    }
    parquet.write_table(pyarrow.table(arrays), path)


def _row(key, v=0.5, cone="elliptic"):
    return {"case_key": key, "v_left": v, "cone": cone, "radius": v / 3}


def test_parquet_rows_are_checked_like_csv_rows_and_counted_from_one(tmp_path):
    out = tmp_path / "map.parquet"
    _parquet(out, [_row(K0), _row("zz"), _row(K1)])
    assert _refused(out) == (
        f"cannot resume from {str(out)!r}: row 2 has case_key 'zz', not 16 hex digits (a row "
        f"cut short?){TAIL}"
    )
    _parquet(out, [_row(K1), _row(K0, v=0.25)])
    message = _refused(out, _cases(v_left=0.5))
    assert message == (
        f"cannot resume from {str(out)!r}: row 2 has v_left = '0.25' where its case_key {K0} "
        f"is the case of v_left = 0.5 (the key does not match the row){TAIL}"
    )


def test_parquet_columns_of_another_type_are_refused(tmp_path):
    pyarrow = pytest.importorskip("pyarrow")
    out = tmp_path / "map.parquet"
    _parquet(out, [{**_row(K0), "v_left": 1}], kinds={"v_left": pyarrow.int64()})
    assert _refused(out) == f"cannot resume from {str(out)!r}: column v_left is int64, not double"


def test_a_parquet_file_with_damaged_pages_is_refused_naming_it(tmp_path):
    """The footer whole (the columns read), the pages overwritten: pyarrow's own error, after
    the file's name, as a ValueError."""
    out = tmp_path / "map.parquet"
    _parquet(out, [_row(K0), _row(K1)])
    data = bytearray(out.read_bytes())
    footer = int.from_bytes(data[-8:-4], "little")  # the last 8 bytes: its length, PAR1
    data[4 : len(data) - 8 - footer] = b"\xff" * (len(data) - 12 - footer)
    out.write_bytes(bytes(data))
    assert _refused(out).startswith(f"cannot resume from {str(out)!r}: ")


def test_parquet_keys_come_from_the_output_and_every_part(tmp_path):
    out = tmp_path / "map.parquet"
    _parquet(out, [_row(K0)])
    (tmp_path / "map.parquet.parts").mkdir()
    _parquet(tmp_path / "map.parquet.parts" / "part-000001.parquet", [_row(K1), _row(K2)])
    with _store(out, resume=True) as store:
        assert store.stored_keys(_cases(v_left=0.5)) == {K0, K1, K2}
        assert store.finish([K2, K1, K0]) == 3 and store.stopped == 0  # no status column


# --- the messages that name the store's own files ---------------------------------------------


def test_an_output_locked_by_another_writer_is_refused_as_the_sweep_output(tmp_path):
    fcntl = pytest.importorskip("fcntl", reason="the write lock is flock, POSIX only")
    out = tmp_path / "map.csv"
    handle = os.open(tmp_path / ".map.csv.lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)  # another open file: refused as another writer's
        with pytest.raises(ValueError, match=rf"^sweep output {str(out)!r} is being written"):
            _store(out)
    finally:
        os.close(handle)


def test_a_parts_folder_made_a_file_during_the_sweep_is_refused_as_such(tmp_path):
    out = tmp_path / "map.csv"
    parts = str(tmp_path / "map.csv.parts")
    with _store(out) as store:
        (tmp_path / "map.csv.parts").write_text("in the way")
        with pytest.raises(ValueError, match=rf"^sweep parts folder {parts!r} exists and is not"):
            store.write_chunk([_row(K0)])


def test_an_output_made_a_folder_during_the_sweep_is_refused_and_the_parts_kept(tmp_path):
    out = tmp_path / "map.csv"
    with _store(out) as store:
        store.write_chunk([_row(K0)])
        out.mkdir()
        with pytest.raises(ValueError, match=rf"^sweep output {str(out)!r} is a folder"):
            store.finish([K0])
    assert os.listdir(tmp_path / "map.csv.parts") == ["part-000001.csv"]
