"""Slow, plain-NumPy reference implementation of the reduced Betti model, one trajectory at a time.

Every function mirrors one formula group of MODEL.md (sections cited as §N) and the switch
definitions of ``docs/physics.md``; the fast kernel is tested against this module, so clarity
beats speed: the 6×6 system E(α)·ẋ₁ = F is solved with :func:`numpy.linalg.solve`, the waves are
direct sums (:mod:`fowt.waves`), and the C_p/C_t lookups are those of :mod:`fowt.rotor`.

State vector (Betti frame, §1.1): ``[zeta, v_zeta, eta, v_eta, alpha, omega, omega_R]`` in
m, m/s, m, m/s, rad, rad/s, rad/s; ζ points upwind, η downward.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from fowt.errors import FowtInputError
from fowt.model import constants as c
from fowt.model.physics import Physics
from fowt.model.rotor import RotorTable, lookup_bilinear, lookup_nearest
from fowt.model.sea import WaveField, elevation_m, kinematics

N_STATES = 7
# Corrected-mode guards of Q12 (docs/physics.md, `signed_rotor_powers`).
MIN_INFLOW_FOR_TSR_MPS = 0.1
MIN_ROTOR_SPEED_FOR_TORQUE_RADPS = 0.01


class Forces(NamedTuple):
    """Generalised forces on the structure: surge (N), heave (N, downward), pitch moment (N·m)."""

    zeta_n: float
    eta_n: float
    alpha_nm: float


class Tendons(NamedTuple):
    """Generalised tendon forces and the axial tensions f₁, f₂, f₃ (N) of the three lumped rods."""

    forces: Forces
    rod_tensions_n: tuple[float, float, float]


class RotorLoads(NamedTuple):
    """Rotor inflow and loads of §3.2 (wind forces) and §4."""

    inflow_mps: float
    tsr: float
    cp: float
    ct: float
    thrust_n: float
    aero_power_w: float


class WaveKinematics(NamedTuple):
    """Wave particle velocity and acceleration in the Betti frame (+ζ upwind, +η downward)."""

    v_zeta_mps: float
    v_eta_mps: float
    a_zeta_mps2: float
    a_eta_mps2: float


class PidMemory(NamedTuple):
    """Controller memory carried from step to step: the integral term (rad) and the last error (rad/s)."""

    integral_rad: float
    previous_error_radps: float


# --- rotor table --------------------------------------------------------------------------------


def lookup(table: RotorTable, physics: Physics, tsr: float, pitch_rad: float) -> tuple[float, float]:
    """(C_p, C_t) at (TSR, β), §5 and Q7.

    Nearest neighbour (the authors' bisect rule) if ``physics.nearest_lookup`` and the table is as
    fine as the authors' grid; bilinear otherwise. β is converted with β·180/π.
    """
    pitch_deg = pitch_rad * 180.0 / math.pi
    if physics.nearest_lookup and table.is_fine:
        return lookup_nearest(table, tsr, pitch_deg)
    return lookup_bilinear(table, tsr, pitch_deg)


# --- waves --------------------------------------------------------------------------------------


def surface_elevation_m(waves: WaveField | None, x_m: float, t_s: float) -> float:
    """η_w(x, t) (m, upward positive), §7; zero without waves."""
    if waves is None:
        return 0.0
    return float(elevation_m(waves, x_m, t_s))


def mean_surface_elevation_m(waves: WaveField | None, zeta_m: float, t_s: float) -> float:
    """ē = [η_w(ζ) + η_w(ζ + r_g) + η_w(ζ − r_g)]/3, §3.2 buoyancy step 1 (three separate sums)."""
    r_g = c.FLOATER_RADIUS_M
    return (
        surface_elevation_m(waves, zeta_m, t_s)
        + surface_elevation_m(waves, zeta_m + r_g, t_s)
        + surface_elevation_m(waves, zeta_m - r_g, t_s)
    ) / 3.0


def wave_kinematics(waves: WaveField | None, physics: Physics, x_m: float, z_m: float, t_s: float) -> WaveKinematics:
    """Particle kinematics of §7 turned into the Betti frame (Q4a, Q4b).

    ``kinematics`` gives v_x, a_x along the propagation direction d and v_y, a_y upward, so the
    +ζ components are d·v_x, d·a_x. The paper combines the upward v_y, a_y directly with the
    downward heave (Q4b); the corrected model uses the heave frame, −v_y and −a_y.
    """
    if waves is None:
        return WaveKinematics(0.0, 0.0, 0.0, 0.0)
    v_x, v_y, a_x, a_y = kinematics(waves, x_m, z_m, t_s)
    d = waves.direction
    if physics.wave_vertical_sign:
        return WaveKinematics(d * v_x, v_y, d * a_x, a_y)
    return WaveKinematics(d * v_x, -v_y, d * a_x, -a_y)


# --- hydrostatics -------------------------------------------------------------------------------


def submerged_height_m(physics: Physics, mean_elevation_m: float, eta_m: float) -> float:
    """h_sub = min(ē + η + d_Sbott, h_pt), §3.2 step 2; the corrected model also clamps at 0 (Q11)."""
    h_sub = min(mean_elevation_m + eta_m + c.BS_TO_BOTTOM_M, c.FLOATER_HEIGHT_M)
    if physics.still_water_kinematics_depth:
        return h_sub
    return max(h_sub, 0.0)


def submerged_volume_m3(mean_elevation_m: float, eta_m: float, submerged_height_m: float) -> float:
    """V_g = π r_g² h_sub + π r_tb² max(ē + η + d_Sbott − h_pt, 0), §3.2 step 4 (floater + tower part)."""
    tower_draft_m = max(mean_elevation_m + eta_m + c.BS_TO_BOTTOM_M - c.FLOATER_HEIGHT_M, 0.0)
    return (
        math.pi * c.FLOATER_RADIUS_M**2 * submerged_height_m
        + math.pi * c.TOWER_BASE_RADIUS_M**2 * tower_draft_m
    )


def buoyancy_lever_arm_m(physics: Physics, eta_m: float, submerged_height_m: float) -> float:
    """d_G: paper η − h_sub/2 (§3.2 step 3, Q3); corrected h_sub/2 − d_Sbott (BS up to the centre of buoyancy)."""
    if physics.buoyancy_lever_arm:
        return eta_m - submerged_height_m / 2.0
    return submerged_height_m / 2.0 - c.BS_TO_BOTTOM_M


def weight_forces(alpha_rad: float) -> Forces:
    """Q_we = [0, (M_N + M_P + M_S) g, g((M_N d_Nv + M_P d_Pv) sin α + (M_N d_Nh + M_P d_Ph) cos α)], §3.2."""
    g = c.GRAVITY_MPS2
    return Forces(
        0.0,
        (c.MASS_NACELLE_KG + c.MASS_ROTOR_KG + c.MASS_STRUCTURE_KG) * g,
        g
        * (
            (c.MASS_NACELLE_KG * c.NACELLE_OFFSET_V_M + c.MASS_ROTOR_KG * c.ROTOR_OFFSET_V_M) * math.sin(alpha_rad)
            + (c.MASS_NACELLE_KG * c.NACELLE_OFFSET_H_M + c.MASS_ROTOR_KG * c.ROTOR_OFFSET_H_M) * math.cos(alpha_rad)
        ),
    )


def buoyancy_forces(
    physics: Physics, eta_m: float, alpha_rad: float, submerged_height_m: float, volume_m3: float
) -> Forces:
    """Q_b = [0, −ρ_w g V_g, −ρ_w g V_g d_G sin α], §3.2 step 5."""
    lever_arm_m = buoyancy_lever_arm_m(physics, eta_m, submerged_height_m)
    return Forces(
        0.0,
        -c.RHO_WATER_KGPM3 * c.GRAVITY_MPS2 * volume_m3,
        -c.RHO_WATER_KGPM3 * c.GRAVITY_MPS2 * volume_m3 * lever_arm_m * math.sin(alpha_rad),
    )


# --- tendons ------------------------------------------------------------------------------------


def tendon_forces(zeta_m: float, eta_m: float, alpha_rad: float) -> Tendons:
    """Three tension-only rods, §3.2 "Tie-rod forces".

    l_i from the hook and anchor positions (anchors at ±D_x = ±l_a), f_i = max(0, K_Ti (l_i − l_0)),
    θ_i = arctan(horizontal/vertical) from the vertical, and the generalised forces Q_t including
    the net tendon weight λ_tir l_0 (counted for 4 tendons, Q8).
    """
    s, co = math.sin(alpha_rad), math.cos(alpha_rad)
    h, l_a, d_t, d_x = c.WATER_DEPTH_M, c.HOOK_ARM_M, c.BS_TO_HOOKS_M, c.HOOK_ARM_M
    l_0, lam = c.TENDON_LENGTH_M, c.TENDON_NET_WEIGHT_NPM

    vertical_1 = h - eta_m - l_a * s - d_t * co
    horizontal_1 = d_x - zeta_m - l_a * co + d_t * s
    vertical_2 = h - eta_m + l_a * s - d_t * co
    horizontal_2 = d_x + zeta_m - l_a * co - d_t * s
    vertical_3 = h - eta_m - d_t * co
    horizontal_3 = zeta_m - d_t * s

    l_1 = math.sqrt(vertical_1**2 + horizontal_1**2)
    l_2 = math.sqrt(vertical_2**2 + horizontal_2**2)
    l_3 = math.sqrt(vertical_3**2 + horizontal_3**2)
    f_1 = max(0.0, c.STIFFNESS_LATERAL_NPM * (l_1 - l_0))
    f_2 = max(0.0, c.STIFFNESS_LATERAL_NPM * (l_2 - l_0))
    f_3 = max(0.0, c.STIFFNESS_CENTRAL_NPM * (l_3 - l_0))
    # Plain arctan of the ratio, as in the original (the rods never pass the horizontal).
    theta_1 = math.atan(horizontal_1 / vertical_1)
    theta_2 = math.atan(horizontal_2 / vertical_2)
    theta_3 = math.atan(horizontal_3 / vertical_3)

    q_zeta = f_1 * math.sin(theta_1) - f_2 * math.sin(theta_2) - f_3 * math.sin(theta_3)
    q_eta = f_1 * math.cos(theta_1) + f_2 * math.cos(theta_2) + f_3 * math.cos(theta_3) + 4.0 * lam * l_0
    q_alpha = (
        f_1 * (l_a * math.cos(theta_1 + alpha_rad) - d_t * math.sin(theta_1 + alpha_rad))
        - f_2 * (l_a * math.cos(theta_2 - alpha_rad) - d_t * math.sin(theta_2 - alpha_rad))
        + f_3 * d_t * math.sin(theta_3 - alpha_rad)
        + lam * l_0 * (l_a * co - d_t * s)
        - lam * l_0 * (l_a * co + d_t * s)
        - 2.0 * lam * l_0 * d_t * s
    )
    return Tendons(Forces(q_zeta, q_eta, q_alpha), (f_1, f_2, f_3))


def tension_diagnostic_n(physics: Physics, tendons: Tendons) -> float:
    """Paper (Q8): −√(Q_t,ζ² + Q_t,η²)/8 incl. the tendon weight; corrected: (f₁ + f₂ + f₃)/8 per tendon."""
    if physics.tension_diagnostic:
        return -math.sqrt(tendons.forces.zeta_n**2 + tendons.forces.eta_n**2) / c.N_TENDONS
    f_1, f_2, f_3 = tendons.rod_tensions_n
    return (f_1 + f_2 + f_3) / c.N_TENDONS


# --- aerodynamics -------------------------------------------------------------------------------


def dynamic_square(physics: Physics, speed_mps: float) -> float:
    """v² in the paper (Q12, signed-blind); |v|·v in the corrected model, so reversed flow reverses the force."""
    if physics.signed_rotor_powers:
        return speed_mps**2
    return abs(speed_mps) * speed_mps


def rotor_loads(
    physics: Physics,
    table: RotorTable,
    wind_mps: float,
    v_zeta_mps: float,
    alpha_rad: float,
    omega_radps: float,
    rotor_speed_radps: float,
    blade_pitch_rad: float,
) -> RotorLoads:
    """Relative inflow v_in = v_w + v_ζ + d_P ω cos α, λ = ω_R R / v_in, F_A = ½ρA C_t v_in², P_A = ½ρA C_p v_in³.

    §3.2 (wind forces) and §4. The corrected model guards λ with v_in ≥ 0.1 m/s and uses |v_in|·v_in
    in the thrust (Q12); P_A keeps the signed v_in³ in both.
    """
    inflow_mps = wind_mps + v_zeta_mps + c.ROTOR_ARM_M * omega_radps * math.cos(alpha_rad)
    if physics.signed_rotor_powers:
        tsr = rotor_speed_radps * c.ROTOR_RADIUS_M / inflow_mps
    else:
        tsr = rotor_speed_radps * c.ROTOR_RADIUS_M / max(inflow_mps, MIN_INFLOW_FOR_TSR_MPS)
    cp, ct = lookup(table, physics, tsr, blade_pitch_rad)
    thrust_n = 0.5 * c.RHO_AIR_KGPM3 * c.ROTOR_AREA_M2 * ct * dynamic_square(physics, inflow_mps)
    aero_power_w = 0.5 * c.RHO_AIR_KGPM3 * c.ROTOR_AREA_M2 * cp * inflow_mps**3
    return RotorLoads(inflow_mps, tsr, cp, ct, thrust_n, aero_power_w)


def wind_forces(
    physics: Physics, thrust_n: float, wind_mps: float, v_zeta_mps: float, alpha_rad: float, omega_radps: float
) -> Forces:
    """Q_wi from rotor thrust F_A, nacelle drag F_AN and lumped tower drag F_AT, §3.2.

    F_AN = ½ρ C_dN A_N cos α (v_w + v_ζ + d_N ω cos α)², F_AT = ½ρ C_dT h_T D_T cos α (v_w + v_ζ + d_T ω cos α)²;
    Q_wi = [−(F_A + F_AN + F_AT), 0, −F_A(d_Pv cos α − d_Ph sin α) − F_AN(d_Nv cos α − d_Nh sin α) − F_AT d_T cos α].
    """
    s, co = math.sin(alpha_rad), math.cos(alpha_rad)
    nacelle_n = (
        0.5 * c.RHO_AIR_KGPM3 * c.NACELLE_DRAG_COEFF * c.NACELLE_AREA_M2 * co
        * dynamic_square(physics, wind_mps + v_zeta_mps + c.NACELLE_ARM_M * omega_radps * co)
    )
    tower_n = (
        0.5 * c.RHO_AIR_KGPM3 * c.TOWER_DRAG_COEFF * c.TOWER_DRAG_AREA_M2 * co
        * dynamic_square(physics, wind_mps + v_zeta_mps + c.TOWER_AERO_ARM_M * omega_radps * co)
    )
    return Forces(
        -(thrust_n + nacelle_n + tower_n),
        0.0,
        -thrust_n * (c.ROTOR_OFFSET_V_M * co - c.ROTOR_OFFSET_H_M * s)
        - nacelle_n * (c.NACELLE_OFFSET_V_M * co - c.NACELLE_OFFSET_H_M * s)
        - tower_n * c.TOWER_AERO_ARM_M * co,
    )


def drivetrain_acceleration_radps2(physics: Physics, aero_power_w: float, rotor_speed_radps: float) -> float:
    """dω_R/dt = (P_A/ω_R − η_G T_E)/J̃_R, §4; the corrected model divides by max(ω_R, 0.01 rad/s) (Q12)."""
    if physics.signed_rotor_powers:
        aero_torque_nm = aero_power_w / rotor_speed_radps
    else:
        aero_torque_nm = aero_power_w / max(rotor_speed_radps, MIN_ROTOR_SPEED_FOR_TORQUE_RADPS)
    return (aero_torque_nm - c.GEARBOX_RATIO * physics.generator_torque_nm) / c.DRIVETRAIN_INERTIA_KGM2


# --- hydrodynamics ------------------------------------------------------------------------------


def strip_depth_m(physics: Physics, eta_m: float, submerged_height_m: float, strip_height_m: float) -> float:
    """Depth coordinate z_i of a strip centre for the wave kinematics (Q11).

    Paper: z_i = −(h_sub − h_pg,i), measured from the still-water level as if the floater top were
    there. Corrected: z_i = min(h_pg,i − (η + d_Sbott), 0), the strip centre's true depth below the
    still-water level (the floater bottom lies at η + d_Sbott).
    """
    if physics.still_water_kinematics_depth:
        return -(submerged_height_m - strip_height_m)
    return min(strip_height_m - (eta_m + c.BS_TO_BOTTOM_M), 0.0)


class StripLoads(NamedTuple):
    """Morison loads on one floater strip in the Betti frame (N), its arm (m) and v_par (m/s)."""

    arm_m: float
    drag_zeta_n: float
    drag_eta_n: float
    inertia_zeta_n: float
    inertia_eta_n: float
    parallel_velocity_mps: float


def strip_loads(
    physics: Physics,
    waves: WaveField | None,
    state: np.ndarray,
    t_s: float,
    strip_index: int,
    submerged_height_m: float,
    volume_m3: float,
) -> StripLoads:
    """Drag and wave inertia on strip i of n_dg = 2 (height Δh = h_sub/2), §3.2 "Hydrodynamics".

    Centre h_pg,i = (i + ½)Δh above the bottom, arm L_i = h_pg,i − d_Sbott. The relative velocity
    (v_ζ + L ω cos α − u_ζ, v_η + L ω sin α − u_η) splits into v_per along (cos α, sin α) and v_par
    along (−sin α, cos α); drag −½C_dgper ρ_w 2r_g Δh |v_per| v_per and −½C_dgpar ρ_w π 2r_g Δh |v_par| v_par;
    inertia (ρ_w V_g + m_x) a_per / n_dg along (cos α, sin α).

    Q2: the paper projects the parallel drag onto ζ with +sin α, the corrected model with −sin α
    (the ζ-component of its own unit vector). Q13 off: the axial added-mass force m_y a_par / n_dg
    acts along (−sin α, cos α), a_par = −a_ζ sin α + a_η cos α.
    """
    zeta_m, v_zeta_mps, eta_m, v_eta_mps, alpha_rad, omega_radps = (float(v) for v in state[:6])
    s, co = math.sin(alpha_rad), math.cos(alpha_rad)
    strip_height_m = submerged_height_m / c.N_STRIPS
    centre_m = (strip_index + 0.5) * strip_height_m
    arm_m = centre_m - c.BS_TO_BOTTOM_M
    wave = wave_kinematics(waves, physics, zeta_m, strip_depth_m(physics, eta_m, submerged_height_m, centre_m), t_s)

    relative_zeta = v_zeta_mps + arm_m * omega_radps * co - wave.v_zeta_mps
    relative_eta = v_eta_mps + arm_m * omega_radps * s - wave.v_eta_mps
    v_per = relative_zeta * co + relative_eta * s
    v_par = -relative_zeta * s + relative_eta * co
    a_per = wave.a_zeta_mps2 * co + wave.a_eta_mps2 * s

    perpendicular_area_m2 = 2.0 * c.FLOATER_RADIUS_M * strip_height_m
    parallel_area_m2 = math.pi * 2.0 * c.FLOATER_RADIUS_M * strip_height_m
    perpendicular_n = 0.5 * c.DRAG_PERPENDICULAR * c.RHO_WATER_KGPM3 * perpendicular_area_m2 * abs(v_per) * v_per
    parallel_n = 0.5 * c.DRAG_PARALLEL * c.RHO_WATER_KGPM3 * parallel_area_m2 * abs(v_par) * v_par
    parallel_zeta = s if physics.parallel_drag_sign else -s
    inertia_mass_kg = c.RHO_WATER_KGPM3 * volume_m3 + c.ADDED_MASS_SURGE_KG
    inertia_zeta_n = inertia_mass_kg * a_per * co / c.N_STRIPS
    inertia_eta_n = inertia_mass_kg * a_per * s / c.N_STRIPS
    if not physics.no_axial_wave_inertia:
        a_par = -wave.a_zeta_mps2 * s + wave.a_eta_mps2 * co
        inertia_zeta_n -= c.ADDED_MASS_HEAVE_KG * a_par * s / c.N_STRIPS
        inertia_eta_n += c.ADDED_MASS_HEAVE_KG * a_par * co / c.N_STRIPS
    return StripLoads(
        arm_m,
        -perpendicular_n * co - parallel_n * parallel_zeta,
        -perpendicular_n * s - parallel_n * co,
        inertia_zeta_n,
        inertia_eta_n,
        v_par,
    )


def hydrodynamic_forces(
    physics: Physics,
    waves: WaveField | None,
    state: np.ndarray,
    t_s: float,
    submerged_height_m: float,
    volume_m3: float,
) -> tuple[Forces, Forces]:
    """Morison drag Q_h (bottom drag included) and wave inertia Q_wa, summed over the strips (§3.2).

    Q_h,α = Σ L_i (q_ζ,i cos α + q_η,i sin α), likewise Q_wa,α. The bottom drag
    ½C_dgb ρ_w π r_g² |v_par,0| v_par,0 uses the lower strip's v_par, is projected like the parallel
    drag (Q2) and is left out of the moment.
    """
    alpha_rad = float(state[4])
    s, co = math.sin(alpha_rad), math.cos(alpha_rad)
    strips = [strip_loads(physics, waves, state, t_s, i, submerged_height_m, volume_m3) for i in range(c.N_STRIPS)]
    drag_zeta = drag_eta = drag_alpha = 0.0
    inertia_zeta = inertia_eta = inertia_alpha = 0.0
    for strip in strips:
        drag_zeta += strip.drag_zeta_n
        drag_eta += strip.drag_eta_n
        drag_alpha += strip.arm_m * (strip.drag_zeta_n * co + strip.drag_eta_n * s)
        inertia_zeta += strip.inertia_zeta_n
        inertia_eta += strip.inertia_eta_n
        inertia_alpha += strip.arm_m * (strip.inertia_zeta_n * co + strip.inertia_eta_n * s)

    v_par = strips[0].parallel_velocity_mps
    bottom_n = 0.5 * c.DRAG_BOTTOM * c.RHO_WATER_KGPM3 * math.pi * c.FLOATER_RADIUS_M**2 * abs(v_par) * v_par
    drag_zeta -= bottom_n * (s if physics.parallel_drag_sign else -s)
    drag_eta -= bottom_n * co
    return Forces(drag_zeta, drag_eta, drag_alpha), Forces(inertia_zeta, inertia_eta, inertia_alpha)


# --- equations of motion ------------------------------------------------------------------------


def total_forces(
    physics: Physics,
    weight: Forces,
    buoyancy: Forces,
    tendons: Forces,
    drag: Forces,
    wave_inertia: Forces,
    wind: Forces,
) -> Forces:
    """Q = Q_we + Q_b + Q_t + n·Q_h + Q_wa + Q_wi per component, §3.1; n = 2 in the paper (Q1), else 1."""
    drag_count = 2.0 if physics.double_drag else 1.0
    return Forces(
        *(
            we + b + t + drag_count * h + wa + wi
            for we, b, t, h, wa, wi in zip(weight, buoyancy, tendons, drag, wave_inertia, wind)
        )
    )


def mass_matrix(alpha_rad: float) -> np.ndarray:
    """E(α) of §3.1: the 6×6 identity except E[1,1] = M_X, E[3,3] = M_Y, E[5,5] = J_TOT,
    E[1,5] = E[5,1] = M_d cos α and E[3,5] = E[5,3] = M_d sin α (0-based, state order).
    """
    matrix = np.eye(6)
    matrix[1, 1] = c.MASS_SURGE_KG
    matrix[3, 3] = c.MASS_HEAVE_KG
    matrix[5, 5] = c.INERTIA_TOTAL_KGM2
    matrix[1, 5] = matrix[5, 1] = c.MASS_MOMENT_KGM * math.cos(alpha_rad)
    matrix[3, 5] = matrix[5, 3] = c.MASS_MOMENT_KGM * math.sin(alpha_rad)
    return matrix


def force_vector(state: np.ndarray, forces: Forces) -> np.ndarray:
    """F = [v_ζ, Q_ζ + M_d ω² sin α, v_η, Q_η − M_d ω² cos α, ω, Q_α], §3.1."""
    _, v_zeta_mps, _, v_eta_mps, alpha_rad, omega_radps = (float(v) for v in state[:6])
    return np.array(
        [
            v_zeta_mps,
            forces.zeta_n + c.MASS_MOMENT_KGM * omega_radps**2 * math.sin(alpha_rad),
            v_eta_mps,
            forces.eta_n - c.MASS_MOMENT_KGM * omega_radps**2 * math.cos(alpha_rad),
            omega_radps,
            forces.alpha_nm,
        ]
    )


def rhs(
    state: np.ndarray,
    t_s: float,
    wind_mps: float,
    blade_pitch_rad: float,
    waves: WaveField | None,
    table: RotorTable,
    physics: Physics,
) -> tuple[np.ndarray, dict[str, float]]:
    """dx/dt of the 7-state model (§3, §4) and diagnostics; ``waves=None`` is still water.

    Structure: solve E(α)·ẋ₁ = F (6×6, §3.1); rotor: dω_R/dt of §4. Diagnostics: ``tension_n`` (Q8),
    ``mean_elevation_m`` (ē), ``thrust_n`` (F_A), ``aero_power_w`` (P_A), ``tsr``, ``cp``, ``ct``.
    """
    zeta_m, v_zeta_mps, eta_m, _, alpha_rad, omega_radps, rotor_speed_radps = (float(v) for v in state)
    mean_elevation_m = mean_surface_elevation_m(waves, zeta_m, t_s)
    h_sub_m = submerged_height_m(physics, mean_elevation_m, eta_m)
    volume_m3 = submerged_volume_m3(mean_elevation_m, eta_m, h_sub_m)

    tendons = tendon_forces(zeta_m, eta_m, alpha_rad)
    drag, wave_inertia = hydrodynamic_forces(physics, waves, state, t_s, h_sub_m, volume_m3)
    rotor = rotor_loads(
        physics, table, wind_mps, v_zeta_mps, alpha_rad, omega_radps, rotor_speed_radps, blade_pitch_rad
    )
    forces = total_forces(
        physics,
        weight_forces(alpha_rad),
        buoyancy_forces(physics, eta_m, alpha_rad, h_sub_m, volume_m3),
        tendons.forces,
        drag,
        wave_inertia,
        wind_forces(physics, rotor.thrust_n, wind_mps, v_zeta_mps, alpha_rad, omega_radps),
    )
    structure_rates = np.linalg.solve(mass_matrix(alpha_rad), force_vector(state, forces))
    rotor_rate = drivetrain_acceleration_radps2(physics, rotor.aero_power_w, rotor_speed_radps)
    diagnostics = {
        "tension_n": tension_diagnostic_n(physics, tendons),
        "mean_elevation_m": mean_elevation_m,
        "thrust_n": rotor.thrust_n,
        "aero_power_w": rotor.aero_power_w,
        "tsr": rotor.tsr,
        "cp": rotor.cp,
        "ct": rotor.ct,
    }
    return np.append(structure_rates, rotor_rate), diagnostics


# --- blade-pitch control ------------------------------------------------------------------------


def controller_gains(blade_pitch_rad: float) -> tuple[float, float]:
    """(K_p in s, K_i dimensionless) with the gain schedule GK = 1/(1 + β/β_k), §6 steps 1–3.

    K_p = a_p·2·J̃_R·ω_0·ζ_φ·ω_φn·GK/(η_G·|∂P/∂β|₀), K_i = a_i·J̃_R·ω_0·ω_φn²·GK/(η_G·|∂P/∂β|₀).
    """
    schedule = 1.0 / (1.0 + blade_pitch_rad / c.GAIN_SCHEDULE_PITCH_RAD)
    denominator = c.GEARBOX_RATIO * c.POWER_PITCH_SENSITIVITY_WPRAD
    proportional_s = (
        c.CONTROLLER_AP * 2.0 * c.DRIVETRAIN_INERTIA_KGM2 * c.RATED_ROTOR_SPEED_RADPS
        * c.CONTROLLER_DAMPING * c.CONTROLLER_NATURAL_FREQ_RADPS * schedule / denominator
    )
    integral = (
        c.CONTROLLER_AI * c.DRIVETRAIN_INERTIA_KGM2 * c.RATED_ROTOR_SPEED_RADPS
        * c.CONTROLLER_NATURAL_FREQ_RADPS**2 * schedule / denominator
    )
    return proportional_s, integral


def clamp_pitch_rad(blade_pitch_rad: float) -> float:
    """β clamped to the actuator range [0, π/4] (§6 step 9, D2)."""
    return min(max(blade_pitch_rad, c.PITCH_MIN_RAD), c.PITCH_MAX_RAD)


def paper_pid_start() -> PidMemory:
    """I_{−1} = 0 and e_{−1} = 0 (§6 steps 5–6: the uninitialised element is taken as 0)."""
    return PidMemory(0.0, 0.0)


def paper_pitch_update(
    physics: Physics, blade_pitch_rad: float, rotor_speed_radps: float, memory: PidMemory, dt_s: float
) -> tuple[float, PidMemory]:
    """The authors' incremental PID, §6: β_{i+1} = clamp(β_i + Δ_i, 0, π/4).

    e_i = ω_R(t_i) − ω_0 from the *pre-step* rotor speed; gains at β_i; P = K_p η_G e_i;
    I_i = I_{i−1} + dt K_i η_G e_i; D = K_d (e_i − e_{i−1})/dt (no η_G); Δ_i = P + I + D with
    |Δ_i/dt| limited to 8°/s.
    """
    error_radps = rotor_speed_radps - c.RATED_ROTOR_SPEED_RADPS
    proportional_s, integral_gain = controller_gains(blade_pitch_rad)
    p_rad = proportional_s * c.GEARBOX_RATIO * error_radps
    i_rad = memory.integral_rad + dt_s * integral_gain * c.GEARBOX_RATIO * error_radps
    d_rad = physics.derivative_gain * (error_radps - memory.previous_error_radps) / dt_s
    delta_rad = p_rad + i_rad + d_rad
    if delta_rad / dt_s > c.PITCH_RATE_LIMIT_RADPS:
        delta_rad = c.PITCH_RATE_LIMIT_RADPS * dt_s
    elif delta_rad / dt_s < -c.PITCH_RATE_LIMIT_RADPS:
        delta_rad = -c.PITCH_RATE_LIMIT_RADPS * dt_s
    return clamp_pitch_rad(blade_pitch_rad + delta_rad), PidMemory(i_rad, error_radps)


def corrected_pid_start(blade_pitch_rad: float, rotor_speed_radps: float) -> PidMemory:
    """Bumpless start of the corrected PID: e_prev = e(t_0), I = β_0 − K_p(β_0) η_G e(t_0).

    So the command P + I + D evaluated at the initial state (where D = 0) equals β_0.
    """
    error_radps = rotor_speed_radps - c.RATED_ROTOR_SPEED_RADPS
    proportional_s, _ = controller_gains(blade_pitch_rad)
    return PidMemory(blade_pitch_rad - proportional_s * c.GEARBOX_RATIO * error_radps, error_radps)


def corrected_pitch_update(
    physics: Physics, blade_pitch_rad: float, rotor_speed_radps: float, memory: PidMemory, dt_s: float
) -> tuple[float, PidMemory]:
    """Gain-scheduled positional PID with rate limit and anti-windup (docs/physics.md, "The corrected controller").

    e = ω_R(t_{i+1}) − ω_0 from the *post-step* rotor speed, gains at β_i; P = K_p η_G e,
    D = K_d η_G (e − e_prev)/dt, I ← I + dt K_i η_G e; β_cmd = P + I + D;
    β_{i+1} = clamp(β_cmd, β_i ± 8°/s·dt, 0, π/4); if a limit is active, I ← β_{i+1} − P − D.
    """
    error_radps = rotor_speed_radps - c.RATED_ROTOR_SPEED_RADPS
    proportional_s, integral_gain = controller_gains(blade_pitch_rad)
    p_rad = proportional_s * c.GEARBOX_RATIO * error_radps
    d_rad = physics.derivative_gain * c.GEARBOX_RATIO * (error_radps - memory.previous_error_radps) / dt_s
    i_rad = memory.integral_rad + dt_s * integral_gain * c.GEARBOX_RATIO * error_radps
    command_rad = p_rad + i_rad + d_rad
    max_step_rad = c.PITCH_RATE_LIMIT_RADPS * dt_s
    rate_limited_rad = min(max(command_rad, blade_pitch_rad - max_step_rad), blade_pitch_rad + max_step_rad)
    next_pitch_rad = clamp_pitch_rad(rate_limited_rad)
    if next_pitch_rad != command_rad:
        i_rad = next_pitch_rad - p_rad - d_rad
    return next_pitch_rad, PidMemory(i_rad, error_radps)


# --- integration --------------------------------------------------------------------------------


def rk4_step(
    state: np.ndarray,
    t_s: float,
    dt_s: float,
    wind_mps: float,
    blade_pitch_rad: float,
    waves: WaveField | None,
    table: RotorTable,
    physics: Physics,
) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """One classical RK4 step (§9) with wind and β frozen, stages at t, t + dt/2, t + dt.

    Returns the new state x + dt/6·(k1 + 2k2 + 2k3 + k4), and k1 with its diagnostics.
    """
    k1, diagnostics = rhs(state, t_s, wind_mps, blade_pitch_rad, waves, table, physics)
    k2, _ = rhs(state + dt_s / 2.0 * k1, t_s + dt_s / 2.0, wind_mps, blade_pitch_rad, waves, table, physics)
    k3, _ = rhs(state + dt_s / 2.0 * k2, t_s + dt_s / 2.0, wind_mps, blade_pitch_rad, waves, table, physics)
    k4, _ = rhs(state + dt_s * k3, t_s + dt_s, wind_mps, blade_pitch_rad, waves, table, physics)
    return state + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), k1, diagnostics


def simulate(
    physics: Physics,
    table: RotorTable,
    wind_mps: np.ndarray,
    waves: WaveField | None,
    dt_s: float,
    n_steps: int,
) -> dict[str, np.ndarray]:
    """Integrate ``n_steps`` RK4 steps from ``physics.initial_state`` (§9) with the pitch controller of §6.

    Step i runs from t_i = i·dt with wind ``wind_mps[i]`` and pitch β_i; the controller then sets
    β_{i+1} (paper incremental PID from x_i, corrected PID from x_{i+1}, or the fixed pitch).
    Returns ``state`` (n+1, 7), ``blade_pitch_rad`` (n+1; entry i is in force from step i on, the
    last is the pitch after the final update), and ``tension_n``, ``omega_dot`` (n+1) from the k1
    stage of each step plus one extra evaluation at the final state with ``wind_mps[n]``.
    """
    wind = np.asarray(wind_mps, dtype=float)
    if n_steps < 0 or wind.shape != (n_steps + 1,):
        raise FowtInputError(
            f"wind: shape {wind.shape} is not allowed; give n_steps + 1 = {n_steps + 1} samples"
        )
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise FowtInputError(f"dt: {dt_s!r} s is not allowed; use a positive, finite number of seconds")

    states = np.empty((n_steps + 1, N_STATES))
    pitch_rad = np.empty(n_steps + 1)
    tension_n = np.empty(n_steps + 1)
    omega_dot_radps2 = np.empty(n_steps + 1)
    states[0] = np.asarray(physics.initial_state, dtype=float)

    fixed = physics.fixed_blade_pitch_rad
    blade_pitch = physics.initial_blade_pitch_rad if fixed is None else float(fixed)
    if physics.incremental_pid:
        memory = paper_pid_start()
    else:
        memory = corrected_pid_start(blade_pitch, float(states[0, 6]))

    for i in range(n_steps):
        states[i + 1], k1, diagnostics = rk4_step(
            states[i], i * dt_s, dt_s, float(wind[i]), blade_pitch, waves, table, physics
        )
        pitch_rad[i] = blade_pitch
        tension_n[i] = diagnostics["tension_n"]
        omega_dot_radps2[i] = k1[5]
        if fixed is not None:
            continue
        if physics.incremental_pid:
            # The authors' one-step lag: the error comes from the rotor speed at the start of the step.
            blade_pitch, memory = paper_pitch_update(physics, blade_pitch, float(states[i, 6]), memory, dt_s)
        else:
            blade_pitch, memory = corrected_pitch_update(physics, blade_pitch, float(states[i + 1, 6]), memory, dt_s)

    final_rates, final_diagnostics = rhs(
        states[n_steps], n_steps * dt_s, float(wind[n_steps]), blade_pitch, waves, table, physics
    )
    pitch_rad[n_steps] = blade_pitch
    tension_n[n_steps] = final_diagnostics["tension_n"]
    omega_dot_radps2[n_steps] = final_rates[5]
    return {
        "state": states,
        "blade_pitch_rad": pitch_rad,
        "tension_n": tension_n,
        "omega_dot": omega_dot_radps2,
    }
