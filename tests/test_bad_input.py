"""Bad input, tried systematically: every CLI subcommand and the public API.

Every case must end in one line naming the input and leave nothing behind:

- CLI (``twowheel_mj.cli.main``, in process, stderr read at the file descriptor so that numpy
  warnings, MuJoCo's and ffmpeg's output count too): exit status 2, exactly one stderr line,
  no ``Traceback``, nothing on stdout, and the working folder unchanged (no output file, no
  temporary ``.part`` file, no ``MUJOCO_LOG.TXT``). A Python warning counts as a stderr line,
  as the command line would print it.
- API: ``ValueError`` (or a subclass) whose one-line message names the parameter, no warning,
  and the folder unchanged.

Cases by kind (CLI + API; `test_docstring_counts_match_the_tables` keeps these numbers true):

    kind         what                                                        CLI  API
    nan          NaN for a number                                             22   20
    inf          +-inf for a number                                           15   10
    huge         finite but absurd (1e300 s, 1e308 m/s, 1e308 m, 1e300 fps)   18   12
    negative     a negative number where it must be >= 0 / > 0                20   23
    zero         zero (or an empty list) where it must be > 0 / non-empty     17   27
    type         a wrong type or malformed text (strings, objects, floats)    24   47
    json         empty, malformed, non-object, incomplete JSON programs/grids 24    9
    name         unknown command, program, axis, preset, camera, kind...      17   15
    missing      missing files, folders, arguments; an empty path ""          15    7
    output       unwritable outputs, or bad options of a later output         14    6
    special      a FIFO or a device given as an input or an output file       10    4
    limit        beyond a named limit: file size, nesting, digits, segments    9    4
    actuator     wheel speeds beyond the servo range                           9    5
    unstable     timesteps and settings that make the model unstable           7    5
    framebuffer  resolutions beyond the 1920x1080 offscreen framebuffer        4    7
    total                                                                    225  201

Interrupts (Ctrl-C and SIGTERM, 18 more tests): each subcommand returns 130 with one line (143
for SIGTERM); a sweep keeps its finished rows in a CSV complete up to the last finished row
(and leaves no CSV when none finished, or when the write itself is interrupted); a render leaves
no file, also when the signal reaches ffmpeg too (sent to the process group). A full disk (3
tests) is one line, exit 2, with no partial file and no folder left behind; negative numbers
in exponent form (3 tests) parse as values.

A case that finds the product misbehaving is marked ``xfail(strict=True)`` with
``reason="BUG: ..."`` until the product is fixed (strict makes the fixed pass an error, so the
mark must go); none is marked: every case here passes. The physics runs here are all shorter
than 1.5 s simulated (~400x real time), so the file runs in seconds.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import errno
import importlib
import io
import math
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from collections import Counter
from pathlib import Path

import pytest

from twowheel_mj.analytic import kinematics, programs
from twowheel_mj.analytic.motion import classify, classify_array
from twowheel_mj.analytic.segments import Planner, Program, Segment
from twowheel_mj.cli import COMMAND_MODULES, main
from twowheel_mj.control import calibration
from twowheel_mj.control.closed_loop import simulate_closed_loop
from twowheel_mj.control.odometry import OdometryParams
from twowheel_mj.control.stepper import Stepper
from twowheel_mj.paper import job
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.sim import SimulationError, simulate
from twowheel_mj.physics.vehicle import Vehicle
from twowheel_mj.render import video
from twowheel_mj.render.options import VideoOptions
from twowheel_mj.render.renderer import VideoRenderer, open_renderer
from twowheel_mj.render.video import render_video
from twowheel_mj.study import sweep, sweep_result
from twowheel_mj.utils import inputs, outputs

NAN, INF = math.nan, math.inf

# Python prints these categories by default; the others are hidden from a command-line user.
_SHOWN = (RuntimeWarning, UserWarning, SyntaxWarning, FutureWarning, BytesWarning)


def _bug(reason: str):
    return pytest.mark.xfail(strict=True, reason=f"BUG: {reason}")


def _cli(kind: str, match: str, *argv: str, bug: str | None = None):
    return pytest.param(
        kind, list(argv), match, id=f"{kind}:{' '.join(argv)}", marks=[_bug(bug)] if bug else []
    )


def _api(kind: str, label: str, match: str, call, bug: str | None = None):
    return pytest.param(kind, call, match, id=f"{kind}:{label}", marks=[_bug(bug)] if bug else [])


# --- files the CLI cases read ------------------------------------------------------------------

# fmt: off
_OK_SEGMENT = {"kind": "speeds", "v_left": 1, "v_right": 1, "duration": 0.2}
PROGRAM_FILES = {
    "empty.json": "",
    "blank.json": "   \n",
    "malformed.json": '{"segments": [',
    "trailing.json": '{"segments": []},',
    "list.json": "[1, 2]",
    "string.json": '"stadium"',
    "object.json": "{}",
    "nosegs.json": '{"segments": []}',
    "segs_obj.json": '{"segments": {"kind": "halt", "duration": 1}}',
    "badkind.json": '{"segments": [{"kind": "fly", "duration": 1}]}',
    "nokind.json": '{"segments": [{"duration": 1}]}',
    "missing_field.json": '{"segments": [{"kind": "arc", "radius": 5}]}',
    "extra_field.json": '{"segments": [{"kind": "halt", "duration": 1, "speed": 3}]}',
    "unknown_top.json": '{"segments": [{"kind": "halt", "duration": 1}], "units": "ft"}',
    "two_angles.json": '{"segments": [{"kind": "spin", "angle": 1, "angle_deg": 57}]}',
    "nan.json": '{"segments": [{"kind": "speeds", "v_left": NaN, "v_right": 1, "duration": 1}]}',
    "inf_angle.json": '{"segments": [{"kind": "spin", "angle_deg": Infinity}]}',
    "neg_duration.json": '{"segments": [{"kind": "halt", "duration": -1}]}',
    "neg_distance.json": '{"segments": [{"kind": "straight", "distance": -5}]}',
    "zero_radius.json": '{"segments": [{"kind": "arc", "radius": 0, "angle_deg": 90, '
    '"speed": 1}]}',
    "zero_speed.json": '{"segments": [{"kind": "straight", "distance": 5, "speed": 0}]}',
    "str_speed.json": '{"segments": [{"kind": "speeds", "v_left": "1", "v_right": 1, '
    '"duration": 1}]}',
    "bool_speed.json": '{"segments": [{"kind": "speeds", "v_left": true, "v_right": 1, '
    '"duration": 1}]}',
    "bad_pivot.json": '{"segments": [{"kind": "pivot", "about": "middle", "angle_deg": 90}]}',
    "hw_zero.json": '{"half_width": 0, "segments": [{"kind": "halt", "duration": 1}]}',
    "hw_str.json": '{"half_width": "1.8", "segments": [{"kind": "halt", "duration": 1}]}',
    "pose_short.json": '{"pose0": [0, 0], "segments": [{"kind": "halt", "duration": 1}]}',
    "pose_inf.json": '{"pose0": [0, 0, Infinity], "segments": [{"kind": "halt", "duration": 1}]}',
    "name_num.json": '{"name": 7, "segments": [{"kind": "halt", "duration": 1}]}',
    "fast.json": '{"segments": [{"kind": "speeds", "v_left": 20, "v_right": 1, "duration": 1}]}',
    "back_fast.json": '{"segments": [{"kind": "straight", "distance": 5, "speed": -11}]}',
    "huge_speed.json": '{"segments": [{"kind": "speeds", "v_left": 1e308, "v_right": 1, '
    '"duration": 1}]}',
    "huge_duration.json": '{"segments": [{"kind": "speeds", "v_left": 1, "v_right": 1, '
    '"duration": 1e300}]}',
    "tiny_speed.json": '{"segments": [{"kind": "straight", "distance": 1e308, '
    '"speed": 1e-300}]}',
    "digits.json": '{"segments": [{"kind": "halt", "duration": 1' + "0" * 400 + '}]}',
    "digits5k.json": '{"segments": [{"kind": "halt", "duration": 1' + "0" * 5000 + '}]}',
    "long.json": '{"segments": [{"kind": "halt", "duration": 50000}, '
    '{"kind": "halt", "duration": 50000}]}',
    "hw1_fast.json": '{"half_width": 1.0, "segments": [{"kind": "speeds", "v_left": 20, '
    '"v_right": 1, "duration": 1}]}',
}
# fmt: on
GRID_FILES = {
    "g_list.json": "[1]",
    "g_empty.json": '{"grid": {}}',
    "g_nogrid.json": '{"duration": 1}',
    "g_unknown.json": '{"grid": {"friction": [1]}, "bogus": 1}',
    "g_emptyaxis.json": '{"grid": {"friction": []}}',
    "g_durstr.json": '{"grid": {"friction": [1]}, "duration": "x"}',
    "g_durnull.json": '{"grid": {"friction": [1]}, "duration": null}',
    "g_veh.json": '{"grid": {"friction": [1]}, "vehicle": "truck"}',
    "g_rec0.json": '{"grid": {"friction": [1]}, "record_every": 0}',
    "g_recf.json": '{"grid": {"friction": [1]}, "record_every": 1.5}',
    "g_ramp.json": '{"grid": {"friction": [1]}, "ramp": -1}',
    "g_nan.json": '{"grid": {"friction": [NaN]}}',
    "g_str.json": '{"grid": {"friction": ["a"]}}',
    "g_obj.json": '{"grid": {"friction": [{"a": 1}]}}',
    "g_axis.json": '{"grid": {"frction": [1]}}',
}
BINARY_FILE = "binary.json"
FIFO = "fifo.json"  # a named pipe: reading it waits for a writer that never comes
DEVICE_LINK = "device.csv"  # a link to /dev/null: the check follows it; a rename would replace it
# Inputs too large to write for every case: made once, hard-linked into each working folder.
LARGE_FILES = {
    "big.json": '{"segments": [{"kind": "halt", "duration": 1}]}' + " " * 2**20,
    "deep.json": "[" * 100_000 + "]" * 100_000,
    "many.json": '{"segments": [' + ", ".join(['{"kind": "halt", "duration": 0}'] * 10_001) + "]}",
}


@pytest.fixture(scope="module")
def large_files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("large")
    for name, text in LARGE_FILES.items():
        (folder / name).write_text(text, encoding="utf-8")
    return folder


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, large_files: Path) -> Path:
    """A working folder holding the input files and a regular file to write 'under'."""
    for name, text in {**PROGRAM_FILES, **GRID_FILES}.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    for name in LARGE_FILES:
        os.link(large_files / name, tmp_path / name)
    os.mkfifo(tmp_path / FIFO)
    (tmp_path / DEVICE_LINK).symlink_to("/dev/null")
    (tmp_path / BINARY_FILE).write_bytes(b"\xff\xfe\x00{")
    (tmp_path / "file.txt").write_text("keep me\n", encoding="utf-8")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir.mp4").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def snapshot(folder: Path) -> dict[str, tuple[int, int, int]]:
    """Every path under ``folder`` with its type, size and modification time (of a link itself,
    not of what it points to: replacing a link to a device counts as a change)."""
    return {
        str(p.relative_to(folder)): (p.lstat().st_mode, p.lstat().st_size, p.lstat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
    }


CASE_TIME_LIMIT = 30.0
"""Seconds a case may run before it counts as hung (the slowest takes ~0.1 s). A FIFO read
before the fix blocked forever: the alarm interrupts the blocked call and fails the case."""


@contextlib.contextmanager
def time_bound():
    """Raise TimeoutError in the block after `CASE_TIME_LIMIT` (SIGALRM)."""

    def hung(signum, frame):
        raise TimeoutError(f"still running after {CASE_TIME_LIMIT:g} s")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIME_LIMIT)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_cli(argv: list[str], capfd: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``main(argv)`` as the user sees it: (exit status, stdout, stderr + shown warnings)."""
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with time_bound():
                status = main(argv)
        except BaseException as error:  # the command line would print a traceback
            out, err = capfd.readouterr()
            pytest.fail(f"raised {type(error).__name__}: {error} (stderr: {err!r})")
    out, err = capfd.readouterr()
    for warning in caught:
        if issubclass(warning.category, _SHOWN):
            err += f"{warning.category.__name__}: {warning.message}\n"
    return status, out, err


