"""The plain-NumPy reference model (fowt.reference) against MODEL.md §13 and physical invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fowt.inputs.waves import legacy_phases_rad, make_wave_field, still_water
from fowt.model import constants as c
from fowt.model import reference as ref
from fowt.model.physics import CORRECTED, PAPER, QUIRK_SWITCHES, Physics
from fowt.model.rotor import RotorTable, load_rotor_table, lookup_bilinear, lookup_nearest
from fowt.model.sea import WaveField, elevation_m

WAVE_SEED = 9071735
WAVE_REFERENCE_WIND_MPS = 20.0
DT_S = 0.05
STRUCTURE_ROWS = frozenset({1, 3, 5})  # v̇_ζ, v̇_η, ω̇: coupled through E(α)
ROTOR_ROWS = STRUCTURE_ROWS | {6}  # the thrust moves the structure, the power the rotor
KINEMATIC_ROWS = (0, 2, 4)
REST_STATE = np.array([0.0, 0.0, 37.55, 0.0, 0.0, 0.0, 1.26711])


@pytest.fixture(scope="module")
def table(aerodyn_table_path) -> RotorTable:
    return load_rotor_table(aerodyn_table_path)


def seeded_waves(physics: Physics) -> WaveField:
    """The sea of ``physics`` with the authors' phases for seed 9071735 (Q14), U_19.5 = 20 m/s."""
    return make_wave_field(physics, WAVE_REFERENCE_WIND_MPS, legacy_phases_rad(WAVE_SEED, physics.wave_components))


def assert_printed(computed: float, printed: str) -> None:
    """Agreement with a value printed in MODEL.md: 1e-8 relative, or half a unit of its last printed digit."""
    value = float(printed)
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    tolerance = 1e-12 if value == 0.0 else max(1e-8 * abs(value), 0.5 * 10.0**-decimals)
    assert abs(computed - value) <= tolerance, f"{computed!r} vs printed {printed}"


# --- MODEL.md §13 -----------------------------------------------------------------------------

SPOT_CASES = {
    "waves t=0": (
        c.INITIAL_STATE, 0.0, 20.0, 0.32, True,
        ["-0.0029984819", "-0.0126115563", "-0.0558194064", "0.0668249954",
         "-0.0003911128", "-0.011715761", "-0.0264525204"],
    ),
    "waves t=100": (
        c.INITIAL_STATE, 100.0, 23.5, 0.32, True,
        ["-0.0029984819", "-0.1711066456", "-0.0558194064", "0.266645336",
         "-0.0003911128", "-0.0222360151", "0.0987631487"],
    ),
    "no waves": (
        c.INITIAL_STATE, 0.0, 20.0, 0.32, False,
        ["-0.0029984819", "0.0310157771", "-0.0558194064", "0.1089751995",
         "-0.0003911128", "-0.0097137288", "-0.0264525204"],
    ),
    "rest, 11 m/s": (
        REST_STATE, 0.0, 11.0, 0.0, False,
        ["0", "-0.0149239232", "0", "-0.0578153463", "0", "-0.009911452", "-0.0065473486"],
    ),
}


@pytest.mark.parametrize("case", SPOT_CASES)
def test_rhs_matches_model_spot_values(table: RotorTable, case: str) -> None:
    state, t_s, wind_mps, pitch_rad, with_waves, printed = SPOT_CASES[case]
    waves = seeded_waves(PAPER) if with_waves else None
    rates, _ = ref.rhs(np.array(state), t_s, wind_mps, pitch_rad, waves, table, PAPER)
    assert rates.shape == (7,)
    for computed, expected in zip(rates, printed):
        assert_printed(float(computed), expected)


def test_wave_elevation_and_tension_diagnostic_match_model(table: RotorTable) -> None:
    waves = seeded_waves(PAPER)
    assert_printed(float(elevation_m(waves, c.INITIAL_STATE[0], 0.0)), "1.7592398943")
    _, diagnostics = ref.rhs(c.INITIAL_STATE, 0.0, 20.0, 0.32, waves, table, PAPER)
    # The paper stores the magnitude negated (Q8).
    assert_printed(diagnostics["tension_n"], "-4061797.47")


