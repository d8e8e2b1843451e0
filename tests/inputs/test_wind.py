"""Hub-height wind (fowt.wind): IEC turbulence parameters, spectra, synthesis, readers, hold."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.signal import welch
from scipy.special import gamma

from fowt.errors import FowtInputError
from fowt.inputs import wind

V_MPS = 20.0
SIGMA1_B_MPS = 2.884  # MODEL.md §8: TurbSim's σ1 for 20 m/s, class B (TI 14.42 %)
DT_S = 0.05
N_TURBSIM = 40_040


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


# ---------------------------------------------------------------- IEC parameters


def test_sigma1_and_scales_match_turbsim_summary():
    assert wind.iec_sigma1_mps(V_MPS, "B") == pytest.approx(SIGMA1_B_MPS, abs=5e-4)
    assert wind.iec_sigma1_mps(V_MPS, "B") / V_MPS == pytest.approx(0.1442, abs=5e-5)
    assert wind.turbulence_scale_m(90.0) == pytest.approx(42.0)
    assert wind.turbulence_scale_m(30.0) == pytest.approx(21.0)
    vkm = wind.turbulence_parameters(V_MPS, "IECVKM", "B", 90.0)
    assert vkm["u"] == pytest.approx((SIGMA1_B_MPS, 147.0), abs=5e-4)
    assert vkm["v"] == vkm["u"]
    kaimal = wind.turbulence_parameters(V_MPS, "IECKAI", "B", 90.0)
    assert kaimal["u"] == pytest.approx((SIGMA1_B_MPS, 8.1 * 42.0), abs=5e-4)
    assert kaimal["v"] == pytest.approx((0.8 * SIGMA1_B_MPS, 2.7 * 42.0), abs=5e-4)


@pytest.mark.parametrize("turbulence_class, reference", [("A", 0.16), ("B", 0.14), ("C", 0.12)])
def test_reference_intensity_per_class(turbulence_class, reference):
    assert wind.iec_reference_intensity(turbulence_class) == reference
    assert wind.iec_sigma1_mps(10.0, turbulence_class) == pytest.approx(reference * 13.1)


# ---------------------------------------------------------------- spectra


def _integral_m2ps2(psd, corner_hz: float) -> float:
    """∫_0^∞ S df: Simpson in ln f over f/corner = 1e-7 .. 1e7, S(f_lo) f_lo below (S is flat there,
    error O(1e-14)) and the f^(-5/3) tail above, ∫_F^∞ S(F)(f/F)^(-5/3) df = 1.5 S(F) F (the
    asymptote is exact to O((f/corner)^-2) = 1e-14)."""
    f = corner_hz * np.logspace(-7.0, 7.0, 8001)
    s = psd(f)
    body = simpson(s * f, x=np.log(f))
    return float(s[0] * f[0] + body + 1.5 * s[-1] * f[-1])


# The von Kármán constant that normalises ∫S_u df = σ² exactly: with x = fL/V,
# ∫ 4σ²(L/V)(1 + a x²)^(-5/6) df = 4σ² I/√a, I = ∫_0^∞ (1 + y²)^(-5/6) dy = √π Γ(1/3) / (2 Γ(5/6)),
# so a* = (4 I)² = (2√π Γ(1/3)/Γ(5/6))² = 70.780. For S_v (y = 2x, numerator constant c) the same
# substitution and ∫(1 + y²)^(-11/6) dy = (2/5) I give ∫S_v df = σ² √(a*/a) [2/5 + (3/5) c/a] / 2,
# which is σ² at c = (8/3) a*. The rounded 70.8 and 188.4 therefore miss σ² by these ratios:
EXACT_VK_DENOMINATOR = (2.0 * math.sqrt(math.pi) * gamma(1.0 / 3.0) / gamma(5.0 / 6.0)) ** 2
VK_U_RATIO = math.sqrt(EXACT_VK_DENOMINATOR / 70.8)
VK_V_RATIO = VK_U_RATIO * (0.4 + 0.6 * 188.4 / 70.8) / 2.0
QUADRATURE_TOL = 1e-8


def test_exact_von_karman_constants_differ_from_the_rounded_ones():
    assert EXACT_VK_DENOMINATOR == pytest.approx(70.780, abs=5e-4)
    assert VK_U_RATIO - 1.0 == pytest.approx(-1.40e-4, abs=5e-7)
    assert VK_V_RATIO - 1.0 == pytest.approx(-1.832e-3, abs=5e-6)


@pytest.mark.parametrize(
    "component, expected_ratio", [("u", VK_U_RATIO), ("v", VK_V_RATIO)], ids=["u", "v"]
)
def test_von_karman_variance_is_sigma_squared_up_to_rounded_constants(component, expected_ratio):
    sigma_mps, length_m = 2.884, 147.0
    psd = lambda f: wind.von_karman_psd(f, V_MPS, sigma_mps, length_m, component)  # noqa: E731
    ratio = _integral_m2ps2(psd, V_MPS / length_m) / sigma_mps**2
    assert ratio == pytest.approx(expected_ratio, abs=QUADRATURE_TOL)
    assert abs(ratio - 1.0) <= abs(expected_ratio - 1.0) + QUADRATURE_TOL


def test_kaimal_variance_is_sigma_squared():
    sigma_mps, length_m = 2.3072, 113.4
    psd = lambda f: wind.kaimal_psd(f, V_MPS, sigma_mps, length_m)  # noqa: E731
    assert _integral_m2ps2(psd, V_MPS / length_m) / sigma_mps**2 == pytest.approx(1.0, abs=QUADRATURE_TOL)


def test_spectra_values_at_zero_and_high_frequency():
    assert wind.von_karman_psd(np.array([0.0]), 20.0, 2.0, 147.0, "u")[0] == pytest.approx(4 * 4 * 147 / 20)
    assert wind.von_karman_psd(np.array([0.0]), 20.0, 2.0, 147.0, "v")[0] == pytest.approx(4 * 4 * 147 / 20)
    assert wind.kaimal_psd(np.array([0.0]), 20.0, 2.0, 340.2)[0] == pytest.approx(4 * 4 * 340.2 / 20)
    # Inertial range: IEC chose the constants so that both models share S_u ∝ f^(-5/3) with ~ equal level.
    f = np.array([5.0])
    ratio = wind.kaimal_psd(f, 20.0, 2.0, 8.1 * 42) / wind.von_karman_psd(f, 20.0, 2.0, 3.5 * 42, "u")
    assert ratio[0] == pytest.approx(1.0, abs=0.01)


# ---------------------------------------------------------------- synthesis: spectrum

N_LONG = 2**20
WELCH_SEGMENT = 2**15
BAND_EDGES_HZ = np.logspace(np.log10(0.005), np.log10(0.5), 9)  # 4 bands per decade


def _band_means(f_hz: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``values`` and the bin count in each band of BAND_EDGES_HZ."""
    bands = [(f_hz >= lo) & (f_hz < hi) for lo, hi in zip(BAND_EDGES_HZ[:-1], BAND_EDGES_HZ[1:])]
    return np.array([values[b].mean() for b in bands]), np.array([b.sum() for b in bands])


