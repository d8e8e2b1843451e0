"""The windowed Gaussian KDE is SciPy's gaussian_kde to rounding, and cheaper only by what it skips."""

import numpy as np
import pytest
from scipy import stats

from fowt.analysis import kde


def _scipy(samples, x):
    fitted = stats.gaussian_kde(samples)
    return fitted(x), float(np.sqrt(fitted.covariance[0, 0]))


@pytest.mark.parametrize("n", [2, 7, 1000, 70_000])
def test_matches_scipy_on_the_distributions_grid(n):
    samples = np.random.default_rng(n).standard_t(4, n) * 0.3 + 1.5
    reference, bandwidth = _scipy(samples, np.zeros(1))
    x = np.linspace(samples.min() - 3 * bandwidth, samples.max() + 3 * bandwidth, 256)
    expected = stats.gaussian_kde(samples)(x)
    one_kernel_peak = 1.0 / (n * bandwidth * np.sqrt(2 * np.pi))
    np.testing.assert_allclose(kde.gaussian_kde_on_grid(samples, x, bandwidth), expected, rtol=1e-12,
                               atol=1e-31 * one_kernel_peak)


def test_uneven_grid_and_samples_beyond_it():
    rng = np.random.default_rng(1)
    samples = np.concatenate([rng.normal(0.0, 1.0, 5000), [40.0, -55.0]])  # two far outside the grid
    _, bandwidth = _scipy(samples, np.zeros(1))
    x = np.sort(rng.uniform(-4.0, 4.0, 300))
    np.testing.assert_allclose(kde.gaussian_kde_on_grid(samples, x, bandwidth),
                               stats.gaussian_kde(samples)(x), rtol=1e-12, atol=0)


def test_only_kernels_within_the_cutoff_are_summed():
    x = np.array([0.0])
    inside = kde.gaussian_kde_on_grid(np.array([11.9]), x, 1.0)[0]
    assert inside == pytest.approx(np.exp(-0.5 * 11.9**2) / np.sqrt(2 * np.pi), rel=1e-12)
    assert kde.gaussian_kde_on_grid(np.array([12.1]), x, 1.0)[0] == 0.0


def test_no_samples_is_nan():
    assert np.isnan(kde.gaussian_kde_on_grid(np.array([]), np.linspace(0, 1, 5), 0.1)).all()
