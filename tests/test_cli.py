"""The CLI's analytic commands: output, and one-line errors with exit status 2."""

import subprocess
import sys

import pytest

from twowheel_mj.cli import main


def test_classify_prints_type_radius_and_rate(capsys):
    assert main(["classify", "2", "1"]) == 0
    out = capsys.readouterr().out
    assert "Type III: turn right forward" in out
    assert "R = -5.4 m" in out and "omega = -0.277778 rad/s" in out


def test_classify_negative_speeds(capsys):
    assert main(["classify", "--", "-5", "5"]) == 0
    assert "Type IV" in capsys.readouterr().out


def test_program_lists_waypoints(capsys):
    assert main(["program", "stadium"]) == 0
    out = capsys.readouterr().out
    assert "6 segments" in out and "(  -5.000,  -10.800" in out


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["classify", "nan", "1"], "v_left must be finite"),
        (["classify", "1", "inf"], "v_right must be finite"),
        (["classify", "1"], "the following arguments are required"),
        (["classify", "1", "x"], "invalid float value"),
        (["classify", "1", "2", "--half-width", "0"], "half_width must be"),
        (["program", "nowhere.json"], "does not exist"),
        (["program", "sideways"], "neither a built-in"),
        (["nosuchcommand"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_module_entry_point_runs():
    result = subprocess.run(
        [sys.executable, "-m", "twowheel_mj", "classify", "1", "1"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0 and "Type II" in result.stdout


def test_only_the_command_layer_knows_argparse():
    # Library functions take plain values; parsing stays in cli.py and commands/.
    from pathlib import Path

    import twowheel_mj

    package = Path(twowheel_mj.__file__).parent
    library = [p for p in package.rglob("*.py") if "commands" not in p.parts and p.name != "cli.py"]
    assert len(library) > 10
    assert [p.name for p in library if "argparse" in p.read_text()] == []


def test_the_package_exports_what_a_user_reaches_for_without_loading_mujoco():
    # The analytic half is imported eagerly; the physics names load mujoco on first use only.
    import subprocess
    import sys

    code = (
        "import sys, twowheel_mj\n"
        "assert 'mujoco' not in sys.modules, 'import twowheel_mj loaded mujoco'\n"
        "names = ['simulate', 'VehicleParams', 'Vehicle', 'Trajectory', 'Program', 'Segment',\n"
        "         'stadium', 'bowtie', 'profile_program', 'simulate_closed_loop']\n"
        "assert set(names) <= set(twowheel_mj.__all__)\n"
        "assert all(callable(getattr(twowheel_mj, n)) for n in names)\n"
        "assert 'mujoco' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_the_readme_script_runs_and_makes_what_it_says(tmp_path, monkeypatch):
    # The README's library example, run as a user would paste it (in an empty folder).
    import pathlib
    import re

    readme = (pathlib.Path(__file__).parents[1] / "README.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- library-example -->\n```python\n(.*?)```", readme, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "README.md", "exec"), {})
    assert (tmp_path / "stadium.png").stat().st_size > 0
    assert (tmp_path / "stadium.mp4").stat().st_size > 0
