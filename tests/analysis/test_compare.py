"""fowt.analysis.compare: band statistics of two studies and their paired bootstrap differences."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from scipy import stats

from fowt import cli
from fowt.analysis.compare import CHANNELS, STATISTICS, compare_ensembles, ensemble_statistics
from fowt.errors import FowtInputError


def ensemble(seed: int = 0, n_trials: int = 40, n_time: int = 30, scale: float = 1.0) -> xr.Dataset:
    rng = np.random.default_rng(seed)
    data = {name: (("trial", "time"), scale * rng.normal(1.0 + i, 0.5, size=(n_trials, n_time)), {"units": "m"})
            for i, name in enumerate(CHANNELS)}
    coords = {"trial": np.arange(n_trials), "time": np.arange(n_time) * 0.5,
              "wind_seed": ("trial", np.arange(n_trials, dtype=np.uint64) + 7),
              "wave_seed": ("trial", np.arange(n_trials, dtype=np.uint64) + 9)}
    return xr.Dataset(data, coords=coords)


def test_statistics_match_the_definitions_sample_by_sample():
    values = np.random.default_rng(3).normal(size=(25, 12))
    medians, widths, ranges = [], [], []
    for column in values.T:
        ordered = np.sort(column)
        medians.append(np.percentile(ordered, 50.0))
        widths.append(np.percentile(ordered, 87.5) - np.percentile(ordered, 12.5))
        ranges.append(ordered[-1] - ordered[0])
    np.testing.assert_allclose(ensemble_statistics(values), [np.mean(medians), np.mean(widths), np.mean(ranges)], rtol=1e-12)


def test_a_study_against_itself_differs_by_nothing():
    table = compare_ensembles(ensemble(), ensemble(), ("x", "y"), n_boot=20)
    assert list(table["statistic"].unique()) == list(STATISTICS) and len(table) == len(CHANNELS) * 3
    np.testing.assert_array_equal(table[["difference", "relative_difference", "ci_low", "ci_high"]].to_numpy(), 0.0)
    np.testing.assert_array_equal(table["x"], table["y"])


def test_a_scaled_study_shows_the_scale_in_every_statistic_with_a_tight_interval():
    a, b = ensemble(), ensemble(scale=1.1)
    table = compare_ensembles(a, b, n_boot=30, stride=3)
    spread = table[table["statistic"] != "median"]
    np.testing.assert_allclose(spread["relative_difference"], 0.1, rtol=1e-9)
    np.testing.assert_allclose(spread[["ci_low", "ci_high"]].to_numpy(), 0.1, rtol=1e-9)
    np.testing.assert_allclose(table["difference"], table["b"] - table["a"], rtol=1e-12)
    # a median's shift is measured in the reference's band widths (a median may be zero)
    medians = table[table["statistic"] == "median"].set_index("channel")
    widths = table[table["statistic"] == "band_width"].set_index("channel")
    np.testing.assert_allclose(medians["relative_difference"], 0.1 * medians["a"] / widths["a"], rtol=1e-9)


def test_an_independent_study_gets_an_interval_that_covers_its_difference():
    table = compare_ensembles(ensemble(0, n_trials=200), ensemble(1, n_trials=200), n_boot=100)
    widths = table["ci_high"] - table["ci_low"]
    assert (widths > 0).all()
    assert ((table["ci_low"] <= table["relative_difference"]) & (table["relative_difference"] <= table["ci_high"])).all()


def test_unpaired_studies_are_refused():
    other = ensemble().assign_coords(wave_seed=("trial", np.arange(40, dtype=np.uint64)))
    with pytest.raises(FowtInputError, match="wave_seeds differ"):
        compare_ensembles(ensemble(), other)
    with pytest.raises(FowtInputError, match="different trials"):
        compare_ensembles(ensemble(), ensemble(n_trials=39))


def test_fowt_compare_writes_the_table_and_the_figure(tmp_path, capsys):
    for name, scale in (("a", 1.0), ("b", 1.05)):
        ensemble(scale=scale).to_zarr(tmp_path / name / "ensemble.zarr", zarr_format=3, consolidated=True)
    out, figure = tmp_path / "compare.csv", tmp_path / "compare.png"
    code = cli.main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--names", "A", "B",
                     "--output", str(out), "--figure", str(figure), "--n-boot", "10", "--stride", "2"])
    assert code == 0
    table = pd.read_csv(out)
    assert list(table.columns) == ["channel", "units", "statistic", "A", "B", "difference", "relative_difference",
                                   "ci_low", "ci_high"]
    np.testing.assert_allclose(table[table["statistic"] == "band_width"]["relative_difference"], 0.05, rtol=1e-5)
    assert figure.stat().st_size > 0
    assert "band_width" in capsys.readouterr().out
    assert cli.main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--output", str(tmp_path / "x.txt")]) == 2


# ----------------------------------------------------------------------------------------------
# compare_studies: every finding of two studies of the same trials
# ----------------------------------------------------------------------------------------------

from fowt.analysis.compare import (  # noqa: E402
    COLUMNS,
    Estimate,
    StudyProducts,
    compare_many,
    compare_studies,
    decide,
)
from fowt.analysis.extremes import _mle, trial_extremes  # noqa: E402
from fowt.analysis.resampling import fit_gev_weighted, resampled_percentiles  # noqa: E402

MEASURES = ("max_pitch_rate_envelope", "max_abs_pitch", "max_surge", "min_heave")
QUANTITIES = ("wind", "waves", "interaction", "wind_total", "waves_total")
OPTIONS = {"n_boot": 40, "stride": 5}


def motions(n_trials: int = 200, n_time: int = 50, seed: int = 0) -> xr.Dataset:
    """Surge, heave and pitch of a synthetic study: pitch follows heave (r ≈ 0.6), heave's median is below 0."""
    rng = np.random.default_rng(seed)
    heave = rng.normal(-1.0, 1.0, size=(n_trials, n_time))
    pitch = 0.6 * heave + 0.8 * rng.normal(size=(n_trials, n_time)) + 2.0
    surge = rng.normal(5.0, 1.0, size=(n_trials, n_time))
    coords = {"trial": np.arange(n_trials), "time": np.arange(n_time) * 0.5,
              "wind_seed": ("trial", np.arange(n_trials, dtype=np.uint64) + 7),
              "wave_seed": ("trial", np.arange(n_trials, dtype=np.uint64) + 9)}
    units = {"surge": "m", "heave": "m", "pitch": "degree"}
    data = {"surge": surge, "heave": heave, "pitch": pitch}
    return xr.Dataset({k: (("trial", "time"), v, {"units": units[k]}) for k, v in data.items()}, coords=coords)


