"""Messages that misled or leaked (issue 24): each is now one line that names the input.

CLI cases run in process (``twowheel_mj.cli.main``) but for ``MUJOCO_GL``, which mujoco reads
once at its first import: those run ``python -m twowheel_mj`` in a child process.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from twowheel_mj.cli import main
from twowheel_mj.physics.params import VehicleParams

DRIVE = ["drive", "--vl", "1", "--vr", "1", "--duration", "0.1"]


def run(argv, capfd) -> tuple[int, str]:
    capfd.readouterr()
    status = main([str(a) for a in argv])
    return status, capfd.readouterr().err


def one_line(status: int, err: str, *pieces: str) -> None:
    assert status == 2, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    for piece in pieces:
        assert piece in err, err


def child(argv: list[str], environment: dict[str, str], folder: Path) -> tuple[int, str]:
    done = subprocess.run(
        [sys.executable, "-m", "twowheel_mj", *argv], capture_output=True, text=True, cwd=folder,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[1]), **environment},
        timeout=120,
    )  # fmt: skip
    return done.returncode, done.stderr


def test_a_program_kind_that_is_a_list_is_named(tmp_path, capfd):
    program = tmp_path / "p.json"
    program.write_text('{"segments": [{"kind": ["halt"], "duration": 1}]}')
    status, err = run(["program", program], capfd)
    one_line(status, err, "segments[0].kind must be one of", "got ['halt']")


def test_mujoco_gl_bogus_is_one_line(tmp_path):
    status, err = child(DRIVE, {"MUJOCO_GL": "bogus"}, tmp_path)
    one_line(status, err, "MUJOCO_GL='bogus' is not an OpenGL backend MuJoCo knows")


def test_mujoco_gl_glfw_without_a_display_is_one_line(tmp_path):
    environment = {"MUJOCO_GL": "glfw", "DISPLAY": "", "WAYLAND_DISPLAY": ""}
    status, err = child([*DRIVE, "--video", "v.mp4"], environment, tmp_path)
    one_line(status, err, "MUJOCO_GL='glfw' needs a display and DISPLAY is not set")
    assert list(tmp_path.iterdir()) == []


def test_a_program_pose_beyond_the_bound_is_refused_up_front(tmp_path, capfd):
    program = tmp_path / "p.json"
    program.write_text('{"pose0": [1e300, 0, 0], "segments": [{"kind": "halt", "duration": 0.1}]}')
    status, err = run(["path", program], capfd)
    one_line(status, err, "pose0[0] must be a finite number in [-1e+06, 1e+06] m, got 1e+300")


def test_a_stepper_pose_beyond_the_bound_is_refused_up_front():
    from twowheel_mj.control.stepper import Stepper

    stepper = Stepper()
    with pytest.raises(ValueError, match=r"^pose\[0\] must be a finite number in \[-1e\+06"):
        stepper.reset((1e20, 0.0, 0.0))


def test_an_env_pose_beyond_the_bound_is_refused_up_front():
    pytest.importorskip("gymnasium")
    from twowheel_mj.control.env import TrackEnv

    environment = TrackEnv()
    with pytest.raises(ValueError, match=r"options\['pose'\]\[2\] must be a finite number in"):
        environment.reset(options={"pose": (0.0, 0.0, 1e300)})


def test_the_same_bound_holds_for_drive_heading(capfd):
    status, err = run([*DRIVE, "--heading", "2e6"], capfd)  # 1e300 was refused, 2e6 was not
    one_line(status, err, "pose0[2] must be a finite number in [-1e+06, 1e+06] rad, got 2000000.0")


def test_a_huge_wheel_radius_is_named_when_its_ramps_are_too_long(tmp_path, capfd):
    vehicle = tmp_path / "v.json"
    vehicle.write_text('{"wheel_radius": 1e9}')
    status, err = run([*DRIVE[:-1], "0.3", "--vehicle", vehicle], capfd)
    one_line(status, err, "the 0.3 s program's ramps", "wheel_radius = 1e+09 m")


def test_from_ros_blames_the_multiplier_given():
    with pytest.raises(ValueError, match=r"^left_wheel_radius_multiplier / right_wheel_radius_mul"):
        VehicleParams.from_ros(
            wheel_separation=0.16, wheel_radius=0.033, left_wheel_radius_multiplier=1e6
        )


def test_a_program_just_over_a_day_shows_its_duration(tmp_path, capfd):
    segments = [{"kind": "halt", "duration": 8.6400001}] * 10_000
    program = tmp_path / "p.json"
    program.write_text(json.dumps({"segments": segments}))
    status, err = run(["program", program], capfd)
    one_line(status, err, "the program lasts 86400.001", "more than MAX_PROGRAM_DURATION = 86400")


@pytest.mark.parametrize("option", [["--duration", "0_3"], ["--vl", "1_0"]])
def test_a_number_with_an_underscore_is_refused(option, capfd):
    status, err = run([*DRIVE, *option], capfd)
    one_line(status, err, f"invalid float value: '{option[1]}'")


def test_sweep_takes_a_vehicle_file(tmp_path, capfd):
    vehicle = tmp_path / "v.json"
    vehicle.write_text('{"friction": 0.6}')
    out = tmp_path / "o.csv"
    argv = ["sweep", "--quiet", "--grid", "v_left=1", "--grid", "v_right=1", "--duration", "0.2"]
    status, err = run([*argv, "--vehicle", vehicle, "-o", out], capfd)
    assert status == 0, err
    with open(out, newline="") as stream:
        (row,) = csv.DictReader(stream)
    assert float(row["friction"]) == 0.6
    status, err = run([*argv, "--vehicle", vehicle, "-o", vehicle], capfd)
    one_line(status, err, f"-o '{vehicle}' is the same file as the input --vehicle")


@pytest.mark.parametrize(
    ("signum", "status", "line"),
    [(15, 143, "twowheel-mj: terminated"), (2, 130, "twowheel-mj: interrupted")],
)
@pytest.mark.parametrize("wrapper", ["ctypes", "pybind11"])
def test_a_signal_swallowed_by_a_c_call_still_exits_with_its_code(
    monkeypatch, capsys, signum, status, line, wrapper
):
    # A signal whose handler raises while a C call converts its arguments comes out as that
    # call's own error: ctypes.ArgumentError("argument 2: Terminated: ") from EGL's
    # eglMakeCurrent during `drive --video` (once in CI), pybind11's "TypeError: incompatible
    # function arguments" from MjsGeom.friction's setter in a sweep's compile (once in a
    # full-suite run): a traceback and exit 1. Here the handler raises the signal at itself
    # and turns the exception the signal's handler raised into that error. Planted: without
    # the record of signals seen (`signals_seen`) the error propagates.
    import argparse
    import ctypes
    import os

    from twowheel_mj import cli

    swallowed = {"ctypes": ctypes.ArgumentError, "pybind11": TypeError}[wrapper]

    def handler(args):
        try:
            os.kill(os.getpid(), signum)
            for _ in range(10**6):  # the handler runs between bytecodes, within this loop
                pass
        except KeyboardInterrupt as error:
            raise swallowed(f"argument 2: {type(error).__name__}: ") from None
        raise AssertionError("the signal was not delivered")

    parser = argparse.ArgumentParser()
    parser.set_defaults(command="classify", handler=handler)
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    assert cli.main([]) == status
    assert capsys.readouterr().err == line + "\n"


def test_an_error_with_no_signal_is_not_taken_for_one():
    # The record is cleared at each call: an ArgumentError with "Terminated" in its text but no
    # signal behind it is a real error (a traceback), not an exit 143.
    import argparse
    import ctypes

    from twowheel_mj import cli

    def handler(args):
        raise ctypes.ArgumentError("argument 2: Terminated: ")

    parser = argparse.ArgumentParser()
    parser.set_defaults(command="classify", handler=handler)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(cli, "build_parser", lambda: parser)
        with pytest.raises(ctypes.ArgumentError):
            cli.main([])
