"""Rotor tables: loaders, decimal recovery of the AeroDyn table, lookups, one-line input errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fowt.errors import FowtInputError
from fowt.model import rotor_sources
from fowt.model.rotor import (
    RotorTable,
    bundled_rotor_table,
    default_rotor_table,
    load_rotor_table,
    lookup_bilinear,
    lookup_nearest,
    rotor_table,
)

ROTOR_RADIUS_M = 63.0
OMEGA_RATED_RADPS = 1.26711


@pytest.fixture(scope="module")
def aerodyn(aerodyn_table_path: Path) -> RotorTable:
    return load_rotor_table(aerodyn_table_path)


# --- MODEL.md §13 and §5 facts of the AeroDyn table -------------------------------------------


@pytest.mark.parametrize(
    ("wind_mps", "pitch_rad", "expected_cp", "expected_ct"),
    [(20.0, 0.30490902, 0.087758, 0.103267), (11.0, 0.0, 0.488025, 0.771761)],
)
def test_model_reference_lookups(aerodyn, wind_mps, pitch_rad, expected_cp, expected_ct):
    tsr = OMEGA_RATED_RADPS * ROTOR_RADIUS_M / wind_mps
    cp, ct = lookup_nearest(aerodyn, tsr, math.degrees(pitch_rad))
    assert cp == pytest.approx(expected_cp, abs=1e-12)
    assert ct == pytest.approx(expected_ct, abs=1e-12)


def test_aerodyn_grid_summary(aerodyn):
    assert aerodyn.cp.shape == aerodyn.ct.shape == (460, 501)
    assert aerodyn.pitch_deg[0] == -5.0 and aerodyn.pitch_deg[-1] == 45.0
    assert np.diff(aerodyn.pitch_deg) == pytest.approx(0.1, abs=1e-12)
    assert aerodyn.tsr[0] == -10.08 and aerodyn.tsr[-1] == 18.837
    assert np.diff(aerodyn.tsr) == pytest.approx(0.063, abs=2.1e-6)
    assert aerodyn.tsr[160] == 0.0
    assert np.isfinite(aerodyn.cp).all() and np.isfinite(aerodyn.ct).all()
    tsr_idx, pitch_idx = np.unravel_index(np.argmax(aerodyn.cp), aerodyn.cp.shape)
    assert aerodyn.cp[tsr_idx, pitch_idx] == 0.490452
    assert aerodyn.tsr[tsr_idx] == 7.56 and aerodyn.pitch_deg[pitch_idx] == -0.3
    assert aerodyn.cp.min() == pytest.approx(-51.36, abs=0.005)
    assert aerodyn.ct.min() == pytest.approx(-4.970, abs=0.0005)
    assert aerodyn.ct.max() == pytest.approx(2.471, abs=0.0005)


def test_aerodyn_pitch_zero_column(aerodyn):
    zero = 50
    assert aerodyn.pitch_deg[zero] == 0.0 and not np.signbit(aerodyn.pitch_deg[zero])
    best = np.argmax(aerodyn.cp[:, zero])
    assert aerodyn.tsr[best] == 7.623
    assert aerodyn.cp[best, zero] == pytest.approx(0.48993, abs=5e-6)
    assert aerodyn.ct[best, zero] == pytest.approx(0.79693, abs=5e-6)


def test_aerodyn_decimals_recovered(aerodyn):
    expected_pitch_deg = np.round(np.arange(-50, 451) / 10, 2)
    np.testing.assert_array_equal(aerodyn.pitch_deg, expected_pitch_deg)
    assert not np.signbit(aerodyn.pitch_deg[aerodyn.pitch_deg == 0.0]).any()
    # float32 keeps 6 decimals only below 16 (MODEL.md §5); above, the spacing is ~1.9e-6.
    expected_tsr = np.round(np.arange(-160, 300) * 0.063, 6)
    below_16 = np.abs(expected_tsr) < 16.0
    np.testing.assert_array_equal(aerodyn.tsr[below_16], expected_tsr[below_16])
    np.testing.assert_allclose(aerodyn.tsr, expected_tsr, rtol=0, atol=1.01e-6)
    for values in (aerodyn.cp, aerodyn.ct, aerodyn.tsr):
        scaled = values * 1e6
        assert np.abs(scaled - np.round(scaled)).max() < 1e-6
        # Each value is the float64 nearest its 6-decimal text, exactly as a text reader gives it.
        text_values = np.array([float(f"{v:.6f}") for v in values.ravel()]).reshape(values.shape)
        np.testing.assert_array_equal(values, text_values)


def test_aerodyn_decimals_differ_from_raw_float32(aerodyn, aerodyn_table_path):
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(aerodyn_table_path) as dataset:
        raw_cp = dataset["C_p"].values.astype(np.float64)
    assert np.abs(aerodyn.cp - raw_cp).max() <= 5e-7 + 1e-9
    assert (aerodyn.cp != raw_cp).mean() > 0.9


@pytest.mark.parametrize("decimals", [2, 6])
def test_vectorised_decimals_equal_the_text_definition(aerodyn_table_path, decimals):
    """The division route of the decimal recovery against float(f"{x:.{d}f}") value by value: the
    table's raw float32 values, random ones over many magnitudes, and exact binary ties."""
    from fowt.model.rotor import _text_decimal, _text_decimals

    xr = pytest.importorskip("xarray")
    with xr.open_dataset(aerodyn_table_path) as dataset:
        raw = np.concatenate([dataset[name].values.astype(np.float64).ravel() for name in ("C_p", "C_t", "TSR_values", "pitch_angles")])
    generator = np.random.default_rng(5)
    random = generator.standard_normal(20_000) * 10.0 ** generator.integers(-8, 12, 20_000)
    ties = np.array([0.125, -0.125, 0.375, 2.5e-7, -2.5e-7, 0.0, -0.0, 1e17, np.inf, np.nan])
    values = np.concatenate([raw, random, ties])
    expected = np.array([_text_decimal(value, decimals) for value in values.tolist()])
    np.testing.assert_array_equal(_text_decimals(values, decimals), expected)
    assert np.array_equal(np.signbit(_text_decimals(values, decimals)), np.signbit(expected))