def test_lookup_matches_model_table_values(table: RotorTable) -> None:
    assert ref.lookup(table, PAPER, 1.26711 * 63 / 20, 0.30490902) == (0.087758, 0.103267)
    assert ref.lookup(table, PAPER, 1.26711 * 63 / 11, 0.0) == (0.488025, 0.771761)


def test_lookup_is_bilinear_when_switched_off_or_on_a_coarse_table(table: RotorTable) -> None:
    tsr, pitch_rad = 1.26711 * 63 / 20, 0.30490902
    pitch_deg = pitch_rad * 180.0 / math.pi
    assert ref.lookup(table, CORRECTED, tsr, pitch_rad) == lookup_bilinear(table, tsr, pitch_deg)
    assert ref.lookup(table, CORRECTED, tsr, pitch_rad) != lookup_nearest(table, tsr, pitch_deg)
    coarse = RotorTable(
        tsr=np.array([0.0, 1.0, 2.0]),
        pitch_deg=np.array([0.0, 1.0]),
        cp=np.array([[0.0, 0.1], [0.2, 0.3], [0.4, 0.5]]),
        ct=np.array([[1.0, 1.1], [1.2, 1.3], [1.4, 1.5]]),
        source="coarse test table",
    )
    assert not coarse.is_fine
    assert ref.lookup(coarse, PAPER, 0.4, 0.3 * math.pi / 180.0) == pytest.approx((0.11, 1.11), abs=1e-15)


# --- controllers ------------------------------------------------------------------------------


def test_paper_controller_first_step_from_x0(table: RotorTable) -> None:
    """§6: from x0 and β0 = 0.32 (pre-step rotor speed, e_{-1} = 0) Δ0 ≈ 0.005477 and β1 = 0.3254770."""
    result = ref.simulate(PAPER, table, np.full(2, 20.0), seeded_waves(PAPER), DT_S, 1)
    pitch_rad = result["blade_pitch_rad"]
    assert pitch_rad[0] == 0.32
    assert pitch_rad[1] - pitch_rad[0] == pytest.approx(0.005477, abs=5e-7)
    assert pitch_rad[1] == pytest.approx(0.3254770, abs=5e-8)


def test_controllers_hold_pitch_at_rated_speed() -> None:
    rated = c.RATED_ROTOR_SPEED_RADPS
    pitch, _ = ref.paper_pitch_update(PAPER, 0.32, rated, ref.paper_pid_start(), DT_S)
    assert pitch == 0.32
    memory = ref.corrected_pid_start(0.32, rated)
    for _ in range(5):
        pitch, memory = ref.corrected_pitch_update(CORRECTED, pitch, rated, memory, DT_S)
    assert pitch == pytest.approx(0.32, abs=1e-15)


def test_corrected_controller_starts_bumpless() -> None:
    """With e_prev = e(t_0) and I = β0 − P(t_0), an unchanged speed adds only the integral increment."""
    speed_radps = c.RATED_ROTOR_SPEED_RADPS + 0.002
    memory = ref.corrected_pid_start(0.32, speed_radps)
    pitch, _ = ref.corrected_pitch_update(CORRECTED, 0.32, speed_radps, memory, DT_S)
    _, integral_gain = ref.controller_gains(0.32)
    assert pitch - 0.32 == pytest.approx(DT_S * integral_gain * c.GEARBOX_RATIO * 0.002, rel=1e-9)


