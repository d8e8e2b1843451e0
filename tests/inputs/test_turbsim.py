"""TurbSim .bts wind, on files written by the OpenFAST project's own writer (openfast_io)."""

from __future__ import annotations

import struct
import subprocess
import sys

import numpy as np
import pytest

from fowt.errors import FowtInputError
from fowt.inputs import wind
from fowt.inputs.turbsim import read_bts_wind

turbsim_file = pytest.importorskip("openfast_io.turbsim_file")

DT_S = 0.05
N_STEPS = 401
HUB_M = 90.0
Y_M = np.linspace(-81.0, 81.0, 5)  # TurbSim's 5 x 5, 162 m grid of the study (MODEL.md §8)
Z_M = HUB_M + np.linspace(-81.0, 81.0, 5)


def hub_u_mps(t_s):
    return 20.0 + 2.0 * np.sin(2 * np.pi * t_s / 10.0) + 0.5 * np.cos(2 * np.pi * t_s / 3.0)


def field_u_mps(t_s):
    """u(t, y, z): the hub series at the centre, a different one at each other point."""
    t, y, z = t_s[:, None, None], Y_M[None, :, None], Z_M[None, None, :]
    off_hub = (y**2 + (z - HUB_M) ** 2) / 81.0**2
    return hub_u_mps(t) + 0.02 * y + 0.03 * (z - HUB_M) + 0.5 * off_hub * np.sin(t * (1 + y**2 / 1000 + z / 900))


def write_bts(path, *, z_m=Z_M, hub_m=HUB_M, n_steps=N_STEPS):
    """A .bts written by openfast_io's TurbSimFile.write (not by fowt)."""
    t = np.arange(n_steps) * DT_S
    u = np.zeros((3, n_steps, Y_M.size, z_m.size))
    u[0] = field_u_mps(t)[:, :, : z_m.size] if z_m is Z_M else hub_u_mps(t)[:, None, None]
    u[1] = 0.3 * np.sin(t)[:, None, None]
    u[2] = -0.1
    ts = turbsim_file.TurbSimFile()
    ts["u"], ts["y"], ts["z"], ts["t"] = u, Y_M, z_m, t
    ts["zRef"], ts["uRef"], ts["ID"] = hub_m, 20.0, 7
    ts.write(str(path))
    return path


def quantum_mps():
    """The 16-bit quantisation step of the u-component in the written files."""
    u = field_u_mps(np.arange(N_STEPS) * DT_S)
    return (u.max() - u.min()) / 65535


