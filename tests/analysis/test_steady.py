"""The paper's steady-state validation (fowt.steady; MODEL.md §13.1, §12 D5)."""

from __future__ import annotations

import numpy as np
import pytest

from fowt.analysis import steady
from fowt.figures import steady as steady_figures
from fowt.model.physics import PAPER
from fowt.model.rotor import load_rotor_table
from fowt.model.run import RunSettings


@pytest.fixture(scope="module")
def steady_ds(aerodyn_table_path):
    # two 3000 s runs at dt 0.05 s: ~0.2 s each with the compiled kernel
    return steady.run_steady(load_rotor_table(aerodyn_table_path), RunSettings(), PAPER)


def test_layout(steady_ds):
    ds = steady_ds
    assert list(ds["case"].values) == ["20mps", "11mps"]
    assert ds["surge"].dims == ("case", "time")
    t = ds["time"].values
    assert t[0] == 0.0 and t[-1] == 3000.0 and np.allclose(np.diff(t), 0.5)  # nothing discarded
    assert ds.attrs["duration_s"] == 3000.0 and ds.attrs["dt_s"] == 0.05 and ds.attrs["summary_window_s"] == 500.0
    np.testing.assert_array_equal(ds["case_wind_speed"].values, [20.0, 11.0])
    # the inputs the cases prescribe: constant wind, still water, fixed blade pitch
    np.testing.assert_array_equal(ds["wind_speed"].sel(case="20mps").values, 20.0)
    np.testing.assert_array_equal(ds["wave_elevation"].values, 0.0)
    np.testing.assert_allclose(ds["blade_pitch"].sel(case="20mps").values, np.degrees(0.30490902), rtol=1e-9)
    np.testing.assert_array_equal(ds["blade_pitch"].sel(case="11mps").values, 0.0)
    assert ds["rotor_speed_mean"].attrs["units"] == "rpm"
    last = ds["surge"].sel(case="20mps").values[ds["time"].values > 2500.0]
    assert ds["surge_std"].sel(case="20mps").item() == pytest.approx(np.std(last), rel=1e-12)


# Tolerances. The reference values are printed to the last digit shown (MODEL.md §13.1), i.e.
# ±0.5 of that digit from rounding alone. On top: our means are over the 0.5 s output samples,
# the authors' over the full-rate 0.05 s series, and the nearest-neighbour lookup (Q7) leaves a
# persistent surge oscillation (std 0.05 m, period ~60 s) at 20 m/s that any sampling aliases;
# MODEL.md §9 also allows rounding-level cell flips. Hence: rotor 0.002 rpm, pitch 0.002°,
# heave 0.001 m, surge 0.005 m at 11 m/s (steady) and 0.01 m at 20 m/s (oscillating).
CASES = {
    "20mps": {"rotor_speed_mean": (12.127, 0.002), "surge_mean": (2.10, 0.01), "heave_mean": (-0.006, 0.001), "pitch_mean": (0.096, 0.002)},
    "11mps": {"rotor_speed_mean": (12.089, 0.002), "surge_mean": (3.728, 0.005), "heave_mean": (-0.037, 0.001), "pitch_mean": (0.188, 0.002)},
}


@pytest.mark.parametrize("case", ["20mps", "11mps"])
def test_steady_values_match_the_authors_code(steady_ds, case):
    for name, (expected, tol) in CASES[case].items():
        value = steady_ds[name].sel(case=case).item()
        assert abs(value - expected) <= tol, f"{case} {name}: {value} vs {expected} ± {tol}"
        assert steady_ds[f"{name}_reference"].sel(case=case).item() == expected


def test_surge_oscillation_at_20mps_and_none_at_11mps(steady_ds):
    # Q7: the nearest-neighbour lookup keeps surge oscillating at 20 m/s (authors: std 0.05 m)
    assert 0.04 <= steady_ds["surge_std"].sel(case="20mps").item() <= 0.065
    assert steady_ds["surge_std"].sel(case="11mps").item() < 0.005
    # the paper's observation: larger surge offset at 11 m/s than at 20 m/s
    assert steady_ds["surge_mean"].sel(case="11mps") > steady_ds["surge_mean"].sel(case="20mps") + 1.0


def test_run_settings_come_from_run():
    run = steady.steady_run_settings(RunSettings(dt_s=0.01, output_dt_s=0.1))
    assert (run.duration_s, run.spin_up_s, run.dt_s, run.output_dt_s) == (3000.0, 0.0, 0.01, 0.1)


def test_plot_steady_writes_png(steady_ds, tmp_path):
    path = tmp_path / "steady.png"
    steady_figures.plot_steady(steady_ds, str(path))
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 20_000
