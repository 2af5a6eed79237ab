"""`twowheel_mj.physics.trajectory.Trajectory` on hand-made samples (no physics): its CSV, npz
and pandas forms column by column, the round trips with every optional field (odometry, sliding,
reference) present or not, the refusals of files that are not trajectories, and each segment's
measured end."""

from __future__ import annotations

import csv
import itertools
import sys

import numpy as np
import pytest

from twowheel_mj.physics.trajectory import (
    CSV_COLUMNS,
    META_COLUMNS,
    ODOMETRY_COLUMNS,
    REFERENCE_COLUMNS,
    SLIDING_COLUMNS,
    Trajectory,
)

N = 5
WIDTHS = {"t": 0, "pose": 3, "left": 2, "right": 2, "com": 3, "v_forward": 0, "yaw_rate": 0,
          "wheel_speed": 2, "wheel_angle": 2, "ctrl": 2, "normal_force": 3, "lift": 2}  # fmt: skip
"""The float fields and their widths (0: one value a sample)."""
OPTIONAL = ("odometry", "sliding", "reference")


def _trajectory(*optional: str, seed: int = 7) -> Trajectory:
    """N samples of made-up numbers (thirds, so 17 digits are needed), the optional fields
    named present."""
    rng = np.random.default_rng(seed)
    fields = {
        name: rng.normal(size=(N, width) if width else N) / 3.0 for name, width in WIDTHS.items()
    }
    fields["t"] = np.arange(N) * 0.002
    extra = {
        "odometry": rng.normal(size=(N, 3)) / 3.0,
        "sliding": rng.random((N, 2)) < 0.5,
        "reference": rng.normal(size=(N, 3)) / 3.0,
    }
    return Trajectory(
        **fields,
        segment=np.array([0, 0, 1, 3, 3]),
        wheel_radius=0.35,
        half_width=1.8,
        timestep=0.002,
        **{name: extra[name] for name in optional},
    )


def _same(a: Trajectory, b: Trajectory) -> None:
    for name in (*WIDTHS, "segment", *OPTIONAL):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.dtype == y.dtype and x.shape == y.shape, name
            np.testing.assert_array_equal(x, y, err_msg=name)  # every digit
    assert (a.wheel_radius, a.half_width, a.timestep) == (b.wheel_radius, b.half_width,
                                                          b.timestep)  # fmt: skip
    assert all(type(v) is float for v in (b.wheel_radius, b.half_width, b.timestep))


COMBINATIONS = [c for k in range(4) for c in itertools.combinations(OPTIONAL, k)]