def _expected_level_and_scatter(component: str, model: str) -> tuple[float, float]:
    """The rescaling σ²/E[raw variance] and the relative std of the raw record variance.

    The raw record variance is Σ_k S_k Δf (a_k² + b_k²)/2 over independent bins (Nyquist: half a
    bin), so its relative std is √(Σ (S_k Δf)²) / Σ S_k Δf; rescaling to σ multiplies every Welch
    band by the inverse of that common random factor.
    """
    df_hz = 1.0 / (N_LONG * DT_S)
    f_hz = df_hz * np.arange(1, N_LONG // 2 + 1)
    bin_variance = wind.target_psd(f_hz, V_MPS, component, model) * df_hz
    bin_variance[-1] *= 0.5
    sigma_mps = wind.turbulence_parameters(V_MPS, model)[component][0]
    return sigma_mps**2 / bin_variance.sum(), math.sqrt(np.sum(bin_variance**2)) / bin_variance.sum()


@pytest.mark.parametrize("model", ["IECVKM", "IECKAI"])
@pytest.mark.parametrize("component", ["u", "v"])
def test_welch_spectrum_of_synthetic_turbulence_matches_target(model, component):
    """Welch (Hann, 50 % overlap, K = 63 segments) against the target over 0.005 – 0.5 Hz.

    Each Welch bin is S χ²_ν/ν with ν = 2K/1.056 (Hann, 50 % overlap); a band mean of n adjacent
    bins has relative variance ≤ (2/ν)(1 + 2·4/9 + 2/36)/n (Hann neighbour correlations). On top,
    the rescaling to σ scales all bands by one random factor (see _expected_level_and_scatter).
    Each band must lie within 4 combined standard deviations; a 25 % error in L must not.
    """
    u, v = wind.synthesize_components(V_MPS, N_LONG, DT_S, rng(2024), model)
    f_hz, welch_psd = welch(u if component == "u" else v, fs=1.0 / DT_S, nperseg=WELCH_SEGMENT)
    level, level_scatter = _expected_level_and_scatter(component, model)
    segments = 2 * N_LONG // WELCH_SEGMENT - 1
    dof = 2 * segments / 1.056

    def band_errors(target_psd: np.ndarray) -> np.ndarray:
        ratio, n_bins = _band_means(f_hz, welch_psd / (level * target_psd))
        band_scatter = np.sqrt(2.0 / dof * (1.0 + 8.0 / 9.0 + 1.0 / 18.0) / n_bins)
        return np.abs(ratio - 1.0) / np.hypot(band_scatter, level_scatter)

    assert np.max(band_errors(wind.target_psd(f_hz, V_MPS, component, model))) < 4.0
    sigma_mps, length_m = wind.turbulence_parameters(V_MPS, model)[component]
    if model == "IECVKM":
        wrong = wind.von_karman_psd(f_hz, V_MPS, sigma_mps, 1.25 * length_m, component)
    else:
        wrong = wind.kaimal_psd(f_hz, V_MPS, sigma_mps, 1.25 * length_m)
    assert np.max(band_errors(wrong)) > 4.0


# ---------------------------------------------------------------- synthesis: statistics


@pytest.mark.parametrize("model", ["IECVKM", "IECKAI"])
def test_hub_speed_mean_and_std(model):
    """√((V+u)² + v²) = V + u + v²/(2V) + O(σ³/V²): with u of exactly zero mean and v of exactly σ_v
    (the rescaling), the record mean is V + σ_v²/(2V) up to ~0.003 m/s (next order and the u–v²
    sampling correlation; the observed seed-to-seed std is 0.002 m/s). Its std is
    σ1 (1 − σ_v²/(4V²) + …), 0.5 % below σ1, with a 0.5 % seed-to-seed std."""
    sigma_v_mps = wind.turbulence_parameters(V_MPS, model)["v"][0]
    for seed in range(4):
        speed = wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(seed), model)
        assert speed.shape == (N_TURBSIM,) and speed.dtype == np.float64
        assert speed.mean() == pytest.approx(V_MPS + sigma_v_mps**2 / (2 * V_MPS), abs=0.01)
        assert speed.std() == pytest.approx(SIGMA1_B_MPS, rel=0.03)
        assert speed.min() > 0.0


