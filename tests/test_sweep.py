"""The batched sweep engine against the serial runner, and the sweep CLI."""

from __future__ import annotations

import csv
import io
import sys

import numpy as np
import pytest

from twowheel_mj import cli
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import SimulationError, simulate
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.study import slip, sweep
from twowheel_mj.utils.progress import SweepProgress

TRAJECTORY_FIELDS = (
    "t", "pose", "left", "right", "segment", "com", "v_forward", "yaw_rate", "wheel_speed",
    "wheel_angle", "ctrl", "normal_force", "lift",
)  # fmt: skip


@pytest.fixture(scope="module")
def mixed_cases() -> list[sweep.Case]:
    """Structural and numeric variants in one batch: cone, wheel shape, mass, CoM, kv, mu."""
    grid = {
        "v_left": [2.0, -1.0],
        "v_right": [5.0],
        "friction": [1.0, 0.3],
        "heading": [0.0, 2.5],
        "cone": ["elliptic", "pyramidal"],
    }
    cases = sweep.expand_grid(grid, duration=2.0)
    extra = [
        VehicleParams(wheel_geom="cylinder"),
        VehicleParams(chassis_mass=300.0, com_offset=-0.2),
        VehicleParams(actuator_kv=2000.0, torque_limit=80.0, solref=(0.01, 1.0)),
    ]
    cases += [sweep.Case(1.0, 3.0, 2.0, params, ramp=0.5) for params in extra]
    return cases


def test_batched_trajectories_are_bit_identical_to_simulate(mixed_cases):
    runs = sweep.run_cases(mixed_cases, nthread=2, max_batch=7)  # several batches
    assert len(runs) == len(mixed_cases)
    for run in runs:
        assert run.status == "ok", run.message
        reference = simulate(
            run.case.program(), run.case.params, max_wheel_lift=None, profile="step"
        )
        for field in TRAJECTORY_FIELDS:
            np.testing.assert_array_equal(
                getattr(run.trajectory, field), getattr(reference, field), err_msg=field
            )


def test_sweep_rows_measure_the_physics_of_their_own_case():
    # R = 5.4 m: at 2 m/s (a = 0.74 m/s^2) both frictions grip; at 6 m/s (a = 6.7 m/s^2) mu = 0.5
    # is far beyond its inner-wheel limit (2.9 m/s^2) and slides, mu = 1 is at its knee (between
    # the inner-wheel 5.9 and the simple 7.4 m/s^2, docs/slip_study.md).
    grid = {"radius": [5.4], "speed": [2.0, 6.0], "friction": [0.5, 1.0]}
    plain = VehicleParams.plain_servo()  # the slip study's vehicle: its servo floor is studied
    result = sweep.run_sweep(grid, base=plain, duration=4.0, ramp=1.0)
    geometry = Vehicle.build().geometry
    cases = sweep.expand_grid(grid, base=plain, duration=4.0, ramp=1.0)
    errors, rows = {}, {}
    for case, row in zip(cases, result.rows, strict=True):
        assert (row["v_left"], row["v_right"], row["friction"]) == (
            case.v_left, case.v_right, case.params.friction,
        )  # fmt: skip
        speed = (case.v_left + case.v_right) / 2
        assert row["radius_analytic"] == pytest.approx(5.4, rel=1e-12)
        assert row["lateral_accel_analytic"] == pytest.approx(speed**2 / 5.4, rel=1e-12)
        floor = slip.servo_yaw_rate_error(
            speed, wheel_radius=geometry.wheel_radius, com_offset=geometry.com_offset,
            total_mass=geometry.total_mass, half_width=geometry.half_width,
            actuator_kv=case.params.servo_gain,
        )  # fmt: skip
        errors[(speed, case.params.friction)] = row["yaw_rate_error"] / floor
        rows[(speed, case.params.friction)] = row
        if speed == 2.0:
            assert row["measured_regime"] == "grip"
    # Gripping, the yaw-rate error is the servo floor r^2 d m V_P / (2 L^2 kv): within 5%
    # (measured 0.986 of it at both frictions; docs/slip_study.md finds 3% at most).
    assert errors[(2.0, 0.5)] == pytest.approx(1.0, abs=0.05)
    assert errors[(2.0, 1.0)] == pytest.approx(1.0, abs=0.05)
    # At the knee the error leaves the floor: the inner wheel's friction reaches its cone
    # (MuJoCo splits the lateral force equally) and, sliding on the floor now, takes the turn
    # with it (measured 0.35, a roll lift first: "tip"; the former soft contact crept at 16x
    # the floor; docs/cross_engine.md compares Drake); past it, sliding, the error is of order
    # one (measured 0.58).
    assert 5 < errors[(6.0, 1.0)] and rows[(6.0, 1.0)]["measured_regime"] != "grip"
    assert abs(rows[(6.0, 0.5)]["yaw_rate_error"]) > 10 * slip.SLIDE_THRESHOLD