def test_is_fine(aerodyn):
    assert aerodyn.is_fine
    assert not bundled_rotor_table("rosco").is_fine


# --- bundled tables ---------------------------------------------------------------------------


def test_default_table_is_the_bundled_aerodyn_table_identical_to_the_authors(aerodyn):
    table = default_rotor_table()
    assert table is bundled_rotor_table("aerodyn")
    assert table.source == "aerodyn (bundled Betti_NREL_5MW.nc)"
    assert table.is_fine
    for name in ("tsr", "pitch_deg", "cp", "ct"):
        np.testing.assert_array_equal(getattr(table, name), getattr(aerodyn, name))


def test_bundled_tables_carry_checksum_license_and_provenance():
    assert rotor_sources.DEFAULT_ROTOR_TABLE == "aerodyn"
    for name, bundled in rotor_sources.BUNDLED_TABLES.items():
        assert rotor_sources.file_sha256(bundled.path()) == bundled.sha256
        assert bundled.license in ("BSD-2-Clause", "Apache-2.0") and bundled.provenance
        source = rotor_sources.RotorSource.resolve(name)
        assert source.provenance() == {"rotor_table": f"{name} (bundled {bundled.file})",
                                       "rotor_table_sha256": bundled.sha256, "rotor_table_license": bundled.license}
    license_text = (rotor_sources.BUNDLED_TABLES["aerodyn"].path().parent / "LICENSE.Betti_NREL_5MW.txt").read_text()
    assert "BSD 2-Clause License" in license_text and "Copyright (c) 2023, Matt Norman" in license_text


def test_a_damaged_bundled_table_is_refused(tmp_path, monkeypatch):
    bundled = rotor_sources.BUNDLED_TABLES["rosco"]
    damaged = tmp_path / "fowt" / "data" / bundled.file
    damaged.parent.mkdir(parents=True)
    damaged.write_bytes(bundled.path().read_bytes() + b"\n")
    monkeypatch.setattr(rotor_sources.resources, "files", lambda package: tmp_path / package)
    with pytest.raises(FowtInputError, match=r"rotor table rosco: the bundled file .* has SHA-256 .*; reinstall fowt"):
        bundled.path()