@pytest.mark.parametrize("n_samples", [N_TURBSIM, 40_041, 2])
def test_components_have_zero_mean_and_exact_std(n_samples):
    for model, sigma_v in (("IECVKM", SIGMA1_B_MPS), ("IECKAI", 0.8 * SIGMA1_B_MPS)):
        u, v = wind.synthesize_components(V_MPS, n_samples, DT_S, rng(7), model)
        assert u.shape == v.shape == (n_samples,)
        assert abs(u.mean()) < 1e-12 and abs(v.mean()) < 1e-12
        assert u.std() == pytest.approx(SIGMA1_B_MPS, abs=5e-4)
        assert v.std() == pytest.approx(sigma_v, abs=5e-4)


def test_classes_scale_sigma_only():
    base_u, base_v = wind.synthesize_components(V_MPS, N_TURBSIM, DT_S, rng(3), turbulence_class="B")
    for turbulence_class in ("A", "C"):
        factor = wind.iec_reference_intensity(turbulence_class) / 0.14
        u, v = wind.synthesize_components(V_MPS, N_TURBSIM, DT_S, rng(3), turbulence_class=turbulence_class)
        np.testing.assert_allclose(u, factor * base_u, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(v, factor * base_v, rtol=1e-12, atol=1e-12)
    stds = [wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(3), turbulence_class=c).std() for c in "ABC"]
    assert stds[0] > stds[1] > stds[2]
    assert stds[0] / stds[2] == pytest.approx(0.16 / 0.12, rel=0.02)