def test_corrected_controller_limits_without_winding_up() -> None:
    """Anti-windup: I ← β_{i+1} − P − D whenever the rate or range limit is active.

    After one rate-limited step the command no longer runs ahead of the pitch, so the next step
    is far below 8°/s·dt (a wound-up command would ramp at the limit again). Held at 45° for
    100 s, the pitch leaves the limit as soon as the error turns negative (a wound-up integral,
    +0.06 rad here, would keep it pinned).
    """
    physics, overspeed = CORRECTED, c.RATED_ROTOR_SPEED_RADPS + 0.5
    max_step_rad = c.PITCH_RATE_LIMIT_RADPS * DT_S
    memory = ref.corrected_pid_start(0.32, c.RATED_ROTOR_SPEED_RADPS)
    first, memory = ref.corrected_pitch_update(physics, 0.32, overspeed, memory, DT_S)
    second, _ = ref.corrected_pitch_update(physics, first, overspeed, memory, DT_S)
    assert first - 0.32 == pytest.approx(max_step_rad, rel=1e-12)
    assert abs(second - first) < 0.1 * max_step_rad

    pitch = 0.78
    memory = ref.corrected_pid_start(pitch, c.RATED_ROTOR_SPEED_RADPS)
    for _ in range(2000):
        pitch, memory = ref.corrected_pitch_update(physics, pitch, overspeed, memory, DT_S)
        assert pitch > c.PITCH_MAX_RAD - 1e-4  # the gain schedule may dip it by ~2e-5 rad once
    assert pitch == c.PITCH_MAX_RAD
    pitch, _ = ref.corrected_pitch_update(physics, pitch, c.RATED_ROTOR_SPEED_RADPS - 0.01, memory, DT_S)
    assert pitch < c.PITCH_MAX_RAD


def test_paper_controller_clamps_and_rate_limits() -> None:
    """§6 steps 8–9: Δ limited to ±8°/s·dt, then β clamped to [0, π/4]."""
    memory = ref.paper_pid_start()
    pitch, memory = ref.paper_pitch_update(PAPER, 0.003, c.RATED_ROTOR_SPEED_RADPS - 0.5, memory, DT_S)
    assert pitch == 0.0
    pitch, _ = ref.paper_pitch_update(PAPER, pitch, c.RATED_ROTOR_SPEED_RADPS + 0.5, memory, DT_S)
    assert pitch == c.PITCH_RATE_LIMIT_RADPS * DT_S


# --- invariants -------------------------------------------------------------------------------


def test_structure_solve_equals_closed_form_block_solve(table: RotorTable) -> None:
    """The 6×6 solve of E(α)·ẋ₁ = F equals the 3×3 block (v̇_ζ, v̇_η, ω̇) eliminated by hand (§3.1)."""
    physics, waves, state, t_s = PAPER, seeded_waves(PAPER), c.INITIAL_STATE, 3.0
    zeta, v_zeta, eta, _, alpha, omega, _ = state
    mean_elevation = ref.mean_surface_elevation_m(waves, zeta, t_s)
    h_sub = ref.submerged_height_m(physics, mean_elevation, eta)
    volume = ref.submerged_volume_m3(mean_elevation, eta, h_sub)
    drag, inertia = ref.hydrodynamic_forces(physics, waves, state, t_s, h_sub, volume)
    loads = ref.rotor_loads(physics, table, 20.0, v_zeta, alpha, omega, state[6], 0.32)
    forces = ref.total_forces(
        physics,
        ref.weight_forces(alpha),
        ref.buoyancy_forces(physics, eta, alpha, h_sub, volume),
        ref.tendon_forces(zeta, eta, alpha).forces,
        drag,
        inertia,
        ref.wind_forces(physics, loads.thrust_n, 20.0, v_zeta, alpha, omega),
    )
    f = ref.force_vector(state, forces)
    coupling_zeta = c.MASS_MOMENT_KGM * math.cos(alpha)
    coupling_eta = c.MASS_MOMENT_KGM * math.sin(alpha)
    omega_dot = (f[5] - coupling_zeta * f[1] / c.MASS_SURGE_KG - coupling_eta * f[3] / c.MASS_HEAVE_KG) / (
        c.INERTIA_TOTAL_KGM2 - coupling_zeta**2 / c.MASS_SURGE_KG - coupling_eta**2 / c.MASS_HEAVE_KG
    )
    expected = [
        f[0],
        (f[1] - coupling_zeta * omega_dot) / c.MASS_SURGE_KG,
        f[2],
        (f[3] - coupling_eta * omega_dot) / c.MASS_HEAVE_KG,
        f[4],
        omega_dot,
    ]
    rates, _ = ref.rhs(state, t_s, 20.0, 0.32, waves, table, physics)
    np.testing.assert_allclose(rates[:6], expected, rtol=1e-12, atol=0.0)
    np.testing.assert_array_equal(rates[list(KINEMATIC_ROWS)], state[[1, 3, 5]])


