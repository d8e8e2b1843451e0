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


# -- sea states by Hs, Tp and gamma (HydroDyn WaveHs, WaveTp, WavePkShp) ------------------------


def dnv_jonswap_omega(omega_radps, hs_m, tp_s, gamma):
    """DNV-RP-C205 §3.5.5 in angular frequency, transcribed here independently of fowt:
    S(ω) = A_γ (5/16) Hs² ω_p⁴ ω⁻⁵ exp(−5/4 (ω/ω_p)⁻⁴) γ^exp(−0.5 ((ω−ω_p)/(σ ω_p))²), A_γ = 1 − 0.287 ln γ."""
    wp = 2 * np.pi / tp_s
    sigma = np.where(omega_radps <= wp, 0.07, 0.09)
    peak = np.exp(-0.5 * ((omega_radps - wp) / (sigma * wp)) ** 2)
    pm = 5 / 16 * hs_m**2 * wp**4 * omega_radps**-5 * np.exp(-5 / 4 * (omega_radps / wp) ** -4)
    return (1 - 0.287 * np.log(gamma)) * pm * gamma**peak


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_sea_state_spectrum_matches_dnv_formula(gamma):
    """S(f) = 2π S(ω) at ω = 2πf: the Hz form agrees with the DNV angular-frequency form."""
    state = wv.SeaState(6.0, 11.0, gamma)
    f = np.linspace(0.02, 0.6, 3001)
    expected = 2 * np.pi * dnv_jonswap_omega(2 * np.pi * f, 6.0, 11.0, gamma)
    np.testing.assert_allclose(wv.sea_state_spectrum(f, state), expected, rtol=1e-12)


#: MHKiT 1.1.2's ``mhkit.wave.resource.jonswap_spectrum(f, Tp=11, Hs=6, gamma)`` (m²/Hz) at
#: MHKIT_FREQUENCIES_HZ, printed to 15 digits. MHKiT is not a test dependency: its install takes
#: ~5 min and ~0.7 GB (42 packages), and it needs statsmodels and scikit-learn besides to import.
MHKIT_FREQUENCIES_HZ = np.round(np.arange(0.04, 0.401, 0.03), 2)
MHKIT_JONSWAP_HS6_TP11 = {
    1.0: [
        2.46289086774115e-11, 13.0554685523254, 32.7186641183026, 15.3476702125801, 6.43286417340788,
        2.90644436558168, 1.43760683586136, 0.769820746864697, 0.44031066683001, 0.265924525787656,
        0.168039951868971, 0.110304885895909, 0.0747882621226251
    ],
    3.3: [
        1.61896715410075e-11, 8.62843490147695, 40.9523421084712, 10.0888358219039, 4.22860628538139,
        1.91053449616039, 0.945002589540168, 0.506037242674213, 0.289435685736155, 0.174803958372253,
        0.11046009639154, 0.0725082826613794, 0.0491616341896034
    ],
    7.0: [
        1.08742490343742e-11, 5.81528924203467, 41.2669048688634, 6.77650711339751, 2.84026255252214,
        1.28326432363912, 0.634737614704488, 0.339894171637096, 0.194407633172645, 0.117412003740748,
        0.0741936359536436, 0.0487022309697559, 0.0330207967320676
    ],
    None: [
        2.04891790276025e-11, 10.8898772472184, 37.3312435327666, 12.7680524052425, 5.35160154416779,
        2.41791707948416, 1.19596788542577, 0.64042606630555, 0.366301414269208, 0.221226822838915,
        0.139795096190794, 0.0917643808072319, 0.0622175392285697
    ],
}


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0, None])
def test_sea_state_spectrum_matches_mhkit(gamma):
    """None: both take gamma from IEC 61400-3-1's Tp/sqrt(Hs) rule (1.796 here)."""
    state = wv.SeaState(6.0, 11.0, wv.iec_peak_enhancement(6.0, 11.0) if gamma is None else gamma)
    ours = wv.sea_state_spectrum(MHKIT_FREQUENCIES_HZ, state)
    np.testing.assert_allclose(ours, MHKIT_JONSWAP_HS6_TP11[gamma], rtol=1e-12)


def test_pierson_moskowitz_sea_state_holds_hs():
    """At γ = 1 the variance is Hs²/16 exactly; the JONSWAP normalisation keeps it within 2 %."""
    assert wv.sea_state_variance_m2(wv.SeaState(4.0, 9.0, 1.0)) == pytest.approx(1.0, rel=1e-6)
    for gamma in (2.0, 3.3, 5.0, 7.0):
        assert wv.sea_state_variance_m2(wv.SeaState(4.0, 9.0, gamma)) == pytest.approx(1.0, rel=0.02)


