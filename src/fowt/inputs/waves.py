"""Irregular linear waves: Pierson–Moskowitz / JONSWAP spectra and component phases.

A sea state is a sum of N components on a uniform frequency grid (MODEL.md §7):

    η_w(x, t) = Σ a_k sin θ_k,    θ_k = ω_k t − d·k_k x + φ_k,

with a_k = √(2 S(f_k) Δf) (m), ω_k = 2π f_k (rad/s), k_k = ω_k²/g (rad/m, deep water) and
d = +1 for waves travelling toward +x. The functions here are the plain NumPy forms (direct
sums, :mod:`fowt.model.sea`); the integration kernels use an exact recurrence over the same arrays.

Two kinds of sea: the authors' fully developed sea of a reference wind U_19.5 (a float, MODEL.md
§7), or a :class:`SeaState` given as HydroDyn gives it (WaveHs, WaveTp, WavePkShp): a JONSWAP
spectrum of significant height Hs, peak period Tp and peak enhancement γ (Pierson–Moskowitz at
γ = 1), synthesised over a band around its peak wide enough to hold ≥ 99 % of its variance, and
refused if it is steeper than any wave can be (Hs/λp above the breaking limit 1/7, λp = g Tp²/(2π)).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from fowt.errors import FowtInputError
from fowt.model.constants import GRAVITY_MPS2
from fowt.model.limits import JONSWAP_GAMMA
from fowt.model.physics import Physics
from fowt.model.run import positive
from fowt.model.sea import WaveField

ALPHA_PM = 0.0081
PhaseMethod = Literal["seedsequence", "numpy-legacy"]
PHASE_METHODS: tuple[str, ...] = ("seedsequence", "numpy-legacy")
#: Phases from each trial's own wave stream; "numpy-legacy" is the authors' np.random.seed draw (Q14).
DEFAULT_PHASE_METHOD = "seedsequence"
#: The least share of a given sea state's variance its components must represent.
MIN_VARIANCE_FRACTION = 0.99
#: The steepest a wave can be before it breaks (Michell, Stokes: H/λ ≈ 0.142, within 1 % of 1/7); a
#: sea state's Hs/λp, λp = g Tp²/(2π) the deep-water wavelength of its peak, must not exceed it.
BREAKING_STEEPNESS = 1.0 / 7.0


def peak_wavelength_m(peak_period_s: float) -> float:
    """Deep-water wavelength λp = g Tp²/(2π) (m) of the peak period Tp (s), g = 9.80665 m/s²."""
    return GRAVITY_MPS2 * peak_period_s**2 / (2.0 * math.pi)


def check_steepness(
    significant_wave_height_m: float,
    peak_period_s: float,
    hs_name: str = "significant_wave_height_m",
    tp_name: str = "peak_period_s",
) -> None:
    """Refuse a sea steeper than any wave can be: Hs/λp above :data:`BREAKING_STEEPNESS` (1/7).

    The one-line error names Hs and Tp as ``hs_name`` and ``tp_name`` (the config keys, or the
    command line's flags), the steepness, the limit and the largest Hs at that Tp.
    """
    hs, tp = float(significant_wave_height_m), float(peak_period_s)
    if not (math.isfinite(hs) and math.isfinite(tp) and tp > 0.0):
        return  # not a sea state at all: the ranges of Hs and Tp refuse it
    wavelength_m = peak_wavelength_m(tp)
    steepness = hs / wavelength_m
    if steepness > BREAKING_STEEPNESS:
        raise FowtInputError(
            f"{hs_name}: {hs:g} m at {tp_name} {tp:g} s is steeper than any wave can be: Hs/λp = "
            f"{steepness:.3g} with λp = g Tp²/(2π) = {wavelength_m:.3g} m, above the breaking limit 1/7 ≈ "
            f"{BREAKING_STEEPNESS:.3f}; at {tp_name} {tp:g} s at most {BREAKING_STEEPNESS * wavelength_m:.3g} m "
            "is allowed"
        )


@dataclass(frozen=True)
class SeaState:
    """A sea state as HydroDyn's WaveHs (m), WaveTp (s) and WavePkShp (γ, 1 … 7)."""

    significant_wave_height_m: float
    peak_period_s: float
    peak_enhancement: float

    def __post_init__(self) -> None:
        positive("significant_wave_height_m", self.significant_wave_height_m, "m")
        positive("peak_period_s", self.peak_period_s, "s")
        low, high = JONSWAP_GAMMA
        gamma = self.peak_enhancement
        if isinstance(gamma, bool) or not isinstance(gamma, (int, float)) or not low <= gamma <= high:
            raise FowtInputError(
                f"peak_enhancement: {gamma!r} is not allowed; use a number from {low:g} to {high:g} "
                "(1 = Pierson-Moskowitz, 3.3 = mean JONSWAP)"
            )
        check_steepness(self.significant_wave_height_m, self.peak_period_s)

    @property
    def peak_hz(self) -> float:
        return 1.0 / self.peak_period_s

    def describe(self) -> str:
        kind = "Pierson-Moskowitz" if self.peak_enhancement == 1.0 else f"JONSWAP gamma {self.peak_enhancement:g}"
        return f"{kind}, Hs {self.significant_wave_height_m:g} m, Tp {self.peak_period_s:g} s"


#: A sea: the reference wind U_19.5 (m/s) of the authors' spectrum, or a given sea state.
Sea = float | SeaState


def iec_peak_enhancement(significant_wave_height_m: float, peak_period_s: float) -> float:
    """γ of IEC 61400-3-1 (HydroDyn's WavePkShp = DEFAULT) from r = Tp / √Hs (s/√m).

    γ = 5 for r ≤ 3.6, exp(5.75 − 1.15 r) for 3.6 < r < 5, and 1 for r ≥ 5.
    """
    ratio = peak_period_s / math.sqrt(significant_wave_height_m)
    if ratio <= 3.6:
        return 5.0
    if ratio >= 5.0:
        return 1.0
    return math.exp(5.75 - 1.15 * ratio)


def peak_frequency_hz(reference_wind_mps: float, gravity_mps2: float) -> float:
    """Pierson–Moskowitz peak f_pm = 0.14 g / U_19.5 (Hz)."""
    return 0.14 * gravity_mps2 / reference_wind_mps


def pierson_moskowitz(frequencies_hz: np.ndarray, peak_hz: float, gravity_mps2: float) -> np.ndarray:
    """S(f) = α_PM g² (2π)⁻⁴ f⁻⁵ exp[−1.25 (f_pm/f)⁴] in m²/Hz."""
    f = np.asarray(frequencies_hz, dtype=float)
    return ALPHA_PM * gravity_mps2**2 * (2.0 * np.pi) ** -4 * f**-5 * np.exp(-1.25 * (peak_hz / f) ** 4)


def jonswap(frequencies_hz: np.ndarray, peak_hz: float, gravity_mps2: float, gamma: float) -> np.ndarray:
    """JONSWAP: (1 − 0.287 ln γ) S_PM(f) γ^r, r = exp[−(f − f_p)² / (2 σ² f_p²)], σ = 0.07 | 0.09."""
    f = np.asarray(frequencies_hz, dtype=float)
    sigma = np.where(f <= peak_hz, 0.07, 0.09)
    r = np.exp(-((f - peak_hz) ** 2) / (2.0 * sigma**2 * peak_hz**2))
    return (1.0 - 0.287 * np.log(gamma)) * pierson_moskowitz(f, peak_hz, gravity_mps2) * gamma**r


def sea_state_spectrum(frequencies_hz: np.ndarray, sea_state: SeaState) -> np.ndarray:
    """JONSWAP of IEC 61400-3-1 / HydroDyn in m²/Hz, with f_p = 1/Tp:

    S(f) = (1 − 0.287 ln γ) · (5/16) Hs² f_p⁴ f⁻⁵ exp[−1.25 (f_p/f)⁴] · γ^r,
    r = exp[−(f − f_p)² / (2 σ² f_p²)], σ = 0.07 for f ≤ f_p and 0.09 above;
    at γ = 1 the Pierson–Moskowitz spectrum, whose variance is exactly Hs²/16.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    fp, hs, gamma = sea_state.peak_hz, sea_state.significant_wave_height_m, sea_state.peak_enhancement
    sigma = np.where(f <= fp, 0.07, 0.09)
    r = np.exp(-((f - fp) ** 2) / (2.0 * sigma**2 * fp**2))
    pm = 5.0 / 16.0 * hs**2 * fp**4 * f**-5 * np.exp(-1.25 * (fp / f) ** 4)
    return (1.0 - 0.287 * math.log(gamma)) * pm * gamma**r


def spectrum_variance_m2(spectrum, peak_hz: float) -> float:
    """m0 = ∫₀^∞ S(f) df (m²) of a spectrum peaked at ``peak_hz`` with an f⁻⁵ tail.

    Trapezoids of S·f in ln f over 0.2 … 50 f_p (below, exp[−1.25 (f_p/f)⁴] < 1e-300; relative
    error ~1e-7) and the tail ∫ S df from F = 50 f_p onwards as S(F)·F/4 (relative size ~1e-8).
    """
    log_f = np.linspace(math.log(0.2 * peak_hz), math.log(50.0 * peak_hz), 20_001)
    f = np.exp(log_f)
    s = spectrum(f)
    integrand = s * f
    return float(0.5 * np.sum(integrand[1:] + integrand[:-1]) * (log_f[1] - log_f[0]) + s[-1] * f[-1] / 4.0)


@functools.lru_cache(maxsize=64)
def sea_state_variance_m2(sea_state: SeaState) -> float:
    """m0 of a sea state's spectrum (m²), computed once per sea state (every trial shares it)."""
    return spectrum_variance_m2(lambda f: sea_state_spectrum(f, sea_state), sea_state.peak_hz)


def pm_variance_fraction(low_hz: float, high_hz: float, peak_hz: float) -> float:
    """Share of the PM variance between two frequencies: F(f) = exp[−1.25 (f_pm/f)⁴]."""
    cdf = lambda f: np.exp(-1.25 * (peak_hz / f) ** 4)  # noqa: E731
    return float(cdf(high_hz) - cdf(low_hz))


def frequency_band_hz(physics: Physics, peak_hz: float) -> np.ndarray:
    """Component frequencies: the paper's linspace(0.1, 3 f_pm) (Q5) or the corrected band."""
    if physics.truncated_wave_band:
        return np.linspace(0.1, 3.0 * peak_hz, physics.wave_components)
    return np.linspace(
        physics.wave_band_low_fpm * peak_hz, physics.wave_band_high_fpm * peak_hz, physics.wave_components
    )


def component_amplitudes_m(physics: Physics, sea: Sea) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (Hz) and amplitudes a_k = √(2 S(f_k) Δf) (m) of the sea: U_19.5 (m/s) or a sea state.

    A sea state's components span wave_band_low_fpm … wave_band_high_fpm times f_p whatever the
    preset (the paper's truncated band, Q5, belongs to its U_19.5 sea), and must represent at least
    :data:`MIN_VARIANCE_FRACTION` of its variance.
    """
    if isinstance(sea, SeaState):
        return _sea_state_amplitudes_m(physics, sea)
    reference_wind_mps = sea
    if not np.isfinite(reference_wind_mps) or reference_wind_mps <= 0.0:
        raise FowtInputError(
            f"wave reference wind: {reference_wind_mps!r} m/s is not allowed; use a positive number"
        )
    g = physics.wave_gravity_mps2
    peak_hz = peak_frequency_hz(reference_wind_mps, g)
    f = frequency_band_hz(physics, peak_hz)
    if physics.wave_spectrum == "jonswap":
        spectrum = jonswap(f, peak_hz, g, physics.jonswap_gamma)
    else:
        spectrum = pierson_moskowitz(f, peak_hz, g)
    df = f[1] - f[0]
    return f, np.sqrt(2.0 * spectrum * df)


def _sea_state_band_hz(physics: Physics, sea_state: SeaState) -> np.ndarray:
    fp = sea_state.peak_hz
    return np.linspace(physics.wave_band_low_fpm * fp, physics.wave_band_high_fpm * fp, physics.wave_components)


def _sea_state_amplitudes_m(physics: Physics, sea_state: SeaState) -> tuple[np.ndarray, np.ndarray]:
    f = _sea_state_band_hz(physics, sea_state)
    amplitudes = np.sqrt(2.0 * sea_state_spectrum(f, sea_state) * (f[1] - f[0]))
    fraction = _represented(amplitudes, sea_state)
    if fraction < MIN_VARIANCE_FRACTION:
        raise FowtInputError(
            f"sea state ({sea_state.describe()}): {physics.wave_components} components over "
            f"{physics.wave_band_low_fpm:g} … {physics.wave_band_high_fpm:g} f_p represent {100 * fraction:.2f} % of "
            f"its variance; at least {100 * MIN_VARIANCE_FRACTION:g} % is allowed (widen wave_band_low_fpm / "
            "wave_band_high_fpm or add wave_components)"
        )
    return f, amplitudes


def _represented(amplitudes_m: np.ndarray, sea_state: SeaState) -> float:
    return float(0.5 * np.sum(amplitudes_m**2) / sea_state_variance_m2(sea_state))


def represented_variance_fraction(physics: Physics, sea: Sea) -> float:
    """Σ a_k²/2 over the sea spectrum's m0: the share of its variance the components carry."""
    _, amplitudes = component_amplitudes_m(physics, sea)
    if isinstance(sea, SeaState):
        return _represented(amplitudes, sea)
    g = physics.wave_gravity_mps2
    peak_hz = peak_frequency_hz(sea, g)
    if physics.wave_spectrum == "jonswap":
        total = spectrum_variance_m2(lambda f: jonswap(f, peak_hz, g, physics.jonswap_gamma), peak_hz)
    else:
        total = ALPHA_PM * g**2 / ((2.0 * np.pi) ** 4 * 5.0 * peak_hz**4)
    return float(0.5 * np.sum(amplitudes**2) / total)


def sea_attributes(physics: Physics, sea: Sea) -> dict[str, float | str]:
    """A sea's description for a store's attributes: its inputs and the represented variance share."""
    if isinstance(sea, SeaState):
        described: dict[str, float | str] = {
            "wave_sea_state": "Hs/Tp/gamma",
            "wave_spectrum": "pierson-moskowitz" if sea.peak_enhancement == 1.0 else "jonswap",
            "significant_wave_height_m": float(sea.significant_wave_height_m),
            "peak_period_s": float(sea.peak_period_s),
            "peak_enhancement": float(sea.peak_enhancement),
        }
    else:
        described = {"wave_sea_state": "U19.5", "wave_spectrum": physics.wave_spectrum,
                     "wave_reference_wind_mps": float(sea)}
    described["wave_variance_fraction"] = represented_variance_fraction(physics, sea)
    return described


def legacy_phases_rad(seed: int, n_components: int) -> np.ndarray:
    """The authors' phases (Q14): ``np.random.seed(seed); 2π·rand(N)``, global state untouched."""
    if not 0 <= int(seed) < 2**32:
        raise FowtInputError(f"wave seed: {seed!r} is not allowed with numpy-legacy phases; use 0 .. 2**32-1")
    return 2.0 * np.pi * np.random.RandomState(int(seed)).random_sample(n_components)


def stream_phases_rad(rng: np.random.Generator, n_components: int) -> np.ndarray:
    """Phases φ_k ~ U[0, 2π) from a trial's own wave stream."""
    return 2.0 * np.pi * rng.random(n_components)


def describe_sea(physics: Physics, sea: Sea) -> str:
    """One line: the sea, its components and band, and the share of its variance they represent."""
    f, _ = component_amplitudes_m(physics, sea)
    kind = sea.describe() if isinstance(sea, SeaState) else f"{physics.wave_spectrum} of U19.5 {sea:g} m/s"
    fraction = represented_variance_fraction(physics, sea)
    return (f"sea: {kind}; {f.size} components over {f[0]:.4f} … {f[-1]:.4f} Hz represent "
            f"{100 * fraction:.2f} % of its variance")


def make_wave_field(physics: Physics, sea: Sea, phases_rad: np.ndarray) -> WaveField:
    """The sea (U_19.5 in m/s, or a :class:`SeaState`) of ``physics`` with the given component phases."""
    f, a = component_amplitudes_m(physics, sea)
    phases = np.asarray(phases_rad, dtype=float)
    if phases.shape != f.shape:
        raise FowtInputError(f"wave phases: shape {phases.shape} does not match {f.size} components")
    return WaveField(f, a, phases, physics.wave_gravity_mps2, physics.wave_direction)


def still_water(physics: Physics) -> WaveField:
    """A sea with every amplitude zero (elevation and kinematics vanish)."""
    f, a = component_amplitudes_m(physics, 20.0)
    return WaveField(f, np.zeros_like(a), np.zeros_like(a), physics.wave_gravity_mps2, physics.wave_direction)