def test_models_give_different_series_from_the_same_draws():
    vkm = wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(5), "IECVKM")
    kaimal = wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(5), "IECKAI")
    assert not np.allclose(vkm, kaimal)
    # Same phases, similar spectra: the two are strongly correlated.
    assert np.corrcoef(vkm, kaimal)[0, 1] > 0.8


# ---------------------------------------------------------------- synthesis: determinism


def test_same_seed_same_series_different_seed_different_series():
    first = wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(11))
    np.testing.assert_array_equal(first, wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(11)))
    assert not np.allclose(first, wind.synthesize_hub_wind(V_MPS, N_TURBSIM, DT_S, rng(12)))


@pytest.mark.parametrize("n_samples", [1000, 1001])
def test_series_depends_only_on_its_generator(n_samples):
    np.random.seed(1)
    first = wind.synthesize_hub_wind(V_MPS, n_samples, DT_S, rng(42))
    np.random.seed(2)
    np.random.standard_normal(10)
    generator = rng(42)
    np.testing.assert_array_equal(first, wind.synthesize_hub_wind(V_MPS, n_samples, DT_S, generator))
    # It consumes exactly 4 (N // 2) normals, so what the stream gives afterwards is predictable.
    reference = rng(42)
    reference.standard_normal(4 * (n_samples // 2))
    assert generator.bit_generator.state == reference.bit_generator.state


@pytest.mark.parametrize("n_samples", [9, 10, 40_001])
def test_documented_draw_order(n_samples):
    """Rebuild u and v from the module docstring's recipe with NumPy's FFT: the same bits (40,001 is
    the study's record length; the synthesis transforms with SciPy's FFT, which must agree)."""
    normals = rng(8).standard_normal((2, 2, n_samples // 2))
    df_hz = 1.0 / (n_samples * DT_S)
    f_hz = df_hz * np.arange(1, n_samples // 2 + 1)
    for index, component in enumerate("uv"):
        amplitude = 0.5 * n_samples * np.sqrt(wind.target_psd(f_hz, V_MPS, component) * df_hz)
        coefficients = np.concatenate([[0.0], amplitude * (normals[index, 0] + 1j * normals[index, 1])])
        if n_samples % 2 == 0:
            coefficients[-1] = math.sqrt(2.0) * amplitude[-1] * normals[index, 0, -1]
        expected = np.fft.irfft(coefficients, n=n_samples)
        expected *= wind.iec_sigma1_mps(V_MPS, "B") / expected.std()
        actual = wind.synthesize_components(V_MPS, n_samples, DT_S, rng(8))[index]
        np.testing.assert_array_equal(actual, expected)


# ---------------------------------------------------------------- argument validation


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"mean_speed_mps": 0.0}, "mean_speed_mps"),
        ({"mean_speed_mps": -3.0}, "mean_speed_mps"),
        ({"mean_speed_mps": float("nan")}, "mean_speed_mps"),
        ({"mean_speed_mps": float("inf")}, "mean_speed_mps"),
        ({"mean_speed_mps": "20"}, "mean_speed_mps"),
        ({"n_samples": 1}, "n_samples"),
        ({"n_samples": 100.0}, "n_samples"),
        ({"n_samples": True}, "n_samples"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"dt_s": float("inf")}, "dt_s"),
        ({"rng": 42}, "rng"),
        ({"model": "IECKAIMAL"}, "model"),
        ({"turbulence_class": "D"}, "turbulence_class"),
        ({"turbulence_class": "b"}, "turbulence_class"),
        ({"hub_height_m": -90.0}, "hub_height_m"),
    ],
)
def test_synthesis_rejects_bad_arguments(changes, name):
    arguments = {"mean_speed_mps": V_MPS, "n_samples": 100, "dt_s": DT_S, "rng": rng(0)} | changes
    with pytest.raises(FowtInputError) as error:
        wind.synthesize_hub_wind(**arguments)
    message = str(error.value)
    assert message.startswith(f"{name}: ") and "\n" not in message and "allowed" in message


def test_spectra_reject_bad_arguments():
    with pytest.raises(FowtInputError, match="^component: 'w'"):
        wind.von_karman_psd(np.array([0.1]), V_MPS, 2.0, 147.0, "w")
    with pytest.raises(FowtInputError, match="^length_m: "):
        wind.kaimal_psd(np.array([0.1]), V_MPS, 2.0, 0.0)
    with pytest.raises(FowtInputError, match="^sigma_mps: "):
        wind.von_karman_psd(np.array([0.1]), V_MPS, -1.0, 147.0, "u")
    with pytest.raises(FowtInputError, match="^frequencies_hz: "):
        wind.kaimal_psd(np.array([-0.1]), V_MPS, 2.0, 147.0)