def assert_one_line_error(status: int, out: str, err: str, match: str) -> None:
    assert "Traceback" not in err, err
    assert err.count("\n") == 1 and err.endswith("\n"), f"not one stderr line: {err!r}"
    assert status == 2, f"exit status {status}, stderr {err!r}"
    assert re.search(match, err), f"{match!r} not in {err!r}"
    assert out == "", f"stdout on error: {out!r}"


# --- the CLI ------------------------------------------------------------------------------------

_DRIVE = ("drive", "--vl", "1", "--vr", "1", "--duration", "0.5")
_VIDEO = (*_DRIVE, "--video", "v.mp4")
_SWEEP = ("sweep", "--quiet", "--grid", "friction=1", "--duration", "0.5")

# fmt: off
CLI_CASES = [
    # classify
    _cli("nan", "v_left must be finite", "classify", "nan", "1"),
    _cli("nan", "v_right must be finite", "classify", "1", "nan"),
    _cli("nan", "half_width", "classify", "1", "1", "--half-width", "nan"),
    _cli("nan", "tol", "classify", "1", "1", "--tol", "nan"),
    _cli("inf", "v_right must be finite", "classify", "1", "inf"),
    _cli("inf", "v_left must be finite", "classify", "--", "-inf", "1"),
    _cli("inf", "half_width", "classify", "1", "1", "--half-width", "inf"),
    _cli("huge", "v_left must be finite", "classify", "1e400", "1"),
    _cli("huge", "v_left|v_right", "classify", "1e308", "1e308"),
    _cli("huge", "v_left|v_right", "classify", "--", "1e308", "-1e308"),
    _cli("negative", "half_width", "classify", "1", "1", "--half-width", "-1.8"),
    _cli("negative", "tol", "classify", "1", "1", "--tol", "-1e-9"),
    _cli("zero", "half_width", "classify", "1", "1", "--half-width", "0"),
    _cli("type", "invalid float value", "classify", "1", "fast"),
    _cli("type", "invalid float value", "classify", "1", "1", "--tol", "1e-9x"),
    _cli("missing", "required", "classify", "1"),
    _cli("missing", "required", "classify"),
    _cli("name", "invalid choice", "clasify", "1", "1"),
    _cli("name", "unrecognized arguments", "classify", "1", "1", "--radius", "3"),
    # program
    _cli("missing", "does not exist", "program", "nowhere.json"),
    _cli("missing", "does not exist", "program", "no/such/folder/p.json"),
    _cli("name", "neither a built-in", "program", "sideways"),
    _cli("name", "neither a built-in|''", "program", ""),
    _cli("type", "adir.*cannot be read", "program", "adir"),
    _cli("json", "binary.json.*cannot be read", "program", BINARY_FILE),
    _cli("json", "empty.json.*not valid JSON", "program", "empty.json"),
    _cli("json", "blank.json.*not valid JSON", "program", "blank.json"),
    _cli("json", "malformed.json.*not valid JSON", "program", "malformed.json"),
    _cli("json", "trailing.json.*not valid JSON", "program", "trailing.json"),
    _cli("json", "JSON object, got list", "program", "list.json"),
    _cli("json", "JSON object, got str", "program", "string.json"),
    _cli("json", "missing 'segments'", "program", "object.json"),
    _cli("json", "segments must be a non-empty list", "program", "nosegs.json"),
    _cli("json", "segments must be a non-empty list", "program", "segs_obj.json"),
    _cli("json", r"segments\[0\]\.kind", "program", "nokind.json"),
    _cli("json", r"segments\[0\] \(arc\) is missing", "program", "missing_field.json"),
    _cli("json", r"segments\[0\] \(halt\) has unknown field", "program", "extra_field.json"),
    _cli("json", "unknown field.*units", "program", "unknown_top.json"),
    _cli("json", r"segments\[0\] needs exactly one of 'angle'", "program", "two_angles.json"),
    _cli("name", r"segments\[0\]\.kind must be one of", "program", "badkind.json"),
    _cli("name", "about must be 'left' or 'right'", "program", "bad_pivot.json"),
    _cli("nan", r"segments\[0\].*v_left", "program", "nan.json"),
    _cli("inf", r"segments\[0\]\.angle_deg", "program", "inf_angle.json"),
    _cli("inf", r"pose0\[2\]", "program", "pose_inf.json"),
    _cli("negative", r"segments\[0\].*duration", "program", "neg_duration.json"),
    _cli("negative", r"segments\[0\].*distance", "program", "neg_distance.json"),
    _cli("zero", r"segments\[0\].*radius", "program", "zero_radius.json"),
    _cli("zero", r"segments\[0\].*speed", "program", "zero_speed.json"),
    _cli("zero", "half_width", "program", "hw_zero.json"),
    _cli("type", r"segments\[0\].*v_left", "program", "str_speed.json"),
    _cli("type", r"segments\[0\].*v_left", "program", "bool_speed.json"),
    _cli("type", "half_width", "program", "hw_str.json"),
    _cli("type", "pose0", "program", "pose_short.json"),
    _cli("type", "name must be a string", "program", "name_num.json"),
    _cli("huge", r"segments\[0\].*duration", "program", "tiny_speed.json"),
    _cli("nan", "half_width", "program", "stadium", "--half-width", "nan"),
    _cli("negative", "half_width", "program", "bowtie", "--half-width", "-1"),
    _cli(
        "huge",
        "half_width",
        "program",
        "stadium",
        "--half-width",
        "1e308",
    ),
    # drive
    _cli("nan", "duration", *_DRIVE[:-1], "nan"),
    _cli("nan", "v_left", "drive", "--vl", "nan", "--vr", "1", "--duration", "1"),
    _cli("nan", "pose0|heading", *_DRIVE, "--heading", "nan"),
    _cli("nan", "friction", *_DRIVE, "--friction", "nan"),
    _cli("nan", "timestep", *_DRIVE, "--timestep", "nan"),
    _cli("inf", "duration", *_DRIVE[:-1], "inf"),
    _cli("inf", "v_right", "drive", "--vl", "1", "--vr", "inf", "--duration", "1"),
    _cli("inf", "friction", *_DRIVE, "--friction", "inf"),
    _cli("negative", "duration", *_DRIVE[:-1], "-1"),
    _cli("negative", "friction", *_DRIVE, "--friction", "-1"),
    _cli("negative", "timestep", *_DRIVE, "--timestep", "-0.001"),
    _cli("zero", "duration", *_DRIVE[:-1], "0"),
    _cli("zero", "friction", *_DRIVE, "--friction", "0"),
    _cli("zero", "timestep", *_DRIVE, "--timestep", "0"),
    _cli("huge", "duration", *_DRIVE[:-1], "1e12"),
    _cli("huge", "duration", *_DRIVE[:-1], "1e300"),
    _cli("actuator", r"v_left = 20 m/s.*servo range", "drive", "--vl", "20", "--vr", "1",
         "--duration", "1"),
    _cli("actuator", r"v_right = -10\.6 m/s.*servo range", "drive", "--vl", "0", "--vr",
         "-10.6", "--duration", "1"),
    _cli("actuator", "v_left", "drive", "--vl", "1e308", "--vr", "1", "--duration", "1"),
    _cli("actuator", r"v_left = 0\.5 m/s.*servo range", "drive", "--vl", "0.5", "--vr", "0.5",
         "--duration", "1", "--vehicle", "indoor"),
    _cli("unstable", "timestep 0.003.*too coarse", *_DRIVE, "--timestep", "0.003"),
    _cli("unstable", "timestep", *_DRIVE, "--timestep", "0.5"),
    _cli("unstable", "timestep", *_DRIVE, "--timestep", "1e-300"),
    _cli("huge", r"friction must be a finite number in \(0, 10\]", *_DRIVE, "--friction", "1e308"),
    _cli("name", "--vehicle must be one of .* or a .json file", *_DRIVE, "--vehicle", "truck"),
    _cli("type", "invalid float value", "drive", "--vl", "one", "--vr", "1", "--duration", "1"),
    _cli("missing", "required: --duration", "drive", "--vl", "1", "--vr", "1"),
    _cli("output", "output folder 'file.txt'", *_DRIVE, "--csv", "file.txt/out.csv"),
    _cli("output", "output folder '/dev/null'", *_DRIVE, "--csv", "/dev/null/x.csv"),
    _cli("output", "adir.*folder", *_DRIVE, "--csv", "adir"),
    _cli("output", "output folder 'file.txt'", *_DRIVE, "--video", "file.txt/v.mp4"),
    _cli("output", "video file 'v.avi' must end in", *_DRIVE, "--video", "v.avi"),
    _cli("output", "adir.mp4.*is a folder", *_DRIVE, "--video", "adir.mp4"),
    # video options (drive and path share them)
    _cli("framebuffer", "width 1922 px exceeds.*1920", *_VIDEO, "--width", "1922"),
    _cli("framebuffer", "height 1082 px exceeds.*1080", *_VIDEO, "--height", "1082"),
    _cli("framebuffer", "width 3840 px exceeds", *_VIDEO, "--width", "3840", "--height", "2160"),
    _cli("type", "width must be an even", *_VIDEO, "--width", "641"),
    _cli("type", "invalid int value", *_VIDEO, "--height", "360.5"),
    _cli("zero", "width must be", *_VIDEO, "--width", "0"),
    _cli("negative", "height must be", *_VIDEO, "--height", "-360"),
    _cli("zero", "fps must be", *_VIDEO, "--fps", "0"),
    _cli("nan", "fps must be", *_VIDEO, "--fps", "nan"),
    _cli("inf", "speed must be", *_VIDEO, "--speed", "inf"),
    _cli("negative", "speed must be", *_VIDEO, "--speed", "-4"),
    _cli("negative", "duration must be", *_VIDEO, "--video-duration", "-1"),
    _cli("name", "invalid choice", *_VIDEO, "--camera", "side"),
    _cli(
        "huge",
        "fps",
        *_VIDEO,
        "--fps",
        "1e300",
    ),
    _cli(
        "huge",
        "fps",
        *_VIDEO,
        "--fps",
        "1e-300",
    ),
    # path
    _cli("name", "neither a built-in", "path", "nosuch"),
    _cli("missing", "does not exist", "path", "nowhere.json"),
    _cli("json", "not valid JSON", "path", "malformed.json"),
    _cli("actuator", r"segments\[0\]\.v_left = 20 m/s", "path", "fast.json"),
    _cli("actuator", r"segments\[0\]\.v_left = -11 m/s", "path", "back_fast.json"),
    _cli("huge", r"segments\[0\]\.v_left = 1e\+308", "path", "huge_speed.json"),
    _cli("huge", "duration", "path", "huge_duration.json"),
    _cli("nan", "stop_lead", "path", "stadium", "--closed-loop", "truth", "--stop-lead", "nan"),
    _cli("negative", "stop_lead", "path", "stadium", "--closed-loop", "odometry", "--stop-lead",
         "-1"),
    _cli("huge", "stop_lead", "path", "stadium", "--closed-loop", "odometry", "--stop-lead",
         "1e9"),
    _cli("zero", "heading_gain", "path", "stadium", "--closed-loop", "truth", "--heading-gain",
         "0"),
    _cli("inf", "heading_gain", "path", "stadium", "--closed-loop", "truth", "--heading-gain",
         "inf"),
    _cli("name", "invalid choice", "path", "stadium", "--closed-loop", "gps"),
    _cli("unstable", "timestep 0.0021.*too coarse", "path", "stadium", "--timestep", "0.0021"),
    _cli("output", "output folder 'file.txt'", "path", "stadium", "--csv", "file.txt/out.csv"),
    _cli("framebuffer", "width 1922 px exceeds", "path", "stadium", "--video", "p.gif", "--width",
         "1922"),
    # paper (argument errors only: they must fail before any work)
    _cli("output", "--out 'file.txt' exists and is not a folder", "paper", "--out", "file.txt"),
    _cli("output", "--out 'file.txt/sub' cannot be created", "paper", "--out", "file.txt/sub"),
    _cli("output", "--out '/dev/null/x' cannot be created", "paper", "--quick", "--out",
         "/dev/null/x"),
    _cli("name", "unrecognized arguments", "paper", "--fast"),
    # sweep
    _cli("missing", "give the grid", "sweep"),
    _cli("type", "must be AXIS=VALUES", "sweep", "--grid", "friction"),
    _cli("type", "must be AXIS=VALUES", "sweep", "--grid", "=1"),
    _cli("type", "empty item", "sweep", "--grid", "friction=1,,2"),
    _cli("type", "given twice", "sweep", "--grid", "friction=1", "--grid", "friction=2"),
    _cli("type", "start:stop:count", "sweep", "--grid", "friction=0:1:x"),
    _cli("type", "friction must be", "sweep", "--grid", "friction=abc"),
    _cli("name", "unknown grid axis 'frction' \\(did you mean 'friction'", "sweep", "--grid",
         "frction=1"),
    _cli("name", "cone must be one of", "sweep", "--grid", "cone=round"),
    _cli("nan", "friction must be", "sweep", "--grid", "friction=nan"),
    _cli("nan", "v_left", "sweep", "--grid", "v_left=nan"),
    _cli("nan", "duration", *_SWEEP[:-1], "nan"),
    _cli("nan", "contact_timeconst", "sweep", "--grid", "contact_timeconst=nan"),
    _cli("inf", "finite ends", "sweep", "--grid", "friction=0:inf:3"),
    _cli("inf", "duration", "sweep", "--grid", "duration=inf"),
    _cli("negative", "friction must be", "sweep", "--grid", "friction=-1"),
    _cli("negative", "duration must be > 0", "sweep", "--grid", "duration=-1"),
    _cli("negative", "ramp must be", *_SWEEP, "--ramp", "-1"),
    _cli("negative", "--threads must be >= 0", *_SWEEP, "--threads", "-1"),
    _cli("negative", "record_every", *_SWEEP, "--record-every", "-1"),
    _cli("zero", "count >= 1", "sweep", "--grid", "friction=0:1:0"),
    _cli("zero", "radius.*non-zero", "sweep", "--grid", "speed=1", "--grid", "radius=0"),
    _cli("zero", "record_every", *_SWEEP, "--record-every", "0"),
    _cli("zero", "duration must be > 0", *_SWEEP[:-1], "0"),
    _cli("huge", "ramp must be in", *_SWEEP, "--ramp", "20"),
    _cli("huge", "duration|GiB", *_SWEEP[:-1], "1e12"),
    _cli("huge", "v_left", "sweep", "--grid", "v_left=1e308"),
    _cli("actuator", r"cases\[0\].*v_left = 20 m/s", "sweep", "--grid", "v_left=20"),
    _cli("unstable", "timestep must be", "sweep", "--grid", "timestep=0.05"),
    _cli("unstable", "solref", "sweep", "--grid", "contact_timeconst=0.001"),
    _cli("type", "speed and radius go together", "sweep", "--grid", "speed=1"),
    _cli("output", "output folder 'file.txt'", *_SWEEP, "-o", "file.txt/out.csv"),
    _cli("output", "output folder '/dev/null'", *_SWEEP, "-o", "/dev/null/out.csv"),
    _cli("missing", "nowhere.json", "sweep", "--file", "nowhere.json"),
    _cli("json", "g_list.json.*JSON object", "sweep", "--file", "g_list.json"),
    _cli("json", "g_empty.json.*non-empty 'grid'", "sweep", "--file", "g_empty.json"),
    _cli("json", "g_nogrid.json.*'grid'", "sweep", "--file", "g_nogrid.json"),
    _cli("json", "g_unknown.json.*unknown keys", "sweep", "--file", "g_unknown.json"),
    _cli("json", "axis 'friction' has no values", "sweep", "--file", "g_emptyaxis.json"),
    _cli("json", "empty.json.*not valid JSON", "sweep", "--file", "empty.json"),
    _cli("json", "malformed.json.*not valid JSON", "sweep", "--file", "malformed.json"),
    _cli("json", "binary.json", "sweep", "--file", BINARY_FILE),
    _cli("type", "duration", "sweep", "--file", "g_durstr.json"),
    _cli("type", "duration", "sweep", "--file", "g_durnull.json"),
    _cli("type", "record_every", "sweep", "--file", "g_recf.json"),
    _cli("type", "friction", "sweep", "--file", "g_obj.json"),
    _cli("name", "vehicle must be one of", "sweep", "--file", "g_veh.json"),
    _cli("name", "unknown grid axis", "sweep", "--file", "g_axis.json"),
    _cli("nan", "friction must be", "sweep", "--file", "g_nan.json"),
    _cli("zero", "record_every", "sweep", "--file", "g_rec0.json"),
    _cli("negative", "ramp must be", "sweep", "--file", "g_ramp.json"),
    # calibrate
    _cli("nan", "left_wheel_radius_scale", "calibrate", "--left-scale", "nan"),
    _cli("nan", "--track-belief", "calibrate", "--track-belief", "nan"),
    _cli("nan", "side", "calibrate", "--side", "nan"),
    _cli("inf", "right_wheel_radius_scale", "calibrate", "--right-scale", "inf"),
    _cli("inf", "side", "calibrate", "--side", "inf"),
    _cli("negative", "right_wheel_radius_scale", "calibrate", "--right-scale", "-1"),
    _cli("negative", "side", "calibrate", "--side", "-4"),
    _cli("zero", "--track-belief", "calibrate", "--track-belief", "0"),
    _cli("huge", "left_wheel_radius_scale", "calibrate", "--left-scale", "3"),
    _cli("huge", "side", "calibrate", "--side", "1e308"),
    _cli("unstable", "timestep 0.01.*too coarse", "calibrate", "--timestep", "0.01"),
    _cli("name", "--vehicle must be one of .* or a .json file", "calibrate", "--vehicle", "bus"),
    _cli("type", "invalid float value", "calibrate", "--side", "four"),
    # input files: regular files only, bounded in size, depth, digits, segments and duration
    _cli("special", "program file 'fifo.json' cannot be read: it is a FIFO", "program", FIFO),
    _cli("special", "'/dev/zero' cannot be read: it is a character device", "program",
         "/dev/zero"),
    _cli("special", "'fifo.json' cannot be read: it is a FIFO", "path", FIFO),
    _cli("special", "grid file 'fifo.json' cannot be read: it is a FIFO", "sweep", "--file", FIFO),
    _cli("special", "grid file '/dev/zero'.*character device", "sweep", "--file", "/dev/zero"),
    _cli("limit", "'big.json' is larger than MAX_INPUT_FILE_BYTES = 1048576", "program",
         "big.json"),
    _cli("limit", "grid file 'big.json' is larger", "sweep", "--file", "big.json"),
    _cli("limit", "'deep.json' is nested too deeply", "program", "deep.json"),
    _cli("limit", "grid file 'deep.json' is nested too deeply", "sweep", "--file", "deep.json"),
    _cli("limit", r"segments\[0\] \(halt\): duration must be a finite number >= 0 s, got an "
         "integer of about 401 digits", "program", "digits.json"),
    _cli("limit", "'digits5k.json' is not valid JSON: .*4300 digits", "program", "digits5k.json"),
    _cli("limit", "segments has 10001 entries, more than MAX_SEGMENTS = 10000", "program",
         "many.json"),
    _cli("limit", "lasts 1e\\+05 s, more than MAX_PROGRAM_DURATION = 86400 s", "program",
         "long.json"),
    _cli("limit", "MAX_PROGRAM_DURATION", "path", "long.json"),
    # outputs: every one checked before the first is written; regular files or new names only
    _cli("output", "width 100000 px exceeds", *_DRIVE, "--csv", "file.txt", "--video", "k.mp4",
         "--width", "100000"),
    _cli("output", "height 2000 px exceeds", "path", "stadium", "--csv", "file.txt", "--video",
         "k.gif", "--height", "2000"),
    _cli("special", "output file 'fifo.json' is a FIFO; give a regular file", *_DRIVE, "--csv",
         FIFO),
    _cli("special", "output file 'device.csv' is a character device", *_DRIVE, "--csv",
         DEVICE_LINK),
    _cli("special", "video file 'fifo.json' must end in", *_DRIVE, "--video", FIFO),
    _cli("special", "output file 'fifo.json' is a FIFO", *_SWEEP, "-o", FIFO),
    _cli("special", "output file 'device.csv' is a character device", "path", "stadium", "--csv",
         DEVICE_LINK),
    _cli("missing", "output file must be a non-empty path, got ''", *_DRIVE, "--csv", ""),
    _cli("missing", "video file must be a non-empty path, got ''", *_DRIVE, "--video", ""),
    _cli("missing", "output file must be a non-empty path, got ''", "path", "stadium", "--csv",
         ""),
    _cli("missing", "output file must be a non-empty path, got ''", *_SWEEP, "-o", ""),
    _cli("missing", "--out must be a non-empty path, got ''", "paper", "--out", ""),
    _cli("missing", "grid file '' does not exist", "sweep", "--file", ""),
    # one line even when the command had a note to make
    _cli("actuator", r"v_left = 20 m/s.*\(note: hw1_fast.json is planned for L = 1 m; its "
         "segments were re-planned", "path", "hw1_fast.json"),
    # drive as a twist, and view
    _cli("nan", "omega must be finite", "drive", "--v", "1", "--omega", "nan", "--duration", "1"),
    _cli("inf", r"\bv must be finite", "drive", "--v", "inf", "--omega", "0", "--duration", "1"),
    _cli("actuator", "beyond the wheel servo range", "drive", "--v", "10", "--omega", "1",
         "--duration", "1"),
    _cli("missing", "--v and --omega", "drive", "--v", "1", "--duration", "1"),
    _cli("type", "--v and --omega", "drive", "--vl", "1", "--vr", "1", "--v", "1", "--omega",
         "0", "--duration", "1"),
    _cli("zero", "--speed must be", "view", "stadium", "--speed", "0"),
    _cli("name", "neither a built-in", "view", "stadum"),
]
# fmt: on


