"""Sea states: the authors' reference series, MODEL.md §7 and §13 values, spectra and phases."""

from __future__ import annotations

import numpy as np
import pytest

from fowt.errors import FowtInputError
from fowt.inputs import waves as wv
from fowt.model import physics as presets
from fowt.model import sea

SEED = 9071735


@pytest.fixture(scope="module")
def paper_sea():
    return wv.make_wave_field(presets.PAPER, 20.0, wv.legacy_phases_rad(SEED, 400))


def test_reference_series_to_1e12(paper_sea, wave_reference_path):
    reference = np.load(wave_reference_path)
    eta = sea.elevation_m(paper_sea, -2.61426271, reference["t"])
    np.testing.assert_allclose(eta, reference["wave_eta"], rtol=0, atol=1e-12)


def test_legacy_phases_and_spot_values(paper_sea):
    np.testing.assert_allclose(paper_sea.phases_rad[:3], [2.7586114606, 5.0414494132, 1.2019857076], atol=1e-10)
    assert sea.elevation_m(paper_sea, -2.61426271, 0.0) == pytest.approx(1.7592398943, abs=1e-10)
    np.testing.assert_allclose(
        sea.kinematics(paper_sea, -2.61426271, 0.0, 0.0), [1.27944193, -0.29244239, -0.28158127, -0.96332722], atol=1e-8
    )
    assert sea.elevation_m(paper_sea, 0.0, 50.0) == pytest.approx(-0.25224157, abs=1e-8)
    np.testing.assert_allclose(
        sea.kinematics(paper_sea, 0.0, -10.0, 50.0), [-0.11951707, 0.68955364, 0.52926170, 0.10077786], atol=1e-8
    )


def test_legacy_phases_leave_global_generator_alone():
    np.random.seed(1)
    before = np.random.random()
    np.random.seed(1)
    wv.legacy_phases_rad(SEED, 400)
    assert np.random.random() == before


def test_paper_band_is_truncated(paper_sea):
    """Q5: 0.1 Hz … 3 f_pm holds Hs = 4.06 m instead of PM's 8.5 m."""
    assert paper_sea.frequencies_hz[0] == 0.1
    assert paper_sea.frequencies_hz[-1] == pytest.approx(3 * 0.14 * 9.81 / 20.0)
    assert paper_sea.significant_height_m == pytest.approx(4.06, abs=0.01)


def test_corrected_band_covers_peak():
    physics = presets.CORRECTED
    f, a = wv.component_amplitudes_m(physics, 20.0)
    peak = wv.peak_frequency_hz(20.0, physics.wave_gravity_mps2)
    assert f[0] < peak < f[-1]
    assert wv.pm_variance_fraction(f[0], f[-1], peak) >= 0.99
    g = physics.wave_gravity_mps2
    full_m0 = wv.ALPHA_PM * g**2 / ((2 * np.pi) ** 4 * 5 * peak**4)  # ∫ S_PM df in closed form
    assert 0.5 * np.sum(a**2) == pytest.approx(full_m0, rel=0.005)
    assert 1.0 / (f[1] - f[0]) > 2000.0


def test_pm_cdf_matches_numerical_integral():
    peak = 0.0687
    f = np.linspace(0.03, 0.5, 200001)
    s = wv.pierson_moskowitz(f, peak, 9.81)
    numeric = np.trapezoid(s, f) / np.trapezoid(wv.pierson_moskowitz(np.linspace(1e-3, 50, 2000001), peak, 9.81),
                                                 np.linspace(1e-3, 50, 2000001))
    assert wv.pm_variance_fraction(0.03, 0.5, peak) == pytest.approx(numeric, rel=1e-5)


def test_jonswap_peaks_higher_with_similar_variance():
    peak = 0.0687
    f = np.linspace(0.02, 1.0, 20001)
    pm = wv.pierson_moskowitz(f, peak, 9.81)
    js = wv.jonswap(f, peak, 9.81, 3.3)
    assert js.max() / pm.max() == pytest.approx(3.3 * (1 - 0.287 * np.log(3.3)), rel=0.02)
    assert np.trapezoid(js, f) / np.trapezoid(pm, f) == pytest.approx(1.0, abs=0.05)


def test_plane_wave_kinematics_satisfy_linear_theory():
    """One component: particle orbits are circles, e^{kz} decay, a = dv/dt."""
    field = sea.WaveField(np.array([0.1]), np.array([1.0]), np.array([0.3]), 9.81)
    omega, k = field.omegas_radps[0], field.wavenumbers_radpm[0]
    vx, vy, ax, ay = sea.kinematics(field, 1.0, -5.0, 7.0)
    assert np.hypot(vx, vy) == pytest.approx(omega * np.exp(-5.0 * k))
    h = 1e-5
    vx_next = sea.kinematics(field, 1.0, -5.0, 7.0 + h)[0]
    assert ax == pytest.approx((vx_next - vx) / h, rel=1e-4)
    assert np.hypot(ax, ay) == pytest.approx(omega**2 * np.exp(-5.0 * k))


def test_bad_wave_inputs():
    with pytest.raises(FowtInputError, match="wave reference wind"):
        wv.component_amplitudes_m(presets.PAPER, -3.0)
    with pytest.raises(FowtInputError, match="wave seed"):
        wv.legacy_phases_rad(-1, 400)
    with pytest.raises(FowtInputError, match="phases"):
        wv.make_wave_field(presets.PAPER, 20.0, np.zeros(3))
