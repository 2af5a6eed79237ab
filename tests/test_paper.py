"""``twowheel-mj paper --quick`` end to end, and the job's failure modes."""

import pytest

from twowheel_mj import render, report
from twowheel_mj.cli import main
from twowheel_mj.vehicle import Vehicle


def test_paper_quick_writes_figures_videos_and_report(tmp_path, capsys):
    try:
        render.open_renderer(Vehicle.build().model, 32, 32).close()
        videos = True
    except render.RenderError:
        videos = False
    out = tmp_path / "results"
    argv = ["paper", "--quick", "--out", str(out)] + ([] if videos else ["--no-video"])
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "Fig. 14" in printed and "report" in printed
    names = sorted(p.name for p in out.iterdir())
    for expected in ("fig02_p_paths.png", "fig14_motion_types.png", "fig16_stadium.png",
                     "fig18_bowtie.png", "report.md"):  # fmt: skip
        assert expected in names
    if videos:
        assert {"stadium.mp4", "bowtie.mp4"} <= set(names)
    assert not [n for n in names if n.startswith(".")]  # no temporary files left
    text = (out / "report.md").read_text()
    assert "| Fig. 10 | 0 | 5 | I | I | 1.8 |" in text
    assert "closure error" in text and "fig16_stadium.png" in text


def test_a_case_the_physics_cannot_finish_is_reported_not_raised():
    vehicle = Vehicle.build()
    result = report.run_case(vehicle, 10.0, 5.0, 8.0, experiment="Fig. 2")
    assert result.run.physics is None and "left the ground" in result.run.error
    assert result.lateral_accel > vehicle.geometry.lateral_accel_limit


@pytest.mark.parametrize("make", ["file", "under_file"])
def test_bad_out_is_one_line_exit_2(tmp_path, capsys, make):
    blocker = tmp_path / "taken"
    blocker.write_text("x")
    out = blocker if make == "file" else blocker / "sub"
    assert main(["paper", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and err.count("\n") == 1 and "Traceback" not in err