@pytest.mark.parametrize(("kind", "argv", "match"), CLI_CASES)
def test_cli_bad_input_is_one_line_exit_2_nothing_written(kind, argv, match, workdir, capfd):
    before = snapshot(workdir)
    status, out, err = run_cli(argv, capfd)
    assert_one_line_error(status, out, err, match)
    assert snapshot(workdir) == before, "the command left or changed files"


# --- the API ------------------------------------------------------------------------------------


@dataclasses.dataclass
class Context:
    vehicle: Vehicle
    trajectory: object
    program: Program
    odometry: OdometryParams
    correction: calibration.UMBmarkCorrection


def _stepper(c: Context) -> Stepper:
    stepper = Stepper(vehicle=c.vehicle)
    stepper.reset()
    return stepper


@pytest.fixture(scope="module")
def ctx() -> Context:
    vehicle = Vehicle.build()
    program = Program((Segment(1.0, 0.5, 1.0),), half_width=vehicle.geometry.half_width)
    return Context(
        vehicle=vehicle,
        trajectory=simulate(program, vehicle=vehicle),
        program=program,
        odometry=OdometryParams.nominal(vehicle.geometry.wheel_radius, 1.8),
        correction=calibration.umbmark_correction((0, 0), (0, 0), side=4.0, half_width=1.8),
    )


