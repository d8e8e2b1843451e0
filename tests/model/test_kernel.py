"""The numba kernel against the slow reference, MODEL.md §13 and the physics invariants."""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
import pytest

from fowt.inputs import waves as wv
from fowt.model import constants as c
from fowt.model import integrate as integ
from fowt.model import physics as presets
from fowt.model import reference as ref
from fowt.model import sea as sea_model
from fowt.model.kernel import rk4 as k
from fowt.model.kernel.lanes import LANES
from fowt.model.kernel.lookup import rotor_coefficients
from fowt.model.kernel.wave_sums import wave_kinematics, wave_products
from fowt.model.rotor import default_rotor_table, load_rotor_table
from fowt.model.run import RunSettings
from fowt.model.trajectories import to_dataset
from fowt.simulate import output_times_s, simulate_series

SEED = 9071735


@pytest.fixture(scope="module")
def aerodyn(aerodyn_table_path):
    return load_rotor_table(aerodyn_table_path)


def paper_sea(physics=presets.PAPER, seed=SEED):
    return wv.make_wave_field(physics, 20.0, wv.legacy_phases_rad(seed, physics.wave_components))


SPOT_CASES = [
    # (state, t, wind, beta, waves, expected dx/dt) from MODEL.md §13
    (c.INITIAL_STATE, 0.0, 20.0, 0.32, True,
     [-0.0029984819, -0.0126115563, -0.0558194064, 0.0668249954, -0.000391112846, -0.011715761, -0.0264525204]),
    (c.INITIAL_STATE, 100.0, 23.5, 0.32, True,
     [-0.0029984819, -0.1711066456, -0.0558194064, 0.266645336, -0.000391112846, -0.0222360151, 0.0987631487]),
    (c.INITIAL_STATE, 0.0, 20.0, 0.32, False,
     [-0.0029984819, 0.0310157771, -0.0558194064, 0.1089751995, -0.000391112846, -0.0097137288, -0.0264525204]),
    (np.array([0, 0, 37.55, 0, 0, 0, 1.26711]), 0.0, 11.0, 0.0, False,
     [0, -0.0149239232, 0, -0.0578153463, 0, -0.009911452, -0.0065473486]),
]


@pytest.mark.parametrize("state, t, wind, beta, with_waves, expected", SPOT_CASES)
def test_rhs_spot_values(aerodyn, state, t, wind, beta, with_waves, expected):
    dxdt, _ = integ.rhs(presets.PAPER, aerodyn, state, t, wind, beta, paper_sea() if with_waves else None)
    np.testing.assert_allclose(dxdt, expected, rtol=1e-8, atol=1e-12)


def test_tension_diagnostic_spot_value(aerodyn):
    _, tension = integ.rhs(presets.PAPER, aerodyn, c.INITIAL_STATE, 0.0, 20.0, 0.32, paper_sea())
    assert tension == pytest.approx(-4_061_797.47, rel=1e-9)


def _random_states(rng, n):
    jitter = np.array([1.5, 0.4, 1.0, 0.3, 0.02, 0.004, 0.1])
    return c.INITIAL_STATE + jitter * rng.uniform(-1, 1, (n, 7))


@pytest.mark.parametrize("preset_name", ["paper", "corrected"])
def test_rhs_matches_reference(aerodyn, preset_name):
    physics = presets.preset(preset_name)
    sea = paper_sea(physics)
    rng = np.random.default_rng(3)
    for state in _random_states(rng, 6):
        t = rng.uniform(0, 2000)
        wind = rng.uniform(8, 26)
        beta = rng.uniform(0, 0.6)
        dxdt, tension = integ.rhs(physics, aerodyn, state, t, wind, beta, sea)
        expected, diag = ref.rhs(state, t, wind, beta, sea, aerodyn, physics)
        np.testing.assert_allclose(dxdt, expected, rtol=1e-10, atol=1e-10)
        assert tension == pytest.approx(diag["tension_n"], rel=1e-12)


@pytest.mark.parametrize("switch", list(presets.QUIRK_SWITCHES))
def test_each_switch_matches_reference(aerodyn, switch):
    physics = presets.CORRECTED.replace(**{switch: True})
    sea = paper_sea(physics)
    state = c.INITIAL_STATE + np.array([0.7, 0.2, -0.8, 0.15, 0.01, 0.002, -0.03])
    dxdt, tension = integ.rhs(physics, aerodyn, state, 321.7, 17.0, 0.25, sea)
    expected, diag = ref.rhs(state, 321.7, 17.0, 0.25, sea, aerodyn, physics)
    np.testing.assert_allclose(dxdt, expected, rtol=1e-10, atol=1e-10)
    assert tension == pytest.approx(diag["tension_n"], rel=1e-12)