def population(seed: int = 0, n: int = 60) -> xr.Dataset:
    """An attribution store: per sampled trial the measure of the original, same-wind and same-waves runs."""
    rng = np.random.default_rng(seed)
    wind, waves = rng.normal(size=(2, n))

    def response(w: np.ndarray, v: np.ndarray) -> np.ndarray:
        return 1.0 * w + 0.5 * v + 0.3 * w * v

    fresh_wind, fresh_waves = rng.normal(size=(2, n))
    values = np.stack([response(wind, waves), response(wind, fresh_waves), response(fresh_wind, waves)], axis=1)
    data = {m: (("trial", "sample"), values + k) for k, m in enumerate(MEASURES)}
    shares = np.full((len(MEASURES), len(QUANTITIES)), 0.3)
    data.update({k: (("measure", "quantity"), shares + d) for k, d in (("estimate", 0.0), ("low", -0.1),
                                                                       ("high", 0.1))})
    coords = {"trial": np.arange(0, 2 * n, 2), "sample": ["original", "same_wind", "same_waves"],
              "measure": list(MEASURES), "quantity": list(QUANTITIES)}
    return xr.Dataset(data, coords=coords)


def events(n_trials: int = 200) -> pd.DataFrame:
    rows = [{"trial": t, "category": c} for c, trials in (("long_correlated", (3, 17, 17, 40)),
                                                           ("quiet_pitch", (5, 99)), ("wave_surge", (150,)))
            for t in trials]
    return pd.DataFrame(rows)