def _program(*segments: Segment, half_width: float = 1.8) -> Program:
    return Program(tuple(segments), half_width=half_width)


_P = VehicleParams()
_INDOOR = VehicleParams.indoor()
_SEG = dict(_OK_SEGMENT)

# fmt: off
API_CASES = [
    # kinematics
    _api("nan", "turning_radius", "v_left", lambda c, t: kinematics.turning_radius(NAN, 1, 1.8)),
    _api("nan", "yaw_rate array", "v_right", lambda c, t: kinematics.yaw_rate(1, [1, NAN], 1.8)),
    _api("nan", "pose_at t", r"\bt must be finite", lambda c, t: kinematics.pose_at(
        (0, 0, 0), 1, 1, 1.8, NAN)),
    _api("inf", "center_speed", "v_right", lambda c, t: kinematics.center_speed(1, INF)),
    _api("inf", "wheel_speeds radius", "radius", lambda c, t: kinematics.wheel_speeds(INF, 1, 1.8)),
    _api("inf", "from_twist", r"\bv must", lambda c, t: kinematics.from_twist(-INF, 0, 1.8)),
    _api("zero", "turning_radius L", "half_width", lambda c, t: kinematics.turning_radius(
        1, 2, 0)),
    _api("negative", "yaw_rate L", "half_width", lambda c, t: kinematics.yaw_rate(1, 2, -1.8)),
    _api("negative", "wheel_points L array", "half_width", lambda c, t: kinematics.wheel_points(
        (0, 0, 0), [1.8, -1.0])),
    _api("type", "turning_radius str", "v_left", lambda c, t: kinematics.turning_radius(
        "fast", 1, 1.8)),
    _api("type", "yaw_rate None", "v_left", lambda c, t: kinematics.yaw_rate(None, 1, 1.8)),
    _api("type", "pose_at shape", "pose0", lambda c, t: kinematics.pose_at((0, 0), 1, 1, 1.8, 1)),
    _api("type", "circle_center shape", "pose", lambda c, t: kinematics.circle_center(
        [[0, 0, 0, 0]], 1, 2, 1.8)),
    _api("huge", "yaw_rate overflow", "v_left|v_right", lambda c, t: kinematics.yaw_rate(
        1e308, -1e308, 1.8)),
    # motion
    _api("nan", "classify", "v_left", lambda c, t: classify(NAN, 1)),
    _api("inf", "classify_array", "v_right", lambda c, t: classify_array([1, 2], [1, INF])),
    _api("negative", "classify tol", "tol", lambda c, t: classify(1, 1, tol=-1e-9)),
    _api("nan", "classify tol", "tol", lambda c, t: classify(1, 1, tol=NAN)),
    _api("type", "classify array", "v_left", lambda c, t: classify([1, 2], 1)),
    _api("type", "classify str tol", "tol", lambda c, t: classify(1, 1, tol="small")),
    # Segment
    _api("nan", "Segment v_left", "v_left", lambda c, t: Segment(NAN, 1, 1)),
    _api("inf", "Segment duration", "duration", lambda c, t: Segment(1, 1, INF)),
    _api("negative", "Segment duration", "duration", lambda c, t: Segment(1, 1, -1)),
    _api("type", "Segment str speed", "v_right", lambda c, t: Segment(1, "1", 1)),
    _api("type", "Segment bool speed", "v_left", lambda c, t: Segment(True, 1, 1)),
    _api("type", "Segment label", "label", lambda c, t: Segment(1, 1, 1, label=3)),
    _api("negative", "straight distance", "distance", lambda c, t: Segment.straight(-1)),
    _api("zero", "straight speed", "speed", lambda c, t: Segment.straight(5, speed=0)),
    _api("zero", "arc radius", "radius", lambda c, t: Segment.arc(0, 1, speed=1, half_width=1.8)),
    _api("negative", "arc angle", "angle", lambda c, t: Segment.arc(
        5, -1, speed=1, half_width=1.8)),
    _api("zero", "arc half_width", "half_width", lambda c, t: Segment.arc(
        5, 1, speed=1, half_width=0)),
    _api("zero", "turn equal speeds", "v_left != v_right", lambda c, t: Segment.turn(
        1, 1, 1, half_width=1.8)),
    _api("nan", "spin angle", "angle", lambda c, t: Segment.spin(NAN, half_width=1.8)),
    _api("negative", "spin wheel_speed", "wheel_speed", lambda c, t: Segment.spin(
        1, wheel_speed=-1, half_width=1.8)),
    _api("name", "pivot about", "about", lambda c, t: Segment.pivot(
        1, about="middle", half_width=1.8)),
    _api("negative", "halt duration", "duration", lambda c, t: Segment.halt(-2)),
    # Program
    _api("zero", "Program no segments", "segments", lambda c, t: Program(())),
    _api("type", "Program not a Segment", r"segments\[1\]", lambda c, t: Program(
        (Segment(1, 1, 1), (1, 1, 1)))),
    _api("negative", "Program half_width", "half_width", lambda c, t: _program(
        Segment(1, 1, 1), half_width=-1)),
    _api("type", "Program pose0 length", "pose0", lambda c, t: Program(
        (Segment(1, 1, 1),), pose0=(0, 0))),
    _api("nan", "Program pose0", r"pose0\[2\]", lambda c, t: Program(
        (Segment(1, 1, 1),), pose0=(0, 0, NAN))),
    _api("zero", "Program.sample dt", "dt", lambda c, t: c.program.sample(0)),
    _api("nan", "Program.sample dt", "dt", lambda c, t: c.program.sample(NAN)),
    # program JSON
    _api("json", "not an object", "JSON object", lambda c, t: programs.program_from_dict([1])),
    _api("json", "no segments", "segments", lambda c, t: programs.program_from_dict({})),
    _api("json", "empty segments", "segments", lambda c, t: programs.program_from_dict(
        {"segments": []})),
    _api("json", "segment not object", r"segments\[0\]", lambda c, t: programs.program_from_dict(
        {"segments": [5]})),
    _api("json", "unknown top field", "unknown field", lambda c, t: programs.program_from_dict(
        {"segments": [_SEG], "speed": 1})),
    _api("json", "missing segment field", r"segments\[0\] \(speeds\) is missing",
         lambda c, t: programs.program_from_dict(
             {"segments": [{"kind": "speeds", "v_left": 1}]})),
    _api("name", "unknown kind", r"segments\[0\]\.kind", lambda c, t: programs.program_from_dict(
        {"segments": [{"kind": "jump"}]})),
    _api("nan", "half_width keyword", "half_width", lambda c, t: programs.program_from_dict(
        {"segments": [_SEG]}, half_width=NAN)),
    _api("inf", "angle", r"segments\[0\]\.angle", lambda c, t: programs.program_from_dict(
        {"segments": [{"kind": "spin", "angle": INF}]})),
    _api("type", "pose0 strings", "pose0", lambda c, t: programs.program_from_dict(
        {"segments": [_SEG], "pose0": ["0", "0", "0"]})),
    _api("missing", "load_program", "does not exist", lambda c, t: programs.load_program(
        t / "nowhere.json")),
    _api("json", "load_program empty file", "not valid JSON", lambda c, t: programs.load_program(
        t / "empty.json")),
    _api("json", "load_program malformed", "not valid JSON", lambda c, t: programs.load_program(
        t / "malformed.json")),
    _api("type", "load_program folder", "cannot be read", lambda c, t: programs.load_program(t)),
    _api("name", "resolve_program", "neither a built-in", lambda c, t: programs.resolve_program(
        "figure8")),
    _api("name", "stadium half_width", "half_width", lambda c, t: programs.stadium(
        half_width="wide")),
    # VehicleParams
    _api("zero", "half_width", "half_width", lambda c, t: VehicleParams(half_width=0)),
    _api("nan", "wheel_radius", "wheel_radius", lambda c, t: VehicleParams(wheel_radius=NAN)),
    _api("huge", "wheel_width", "wheel_width", lambda c, t: VehicleParams(wheel_width=4.0)),
    _api("zero", "chassis_mass", "chassis_mass", lambda c, t: VehicleParams(chassis_mass=0)),
    _api("inf", "wheel_mass", "wheel_mass", lambda c, t: VehicleParams(wheel_mass=INF)),
    _api("negative", "com_height", "com_height", lambda c, t: VehicleParams(com_height=-0.5)),
    _api("zero", "caster_offset", "caster_offset", lambda c, t: VehicleParams(caster_offset=0)),
    _api("huge", "caster_radius", "caster_radius", lambda c, t: VehicleParams(caster_radius=1.0)),
    _api("negative", "com_offset side", "com_offset", lambda c, t: VehicleParams(com_offset=0.4)),
    _api("name", "caster_kind", "caster_kind", lambda c, t: VehicleParams(caster_kind="swivel")),
    _api("negative", "friction", "friction", lambda c, t: VehicleParams(friction=-0.1)),
    _api("name", "cone", "cone", lambda c, t: VehicleParams(cone="round")),
    _api("zero", "impratio", "impratio", lambda c, t: VehicleParams(impratio=0.5)),
    _api("name", "wheel_geom", "wheel_geom", lambda c, t: VehicleParams(wheel_geom="cube")),
    _api("negative", "actuator_kv", "actuator_kv", lambda c, t: VehicleParams(actuator_kv=-1)),
    _api("zero", "torque_limit", "torque_limit", lambda c, t: VehicleParams(torque_limit=0)),
    _api("nan", "max_wheel_speed", "max_wheel_speed", lambda c, t: VehicleParams(
        max_wheel_speed=NAN)),
    _api("name", "integrator", "integrator", lambda c, t: VehicleParams(integrator="RK5")),
    _api("type", "solref length", "solref", lambda c, t: VehicleParams(solref=(0.004,))),
    _api("type", "solimp order", "solimp", lambda c, t: VehicleParams(solimp=(0.995, 0.99, 1e-3))),
    _api("huge", "radius scale", "left_wheel_radius_scale", lambda c, t: VehicleParams(
        left_wheel_radius_scale=3.0)),
    _api("type", "half_width str", "half_width", lambda c, t: VehicleParams(half_width="1.8")),
    _api("type", "friction bool", "friction", lambda c, t: VehicleParams(friction=True)),
    _api("unstable", "timestep coarse", "timestep", lambda c, t: VehicleParams(timestep=0.05)),
    _api("unstable", "solref vs timestep", "solref", lambda c, t: VehicleParams(
        solref=(0.001, 1.0))),
    _api("unstable", "explicit servo", "integrator", lambda c, t: VehicleParams(
        integrator="Euler")),
    _api("zero", "timestep", "timestep", lambda c, t: VehicleParams(timestep=0.0)),
    # Vehicle.build and simulate
    _api("type", "Vehicle.build str", "params", lambda c, t: Vehicle.build("paper")),
    _api("type", "simulate program", "program", lambda c, t: simulate(
        "stadium", vehicle=c.vehicle)),
    _api("zero", "simulate record_every", "record_every", lambda c, t: simulate(
        c.program, vehicle=c.vehicle, record_every=0)),
    _api("type", "simulate record_every float", "record_every", lambda c, t: simulate(
        c.program, vehicle=c.vehicle, record_every=2.5)),
    _api("negative", "simulate max_wheel_lift", "max_wheel_lift", lambda c, t: simulate(
        c.program, vehicle=c.vehicle, max_wheel_lift=-0.01)),
    _api("nan", "simulate max_wheel_lift", "max_wheel_lift", lambda c, t: simulate(
        c.program, vehicle=c.vehicle, max_wheel_lift=NAN)),
    _api("type", "simulate params and vehicle", "params or vehicle", lambda c, t: simulate(
        c.program, _P, vehicle=c.vehicle)),
    _api("type", "simulate other L", "half_width", lambda c, t: simulate(
        _program(Segment(1, 1, 1), half_width=0.08), vehicle=c.vehicle)),
    _api("actuator", "simulate servo range", r"segments\[1\]\.v_right = 12", lambda c, t: simulate(
        _program(Segment(1, 1, 1), Segment(1, 12, 1)), vehicle=c.vehicle)),
    _api("actuator", "simulate indoor", "v_left = 1 m/s", lambda c, t: simulate(
        _program(Segment(1, 1, 1), half_width=0.08), _INDOOR)),
    _api("huge", "simulate 1e12 s", "duration", lambda c, t: simulate(
        _program(Segment(1, 1, 1e12)), vehicle=c.vehicle)),
    _api("huge", "simulate 1e300 s", "duration", lambda c, t: simulate(
        _program(Segment(1, 1, 1e300)), vehicle=c.vehicle)),
    _api("unstable", "indoor kv 1", r"at t = .* s \(segment 0\)", lambda c, t: simulate(
        Program((Segment(0.1, 0.1, 2.0),), half_width=0.08),
        dataclasses.replace(_INDOOR, actuator_kv=1.0), profile="step")),
    _api("unstable", "tiny timestep", "timestep", lambda c, t: simulate(
        c.program, VehicleParams(timestep=1e-300))),
    _api("output", "Trajectory.to_csv", "output folder", lambda c, t: c.trajectory.to_csv(
        t / "file.txt" / "out.csv")),
    _api("output", "Trajectory.to_npz", "output folder '/dev/null'",
         lambda c, t: c.trajectory.to_npz("/dev/null/out.npz")),
    # closed loop
    _api("name", "closed loop judge", "judge", lambda c, t: simulate_closed_loop(
        c.program, vehicle=c.vehicle, judge="gps")),
    _api("negative", "closed loop stop_lead", "stop_lead", lambda c, t: simulate_closed_loop(
        c.program, vehicle=c.vehicle, stop_lead=-0.1)),
    _api("zero", "closed loop heading_gain", "heading_gain", lambda c, t: simulate_closed_loop(
        c.program, vehicle=c.vehicle, heading_gain=0)),
    _api("type", "closed loop odometry", "odometry", lambda c, t: simulate_closed_loop(
        c.program, vehicle=c.vehicle, odometry="nominal")),
    # rendering
    _api("framebuffer", "open_renderer width", "width 1922 px exceeds", lambda c, t: _close(
        open_renderer(c.vehicle.model, 1922, 360))),
    _api("framebuffer", "open_renderer height", "height 1082 px exceeds", lambda c, t: _close(
        open_renderer(c.vehicle.model, 640, 1082))),
    _api("framebuffer", "open_renderer 4k", "width 3840 px exceeds", lambda c, t: _close(
        open_renderer(c.vehicle.model, 3840, 2160))),
    _api("framebuffer", "VideoRenderer", "width 1922 px exceeds", lambda c, t: VideoRenderer(
        c.trajectory, c.vehicle, options=VideoOptions(width=1922))),
    _api("framebuffer", "render_video", "height 1082 px exceeds", lambda c, t: render_video(
        c.trajectory, t / "v.mp4", vehicle=c.vehicle,
        options=VideoOptions(height=1082))),
    _api("framebuffer", "open_renderer zero", "width", lambda c, t: _close(
        open_renderer(c.vehicle.model, 0, 0))),
    _api("framebuffer", "open_renderer negative", "width", lambda c, t: _close(
        open_renderer(c.vehicle.model, -2, 360))),
    _api("type", "open_renderer str", "width", lambda c, t: _close(
        open_renderer(c.vehicle.model, "640", 360))),
    _api("type", "open_renderer float", "width", lambda c, t: _close(
        open_renderer(c.vehicle.model, 640.5, 360))),
    _api("type", "VideoOptions odd width", "width", lambda c, t: VideoOptions(width=641)),
    _api("type", "VideoOptions float height", "height", lambda c, t: VideoOptions(
        height=360.0)),
    _api("zero", "VideoOptions fps", "fps", lambda c, t: VideoOptions(fps=0)),
    _api("inf", "VideoOptions speed", "speed", lambda c, t: VideoOptions(speed=INF)),
    _api("negative", "VideoOptions duration", "duration", lambda c, t: VideoOptions(
        duration=-1)),
    _api("name", "VideoOptions camera", "camera", lambda c, t: VideoOptions(camera="side")),
    _api("huge", "VideoOptions fps", "fps", lambda c, t: VideoOptions(
        fps=1e300).frame_times(10.0)),
    _api("type", "VideoRenderer options", "options", lambda c, t: VideoRenderer(
        c.trajectory, c.vehicle, options={"width": 640})),
    _api("type", "VideoRenderer trajectory", "trajectory", lambda c, t: VideoRenderer(
        "run", c.vehicle)),
    _api("output", "render_video suffix", "must end in", lambda c, t: render_video(
        c.trajectory, t / "v.avi", vehicle=c.vehicle)),
    _api("output", "render_video folder", "output folder", lambda c, t: render_video(
        c.trajectory, t / "file.txt" / "v.mp4", vehicle=c.vehicle)),
    # sweep grids
    _api("json", "expand_grid empty", "grid", lambda c, t: sweep.expand_grid({})),
    _api("type", "expand_grid str", "grid", lambda c, t: sweep.expand_grid("friction=1")),
    _api("name", "expand_grid axis", "unknown grid axis 'frction'", lambda c, t: sweep.expand_grid(
        {"frction": [1]})),
    _api("type", "expand_grid axis name", "axis names", lambda c, t: sweep.expand_grid({1: [1]})),
    _api("zero", "expand_grid no values", "no values", lambda c, t: sweep.expand_grid(
        {"friction": []})),
    _api("nan", "expand_grid v_left", "v_left", lambda c, t: sweep.expand_grid({"v_left": [NAN]})),
    _api("nan", "expand_grid duration kw", "duration", lambda c, t: sweep.expand_grid(
        {"v_left": [1]}, duration=NAN)),
    _api("negative", "expand_grid duration", "duration", lambda c, t: sweep.expand_grid(
        {"duration": [-1]})),
    _api("huge", "expand_grid ramp", "ramp", lambda c, t: sweep.expand_grid({"ramp": [20]})),
    _api("type", "expand_grid base", "base", lambda c, t: sweep.expand_grid(
        {"friction": [1]}, base="paper")),
    _api("type", "expand_grid dict value", "friction", lambda c, t: sweep.expand_grid(
        {"friction": [{"a": 1}]})),
    _api("nan", "Case duration", "duration", lambda c, t: sweep.Case(1, 1, NAN, _P)),
    _api("inf", "Case duration", "duration", lambda c, t: sweep.Case(1, 1, INF, _P)),
    _api("zero", "run_cases none", "cases", lambda c, t: sweep.run_cases([])),
    _api("type", "run_cases not a Case", r"cases\[0\]", lambda c, t: sweep.run_cases(["x"])),
    _api("negative", "run_cases nthread", "nthread", lambda c, t: sweep.run_cases(
        sweep.expand_grid({"v_left": [1]}, duration=0.5), nthread=-1)),
    _api("zero", "run_cases max_batch", "max_batch", lambda c, t: sweep.run_cases(
        sweep.expand_grid({"v_left": [1]}, duration=0.5), max_batch=0)),
    _api("actuator", "run_sweep servo range", r"cases\[0\].*v_left", lambda c, t: sweep.run_sweep(
        {"v_left": [20]}, duration=0.5)),
    _api("type", "run_sweep base with cases", "base", lambda c, t: sweep.run_sweep(
        sweep.expand_grid({"v_left": [1]}, duration=0.5), base=_P)),
    _api("huge", "run_sweep 1e6 s", "GiB|duration", lambda c, t: sweep.run_sweep(
        {"v_left": [1]}, duration=1e6)),
    _api("name", "SweepResult.column", "no column", lambda c, t: sweep_result.SweepResult(
        ("a",), ({"a": 1},)).column("b")),
    _api("output", "SweepResult.to_csv", "output folder", lambda c, t: sweep_result.SweepResult(
        ("a",), ({"a": 1},)).to_csv(t / "file.txt" / "out.csv")),
    # calibration
    _api("name", "square_program direction", "direction", lambda c, t: calibration.square_program(
        "up", half_width=1.8)),
    _api("negative", "square_program side", "side", lambda c, t: calibration.square_program(
        "cw", side=-4, half_width=1.8)),
    _api("zero", "run_umbmark side", "side", lambda c, t: calibration.run_umbmark(
        c.vehicle, c.odometry, side=0)),
    _api("zero", "run_umbmark runs", "runs", lambda c, t: calibration.run_umbmark(
        c.vehicle, c.odometry, runs=0)),
    _api("type", "run_umbmark odometry", "odometry", lambda c, t: calibration.run_umbmark(
        c.vehicle, "nominal")),
    _api("actuator", "run_umbmark speed", "v_left|speed", lambda c, t: calibration.run_umbmark(
        c.vehicle, c.odometry, speed=20)),
    _api("huge", "run_umbmark side", "side", lambda c, t: calibration.run_umbmark(
        c.vehicle, c.odometry, side=1e308)),
    _api("nan", "umbmark_correction", "centroid_cw", lambda c, t: calibration.umbmark_correction(
        (NAN, 0), (0, 0), side=4, half_width=1.8)),
    _api("zero", "umbmark_correction side", "side", lambda c, t: calibration.umbmark_correction(
        (0, 0), (0, 0), side=0, half_width=1.8)),
    _api("negative", "umbmark_correction L", "half_width",
         lambda c, t: calibration.umbmark_correction(
             (0, 0), (0, 0), side=4, half_width=-1.8)),
    _api("huge", "umbmark_correction over-turn", "too large",
         lambda c, t: calibration.umbmark_correction((100, 0), (100, 0), side=4, half_width=1.8)),
    _api("type", "umbmark_correction shape", "centroid_ccw",
         lambda c, t: calibration.umbmark_correction(
             (0, 0), (0, 0, 0), side=4, half_width=1.8)),
    _api("zero", "fit_odometry none", "trajectories", lambda c, t: calibration.fit_odometry(
        [], c.odometry)),
    _api("type", "fit_odometry str", "trajectories", lambda c, t: calibration.fit_odometry(
        ["run"], c.odometry)),
    _api("type", "apply_correction", "odometry", lambda c, t: calibration.apply_correction(
        "nominal", c.correction)),
    _api("nan", "OdometryParams radius", "left_wheel_radius", lambda c, t: OdometryParams(
        NAN, 0.35, 1.8)),
    _api("zero", "OdometryParams ticks", "ticks_per_rev", lambda c, t: OdometryParams(
        0.35, 0.35, 1.8, ticks_per_rev=0)),
    _api("negative", "OdometryParams noise", "noise_std", lambda c, t: OdometryParams(
        0.35, 0.35, 1.8, noise_std=-1e-3)),
    # numbers only: no strings or bools converted
    _api("type", "turning_radius str", "v_left must be a number, got '1'",
         lambda c, t: kinematics.turning_radius("1", 2, 1.8)),
    _api("type", "turning_radius bools", "v_left must be a number, got True",
         lambda c, t: kinematics.turning_radius(True, False, 1.8)),
    _api("type", "yaw_rate str in a list", "v_right must be a number",
         lambda c, t: kinematics.yaw_rate(1, [1, "2"], 1.8)),
    _api("limit", "Program.sample 1e-12", r"at 1e\+12 times, more than MAX_SAMPLES = 2e\+06",
         lambda c, t: Program((Segment(1, 1, 1),)).sample(1e-12)),
    _api("limit", "program segments", "MAX_SEGMENTS = 10000", lambda c, t: (
        programs.program_from_dict({"segments": [_SEG] * 10_001}))),
    _api("limit", "program duration", "MAX_PROGRAM_DURATION = 86400 s", lambda c, t: (
        programs.program_from_dict({"segments": [{"kind": "halt", "duration": 1e5}]}))),
    _api("limit", "program 400-digit integer", "duration .* an integer of about 401 digits",
         lambda c, t: programs.program_from_dict(
             {"segments": [{"kind": "halt", "duration": 10**400}]})),
    # the input layer itself
    _api("type", "finite_number str", "x must be a finite number m, got '1'",
         lambda c, t: inputs.finite_number("x", "1", "m")),
    _api("type", "integer float", "n must be an integer >= 1, got 2.0",
         lambda c, t: inputs.integer("n", 2.0, minimum=1)),
    _api("type", "integer bool", "n must be an integer, got True",
         lambda c, t: inputs.integer("n", True)),
    _api("huge", "finite_number bounds", r"x must be a finite number in \(0, 10\] m, got 11",
         lambda c, t: inputs.finite_number("x", 11, "m", minimum=0, maximum=10, strict=True)),
    _api("name", "choice", "c must be one of 'a', 'b', got 'x'",
         lambda c, t: inputs.choice("c", "x", ("a", "b"))),
    _api("special", "load_program FIFO", "cannot be read: it is a FIFO",
         lambda c, t: programs.load_program(t / FIFO)),
    _api("special", "read_json_file /dev/zero", "'/dev/zero' cannot be read: it is a character",
         lambda c, t: inputs.read_json_file("/dev/zero", what="grid file")),
    # the output layer
    _api("special", "Trajectory.to_csv FIFO", "is a FIFO", lambda c, t: c.trajectory.to_csv(
        t / FIFO)),
    _api("special", "atomic_write FIFO", "is a FIFO", lambda c, t: outputs.atomic_write(
        t / FIFO, b"x")),
    _api("missing", "Trajectory.to_csv ''", "must be a non-empty path",
         lambda c, t: c.trajectory.to_csv("")),
    _api("missing", "render_video ''", "video file must be a non-empty path",
         lambda c, t: render_video(c.trajectory, "", vehicle=c.vehicle)),
    _api("missing", "run_paper ''", "output folder must be a non-empty path",
         lambda c, t: job.run_paper("")),
    _api("output", "run_paper under a file", "cannot be created: .*file.txt' is not a folder",
         lambda c, t: job.run_paper(t / "file.txt" / "out")),
    _api("missing", "Trajectory.from_npz", "nowhere", lambda c, t: type(c.trajectory).from_npz(
        t / "nowhere.npz")),
    _api("missing", "Trajectory.from_csv", "nowhere", lambda c, t: type(c.trajectory).from_csv(
        t / "nowhere.csv")),
    # the step API, twists, ROS parameters, the planner
    _api("nan", "Stepper.step", "V_L", lambda c, t: _stepper(c).step(NAN, 0.0)),
    _api("inf", "Stepper.step_twist", "omega must be finite", lambda c, t: _stepper(
        c).step_twist(0.0, INF)),
    _api("actuator", "Stepper.step servo range", "beyond the wheel servo range",
         lambda c, t: _stepper(c).step(0.0, 20.0)),
    _api("type", "Stepper.reset pose", "pose must be 3 numbers", lambda c, t: _stepper(
        c).reset((0.0, 0.0))),
    _api("type", "Stepper.step str", "V_R", lambda c, t: _stepper(c).step(0.0, "1")),
    _api("zero", "Stepper control_period", "control_period", lambda c, t: Stepper(
        vehicle=c.vehicle, control_period=0.0)),
    _api("missing", "Stepper before reset", "call reset", lambda c, t: Stepper(
        vehicle=c.vehicle).step(0.0, 0.0)),
    _api("nan", "Segment.twist", "omega", lambda c, t: Segment.twist(1, NAN, 1, half_width=1.8)),
    _api("negative", "Segment.twist duration", "duration", lambda c, t: Segment.twist(
        1, 0, -1, half_width=1.8)),
    _api("negative", "from_ros separation", "wheel_separation", lambda c, t: VehicleParams.from_ros(
        wheel_separation=-0.16, wheel_radius=0.033)),
    _api("zero", "from_ros multiplier", "right_wheel_radius_multiplier",
         lambda c, t: VehicleParams.from_ros(wheel_separation=0.16, wheel_radius=0.033,
                                             right_wheel_radius_multiplier=0)),
    _api("name", "from_ros unknown field", "unknown vehicle field 'mass'",
         lambda c, t: VehicleParams.from_ros(wheel_separation=0.16, wheel_radius=0.033, mass=1)),
    _api("zero", "Planner L", "half_width", lambda c, t: Planner(0)),
]
# fmt: on


