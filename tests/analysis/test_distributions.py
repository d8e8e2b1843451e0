"""PDFs of pooled states and per-trial extremes (fowt.distributions)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from fowt.analysis import distributions
from fowt.errors import FowtInputError
from fowt.figures import distributions as distributions_figures


def ensemble(n_trials: int = 60, n_time: int = 301, seed: int = 3) -> xr.Dataset:
    rng = np.random.default_rng(seed)
    t = np.arange(n_time) * 0.5
    heave = rng.normal(-0.01, 0.05, (n_trials, n_time))
    pitch = rng.gumbel(0.1, 0.02, (n_trials, n_time)).astype(np.float32)
    return xr.Dataset(
        {
            "heave": (("trial", "time"), heave, {"units": "m", "long_name": "heave"}),
            "pitch": (("trial", "time"), pitch, {"units": "deg", "long_name": "pitch angle"}),
        },
        coords={"trial": np.arange(100, 100 + n_trials), "time": ("time", t, {"units": "s"})},
        attrs={"preset": "paper"},
    )


def test_histograms_integrate_to_one():
    out = distributions.compute_distributions(ensemble(), bins=37)
    for name in ("heave", "pitch"):
        density = out[f"{name}_hist_density"].values
        widths = np.diff(out[f"{name}_hist_edges"].values, axis=1)
        assert density.shape == (3, 37)
        np.testing.assert_allclose((density * widths).sum(axis=1), 1.0, rtol=1e-12)


def test_trial_extremes_equal_xarray_reductions():
    ds = ensemble()
    ds["heave"][5, 7] = np.nan  # skipped, as Dataset.max does
    out = distributions.compute_distributions(ds, max_block_bytes=301 * 8 * 7)  # several time blocks
    for name in ("heave", "pitch"):
        np.testing.assert_array_equal(out[f"{name}_trial_max"].values, ds[name].max("time").values)
        np.testing.assert_array_equal(out[f"{name}_trial_min"].values, ds[name].min("time").values)
    np.testing.assert_array_equal(out["trial"].values, ds["trial"].values)
    # the extremes' histograms are of those arrays
    density, edges = np.histogram(ds["pitch"].max("time").values.astype(np.float64), bins=100, density=True)
    np.testing.assert_array_equal(out["pitch_hist_density"].sel(kind="max").values, density)
    np.testing.assert_array_equal(out["pitch_hist_edges"].sel(kind="max").values, edges)


def test_kde_of_normal_sample_is_close_to_normal_pdf():
    rng = np.random.default_rng(11)
    ds = xr.Dataset({"surge": (("trial", "time"), rng.normal(2.0, 0.5, (400, 100)), {"units": "m"})})
    out = distributions.compute_distributions(ds, stride=1)
    x = out["surge_kde_x"].sel(kind="state").values
    y = out["surge_kde_density"].sel(kind="state").values
    truth = stats.norm.pdf(x, 2.0, 0.5)
    # n = 40 000, Scott bandwidth h ≈ 0.06: at the peak the bias is ≈ 0.006 and the noise SE ≈ 0.01
    assert np.max(np.abs(y - truth)) < 0.04 * truth.max()
    assert np.trapezoid(np.abs(y - truth), x) < 0.03  # L1 distance of the densities
    assert x[0] < 2.0 - 4 * 0.5 and x[-1] > 2.0 + 4 * 0.5  # the grid covers the tails
    np.testing.assert_allclose(np.trapezoid(y, x), 1.0, atol=1e-3)
    # and it is scipy's own KDE of the pooled samples
    np.testing.assert_allclose(y, stats.gaussian_kde(ds["surge"].values.ravel())(x), rtol=1e-12)


def test_stride_is_honoured():
    n_trials, n_time, stride = 8, 95, 20
    values = np.full((n_trials, n_time), 1000.0)
    kept = np.arange(0, n_time, stride)  # 0, 20, 40, 60, 80
    values[:, kept] = np.random.default_rng(0).uniform(0.0, 1.0, (n_trials, kept.size))
    ds = xr.Dataset({"surge": (("trial", "time"), values, {"units": "m"})}, coords={"time": np.arange(n_time) * 0.5})
    out = distributions.compute_distributions(ds, bins=10, stride=stride)
    assert out["surge_count"].sel(kind="state").item() == n_trials * kept.size
    edges = out["surge_hist_edges"].sel(kind="state").values
    assert edges[0] == values[:, kept].min() and edges[-1] == values[:, kept].max()
    assert out["surge_trial_max"].values.tolist() == [1000.0] * n_trials  # extremes use every sample
    assert out.attrs["stride"] == stride and out.attrs["state_sample_spacing_s"] == 10.0


def test_layout_and_attrs():
    out = distributions.compute_distributions(ensemble(), bins=12, kde_points=50)
    assert list(out["kind"].values) == ["state", "max", "min"]
    assert out["pitch_kde_density"].dims == ("kind", "point") and out.sizes["point"] == 50
    assert out["pitch_hist_edges"].sizes["edge"] == 13
    assert out["pitch_hist_density"].attrs["units"] == "deg-1"
    assert out["pitch_hist_edges"].attrs["units"] == "deg"
    assert out["pitch_trial_max"].attrs["units"] == "deg" and "maximum" in out["pitch_trial_max"].attrs["long_name"]
    assert out.attrs["n_trials"] == 60 and out.attrs["bins"] == 12 and out.attrs["preset"] == "paper"


def test_constant_variable_has_histogram_but_no_kde():
    ds = ensemble(5, 30)
    ds["blade_pitch"] = (("trial", "time"), np.zeros((5, 30)), {"units": "deg"})
    out = distributions.compute_distributions(ds, variables=["blade_pitch"], bins=4)
    assert np.isnan(out["blade_pitch_kde_density"].values).all()
    widths = np.diff(out["blade_pitch_hist_edges"].values, axis=1)
    np.testing.assert_allclose((out["blade_pitch_hist_density"].values * widths).sum(axis=1), 1.0)


def test_chunked_store_equals_in_memory(tmp_path):
    ds = ensemble(33, 120)
    reference = distributions.compute_distributions(ds, bins=20, kde_points=30)
    store = tmp_path / "e.zarr"
    ds.chunk({"trial": 10}).to_zarr(store, mode="w", consolidated=False)
    lazy = xr.open_zarr(store, consolidated=False)
    xr.testing.assert_identical(
        distributions.compute_distributions(lazy, bins=20, kde_points=30, max_block_bytes=120 * 8 * 10), reference
    )


@pytest.mark.parametrize("kw", [{"bins": 0}, {"stride": 0}, {"bins": 2.5}, {"kde_points": 1}])
def test_bad_arguments(kw):
    with pytest.raises(FowtInputError):
        distributions.compute_distributions(ensemble(3, 10), **kw)


def test_plot_distributions_writes_png(tmp_path):
    out = distributions.compute_distributions(ensemble(), bins=30, kde_points=64)
    path = tmp_path / "pdf.png"
    distributions_figures.plot_distributions(out, str(path))
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 10_000