def verdicts() -> pd.DataFrame:
    labels = ["wind-dominant", "wind-dominant", "undetermined", "wind-dominant"]
    return pd.DataFrame({"event_id": [f"long_correlated_{i}" for i in range(4)], "category": "long_correlated",
                         "label": labels, "difference": [0.5, 0.3, -0.1, 0.4]})


def study(name: str, ensemble: xr.Dataset, *, complete: bool = True, **products) -> StudyProducts:
    if complete:
        products = {"extremes": trial_extremes(ensemble), "events": events(), "verdicts": verdicts(),
                    "attribution": population(), "top_k": 20, **products}
    return StudyProducts(name, ensemble, **products)


def findings(table: pd.DataFrame) -> pd.DataFrame:
    return table.set_index("finding")


def test_a_study_against_itself_survives_everything_with_nothing_changed():
    a = motions()
    table = compare_studies(study("paper", a), study("same", a.copy(deep=True)), **OPTIONS)
    assert list(table.columns) == list(COLUMNS)
    assert set(table["group"]) == {"bands", "extremes", "heave_pitch", "events", "attribution"}
    assert (table["verdict"] == "survives").all()
    np.testing.assert_array_equal(table[["difference", "difference_low", "difference_high"]].to_numpy(), 0.0)
    np.testing.assert_array_equal(table["baseline"], table["other"])
    expected = {"surge.median", "heave.band_width", "surge.max.return_level_1000", "heave.min.shape_xi",
                "heave.asymmetry.return_level_100", "heave_pitch.r", "events.long_correlated.count", "attribution.max_pitch_rate_envelope.wind",
                "attribution.min_heave.wind_minus_waves", "attribution.long_correlated.wind_dominant"}
    assert expected <= set(table["finding"]) and table["finding"].is_unique
    assert all(s.endswith(": survives.") and "(paper) vs" in s for s in table["sentence"])


def test_a_shifted_study_moves_every_median_by_the_shift_and_changes_it():
    shift = 0.5
    a = motions()
    b = a + shift
    table = findings(compare_studies(study("a", a), study("b", b), **OPTIONS))
    for channel in ("surge", "heave", "pitch"):
        row = table.loc[f"{channel}.median"]
        np.testing.assert_allclose(row[["difference", "difference_low", "difference_high"]].to_numpy(float), shift,
                                   rtol=1e-9)
        np.testing.assert_allclose(row["relative_difference"], shift / row["scale"], rtol=1e-12)
        assert row["verdict"] == "changes"
        width = table.loc[f"{channel}.band_width"]
        np.testing.assert_allclose(width["difference"], 0.0, atol=1e-12)
        assert width["verdict"] == "survives"
    np.testing.assert_allclose(table.loc["surge.max.mean", "difference"], shift, rtol=1e-9)
    np.testing.assert_allclose(table.loc["surge.max.return_level_100", "difference"], shift, rtol=1e-4)
    np.testing.assert_allclose(table.loc["heave_pitch.r", "difference"], 0.0, atol=1e-9)
    assert table.loc["heave_pitch.r", "verdict"] == "survives"


def test_heave_flipped_reverses_the_heave_pitch_correlation():
    a = motions()
    b = a.assign(heave=-a["heave"])
    table = findings(compare_studies(study("a", a, complete=False, extremes=trial_extremes(a)),
                                     study("b", b, complete=False, extremes=trial_extremes(b)), **OPTIONS))
    r = table.loc["heave_pitch.r"]
    np.testing.assert_allclose(r["other"], -r["baseline"], rtol=1e-9)
    assert r["baseline"] > 0.4 and r["baseline_low"] > 0 and r["other_high"] < 0
    assert r["verdict"] == "reverses" and r["sentence"].endswith(": reverses.")
    assert table.loc["heave.median", "verdict"] == "reverses"
    assert table.loc["pitch.median", "verdict"] == "survives"
    # heave went further down than up; flipped, it goes further up: the ordering of the return levels flips
    asymmetry = table.loc["heave.asymmetry.return_level_1000"]
    assert asymmetry["baseline"] > 0 > asymmetry["other"] and asymmetry["verdict"] == "reverses"
    assert table.loc["heave.max.return_level_1000", "verdict"] == "changes"


