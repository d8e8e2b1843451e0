"""Numba kernels: the Betti model's right-hand side, RK4 and the blade-pitch controllers.

Trajectories advance in groups of ``LANES`` that share the time grid; every per-trajectory
quantity is an array over the group's lanes, so the 400-term wave sums, which dominate the cost,
run as SIMD loops across trajectories. The sums are exact algebra (no approximation):

* the phase θ_j = ω_j t − d k_j ζ + φ_j is quadratic in the component index j on a uniform
  frequency grid, so the phasor P_j = exp(i(θ_j − φ_j)) follows P_{j+1} = P_j R_j,
  R_{j+1} = R_j + R_j g with g = exp(2iA) − 1 computed without cancellation;
* the three-point mean elevation over the floater is one weighted sum,
  ē = Σ a_j (1 + 2 cos k_j r_g)/3 · sin θ_j;
* the depth factor exp(k_j z) is the exponential of a quadratic in j, advanced by the same kind
  of recurrence.

A lane's arithmetic never depends on the other lanes, so a trajectory's result is bitwise the
same whatever the batch size, its position in the batch or the thread count.
"""

from __future__ import annotations

import math
import os

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

from . import constants as c

LANES = 16
MAX_COMPONENTS = 1024


def _configure_numba() -> None:
    """Let LLVM vectorize the unrolled lane loops (SLP) and use 512-bit registers where the CPU has them.

    Both must be set before numba builds its code generator; the user's environment variables win.
    """
    if "NUMBA_SLP_VECTORIZE" not in os.environ:
        numba.config.SLP_VECTORIZE = 1
    if "NUMBA_CPU_FEATURES" not in os.environ:
        features = llvm.get_host_cpu_features().flatten()
        if "+avx512f" in features.split(","):
            numba.config.CPU_FEATURES = features + ",-prefer-256-bit"


_configure_numba()

# Parameter vector layout (float64), built by fowt.integrate.kernel_parameters.
P_DRAG_FACTOR = 0  # 2 (Q1) or 1
P_PARALLEL_SIGN = 1  # +1 (Q2) or -1
P_BUOYANCY_QUIRK = 2  # 1 (Q3) or 0
P_WAVE_DIRECTION = 3  # +1 toward +zeta (Q4a) or -1
P_VERTICAL_SIGN = 4  # +1 (Q4b: upward kinematics used as is) or -1
P_NEAREST = 5  # 1 nearest-neighbour lookup (Q7) or 0 bilinear
P_INCREMENTAL_PID = 6  # 1 (Q6) or 0
P_TENSION_QUIRK = 7  # 1 (Q8) or 0
P_DEPTH_QUIRK = 8  # 1 (Q11) or 0
P_SIGNED_POWERS = 9  # 1 (Q12) or 0
P_AXIAL_INERTIA = 10  # 0 (Q13) or 1
P_GENERATOR_TORQUE = 11  # N m
P_FIXED_PITCH = 13  # rad, NaN when the controller is on
P_INITIAL_PITCH = 14  # rad
P_WAVE_F0 = 15  # Hz, first component
P_WAVE_DF = 16  # Hz, component spacing
P_WAVE_KAPPA = 17  # (2π)²/g (rad/m per Hz²)
P_OUTPUT_X = 18  # m, Betti-frame position of the output elevation
N_PARAMS = 19

# Recorded channels, out[channel, trajectory, sample]
CH_STATE = 0  # 7 channels: the Betti-frame state
CH_BLADE_PITCH = 7
CH_WIND = 8
CH_TENSION = 9
CH_OMEGA_DOT = 10
CH_ELEVATION = 11
N_CHANNELS = 12

