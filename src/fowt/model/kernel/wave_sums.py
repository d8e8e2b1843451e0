"""Numba wave sums over lanes: exact recurrences for the 400-component elevation and kinematics.

* the phase θ_j = ω_j t − d k_j ζ + φ_j is quadratic in the component index j on a uniform
  frequency grid, so the phasor P_j = exp(i(θ_j − φ_j)) follows P_{j+1} = P_j R_j,
  R_{j+1} = R_j + R_j g with g = exp(2iA) − 1 computed without cancellation;
* the three-point mean elevation over the floater is one weighted sum,
  ē = Σ a_j (1 + 2 cos k_j r_g)/3 · sin θ_j;
* the depth factor exp(k_j z) is the exponential of a quadratic in j, advanced by the same kind
  of recurrence.

The direct sums are :func:`fowt.model.sea.elevation_m` and :func:`fowt.model.sea.kinematics`.
"""

from __future__ import annotations

import math

import numpy as np

from fowt.model.kernel.jit import inline
from fowt.model.kernel.lanes import KINEMATICS_BLOCK, LANES, PRODUCT_BLOCK, stack_6, stack_7, stack_8
from fowt.model.kernel.layout import P_DEPTH_QUIRK, P_WAVE_DF, P_WAVE_DIRECTION, P_WAVE_F0, P_WAVE_KAPPA
from fowt.model.kernel.trig import sin_cos

_PI = math.pi


@inline
def _expm1_small(y: float) -> float:
    """exp(y) − 1; the series to y⁸ is exact to rounding for |y| < 1e-2."""
    if abs(y) >= 1e-2:
        return math.expm1(y)
    term = 1.0
    for n in range(8, 1, -1):
        term = 1.0 + y / n * term
    return y * term


@inline
def _phasor_start(prm: np.ndarray, t: float, x: float, direction: float) -> tuple[float, float, float, float, float, float]:
    """P_0, R_0 and g = e^{2iA} − 1 of the recurrence for θ_j − φ_j = C + B j + A j² at (x, t).

    A = −d κ Δf² x, B = 2π Δf t − 2 d κ f0 Δf x, C = 2π f0 t − d κ f0² x, with κ = (2π)²/g;
    Re g = −2 sin² A avoids the cancellation of cos 2A − 1, and Im g = sin 2A = 2 sin A cos A.
    """
    f0, df, kappa = prm[P_WAVE_F0], prm[P_WAVE_DF], prm[P_WAVE_KAPPA]
    a = -direction * kappa * df * df * x
    b = 2.0 * _PI * df * t - 2.0 * direction * kappa * f0 * df * x
    cc = 2.0 * _PI * f0 * t - direction * kappa * f0 * f0 * x
    sin_c, cos_c = sin_cos(cc)
    sin_ab, cos_ab = sin_cos(a + b)
    sin_a, cos_a = sin_cos(a)
    return cos_c, sin_c, cos_ab, sin_ab, -2.0 * sin_a * sin_a, 2.0 * sin_a * cos_a


@inline
def wave_products(
    prm: np.ndarray, t: float, x_lane: np.ndarray, k_re: np.ndarray, k_im: np.ndarray,
    weights: np.ndarray, y_re: np.ndarray, y_im: np.ndarray, elevation: np.ndarray,
) -> None:
    """Y_j = K_j P_j for every lane (stored in ``y_re``/``y_im``) and ``elevation`` = Σ w_j Im Y_j.

    K_j = ω_j a_j e^{iφ_j} per lane, so Im Y_j = ω_j a_j sin θ_j; ``weights`` = (1 + 2 cos k_j r_g)/(3 ω_j)
    gives the three-point mean elevation, 1/ω_j the point elevation.
    """
    direction = prm[P_WAVE_DIRECTION]
    state = stack_7()
    for lane in range(LANES):
        state[0, lane], state[1, lane], state[2, lane], state[3, lane], state[4, lane], state[5, lane] = (
            _phasor_start(prm, t, x_lane[lane], direction)
        )
        state[6, lane] = 0.0
    for first in range(0, LANES, PRODUCT_BLOCK):
        for j in range(weights.size):
            w = weights[j]
            for lane in range(first, first + PRODUCT_BLOCK):
                kr = k_re[j, lane]
                ki = k_im[j, lane]
                pr = state[0, lane]
                pi = state[1, lane]
                yi = kr * pi + ki * pr
                y_re[j, lane] = kr * pr - ki * pi
                y_im[j, lane] = yi
                state[6, lane] += w * yi
                rr = state[2, lane]
                ri = state[3, lane]
                state[0, lane] = pr * rr - pi * ri
                state[1, lane] = pr * ri + pi * rr
                gr = state[4, lane]
                gi = state[5, lane]
                state[2, lane] = rr + (rr * gr - ri * gi)
                state[3, lane] = ri + (rr * gi + ri * gr)
    for lane in range(LANES):
        elevation[lane] = state[6, lane]


