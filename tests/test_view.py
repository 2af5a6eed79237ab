"""``twowheel-mj view``: without a display one line and exit 2; the loop it runs, headless."""

import numpy as np
import pytest

from twowheel_mj.analytic.profiles import profile_program
from twowheel_mj.analytic.programs import stadium
from twowheel_mj.cli import main
from twowheel_mj.commands import view
from twowheel_mj.control.stepper import Stepper
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.vehicle import Vehicle


def test_no_display_is_one_line_and_exit_2(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(view.sys, "platform", "linux")
    assert main(["view", "stadium"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("twowheel-mj view: error: no display") and "--video" in err


def test_bad_speed_is_refused_before_any_window(capsys):
    assert main(["view", "stadium", "--speed", "0"]) == 2
    assert "--speed must be" in capsys.readouterr().err


def test_the_viewer_loop_drives_the_program_through_the_step_api():
    """The loop the viewer runs, without the window: the profile sampled at each period's middle
    and held, to the program's end. It ends where the profile's kinematics end (measured 0.7 mm
    on the stadium, 1.1 mm on the bow-tie: the ramps held as 20 ms samples and the servo lag;
    bound 5 mm) and stops early when asked to."""
    vehicle = Vehicle.build(VehicleParams.paper())
    program = stadium()
    profile = profile_program(program, max_accel=vehicle.params.accel_limit)
    stepper = Stepper(vehicle=vehicle)
    stepper.reset(program.pose0)
    periods = list(view.drive(stepper, profile))
    assert len(periods) == int(np.ceil(profile.duration / 0.02 - 1e-9))
    end = profile.pose(np.array([profile.duration]))[0]
    assert np.hypot(*(stepper.observation().pose[:2] - end[:2])) < 0.005
    stepper.reset(program.pose0)
    assert len(list(view.drive(stepper, profile, stop=lambda: stepper.steps >= 100))) == 10


@pytest.mark.parametrize("platform, display, expected", [("linux", "", False),
                                                          ("linux", ":0", True),
                                                          ("darwin", "", True)])  # fmt: skip
def test_has_display(monkeypatch, platform, display, expected):
    monkeypatch.setattr(view.sys, "platform", platform)
    monkeypatch.setenv("DISPLAY", display)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert view.has_display() is expected