def test_rotor_table_by_name_or_path(aerodyn_table_path):
    assert rotor_table("rosco") is bundled_rotor_table("rosco")
    np.testing.assert_array_equal(rotor_table(aerodyn_table_path).cp, default_rotor_table().cp)
    with pytest.raises(FowtInputError, match=r"'foo' is not allowed; use 'aerodyn' or 'rosco' \(bundled\)"):
        rotor_table("foo")


def test_bundled_rosco_table():
    table = bundled_rotor_table("rosco")
    assert table is bundled_rotor_table("rosco")
    assert table.source == "rosco (bundled Cp_Ct_Cq.NREL5MW.txt)"
    assert table.cp.shape == table.ct.shape == (26, 36)
    np.testing.assert_array_equal(table.tsr, np.arange(26) * 0.5 + 2.0)
    np.testing.assert_array_equal(table.pitch_deg, np.arange(-5.0, 31.0))
    for values in (table.tsr, table.pitch_deg, table.cp, table.ct):
        assert values.dtype == np.float64 and values.flags.c_contiguous and not values.flags.writeable
    # Spot values read off the file (first and last entries of each block, one inner entry).
    assert (table.cp[0, 0], table.cp[0, 35], table.cp[25, 0], table.cp[25, 35]) == (
        0.006673, 0.050328, -0.020991, -11.852766)
    assert table.cp[11, 5] == 0.465861
    assert (table.ct[0, 0], table.ct[0, 35], table.ct[25, 0], table.ct[25, 35]) == (
        0.128717, 0.062126, 1.659936, -2.22247)


def test_load_rosco_file_matches_bundled(tmp_path):
    table = bundled_rotor_table("rosco")
    copy = tmp_path / "Cp_Ct_Cq.copy.txt"
    copy.write_text(_rosco_text(table.tsr, table.pitch_deg, table.cp, table.ct))
    loaded = load_rotor_table(copy)
    assert loaded.source == str(copy)
    for name in ("tsr", "pitch_deg", "cp", "ct"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(table, name))


# --- lookups ----------------------------------------------------------------------------------


def _grid_table(tsr, pitch_deg, cp, ct=None) -> RotorTable:
    cp = np.asarray(cp, dtype=np.float64)
    return RotorTable(tsr=np.asarray(tsr, float), pitch_deg=np.asarray(pitch_deg, float), cp=cp,
                      ct=-cp if ct is None else ct, source="test grid")


@pytest.fixture
def small() -> RotorTable:
    # cp[i, j] = 10 i + j identifies the node.
    return _grid_table([1.0, 2.0, 4.0], [0.0, 0.5, 1.0, 2.0], 10.0 * np.arange(3)[:, None] + np.arange(4)[None, :])


def test_nearest_tie_goes_to_upper_neighbour(small):
    assert lookup_nearest(small, 1.5, 0.0) == (10.0, -10.0)
    assert lookup_nearest(small, 1.0, 0.25) == (1.0, -1.0)
    assert lookup_nearest(small, 3.0, 1.5) == (23.0, -23.0)


def test_nearest_picks_closest_node(small):
    assert lookup_nearest(small, 1.49, 0.26) == (1.0, -1.0)
    assert lookup_nearest(small, 2.9, 1.6) == (13.0, -13.0)
    assert lookup_nearest(small, 4.0, 2.0) == (23.0, -23.0)


def test_nearest_clamps_outside_the_grid(small):
    assert lookup_nearest(small, -100.0, -3.0) == (0.0, -0.0)
    assert lookup_nearest(small, 100.0, 30.0) == (23.0, -23.0)
    assert lookup_nearest(small, 0.5, 9.0) == (3.0, -3.0)


def test_bilinear_reproduces_nodes_exactly(small):
    for i, tsr in enumerate(small.tsr):
        for j, pitch_deg in enumerate(small.pitch_deg):
            assert lookup_bilinear(small, tsr, pitch_deg) == (small.cp[i, j], small.ct[i, j])