@pytest.mark.parametrize("rolled", [True, False], ids=["rolled", "stepped"])
def test_a_flip_stops_only_that_run_at_the_serial_runners_time(rolled):
    # com_height 3 m and mu = 2 (mu h / L = 3.3: it tips long before it slides) flips at
    # 2.958 s (measured); at mu = 1 (and 1.5) the step start spins the wheels up in the air and
    # they land sliding, and the sliding wheels no longer hop it over as the former soft
    # contact did.
    tall = VehicleParams(com_height=3.0, friction=2.0)
    cases = [sweep.Case(0.0, 9.0, 3.0, tall), sweep.Case(2.0, 5.0, 3.0, VehicleParams())]
    # Rolled, the flip is found in a chunk's samples; stepped, by the batch's own check (planted
    # there, a flip's samples one short: once the C loop found every rolled flip itself, only
    # the stepped case caught it).
    flipped, fine = sweep.run_cases(cases, rolled=rolled)
    with pytest.raises(SimulationError) as error:  # a sweep runs saturated servos too
        simulate(cases[0].program(), tall, max_wheel_lift=None, profile="step",
                 allow_saturation=True)  # fmt: skip
    assert flipped.status == "flipped"
    assert flipped.fail_time == error.value.time
    assert fine.status == "ok" and len(fine.trajectory) == 301
    # The samples up to the stop are kept: the serial runner's own samples (both runs have one
    # 3 s segment, so one sample grid) up to and including the one that found the flip.
    serial_count = int(np.count_nonzero(fine.trajectory.t <= error.value.time))
    assert len(flipped.trajectory) == serial_count
    np.testing.assert_array_equal(flipped.trajectory.t, fine.trajectory.t[:serial_count])


def test_grid_order_rows_and_csv_round_trip(tmp_path):
    result = sweep.run_sweep({"v_left": [1.0, 2.0], "v_right": [3.0], "cone": ["pyramidal"]},
                             duration=1.5)  # fmt: skip
    assert [row["v_left"] for row in result.rows] == [1.0, 2.0]
    assert result.column("v_left").tolist() == [1.0, 2.0]
    assert result.where(v_left=2.0).rows[0]["v_left"] == 2.0
    path = tmp_path / "sweep.csv"
    result.to_csv(path)
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 2 and rows[0]["cone"] == "pyramidal" and rows[0]["status"] == "ok"
    assert float(rows[1]["yaw_rate_measured"]) == result.rows[1]["yaw_rate_measured"]
    assert list(rows[0]) == list(result.columns)


def test_speed_and_radius_axes_follow_lemma_1():
    (case,) = sweep.expand_grid({"speed": [1.5], "radius": [-5.4]})
    assert (case.v_left, case.v_right) == pytest.approx((2.0, 1.0), rel=1e-12)