_KP_BASE = (
    c.CONTROLLER_AP * 2.0 * c.DRIVETRAIN_INERTIA_KGM2 * c.RATED_ROTOR_SPEED_RADPS * c.CONTROLLER_DAMPING
    * c.CONTROLLER_NATURAL_FREQ_RADPS / (c.GEARBOX_RATIO * c.POWER_PITCH_SENSITIVITY_WPRAD)
)
_KI_BASE = (
    c.CONTROLLER_AI * c.DRIVETRAIN_INERTIA_KGM2 * c.RATED_ROTOR_SPEED_RADPS * c.CONTROLLER_NATURAL_FREQ_RADPS**2
    / (c.GEARBOX_RATIO * c.POWER_PITCH_SENSITIVITY_WPRAD)
)
_PI = math.pi
_BUOY_AREA = math.pi * c.FLOATER_RADIUS_M**2
_TOWER_AREA = math.pi * c.TOWER_BASE_RADIUS_M**2
_DRAG_PER = 0.5 * c.DRAG_PERPENDICULAR * c.RHO_WATER_KGPM3 * 2.0 * c.FLOATER_RADIUS_M
_DRAG_PAR = 0.5 * c.DRAG_PARALLEL * c.RHO_WATER_KGPM3 * math.pi * 2.0 * c.FLOATER_RADIUS_M
_DRAG_BOTTOM = 0.5 * c.DRAG_BOTTOM * c.RHO_WATER_KGPM3 * math.pi * c.FLOATER_RADIUS_M**2
_ROTOR_Q = 0.5 * c.RHO_AIR_KGPM3 * c.ROTOR_AREA_M2
_NACELLE_Q = 0.5 * c.RHO_AIR_KGPM3 * c.NACELLE_DRAG_COEFF * c.NACELLE_AREA_M2
_TOWER_Q = 0.5 * c.RHO_AIR_KGPM3 * c.TOWER_DRAG_COEFF * c.TOWER_DRAG_AREA_M2
_TENDON_WEIGHT = c.TENDON_NET_WEIGHT_NPM * c.TENDON_LENGTH_M
_RHO_G = c.RHO_WATER_KGPM3 * c.GRAVITY_MPS2


def _stack_allocator(rows: int):
    """An inlined function returning a (rows, LANES) float64 work array on the caller's stack.

    LLVM knows a stack array aliases nothing, which is what lets the lane loops vectorize.
    """
    size = rows * LANES

    @intrinsic
    def pointer(typingctx):
        def codegen(context, builder, signature, args):
            return cgutils.alloca_once(
                builder, context.get_value_type(types.float64), size=context.get_constant(types.intp, size)
            )

        return types.CPointer(types.float64)(), codegen

    @njit(error_model="numpy", inline="always")
    def allocate() -> np.ndarray:
        return numba.carray(pointer(), (rows, LANES))

    return allocate


_stack_6 = _stack_allocator(6)
_stack_7 = _stack_allocator(7)
_stack_8 = _stack_allocator(8)
_stack_9 = _stack_allocator(9)
_stack_12 = _stack_allocator(12)
_stack_components = _stack_allocator(MAX_COMPONENTS)


@njit(cache=True, error_model="numpy", inline="always")
def _grid_index(grid: np.ndarray, value: float) -> int:
    """bisect_left(grid, value) on an ascending grid, started from the uniform-grid guess."""
    n = grid.size
    step = (grid[n - 1] - grid[0]) / (n - 1)
    guess = (value - grid[0]) / step
    if not guess > 0.0:
        idx = 0
    elif guess >= n:
        idx = n
    else:
        idx = int(guess)
    while idx > 0 and grid[idx - 1] >= value:
        idx -= 1
    while idx < n and grid[idx] < value:
        idx += 1
    return idx


@njit(cache=True, error_model="numpy", inline="always")
def _nearest(grid: np.ndarray, value: float) -> int:
    """The authors' nearest-neighbour index: ties go to the upper node, outside values clamp."""
    idx = _grid_index(grid, value)
    if idx > 0 and (idx == grid.size or abs(value - grid[idx - 1]) < abs(value - grid[idx])):
        idx -= 1
    return idx


@njit(cache=True, error_model="numpy", inline="always")
def _bracket(grid: np.ndarray, value: float) -> tuple[int, float]:
    """Lower node and weight in [0, 1] of the clamped linear interpolation on ``grid``."""
    idx = min(max(_grid_index(grid, value) - 1, 0), grid.size - 2)
    weight = (value - grid[idx]) / (grid[idx + 1] - grid[idx])
    return idx, min(max(weight, 0.0), 1.0)


@njit(cache=True, error_model="numpy")
def rotor_coefficients(
    tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray, ct: np.ndarray,
    tsr: float, pitch_deg: float, nearest: bool,
) -> tuple[float, float]:
    """(C_p, C_t) at (λ, β): nearest node (Q7) or bilinear, both clamped to the table."""
    if nearest:
        i = _nearest(tsr_grid, tsr)
        j = _nearest(pitch_grid_deg, pitch_deg)
        return cp[i, j], ct[i, j]
    i, u = _bracket(tsr_grid, tsr)
    j, v = _bracket(pitch_grid_deg, pitch_deg)
    w00, w01, w10, w11 = (1 - u) * (1 - v), (1 - u) * v, u * (1 - v), u * v
    cp_value = w00 * cp[i, j] + w01 * cp[i, j + 1] + w10 * cp[i + 1, j] + w11 * cp[i + 1, j + 1]
    ct_value = w00 * ct[i, j] + w01 * ct[i, j + 1] + w10 * ct[i + 1, j] + w11 * ct[i + 1, j + 1]
    return cp_value, ct_value