def _close(renderer) -> None:
    renderer.close()


@pytest.mark.parametrize(("kind", "call", "match"), API_CASES)
def test_api_bad_input_raises_one_line_value_error(kind, call, match, ctx, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a call that wrongly writes into "." writes here, and is seen
    (tmp_path / "file.txt").write_text("keep me\n", encoding="utf-8")
    (tmp_path / "empty.json").write_text("", encoding="utf-8")
    (tmp_path / "malformed.json").write_text('{"segments": [1,', encoding="utf-8")
    os.mkfifo(tmp_path / FIFO)
    before = snapshot(tmp_path)
    with warnings.catch_warnings():
        for category in _SHOWN:
            warnings.simplefilter("error", category)
        with pytest.raises(ValueError, match=match) as raised, time_bound():
            call(ctx, tmp_path)
    assert "\n" not in str(raised.value), f"not one line: {raised.value!s}"
    assert snapshot(tmp_path) == before, "the call left or changed files"


def test_unstable_physics_is_a_simulation_error_with_time_and_segment():
    """A run the physics cannot hold is refused as a ValueError subclass with where it failed."""
    program = Program((Segment(0.1, 0.1, 2.0),), half_width=0.08)
    with pytest.raises(SimulationError) as raised:
        # a step command into a servo too stiff for these 16 g cm^2 wheels
        simulate(program, dataclasses.replace(_INDOOR, actuator_kv=1.0), profile="step")
    assert raised.value.segment == 0 and 0.0 < raised.value.time <= 2.0


# --- the docstring's counts ----------------------------------------------------------------------


def test_docstring_counts_match_the_tables():
    rows = {}
    for line in __doc__.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[-1].isdigit() and parts[-2].isdigit():
            rows[parts[0]] = (int(parts[-2]), int(parts[-1]))
    cli = Counter(case.values[0] for case in CLI_CASES)
    api = Counter(case.values[0] for case in API_CASES)
    table = {kind: (cli[kind], api[kind]) for kind in sorted({*cli, *api})}
    table["total"] = (len(CLI_CASES), len(API_CASES))
    assert rows == table


# --- Ctrl-C --------------------------------------------------------------------------------------


@pytest.mark.parametrize("command", COMMAND_MODULES)
def test_every_command_returns_130_with_one_line_on_ctrl_c(command, monkeypatch, workdir, capfd):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(
        importlib.import_module(f"twowheel_mj.commands.{command}"), "run", interrupted
    )
    argv = {
        "classify": ["classify", "1", "1"],
        "program": ["program", "stadium"],
        "drive": list(_DRIVE),
        "path": ["path", "stadium"],
        "paper": ["paper", "--out", "results"],
        "sweep": list(_SWEEP),
        "calibrate": ["calibrate"],
        "view": ["view", "stadium"],
    }[command]
    before = snapshot(workdir)
    status, out, err = run_cli(argv, capfd)
    assert status == 130
    assert err == "twowheel-mj: interrupted\n"
    assert snapshot(workdir) == before


def _csv_rows(path: Path) -> list[list[str]]:
    with path.open(encoding="utf-8", newline="") as handle:
        return list(csv.reader(handle))


class _InterruptAfter:
    """A progress callback (the sweep's bar) that presses Ctrl-C once ``steps`` are done."""

    def __init__(self, steps: int):
        self.steps = steps

    def __call__(self, done: int, total: int) -> None:
        if done > self.steps:
            raise KeyboardInterrupt

    def start_run(self, to_run: int) -> None:  # as ProgressBar's: nothing to correct
        pass

    def end_line(self) -> None:  # as ProgressBar's: nothing drawn, nothing to end
        pass


def test_sweep_interrupted_keeps_the_finished_rows_complete(monkeypatch, workdir, capfd):
    """Two schedules (0.2 s and 0.4 s runs) are two batches: ^C in the second keeps the first."""
    reference = workdir / "reference.csv"
    grid = ["sweep", "--quiet", "--grid", "v_left=0.5", "--grid", "v_right=1"]
    assert main([*grid, "--grid", "duration=0.2", "-o", str(reference)]) == 0
    capfd.readouterr()
    first_batch = round(0.2 / _P.timestep)  # physics steps of the 0.2 s run
    monkeypatch.setattr(
        "twowheel_mj.commands.sweep.ProgressBar", lambda n: _InterruptAfter(first_batch)
    )
    out = workdir / "out.csv"
    argv = [grid[0], *grid[2:], "--grid", "duration=0.2,0.4", "-o", "out.csv"]  # with the bar
    status, stdout, err = run_cli(argv, capfd)
    assert status == 130
    assert err.count("\n") == 1 and err.startswith("twowheel-mj: interrupted"), err
    assert "1 finished rows of 2" in err and "out.csv" in err
    rows = _csv_rows(out)
    assert rows == _csv_rows(reference)  # the header and the 0.2 s row, complete and exact
    assert not [p for p in workdir.iterdir() if outputs.is_temporary(p)]


def test_sweep_interrupted_before_any_row_finished_writes_no_csv(monkeypatch, workdir, capfd):
    monkeypatch.setattr("twowheel_mj.commands.sweep.ProgressBar", lambda n: _InterruptAfter(0))
    before = snapshot(workdir)
    status, out, err = run_cli([_SWEEP[0], *_SWEEP[2:], "-o", "out.csv"], capfd)
    assert status == 130 and err == "twowheel-mj: interrupted\n"
    assert snapshot(workdir) == before


def test_sweep_interrupted_while_writing_the_csv_leaves_no_file(monkeypatch, workdir, capfd):
    def interrupted_replace(source, target):
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs.os, "replace", interrupted_replace)
    before = snapshot(workdir)
    status, out, err = run_cli([*_SWEEP, "-o", "out.csv"], capfd)
    assert status == 130 and err == "twowheel-mj: interrupted\n"
    assert snapshot(workdir) == before