def test_the_verdict_rule():
    same = Estimate(1.0, 0.9, 1.1)
    flipped = Estimate(-1.0, -1.1, -0.9)
    assert decide(same, flipped, Estimate(-2.0, -2.1, -1.9), -2.0, signed=True, tolerance=0.1) == "reverses"
    assert decide(same, flipped, Estimate(-2.0, -2.1, -1.9), -2.0, signed=False, tolerance=0.1) == "changes"
    # a flip of a value whose own interval reaches 0 is no reversal
    weak = Estimate(0.05, -0.05, 0.15)
    assert decide(weak, Estimate(-0.5, -0.6, -0.4), Estimate(-0.55, -0.7, -0.4), -0.55, signed=True,
                  tolerance=0.1) == "changes"
    assert decide(same, same, Estimate(0.3, -0.01, 0.6), 0.3, signed=False, tolerance=0.1) == "survives"
    assert decide(same, same, Estimate(0.05, 0.04, 0.06), 0.05, signed=False, tolerance=0.1) == "survives"
    assert decide(same, same, Estimate(0.2, 0.1, 0.3), 0.2, signed=False, tolerance=0.1) == "changes"
    assert decide(Estimate(5.0), Estimate(5.0), Estimate(0.0), 0.0, signed=False, tolerance=0.1) == "survives"


def test_resampled_percentiles_are_those_of_the_resamples():
    rng = np.random.default_rng(4)
    values = rng.normal(size=(300, 6))
    values[:, 0] = np.round(values[:, 0], 1)  # ties
    draws = rng.integers(0, 300, size=(25, 300))
    counts = np.stack([np.bincount(d, minlength=300) for d in draws])
    counts[0] = 0
    counts[0, 7] = 300  # one trial drawn every time: the window misses, the whole column is summed
    draws[0] = 7
    expected = np.stack([np.percentile(values[d], (12.5, 50.0, 87.5), axis=0) for d in draws])
    np.testing.assert_allclose(resampled_percentiles(values, counts, (12.5, 50.0, 87.5)), expected, rtol=0,
                               atol=1e-14)


def test_the_weighted_gev_fit_is_the_maximum_likelihood_fit_of_each_resample():
    rng = np.random.default_rng(5)
    sample = rng.gumbel(3.0, 0.5, size=800)
    start = _mle(sample)
    draws = rng.integers(0, 800, size=(6, 800))
    counts = np.stack([np.bincount(d, minlength=800) for d in draws])
    fitted = fit_gev_weighted(sample, counts, start)
    for d, row in zip(draws, fitted):
        reference = stats.genextreme.fit(sample[d], start[0], loc=start[1], scale=start[2])
        loglik = [np.sum(stats.genextreme.logpdf(sample[d], p[0], loc=p[1], scale=p[2])) for p in (row, reference)]
        assert loglik[0] >= loglik[1] - 1e-6  # at least as good as SciPy's simplex
        np.testing.assert_allclose(row, reference, atol=2e-3)


def test_the_paired_interval_of_a_return_level_covers_the_true_difference():
    periods, n = (100.0,), 400
    covered = 0
    for replicate in range(12):
        rng = np.random.default_rng(100 + replicate)
        base = motions(n_trials=n, n_time=4, seed=replicate)
        maxima = {"a": rng.gumbel(3.0, 0.5, size=n), "b": rng.gumbel(3.2, 0.6, size=n)}
        stores = {k: xr.Dataset({"surge_max": ("trial", v, {"units": "m"})}, coords={"trial": base["trial"].values})
                  for k, v in maxima.items()}
        table = findings(compare_studies(study("a", base, complete=False, extremes=stores["a"]),
                                         study("b", base, complete=False, extremes=stores["b"]),
                                         return_periods=periods, n_boot=100, stride=1))
        y = -np.log(-np.log(1.0 - 1.0 / periods[0]))
        truth = (3.2 + 0.6 * y) - (3.0 + 0.5 * y)
        row = table.loc["surge.max.return_level_100"]
        assert row["difference_low"] < row["difference"] < row["difference_high"]
        covered += row["difference_low"] <= truth <= row["difference_high"]
    assert covered >= 10


