"""Heave–pitch binned scatter and conditional PDFs (fowt.heave_pitch)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from fowt.analysis import heave_pitch as hp
from fowt.errors import FowtInputError


def ensemble(coupling: float, n_trials: int = 120, n_time: int = 601, seed: int = 0) -> xr.Dataset:
    """heave ~ N(0, 0.05); pitch = 0.3 + coupling·heave/0.05·0.2 + N(0, 0.2·√(1 − coupling²))."""
    rng = np.random.default_rng(seed)
    heave = rng.normal(0.0, 0.05, (n_trials, n_time))
    noise = rng.normal(0.0, 1.0, (n_trials, n_time))
    pitch = 0.3 + 0.2 * (coupling * heave / 0.05 + np.sqrt(1 - coupling**2) * noise)
    return xr.Dataset(
        {
            "heave": (("trial", "time"), heave, {"units": "m", "long_name": "platform heave"}),
            "pitch": (("trial", "time"), pitch, {"units": "degree", "long_name": "platform pitch"}),
        },
        coords={"trial": np.arange(n_trials), "time": np.arange(n_time) * 0.5},
    )


def test_independent_heave_and_pitch_give_a_flat_binned_mean():
    ds = ensemble(0.0)
    out = hp.binned_scatter(ds, stride=1)
    assert out.sizes["bin"] == 100 and out.sizes["edge"] == 101
    full = out["count"].values >= 200
    assert full.sum() > 40
    se = out["y_std"].values[full] / np.sqrt(out["count"].values[full])
    # every well-filled bin's mean pitch is the overall mean within 4.5 standard errors
    assert np.all(np.abs(out["y_mean"].values[full] - 0.3) < 4.5 * se)
    n = out.attrs["n_samples"]
    assert abs(out.attrs["pearson_r"]) < 4 / np.sqrt(n)
    assert abs(out.attrs["slope"]) < 4 * 0.2 / (0.05 * np.sqrt(n))
    assert abs(out.attrs["binned_r"]) < 0.5


def test_coupled_heave_and_pitch_give_the_known_slope_and_r():
    rho = 0.6
    out = hp.binned_scatter(ensemble(rho), stride=1)
    assert out.attrs["pearson_r"] == pytest.approx(rho, abs=0.01)
    assert out.attrs["slope"] == pytest.approx(rho * 0.2 / 0.05, rel=0.03)
    full = out["count"].values >= 200
    line = 0.3 + rho * 0.2 / 0.05 * out["x_mean"].values[full]
    np.testing.assert_allclose(out["y_mean"].values[full], line, atol=0.04)
    assert out.attrs["binned_r"] > 0.95


def test_bins_edges_counts_and_percentiles():
    ds = ensemble(0.3, n_trials=20, n_time=101)
    out = hp.binned_scatter(ds, bins=17, stride=20, percentiles=(87.5, 12.5, 50, 37.5, 62.5))
    x = ds["heave"].values[:, ::20]
    assert out.attrs["n_samples"] == x.size == 20 * 6  # samples 0, 20, ..., 100
    assert out["x_edges"].values[0] == x.min() and out["x_edges"].values[-1] == x.max()
    assert int(out["count"].sum()) == x.size  # the maximum falls in the last (closed) bin
    assert list(out["percentile"].values) == [12.5, 37.5, 50, 62.5, 87.5]
    filled = out["count"].values > 0
    stacked = out["y_percentile"].values[:, filled]
    assert np.all(np.diff(stacked, axis=0) >= 0)
    assert np.isnan(out["y_mean"].values[~filled]).all()
    assert out.attrs["x_units"] == "m" and out["y_mean"].attrs["units"] == "degree"


def test_pitch_binned_by_heave_and_the_reverse():
    ds = ensemble(0.0, n_trials=30, n_time=201)
    a = hp.binned_scatter(ds, x="pitch", y="heave", bins=50, stride=5)
    assert a.attrs["x"] == "pitch" and a.attrs["y"] == "heave"
    assert a["x_edges"].values[-1] == ds["pitch"].values[:, ::5].max()


def test_conditional_pdfs_overlap_when_independent_and_separate_when_coupled(tmp_path):
    ind = hp.conditional_pdfs(ensemble(0.0, n_trials=400, n_time=301), bins=40)
    cou = hp.conditional_pdfs(ensemble(0.9, n_trials=400, n_time=301), bins=40)
    assert list(ind["given"].values) == ["heave", "pitch"]
    assert list(ind["response"].values) == ["pitch", "heave"]
    assert int(ind["count"].sel(given="heave", kind="at_max")) == 400  # one per trial
    for ds in (ind, cou):
        widths = np.diff(ds["edges"].values, axis=1)
        np.testing.assert_allclose((ds["density"] * widths[:, None, :]).sum("bin").values, 1.0)
    # independent: the PDFs of pitch at heave maxima and minima are alike (KS does not reject)
    assert float(ind["ks_pvalue"].sel(given="heave", pair="at_max~at_min")) > 0.001
    assert float(ind["overlap"].sel(given="heave", pair="at_max~at_min")) > 0.75
    # coupled: pitch at heave maxima is shifted up, at minima down; the PDFs barely overlap
    assert float(cou["mean"].sel(given="heave", kind="at_max")) > 0.5
    assert float(cou["mean"].sel(given="heave", kind="at_min")) < 0.1
    assert float(cou["overlap"].sel(given="heave", pair="at_max~at_min")) < 0.1
    assert float(cou["ks_pvalue"].sel(given="heave", pair="at_max~at_min")) < 1e-10
    from fowt.figures import events as event_figures

    binned = hp.binned_scatter(ensemble(0.0, n_trials=40, n_time=101), stride=2)
    event_figures.plot_heave_pitch([binned], ind, str(tmp_path / "hp.png"))
    assert (tmp_path / "hp.png").stat().st_size > 1000


def test_threshold_mode_takes_the_tails_of_the_pooled_samples():
    ds = ensemble(0.0, n_trials=50, n_time=401)
    out = hp.conditional_pdfs(ds, mode="threshold", tail=0.02, stride=1)
    n = 50 * 401
    assert int(out["count"].sel(given="pitch", kind="at_max")) == pytest.approx(0.02 * n, rel=0.05)
    assert int(out["count"].sel(given="pitch", kind="all")) == n


@pytest.mark.parametrize(
    "kwargs, field",
    [({"bins": 0}, "bins"), ({"stride": 0}, "stride"), ({"x": "pitch", "y": "pitch"}, "heave-pitch"),
     ({"x": "surge"}, "variable"), ({"percentiles": (101,)}, "percentiles")],
)
def test_bad_input_is_a_one_line_error(kwargs, field):
    with pytest.raises(FowtInputError) as info:
        hp.binned_scatter(ensemble(0.0, n_trials=3, n_time=11), **kwargs)
    assert "\n" not in str(info.value) and str(info.value).startswith(field)
