"""Per-trial extremes, the co-occurrence table and GEV fits (fowt.extremes)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from scipy import stats

from fowt.analysis import extremes
from fowt.errors import FowtInputError

TRUE = {"c": -0.15, "loc": 10.0, "scale": 2.0}  # SciPy's c: xi = +0.15, a heavy upper tail


def ensemble(n_trials: int = 23, n_time: int = 41, seed: int = 3) -> xr.Dataset:
    rng = np.random.default_rng(seed)
    t = np.arange(n_time) * 0.5
    data = {
        "surge": (("trial", "time"), rng.normal(2.0, 0.8, (n_trials, n_time)), {"units": "m", "long_name": "surge"}),
        "pitch": (("trial", "time"), rng.normal(0.1, 0.3, (n_trials, n_time)), {"units": "degree"}),
        "heave": (("trial", "time"), rng.normal(0.0, 0.05, (n_trials, n_time)), {"units": "m"}),
        "wind_seed": (("trial",), np.arange(n_trials, dtype=np.uint64)),
    }
    return xr.Dataset(data, coords={"trial": np.arange(100, 100 + n_trials), "time": ("time", t, {"units": "s"})})


def test_trial_extremes_match_numpy_and_skip_nan():
    ds = ensemble()
    ds["surge"][4, :] = np.nan  # a diverged trial
    ds["surge"][5, 7] = np.nan
    out = extremes.trial_extremes(ds)
    for name in ("surge", "pitch", "heave"):
        v = ds[name].values
        expected = np.array([np.nan if np.isnan(r).all() else np.nanmax(r) for r in v])
        np.testing.assert_array_equal(out[f"{name}_max"].values, expected)
        ok = ~np.isnan(v).all(axis=1)
        idx = np.array([np.nanargmax(r) for r in v[ok]])
        np.testing.assert_array_equal(out[f"{name}_time_of_max"].values[ok], ds["time"].values[idx])
        idx = np.array([np.nanargmin(r) for r in v[ok]])
        np.testing.assert_array_equal(out[f"{name}_time_of_min"].values[ok], ds["time"].values[idx])
        np.testing.assert_array_equal(out[f"{name}_min"].values[ok], np.nanmin(v[ok], axis=1))
    assert np.isnan(out["surge_max"].values[4]) and np.isnan(out["surge_time_of_max"].values[4])
    assert list(out["trial"].values) == list(ds["trial"].values)
    assert out["surge_max"].attrs["units"] == "m" and out["surge_time_of_max"].attrs["units"] == "s"


def test_results_do_not_depend_on_the_block_size():
    ds = ensemble(37, 29)
    whole = extremes.trial_extremes(ds)
    blocks = extremes.trial_extremes(ds, max_block_bytes=8 * 37 * 3 * 4)  # four samples of every trial per block
    xr.testing.assert_identical(whole, blocks)
    pd.testing.assert_frame_equal(extremes.cooccurrence(ds), extremes.cooccurrence(ds, max_block_bytes=2000))


def test_cooccurrence_is_consistent_with_argmax():
    ds = ensemble()
    table = extremes.cooccurrence(ds)
    channels = ["surge", "heave", "pitch"]  # the paper's panel order
    assert list(table.columns) == ["trial", "variable", "kind", "time_s", "sample", *channels]
    assert len(table) == ds.sizes["trial"] * 3 * 2
    for _, row in table.iterrows():
        values = ds.sel(trial=row.trial)
        series = values[row.variable].values
        expected = int(np.argmax(series) if row.kind == "max" else np.argmin(series))
        assert row["sample"] == expected
        assert row.time_s == ds["time"].values[expected]
        assert row[row.variable] == (series.max() if row.kind == "max" else series.min())
        for c in channels:  # every channel's value at that time
            assert row[c] == values[c].values[expected]
    # ordering: trial, then variable in panel order, then max before min
    first = table[table.trial == 100]
    assert list(zip(first.variable, first.kind)) == [(v, k) for v in channels for k in ("max", "min")]


def test_gev_fit_recovers_known_parameters():
    x = stats.genextreme.rvs(TRUE["c"], loc=TRUE["loc"], scale=TRUE["scale"], size=4000, random_state=11)
    fit = extremes.fit_gev(x, n_boot=0)
    # standard errors at n = 4000: ~0.012 (c), ~0.035 (loc), ~0.026 (scale); allow about 4 of them
    assert fit["shape_c"] == pytest.approx(TRUE["c"], abs=0.05)
    assert fit["shape_xi"] == pytest.approx(-TRUE["c"], abs=0.05)
    assert fit["loc"] == pytest.approx(TRUE["loc"], abs=0.15)
    assert fit["scale"] == pytest.approx(TRUE["scale"], abs=0.1)
    for n, level in fit["return_levels"].items():
        assert level == pytest.approx(stats.genextreme.isf(1 / n, fit["shape_c"], fit["loc"], fit["scale"]))
    levels = [fit["return_levels"][n] for n in (10.0, 100.0, 1000.0, 10000.0)]
    assert np.all(np.diff(levels) > 0)
    # the 1-in-100 level of the true distribution is exceeded by about 1 % of the sample
    assert np.mean(x > fit["return_levels"][100.0]) == pytest.approx(0.01, abs=0.005)


def test_gev_matches_pyextremes_on_the_same_sample():
    pyextremes = pytest.importorskip("pyextremes")
    x = stats.genextreme.rvs(-0.1, loc=3.0, scale=0.5, size=1500, random_state=5)
    ours = extremes.fit_gev(x, n_boot=0, return_periods=(10, 100))
    series = pd.Series(x, index=pd.date_range("2000-01-01", periods=x.size, freq="h"))
    model = pyextremes.get_model("MLE", extremes=series, distribution="genextreme")
    theirs = model.fit_parameters
    # both are maximum likelihood on the same data: the same optimum within optimizer tolerance
    assert ours["shape_c"] == pytest.approx(theirs["c"], abs=5e-3)
    assert ours["loc"] == pytest.approx(theirs["loc"], rel=1e-3)
    assert ours["scale"] == pytest.approx(theirs["scale"], rel=2e-3)
    rv, _, _ = model.get_return_value(exceedance_probability=[0.1, 0.01])
    np.testing.assert_allclose([ours["return_levels"][10.0], ours["return_levels"][100.0]], rv, rtol=2e-3)


def test_bootstrap_interval_contains_the_true_value():
    x = stats.genextreme.rvs(TRUE["c"], loc=TRUE["loc"], scale=TRUE["scale"], size=600, random_state=2)
    fit = extremes.fit_gev(x, n_boot=150, seed=4)
    assert fit["n_boot_ok"] >= 140
    true = {"shape_c": TRUE["c"], "loc": TRUE["loc"], "scale": TRUE["scale"]}
    for name, value in true.items():
        low, high = fit["ci"][name]
        assert low < value < high, (name, low, value, high)
        assert low < fit[name] < high
    level_true = stats.genextreme.isf(0.01, TRUE["c"], TRUE["loc"], TRUE["scale"])
    low, high = fit["return_level_ci"][100.0]
    assert low < level_true < high
    # the interval narrows with more data
    wider = extremes.fit_gev(x[:150], n_boot=150, seed=4)
    assert np.diff(wider["ci"]["loc"])[0] > np.diff(fit["ci"]["loc"])[0]
    # same seed, same interval
    assert extremes.fit_gev(x, n_boot=150, seed=4)["ci"] == fit["ci"]


def test_minima_are_fitted_on_the_original_scale():
    x = stats.genextreme.rvs(TRUE["c"], loc=TRUE["loc"], scale=TRUE["scale"], size=3000, random_state=8)
    fit_max = extremes.fit_gev(x, n_boot=0)
    fit_min = extremes.fit_gev(-x, n_boot=0, kind="min")
    assert fit_min["loc"] == pytest.approx(-fit_max["loc"], rel=1e-6)
    assert fit_min["scale"] == pytest.approx(fit_max["scale"], rel=1e-6)
    assert fit_min["return_levels"][100.0] == pytest.approx(-fit_max["return_levels"][100.0], rel=1e-6)
    # a minimum falls below its 1-in-100 level about 1 % of the time
    assert np.mean(-x < fit_min["return_levels"][100.0]) == pytest.approx(0.01, abs=0.005)


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: extremes.fit_gev([1.0, 2.0, 3.0]), "gev"),
        (lambda: extremes.fit_gev(np.ones(50)), "gev"),
        (lambda: extremes.fit_gev(np.arange(50.0), n_boot=-1), "n_boot"),
        (lambda: extremes.fit_gev(np.arange(50.0), kind="mean"), "gev kind"),
        (lambda: extremes.fit_gev(np.arange(50.0), return_periods=(1,)), "return_periods"),
        (lambda: extremes.fit_gev(np.arange(50.0), confidence=1.5), "confidence"),
    ],
)
def test_bad_input_is_a_one_line_error(call, field):
    with pytest.raises(FowtInputError) as info:
        call()
    assert "\n" not in str(info.value) and str(info.value).startswith(field)


def test_summary_fits_each_variable_and_notes_what_cannot_be_fitted(tmp_path):
    ds = ensemble(60, 50)
    ds["blade_pitch"] = (("trial", "time"), np.zeros((60, 50)), {"units": "degree"})  # always at its limit
    summary = extremes.summarize_extremes(ds, ["surge", "blade_pitch"], n_boot=5)
    gev = summary.gev.set_index(["variable", "kind"])
    assert set(gev.index) == {("surge", "max"), ("surge", "min"), ("blade_pitch", "max"), ("blade_pitch", "min")}
    assert np.isfinite(gev.loc[("surge", "max"), "rl_100"]) and gev.loc[("surge", "max"), "note"] == ""
    assert "spread" in gev.loc[("blade_pitch", "max"), "note"]
    assert ("surge", "min") in summary.fits
    assert len(summary.cooccurrence) == 60 * 4 * 2
    summary.gev.to_csv(tmp_path / "gev.csv", index=False)  # flat: writes as is
    from fowt.figures import events as event_figures

    out = event_figures.plot_gev(summary.extremes["surge_max"].values, summary.fits[("surge", "max")],
                                 str(tmp_path / "gev.png"), variable="surge", units="m")
    assert (tmp_path / "gev.png").stat().st_size > 1000 and out.endswith("gev.png")


def test_the_table_rows_say_when_bootstrap_refits_did_not_converge(monkeypatch, caplog):
    fitted = extremes.fit_gev_weighted

    def two_fail(x, weights, start):  # the first two resamples' refits do not converge (the point fit is one row)
        params = fitted(x, weights, start)
        if weights.shape[0] > 1:
            params[:2] = np.nan
        return params

    monkeypatch.setattr(extremes, "fit_gev_weighted", two_fail)
    with caplog.at_level("WARNING", logger="fowt.analysis.extremes"):
        summary = extremes.summarize_extremes(ensemble(60, 50), ["surge"], n_boot=20)
    gev = summary.gev.set_index(["variable", "kind"])
    expected = "bootstrap: 2 of 20 refits did not converge and are left out of the intervals"
    assert list(gev["note"]) == [expected, expected] and list(gev["n_boot_ok"]) == [18, 18]
    assert sorted(r.getMessage() for r in caplog.records) == [
        f"GEV fit of the surge {kind} (60 values): {expected}" for kind in ("max", "min")]