@njit(cache=True, error_model="numpy", inline="always")
def _sin_small(a: float) -> float:
    """sin a; the series to a⁷ is exact to rounding for |a| < 1e-3, where a call would be wasted."""
    if abs(a) >= 1e-3:
        return math.sin(a)
    a2 = a * a
    return a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0)))


@njit(cache=True, error_model="numpy", inline="always")
def _expm1_small(y: float) -> float:
    """exp(y) − 1; the series to y⁸ is exact to rounding for |y| < 1e-2."""
    if abs(y) >= 1e-2:
        return math.expm1(y)
    term = 1.0
    for n in range(8, 1, -1):
        term = 1.0 + y / n * term
    return y * term


@njit(cache=True, error_model="numpy", inline="always")
def _phasor_start(prm: np.ndarray, t: float, x: float, direction: float) -> tuple[float, float, float, float, float, float]:
    """P_0, R_0 and g = e^{2iA} − 1 of the recurrence for θ_j − φ_j = C + B j + A j² at (x, t).

    A = −d κ Δf² x, B = 2π Δf t − 2 d κ f0 Δf x, C = 2π f0 t − d κ f0² x, with κ = (2π)²/g;
    Re g = −2 sin² A avoids the cancellation of cos 2A − 1.
    """
    f0, df, kappa = prm[P_WAVE_F0], prm[P_WAVE_DF], prm[P_WAVE_KAPPA]
    a = -direction * kappa * df * df * x
    b = 2.0 * _PI * df * t - 2.0 * direction * kappa * f0 * df * x
    cc = 2.0 * _PI * f0 * t - direction * kappa * f0 * f0 * x
    sin_a = _sin_small(a)
    return math.cos(cc), math.sin(cc), math.cos(a + b), math.sin(a + b), -2.0 * sin_a * sin_a, _sin_small(2.0 * a)


@njit(cache=True, error_model="numpy", inline="always")
def wave_products(
    prm: np.ndarray, t: float, x_lane: np.ndarray, k_re: np.ndarray, k_im: np.ndarray,
    weights: np.ndarray, y_re: np.ndarray, y_im: np.ndarray, elevation: np.ndarray,
) -> None:
    """Y_j = K_j P_j for every lane (stored in ``y_re``/``y_im``) and ``elevation`` = Σ w_j Im Y_j.

    K_j = ω_j a_j e^{iφ_j} per lane, so Im Y_j = ω_j a_j sin θ_j; ``weights`` = (1 + 2 cos k_j r_g)/(3 ω_j)
    gives the three-point mean elevation, 1/ω_j the point elevation.
    """
    direction = prm[P_WAVE_DIRECTION]
    state = _stack_7()
    for lane in range(LANES):
        state[0, lane], state[1, lane], state[2, lane], state[3, lane], state[4, lane], state[5, lane] = (
            _phasor_start(prm, t, x_lane[lane], direction)
        )
        state[6, lane] = 0.0
    for j in range(weights.size):
        w = weights[j]
        for lane in range(LANES):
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


@njit(cache=True, error_model="numpy", inline="always")
def _depth_start(prm: np.ndarray, z: float) -> tuple[float, float, float]:
    """D_0, S_0 and T − 1 of exp(k_j z) = exp(κ z (f0 + jΔf)²): D_{j+1} = D_j S_j, S_{j+1} = S_j T."""
    f0, df, kappa = prm[P_WAVE_F0], prm[P_WAVE_DF], prm[P_WAVE_KAPPA]
    return (
        math.exp(kappa * z * f0 * f0),
        1.0 + _expm1_small(kappa * z * (2.0 * f0 * df + df * df)),
        _expm1_small(2.0 * kappa * z * df * df),
    )


@njit(cache=True, error_model="numpy", inline="always")
def _depth_start_cubed(d: float, s: float, t_minus_1: float) -> tuple[float, float, float]:
    """The recurrence start at depth 3z from the one at z: exp(3 k z) = exp(k z)³."""
    return d * d * d, s * s * s, t_minus_1 * (3.0 + t_minus_1 * (3.0 + t_minus_1))


@njit(cache=True, error_model="numpy", inline="always")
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
    depth = _stack_6()
    acc = _stack_8()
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
    for j in range(omegas.size):
        om = omegas[j]
        for lane in range(LANES):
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


