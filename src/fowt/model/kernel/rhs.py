"""The Betti model's right-hand side over lanes (MODEL.md §3–§4), Betti frame, in numba.

The slow, obviously correct version is :func:`fowt.model.reference.rhs`.
"""

from __future__ import annotations

import math

import numpy as np

from fowt.model import constants as c
from fowt.model.kernel.jit import inline
from fowt.model.kernel.lanes import LANES
from fowt.model.kernel.layout import (
    P_AXIAL_INERTIA,
    P_BUOYANCY_QUIRK,
    P_DEPTH_QUIRK,
    P_DRAG_FACTOR,
    P_GENERATOR_TORQUE,
    P_NEAREST,
    P_PARALLEL_SIGN,
    P_SIGNED_POWERS,
    P_TENSION_QUIRK,
    P_VERTICAL_SIGN,
    P_WAVE_DIRECTION,
)
from fowt.model.kernel.lookup import rotor_coefficients
from fowt.model.kernel.trig import sin_cos
from fowt.model.kernel.wave_sums import wave_kinematics, wave_products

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


@inline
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

@inline
def _arctan_sin_cos(p: float, q: float, length: float) -> tuple[float, float]:
    """sin and cos of θ = arctan(p/q) (plain arctan, as the authors wrote it) with length = √(p² + q²)."""
    if q < 0.0:
        return -p / length, -q / length
    return p / length, q / length


@inline
def _rhs_point(
    prm: np.ndarray, x: np.ndarray, wind_mps: float, beta_rad: float, mean_elevation_m: float, h_sub: float,
    kin: np.ndarray, tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray, ct: np.ndarray,
    dxdt: np.ndarray, tension: np.ndarray, lane: int,
) -> None:
    """Forces and the 3×3 mass solve for one trajectory, given the wave sums."""
    zeta, v_zeta, eta, v_eta, alpha, omega, rotor = x[0], x[1], x[2], x[3], x[4], x[5], x[6]
    s, co = sin_cos(alpha)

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
        tsr_grid, pitch_grid_deg, cp, ct, tsr, beta_rad * 180.0 / math.pi, prm[P_NEAREST] != 0.0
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