@pytest.mark.parametrize(
    ("grid", "match"),
    [
        ({"frition": [1.0]}, r"unknown grid axis 'frition' \(did you mean 'friction'\?\)"),
        ({"friction": []}, "grid axis 'friction' has no values"),
        ({"friction": [-1.0]}, r"friction must be a finite number in \(0, 10\]"),
        ({"v_left": [1.0], "speed": [1.0], "radius": [2.0]}, "not both"),
        ({"speed": [1.0]}, "speed and radius go together"),
        ({"v_left": ["fast"]}, "grid axis 'v_left' needs finite numbers"),
        ({"cone": ["round"]}, "cone must be one of"),
        ({"v_right": [1.0], "ramp": [5.0]}, r"ramp must be in \[0, duration"),
    ],
)
def test_bad_grids_fail_with_one_line(grid, match):
    with pytest.raises(ValueError, match=match):
        sweep.expand_grid(grid, duration=2.0)


def test_speed_beyond_the_servo_names_the_case():
    cases = sweep.expand_grid({"v_right": [1.0, 20.0]}, duration=1.0)
    with pytest.raises(ValueError, match=r"cases\[1\]: segments\[0\]\.v_right = 20 m/s"):
        sweep.run_cases(cases)


@pytest.mark.parametrize("terminal", [True, False])
def test_cli_writes_csv_with_progress_on_a_terminal_only(tmp_path, capsys, monkeypatch, terminal):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: terminal, raising=False)
    out = tmp_path / "out.csv"
    status = cli.main(["sweep", "--grid", "v_left=1", "--grid", "v_right=2:3:2", "--duration",
                       "1", "-o", str(out)])  # fmt: skip
    captured = capsys.readouterr()
    assert status == 0, captured.err
    drawn = "sweep [" in captured.err and "100.0%  2/2 cases" in captured.err
    assert drawn == terminal, captured.err
    assert len(out.read_text().splitlines()) == 3
    assert not (tmp_path / "out.csv.parts").exists()  # assembled, the chunks' folder gone


def test_progress_counts_cases_with_rate_and_eta():
    stream = io.StringIO()
    bar = SweepProgress(100, stream=stream, enabled=True)
    bar.start -= 10.0  # 10 s ago: a quarter of the steps is 25 cases, 2.5 cases/s, 30 s left
    bar(2500, 10_000)
    line = stream.getvalue()
    assert " 25.0%   25/100 cases     2.5 cases/s  ETA 30 s" in line, line
    bar.start_run(50)  # resumed: this run makes 50 cases
    bar(10_000, 10_000)
    assert stream.getvalue().endswith("\n") and "50/50 cases" in stream.getvalue()
    assert not SweepProgress(1, stream=io.StringIO()).enabled  # not a terminal: nothing drawn