@njit(cache=True, error_model="numpy", inline="always")
def rhs_lanes(
    prm: np.ndarray, x: np.ndarray, t: float, wind: np.ndarray, beta: np.ndarray,
    tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray, ct: np.ndarray,
    waves_on: bool, k_re: np.ndarray, k_im: np.ndarray, mean_weights: np.ndarray, omegas: np.ndarray,
    y_re: np.ndarray, y_im: np.ndarray, scratch: np.ndarray, dxdt: np.ndarray, tension: np.ndarray,
) -> None:
    """dx/dt of the 7-state Betti model for every lane (MODEL.md §3–§4), Betti frame.

    ``scratch`` is (12, LANES) work space; ``tension`` receives the tension output (Q8 switch).
    """
    elevation = scratch[0]
    z0 = scratch[1]
    z1 = scratch[2]
    kin = scratch[3:11]
    h_sub_lane = scratch[11]
    if waves_on:
        wave_products(prm, t, x[0], k_re, k_im, mean_weights, y_re, y_im, elevation)
    else:
        for lane in range(LANES):
            elevation[lane] = 0.0
    depth_quirk = prm[P_DEPTH_QUIRK] != 0.0
    for lane in range(LANES):
        submerged = elevation[lane] + x[2, lane] + c.BS_TO_BOTTOM_M
        h_sub = min(submerged, c.FLOATER_HEIGHT_M)
        if depth_quirk:
            z1[lane] = -0.25 * h_sub
            z0[lane] = 3.0 * z1[lane]
        else:
            h_sub = max(h_sub, 0.0)
            bottom_depth = x[2, lane] + c.BS_TO_BOTTOM_M
            z0[lane] = min(0.25 * h_sub - bottom_depth, 0.0)
            z1[lane] = min(0.75 * h_sub - bottom_depth, 0.0)
        h_sub_lane[lane] = h_sub
    if waves_on:
        wave_kinematics(prm, z0, z1, omegas, y_re, y_im, kin)
    else:
        for q in range(8):
            for lane in range(LANES):
                kin[q, lane] = 0.0
    for lane in range(LANES):
        _rhs_point(prm, x[:, lane], wind[lane], beta[lane], elevation[lane], h_sub_lane[lane], kin[:, lane],
                   tsr_grid, pitch_grid_deg, cp, ct, dxdt[:, lane], tension, lane)

@njit(cache=True, error_model="numpy", inline="always")
def _arctan_sin_cos(p: float, q: float, length: float) -> tuple[float, float]:
    """sin and cos of θ = arctan(p/q) (plain arctan, as the authors wrote it) with length = √(p² + q²)."""
    if q < 0.0:
        return -p / length, -q / length
    return p / length, q / length