def test_bilinear_is_linear_along_an_edge(small):
    # Along the pitch = 0 edge, between TSR 2 and 4 the value goes from 10 to 20.
    for fraction in (0.0, 0.25, 0.5, 0.9, 1.0):
        cp, _ = lookup_bilinear(small, 2.0 + 2.0 * fraction, 0.0)
        assert cp == pytest.approx(10.0 + 10.0 * fraction, abs=1e-12)


def test_bilinear_clamps_outside_the_grid(small):
    assert lookup_bilinear(small, -5.0, 0.25) == lookup_bilinear(small, 1.0, 0.25)
    assert lookup_bilinear(small, 9.0, 7.0) == (23.0, -23.0)


def test_bilinear_exact_on_a_plane():
    tsr = np.array([-1.0, 0.3, 2.0, 2.5, 7.0])
    pitch_deg = np.array([-5.0, 0.0, 0.1, 3.0, 45.0])
    plane = lambda x, y: 0.25 - 0.07 * x + 0.013 * y  # noqa: E731
    table = _grid_table(tsr, pitch_deg, plane(tsr[:, None], pitch_deg[None, :]),
                        plane(2.0 * tsr[:, None], pitch_deg[None, :]))
    rng = np.random.default_rng(7)
    for x, y in zip(rng.uniform(-1.0, 7.0, 200), rng.uniform(-5.0, 45.0, 200)):
        cp, ct = lookup_bilinear(table, x, y)
        assert cp == pytest.approx(plane(x, y), abs=1e-12)
        assert ct == pytest.approx(plane(2.0 * x, y), abs=1e-12)


def test_bilinear_on_aerodyn_lies_between_neighbours(aerodyn):
    tsr = OMEGA_RATED_RADPS * ROTOR_RADIUS_M / 20.0
    cp, _ = lookup_bilinear(aerodyn, tsr, math.degrees(0.30490902))
    i = np.searchsorted(aerodyn.tsr, tsr) - 1
    j = np.searchsorted(aerodyn.pitch_deg, math.degrees(0.30490902)) - 1
    corners = aerodyn.cp[i:i + 2, j:j + 2]
    assert corners.min() < cp < corners.max()


# --- malformed input --------------------------------------------------------------------------


def _rosco_text(tsr, pitch_deg, cp, ct) -> str:
    def block(values) -> str:
        return "\n".join("   ".join(f"{v:.6f}" for v in row) for row in values)

    return (
        "# ----- Rotor performance tables -----\n\n"
        f"# Pitch angle vector, {len(pitch_deg)} entries - x axis (matrix columns) (deg)\n"
        + "   ".join(f"{p:.1f}" for p in pitch_deg)
        + f"\n# TSR vector, {len(tsr)} entries - y axis (matrix rows) (-)\n"
        + "   ".join(f"{t:.1f}" for t in tsr)
        + "\n# Wind speed vector - z axis (m/s)\n11.4\n\n# Power coefficient\n\n"
        + block(cp)
        + "\n\n\n#  Thrust coefficient\n\n"
        + block(ct)
        + "\n\n\n# Torque coefficient\n\n"
        + block(np.zeros_like(cp))
        + "\n"
    )


def _small_rosco_text() -> str:
    cp = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    return _rosco_text([2.0, 3.0], [0.0, 1.0, 2.0], cp, 2.0 * cp)


def test_small_rosco_file_loads(tmp_path):
    path = tmp_path / "good.txt"
    path.write_text(_small_rosco_text())
    table = load_rotor_table(path)
    np.testing.assert_array_equal(table.ct, [[0.2, 0.4, 0.6], [0.8, 1.0, 1.2]])


def _drop_line_containing(text: str, needle: str) -> str:
    lines = text.splitlines()
    index = next(i for i, line in enumerate(lines) if needle in line)
    return "\n".join(lines[:index] + lines[index + 1:])


