"""The ``fowt simulate`` command: flags, outputs and one-line errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from fowt import cli
from fowt.variables import VARIABLES

FAST = ["--duration", "20", "--spin-up", "5", "--quiet"]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fowt.cli", *args], capture_output=True, text=True, timeout=300)


def test_help_documents_every_flag_with_units():
    text = run_cli("simulate", "--help").stdout
    for flag in ("--physics", "--rotor-table", "--trials", "--seed", "--wind-file", "--wind-dt", "--constant-wind",
                 "--wave-seed", "--wave-phases", "--still-water", "--fixed-blade-pitch", "--generator-torque",
                 "--duration", "--spin-up", "--dt", "--out", "--set"):
        assert flag in text
    for unit in ("m/s", "N·m", "degrees", " s "):
        assert unit in text


def test_simulate_writes_cf_netcdf(tmp_path):
    out = tmp_path / "run.nc"
    assert cli.main(["simulate", "--trials", "3", "--seed", "7", *FAST, "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds.sizes == {"trial": 3, "time": 31}
    for name, (units, _) in VARIABLES.items():
        assert name in ds and ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds.attrs["physics_preset"] == "paper" and ds.attrs["seed_root"] == 7
    assert ds.time.values[0] == 0.0 and ds.time.values[-1] == 15.0


def test_same_seed_same_trials_whatever_count(tmp_path):
    one, three = tmp_path / "one.zarr", tmp_path / "three.zarr"
    cli.main(["simulate", "--trials", "1", "--seed", "5", *FAST, "--out", str(one)])
    cli.main(["simulate", "--trials", "3", "--seed", "5", *FAST, "--out", str(three)])
    a, b = xr.open_zarr(one), xr.open_zarr(three)
    assert np.array_equal(a.surge.values[0], b.surge.values[0])
    assert not np.array_equal(b.surge.values[0], b.surge.values[1])


def test_constant_wind_still_water_fixed_pitch(tmp_path):
    out = tmp_path / "steady.nc"
    cli.main(["simulate", "--constant-wind", "11", "--still-water", "--fixed-blade-pitch", "0",
              "--generator-torque", "40400", *FAST, "--out", str(out)])
    ds = xr.open_dataset(out)
    assert np.all(ds.wind_speed == 11.0) and np.all(ds.wave_elevation == 0.0) and np.all(ds.blade_pitch == 0.0)


def test_wind_file_and_legacy_wave_seed(tmp_path):
    series = tmp_path / "wind.npy"
    np.save(series, np.linspace(18, 22, 1001))
    out = tmp_path / "file.nc"
    assert cli.main(["simulate", "--wind-file", str(series), "--wind-dt", "0.1", "--wave-seed", "9071735",
                     "--wave-phases", "numpy-legacy", *FAST, "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    np.testing.assert_allclose(ds.wind_speed.values[0, 0], 18 + 4 * 50 / 1000)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--dt", "-0.05"], "dt"),
        (["--duration", "nan"], "duration"),
        (["--spin-up", "3000"], "--spin-up"),
        (["--physics", "fancy"], "--physics"),
        (["--trials", "0"], "--trials"),
        (["--set", "double_drag=maybe"], "double_drag"),
        (["--fixed-blade-pitch", "120"], "--fixed-blade-pitch"),
        (["--rotor-table", "/nonexistent/table.txt"], "table.txt"),
        (["--wind-file", "/nonexistent/wind.hh"], "wind.hh"),
        (["--wind-dt", "0.1"], "--wind-dt"),
        (["--turbulence-class", "D"], "--turbulence-class"),
    ],
)
def test_bad_input_gives_one_line(tmp_path, args, needle):
    result = run_cli("simulate", *args, "--out", str(tmp_path / "x.nc"))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and needle in lines[0]
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x.nc").exists()


def test_wind_series_shorter_than_run(tmp_path):
    series = tmp_path / "short.npy"
    np.save(series, np.full(10, 20.0))
    result = run_cli("simulate", "--wind-file", str(series), "--wind-dt", "0.05", *FAST,
                     "--out", str(tmp_path / "x.nc"))
    assert result.returncode == 2 and "short.npy" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_bad_output_suffix(tmp_path):
    result = run_cli("simulate", *FAST, "--out", str(tmp_path / "x.csv"))
    assert result.returncode == 2 and ".nc or .zarr" in result.stderr


def test_an_interrupted_simulate_leaves_no_output(tmp_path, monkeypatch):
    """``--out`` is written by fowt.store's atomic writer: a crash leaves neither the file nor a temporary."""
    real = xr.Dataset.to_netcdf

    def crash(self, target, *args, **kwargs):
        real(self, target, *args, **kwargs)
        raise KeyboardInterrupt("killed")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", crash)
    assert cli.main(["simulate", *FAST, "--out", str(tmp_path / "run.nc")]) == 130
    assert list(tmp_path.iterdir()) == []