def test_tendons_are_mirror_symmetric() -> None:
    """Mirroring (ζ, α) → (−ζ, −α) swaps the lateral rods and flips the surge force and pitch moment."""
    zeta, eta, alpha = 1.7, 37.4, 0.012
    tendons = ref.tendon_forces(zeta, eta, alpha)
    mirrored = ref.tendon_forces(-zeta, eta, -alpha)
    np.testing.assert_allclose(
        mirrored.forces, [-tendons.forces.zeta_n, tendons.forces.eta_n, -tendons.forces.alpha_nm], rtol=1e-12
    )
    f_1, f_2, f_3 = tendons.rod_tensions_n
    np.testing.assert_allclose(mirrored.rod_tensions_n, [f_2, f_1, f_3], rtol=1e-13)
    centred = ref.tendon_forces(0.0, eta, 0.0).forces
    assert centred.zeta_n == 0.0 and centred.alpha_nm == 0.0


def test_still_water_is_time_invariant_and_equals_no_waves(table: RotorTable) -> None:
    for physics in (PAPER, CORRECTED):
        rates, diagnostics = ref.rhs(c.INITIAL_STATE, 0.0, 20.0, 0.32, None, table, physics)
        later, _ = ref.rhs(c.INITIAL_STATE, 731.25, 20.0, 0.32, None, table, physics)
        flat, flat_diagnostics = ref.rhs(c.INITIAL_STATE, 731.25, 20.0, 0.32, still_water(physics), table, physics)
        np.testing.assert_array_equal(rates, later)
        np.testing.assert_array_equal(rates, flat)
        assert diagnostics == flat_diagnostics


def single_wave(physics: Physics) -> WaveField:
    """One 0.1 Hz component of 1 m amplitude travelling along the direction of ``physics`` (Q4a)."""
    return WaveField(
        np.array([0.1]), np.array([1.0]), np.array([0.3]), physics.wave_gravity_mps2, physics.wave_direction
    )


@pytest.mark.parametrize("physics", [PAPER, CORRECTED, CORRECTED.replace(waves_against_wind=True)],
                         ids=["paper", "corrected", "corrected-against-wind"])
def test_wave_kinematics_in_the_betti_frame(physics: Physics) -> None:
    """At the surface of one plane wave: u_ζ = d·ω·η_w along +ζ, and the corrected vertical velocity
    is the downward −dη_w/dt (Q4b; the paper keeps the upward +dη_w/dt); accelerations are the time
    derivatives of the velocities."""
    waves, x_m, t_s, h_s = single_wave(physics), -2.6, 11.0, 1e-4
    omega_radps = 2.0 * math.pi * 0.1
    kin = ref.wave_kinematics(waves, physics, x_m, 0.0, t_s)
    before = ref.wave_kinematics(waves, physics, x_m, 0.0, t_s - h_s)
    after = ref.wave_kinematics(waves, physics, x_m, 0.0, t_s + h_s)
    elevation_rate_mps = (elevation_m(waves, x_m, t_s + h_s) - elevation_m(waves, x_m, t_s - h_s)) / (2 * h_s)
    vertical_sign = 1.0 if physics.wave_vertical_sign else -1.0
    surface_mps = physics.wave_direction * omega_radps * elevation_m(waves, x_m, t_s)
    assert kin.v_zeta_mps == pytest.approx(surface_mps, rel=1e-12)
    assert kin.v_eta_mps == pytest.approx(vertical_sign * elevation_rate_mps, rel=1e-7)
    assert kin.a_zeta_mps2 == pytest.approx((after.v_zeta_mps - before.v_zeta_mps) / (2 * h_s), rel=1e-7)
    assert kin.a_eta_mps2 == pytest.approx((after.v_eta_mps - before.v_eta_mps) / (2 * h_s), rel=1e-7)