# ---------------------------------------------------------------- readers

HH_HEADER = """\
! Hub-height wind file for a test, in the layout TurbSim writes for AeroDyn.
! Mean speed 20 m/s.
!
! Columns:
!
! Time  HorSpd  WndDir  VerSpd  HorShr  PwrShr  LinVShr  VGust
! (s)   (m/s)   (deg)   (m/s)   (-)     (-)     (-)      (m/s)
!
"""


def _write_hh(path, times, speeds) -> None:
    rows = [f"{t:8.3f} {s:8.3f}   0.000   0.000   0.000   0.200   0.000   0.000" for t, s in zip(times, speeds)]
    path.write_text(HH_HEADER + "\n".join(rows) + "\n")


SPEEDS = np.array([19.5, 20.25, 21.0, 18.75, 20.0])


def test_read_hh(tmp_path):
    path = tmp_path / "1_2.hh"
    _write_hh(path, DT_S * np.arange(SPEEDS.size), SPEEDS)
    assert HH_HEADER.count("\n") == 8
    speed, dt_s = wind.read_wind_series(path)
    np.testing.assert_array_equal(speed, SPEEDS)
    assert speed.dtype == np.float64 and dt_s == pytest.approx(DT_S, rel=1e-12)
    assert wind.read_wind_series(str(path), dt_s=0.05)[1] == pytest.approx(DT_S)


def test_read_npy(tmp_path):
    path = tmp_path / "1_2.npy"
    np.save(path, SPEEDS.astype(np.float32))
    speed, dt_s = wind.read_wind_series(path, dt_s=DT_S)
    np.testing.assert_allclose(speed, SPEEDS)
    assert speed.dtype == np.float64 and dt_s == DT_S


def test_read_csv_one_and_two_columns(tmp_path):
    one = tmp_path / "speed.csv"
    one.write_text("speed_mps\n" + "\n".join(map(str, SPEEDS)) + "\n")
    speed, dt_s = wind.read_wind_series(one, dt_s=0.1)
    np.testing.assert_array_equal(speed, SPEEDS)
    assert dt_s == 0.1
    two = tmp_path / "series.txt"
    two.write_text("".join(f"{0.1 * i:.1f} {s}\n" for i, s in enumerate(SPEEDS)))
    speed, dt_s = wind.read_wind_series(two)
    np.testing.assert_array_equal(speed, SPEEDS)
    assert dt_s == pytest.approx(0.1)
    comma = tmp_path / "series.csv"
    comma.write_text("time_s,speed_mps\n" + "".join(f"{0.1 * i:.1f},{s}\n" for i, s in enumerate(SPEEDS)))
    np.testing.assert_array_equal(wind.read_wind_series(comma)[0], SPEEDS)