@pytest.mark.parametrize(
    ("case", "mutate", "expected"),
    [
        ("truncated_rows", lambda t: _drop_line_containing(t, "0.800000"), "rows"),
        ("wrong_columns", lambda t: t.replace("0.400000   0.500000   0.600000", "0.400000   0.500000"), "columns"),
        ("missing_section", lambda t: t.replace("#  Thrust coefficient", "# Something else"), "Thrust coefficient"),
        ("nan_value", lambda t: t.replace("0.500000", "nan"), "non-finite"),
        ("not_a_number", lambda t: t.replace("0.500000", "0.5x"), "numbers"),
        ("descending_grid", lambda t: t.replace("0.0   1.0   2.0", "0.0   2.0   1.0"), "ascending"),
        ("empty_file", lambda t: "", "section"),
    ],
)
def test_malformed_rosco_raises_one_line(tmp_path, case, mutate, expected):
    path = tmp_path / f"bad_{case}.txt"
    path.write_text(mutate(_small_rosco_text()))
    with pytest.raises(FowtInputError) as info:
        load_rotor_table(path)
    message = str(info.value)
    assert path.name in message and expected in message and "\n" not in message


@pytest.mark.parametrize(
    ("name", "expected"),
    [("missing.txt", "not found"), ("missing.nc", "not found"), ("table.csv", "unknown suffix")],
)
def test_missing_or_unknown_file_raises_one_line(tmp_path, name, expected):
    path = tmp_path / name
    if path.suffix == ".csv":
        path.write_text(_small_rosco_text())
    with pytest.raises(FowtInputError) as info:
        load_rotor_table(path)
    message = str(info.value)
    assert name in message and expected in message and "\n" not in message


def test_garbage_netcdf_raises_one_line(tmp_path):
    path = tmp_path / "garbage.nc"
    path.write_bytes(b"not a netCDF file\n" * 10)
    with pytest.raises(FowtInputError) as info:
        load_rotor_table(path)
    assert path.name in str(info.value) and "not a netCDF file" in str(info.value) and "\n" not in str(info.value)


def test_corrupt_hdf5_raises_one_line(tmp_path):
    path = tmp_path / "corrupt.nc"
    path.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 200)
    with pytest.raises(FowtInputError) as info:
        load_rotor_table(path)
    assert path.name in str(info.value) and "\n" not in str(info.value)


def _write_netcdf(path: Path, **variables) -> None:
    xr = pytest.importorskip("xarray")
    xr.Dataset(variables).to_netcdf(path)