def test_axial_wave_inertia_acts_along_the_floater_axis(table: RotorTable) -> None:
    """Q13 off: m_y·a_par/n_dg per strip along (−sin α, cos α), on top of (ρ_w V_g + m_x)·a_per/n_dg
    across it; a force along the axis through BS adds no pitch moment."""
    waves, state, t_s = seeded_waves(CORRECTED), c.INITIAL_STATE.copy(), 4.0
    state[4] = 0.05  # a visible tilt
    zeta, _, eta, _, alpha, _, _ = state
    s, co = math.sin(alpha), math.cos(alpha)
    h_sub = ref.submerged_height_m(CORRECTED, ref.mean_surface_elevation_m(waves, zeta, t_s), eta)
    volume = ref.submerged_volume_m3(ref.mean_surface_elevation_m(waves, zeta, t_s), eta, h_sub)
    strips = [
        ref.wave_kinematics(waves, CORRECTED, zeta, ref.strip_depth_m(CORRECTED, eta, h_sub, f * h_sub), t_s)
        for f in (0.25, 0.75)
    ]
    mean_a_per = np.mean([k.a_zeta_mps2 * co + k.a_eta_mps2 * s for k in strips])
    mean_a_par = np.mean([-k.a_zeta_mps2 * s + k.a_eta_mps2 * co for k in strips])
    _, inertia = ref.hydrodynamic_forces(CORRECTED, waves, state, t_s, h_sub, volume)
    _, across_only = ref.hydrodynamic_forces(
        CORRECTED.replace(no_axial_wave_inertia=True), waves, state, t_s, h_sub, volume
    )
    scale = (c.RHO_WATER_KGPM3 * volume + c.ADDED_MASS_SURGE_KG) * abs(mean_a_per)
    assert inertia.zeta_n * co + inertia.eta_n * s == pytest.approx(
        (c.RHO_WATER_KGPM3 * volume + c.ADDED_MASS_SURGE_KG) * mean_a_per, rel=1e-12)
    assert -inertia.zeta_n * s + inertia.eta_n * co == pytest.approx(
        c.ADDED_MASS_HEAVE_KG * mean_a_par, rel=1e-9, abs=1e-12 * scale)
    assert inertia.alpha_nm == pytest.approx(across_only.alpha_nm, rel=1e-12)


def test_corrected_drag_opposes_the_relative_velocity_components() -> None:
    """Q2 off: each drag part acts along its own unit vector, e_per = (cos α, sin α), e_par = (−sin α, cos α).

    For a rigid translation in still water both strips see the same (v_per, v_par), so the drag
    projected on e_per is −2 k_per |v_per| v_per and on e_par −(2 k_par + k_bottom) |v_par| v_par.
    """
    state = np.array([0.0, 0.3, 37.55, -0.2, 0.05, 0.0, 1.2])
    alpha = state[4]
    s, co = math.sin(alpha), math.cos(alpha)
    v_per = state[1] * co + state[3] * s
    v_par = -state[1] * s + state[3] * co
    h_sub = c.FLOATER_HEIGHT_M
    volume = ref.submerged_volume_m3(0.0, state[2], h_sub)
    drag, _ = ref.hydrodynamic_forces(CORRECTED, None, state, 0.0, h_sub, volume)
    strip_height = h_sub / 2
    k_per = 0.5 * c.DRAG_PERPENDICULAR * c.RHO_WATER_KGPM3 * 2 * c.FLOATER_RADIUS_M * strip_height
    k_par = 0.5 * c.DRAG_PARALLEL * c.RHO_WATER_KGPM3 * math.pi * 2 * c.FLOATER_RADIUS_M * strip_height
    k_bottom = 0.5 * c.DRAG_BOTTOM * c.RHO_WATER_KGPM3 * math.pi * c.FLOATER_RADIUS_M**2
    assert drag.zeta_n * co + drag.eta_n * s == pytest.approx(-2 * k_per * abs(v_per) * v_per, rel=1e-12)
    assert -drag.zeta_n * s + drag.eta_n * co == pytest.approx(
        -(2 * k_par + k_bottom) * abs(v_par) * v_par, rel=1e-10)
    assert drag.zeta_n * state[1] + drag.eta_n * state[3] < 0.0  # dissipative