def test_sweep_interrupt_message_starts_its_own_line(monkeypatch, workdir, capfd):
    def run_sweep(cases, *, progress=None, **kwargs):
        progress(1, 10)  # the bar draws its first, unfinished line
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_sweep", run_sweep)
    status, out, err = run_cli([*_SWEEP[:1], *_SWEEP[2:], "-o", "out.csv"], capfd)
    assert status == 130
    assert err.splitlines()[-1].split("\r")[-1].startswith("twowheel-mj: interrupted"), repr(err)
    assert re.search(r"(^|\n)twowheel-mj: interrupted", err), repr(err)


def test_sigint_during_a_real_sweep_exits_130_and_keeps_only_complete_rows(tmp_path):
    """A real Ctrl-C (SIGINT) to ``python -m twowheel_mj sweep`` once a chunk is written."""
    out = tmp_path / "out.csv"
    command = [
        sys.executable,
        "-m",
        "twowheel_mj",
        "sweep",
        "--grid",
        # enough runs that the sweep is still running when the signal lands (40 finished
        # first once the slide model stepped in C)
        "v_left=0.5:1:400",
        "--grid",
        "v_right=1",
        "--duration",
        "10",
        "--chunk-size",
        "4",
        "-o",
        str(out),
    ]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, cwd=tmp_path)
    parts = tmp_path / "out.csv.parts"
    deadline = time.monotonic() + 120  # a bound on the wait, not a timed assertion
    while process.poll() is None and time.monotonic() < deadline:
        if parts.is_dir() and any(parts.glob("part-*.csv")):  # the first chunk is written
            break
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    err = process.stderr.read().decode()
    status = process.wait()
    assert status == 130, err
    # stderr is a pipe, not a terminal: no progress line, exactly one line for the interrupt
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert err.startswith("twowheel-mj: interrupted") and "--resume finishes it" in err, err
    assert not [p for p in tmp_path.iterdir() if outputs.is_temporary(p)]
    assert not parts.exists()  # the finished chunks assembled into out.csv
    rows = _csv_rows(out)
    assert len(rows) >= 5 and all(len(row) == len(rows[0]) for row in rows)