@pytest.mark.parametrize("physics", [presets.PAPER, presets.CORRECTED], ids=["paper", "corrected"])
@pytest.mark.parametrize("hs, tp, gamma", [(2.0, 6.0, 1.0), (6.0, 11.0, 3.3), (12.0, 16.0, 7.0)])
def test_sea_state_components_represent_99_percent(physics, hs, tp, gamma):
    state = wv.SeaState(hs, tp, gamma)
    field = wv.make_wave_field(physics, state, np.zeros(physics.wave_components))
    fraction = wv.represented_variance_fraction(physics, state)
    assert 0.99 <= fraction <= 1.0
    m0 = wv.sea_state_variance_m2(state)
    assert field.significant_height_m == pytest.approx(4 * np.sqrt(fraction * m0), rel=1e-12)
    assert field.frequencies_hz[0] < 1 / tp < field.frequencies_hz[-1]
    attrs = wv.sea_attributes(physics, state)
    assert attrs["significant_wave_height_m"] == hs and attrs["peak_enhancement"] == gamma
    assert attrs["wave_variance_fraction"] == pytest.approx(fraction)
    assert "99." in wv.describe_sea(physics, state)


def test_a_narrow_band_is_refused():
    narrow = presets.preset("corrected", wave_band_low_fpm=0.9, wave_band_high_fpm=1.2)
    with pytest.raises(FowtInputError, match=r"represent .* %.*at least 99 %"):
        wv.component_amplitudes_m(narrow, wv.SeaState(6.0, 11.0, 3.3))


def test_paper_u195_sea_reports_its_truncation():
    """Q5: the paper's band holds (4.06 / 8.48)² ≈ 23 % of the PM variance; reported, not refused."""
    assert wv.represented_variance_fraction(presets.PAPER, 20.0) == pytest.approx((4.06 / 8.48) ** 2, rel=0.02)
    assert wv.sea_attributes(presets.PAPER, 20.0)["wave_sea_state"] == "U19.5"


def test_iec_peak_enhancement():
    assert wv.iec_peak_enhancement(9.0, 9.0) == 5.0  # Tp/√Hs = 3
    assert wv.iec_peak_enhancement(4.0, 12.0) == 1.0  # 6
    assert wv.iec_peak_enhancement(4.0, 8.0) == pytest.approx(np.exp(5.75 - 1.15 * 4.0))


@pytest.mark.parametrize(
    "hs, tp, gamma, needle",
    [(0.0, 10.0, 3.3, "significant_wave_height_m"), (2.0, -1.0, 3.3, "peak_period_s"),
     (2.0, 10.0, 0.5, "peak_enhancement"), (2.0, 10.0, 7.5, "peak_enhancement"),
     (float("nan"), 10.0, 3.3, "significant_wave_height_m")],
)
def test_bad_sea_states(hs, tp, gamma, needle):
    with pytest.raises(FowtInputError, match=needle):
        wv.SeaState(hs, tp, gamma)


def test_a_sea_steeper_than_any_wave_is_refused_with_the_numbers():
    """Hs 30 m at Tp 3 s: λp = g Tp²/(2π) = 14.0 m, so Hs/λp = 2.14, fifteen times the breaking limit 1/7."""
    with pytest.raises(FowtInputError) as error:
        wv.SeaState(30.0, 3.0, 1.0)
    message = str(error.value)
    for needle in ("significant_wave_height_m: 30 m at peak_period_s 3 s", "Hs/λp = 2.14", "λp = g Tp²/(2π) = 14 m",
                   "breaking limit 1/7 ≈ 0.143", "at most 2.01 m"):
        assert needle in message, message
    assert "\n" not in message


def test_the_breaking_limit_is_hs_over_the_peak_wavelength_at_one_seventh():
    wavelength_m = 9.80665 * 8.0**2 / (2 * np.pi)  # 99.9 m
    assert wv.peak_wavelength_m(8.0) == pytest.approx(wavelength_m)
    wv.SeaState(0.999 * wavelength_m / 7, 8.0, 3.3)
    with pytest.raises(FowtInputError, match="steeper than any wave"):
        wv.SeaState(1.001 * wavelength_m / 7, 8.0, 3.3)
    for hs, tp in ((2.5, 9.0), (6.0, 11.5), (6.0, 11.0), (4.0, 9.0)):  # the study's and the tests' seas
        wv.SeaState(hs, tp, wv.iec_peak_enhancement(hs, tp))