def test_cli_reads_a_json_grid(tmp_path, capsys):
    grid = tmp_path / "grid.json"
    grid.write_text('{"grid": {"v_left": [1], "v_right": [2]}, "duration": 1, "ramp": 0.2}')
    assert cli.main(["sweep", "--file", str(grid), "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[0].startswith("v_left,v_right,duration,ramp")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--grid", "frition=1"], "unknown grid axis 'frition'"),
        (["--grid", "friction"], "must be AXIS=VALUES"),
        (["--grid", "speed=1:2:x"], "must be start:stop:count"),
        (["--grid", "v_right=20"], "beyond the wheel servo range"),
        ([], "give the grid"),
        (["--file", "missing.json"], "grid file 'missing.json' does not exist"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["sweep", "--quiet", *argv, "-o", "out.csv"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out.csv").exists()


def test_cli_rejects_bad_json(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{bad")
    assert cli.main(["sweep", "--file", str(bad)]) == 2
    assert "is not valid JSON" in capsys.readouterr().err


def test_run_sweep_names_what_it_takes():
    # A list of anything but Case is refused by name, not by an AttributeError deep inside.
    with pytest.raises(TypeError, match=r"a grid \(axis -> values\) or a list of Case; cases\[0\]"):
        sweep.run_sweep([1, 2])


def test_sweep_table_keeps_every_grid_axis_and_drops_into_pandas():
    import pandas  # noqa: F401  (the test extra installs it: a missing one fails here)

    result = sweep.run_sweep({"speed": [1.0], "radius": [3.6, 10.8]}, duration=1.0)
    # the grid's own values, bit for bit, beside the wheel speeds Lemma 1 makes of them
    np.testing.assert_array_equal(result.column("radius"), [3.6, 10.8])
    assert len(result.where(radius=10.8)) == 1
    frame = result.to_pandas()
    assert list(frame.columns) == list(result.columns) and len(frame) == 2
    assert frame.loc[frame["radius"] == 3.6, "speed"].item() == 1.0


def test_a_chunk_too_large_to_record_is_refused_before_any_run(monkeypatch):
    """128 runs of 749 s pass each run's 256 MiB check (20 MiB each) but a chunk of them would
    record 2.5 GiB: refused up front, naming the chunk, before the 10 s group runs."""
    from twowheel_mj.study import batch

    ran = []
    monkeypatch.setattr(batch, "run_cases", lambda *a, **k: ran.append(1) or [])
    cases = [
        *sweep.expand_grid({"v_left": [0.5 + i / 1000 for i in range(128)], "v_right": [1.0]},
                           duration=749.0),
        *sweep.expand_grid({"v_left": [0.5], "v_right": [1.0]}, duration=10.0),
    ]  # fmt: skip
    with pytest.raises(ValueError, match="a chunk's 128 runs would record 2.*GiB"):
        sweep.run_sweep(cases, chunk_size=128)
    assert not ran


# Resume and row order, on the local runner (tests/test_cluster.py repeats them on a cluster).
RESUME_GRID = {"v_left": [1.0, 2.0, 3.0], "v_right": [2.5, 4.0], "cone": ["pyramidal"]}
RESUME_DURATION = 0.4  # s: short, every row still measured (rows are compared, not physics)


@pytest.fixture(scope="module")
def resume_cases() -> list[sweep.Case]:
    return sweep.expand_grid(RESUME_GRID, duration=RESUME_DURATION)


@pytest.fixture(scope="module")
def resume_whole(resume_cases, tmp_path_factory):
    """The uninterrupted sweep's file, written in chunks of 2."""
    path = tmp_path_factory.mktemp("whole") / "map.csv"
    sweep.run_sweep(resume_cases, output=path, chunk_size=2)
    return path.read_text()


def test_rows_come_in_the_grid_order_and_resume_runs_only_the_missing(
    resume_cases, resume_whole, tmp_path
):
    """Half the cases written in the reverse order: a resumed sweep runs the other three only
    and writes all six in the grid's order, the file the uninterrupted sweep wrote."""
    rows = list(csv.DictReader(io.StringIO(resume_whole)))
    keys = [sweep.case_key(case) for case in resume_cases]
    assert [row["case_key"] for row in rows] == keys  # the grid's order, v_left outermost
    assert [(float(r["v_left"]), float(r["v_right"])) for r in rows] == [
        (1.0, 2.5), (1.0, 4.0), (2.0, 2.5), (2.0, 4.0), (3.0, 2.5), (3.0, 4.0),
    ]  # fmt: skip
    out = tmp_path / "map.csv"
    sweep.run_sweep(resume_cases[::-1][:3], output=out)
    reversed_rows = list(csv.DictReader(out.open()))
    assert [row["case_key"] for row in reversed_rows] == keys[::-1][:3]  # as they were given
    resumed = sweep.run_sweep(resume_cases, output=out, resume=True)
    assert resumed.skipped == 3 and len(resumed) == len(resume_cases)
    assert [row["case_key"] for row in resumed.rows] == keys
    assert out.read_text() == resume_whole


def test_an_interrupted_sweep_resumed_is_the_uninterrupted_file(
    resume_cases, resume_whole, tmp_path
):
    steps = round(RESUME_DURATION / VehicleParams().timestep)

    def interrupt_after_four(done: float, total: int) -> None:
        if done >= 4 * steps:
            raise KeyboardInterrupt

    out = tmp_path / "map.csv"
    with pytest.raises(sweep.SweepInterrupted) as stop:
        sweep.run_sweep(resume_cases, output=out, chunk_size=2, progress=interrupt_after_four)
    assert len(stop.value.table) == 4 and out.exists()  # two finished chunks, written
    resumed = sweep.run_sweep(resume_cases, output=out, chunk_size=2, resume=True)
    assert resumed.skipped == 4
    assert out.read_text() == resume_whole