def test_corrected_floater_geometry_is_bounded_and_consistent() -> None:
    """Q11: h_sub ∈ [0, h_pt] and strip depths ≤ 0 from the true draft; Q3: the corrected arm is a length."""
    lifted_eta_m = -20.0  # floater fully above the water
    assert ref.submerged_height_m(CORRECTED, 0.0, lifted_eta_m) == 0.0
    assert ref.submerged_height_m(PAPER, 0.0, lifted_eta_m) < 0.0
    assert ref.submerged_height_m(CORRECTED, 0.5, 40.0) == c.FLOATER_HEIGHT_M
    # A strip centre 5 m above the bottom of a floater whose bottom is 47 m deep sits 42 m deep.
    assert ref.strip_depth_m(CORRECTED, 47.0 - c.BS_TO_BOTTOM_M, 46.0, 5.0) == pytest.approx(-42.0, rel=1e-14)
    assert ref.strip_depth_m(CORRECTED, lifted_eta_m, 0.0, 0.0) == 0.0
    for eta_m in (36.0, 37.55, 39.0):
        assert ref.buoyancy_lever_arm_m(CORRECTED, eta_m, 47.0) == pytest.approx(23.5 - c.BS_TO_BOTTOM_M, rel=1e-14)
    still_eta_m = 47.0 - c.BS_TO_BOTTOM_M  # floater top at the still-water level: both arms agree
    assert ref.buoyancy_lever_arm_m(PAPER, still_eta_m, 47.0) == pytest.approx(
        ref.buoyancy_lever_arm_m(CORRECTED, still_eta_m, 47.0), rel=1e-14)


def _static_equilibrium(table: RotorTable, physics: Physics) -> np.ndarray:
    """Newton on (ζ, η, α) until v̇_ζ = v̇_η = ω̇ = 0 at rest (finite-difference Jacobian)."""
    state = REST_STATE.copy()
    state[6] = 0.0

    def accelerations(position: np.ndarray) -> np.ndarray:
        trial = state.copy()
        trial[[0, 2, 4]] = position
        return ref.rhs(trial, 0.0, 0.0, 0.0, None, table, physics)[0][[1, 3, 5]]

    position = state[[0, 2, 4]]
    steps = np.array([1e-4, 1e-4, 1e-6])
    for _ in range(8):
        residual = accelerations(position)
        jacobian = np.column_stack(
            [(accelerations(position + step * unit) - residual) / step for step, unit in zip(steps, np.eye(3))]
        )
        position = position - np.linalg.solve(jacobian, residual)
    state[[0, 2, 4]] = position
    return state


def test_rest_at_static_equilibrium_stays_at_rest(table: RotorTable) -> None:
    """Still water, no wind, no generator torque, rotor parked: the static equilibrium is a fixed point."""
    physics = CORRECTED.replace(generator_torque_nm=0.0, fixed_blade_pitch_rad=0.0)
    equilibrium = _static_equilibrium(table, physics)
    rates, _ = ref.rhs(equilibrium, 0.0, 0.0, 0.0, None, table, physics)
    assert np.abs(rates[[1, 3, 5]]).max() < 1e-12
    # The tendons are pretensioned: the structure sits near the design draft with a tiny tilt.
    assert abs(equilibrium[2] - 37.55) < 0.1
    assert abs(equilibrium[4]) < 1e-3
    n_steps = 200
    result = ref.simulate(
        physics.replace(initial_state=tuple(equilibrium)), table, np.zeros(n_steps + 1), None, DT_S, n_steps
    )
    np.testing.assert_allclose(result["state"], np.tile(equilibrium, (n_steps + 1, 1)), rtol=0.0, atol=1e-10)
    assert np.all(result["blade_pitch_rad"] == 0.0)