def _direct_sums(field, x, z0, z1, t):
    mean = np.mean([sea_model.elevation_m(field, x + dx, t) for dx in (0.0, c.FLOATER_RADIUS_M, -c.FLOATER_RADIUS_M)])
    return mean, np.array(sea_model.kinematics(field, x, z0, t) + sea_model.kinematics(field, x, z1, t))


@pytest.mark.parametrize("physics", [presets.PAPER, presets.CORRECTED], ids=["paper", "corrected"])
def test_wave_recurrence_matches_direct_sums(physics):
    """The phasor and depth recurrences reproduce the 400/800-term direct sums to 1e-11."""
    rng = np.random.default_rng(5)
    fields = [wv.make_wave_field(physics, 20.0, wv.stream_phases_rad(rng, physics.wave_components))
              for _ in range(LANES)]
    groups = integ._groups(LANES)
    k_re, k_im, _ = integ._lane_amplitudes(fields, groups, physics.wave_components)
    prm = integ.kernel_parameters(physics, default_rotor_table(), fields[0])
    mean_weights, _ = integ._sum_weights(fields[0])
    for t in (0.0, 733.25, 1999.95):
        x = rng.uniform(-8, 4, LANES)
        z1 = rng.uniform(-12, 0, LANES)
        # the paper's strips sit at −0.75 and −0.25 h_sub, and the kernel relies on z0 = 3 z1 there
        z0 = 3.0 * z1 if physics.still_water_kinematics_depth else rng.uniform(-40, -20, LANES)
        y_re = np.empty((physics.wave_components, LANES))
        y_im = np.empty_like(y_re)
        elevation = np.empty(LANES)
        kin = np.empty((8, LANES))
        wave_products(prm, t, x, k_re[0], k_im[0], mean_weights, y_re, y_im, elevation)
        wave_kinematics(prm, z0, z1, fields[0].omegas_radps, y_re, y_im, kin)
        for lane in range(LANES):
            mean, kinematics = _direct_sums(fields[lane], x[lane], z0[lane], z1[lane], t)
            assert abs(elevation[lane] - mean) < 1e-11
            np.testing.assert_allclose(kin[:, lane], kinematics, rtol=0, atol=1e-11)


@pytest.mark.parametrize("scale", [1e-9, 1.0, 40.0, 3000.0, 1e6])
def test_call_free_sin_cos_matches_math(scale):
    """The kernel's arithmetic sin/cos vs math, within one unit of the last place of 1 (relative for tiny
    angles): pitch angles, the chirp's tiny angles and phases 2π f t up to long times."""
    from fowt.model.kernel.trig import sin_cos

    compiled = numba.njit(lambda x: sin_cos(x))
    for x in np.random.default_rng(13).uniform(-scale, scale, 2000):
        sine, cosine = compiled(x)
        assert abs(sine - math.sin(x)) <= 2.3e-16 and abs(cosine - math.cos(x)) <= 2.3e-16
        assert abs(sine - math.sin(x)) <= 2.3e-16 * abs(math.sin(x)) or scale >= 1.0


def test_nearest_lookup_matches_reference(aerodyn):
    from fowt.model.rotor import lookup_nearest

    rng = np.random.default_rng(11)
    for tsr, pitch in zip(rng.uniform(-11, 20, 300), rng.uniform(-6, 46, 300)):
        got = rotor_coefficients(aerodyn.tsr, aerodyn.pitch_deg, aerodyn.cp, aerodyn.ct, tsr, pitch, True)
        assert got == lookup_nearest(aerodyn, tsr, pitch)
    exact_tie = 0.5 * (aerodyn.pitch_deg[100] + aerodyn.pitch_deg[101])
    got = rotor_coefficients(aerodyn.tsr, aerodyn.pitch_deg, aerodyn.cp, aerodyn.ct, 4.0, exact_tie, True)
    assert got == lookup_nearest(aerodyn, 4.0, exact_tie)


def test_bilinear_lookup_matches_reference():
    from fowt.model.rotor import lookup_bilinear

    table = default_rotor_table()
    rng = np.random.default_rng(12)
    for tsr, pitch in zip(rng.uniform(0, 16, 300), rng.uniform(-7, 33, 300)):
        got = rotor_coefficients(table.tsr, table.pitch_deg, table.cp, table.ct, tsr, pitch, False)
        np.testing.assert_allclose(got, lookup_bilinear(table, tsr, pitch), rtol=1e-13, atol=1e-15)