@inline
def _depth_start(prm: np.ndarray, z: float) -> tuple[float, float, float]:
    """D_0, S_0 and T − 1 of exp(k_j z) = exp(κ z (f0 + jΔf)²): D_{j+1} = D_j S_j, S_{j+1} = S_j T."""
    f0, df, kappa = prm[P_WAVE_F0], prm[P_WAVE_DF], prm[P_WAVE_KAPPA]
    return (
        math.exp(kappa * z * f0 * f0),
        1.0 + _expm1_small(kappa * z * (2.0 * f0 * df + df * df)),
        _expm1_small(2.0 * kappa * z * df * df),
    )


@inline
def _depth_start_cubed(d: float, s: float, t_minus_1: float) -> tuple[float, float, float]:
    """The recurrence start at depth 3z from the one at z: exp(3 k z) = exp(k z)³."""
    return d * d * d, s * s * s, t_minus_1 * (3.0 + t_minus_1 * (3.0 + t_minus_1))


@inline
def wave_kinematics(
    prm: np.ndarray, z0: np.ndarray, z1: np.ndarray, omegas: np.ndarray,
    y_re: np.ndarray, y_im: np.ndarray, kin: np.ndarray,
) -> None:
    """Kinematics at depths z0, z1 (per lane) from the stored Y_j (MODEL.md §7).

    In the paper's geometry (Q11 on) z0 = 3 z1, so the deeper strip's depth factor is the cube of
    the shallower one's and only one exponential is needed per lane; z0 is then not read.

    kin[0..3] = (v_x, v_y, a_x, a_y) at z0, kin[4..7] at z1:
    v_x = Σ e^{k z} Im Y, v_y = Σ e^{k z} Re Y, a_x = Σ ω e^{k z} Re Y, a_y = −Σ ω e^{k z} Im Y.
    """
    depth = stack_6()
    acc = stack_8()
    cubed = prm[P_DEPTH_QUIRK] != 0.0
    for lane in range(LANES):
        depth[3, lane], depth[4, lane], depth[5, lane] = _depth_start(prm, z1[lane])
        if cubed:
            depth[0, lane], depth[1, lane], depth[2, lane] = _depth_start_cubed(
                depth[3, lane], depth[4, lane], depth[5, lane]
            )
        else:
            depth[0, lane], depth[1, lane], depth[2, lane] = _depth_start(prm, z0[lane])
        for q in range(8):
            acc[q, lane] = 0.0
    for first in range(0, LANES, KINEMATICS_BLOCK):
        for j in range(omegas.size):
            om = omegas[j]
            for lane in range(first, first + KINEMATICS_BLOCK):
                yr = y_re[j, lane]
                yi = y_im[j, lane]
                e0 = depth[0, lane]
                e1 = depth[3, lane]
                acc[0, lane] += e0 * yi
                acc[1, lane] += e0 * yr
                acc[2, lane] += om * (e0 * yr)
                acc[3, lane] -= om * (e0 * yi)
                acc[4, lane] += e1 * yi
                acc[5, lane] += e1 * yr
                acc[6, lane] += om * (e1 * yr)
                acc[7, lane] -= om * (e1 * yi)
                s0 = depth[1, lane]
                s1 = depth[4, lane]
                depth[0, lane] = e0 * s0
                depth[1, lane] = s0 + s0 * depth[2, lane]
                depth[3, lane] = e1 * s1
                depth[4, lane] = s1 + s1 * depth[5, lane]
    for q in range(8):
        for lane in range(LANES):
            kin[q, lane] = acc[q, lane]