def _rates_with(physics: Physics, sea: str, table: RotorTable) -> tuple[np.ndarray, dict[str, float]]:
    waves = seeded_waves(physics) if sea == "waves" else still_water(physics)
    return ref.rhs(c.INITIAL_STATE, 7.5, 20.0, 0.32, waves, table, physics)


# Rows of dx/dt that a switch changes at x0 (nonzero velocities, α ≠ 0, 20 m/s, β = 0.32).
WAVE_SWITCHES = {
    "buoyancy_lever_arm", "waves_against_wind", "wave_vertical_sign", "truncated_wave_band",
    "wave_gravity_9_81", "still_water_kinematics_depth", "no_axial_wave_inertia",
}
DRAG_SWITCHES = {"double_drag", "parallel_drag_sign"}


def expected_changed_rows(switch: str, sea: str) -> frozenset[int]:
    if switch == "nearest_lookup":
        return ROTOR_ROWS
    if switch in DRAG_SWITCHES or (sea == "waves" and switch in WAVE_SWITCHES):
        return STRUCTURE_ROWS
    # Controller and post-processing switches, and Q12 while v_in > 0.1 m/s and ω_R > 0.01 rad/s.
    return frozenset()


@pytest.mark.parametrize("sea", ["still", "waves"])
@pytest.mark.parametrize("base", [PAPER, CORRECTED], ids=["from-paper", "from-corrected"])
@pytest.mark.parametrize("switch", sorted(QUIRK_SWITCHES))
def test_each_switch_changes_only_its_terms(table: RotorTable, switch: str, base: Physics, sea: str) -> None:
    toggled = base.replace(**{switch: not getattr(base, switch)})
    rates, diagnostics = _rates_with(base, sea, table)
    toggled_rates, toggled_diagnostics = _rates_with(toggled, sea, table)
    changed = expected_changed_rows(switch, sea)
    for row in range(7):
        scale = max(abs(rates[row]), abs(toggled_rates[row]))
        difference = abs(rates[row] - toggled_rates[row])
        if row in changed:
            assert difference > 1e-11 * scale, f"row {row} should change"
        else:
            assert difference <= 1e-13 * scale, f"row {row} should not change"
    tension_changes = diagnostics["tension_n"] != toggled_diagnostics["tension_n"]
    assert tension_changes == (switch == "tension_diagnostic")


def test_tension_diagnostic_paper_is_negated_resultant_corrected_is_mean_rod_tension(table: RotorTable) -> None:
    state = c.INITIAL_STATE
    tendons = ref.tendon_forces(state[0], state[2], state[4])
    _, paper = ref.rhs(state, 0.0, 20.0, 0.32, None, table, PAPER)
    _, corrected = ref.rhs(state, 0.0, 20.0, 0.32, None, table, CORRECTED)
    assert paper["tension_n"] == -math.hypot(tendons.forces.zeta_n, tendons.forces.eta_n) / 8
    assert corrected["tension_n"] == pytest.approx(sum(tendons.rod_tensions_n) / 8, rel=1e-15)
    assert corrected["tension_n"] > 0 > paper["tension_n"]


def test_reversed_inflow_reverses_thrust_only_when_corrected(table: RotorTable) -> None:
    """Q12: the paper's v_in² pushes downwind even in reversed flow; |v_in|·v_in pushes upwind."""
    state = REST_STATE
    for physics, sign in ((PAPER, 1.0), (CORRECTED, -1.0)):
        _, diagnostics = ref.rhs(state, 0.0, -4.0, 0.0, None, table, physics)
        assert np.sign(diagnostics["thrust_n"] * diagnostics["ct"]) == sign
    rates, diagnostics = ref.rhs(state * [1, 1, 1, 1, 1, 1, 0], 0.0, 0.0, 0.0, None, table, CORRECTED)
    assert np.all(np.isfinite(rates)) and diagnostics["tsr"] == 0.0
    _, slow_inflow = ref.rhs(state, 0.0, 0.05, 0.0, None, table, CORRECTED)
    assert slow_inflow["tsr"] == state[6] * c.ROTOR_RADIUS_M / ref.MIN_INFLOW_FOR_TSR_MPS
    parked = state * [1, 1, 1, 1, 1, 1, 0]
    rates, diagnostics = ref.rhs(parked, 0.0, 20.0, 0.0, None, table, CORRECTED)
    expected = (diagnostics["aero_power_w"] / ref.MIN_ROTOR_SPEED_FOR_TORQUE_RADPS
                - c.GEARBOX_RATIO * CORRECTED.generator_torque_nm) / c.DRIVETRAIN_INERTIA_KGM2
    assert rates[6] == pytest.approx(expected, rel=1e-14)