def test_gev_findings_do_not_depend_on_the_units_of_the_extremes():
    n, periods = 300, (100.0,)
    base = motions(n_trials=n, n_time=4, seed=3)
    rng = np.random.default_rng(8)
    # maxima of the size of tendon tensions in N (SciPy's default-start fit gave ξ ≈ 9 on such values)
    maxima = {"a": rng.gumbel(5.0e5, 6.0e4, size=n), "b": rng.gumbel(5.2e5, 6.5e4, size=n)}
    rows = {}
    for factor in (1.0, 1e-5):
        stores = {k: xr.Dataset({"surge_max": ("trial", factor * v, {"units": "m"})},
                                coords={"trial": base["trial"].values}) for k, v in maxima.items()}
        table = findings(compare_studies(study("a", base, complete=False, extremes=stores["a"]),
                                         study("b", base, complete=False, extremes=stores["b"]),
                                         return_periods=periods, n_boot=100, stride=1))
        rows[factor] = (table.loc["surge.max.shape_xi"], table.loc["surge.max.return_level_100"])
    columns = ("baseline", "baseline_low", "baseline_high", "other", "other_low", "other_high", "difference",
               "difference_low", "difference_high")
    (xi, level), (xi_scaled, level_scaled) = rows[1.0], rows[1e-5]
    assert abs(xi["baseline"]) < 0.3 and xi["baseline_low"] < xi["baseline"] < xi["baseline_high"]
    for column in columns:
        assert xi_scaled[column] == pytest.approx(xi[column], abs=1e-6), column
        assert level_scaled[column] == pytest.approx(1e-5 * level[column], rel=1e-6), column
    assert "did not converge" not in xi["statistic"]


def test_unpaired_studies_are_refused_by_compare_studies():
    a = motions()
    other_seeds = a.assign_coords(wind_seed=("trial", np.arange(200, dtype=np.uint64)))
    with pytest.raises(FowtInputError, match="wind_seeds differ"):
        compare_studies(study("a", a), study("b", other_seeds))
    with pytest.raises(FowtInputError, match="different trials"):
        compare_studies(study("a", a), study("b", motions(n_trials=199), complete=False))
    with pytest.raises(FowtInputError, match="tolerance: -1"):
        compare_studies(study("a", a), study("b", a), tolerance=-1)


def test_missing_products_give_no_rows_for_their_group():
    a = motions()
    table = compare_studies(study("a", a), study("b", a, complete=False), **OPTIONS)
    assert set(table["group"]) == {"bands", "heave_pitch"}
    partial = compare_studies(study("a", a), study("b", a, attribution=None, verdicts=None), **OPTIONS)
    assert set(partial["group"]) == {"bands", "extremes", "heave_pitch", "events"}


def test_event_counts_at_the_top_k_cap_are_lower_bounds_without_interval():
    a = motions()
    table = findings(compare_studies(study("a", a, top_k=2), study("b", a, top_k=2), **OPTIONS))
    capped, below = table.loc["events.long_correlated.count"], table.loc["events.wave_surge.count"]
    assert capped["baseline"] == 4 and np.isnan(capped["difference_low"]) and "lower bound" in capped["statistic"]
    assert below["baseline"] == 1 and below["difference_low"] == 0 and "paired bootstrap" in below["statistic"]


def test_more_events_change_the_count_with_a_paired_interval():
    a = motions()
    more = pd.concat([events(), pd.DataFrame({"trial": np.arange(60, 80), "category": "long_correlated"})])
    row = findings(compare_studies(study("a", a, top_k=50), study("b", a, events=more, top_k=50), **OPTIONS)).loc[
        "events.long_correlated.count"]
    assert row["difference"] == 20 and 0 < row["difference_low"] <= 20 <= row["difference_high"]
    assert row["verdict"] == "changes"