@njit(cache=True, error_model="numpy", inline="always")
def _rhs_point(
    prm: np.ndarray, x: np.ndarray, wind_mps: float, beta_rad: float, mean_elevation_m: float, h_sub: float,
    kin: np.ndarray, tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray, ct: np.ndarray,
    dxdt: np.ndarray, tension: np.ndarray, lane: int,
) -> None:
    """Forces and the 3×3 mass solve for one trajectory, given the wave sums."""
    zeta, v_zeta, eta, v_eta, alpha, omega, rotor = x[0], x[1], x[2], x[3], x[4], x[5], x[6]
    s = math.sin(alpha)
    co = math.cos(alpha)

    # Buoyancy (§3.2), with the tower part above the floater top.
    submerged = mean_elevation_m + eta + c.BS_TO_BOTTOM_M
    volume = _BUOY_AREA * h_sub + _TOWER_AREA * max(submerged - c.FLOATER_HEIGHT_M, 0.0)
    if prm[P_BUOYANCY_QUIRK] != 0.0:
        lever = eta - h_sub / 2.0
    else:
        lever = h_sub / 2.0 - c.BS_TO_BOTTOM_M
    qb_eta = -_RHO_G * volume
    qb_alpha = -_RHO_G * volume * lever * s

    # Tendons: three lumped rods, tension only; sin/cos of the arctan angles from the rod vector.
    depth = c.WATER_DEPTH_M - eta
    q1 = depth - c.HOOK_ARM_M * s - c.BS_TO_HOOKS_M * co
    p1 = c.HOOK_ARM_M - zeta - c.HOOK_ARM_M * co + c.BS_TO_HOOKS_M * s
    q2 = depth + c.HOOK_ARM_M * s - c.BS_TO_HOOKS_M * co
    p2 = c.HOOK_ARM_M + zeta - c.HOOK_ARM_M * co - c.BS_TO_HOOKS_M * s
    q3 = depth - c.BS_TO_HOOKS_M * co
    p3 = zeta - c.BS_TO_HOOKS_M * s
    l1 = math.sqrt(q1 * q1 + p1 * p1)
    l2 = math.sqrt(q2 * q2 + p2 * p2)
    l3 = math.sqrt(q3 * q3 + p3 * p3)
    f1 = max(0.0, c.STIFFNESS_LATERAL_NPM * (l1 - c.TENDON_LENGTH_M))
    f2 = max(0.0, c.STIFFNESS_LATERAL_NPM * (l2 - c.TENDON_LENGTH_M))
    f3 = max(0.0, c.STIFFNESS_CENTRAL_NPM * (l3 - c.TENDON_LENGTH_M))
    sin1, cos1 = _arctan_sin_cos(p1, q1, l1)
    sin2, cos2 = _arctan_sin_cos(p2, q2, l2)
    sin3, cos3 = _arctan_sin_cos(p3, q3, l3)
    qt_zeta = f1 * sin1 - f2 * sin2 - f3 * sin3
    qt_eta = f1 * cos1 + f2 * cos2 + f3 * cos3 + 4.0 * _TENDON_WEIGHT
    qt_alpha = (
        f1 * (c.HOOK_ARM_M * (cos1 * co - sin1 * s) - c.BS_TO_HOOKS_M * (sin1 * co + cos1 * s))
        - f2 * (c.HOOK_ARM_M * (cos2 * co + sin2 * s) - c.BS_TO_HOOKS_M * (sin2 * co - cos2 * s))
        + f3 * c.BS_TO_HOOKS_M * (sin3 * co - cos3 * s)
        + _TENDON_WEIGHT * (c.HOOK_ARM_M * co - c.BS_TO_HOOKS_M * s)
        - _TENDON_WEIGHT * (c.HOOK_ARM_M * co + c.BS_TO_HOOKS_M * s)
        - 2.0 * _TENDON_WEIGHT * c.BS_TO_HOOKS_M * s
    )
    if prm[P_TENSION_QUIRK] != 0.0:
        tension[lane] = -math.sqrt(qt_zeta * qt_zeta + qt_eta * qt_eta) / 8.0
    else:
        tension[lane] = (f1 + f2 + f3) / c.N_TENDONS

    # Wind on rotor, nacelle and tower (§3.2, §4).
    signed = prm[P_SIGNED_POWERS] != 0.0
    v_in = wind_mps + v_zeta + c.ROTOR_ARM_M * omega * co
    v_nacelle = wind_mps + v_zeta + c.NACELLE_ARM_M * omega * co
    v_tower = wind_mps + v_zeta + c.TOWER_AERO_ARM_M * omega * co
    if signed:
        tsr = rotor * c.ROTOR_RADIUS_M / v_in
        sq_in, sq_nacelle, sq_tower = v_in * v_in, v_nacelle * v_nacelle, v_tower * v_tower
        rotor_for_torque = rotor
    else:
        tsr = rotor * c.ROTOR_RADIUS_M / max(v_in, 0.1)
        sq_in, sq_nacelle, sq_tower = abs(v_in) * v_in, abs(v_nacelle) * v_nacelle, abs(v_tower) * v_tower
        rotor_for_torque = max(rotor, 0.01)
    cp_value, ct_value = rotor_coefficients(
        tsr_grid, pitch_grid_deg, cp, ct, tsr, beta_rad * 180.0 / _PI, prm[P_NEAREST] != 0.0
    )
    thrust = _ROTOR_Q * ct_value * sq_in
    f_nacelle = _NACELLE_Q * co * sq_nacelle
    f_tower = _TOWER_Q * co * sq_tower
    qwi_zeta = -(thrust + f_nacelle + f_tower)
    qwi_alpha = (
        -thrust * (c.ROTOR_OFFSET_V_M * co - c.ROTOR_OFFSET_H_M * s)
        - f_nacelle * (c.NACELLE_OFFSET_V_M * co - c.NACELLE_OFFSET_H_M * s)
        - f_tower * c.TOWER_AERO_ARM_M * co
    )
    power = _ROTOR_Q * cp_value * v_in * v_in * v_in

    # Morison strips (drag and inertia) and bottom drag.
    direction = prm[P_WAVE_DIRECTION]
    vertical = prm[P_VERTICAL_SIGN]
    parallel_sign = prm[P_PARALLEL_SIGN]
    axial = prm[P_AXIAL_INERTIA] != 0.0
    strip = h_sub / 2.0
    inertia_mass = c.RHO_WATER_KGPM3 * volume + c.ADDED_MASS_SURGE_KG
    qh_zeta = 0.0
    qh_eta = 0.0
    qh_alpha = 0.0
    qwa_zeta = 0.0
    qwa_eta = 0.0
    qwa_alpha = 0.0
    v_par_bottom = 0.0
    for i in range(c.N_STRIPS):
        arm = (i + 0.5) * strip - c.BS_TO_BOTTOM_M
        u_wave = direction * kin[4 * i]
        w_wave = vertical * kin[4 * i + 1]
        a_zeta = direction * kin[4 * i + 2]
        a_eta = vertical * kin[4 * i + 3]
        u_rel = v_zeta + arm * omega * co - u_wave
        w_rel = v_eta + arm * omega * s - w_wave
        v_per = u_rel * co + w_rel * s
        v_par = -u_rel * s + w_rel * co
        a_per = a_zeta * co + a_eta * s
        f_per = _DRAG_PER * strip * abs(v_per) * v_per
        f_par = _DRAG_PAR * strip * abs(v_par) * v_par
        q_zeta = -f_per * co - parallel_sign * f_par * s
        q_eta = -f_per * s - f_par * co
        qh_zeta += q_zeta
        qh_eta += q_eta
        qh_alpha += arm * (q_zeta * co + q_eta * s)
        w_inertia = inertia_mass * a_per / c.N_STRIPS
        w_zeta = w_inertia * co
        w_eta = w_inertia * s
        if axial:
            w_axial = c.ADDED_MASS_HEAVE_KG * (-a_zeta * s + a_eta * co) / c.N_STRIPS
            w_zeta -= w_axial * s
            w_eta += w_axial * co
        qwa_zeta += w_zeta
        qwa_eta += w_eta
        qwa_alpha += arm * (w_zeta * co + w_eta * s)
        if i == 0:
            v_par_bottom = v_par
    f_bottom = _DRAG_BOTTOM * abs(v_par_bottom) * v_par_bottom
    qh_zeta -= parallel_sign * f_bottom * s
    qh_eta -= f_bottom * co
    drag = prm[P_DRAG_FACTOR]

    q_zeta_total = qt_zeta + drag * qh_zeta + qwa_zeta + qwi_zeta
    q_eta_total = c.TOTAL_MASS_KG * c.GRAVITY_MPS2 + qb_eta + qt_eta + drag * qh_eta + qwa_eta
    q_alpha_total = (
        c.GRAVITY_MPS2 * (c.WEIGHT_MOMENT_V_KGM * s + c.WEIGHT_MOMENT_H_KGM * co)
        + qb_alpha + qt_alpha + drag * qh_alpha + qwa_alpha + qwi_alpha
    )

    # E(α)·ẋ = F: the 3×3 block of (v̇_ζ, v̇_η, ω̇) in closed form.
    md = c.MASS_MOMENT_KGM
    f_zeta = q_zeta_total + md * omega * omega * s
    f_eta = q_eta_total - md * omega * omega * co
    e15 = md * co
    e35 = md * s
    omega_dot = (q_alpha_total - e15 * f_zeta / c.MASS_SURGE_KG - e35 * f_eta / c.MASS_HEAVE_KG) / (
        c.INERTIA_TOTAL_KGM2 - e15 * e15 / c.MASS_SURGE_KG - e35 * e35 / c.MASS_HEAVE_KG
    )
    dxdt[0] = v_zeta
    dxdt[1] = (f_zeta - e15 * omega_dot) / c.MASS_SURGE_KG
    dxdt[2] = v_eta
    dxdt[3] = (f_eta - e35 * omega_dot) / c.MASS_HEAVE_KG
    dxdt[4] = omega
    dxdt[5] = omega_dot
    dxdt[6] = (power / rotor_for_torque - c.GEARBOX_RATIO * prm[P_GENERATOR_TORQUE]) / c.DRIVETRAIN_INERTIA_KGM2


