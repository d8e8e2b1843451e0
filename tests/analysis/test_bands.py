"""Per-time percentile bands across trials (fowt.bands)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from fowt.analysis import bands, blocks
from fowt.errors import FowtInputError
from fowt.figures import bands as bands_figures

PCTS = bands.DEFAULT_PERCENTILES


def synthetic_ensemble(n_trials: int, n_time: int, *, sigma: float = 0.7, seed: int = 1, dtype=np.float64) -> xr.Dataset:
    """Trial-wise N(μ(t), σ) surge and a lognormal 'rotor speed', with CF attrs."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_time) * 0.5
    mu = 2.0 + np.sin(t / 30.0)
    surge = mu + sigma * rng.standard_normal((n_trials, n_time))
    rotor = np.exp(0.1 * rng.standard_normal((n_trials, n_time))) * 12.1
    return xr.Dataset(
        {
            "surge": (("trial", "time"), surge.astype(dtype), {"units": "m", "long_name": "surge"}),
            "rotor_speed": (("trial", "time"), rotor.astype(dtype), {"units": "rpm", "long_name": "rotor speed"}),
            "wind_seed": (("trial",), np.arange(n_trials, dtype=np.uint64)),
        },
        coords={
            "trial": np.arange(n_trials),
            "time": ("time", t, {"units": "s", "long_name": "time since the end of the spin-up"}),
        },
        attrs={"preset": "paper", "root_seed": 7},
    )


def test_small_case_equals_numpy_and_scipy_exactly():
    ds = synthetic_ensemble(7, 11)
    out = bands.compute_bands(ds, PCTS)
    values = ds["surge"].values
    np.testing.assert_array_equal(out["surge"].values, np.percentile(values, PCTS, axis=0))
    np.testing.assert_array_equal(out["surge_min"].values, values.min(axis=0))
    np.testing.assert_array_equal(out["surge_max"].values, values.max(axis=0))
    # scipy's linear ("type 7") quantile is the same definition
    for i, p in enumerate(PCTS):
        expected = stats.mstats.mquantiles(values, prob=[p / 100.0], alphap=1.0, betap=1.0, axis=0)[0]
        np.testing.assert_allclose(out["surge"].isel(percentile=i).values, expected, rtol=0, atol=1e-12)
    assert list(out["percentile"].values) == list(PCTS)
    assert out.sizes == {"percentile": len(PCTS), "time": 11}


def test_large_case_matches_normal_quantiles():
    sigma = 0.7
    ds = synthetic_ensemble(20000, 4, sigma=sigma)
    out = bands.compute_bands(ds, PCTS, variables=["surge"])
    mu = 2.0 + np.sin(ds["time"].values / 30.0)
    for i, p in enumerate(PCTS):
        expected = mu + sigma * stats.norm.ppf(p / 100.0)
        # standard error of a sample quantile: sqrt(p(1-p)/n)/pdf; 1 % tails: ~0.013σ; allow ~5 SE
        se = np.sqrt(p / 100 * (1 - p / 100) / 20000) / stats.norm.pdf(stats.norm.ppf(p / 100)) * sigma
        np.testing.assert_allclose(out["surge"].isel(percentile=i).values, expected, atol=5 * se)


def test_monotone_and_inside_envelope():
    ds = synthetic_ensemble(301, 50)
    out = bands.compute_bands(ds, PCTS)
    for name in ("surge", "rotor_speed"):
        stacked = np.vstack([out[f"{name}_min"].values, out[name].values, out[f"{name}_max"].values])
        assert np.all(np.diff(stacked, axis=0) >= 0.0)
        assert np.all(out[f"{name}_min"].values < out[f"{name}_max"].values)


def test_percentiles_sorted_and_deduplicated_and_extremes():
    ds = synthetic_ensemble(9, 5)
    out = bands.compute_bands(ds, [50, 0, 100, 50, 12.5])
    assert list(out["percentile"].values) == [0, 12.5, 50, 100]
    np.testing.assert_array_equal(out["surge"].sel(percentile=0).values, out["surge_min"].values)
    np.testing.assert_array_equal(out["surge"].sel(percentile=100).values, out["surge_max"].values)


