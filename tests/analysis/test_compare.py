"""fowt.analysis.compare: band statistics of two studies and their paired bootstrap differences."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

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