def test_hub_series_of_an_openfast_io_file(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    speed, dt_s = wind.read_wind_series(path)
    assert dt_s == DT_S and speed.shape == (N_STEPS,) and speed.dtype == np.float64
    np.testing.assert_allclose(speed, hub_u_mps(np.arange(N_STEPS) * DT_S), atol=1.01 * quantum_mps())


def test_disk_average_of_an_openfast_io_file(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    speed, _ = wind.read_wind_series(path, bts_average="disk")
    inside = Y_M[:, None] ** 2 + (Z_M[None, :] - HUB_M) ** 2 <= 63.0**2
    assert inside.sum() == 9  # the centre, its 4 neighbours at 40.5 m and the 4 diagonals at 57.3 m
    expected = field_u_mps(np.arange(N_STEPS) * DT_S)[:, inside].mean(axis=1)
    np.testing.assert_allclose(speed, expected, atol=1.01 * quantum_mps())
    assert not np.allclose(speed, wind.read_wind_series(path)[0], atol=0.05)


def test_the_files_time_step_is_held_on_the_runs_grid(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    speed, dt_s = wind.read_wind_series(path)
    held = wind.hold_on_steps(speed, dt_s, 0.025, 2 * (N_STEPS - 1) + 1, str(path))
    np.testing.assert_array_equal(held[::2], speed)
    np.testing.assert_array_equal(held[1::2], speed[:-1])


def test_a_given_dt_must_agree_with_the_files(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    assert wind.read_wind_series(path, dt_s=DT_S)[1] == DT_S
    with pytest.raises(FowtInputError, match="disagrees"):
        wind.read_wind_series(path, dt_s=0.1)


def one_line_error(call, *needles):
    with pytest.raises(FowtInputError) as error:
        call()
    message = str(error.value)
    assert "\n" not in message and all(needle in message for needle in needles), message


def test_truncated_and_padded_files(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    data = path.read_bytes()
    cut = tmp_path / "cut.bts"
    cut.write_bytes(data[:-7])
    one_line_error(lambda: wind.read_wind_series(cut), "cut.bts", "truncated", "5 x 5 points", "needs")
    padded = tmp_path / "padded.bts"
    padded.write_bytes(data + b"\0\0")
    one_line_error(lambda: wind.read_wind_series(padded), "padded.bts", "longer than its header says")
    stub = tmp_path / "stub.bts"
    stub.write_bytes(data[:20])
    one_line_error(lambda: wind.read_wind_series(stub), "stub.bts", "header is truncated")


def test_not_a_turbsim_file(tmp_path):
    other = tmp_path / "other.bts"
    other.write_bytes(b"\x03\x00" + bytes(200))
    one_line_error(lambda: wind.read_wind_series(other), "other.bts", "identifier 3", "7 or 8")


def test_a_grid_that_misses_the_hub(tmp_path):
    high = write_bts(tmp_path / "high.bts", z_m=np.linspace(200.0, 300.0, 3))
    one_line_error(lambda: wind.read_wind_series(high), "high.bts", "hub height 90 m", "200 … 300 m")


def test_a_file_too_short_for_the_run(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    speed, dt_s = wind.read_wind_series(path)
    one_line_error(lambda: wind.hold_on_steps(speed, dt_s, 0.05, 2001, str(path)), "wind.bts", "401 samples", "need")


def test_unknown_average(tmp_path):
    path = write_bts(tmp_path / "wind.bts")
    one_line_error(lambda: read_bts_wind(path, "blade"), "average 'blade'", "hub, disk")


# --- sizes checked before anything is allocated -----------------------------------------------

_STEPS_OFFSET = 2 + 3 * 4  # the header's nt (int32) follows ID (int16), nz, ny and nTwr (int32)


def _with_steps(data: bytes, n_steps: int) -> bytes:
    return data[:_STEPS_OFFSET] + struct.pack("<l", n_steps) + data[_STEPS_OFFSET + 4:]


def test_a_small_file_claiming_a_huge_grid_is_refused_before_reading(tmp_path):
    """A 60 kB file whose header claims 2**31 - 1 steps: openfast_io would allocate ~17 GB for its header alone.

    Run as ``fowt simulate`` under a 2 GiB address-space limit, so that an allocation of the
    header's sizes fails fast (a traceback) instead of filling the machine's memory.
    """
    resource = pytest.importorskip("resource")
    data = write_bts(tmp_path / "wind.bts").read_bytes()
    huge = tmp_path / "huge.bts"
    huge.write_bytes(_with_steps(data, 2**31 - 1))
    assert huge.stat().st_size < 70_000

    def limit_memory():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    result = subprocess.run(
        [sys.executable, "-m", "fowt", "simulate", "--wind-file", str(huge), "--out", str(tmp_path / "x.nc")],
        capture_output=True, text=True, timeout=120, preexec_fn=limit_memory, check=False,
    )
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert "wind file" in lines[0] and "huge.bts" in lines[0] and "truncated" in lines[0], lines[0]
    assert "2147483647 steps" in lines[0] and "Traceback" not in result.stderr


def test_the_header_is_checked_before_openfast_io_reads_it(tmp_path, monkeypatch):
    data = write_bts(tmp_path / "wind.bts").read_bytes()
    huge = tmp_path / "huge.bts"
    huge.write_bytes(_with_steps(data, 2**31 - 1))

    def never(*args, **kwargs):
        raise AssertionError("openfast_io read a file whose sizes do not add up")

    monkeypatch.setattr(turbsim_file.TurbSimFile, "read", never)
    one_line_error(lambda: wind.read_wind_series(huge), "huge.bts", "truncated", "2147483647 steps", "needs")


def test_an_empty_file_is_named_in_one_line(tmp_path):
    empty = tmp_path / "empty.bts"
    empty.write_bytes(b"")
    one_line_error(lambda: wind.read_wind_series(empty), "wind file", "empty.bts", "is empty (0 bytes)")
    two = tmp_path / "two.bts"
    two.write_bytes(b"\x07")
    one_line_error(lambda: wind.read_wind_series(two), "two.bts", "header is truncated")


def test_a_description_longer_than_the_file_is_refused(tmp_path):
    data = bytearray(write_bts(tmp_path / "wind.bts").read_bytes())
    struct.pack_into("<l", data, 66, 10**9)  # the description's length, the header's last int32
    long = tmp_path / "long.bts"
    long.write_bytes(bytes(data))
    one_line_error(lambda: wind.read_wind_series(long), "long.bts", "description length 1000000000 bytes")


def test_a_field_beyond_the_memory_budget_is_refused_before_reading(tmp_path, monkeypatch):
    from fowt.inputs import turbsim

    path = write_bts(tmp_path / "wind.bts")
    monkeypatch.setattr(turbsim, "BTS_MEMORY_BUDGET_BYTES", 2**20)  # the file's field takes 3*401*25*8 = 241 kB
    wind.read_wind_series(path)
    monkeypatch.setattr(turbsim, "BTS_MEMORY_BUDGET_BYTES", 2**17)
    one_line_error(lambda: wind.read_wind_series(path), "wind.bts", "5 x 5 points", "401 steps", "GiB once read",
                   "at most")