def _bad_files(tmp_path):
    """(file, dt_s, what the message must say) for each kind of malformed input."""
    times = DT_S * np.arange(SPEEDS.size)
    cases = []

    def hh(name, times_s, speeds, dt_s=None, expect=""):
        path = tmp_path / name
        _write_hh(path, times_s, speeds)
        cases.append((path, dt_s, expect))

    def text(name, content, dt_s=None, expect=""):
        path = tmp_path / name
        path.write_text(content)
        cases.append((path, dt_s, expect))

    hh("nan.hh", times, [19.5, float("nan"), 21.0, 18.0, 20.0], expect="line 10")
    hh("negative.hh", times, [19.5, 20.0, -1.0, 18.0, 20.0], expect=">= 0")
    hh("uneven.hh", [0.0, 0.05, 0.1, 0.16, 0.2], SPEEDS, expect="uniform")
    hh("decreasing.hh", times[::-1], SPEEDS, expect="uniform")
    hh("dt_mismatch.hh", times, SPEEDS, dt_s=0.1, expect="disagrees")
    text("ragged.hh", HH_HEADER + "0.0 20.0 0.0\n0.05 20.0\n", expect="line 10 has 2 columns")
    text("one_column.hh", HH_HEADER + "20.0\n21.0\n", expect="column")
    text("garbage_row.hh", HH_HEADER + "0.0 20.0\n0.05 fast\n", expect="not numeric")
    text("header_only.hh", HH_HEADER, expect="no numeric")
    text("ragged.csv", "0.0,20\n0.1,21,3\n", expect="columns")
    text("three.csv", "0,20,1\n0.1,21,1\n", expect="1 (speed) or 2")
    text("two_headers.csv", "a\nb\n20\n", dt_s=0.1, expect="header")
    text("no_dt.csv", "20\n21\n", expect="dt_s")
    text("one_time_row.csv", "0.0,20\n", expect="at least 2 rows")
    text("inf.txt", "20\ninf\n", dt_s=0.1, expect="finite")
    text("empty.txt", "", dt_s=0.1, expect="no numeric")
    np.save(tmp_path / "no_dt.npy", SPEEDS)
    cases.append((tmp_path / "no_dt.npy", None, "dt_s"))
    np.save(tmp_path / "matrix.npy", np.ones((5, 2)))
    cases.append((tmp_path / "matrix.npy", DT_S, "1-D"))
    np.save(tmp_path / "empty.npy", np.array([]))
    cases.append((tmp_path / "empty.npy", DT_S, "empty"))
    np.save(tmp_path / "complex.npy", SPEEDS + 1j)
    cases.append((tmp_path / "complex.npy", DT_S, "real"))
    np.save(tmp_path / "nan.npy", np.array([20.0, np.nan]))
    cases.append((tmp_path / "nan.npy", DT_S, "index 1"))
    text("not_an_array.npy", "hello", dt_s=DT_S, expect=".npy")
    text("wind.dat", "20\n", dt_s=DT_S, expect=".hh, .npy")
    cases.append((tmp_path / "missing.hh", None, "does not exist"))
    cases.append((tmp_path / "series.csv", -1.0, "dt_s"))
    return cases


def test_malformed_files_raise_one_line_input_errors(tmp_path):
    for path, dt_s, expect in _bad_files(tmp_path):
        with pytest.raises(FowtInputError) as error:
            wind.read_wind_series(path, dt_s=dt_s)
        message = str(error.value)
        assert message.startswith(f"wind file {path}: "), message
        assert "\n" not in message and expect in message, message


# ---------------------------------------------------------------- zero-order hold


def test_hold_repeats_samples_on_finer_steps():
    held = wind.hold_on_steps(np.array([1.0, 2.0, 3.0, 4.0]), 0.1, 0.05, 8, "wind")
    np.testing.assert_array_equal(held, [1, 1, 2, 2, 3, 3, 4, 4])
    np.testing.assert_array_equal(wind.hold_on_steps(np.arange(6.0), 0.05, 0.1, 3, "wind"), [0, 2, 4])


def test_hold_on_the_same_grid_is_the_identity():
    series = np.arange(40_000.0)
    np.testing.assert_array_equal(wind.hold_on_steps(series, DT_S, DT_S, series.size, "wind"), series)


def test_hold_rejects_a_short_series():
    with pytest.raises(FowtInputError, match=r"^trial 3 wind: wind series has 4 samples .* need at least 5$"):
        wind.hold_on_steps(np.ones(4), 0.1, 0.05, 9, "trial 3 wind")
    with pytest.raises(FowtInputError, match="^trial 3 wind: n_values"):
        wind.hold_on_steps(np.ones(4), 0.1, 0.05, 0, "trial 3 wind")
    with pytest.raises(FowtInputError, match="^trial 3 wind: wind series of shape"):
        wind.hold_on_steps(np.ones((4, 2)), 0.1, 0.05, 2, "trial 3 wind")


def test_a_small_npy_claiming_billions_of_samples_is_refused_before_reading(tmp_path):
    from fowt.inputs.wind import read_wind_series

    path = tmp_path / "huge.npy"
    np.save(path, np.full(8, 20.0))
    header = path.read_bytes()
    claimed = header.replace(b"(8,)", b"(2000000000,)".ljust(4)).replace(b"'shape': (8,)", b"'shape': (2000000000,)")
    path.write_bytes(claimed[: claimed.index(b"\n") + 1] + header[header.index(b"\n") + 1:])
    with pytest.raises(FowtInputError, match=r"^wind file .*huge.npy: not a readable .npy array, or shorter than its header says"):
        read_wind_series(path, 0.05)
