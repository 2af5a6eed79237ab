"""Analysis helpers on synthetic data where the answer is known exactly."""

import numpy as np
import pytest

from twowheel_mj.physics.analysis import fit_circle


def test_fit_circle_recovers_a_known_circle():
    angle = np.linspace(0.3, 2.0, 50)  # a partial arc, the hard case for algebraic fits
    points = np.column_stack([3.0 + 5.4 * np.cos(angle), -1.0 + 5.4 * np.sin(angle)])
    fit = fit_circle(points)
    np.testing.assert_allclose(fit.center, [3.0, -1.0], atol=1e-9)
    assert fit.radius == pytest.approx(5.4, rel=1e-12)
    assert fit.residual < 1e-9


def test_fit_circle_with_noise_stays_close():
    rng = np.random.default_rng(2345)
    angle = np.linspace(0, 2 * np.pi, 200)
    points = np.column_stack([np.cos(angle), np.sin(angle)]) * 2.0
    points += rng.normal(0, 1e-3, points.shape)
    fit = fit_circle(points)
    # 1 mm noise on 200 points: the radius estimate's standard error is ~1e-3/sqrt(200) ~ 7e-5 m
    assert fit.radius == pytest.approx(2.0, abs=5e-4)
    assert fit.residual == pytest.approx(1e-3, rel=0.2)


def geometric_fit_by_search(points, guess, half=1.0, rounds=18):
    """Reference: the centre minimising sum (|p - c| - r)^2 (r = mean distance), by a grid search
    over c that shrinks 4x a round. No algebra, no Jacobian: independent of `fit_circle`."""
    centre = np.asarray(guess, dtype=float)
    for _ in range(rounds):
        offsets = np.linspace(-half, half, 41)
        cx, cy = np.meshgrid(centre[0] + offsets, centre[1] + offsets)
        grid = np.stack([cx, cy], axis=-1)[:, :, None, :]
        distance = np.linalg.norm(points - grid, axis=-1)
        cost = np.sum((distance - distance.mean(axis=-1, keepdims=True)) ** 2, axis=-1)
        i, j = np.unravel_index(np.argmin(cost), cost.shape)
        centre, half = grid[i, j, 0], half / 4
    distance = np.linalg.norm(points - centre, axis=1)
    return centre, distance.mean(), np.sqrt(np.mean((distance - distance.mean()) ** 2))


def test_fit_circle_on_a_noisy_partial_arc_is_the_geometric_fit():
    # A 1 rad arc (MIN_FIT_ANGLE, the shortest that steady_state fits) with 2 cm noise: the
    # algebraic (Kasa) fit is biased here by 4.5 cm in the centre and 6 cm in the radius, so only
    # the geometric polish lands on the reference.
    rng = np.random.default_rng(2345)
    angle = np.linspace(0.3, 1.3, 100)
    points = np.column_stack([3.0 + 5.4 * np.cos(angle), -1.0 + 5.4 * np.sin(angle)])
    points += rng.normal(0.0, 0.02, points.shape)
    centre, radius, rms = geometric_fit_by_search(points, guess=(3.0, -1.0))
    fit = fit_circle(points)
    # Both minimise one cost, whose minimum is flat: its minimiser is fixed to ~sqrt(eps) of the
    # 5 m scale (measured agreement 5e-9 m); 1e-6 m is 200x that and 4e4x below the Kasa bias.
    np.testing.assert_allclose(fit.center, centre, atol=1e-6)
    assert fit.radius == pytest.approx(radius, abs=1e-6)
    assert fit.residual == pytest.approx(rms, rel=1e-9)  # the same points, the same circle


def test_fit_circle_needs_three_points():
    with pytest.raises(ValueError, match="points must have shape"):
        fit_circle(np.zeros((2, 2)))
