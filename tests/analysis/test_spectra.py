"""Amplitude spectra and the event spectra regenerated from a trial's seeds (fowt.spectra)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from fowt.analysis import spectra
from fowt.analysis.reruns import SimulationSetup
from fowt.errors import FowtInputError
from fowt.inputs.environment import Environment
from fowt.model.physics import PAPER
from fowt.model.rotor import default_rotor_table
from fowt.model.run import RunSettings
from fowt.simulate import simulate_trials

pytestmark = pytest.mark.filterwarnings("ignore::fowt.model.integrate.CoarseTableWarning")

RUN = RunSettings(duration_s=200.0, spin_up_s=50.0, dt_s=0.05, output_dt_s=0.5)
ROOT = 77


@pytest.fixture(scope="module")
def setup() -> SimulationSetup:
    return SimulationSetup(PAPER, Environment(), RUN, default_rotor_table(), "seedsequence", ROOT)


@pytest.fixture(scope="module")
def simulated(setup) -> xr.Dataset:
    return simulate_trials([0, 1], ROOT, physics=PAPER, environment=setup.environment, run=RUN,
                           rotor_table=setup.rotor_table, progress=False)


def test_pure_sine_peaks_at_its_frequency():
    dt = 0.05
    t = np.arange(10000) * dt  # 500 s: bins of 0.002 Hz
    f, a = spectra.amplitude_spectrum(3.0 * np.sin(2 * np.pi * 0.1 * t + 0.4), dt)
    assert f[np.argmax(a)] == pytest.approx(0.1, abs=1e-12) and a.max() == 1.0
    assert np.all(a[np.abs(f - 0.1) > 0.005] < 1e-6)  # on a bin: nothing leaks
    f, a = spectra.amplitude_spectrum(np.sin(2 * np.pi * 0.1234 * t), dt)
    assert abs(f[np.argmax(a)] - 0.1234) <= 0.5 / (t.size * dt)  # off a bin: the nearest bin
    f, a = spectra.amplitude_spectrum(np.sin(2 * np.pi * 0.1234 * t), dt, n_fft=8 * t.size)
    assert abs(f[np.argmax(a)] - 0.1234) <= 0.5 / (8 * t.size * dt)  # zero padding: a finer grid
    np.testing.assert_array_equal(f, np.fft.rfftfreq(8 * t.size, dt))


def test_mean_removal_and_normalisation():
    dt = 0.05
    t = np.arange(4000) * dt
    wind = 20.0 + np.sin(2 * np.pi * 0.05 * t)
    f, a = spectra.amplitude_spectrum(wind, dt)
    assert f[np.argmax(a)] == pytest.approx(0.05)
    f, raw = spectra.amplitude_spectrum(wind, dt, remove_mean=False, normalize=False)
    assert np.argmax(raw) == 0 and raw[0] == pytest.approx(20.0 * t.size)
    _, zero = spectra.amplitude_spectrum(np.zeros(100), dt)
    assert np.all(zero == 0.0)  # still water: no division by zero
    with pytest.raises(FowtInputError, match="spectrum"):
        spectra.amplitude_spectrum([1.0], dt)
    with pytest.raises(FowtInputError, match="dt"):
        spectra.amplitude_spectrum(np.ones(10), 0.0)


def test_full_rate_inputs_match_the_simulated_output(setup, simulated):
    row = simulated.isel(trial=1)
    event = {"trial": 1, "wind_seed": int(row.wind_seed), "wave_seed": int(row.wave_seed)}
    full = spectra.full_rate_inputs(event, setup, 0.0, 150.0)
    assert full["index"][0] == RUN.spin_up_steps and full["index"][-1] == RUN.n_steps
    np.testing.assert_allclose(full["time_s"], full["index"] * RUN.dt_s - RUN.spin_up_s)
    # full-rate index k <-> output time 0.05 k - spin-up: every 10th sample is an output sample
    stride = RUN.output_stride
    np.testing.assert_array_equal(full["wind_mps"][::stride], row["wind_speed"].values)
    np.testing.assert_allclose(full["wave_m"][::stride], row["wave_elevation"].values, rtol=0, atol=1e-9)
    # another trial's seeds give another sea
    other = simulated.isel(trial=0)
    assert not np.allclose(full["wave_m"][::stride], other["wave_elevation"].values)


def test_event_spectra_layout_and_windows(setup, simulated, tmp_path):
    row = simulated.isel(trial=0)
    event = {"trial": 0, "category": "quiet_pitch", "start_s": 80.0, "end_s": 140.0,
             "wind_seed": int(row.wind_seed), "wave_seed": int(row.wave_seed)}
    sp = spectra.event_spectra(event, setup, trajectory=simulated.sel(trial=[0]), max_frequency_hz=0.5)
    assert list(sp["window"].values) == ["anomalous", "calm"]
    start, end = sp["window_start_s"].values, sp["window_end_s"].values
    assert (start[0], end[0]) == (80.0, 140.0)
    assert end[1] <= 80.0 or start[1] >= 140.0  # the calm window lies outside the anomalous one
    assert end[1] - start[1] == pytest.approx(60.0)
    assert sp["frequency"].values.max() <= 0.5
    for key in ("wind", "wave"):
        amp = sp[f"{key}_amplitude"].values
        assert amp.shape == (2, sp.sizes["frequency"]) and np.all(amp <= 1.0 + 1e-12)
        assert np.isfinite(float(sp[f"{key}_spectral_correlation"]))
    # the spectrum of the anomalous window is that of the regenerated series
    full = spectra.full_rate_inputs(event, setup, 80.0, 140.0)
    f, a = spectra.amplitude_spectrum(full["wave_m"], RUN.dt_s)
    keep = f <= 0.5
    np.testing.assert_allclose(sp["wave_amplitude"].sel(window="anomalous").values, a[keep])
    from fowt.figures import events as event_figures

    event_figures.plot_spectra(sp, str(tmp_path / "fft.png"))
    assert (tmp_path / "fft.png").stat().st_size > 1000
    with pytest.raises(FowtInputError, match="calm_window"):
        spectra.event_spectra(event, setup)


def test_calm_window_is_the_quietest_stretch():
    t = np.arange(0, 1500.5, 0.5)
    rng = np.random.default_rng(0)
    level = np.where((t > 1000) & (t < 1300), 0.2, 1.0)  # quiet 1000..1300 s
    ds = xr.Dataset({"pitch_rate": ("time", level * rng.standard_normal(t.size))}, coords={"time": t})
    a, b = spectra.find_calm_window(ds, (200.0, 400.0))
    assert b - a == pytest.approx(200.0)
    assert 1000.0 <= a and b <= 1310.0
    with pytest.raises(FowtInputError, match="calm window"):
        spectra.find_calm_window(ds, (50.0, 1450.0))