def _short_inputs(physics, n, run, seed=0):
    rng = np.random.default_rng(seed)
    wind = 20.0 + np.cumsum(rng.normal(0, 0.05, (n, run.n_steps + 1)), axis=1)
    seas = [wv.make_wave_field(physics, 20.0, wv.stream_phases_rad(rng, physics.wave_components)) for _ in range(n)]
    return wind, seas


@pytest.mark.parametrize("preset_name, tolerance", [("paper", 1e-7), ("corrected", 1e-9)])
def test_trajectory_matches_reference(aerodyn, preset_name, tolerance):
    """30 s of RK4 with waves, turbulent-like wind and the controller, kernel vs reference."""
    physics = presets.preset(preset_name)
    run = RunSettings(duration_s=30.0, spin_up_s=0.0, dt_s=0.05, output_dt_s=0.05)
    wind, seas = _short_inputs(physics, 1, run)
    raw = integ.integrate(physics, aerodyn, run, wind, seas)
    expected = ref.simulate(physics, aerodyn, wind[0], seas[0], run.dt_s, run.n_steps)
    state = raw[k.CH_STATE : k.CH_STATE + 7, 0].T
    scale = np.abs(expected["state"]).max(axis=0) + 1e-3
    assert np.max(np.abs(state - expected["state"]) / scale) < tolerance
    np.testing.assert_allclose(raw[k.CH_BLADE_PITCH, 0], expected["blade_pitch_rad"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(raw[k.CH_TENSION, 0], expected["tension_n"], rtol=1e-8)


def test_trajectory_is_bitwise_independent_of_batch_and_threads():
    physics = presets.PAPER
    table = default_rotor_table()
    run = RunSettings(duration_s=20.0, spin_up_s=5.0, dt_s=0.05, output_dt_s=0.5)
    n = 2 * LANES + 3
    wind, seas = _short_inputs(physics, n, run, seed=4)
    seas[5] = None
    full = integ.integrate(physics, table, run, wind, seas, threads=2)
    for pick in ([0], [5], [n - 1], [n - 1, 0, 5], list(range(n))[::-1]):
        part = integ.integrate(physics, table, run, wind[pick], [seas[i] for i in pick], threads=1)
        assert np.array_equal(part, full[:, pick], equal_nan=True)


def test_steady_20mps_matches_model_section_13(aerodyn):
    """Still water, 20 m/s, β = 0.30490902: rotor 12.127 rpm, surge 2.10 m, heave −0.006 m, pitch 0.096°."""
    physics = presets.PAPER.replace(fixed_blade_pitch_rad=0.30490902)
    run = RunSettings(duration_s=3000.0, spin_up_s=2500.0, dt_s=0.05, output_dt_s=0.5)
    ds = simulate_series(np.full((1, run.n_steps + 1), 20.0), [None], physics=physics, run=run, rotor_table=aerodyn)
    assert float(ds.rotor_speed.mean()) == pytest.approx(12.127, abs=0.002)
    assert float(ds.surge.mean()) == pytest.approx(2.10, abs=0.01)
    assert 0.02 < float(ds.surge.std()) < 0.08
    assert float(ds.heave.mean()) == pytest.approx(-0.006, abs=0.001)
    assert float(ds.pitch.mean()) == pytest.approx(0.096, abs=0.002)


def test_steady_11mps_matches_model_section_13(aerodyn):
    physics = presets.PAPER.replace(fixed_blade_pitch_rad=0.0, generator_torque_nm=40_400.0)
    run = RunSettings(duration_s=3000.0, spin_up_s=2500.0, dt_s=0.05, output_dt_s=0.5)
    ds = simulate_series(np.full((1, run.n_steps + 1), 11.0), [None], physics=physics, run=run, rotor_table=aerodyn)
    assert float(ds.rotor_speed.mean()) == pytest.approx(12.089, abs=0.002)
    assert float(ds.surge.mean()) == pytest.approx(3.728, abs=0.005)
    assert float(ds.heave.mean()) == pytest.approx(-0.037, abs=0.001)
    assert float(ds.pitch.mean()) == pytest.approx(0.188, abs=0.002)


def test_output_wave_elevation_matches_authors_series(wave_reference_path):
    """The kernel's output elevation (phasor recurrence) equals the authors' direct sums to 1e-11.

    The direct sum (``fowt.model.sea_model.elevation_m``) reproduces their rounding to 1e-12 (test_waves); an
    exact method cannot do better than their own rounding, ~1e-13 per component at t = 2000 s.
    """
    reference = np.load(wave_reference_path)
    run = RunSettings()
    ds = simulate_series(
        np.full((1, run.n_steps + 1), 20.0), [paper_sea()], physics=presets.PAPER, run=run,
        rotor_table=default_rotor_table(),
    )
    expected = reference["wave_eta"][run.spin_up_steps :: run.output_stride]
    np.testing.assert_allclose(ds.wave_elevation.values[0], expected, rtol=0, atol=1e-11)


def test_corrected_halving_dt_converges():
    """Corrected preset (smooth RHS, dt-independent controller): dt 0.05 vs 0.025 over 600 s.

    RK4 with zero-order-held wind and a controller sampled once per step is first order in dt
    overall; the bound (2 cm, 0.02°, 0.02 rpm) is what 600 s of 20 m/s turbulent-like wind gives.
    """
    physics = presets.CORRECTED
    table = default_rotor_table()
    coarse = RunSettings(duration_s=600.0, spin_up_s=0.0, dt_s=0.05, output_dt_s=0.5)
    fine = RunSettings(duration_s=600.0, spin_up_s=0.0, dt_s=0.025, output_dt_s=0.5)
    wind, seas = _short_inputs(physics, 1, coarse, seed=9)
    wind_fine = np.repeat(wind, 2, axis=1)[:, : fine.n_steps + 1]
    a = simulate_series(wind, seas, physics=physics, run=coarse, rotor_table=table)
    b = simulate_series(wind_fine, seas, physics=physics, run=fine, rotor_table=table)
    assert float(np.abs(a.surge - b.surge).max()) < 0.02
    assert float(np.abs(a.heave - b.heave).max()) < 0.02
    assert float(np.abs(a.pitch - b.pitch).max()) < 0.02
    assert float(np.abs(a.rotor_speed - b.rotor_speed).max()) < 0.02


def test_paper_controller_depends_on_dt():
    """The paper's incremental PID is a different law at another dt (Q6): the same check fails there."""
    physics = presets.PAPER
    table = default_rotor_table()
    coarse = RunSettings(duration_s=200.0, spin_up_s=0.0, dt_s=0.05, output_dt_s=0.5)
    fine = RunSettings(duration_s=200.0, spin_up_s=0.0, dt_s=0.025, output_dt_s=0.5)
    wind, seas = _short_inputs(physics, 1, coarse, seed=9)
    a = simulate_series(wind, seas, physics=physics, run=coarse, rotor_table=table)
    b = simulate_series(np.repeat(wind, 2, axis=1)[:, : fine.n_steps + 1], seas, physics=physics, run=fine,
                        rotor_table=table)
    assert float(np.abs(a.blade_pitch - b.blade_pitch).max()) > 0.1


def test_still_water_constant_wind_settles():
    """No waves and constant wind with the controller: the rotor settles near rated speed."""
    physics = presets.CORRECTED
    run = RunSettings(duration_s=1200.0, spin_up_s=900.0)
    ds = simulate_series(np.full((1, run.n_steps + 1), 20.0), [None], physics=physics, run=run,
                         rotor_table=default_rotor_table())
    assert float(ds.rotor_speed.mean()) == pytest.approx(c.RATED_ROTOR_SPEED_RADPS * 60 / (2 * np.pi), abs=0.05)
    assert float(ds.rotor_speed.std()) < 0.03
    assert float(ds.wave_elevation.std()) == 0.0


def test_fixed_pitch_holds_blade_pitch():
    physics = presets.PAPER.replace(fixed_blade_pitch_rad=0.2)
    run = RunSettings(duration_s=50.0, spin_up_s=0.0)
    ds = simulate_series(np.full((1, run.n_steps + 1), 15.0), [None], physics=physics, run=run,
                         rotor_table=default_rotor_table())
    np.testing.assert_array_equal(ds.blade_pitch.values, np.degrees(0.2) + 0 * ds.blade_pitch.values)


def test_controller_respects_limits():
    # The kernel itself: after the drop to 6 m/s the constant generator torque drives the starved rotor
    # backwards, out of the envelope that fowt.simulate refuses, but the pitch must still obey its limits.
    run = RunSettings(duration_s=300.0, spin_up_s=0.0, output_dt_s=0.05)
    wind = np.where(np.arange(run.n_steps + 1) * run.dt_s < 150, 25.0, 6.0)[None, :]
    for physics in (presets.PAPER, presets.CORRECTED):
        raw = integ.integrate(physics, default_rotor_table(), run, wind, [None])
        ds = to_dataset(raw, output_times_s(run), physics, np.arange(1))
        pitch = ds.blade_pitch.values[0]
        assert pitch.min() >= 0.0 and pitch.max() <= 45.0
        assert np.abs(np.diff(pitch)).max() <= 8.0 * run.dt_s * (1 + 1e-9)
        assert pitch.min() == 0.0


def test_pitch_acceleration_switch():
    run = RunSettings(duration_s=60.0, spin_up_s=10.0, output_dt_s=0.05)
    inputs = np.full((1, run.n_steps + 1), 20.0)
    table = default_rotor_table()
    paper = simulate_series(inputs, [None], physics=presets.PAPER, run=run, rotor_table=table)
    diff = np.diff(paper.pitch_rate.values[0])
    np.testing.assert_array_equal(paper.pitch_acceleration.values[0], np.append(diff, diff[-1]))
    # Bilinear lookup keeps the forces smooth, so that central differences can follow them.
    smooth = presets.PAPER.replace(pitch_acceleration_per_sample=False, nearest_lookup=False)
    fixed = simulate_series(inputs, [None], physics=smooth, run=run, rotor_table=table)
    per_second = np.gradient(fixed.pitch_rate.values[0], run.output_dt_s)
    assert fixed.pitch_acceleration.attrs["units"] == "degree s-2"
    error = np.abs(fixed.pitch_acceleration.values[0] - per_second)[1:-1]
    assert error.max() < 0.01 * np.abs(per_second).max()


def test_kernel_cache_is_stamped_with_every_module_it_inlines():
    """An edit to an inlined module (or the constants) must recompile the kernel, not reuse its cache."""
    from fowt.model.kernel import jit as kernel_jit

    names = {path.name for path in kernel_jit.KERNEL_SOURCES}
    assert {"rk4.py", "rhs.py", "wave_sums.py", "lookup.py", "controller.py", "constants.py"} <= names
    for function in (k.integrate_batch, k.integrate_group, rotor_coefficients):
        assert function._cache._impl.locator.get_source_stamp() == kernel_jit.kernel_sources_digest()


TRIALS_IN_A_PROCESS = """
import sys, warnings
import numpy as np
from fowt.inputs.environment import Environment
from fowt.inputs.seeds import seed_table
from fowt.model import integrate as integ, physics as presets
from fowt.model.rotor import default_rotor_table
from fowt.model.run import RunSettings
from fowt.simulate import trial_seas, trial_winds_mps

warnings.simplefilter("ignore")
physics, run = presets.preset("paper"), RunSettings(duration_s=100.0, spin_up_s=0.0)
seeds = seed_table(2024, range(64))
wind = trial_winds_mps(seeds["wind_seed"], Environment(), run)
seas = trial_seas(seeds["wave_seed"], physics, Environment(), "seedsequence")
np.save(sys.argv[1], integ.integrate(physics, default_rotor_table(), run, wind, seas, threads=1))
"""


def test_the_process_that_compiles_the_kernel_runs_what_later_processes_load(tmp_path):
    """numba's freshly compiled kernel and the one loaded from its cache differ in the last bits
    (every one of these 64 trajectories, without the child compile of integrate._run_cached)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env.pop(integ.COMPILING_CHILD, None)
    for name in ("first", "second"):
        subprocess.run([sys.executable, "-c", TRIALS_IN_A_PROCESS, str(tmp_path / f"{name}.npy")], env=env,
                       check=True, timeout=600)
        if name == "first":  # the first process found no cache and had one made
            assert list((tmp_path / "cache").rglob("rk4.integrate_batch-*.nbi"))
    first, second = np.load(tmp_path / "first.npy"), np.load(tmp_path / "second.npy")
    assert np.array_equal(first, second, equal_nan=True)


def test_physics_is_frozen_dataclass():
    with pytest.raises(dataclasses.FrozenInstanceError):
        presets.PAPER.double_drag = False  # type: ignore[misc]


@pytest.mark.parametrize("preset_name", ["paper", "corrected"])
def test_every_lane_computes_the_same_trajectory(preset_name):
    """The same inputs in all LANES positions of a group (and in a second, partly filled group) agree bitwise."""
    physics = presets.preset(preset_name)
    run = RunSettings(duration_s=30.0, spin_up_s=0.0, dt_s=0.05, output_dt_s=0.05)
    wind, seas = _short_inputs(physics, 1, run, seed=21)
    n = LANES + 3
    raw = integ.integrate(physics, default_rotor_table(), run, np.repeat(wind, n, axis=0), seas * n, threads=1)
    for lane in range(1, n):
        assert np.array_equal(raw[:, lane], raw[:, 0])
