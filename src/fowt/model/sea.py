"""One realisation of the sea as the model sees it: wave components, elevation and kinematics.

A sea state is a sum of N components (MODEL.md §7):

    η_w(x, t) = Σ a_k sin θ_k,    θ_k = ω_k t − d·k_k x + φ_k,

with amplitudes a_k (m), ω_k = 2π f_k (rad/s), k_k = ω_k²/g (rad/m, deep water) and d = +1 for
waves travelling toward +x. These are the plain NumPy forms (direct sums); the kernel uses an
exact recurrence over the same arrays. The spectra and phases that make a field are
:mod:`fowt.inputs.waves`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WaveField:
    """One realisation of the sea: the component arrays and the propagation direction."""

    frequencies_hz: np.ndarray
    amplitudes_m: np.ndarray
    phases_rad: np.ndarray
    gravity_mps2: float
    direction: float = 1.0

    @property
    def omegas_radps(self) -> np.ndarray:
        return 2.0 * np.pi * self.frequencies_hz

    @property
    def wavenumbers_radpm(self) -> np.ndarray:
        return self.omegas_radps**2 / self.gravity_mps2

    @property
    def significant_height_m(self) -> float:
        """Hs = 4 √m0 with m0 = Σ a_k²/2."""
        return float(4.0 * np.sqrt(0.5 * np.sum(self.amplitudes_m**2)))


def phase_angles(field: WaveField, x_m: float, t_s: np.ndarray | float) -> np.ndarray:
    """θ_k = ω_k t − d k_k x + φ_k (rad), shape (..., N)."""
    t = np.asarray(t_s, dtype=float)[..., None]
    return field.omegas_radps * t - field.direction * field.wavenumbers_radpm * x_m + field.phases_rad


def elevation_m(field: WaveField, x_m: float, t_s: np.ndarray | float) -> np.ndarray:
    """Surface elevation η_w(x, t) = Σ a_k sin θ_k (m, upward positive) by direct summation."""
    return np.sin(phase_angles(field, x_m, t_s)) @ field.amplitudes_m


def kinematics(field: WaveField, x_m: float, z_m: float, t_s: float) -> tuple[float, float, float, float]:
    """Deep-water particle kinematics at depth z ≤ 0 (direct sums, MODEL.md §7).

    Returns (v_x, v_y, a_x, a_y): horizontal velocity along the propagation direction and upward
    velocity (m/s), and the matching accelerations (m/s²):
    v_x = Σ ω a e^{kz} sin θ, v_y = Σ ω a e^{kz} cos θ, a_x = Σ ω² a e^{kz} cos θ,
    a_y = −Σ ω² a e^{kz} sin θ.
    """
    theta = phase_angles(field, x_m, t_s)
    scaled = field.omegas_radps * field.amplitudes_m * np.exp(field.wavenumbers_radpm * z_m)
    sin_t, cos_t = np.sin(theta), np.cos(theta)
    return (
        float(scaled @ sin_t),
        float(scaled @ cos_t),
        float((field.omegas_radps * scaled) @ cos_t),
        float(-(field.omegas_radps * scaled) @ sin_t),
    )