def test_sea_state_flags_drive_the_waves_and_are_recorded(tmp_path):
    out = tmp_path / "sea.nc"
    result = run_cli("simulate", "--wave-hs", "4", "--wave-tp", "9", "--wave-gamma", "3.3", "--duration", "20",
                     "--spin-up", "5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "JONSWAP gamma 3.3, Hs 4 m, Tp 9 s" in result.stderr and "% of its variance" in result.stderr
    ds = xr.open_dataset(out)
    sea = ("significant_wave_height_m", "peak_period_s", "peak_enhancement")
    assert tuple(ds.attrs[name] for name in sea) == (4.0, 9.0, 3.3)
    assert 0.99 <= ds.attrs["wave_variance_fraction"] <= 1.0


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--wave-hs", "4"], "--wave-tp: missing"),
        (["--wave-tp", "9"], "--wave-hs: missing"),
        (["--wave-gamma", "3.3"], "--wave-gamma: 3.3 is not allowed without --wave-hs and --wave-tp"),
        (["--wave-hs", "4", "--wave-tp", "9", "--wave-gamma", "9"], "--wave-gamma: 9.0 is not allowed"),
        (["--wave-hs", "-4", "--wave-tp", "9"], "--wave-hs: -4.0 is not allowed"),
        (["--wave-hs", "4", "--wave-tp", "9", "--wave-reference-wind", "20"], "--wave-reference-wind: 20 m/s"),
    ],
)
def test_bad_sea_state_flags_give_one_line(tmp_path, args, needle):
    result = run_cli("simulate", *args, *FAST, "--out", str(tmp_path / "x.nc"))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and needle in lines[0], result.stderr