def test_attribution_shares_are_paired_over_the_sampled_trials():
    a = motions()
    swapped = population()
    # waves drive the other study: swap the roles of the two re-runs, so wind − waves flips sign
    for measure in MEASURES:
        swapped[measure] = swapped[measure].isel(sample=[0, 2, 1]).assign_coords(
            sample=["original", "same_wind", "same_waves"])
    table = findings(compare_studies(study("a", a), study("b", a, attribution=swapped), **OPTIONS))
    wind, waves = table.loc["attribution.max_surge.wind"], table.loc["attribution.max_surge.waves"]
    np.testing.assert_allclose([wind["other"], waves["other"]], [waves["baseline"], wind["baseline"]], rtol=1e-12)
    assert "paired bootstrap" in wind["statistic"]
    assert table.loc["attribution.max_surge.wind_minus_waves", "verdict"] == "reverses"
    unpaired = population().assign_coords(trial=np.arange(1, 121, 2))
    stored = findings(compare_studies(study("a", a), study("b", a, attribution=unpaired), **OPTIONS))
    row = stored.loc["attribution.max_surge.wind"]
    assert "conservative" in row["statistic"] and row["difference_low"] == pytest.approx(-0.2)


def test_compare_many_puts_every_study_against_the_baseline():
    a = motions()
    studies = [study("paper", a), study("corrected", a + 0.5), study("rosco", a * 1.2)]
    table = compare_many(studies, "paper", **OPTIONS)
    assert list(dict.fromkeys(table["study"])) == ["corrected", "rosco"]
    assert (table["baseline_study"] == "paper").all()
    with pytest.raises(FowtInputError, match="baseline 'nope'"):
        compare_many(studies, "nope")
    with pytest.raises(FowtInputError, match="repeat"):
        compare_many([study("paper", a), study("paper", a)], "paper")


def test_the_point_values_are_the_studies_own_numbers():
    from fowt.analysis.attribution import population_shares
    from fowt.analysis.heave_pitch import binned_scatter

    a, b = motions(), motions(seed=1)
    table = findings(compare_studies(study("a", a), study("b", b), **OPTIONS))
    bands = compare_ensembles(a, b, channels=("surge", "heave", "pitch"), n_boot=0).set_index(["channel", "statistic"])
    for channel in ("surge", "heave", "pitch"):
        for statistic in ("median", "band_width"):
            assert table.loc[f"{channel}.{statistic}", "other"] == pytest.approx(bands.loc[(channel, statistic), "b"],
                                                                                 rel=1e-12)
    own_r = binned_scatter(b, "heave", "pitch", stride=OPTIONS["stride"]).attrs["pearson_r"]
    assert table.loc["heave_pitch.r", "other"] == pytest.approx(own_r, rel=1e-10)
    store = population()
    runs = [store["max_surge"].sel(sample=s).to_series().to_frame("max_surge")
            for s in ("original", "same_wind", "same_waves")]
    shares = population_shares(*runs).set_index("quantity")["estimate"]
    for quantity in ("wind", "waves", "interaction"):
        assert table.loc[f"attribution.max_surge.{quantity}", "baseline"] == pytest.approx(shares[quantity], rel=1e-12)
    assert table.loc["events.long_correlated.count", "baseline"] == 4
    assert table.loc["attribution.long_correlated.wind_dominant", "baseline"] == 0.75


def test_without_resamples_the_values_decide_the_verdicts():
    a = motions()
    table = compare_studies(study("a", a), study("b", a + 0.5), n_boot=0)
    assert table[["difference_low", "difference_high", "baseline_low"]].isna().all().all()
    verdicts = findings(table)["verdict"]
    assert verdicts["surge.median"] == "changes" and verdicts["surge.band_width"] == "survives"


def test_a_trial_without_an_extreme_is_left_out_of_both_mean_and_fit():
    a = motions()
    extremes = trial_extremes(a)
    holed = extremes.copy(deep=True)
    holed["surge_max"][3] = np.nan
    table = findings(compare_studies(study("a", a, extremes=extremes), study("b", a, extremes=holed), **OPTIONS))
    row = table.loc["surge.max.mean"]
    expected = np.delete(extremes["surge_max"].values, 3).mean()
    assert row["other"] == pytest.approx(expected, rel=1e-12) and np.isfinite(row["other_low"])
    assert np.isfinite(table.loc["surge.max.return_level_100", "other_low"])