def test_render_interrupted_leaves_no_file(ctx, tmp_path):
    def interrupt(done: int, total: int, elapsed: float) -> None:
        if done == 2:
            raise KeyboardInterrupt

    before = snapshot(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        render_video(
            ctx.trajectory,
            tmp_path / "v.mp4",
            vehicle=ctx.vehicle,
            options=VideoOptions(width=64, height=48, speed=1.0, fps=10.0),
            progress=interrupt,
        )
    assert snapshot(tmp_path) == before


def test_cli_render_interrupted_exits_130_and_leaves_no_file(monkeypatch, workdir, capfd):
    def printer(name):
        def interrupt(done: int, total: int, elapsed: float) -> None:
            if done == 2:
                raise KeyboardInterrupt

        return interrupt

    monkeypatch.setattr(video, "_progress_printer", printer)
    before = snapshot(workdir)
    status, out, err = run_cli(
        [*_VIDEO, "--width", "64", "--height", "48", "--speed", "1", "--fps", "10"], capfd
    )
    assert status == 130 and err == "twowheel-mj: interrupted\n"
    assert snapshot(workdir) == before


def test_every_named_input_file_is_in_the_fixture():
    """Every input file the tables name exists in the fixture (a typo would test 'missing')."""
    named = {arg for case in CLI_CASES for arg in case.values[1] if arg.endswith(".json")}
    known = {*PROGRAM_FILES, *GRID_FILES, *LARGE_FILES, BINARY_FILE, FIFO, "nowhere.json",
             "no/such/folder/p.json"}  # fmt: skip
    assert named <= known, named - known


class _NotHandled(Exception):
    pass


def _not_handled(signum, frame):
    raise _NotHandled("main() left SIGTERM to the test's handler")


def test_every_command_returns_143_with_one_line_on_sigterm(monkeypatch, workdir, capfd):
    def terminated(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(10)  # the handler raises before this ends (and run_cli's alarm bounds it)

    monkeypatch.setattr(importlib.import_module("twowheel_mj.commands.drive"), "run", terminated)
    # Python's default would end the test run itself if main() installed no handler.
    previous = signal.signal(signal.SIGTERM, _not_handled)
    try:
        before = snapshot(workdir)
        status, out, err = run_cli(list(_DRIVE), capfd)
        assert signal.getsignal(signal.SIGTERM) is _not_handled  # main() put it back
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert (status, err) == (143, "twowheel-mj: terminated\n")
    assert snapshot(workdir) == before


class _FullDisk(io.FileIO):
    """A file whose every write fails as on a full disk."""

    def write(self, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize(
    "argv",
    [
        [*_DRIVE, "--csv", "out.csv"],
        [*_SWEEP, "-o", "out.csv"],
        ["paper", "--quick", "--no-video", "--out", "new/results"],
    ],
    ids=["drive --csv", "sweep -o", "paper --out"],
)
def test_a_full_disk_is_one_line_exit_2_and_leaves_nothing(argv, monkeypatch, workdir, capfd):
    """No partial file, no temporary, and no folder left by paper (it made two, both removed)."""
    monkeypatch.setattr(outputs, "open", lambda path, mode: _FullDisk(path, "wb"), raising=False)
    before = snapshot(workdir)
    status, out, err = run_cli(argv, capfd)
    assert status == 2 and "Traceback" not in err and err.count("\n") == 1, err
    assert re.search(r"error: cannot write '.*': No space left on device\n$", err), err
    assert snapshot(workdir) == before


@pytest.mark.parametrize(
    "argv",
    [
        ["classify", "1", "-1e-3"],
        ["classify", "-2.5E+0", "1"],
        ["drive", "--vl", "-1e-1", "--vr", "1", "--duration", "0.2"],
    ],
)
def test_negative_numbers_in_exponent_form_are_values(argv, workdir, capfd):
    status, out, err = run_cli(argv, capfd)
    assert (status, err) == (0, ""), err
    assert "Type" in out


def _ffmpeg_child(pid: int) -> int | None:
    """The pid of an ffmpeg that process ``pid`` started, if one runs now (Linux /proc)."""
    try:
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return None
    for child in children:
        try:
            if b"ffmpeg" in Path(f"/proc/{child}/cmdline").read_bytes():
                return int(child)
        except OSError:
            continue
    return None


SIGNAL_WAIT = 60.0
"""Seconds to wait for ffmpeg to start, and then for the command to end (each takes ~1 s)."""


@pytest.mark.skipif(
    not Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").exists(),
    reason="needs Linux /proc/PID/task/TID/children to see ffmpeg start",
)
@pytest.mark.parametrize(
    ("signum", "to_group", "status", "line"),
    [
        (signal.SIGINT, True, 130, "twowheel-mj: interrupted"),
        (signal.SIGTERM, False, 143, "twowheel-mj: terminated"),
        (signal.SIGTERM, True, 143, "twowheel-mj: terminated"),
    ],
    ids=["ctrl-c to the group", "sigterm", "sigterm to the group"],
)
def test_a_signal_while_ffmpeg_writes_ends_the_command_and_leaves_no_file(
    signum, to_group, status, line, tmp_path
):
    """``drive --video`` in its own process group, signalled once its ffmpeg runs.

    Sent to the group (as a terminal's Ctrl-C is), the signal stops ffmpeg too: that must read
    as the interrupt it is, not as "ffmpeg could not write". The render is long (2 s simulated at
    0.01x, 60 frames/s: 12000 frames) so that it is still running when the signal comes.
    """
    command = [
        sys.executable, "-m", "twowheel_mj", "drive", "--vl", "1", "--vr", "1.5",
        "--duration", "2", "--video", "v.mp4", "--width", "64", "--height", "48",
        "--fps", "60", "--speed", "0.01",
    ]  # fmt: skip
    process = subprocess.Popen(
        command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + SIGNAL_WAIT
        while _ffmpeg_child(process.pid) is None:
            assert process.poll() is None, process.communicate()[1].decode()
            assert time.monotonic() < deadline, "ffmpeg did not start"
            time.sleep(0.02)
        if to_group:
            os.killpg(process.pid, signum)
        else:
            process.send_signal(signum)
        out, err = process.communicate(timeout=SIGNAL_WAIT)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == status, err.decode()
    assert err.decode() == line + "\n"
    assert list(tmp_path.iterdir()) == []  # no video, no temporary


def test_temporaries_are_named_beside_the_target_and_given_the_usual_mode(tmp_path):
    """One naming scheme (hidden, marked, the suffix kept for ffmpeg); 0666 less the umask."""
    target = tmp_path / "run.csv"
    with outputs.writing(target) as temporary:
        assert temporary.parent == tmp_path and outputs.is_temporary(temporary)
        assert temporary.name.startswith(".run.csv.") and temporary.name.endswith(".part.csv")
        temporary.write_text("t\n", encoding="utf-8")
        assert not target.exists()  # the target appears only when the block ends
    assert target.read_text(encoding="utf-8") == "t\n"
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["run.csv"]