@njit(cache=True, error_model="numpy", inline="always")
def _gains(beta_rad: float) -> tuple[float, float]:
    """Gain-scheduled (K_p, K_i) at pitch β (§6): base gains times 1/(1 + β/β_k)."""
    schedule = 1.0 / (1.0 + beta_rad / c.GAIN_SCHEDULE_PITCH_RAD)
    return _KP_BASE * schedule, _KI_BASE * schedule


@njit(cache=True, error_model="numpy", inline="always")
def paper_pid(beta: float, integral: float, error_prev: float, rotor_pre: float, dt: float, kd: float) -> tuple[float, float, float]:
    """The authors' incremental PID (Q6): β ← clamp(β + limit(P + I + D)), using the pre-step speed."""
    kp, ki = _gains(beta)
    error = rotor_pre - c.RATED_ROTOR_SPEED_RADPS
    integral = integral + dt * ki * c.GEARBOX_RATIO * error
    delta = kp * c.GEARBOX_RATIO * error + integral + kd * (error - error_prev) / dt
    if delta / dt > c.PITCH_RATE_LIMIT_RADPS:
        delta = c.PITCH_RATE_LIMIT_RADPS * dt
    elif delta / dt < -c.PITCH_RATE_LIMIT_RADPS:
        delta = -c.PITCH_RATE_LIMIT_RADPS * dt
    beta = min(max(beta + delta, c.PITCH_MIN_RAD), c.PITCH_MAX_RAD)
    return beta, integral, error


