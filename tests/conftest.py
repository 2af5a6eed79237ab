"""Test-session setup: render offscreen with Mesa's EGL unless the caller chose a backend, and run
the suite on every core when pytest-xdist is installed (the test extra has it).

MuJoCo reads MUJOCO_GL once, at its first import; test modules import the physics (and so
mujoco) before the renderer, so the choice is made here, before any of them.

Parallel runs (docs/testing.md): a plain ``python -m pytest`` (the whole suite, or a folder, or
several files) runs on ``-n auto`` workers with ``--dist loadfile``: each test file runs whole on
one worker, so its module-scoped fixtures (the quick paper job, the notebook, a Dask cluster)
are built once. One file, ``-n 0``, ``-p no:xdist``, ``--pdb``, ``--collect-only`` or a
mutation run (mutmut sets MUTANT_UNDER_TEST) stay serial, as pytest itself would run them.
"""

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


def _one_file(args: list[str]) -> bool:
    """Whether the command line names a single test file (or tests within one file)."""
    files = {arg.split("::", 1)[0] for arg in args}
    return len(files) == 1 and not Path(next(iter(files))).is_dir()


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    option = config.option
    if not hasattr(option, "numprocesses"):  # pytest-xdist not installed, or -p no:xdist
        return
    if option.numprocesses is not None or option.dist != "no":  # the caller chose
        return
    if (
        os.environ.get("PYTEST_XDIST_WORKER")
        or os.environ.get("MUTANT_UNDER_TEST")
        or config.getoption("usepdb", False)
        or config.getoption("collectonly", False)
        or _one_file(config.args or ["tests"])
    ):
        return
    option.numprocesses = "auto"
    option.dist = "loadfile"


SLOW = (
    # The end-to-end cases, by node id (file::test, or a whole file): each 60 s or more of wall
    # time in `--durations=40` of the whole suite at load 8-19 on 2 cores (docs/testing.md),
    # about 15 s or more on a quiet core. Kept here, not as decorators in each file, so the
    # list is one place; a renamed test drops out of the slow set, never out of the suite.
    "tests/test_paper.py",  # the quick paper job (module fixture, 205 s)
    "tests/test_notebook.py",  # the slip notebook under SLIP_QUICK=1 (192 s)
    "tests/test_calibration.py::test_calibrate_cli",  # 219 s
    "tests/test_calibration.py::test_umbmark_recovers_planted_errors",  # 165 s
    "tests/test_closed_loop.py::test_path_cli_closed_loop",  # 156 s
    "tests/test_closed_loop.py::test_heading_hold_and_lead_beat_pure_closed_loop_on_the_bowtie",
    "tests/test_cli.py::test_the_readme_script_runs_and_makes_what_it_says",  # 70 s
    "tests/test_sweep.py::test_batched_trajectories_are_bit_identical_to_simulate",  # 69 s
    "tests/test_tracker.py::test_a_ramped_hold_keeps_the_bowtie_corners_under_slip",  # 63 s
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    slow = pytest.mark.slow
    for item in items:
        file, _, name = item.nodeid.partition("::")
        test = name.split("[", 1)[0]
        if file in SLOW or f"{file}::{test}" in SLOW:
            item.add_marker(slow)


def python_slide_loop(monkeypatch) -> None:
    """The engines built after this step the Coulomb slide model in Python (no C loop)."""
    from twowheel_mj.physics import slide_native

    monkeypatch.setattr(slide_native, "library", lambda: None)


def require_c_slide_loop() -> None:
    """Skip where the C slide loop does not build (no C compiler), but fail instead where
    ``TWOWHEEL_MJ_REQUIRE_NATIVE=1`` (CI sets it): a C file that stopped compiling must not
    turn every test of it into a skip."""
    import os

    from twowheel_mj.physics import slide_native

    if slide_native.library() is None:
        if os.environ.get("TWOWHEEL_MJ_REQUIRE_NATIVE") == "1":
            pytest.fail("the C slide loop did not build (TWOWHEEL_MJ_REQUIRE_NATIVE=1)")
        pytest.skip("the C slide loop did not build here (no C compiler?)")


@pytest.fixture(params=["C", "Python"])
def slide_loop(request, monkeypatch) -> str:
    """The test once with the Coulomb slide model's loop in C, once in Python."""
    if request.param == "Python":
        python_slide_loop(monkeypatch)
    else:
        require_c_slide_loop()
    return request.param
