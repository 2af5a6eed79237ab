"""The mutation exercise: plant each known bug, run the tests that must catch it, restore the file.

Run from the repository root (several minutes on 2 cores)::

    python tests/mutations.py            # every bug
    python tests/mutations.py fit-no-polish classify-straight-5x

Each bug is an exact text edit of one file at the current code. When the code around it has
moved, the entry says "pattern not found": re-plant the bug by hand (docs/testing.md says what
each one breaks) and update the entry. The original file is written back whatever happens.
Exit status 0 when every planted bug made at least one of its tests fail.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclasses.dataclass(frozen=True)
class Mutation:
    """One planted bug: (old, new) edits of ``path`` (a notebook: of its cells' sources)."""

    name: str
    path: str
    edits: tuple[tuple[str, str], ...]
    tests: tuple[str, ...]


def _one(name, path, old, new, *tests):
    return Mutation(name, path, ((old, new),), tests)


PLOTS, NOTEBOOK = "twowheel_mj/paper/plots.py", "notebooks/slip_effects.ipynb"

MUTATIONS = (
    _one(
        "fig2-physics-line-removed", PLOTS,
        'physics_line(ax, run.physics.x, run.physics.y, "P", color)',
        'physics_line(ax, [], [], "P", color)',
        "tests/test_plots.py::test_fig2_draws_each_run_and_its_closed_form",
        "tests/test_paper.py::test_fig2_draws_each_physics_run_beside_its_closed_form",
    ),
    _one(
        "fig2-plan-line-removed", PLOTS,
        "reference = band(ax, run.plan.x, run.plan.y, color)",
        "reference = band(ax, [], [], color)",
        "tests/test_plots.py::test_fig2_draws_each_run_and_its_closed_form",
    ),
    _one(
        "fig18-physics-lines-removed", PLOTS,
        "physics_line(ax, points[mask, 0], points[mask, 1], name,",
        "physics_line(ax, points[mask, 0][:0], points[mask, 1][:0], name,",
        "tests/test_plots.py::test_path_figure_draws_every_sample_and_the_plan",
        "tests/test_paper.py::test_fig14_marks_every_case_and_fig18_draws_every_sample",
    ),
    _one(
        "fig18-plan-lines-removed", PLOTS,
        "    for points in (plan.pose[:, :2], plan.left, plan.right):\n"
        "        band(ax, points[:, 0], points[:, 1], GREY)",
        "    for points in (plan.pose[:, :2], plan.left, plan.right):\n        pass",
        "tests/test_plots.py::test_path_figure_draws_every_sample_and_the_plan",
    ),
    _one(
        "notebook-radius-selected-by-equality", NOTEBOOK,
        'np.isclose(accel.column("radius_analytic"), radius, rtol=1e-9)',
        'accel.column("radius_analytic") == radius',
        "tests/test_notebook.py",
    ),
    Mutation(
        "notebook-two-plots-emptied", NOTEBOOK,
        (
            ('ax.semilogy(rows.column("friction"), np.abs(rows.column("yaw_rate_error")), "o-"',
             'ax.semilogy([], [], "o-"'),
            ('ax.loglog(pred, measured, "o")', 'ax.loglog(pred, measured * np.nan, "o")'),
        ),
        ("tests/test_notebook.py",),
    ),
    _one(
        "notebook-servo-floor-10pct-off", NOTEBOOK,
        "total_mass=GEOMETRY.total_mass, half_width=L",
        "total_mass=1.1 * GEOMETRY.total_mass, half_width=L",
        "tests/test_notebook.py",
    ),
    _one(
        "fit-no-polish", "twowheel_mj/physics/analysis.py",
        "for _ in range(5):  # Gauss-Newton", "for _ in range(0):  # Gauss-Newton",
        "tests/test_analysis.py",
    ),
    _one(
        "fit-step-reversed", "twowheel_mj/physics/analysis.py",
        "center = center + step", "center = center - step",
        "tests/test_analysis.py",
    ),
    _one(
        "classify-straight-5x", "twowheel_mj/analytic/motion.py",
        "no_turn = np.abs(difference) <= tol", "no_turn = np.abs(difference) <= 5 * tol",
        "tests/test_motion.py",
    ),
    _one(
        "classify-spin-halt-2x", "twowheel_mj/analytic/motion.py",
        "no_travel = np.abs(total) <= tol", "no_travel = np.abs(total) <= 2 * tol",
        "tests/test_motion.py",
    ),
    _one(
        "sweep-flip-one-sample-short", "twowheel_mj/physics/engines.py",
        "self.n_recorded[sim] = self._samples", "self.n_recorded[sim] = self._samples - 1",
        "tests/test_sweep.py::test_a_flip_stops_only_that_run_at_the_serial_runners_time",
    ),
    _one(
        "report-prints-analytic-as-measured", "twowheel_mj/paper/report.py",
        "number_text(steady.yaw_rate_measured),", "number_text(steady.yaw_rate_analytic),",
        "tests/test_paper.py::test_report_rows_are_the_measurements_of_their_own_runs",
    ),
    _one(
        "render-chooses-no-backend", "twowheel_mj/render/renderer.py",
        "\nselect_gl_backend()  # before anything", "\npass  # before anything",
        "tests/test_render.py::test_the_renderer_chooses_a_headless_backend_before_mujoco_loads",
    ),
    _one(
        "stepper-holds-one-step-long", "twowheel_mj/control/stepper.py",
        "n = steps - loop.step % steps", "n = steps + 1 - loop.step % steps",
        "tests/test_stepper.py::test_stepped_commands_equal_the_program_bit_for_bit",
    ),
    _one(
        "loop-drops-the-period-end-sample", "twowheel_mj/physics/loop.py",
        "            if self.step % every:\n                self.sample()",
        "            if self.step % every:\n                pass",
        "tests/test_stepper.py::test_every_period_end_is_a_sample",
    ),
    _one(
        "twist-omega-sign", "twowheel_mj/analytic/kinematics.py",
        "return _scalar_or_array(speed - rate * length), _scalar_or_array(speed + rate * length)",
        "return _scalar_or_array(speed + rate * length), _scalar_or_array(speed - rate * length)",
        "tests/test_stepper.py::test_drive_twist_reports_r_2",
    ),
    _one(
        "ros-separation-taken-as-l", "twowheel_mj/physics/ros.py",
        '"half_width": 0.5 * separation * multipliers[0],',
        '"half_width": separation * multipliers[0],',
        "tests/test_stepper.py::test_from_ros_maps_the_parameters",
    ),
    _one(
        "env-error-lateral-sign", "twowheel_mj/control/env.py",
        "                -s * dx + c * dy,", "                s * dx - c * dy,",
        "tests/test_env.py::test_observation_errors_are_in_the_body_frame",
    ),
    _one(
        "stepper-fault-never-checked", "twowheel_mj/physics/loop.py",
        "        if not engine.fine(values):", "        if False:",
        "tests/test_stepper.py::test_a_fault_ends_the_episode",
    ),
    _one(
        "stepper-ramp-hold-jumps", "twowheel_mj/control/stepper.py",
        "loop.send(start + change * (i / n), accel, self._segment)",
        "loop.send(start + change, accel, self._segment)",
        "tests/test_stepper.py::test_a_ramped_hold_ends_each_period_on_its_command",
        "tests/test_tracker.py::test_a_ramped_hold_keeps_the_bowtie_corners_under_slip",
    ),
    _one(
        "tracker-published-reverse-heading-gain", "twowheel_mj/control/tracker.py",
        "max(abs(v_ref) * gains.k_theta", "max(v_ref * gains.k_theta", "tests/test_tracker.py",
    ),
    _one(
        "tracker-lateral-term-sign", "twowheel_mj/control/tracker.py",
        "omega_ref + v_ref * gains.k_y", "omega_ref - v_ref * gains.k_y", "tests/test_tracker.py",
    ),
    _one(
        "tracker-body-error-lateral-sign", "twowheel_mj/control/tracker.py",
        "-sin * dx + cos * dy", "sin * dx + cos * dy", "tests/test_tracker.py",
    ),
    _one(
        "tracker-deviation-arc-direction", "twowheel_mj/control/tracker.py",
        "math.copysign(1.0, sweep) * (np.arctan2", "(np.arctan2", "tests/test_tracker.py",
    ),
    # Issue 26's planted bugs that each once passed the whole suite (each now caught by its own
    # module's test file; the analytic and store ones are also among mutmut's mutants).
    _one(
        "blend-width-from-smaller-change", "twowheel_mj/analytic/profiles.py",
        "widths = [float(np.max(np.abs(b - a))) / accel",
        "widths = [float(np.min(np.abs(b - a))) / accel",
        "tests/test_blends.py",
    ),
    _one(
        "blends-start-half-a-width-late", "twowheel_mj/analytic/profiles.py",
        "shift = widths[0] / 2", "shift = widths[0]", "tests/test_blends.py",
    ),
    _one(
        "reference-row-0-from-the-last-piece", "twowheel_mj/physics/assembly.py",
        'at_steps, side="right") - 1', 'at_steps, side="left") - 1', "tests/test_sim.py",
    ),
    _one(
        "reference-time-step-halved", "twowheel_mj/physics/assembly.py",
        "since = (at_steps - command_steps[piece]) * timestep",
        "since = (at_steps - command_steps[piece]) * timestep / 2", "tests/test_sim.py",
    ),
    _one(
        "csv-wheel-speed-and-angle-swapped", "twowheel_mj/physics/trajectory.py",
        '"wheel_speed_left", "wheel_speed_right", "wheel_angle_left", "wheel_angle_right",',
        '"wheel_angle_left", "wheel_angle_right", "wheel_speed_left", "wheel_speed_right",',
        "tests/test_sim.py",
    ),
    _one(
        "encoders-round-to-nearest", "twowheel_mj/control/odometry.py",
        "math.floor(phi_left / q) * q, math.floor(phi_right / q) * q",
        "round(phi_left / q) * q, round(phi_right / q) * q", "tests/test_odometry.py",
    ),
    _one(
        "report-r-analytic-prints-measured", "twowheel_mj/paper/report.py",
        "                number_text(steady.radius_analytic),",
        "                number_text(radius_measured),", "tests/test_report_table.py",
    ),
    _one(
        "env-effort-weight-doubled", "twowheel_mj/control/env.py",
        "effort_term = -self.effort_weight * effort",
        "effort_term = -2 * self.effort_weight * effort",
        "tests/test_env_reward.py",
    ),
    _one(
        "stepper-ramp-hold-from-zero", "twowheel_mj/control/stepper.py",
        "start = np.array(previous) / self.wheel_radius", "start = np.zeros(2)",
        "tests/test_stepper.py",
    ),
    _one(
        "sweep-resume-forgets-stored-rows", "twowheel_mj/study/sweep_store.py",
        "                keys.add(cells[at])\n        return keys\n",
        "                keys.add(cells[at])\n        return set(list(keys)[:1])\n",
        "tests/test_sweep.py",
    ),
    _one(
        "sweep-rows-in-the-order-found", "twowheel_mj/study/sweep_store.py",
        "    ours = first[at[hit]]", "    ours = np.sort(first[at[hit]])",
        "tests/test_sweep.py",
    ),
    _one(
        "servo-feedforward-off", "twowheel_mj/physics/feedforward.py",
        "self.enabled = enabled", "self.enabled = False",
        "tests/test_sim.py::test_recorded_quantities_are_physical",
        "tests/test_stepper.py::test_the_readme_stepper_example_circles_at_r",
    ),
    _one(
        "c-slide-force-torque-dropped", "twowheel_mj/physics/slide_native.c",
        "    row[3] = height[k] * fy;", "    row[3] = 0.0;",
        "tests/test_slide_native.py", "tests/test_batch_rolled.py",
    ),
    _one(
        "c-slide-lone-wheel-rule-off", "twowheel_mj/physics/slide_native.c",
        "(busy[1 - k] || speed > c->lone_slide_speed)", "(busy[1 - k] || speed > c->slide_speed)",
        "tests/test_slide_native.py", "tests/test_batch_rolled.py",
    ),
    _one(
        "c-slide-rollback-not-restored", "twowheel_mj/physics/slide_native.c",
        "  if (status) {  // as before the call, for the stepped way",
        "  if (0) {  // as before the call, for the stepped way",
        "tests/test_batch_rolled.py",
    ),
    _one(
        "c-slide-warnings-swallowed", "twowheel_mj/physics/slide_native.c",
        "    if (forward_to) {", "    if (0) {",
        "tests/test_slide_native.py",
    ),
    _one(
        "sweep-interrupt-drops-the-chunk-that-ran", "twowheel_mj/study/sweep.py",
        "the chunk is still to take\n                raise\n",
        "the chunk is still to take\n                measuring.clear()\n                raise\n",
        "tests/test_nothing_lost.py",
    ),
    _one(
        "single-run-error-taken-for-a-chunk", "twowheel_mj/physics/rolled.py",
        "        if status:\n            if status == 2:",
        "        if status == 1:\n            if status == 2:",
        "tests/test_rolled.py::test_a_mujoco_error_inside_a_chunk_raises_as_the_stepped_loop_does",
    ),
    _one(
        "c-period-fault-never-checked", "twowheel_mj/physics/loop.py",
        "        if not fine:\n            self._unchecked = 1\n            self.check()\n"
        "        return True",
        "        return True",
        "tests/test_stepper.py::test_a_fault_ends_the_episode",
    ),
    _one(
        "c-period-speed-axes-swapped", "twowheel_mj/physics/slide_native.c",
        "out[3] = r[6] * cos(heading) + r[7] * sin(heading);",
        "out[3] = r[7] * cos(heading) + r[6] * sin(heading);",
        "tests/test_stepper_observations.py",
    ),
    _one(
        "c-period-feedforward-dropped", "twowheel_mj/physics/slide_native.c",
        "  if (p->feedforward) {  // `ServoFeedforward._servo`",
        "  if (0) {  // `ServoFeedforward._servo`",
        "tests/test_stepper.py::test_stepped_commands_equal_the_program_bit_for_bit",
    ),
    _one(
        "video-signals-not-held-while-ffmpeg-starts", "twowheel_mj/render/video.py",
        "            with _signals_held():", "            with contextlib.nullcontext():",
        "tests/test_render.py::test_a_signal_while_ffmpeg_starts_leaves_no_ffmpeg_and_no_file",
    ),
    _one(
        "c-slide-error-loses-the-function", "twowheel_mj/physics/slide_native.c",
        '"%s: %s", msg->func, msg->subject', '"%s", msg->subject',
        "tests/test_slide_native.py",
    ),
)  # fmt: skip


def _planted(mutation: Mutation, original: str) -> str:
    """The file's text with the bug in, or a ValueError naming the edit that no longer fits."""
    if mutation.path.endswith(".ipynb"):
        import nbformat

        notebook = nbformat.reads(original, as_version=4)
        for old, new in mutation.edits:
            cells = [cell for cell in notebook.cells if old in cell.source]
            if len(cells) != 1:
                raise ValueError(f"pattern not found once in a cell: {old!r}")
            cells[0].source = cells[0].source.replace(old, new)
        return nbformat.writes(notebook)
    text = original
    for old, new in mutation.edits:
        if text.count(old) != 1:
            raise ValueError(f"pattern not found once: {old!r}")
        text = text.replace(old, new)
    return text


def run(mutation: Mutation) -> bool | None:
    """Plant, test, restore. True: caught; False: survived; None: could not be planted."""
    path = ROOT / mutation.path
    original = path.read_text()
    try:
        mutated = _planted(mutation, original)
    except ValueError as error:
        print(f"{mutation.name}: {error}")
        return None
    try:
        path.write_text(mutated)
        # Serial (no xdist): under xdist, -x stops the workers with exit 2 ("interrupted"),
        # which would read as "could not run" for a bug that was caught.
        done = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
             "-p", "no:xdist", *mutation.tests],
            cwd=ROOT, capture_output=True, text=True,
        )  # fmt: skip
    finally:
        path.write_text(original)
    if done.returncode not in (0, 1):  # 2-5: interrupted, internal or usage error, no tests
        print(f"{mutation.name}: pytest could not run its tests (exit {done.returncode}):")
        print(done.stdout[-2000:] + done.stderr[-2000:])
        return None
    failed = [line for line in done.stdout.splitlines() if line.startswith(("FAILED", "ERROR"))]
    print(f"{mutation.name}: " + ("caught by " + "; ".join(failed) if failed else "SURVIVED"))
    return done.returncode == 1


def main(names: list[str]) -> int:
    known = {m.name: m for m in MUTATIONS}
    unknown = [name for name in names if name not in known]
    if unknown:
        print(f"unknown mutation(s) {', '.join(unknown)}; known: {', '.join(known)}")
        return 2
    results = [run(known[name]) for name in (names or list(known))]
    return 0 if all(result is True for result in results) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