@njit(cache=True, error_model="numpy", inline="always")
def standard_pid(beta: float, integral: float, error_prev: float, rotor_now: float, dt: float, kd: float) -> tuple[float, float, float]:
    """Gain-scheduled PID with absolute command, rate and range limits and anti-windup."""
    kp, ki = _gains(beta)
    error = rotor_now - c.RATED_ROTOR_SPEED_RADPS
    proportional = kp * c.GEARBOX_RATIO * error
    derivative = kd * c.GEARBOX_RATIO * (error - error_prev) / dt
    integral = integral + dt * ki * c.GEARBOX_RATIO * error
    command = proportional + integral + derivative
    max_step = c.PITCH_RATE_LIMIT_RADPS * dt
    applied = min(max(command, beta - max_step), beta + max_step)
    applied = min(max(applied, c.PITCH_MIN_RAD), c.PITCH_MAX_RAD)
    if applied != command:
        integral = applied - proportional - derivative
    return applied, integral, error


@njit(cache=True, error_model="numpy")
def _record(out: np.ndarray, trajectories: np.ndarray, sample: int, x: np.ndarray, beta: np.ndarray,
            wind: np.ndarray, tension: np.ndarray, omega_dot: np.ndarray, elevation: np.ndarray) -> None:
    for lane in range(LANES):
        traj = trajectories[lane]
        if traj < 0:
            continue
        for q in range(7):
            out[CH_STATE + q, traj, sample] = x[q, lane]
        out[CH_BLADE_PITCH, traj, sample] = beta[lane]
        out[CH_WIND, traj, sample] = wind[lane]
        out[CH_TENSION, traj, sample] = tension[lane]
        out[CH_OMEGA_DOT, traj, sample] = omega_dot[lane]
        out[CH_ELEVATION, traj, sample] = elevation[lane]


@njit(cache=True, error_model="numpy")
def integrate_group(
    prm: np.ndarray, x0: np.ndarray, wind: np.ndarray, gains: np.ndarray, trajectories: np.ndarray, dt: float,
    n_steps: int,
    first_output: int, stride: int, tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray,
    ct: np.ndarray, waves_on: bool, k_re: np.ndarray, k_im: np.ndarray, mean_weights: np.ndarray,
    point_weights: np.ndarray, omegas: np.ndarray, out: np.ndarray,
) -> None:
    """RK4 for one group of LANES trajectories; ``trajectories[lane]`` is its row in ``out`` (−1: padding).

    ``wind[lane, i]`` is held during step i; the controller updates β after each step. Every work
    array lives on the stack (``_stack_allocator``), so the wave sums vectorize across lanes.
    """
    y_re = _stack_components()
    y_im = _stack_components()
    scratch = _stack_12()
    x = _stack_7()
    xs = _stack_7()
    k1 = _stack_7()
    k2 = _stack_7()
    k3 = _stack_7()
    k4 = _stack_7()
    lane_state = _stack_9()
    beta = lane_state[0]
    integral = lane_state[1]
    error_prev = lane_state[2]
    tension = lane_state[3]
    tension_scratch = lane_state[4]
    wind_now = lane_state[5]
    point_elevation = lane_state[6]
    x_out = lane_state[7]
    kd = lane_state[8]
    for lane in range(LANES):
        kd[lane] = gains[lane]
        integral[lane] = 0.0
        error_prev[lane] = 0.0
        point_elevation[lane] = 0.0
        x_out[lane] = prm[P_OUTPUT_X]
    fixed_pitch = prm[P_FIXED_PITCH]
    controlled = math.isnan(fixed_pitch)
    incremental = prm[P_INCREMENTAL_PID] != 0.0
    for lane in range(LANES):
        for q in range(7):
            x[q, lane] = x0[q]
        beta[lane] = prm[P_INITIAL_PITCH] if controlled else fixed_pitch
        if controlled and not incremental:
            error_prev[lane] = x0[6] - c.RATED_ROTOR_SPEED_RADPS
            kp, _ = _gains(beta[lane])
            integral[lane] = beta[lane] - kp * c.GEARBOX_RATIO * error_prev[lane]
    for i in range(n_steps + 1):
        t = i * dt
        for lane in range(LANES):
            wind_now[lane] = wind[lane, i]
        rhs_lanes(prm, x, t, wind_now, beta, tsr_grid, pitch_grid_deg, cp, ct, waves_on, k_re, k_im,
                  mean_weights, omegas, y_re, y_im, scratch, k1, tension)
        if i >= first_output and (i - first_output) % stride == 0:
            if waves_on:
                wave_products(prm, t, x_out, k_re, k_im, point_weights, y_re, y_im, point_elevation)
            _record(out, trajectories, (i - first_output) // stride, x, beta, wind_now, tension, k1[5],
                    point_elevation)
        if i < n_steps:
            _advance(prm, x, xs, k1, k2, k3, k4, t, dt, wind_now, beta, integral, error_prev, controlled,
                     incremental, kd, tsr_grid, pitch_grid_deg, cp, ct, waves_on, k_re, k_im, mean_weights,
                     omegas, y_re, y_im, scratch, tension_scratch)


