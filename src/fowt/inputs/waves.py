"""Irregular linear waves: Pierson–Moskowitz / JONSWAP spectra and component phases.

A sea state is a sum of N components on a uniform frequency grid (MODEL.md §7):

    η_w(x, t) = Σ a_k sin θ_k,    θ_k = ω_k t − d·k_k x + φ_k,

with a_k = √(2 S(f_k) Δf) (m), ω_k = 2π f_k (rad/s), k_k = ω_k²/g (rad/m, deep water) and
d = +1 for waves travelling toward +x. The functions here are the plain NumPy forms (direct
sums, :mod:`fowt.model.sea`); the integration kernels use an exact recurrence over the same arrays.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fowt.errors import FowtInputError
from fowt.model.physics import Physics
from fowt.model.sea import WaveField

ALPHA_PM = 0.0081
PhaseMethod = Literal["seedsequence", "numpy-legacy"]
PHASE_METHODS: tuple[str, ...] = ("seedsequence", "numpy-legacy")
#: Phases from each trial's own wave stream; "numpy-legacy" is the authors' np.random.seed draw (Q14).
DEFAULT_PHASE_METHOD = "seedsequence"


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


def component_amplitudes_m(physics: Physics, reference_wind_mps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (Hz) and amplitudes a_k = √(2 S(f_k) Δf) (m) of the sea state."""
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


def legacy_phases_rad(seed: int, n_components: int) -> np.ndarray:
    """The authors' phases (Q14): ``np.random.seed(seed); 2π·rand(N)``, global state untouched."""
    if not 0 <= int(seed) < 2**32:
        raise FowtInputError(f"wave seed: {seed!r} is not allowed with numpy-legacy phases; use 0 .. 2**32-1")
    return 2.0 * np.pi * np.random.RandomState(int(seed)).random_sample(n_components)


def stream_phases_rad(rng: np.random.Generator, n_components: int) -> np.ndarray:
    """Phases φ_k ~ U[0, 2π) from a trial's own wave stream."""
    return 2.0 * np.pi * rng.random(n_components)


def make_wave_field(physics: Physics, reference_wind_mps: float, phases_rad: np.ndarray) -> WaveField:
    """The sea state of ``physics`` with the given component phases."""
    f, a = component_amplitudes_m(physics, reference_wind_mps)
    phases = np.asarray(phases_rad, dtype=float)
    if phases.shape != f.shape:
        raise FowtInputError(f"wave phases: shape {phases.shape} does not match {f.size} components")
    return WaveField(f, a, phases, physics.wave_gravity_mps2, physics.wave_direction)


def still_water(physics: Physics) -> WaveField:
    """A sea with every amplitude zero (elevation and kinematics vanish)."""
    f, a = component_amplitudes_m(physics, 20.0)
    return WaveField(f, np.zeros_like(a), np.zeros_like(a), physics.wave_gravity_mps2, physics.wave_direction)