@pytest.mark.parametrize("optional", COMBINATIONS, ids=lambda c: "+".join(c) or "none")
def test_csv_and_npz_round_trip_every_digit(tmp_path, optional):
    run = _trajectory(*optional)
    run.to_csv(tmp_path / "run.csv")
    _same(run, Trajectory.from_csv(tmp_path / "run.csv"))
    run.to_npz(tmp_path / "run.npz")
    _same(run, Trajectory.from_npz(tmp_path / "run.npz"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.npz"]


def test_csv_columns_in_the_contracts_order_and_17_digits(tmp_path):
    run = _trajectory(*OPTIONAL)
    run.to_csv(tmp_path / "run.csv")
    text = (tmp_path / "run.csv").read_text()
    rows = list(csv.reader(text.splitlines()))
    columns = (*CSV_COLUMNS, *ODOMETRY_COLUMNS, *SLIDING_COLUMNS, *REFERENCE_COLUMNS,
               *META_COLUMNS)  # fmt: skip
    assert rows[0] == list(columns)  # the header is the first line: no comment marker
    assert len(rows) == N + 1 and all(len(row) == len(columns) for row in rows)
    second = dict(zip(columns, rows[2], strict=True))
    assert second["x"] == f"{run.pose[1, 0]:.17g}" and second["t"] == "0.002"
    assert second["y_right"] == f"{run.right[1, 1]:.17g}"
    assert second["normal_force_caster"] == f"{run.normal_force[1, 2]:.17g}"
    assert second["theta_ref"] == f"{run.reference[1, 2]:.17g}"
    assert second["sliding_left"] == ("1" if run.sliding[1, 0] else "0")
    assert second["segment"] == "0"  # an integer's digits
    assert (second["wheel_radius"], second["timestep"]) == ("0.34999999999999998", "0.002")
    assert text.endswith("\n") and "\r" not in text


def test_to_pandas_has_the_csvs_columns_and_integer_flags():
    pandas = pytest.importorskip("pandas")
    run = _trajectory("sliding", "reference")
    frame = run.to_pandas()
    assert list(frame.columns) == [*CSV_COLUMNS, *SLIDING_COLUMNS, *REFERENCE_COLUMNS,
                                   *META_COLUMNS]  # fmt: skip
    assert frame["segment"].tolist() == [0, 0, 1, 3, 3]
    assert pandas.api.types.is_integer_dtype(frame["segment"])
    assert pandas.api.types.is_integer_dtype(frame["sliding_right"])
    assert frame["sliding_right"].tolist() == run.sliding[:, 1].astype(int).tolist()
    np.testing.assert_array_equal(frame["y_ref"], run.reference[:, 1])
    np.testing.assert_array_equal(frame["half_width"], 1.8)
    plain = _trajectory().to_pandas()
    assert list(plain.columns) == [*CSV_COLUMNS, *META_COLUMNS]


def test_to_pandas_without_pandas_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(ImportError, match=r"^to_pandas needs pandas: pip install "
                       r"'twowheel-mj\[pandas\]'$"):  # fmt: skip
        _trajectory().to_pandas()


def test_files_that_are_not_trajectories_are_refused_naming_them(tmp_path):
    missing = tmp_path / "none.csv"
    with pytest.raises(ValueError, match=rf"^trajectory file {str(missing)!r} does not exist$"):
        Trajectory.from_csv(missing)
    with pytest.raises(ValueError, match=rf"^trajectory file {str(missing)!r} does not exist$"):
        Trajectory.from_npz(missing)
    run = _trajectory("odometry")
    run.to_csv(tmp_path / "run.csv")
    header, *rows = (tmp_path / "run.csv").read_text().splitlines()
    for name, bad in [
        ("first.csv", header.replace("t,x,", "time,x,", 1)),  # a contract column renamed
        ("last.csv", header.replace(",timestep", ",step")),  # a constant's column renamed
    ]:
        (tmp_path / name).write_text("\n".join([bad, *rows]) + "\n")
        with pytest.raises(ValueError, match=rf"^{str(tmp_path / name)!r} is not a twowheel-mj "
                           r"trajectory CSV$"):  # fmt: skip
            Trajectory.from_csv(tmp_path / name)
    odd = header.replace("x_odom,y_odom,theta_odom", "x_odom,y_odom,heading")
    (tmp_path / "odd.csv").write_text("\n".join([odd, *rows]) + "\n")
    with pytest.raises(ValueError, match=rf"^{str(tmp_path / 'odd.csv')!r} has unknown columns "
                       r"\['x_odom', 'y_odom', 'heading'\]$"):  # fmt: skip
        Trajectory.from_csv(tmp_path / "odd.csv")
    run.to_npz(tmp_path / "run.npz")
    arrays = dict(np.load(tmp_path / "run.npz"))
    del arrays["lift"], arrays["meta"]
    np.savez(tmp_path / "short.npz", **arrays)
    with pytest.raises(ValueError, match=rf"^{str(tmp_path / 'short.npz')!r} is not a twowheel-mj "
                       r"trajectory: no \['lift', 'meta'\]$"):  # fmt: skip
        Trajectory.from_npz(tmp_path / "short.npz")


def test_a_one_sample_csv_reads_back(tmp_path):
    """One row: `numpy.loadtxt` gives a 1-d row unless told the table has two dimensions."""
    run = _trajectory()
    one = Trajectory(**{**{name: getattr(run, name)[:1] for name in (*WIDTHS, "segment")},
                        "wheel_radius": 0.35, "half_width": 1.8, "timestep": 0.002})  # fmt: skip
    one.to_csv(tmp_path / "one.csv")
    back = Trajectory.from_csv(tmp_path / "one.csv")
    _same(one, back)
    assert len(back) == 1


def test_segment_ends_are_each_segments_last_sample():
    run = _trajectory()  # segments 0, 0, 1, 3, 3: segment 2 got no physics step
    assert len(run) == N
    ends = run.segment_end_indices(5)
    assert ends.tolist() == [1, 2, 2, 4, 4]  # 2 ends where 1 did; 4 (none yet) where 3 did
    assert ends.dtype == int
    assert run.segment_end_indices(1).tolist() == [1]
    assert run.segment_end_indices(0).tolist() == []


def test_a_first_segment_without_samples_ends_at_the_first_sample():
    run = _trajectory()
    shifted = Trajectory(**{**run.__dict__, "segment": np.array([1, 1, 2, 2, 2])})
    assert shifted.segment_end_indices(3).tolist() == [0, 1, 4]


def test_csv_numbers_with_an_exponent_keep_the_lower_case_e(tmp_path):
    run = _trajectory()
    run.lift[1, 0] = 1e-20  # (the samples are made here: changing one is ours to do)
    run.to_csv(tmp_path / "run.csv")
    rows = list(csv.reader((tmp_path / "run.csv").read_text().splitlines()))
    assert rows[2][CSV_COLUMNS.index("lift_left")] == "9.9999999999999995e-21"  # as %.17g


def test_an_npz_with_pickled_objects_is_refused(tmp_path):
    """`from_npz` loads no pickle: a file whose arrays hold Python objects (which unpickling
    could run code from) is an error, not a trajectory."""
    run = _trajectory()
    run.to_npz(tmp_path / "run.npz")
    arrays = dict(np.load(tmp_path / "run.npz"))
    arrays["t"] = np.array([{"not": "numbers"}] * N, dtype=object)
    np.savez(tmp_path / "objects.npz", **arrays)
    with pytest.raises(ValueError, match="allow_pickle"):
        Trajectory.from_npz(tmp_path / "objects.npz")