def test_netcdf_missing_variable_and_nan(tmp_path):
    grids = {"TSR_values": ("TSR_values", np.float32([1.0, 2.0])),
             "pitch_angles": ("pitch_angles", np.float32([-0.0, 1.0, 2.0]))}
    cp = np.float32([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    dims = ("TSR_values", "pitch_angles")

    good = tmp_path / "good.nc"
    _write_netcdf(good, **grids, C_p=(dims, cp), C_t=(dims, 2 * cp))
    table = load_rotor_table(good)
    np.testing.assert_array_equal(table.cp, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    assert not np.signbit(table.pitch_deg[0])

    transposed = tmp_path / "transposed.nc"
    _write_netcdf(transposed, **grids, C_p=(dims[::-1], cp.T), C_t=(dims[::-1], 2 * cp.T))
    np.testing.assert_array_equal(load_rotor_table(transposed).cp, table.cp)

    no_ct = tmp_path / "no_ct.nc"
    _write_netcdf(no_ct, **grids, C_p=(dims, cp))
    with pytest.raises(FowtInputError, match=r"no_ct\.nc.*C_t"):
        load_rotor_table(no_ct)

    with_nan = tmp_path / "with_nan.nc"
    bad_cp = cp.copy()
    bad_cp[1, 1] = np.nan
    _write_netcdf(with_nan, **grids, C_p=(dims, bad_cp), C_t=(dims, cp))
    with pytest.raises(FowtInputError, match=r"with_nan\.nc.*C_p.*non-finite"):
        load_rotor_table(with_nan)


def test_table_constructor_rejects_wrong_shape():
    with pytest.raises(FowtInputError, match=r"test grid.*C_t has shape \(2, 2\)"):
        RotorTable(tsr=np.array([1.0, 2.0]), pitch_deg=np.array([0.0, 1.0, 2.0]),
                   cp=np.zeros((2, 3)), ct=np.zeros((2, 2)), source="test grid")


# --- the grid alone, and the lookup actually used ---------------------------------------------


@pytest.mark.parametrize("name", ["aerodyn", "rosco"])
def test_the_grid_read_alone_is_the_tables_grid(name):
    from fowt.model.rotor import grid_is_fine, read_rotor_grid

    table = bundled_rotor_table(name)
    tsr, pitch_deg = read_rotor_grid(rotor_sources.BUNDLED_TABLES[name].path())
    np.testing.assert_array_equal(tsr, table.tsr)
    np.testing.assert_array_equal(pitch_deg, table.pitch_deg)
    assert grid_is_fine(tsr, pitch_deg) == table.is_fine == (name == "aerodyn")


def test_effective_physics_drops_nearest_lookup_only_on_a_coarse_table():
    from fowt.model.physics import CORRECTED, PAPER, effective_physics

    assert effective_physics(PAPER, table_is_fine=True) is PAPER
    coarse = effective_physics(PAPER, table_is_fine=False)
    assert coarse == PAPER.replace(nearest_lookup=False)
    assert effective_physics(CORRECTED, table_is_fine=False) is CORRECTED


# --- tables no rotor can have -------------------------------------------------------------------


def _table_with(cp_cell: float = 0.5, ct_cell: float = 1.0):
    """A 2 x 3 table whose (TSR 3, pitch 1) cell holds the given C_p and C_t."""
    cp = np.array([[0.1, 0.2, 0.3], [0.4, cp_cell, 0.45]])
    ct = np.array([[0.2, 0.4, 0.6], [0.8, ct_cell, 0.9]])
    return _rosco_text([2.0, 3.0], [0.0, 1.0, 2.0], cp, ct)


@pytest.mark.parametrize(
    ("cells", "needles"),
    [
        ({"cp_cell": 5.0}, ("C_p is 5 at TSR 3, pitch 1 deg", "1 of 6 cells", "Betz", "16/27 ≈ 0.593", "C_p <= 0.6")),
        ({"cp_cell": 0.65}, ("C_p is 0.65", "Betz")),
        ({"ct_cell": 4.0}, ("C_t is 4 at TSR 3, pitch 1 deg", "C_t from -10 to 3")),
        ({"ct_cell": -40.0}, ("C_t is -40", "C_t from -10 to 3")),
    ],
)
def test_a_table_beyond_betz_or_with_absurd_thrust_is_refused(tmp_path, cells, needles):
    path = tmp_path / "Cp_Ct_Cq.mine.txt"
    path.write_text(_table_with(**cells))
    with pytest.raises(FowtInputError) as info:
        load_rotor_table(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message and all(n in message for n in needles), message


def test_a_netcdf_table_beyond_betz_is_refused(tmp_path):
    grids = {"TSR_values": ("TSR_values", np.float32([1.0, 2.0])),
             "pitch_angles": ("pitch_angles", np.float32([0.0, 1.0, 2.0]))}
    dims = ("TSR_values", "pitch_angles")
    cp = np.float32([[0.1, 0.2, 0.3], [0.4, 5.0, 0.5]])
    path = tmp_path / "percent.nc"
    _write_netcdf(path, **grids, C_p=(dims, cp), C_t=(dims, 0.5 * cp))
    with pytest.raises(FowtInputError, match=r"percent\.nc: C_p is 5 at TSR 2, pitch 1 deg .*Betz"):
        load_rotor_table(path)


def test_limits_hold_at_their_values_and_the_bundled_tables_pass_without_a_warning(tmp_path, recwarn):
    from fowt.model import rotor

    path = tmp_path / "edge.txt"
    path.write_text(_table_with(cp_cell=0.6, ct_cell=3.0))
    load_rotor_table(path)
    assert rotor.BETZ_LIMIT == pytest.approx(0.5926, abs=1e-4) and rotor.MAX_POWER_COEFFICIENT == 0.6
    for name in ("aerodyn", "rosco"):
        table = load_rotor_table(rotor_sources.BUNDLED_TABLES[name].path())
        low, high = rotor.THRUST_COEFFICIENT_RANGE
        assert table.cp.max() < rotor.BETZ_LIMIT and low < table.ct.min() and table.ct.max() < high
    assert not recwarn.list