@njit(cache=True, error_model="numpy", inline="always")
def _advance(
    prm: np.ndarray, x: np.ndarray, xs: np.ndarray, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray,
    k4: np.ndarray, t: float, dt: float, wind_now: np.ndarray, beta: np.ndarray, integral: np.ndarray,
    error_prev: np.ndarray, controlled: bool, incremental: bool, kd: np.ndarray, tsr_grid: np.ndarray,
    pitch_grid_deg: np.ndarray, cp: np.ndarray, ct: np.ndarray, waves_on: bool, k_re: np.ndarray,
    k_im: np.ndarray, mean_weights: np.ndarray, omegas: np.ndarray, y_re: np.ndarray, y_im: np.ndarray,
    scratch: np.ndarray, tension_scratch: np.ndarray,
) -> None:
    """The rest of one RK4 step from k1 = f(x, t), then the controller update of β."""
    half = 0.5 * dt
    for q in range(7):
        for lane in range(LANES):
            xs[q, lane] = x[q, lane] + half * k1[q, lane]
    rhs_lanes(prm, xs, t + half, wind_now, beta, tsr_grid, pitch_grid_deg, cp, ct, waves_on, k_re, k_im,
              mean_weights, omegas, y_re, y_im, scratch, k2, tension_scratch)
    for q in range(7):
        for lane in range(LANES):
            xs[q, lane] = x[q, lane] + half * k2[q, lane]
    rhs_lanes(prm, xs, t + half, wind_now, beta, tsr_grid, pitch_grid_deg, cp, ct, waves_on, k_re, k_im,
              mean_weights, omegas, y_re, y_im, scratch, k3, tension_scratch)
    for q in range(7):
        for lane in range(LANES):
            xs[q, lane] = x[q, lane] + dt * k3[q, lane]
    rhs_lanes(prm, xs, t + dt, wind_now, beta, tsr_grid, pitch_grid_deg, cp, ct, waves_on, k_re, k_im,
              mean_weights, omegas, y_re, y_im, scratch, k4, tension_scratch)
    for lane in range(LANES):
        rotor_pre = x[6, lane]
        for q in range(7):
            x[q, lane] = x[q, lane] + dt / 6.0 * (
                k1[q, lane] + 2.0 * k2[q, lane] + 2.0 * k3[q, lane] + k4[q, lane]
            )
        if controlled:
            if incremental:
                beta[lane], integral[lane], error_prev[lane] = paper_pid(
                    beta[lane], integral[lane], error_prev[lane], rotor_pre, dt, kd[lane]
                )
            else:
                beta[lane], integral[lane], error_prev[lane] = standard_pid(
                    beta[lane], integral[lane], error_prev[lane], x[6, lane], dt, kd[lane]
                )


@njit(cache=True, error_model="numpy", parallel=True)
def integrate_batch(
    prm: np.ndarray, x0: np.ndarray, wind: np.ndarray, gains: np.ndarray, groups: np.ndarray, dt: float,
    n_steps: int,
    first_output: int, stride: int, tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray,
    ct: np.ndarray, waves_on: np.ndarray, k_re: np.ndarray, k_im: np.ndarray, mean_weights: np.ndarray,
    point_weights: np.ndarray, omegas: np.ndarray, out: np.ndarray,
) -> None:
    """All groups in parallel (threads over groups).

    ``groups[g, lane]`` is the trajectory index (−1 for padding); ``wind`` is (n_traj, n_steps + 1);
    ``gains`` is each trajectory's derivative gain K_d;
    ``k_re``/``k_im`` are (n_groups, N, LANES) complex amplitudes ω_j a_j e^{iφ_j}.
    """
    for g in prange(groups.shape[0]):
        lane_wind = np.empty((LANES, n_steps + 1))
        lane_gains = np.empty(LANES)
        for lane in range(LANES):
            traj = groups[g, lane]
            source = traj if traj >= 0 else groups[g, 0]
            lane_wind[lane, :] = wind[source, :]
            lane_gains[lane] = gains[source]
        integrate_group(prm, x0, lane_wind, lane_gains, groups[g], dt, n_steps, first_output, stride, tsr_grid,
                        pitch_grid_deg, cp, ct, waves_on[g], k_re[g], k_im[g], mean_weights, point_weights,
                        omegas, out)