# --- simulate ---------------------------------------------------------------------------------


@pytest.mark.parametrize("physics", [PAPER, CORRECTED], ids=["paper", "corrected"])
def test_short_simulation_is_finite_and_consistent(table: RotorTable, physics: Physics) -> None:
    n_steps = 400  # 20 s
    wind_mps = np.full(n_steps + 1, 20.0)
    result = ref.simulate(physics, table, wind_mps, None, DT_S, n_steps)
    state, pitch_rad = result["state"], result["blade_pitch_rad"]
    assert state.shape == (n_steps + 1, 7)
    for key in ("blade_pitch_rad", "tension_n", "omega_dot"):
        assert result[key].shape == (n_steps + 1,)
        assert np.all(np.isfinite(result[key]))
    assert np.all(np.isfinite(state))
    np.testing.assert_array_equal(state[0], physics.initial_state)
    assert np.all((pitch_rad >= 0.0) & (pitch_rad <= c.PITCH_MAX_RAD))
    assert np.abs(np.diff(pitch_rad)).max() <= c.PITCH_RATE_LIMIT_RADPS * DT_S * (1 + 1e-12)
    # The structure stays near its operating point: surge within metres, heave within centimetres.
    assert np.abs(state[:, 0]).max() < 5.0 and np.abs(state[:, 2] - 37.55).max() < 0.2
    # The diagnostics at both ends come from plain RHS evaluations.
    first_rates, first = ref.rhs(state[0], 0.0, 20.0, pitch_rad[0], None, table, physics)
    last_rates, last = ref.rhs(state[-1], n_steps * DT_S, 20.0, pitch_rad[-1], None, table, physics)
    assert (result["omega_dot"][0], result["tension_n"][0]) == (first_rates[5], first["tension_n"])
    assert (result["omega_dot"][-1], result["tension_n"][-1]) == (last_rates[5], last["tension_n"])


def test_fixed_pitch_is_held(table: RotorTable) -> None:
    physics = PAPER.replace(fixed_blade_pitch_rad=0.30490902)
    result = ref.simulate(physics, table, np.full(21, 20.0), None, DT_S, 20)
    assert np.all(result["blade_pitch_rad"] == 0.30490902)


def test_halving_dt_changes_corrected_run_little_but_paper_run_much(table: RotorTable) -> None:
    """RK4 + a zero-order-hold controller: the corrected run converges at first order in dt.

    20 s at 20 m/s from x0: halving dt from 0.05 s moves every state component by < 1e-4 (SI units;
    measured 1.8e-5 rad/s in rotor speed, 1.3e-5 m in surge). The paper's incremental PID is a
    different law at each dt (Q6), so there the change is at least ten times larger.
    """
    differences = {}
    for physics in (CORRECTED, PAPER):
        coarse = ref.simulate(physics, table, np.full(401, 20.0), None, 0.05, 400)["state"]
        fine = ref.simulate(physics, table, np.full(801, 20.0), None, 0.025, 800)["state"][::2]
        differences[physics.name] = np.abs(coarse - fine).max()
    assert differences["corrected"] < 1e-4
    assert differences["paper"] > 10 * differences["corrected"]


def test_simulate_rejects_a_wind_series_of_the_wrong_length(table: RotorTable) -> None:
    with pytest.raises(ValueError, match="n_steps \\+ 1"):
        ref.simulate(PAPER, table, np.full(10, 20.0), None, DT_S, 10)