@pytest.mark.parametrize("bad", [[], [101], [-1], [np.nan], ["x"]])
def test_bad_percentiles_are_input_errors(bad):
    with pytest.raises(FowtInputError, match="percentiles"):
        bands.compute_bands(synthetic_ensemble(3, 4), bad)


def test_chunked_equals_in_memory_exactly(tmp_path):
    ds = synthetic_ensemble(40, 203, dtype=np.float32)
    reference = bands.compute_bands(ds, PCTS)
    # tiny block budget: many time blocks
    xr.testing.assert_identical(bands.compute_bands(ds, PCTS, max_block_bytes=40 * 8 * 7), reference)
    # dask-backed, chunked along both dims
    xr.testing.assert_identical(bands.compute_bands(ds.chunk({"trial": 13, "time": 50}), PCTS, max_block_bytes=40 * 8 * 60), reference)
    # lazily opened Zarr, without dask
    store = tmp_path / "ensemble.zarr"
    ds.chunk({"trial": 16, "time": 64}).to_zarr(store, mode="w", consolidated=False)
    lazy = xr.open_zarr(store, chunks=None, consolidated=False)
    assert blocks.chunk_hint(lazy["surge"], "time") == 64
    xr.testing.assert_identical(bands.compute_bands(lazy, PCTS, max_block_bytes=40 * 8 * 100), reference)


def test_float32_input_is_reduced_in_float64():
    ds = synthetic_ensemble(6, 3, dtype=np.float32)
    out = bands.compute_bands(ds, PCTS)
    assert out["surge"].dtype == np.float64
    expected = np.percentile(ds["surge"].values.astype(np.float64), PCTS, axis=0)
    np.testing.assert_array_equal(out["surge"].values, expected)


def test_attrs_coords_and_variables():
    ds = synthetic_ensemble(5, 6)
    out = bands.compute_bands(ds, PCTS)
    assert set(out.data_vars) == {"surge", "surge_min", "surge_max", "rotor_speed", "rotor_speed_min", "rotor_speed_max"}
    assert out.attrs["n_trials"] == 5
    assert out.attrs["preset"] == "paper" and out.attrs["root_seed"] == 7
    assert out.attrs["percentiles"] == list(PCTS)
    assert out["surge"].attrs["units"] == "m" and out["surge"].attrs["long_name"] == "surge"
    assert out["rotor_speed_max"].attrs["units"] == "rpm"
    assert "maximum" in out["rotor_speed_max"].attrs["long_name"]
    assert out["surge_min"].attrs["cell_methods"] == "trial: minimum"
    assert out["time"].attrs == ds["time"].attrs
    np.testing.assert_array_equal(out["time"].values, ds["time"].values)
    assert out["percentile"].attrs["units"] == "percent"


def test_nan_trial_is_ignored_and_counted():
    ds = synthetic_ensemble(10, 4)
    ds["surge"][3, 1] = np.nan
    out = bands.compute_bands(ds, PCTS, variables=["surge"])
    good = np.delete(ds["surge"].values[:, 1], 3)
    np.testing.assert_array_equal(out["surge"].isel(time=1).values, np.percentile(good, PCTS))
    assert out["surge"].attrs["n_missing"] == 1
    assert np.isfinite(out["surge_max"].values).all()


def test_unknown_variable_and_missing_dims():
    ds = synthetic_ensemble(3, 4)
    with pytest.raises(FowtInputError, match="wind_seed"):
        bands.compute_bands(ds, PCTS, variables=["wind_seed"])
    with pytest.raises(FowtInputError, match="trial"):
        bands.compute_bands(ds.isel(trial=0), PCTS)


def test_plot_bands_writes_png(tmp_path):
    ds = synthetic_ensemble(30, 40)
    out = bands.compute_bands(ds, PCTS)
    path = tmp_path / "figs" / "bands.png"
    bands_figures.plot_bands(out, str(path), trajectory=ds.isel(trial=[2]), trajectory_label="trial 2")
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 10_000
    assert not [p for p in path.parent.iterdir() if p.name != "bands.png"]  # no temporary left