def test_a_turbsim_bts_file_drives_a_trial_with_its_hub_wind(tmp_path):
    turbsim_file = pytest.importorskip("openfast_io.turbsim_file")
    t = np.arange(401) * 0.05
    u = np.zeros((3, t.size, 3, 3))
    u[0] = 18.0 + np.sin(t)[:, None, None] + np.array([[0, 1, 2], [3, 0, 4], [5, 6, 7]])[None]
    ts = turbsim_file.TurbSimFile()
    ts["u"], ts["y"], ts["z"], ts["t"], ts["zRef"], ts["uRef"], ts["ID"] = (
        u, np.array([-60.0, 0.0, 60.0]), np.array([30.0, 90.0, 150.0]), t, 90.0, 18.0, 7)
    path = tmp_path / "wind.bts"
    ts.write(str(path))
    out = tmp_path / "bts.nc"
    args = ["simulate", "--wind-file", str(path), "--duration", "20", "--spin-up", "5", "--quiet"]
    assert cli.main([*args, "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    step = (u[0].max() - u[0].min()) / 65535
    np.testing.assert_allclose(ds.wind_speed.values[0], 18.0 + np.sin(5.0 + ds.time.values), atol=1.01 * step)
    assert cli.main([*args, "--wind-bts-average", "disk", "--out", str(tmp_path / "disk.nc")]) == 0
    short = run_cli("simulate", "--wind-file", str(path), *FAST, "--duration", "30", "--out", str(tmp_path / "x.nc"))
    assert short.returncode == 2 and "wind.bts" in short.stderr and len(short.stderr.strip().splitlines()) == 1


# --- messages in the user's terms: the flags written, plain numbers ------------------------------


def one_line_error(capsys, *args: str) -> str:
    assert cli.main(["simulate", *args]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and error.startswith("fowt simulate: error: "), error
    return error


def test_a_sea_state_flag_alone_names_the_flag_missing(tmp_path, capsys):
    out = str(tmp_path / "x.nc")
    error = one_line_error(capsys, "--wave-hs", "2", *FAST, "--out", out)
    assert "--wave-tp: missing" in error and "peak_period_s" not in error, error


def test_a_sea_steeper_than_any_wave_is_refused_naming_the_flags(tmp_path, capsys):
    error = one_line_error(capsys, "--wave-hs", "30", "--wave-tp", "3", *FAST, "--out", str(tmp_path / "x.nc"))
    assert "--wave-hs: 30 m at --wave-tp 3 s is steeper than any wave can be" in error, error
    assert "Hs/λp = 2.14" in error and "breaking limit 1/7" in error and "significant_wave_height_m" not in error
    assert not (tmp_path / "x.nc").exists()


def test_wind_file_time_step_messages_name_wind_dt(tmp_path, capsys):
    series = tmp_path / "wind.npy"
    np.save(series, np.full(1001, 20.0))
    error = one_line_error(capsys, "--wind-file", str(series), *FAST, "--out", str(tmp_path / "x.nc"))
    assert "give --wind-dt" in error and "dt_s" not in error, error
    timed = tmp_path / "timed.csv"
    timed.write_text("".join(f"{0.1 * i:.1f},20\n" for i in range(400)))
    error = one_line_error(capsys, "--wind-file", str(timed), "--wind-dt", "0.2", *FAST, "--out", str(tmp_path / "x.nc"))
    assert "time step 0.1 s disagrees with --wind-dt 0.2 s" in error and "dt_s" not in error, error


def test_a_csv_error_prints_plain_numbers(tmp_path, capsys):
    backwards = tmp_path / "backwards.csv"
    backwards.write_text("time,speed\n0,20\n0.5,20\n0,20\n1.5,20\n")
    error = one_line_error(capsys, "--wind-file", str(backwards), *FAST, "--out", str(tmp_path / "x.nc"))
    assert "(step -0.5 s, mean step 0.5 s)" in error and "np.float64" not in error, error


def test_a_rotor_table_beyond_betz_is_refused_naming_the_table(tmp_path, capsys):
    table = tmp_path / "Cp_Ct_Cq.percent.txt"
    table.write_text(
        "# Pitch angle vector\n0.0 1.0\n# TSR vector\n6.0 8.0\n# Wind speed vector\n11.4\n"
        "# Power coefficient\n30.0 20.0\n48.0 35.0\n# Thrust coefficient\n0.5 0.4\n0.8 0.6\n"
    )
    error = one_line_error(capsys, "--rotor-table", str(table), *FAST, "--out", str(tmp_path / "x.nc"))
    assert f"--rotor-table: rotor table {table}: C_p is 48 at TSR 8, pitch 0 deg (4 of 4 cells" in error, error
    assert "16/27" in error and "C_p <= 0.6" in error


@pytest.mark.parametrize("kind", ["file", "folder"])
def test_overwrite_onto_a_users_zarr_is_one_line_and_leaves_no_temporary(tmp_path, capsys, kind):
    """``--overwrite`` replaces an output fowt wrote; a user's file, or another program's store, named x.zarr
    is refused in one line, before any simulation."""
    mine = tmp_path / "x.zarr"
    if kind == "file":
        mine.write_text("my notes")
    else:
        xr.Dataset({"x": ("t", [1.0, 2.0])}).to_zarr(mine, zarr_format=3, consolidated=False)
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    code = cli.main(["simulate", "--trials", "1", *FAST, "--out", str(mine), "--overwrite"])
    error = capsys.readouterr().err
    assert code == 2 and error.count("\n") == 1, error
    assert error.startswith(f"fowt simulate: error: --out: {mine}: a {kind} fowt did not write is there"), error
    assert "choose another name, or remove it" in error
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == before  # no temporary left
