"""Loads: the axial tendon tension, damage-equivalent loads against independent counts, the loads
product, and the OpenFAST export read back with pCrunch."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from fowt.analysis import loads
from fowt.model import reference

#: ASTM E1049-85's rainflow example (its Fig. 6): ranges and their cycle counts.
ASTM_SIGNAL = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0]
ASTM_COUNTS = {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


def astm_rainflow(signal) -> dict[float, float]:
    """Rainflow counting written out from ASTM E1049-85 §5.4.4 (three-point rule on a stack of
    reversals, a half cycle where the range includes the start), independent of fatpack."""
    x = [v for i, v in enumerate(signal) if i == 0 or v != signal[i - 1]]
    points = [x[0]] + [x[i] for i in range(1, len(x) - 1) if (x[i] - x[i - 1]) * (x[i + 1] - x[i]) < 0] + [x[-1]]
    counts: dict[float, float] = {}
    stack: list[float] = []
    for point in points:
        stack.append(point)
        while len(stack) >= 3:
            x_range, y_range = abs(stack[-1] - stack[-2]), abs(stack[-2] - stack[-3])
            if x_range < y_range:
                break
            if len(stack) == 3:
                counts[y_range] = counts.get(y_range, 0.0) + 0.5
                stack.pop(0)
            else:
                counts[y_range] = counts.get(y_range, 0.0) + 1.0
                last = stack.pop()
                stack.pop()
                stack.pop()
                stack.append(last)
    for a, b in zip(stack, stack[1:]):
        counts[abs(b - a)] = counts.get(abs(b - a), 0.0) + 0.5
    return counts


def del_from_counts(counts: dict[float, float], m: float, n_ref: float) -> float:
    return (sum(n * s**m for s, n in counts.items()) / n_ref) ** (1 / m)


def test_rainflow_of_the_astm_example():
    ranges, counts = loads.rainflow_ranges(np.array(ASTM_SIGNAL))
    found: dict[float, float] = {}
    for s, n in zip(ranges, counts):
        found[float(s)] = found.get(float(s), 0.0) + float(n)
    assert found == ASTM_COUNTS
    assert astm_rainflow(ASTM_SIGNAL) == ASTM_COUNTS
    expected = (0.5 * 3**4 + 1.5 * 4**4 + 0.5 * 6**4 + 1.0 * 8**4 + 0.5 * 9**4) ** 0.25
    assert loads.damage_equivalent_load(np.array(ASTM_SIGNAL), 4.0, 1.0) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("m", [3.0, 4.0, 10.0])
def test_del_matches_an_independent_rainflow_on_random_signals(m):
    rng = np.random.default_rng(int(m))
    for _ in range(5):
        signal = np.cumsum(rng.standard_normal(2000)) + 5 * np.sin(np.arange(2000) / 30)
        expected = del_from_counts(astm_rainflow(list(signal)), m, 1000.0)
        assert loads.damage_equivalent_load(signal, m, 1000.0) == pytest.approx(expected, rel=1e-9)


def test_a_constant_amplitude_sine_has_its_range_as_del():
    t = np.linspace(0, 100, 100 * 40 + 1)
    signal = 3.0 * np.sin(2 * np.pi * t)  # 99 full cycles of range 6, the ends as half cycles
    expected = ((99 + 0.5) * 6.0**4 + 2 * 0.5 * 3.0**4) / 100.0
    assert loads.damage_equivalent_load(signal, 4.0, 100.0) == pytest.approx(expected**0.25, rel=1e-12)


def test_axial_tension_from_states_is_the_reference_models():
    rng = np.random.default_rng(3)
    surge, heave, pitch = rng.normal(8, 3, 50), rng.normal(-0.3, 0.1, 50), rng.normal(0.5, 0.5, 50)
    derived = loads.tendon_tension_from_states(surge, heave, pitch)
    for i in range(50):
        tendons = reference.tendon_forces(-surge[i], 37.55 - heave[i], -math.radians(pitch[i]))
        assert derived[i] == pytest.approx(sum(tendons.rod_tensions_n) / 8, rel=1e-12)
    assert 3e6 < np.median(derived) < 6e6  # the rest state's ≈ 3.0e7 N over 8 tendons, stretched by the offset


def test_stored_axial_tension_is_used_as_is_and_the_diagnostic_is_not():
    ds = xr.Dataset({name: (("trial", "time"), np.full((1, 3), value)) for name, value in
                     (("surge", 8.0), ("heave", -0.3), ("pitch", 0.2), ("tendon_tension", 1.0))})
    ds.attrs["physics_switches"] = '{"tension_diagnostic": false}'
    assert np.all(loads.axial_tendon_tension(ds).values == 1.0)
    ds.attrs["physics_switches"] = '{"tension_diagnostic": true}'
    assert loads.axial_tendon_tension(ds).values[0, 0] == pytest.approx(
        loads.tendon_tension_from_states(8.0, -0.3, 0.2), rel=1e-12)


def test_loads_product_has_the_dels_their_density_and_return_levels(results_dir):
    ds = xr.open_zarr(results_dir / "loads.zarr", consolidated=True)
    ensemble = xr.open_zarr(results_dir / "ensemble.zarr", consolidated=True)
    tension = loads.axial_tendon_tension(ensemble)
    for trial in (0, 5, 23):
        expected = loads.damage_equivalent_load(tension.sel(trial=trial).values, 4.0, ds.attrs["reference_cycles"])
        assert float(ds["tendon_tension_del"].sel(trial=trial)) == pytest.approx(expected, rel=1e-12)
    assert ds["tendon_tension_del"].attrs["units"] == "N" and ds["pitch_del"].attrs["units"] == "degree"
    widths = np.diff(ds["tendon_tension_del_edges"].values)
    assert float((ds["tendon_tension_del_density"].values * widths).sum()) == pytest.approx(1.0)
    table = pd.read_csv(results_dir / "loads" / "gev.csv")
    assert list(table["variable"]) == ["tendon_tension_del", "pitch_del"]
    assert {"rl_10", "rl_100", "rl_1000"} <= set(table.columns)


def test_the_dels_gev_does_not_depend_on_the_load_unit():
    # tension-like signals in N: DELs of some 1e5 N, where SciPy's default-start fit gave ξ ≈ 9
    rng = np.random.default_rng(21)
    n_trials, n_time = 80, 400
    signal = np.cumsum(rng.standard_normal((n_trials, n_time)), axis=1) * rng.uniform(0.5, 1.5, (n_trials, 1))
    tables = {}
    for unit, factor in (("N", 1.0e4), ("MN", 1.0e-2)):
        tension = factor * (signal + 50.0)  # about 5e5 N
        ds = xr.Dataset({"line_tension": (("trial", "time"), tension, {"units": unit})},
                        coords={"trial": np.arange(n_trials), "time": np.arange(n_time) * 0.25})
        _, table = loads.summarize_loads(ds, ["line_tension"], wohler_exponent=4.0, reference_cycles=100.0,
                                         n_boot=100)
        tables[unit] = table.iloc[0]
    newton, mega = tables["N"], tables["MN"]
    assert abs(newton["shape_xi"]) < 0.5 and newton["note"] == "" and newton["n_boot_ok"] == 100
    assert newton["rl_100_low"] < newton["rl_100"] < newton["rl_100_high"]
    assert mega["shape_xi"] == pytest.approx(newton["shape_xi"], abs=1e-6)
    for column in ("loc", "scale", "rl_100", "rl_100_low", "rl_100_high", "rl_1000"):
        assert mega[column] == pytest.approx(1e-6 * newton[column], rel=1e-6), column


def test_export_reads_back_with_pcrunch(results_dir, tmp_path):
    pcrunch = pytest.importorskip("pCrunch")
    from fowt.cli import main

    assert main(["export-openfast", str(results_dir), "--trials", "3", "17", "--output", str(tmp_path)]) == 0
    ensemble = xr.open_zarr(results_dir / "ensemble.zarr", consolidated=True)
    output = pcrunch.OpenFASTAscii(str(tmp_path / "trial0000017.out"))
    for name in ("Time", "PtfmSurge", "PtfmHeave", "PtfmPitch", "RotSpeed", "BldPitch1", "Wind1VelX", "Wave1Elev",
                 "TendonTen"):
        assert name in output.channels, name
    assert output.units[output.channels.index("PtfmPitch")] == "deg"
    np.testing.assert_allclose(output["PtfmSurge"], ensemble["surge"].sel(trial=17).values, rtol=1e-6)
    np.testing.assert_allclose(output["Time"], ensemble["time"].values, rtol=1e-7)
    tension = loads.axial_tendon_tension(ensemble).sel(trial=17).values
    np.testing.assert_allclose(output["TendonTen"], tension, rtol=1e-6)

    # pCrunch's own 1 Hz DEL of the exported channel agrees with fowt's to its approximations: it
    # rounds the signal to 256 levels, bins the ranges and closes the residue into full cycles
    # (fowt counts the residue as half cycles, ASTM E1049), which weighs on a 200 s record.
    crunch = pcrunch.Crunch(outputs=[output], fatigue_channels={"TendonTen": pcrunch.FatigueParams(slope=4.0)})
    crunch.process_outputs()
    elapsed = float(output["Time"][-1] - output["Time"][0])
    ours = loads.damage_equivalent_load(tension, 4.0, elapsed)
    assert float(crunch.dels["TendonTen"].iloc[0]) == pytest.approx(ours, rel=0.05)
    assert crunch.summary_stats is not None and len(crunch.outputs) == 1


def test_loads_stage_writes_the_product_from_the_study_settings(results_dir, tmp_path):
    import json

    import yaml

    from fowt.cli import main
    from fowt.pipeline import config

    study = config.validate_config(yaml.safe_load(config.default_config_path().read_text()),
                                   yaml.safe_load(config.default_schema_path().read_text()))
    spec = {**study.loads_spec(), "n_boot": 5, "channels": ["tendon_tension", "surge"]}
    assert study.loads_spec()["wohler_exponent"] == 4.0 and study.loads_spec()["channels"] == ["tendon_tension"]
    output, table = tmp_path / "loads.zarr", tmp_path / "gev.csv"
    assert main(["loads", "--ensemble", str(results_dir), "--spec-json", json.dumps(spec), "--output", str(output),
                 "--table", str(table)]) == 0
    ds = xr.open_zarr(output, consolidated=True)
    assert json.loads(ds.attrs["stage_settings"])["reference_cycles"] == 1500.0
    assert ds.attrs["source_config_hash"] and set(pd.read_csv(table)["variable"]) == {"tendon_tension_del", "surge_del"}
