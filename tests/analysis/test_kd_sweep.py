"""The K_d tuning sweep (fowt.kd_sweep; MODEL.md §6 "Tuning records")."""

from __future__ import annotations

import numpy as np
import pytest

from fowt.analysis import kd_sweep
from fowt.errors import FowtInputError
from fowt.figures import kd_sweep as kd_sweep_figures
from fowt.inputs.environment import Environment
from fowt.model.physics import PAPER
from fowt.model.rotor import default_rotor_table
from fowt.model.run import RunSettings

# The bundled ROSCO table is coarse: the paper preset interpolates on it (and warns); the sweep's
# mechanics do not depend on which table is used.
pytestmark = pytest.mark.filterwarnings("ignore::fowt.model.integrate.CoarseTableWarning")

KD = [0.02, 0.1, 0.187437, 0.1, 0.6]  # 0.1 twice: same input, same result
DURATION = 60.0


@pytest.fixture(scope="module")
def sweep():
    return kd_sweep.run_kd_sweep(default_rotor_table(), PAPER, Environment(), KD, duration_s=DURATION, root_seed=5)


def test_layout_and_statistics(sweep):
    n = round(DURATION / 0.05) + 1
    assert sweep.sizes == {"kd": len(KD), "time": n}
    np.testing.assert_array_equal(sweep["kd"].values, KD)
    assert sweep["time"].values[0] == 0.0 and sweep["time"].values[-1] == pytest.approx(DURATION)  # no spin-up
    rotor = sweep["rotor_speed"].values.astype(np.float64)
    np.testing.assert_allclose(sweep["rotor_speed_std"].values, rotor.std(axis=1), rtol=1e-5)
    np.testing.assert_allclose(sweep["rotor_speed_mean"].values, rotor.mean(axis=1), rtol=1e-6)
    np.testing.assert_allclose(sweep["rotor_speed_median"].values, np.median(rotor, axis=1), rtol=1e-6)
    assert sweep["rotor_speed_std"].attrs["units"] == "rpm"
    # the sweep's initial state: rotor 1.2671 rad/s at t = 0
    np.testing.assert_allclose(rotor[:, 0], 1.2671 * 60 / (2 * np.pi), rtol=1e-6)
    assert sweep.attrs["initial_blade_pitch_rad"] == 0.30490902


def test_best_kd_is_the_argmin(sweep):
    std = sweep["rotor_speed_std"].values
    assert sweep.attrs["best_index"] == int(np.argmin(std))
    assert sweep.attrs["best_kd"] == KD[int(np.argmin(std))]
    assert sweep.attrs["best_std_rpm"] == std.min()
    assert np.ptp(std) > 0.0  # K_d matters: the runs are not all the same


def test_all_runs_share_one_wind_and_sea(sweep):
    # equal K_d -> identical runs (would differ if each run drew its own wind or waves)
    np.testing.assert_array_equal(sweep["rotor_speed"].isel(kd=1).values, sweep["rotor_speed"].isel(kd=3).values)
    assert not np.array_equal(sweep["rotor_speed"].isel(kd=0).values, sweep["rotor_speed"].isel(kd=1).values)
    # the shared wind is trial 0's wind stream of the root seed, held per 0.05 s step
    run = RunSettings(duration_s=DURATION, spin_up_s=0.0, dt_s=0.05, output_dt_s=0.05)
    wind, waves, wind_seed, wave_seed = kd_sweep.sweep_inputs(PAPER, Environment(), run, 5)
    np.testing.assert_array_equal(sweep["wind_speed"].values, wind)
    assert (sweep.attrs["wind_seed"], sweep.attrs["wave_seed"]) == (wind_seed, wave_seed)
    assert np.std(sweep["wind_speed"].values) > 0.5 and np.std(sweep["wave_elevation"].values) > 0.1
    other, *_ = kd_sweep.sweep_inputs(PAPER, Environment(), run, 6)
    assert not np.array_equal(other, wind)


def test_same_inputs_as_trial_zero_of_the_ensemble(sweep):
    from fowt.simulate import simulate_trials

    run = RunSettings(duration_s=DURATION, spin_up_s=0.0, dt_s=0.05, output_dt_s=0.05)
    physics = PAPER.replace(
        initial_state=kd_sweep.SWEEP_INITIAL_STATE,
        initial_blade_pitch_rad=kd_sweep.SWEEP_INITIAL_BLADE_PITCH_RAD,
        derivative_gain=KD[2],
    )
    trial = simulate_trials([0], 5, physics=physics, environment=Environment(), run=run,
                            rotor_table=default_rotor_table(), progress=False).isel(trial=0)
    np.testing.assert_array_equal(trial["wind_speed"].values, sweep["wind_speed"].values)
    np.testing.assert_array_equal(trial["wave_elevation"].values, sweep["wave_elevation"].values)
    np.testing.assert_allclose(trial["rotor_speed"].values, sweep["rotor_speed"].isel(kd=2).values, rtol=1e-6)


@pytest.mark.parametrize("bad", [[], [-0.1], [np.nan]])
def test_bad_kd_values(bad):
    with pytest.raises(FowtInputError, match="kd_values"):
        kd_sweep.run_kd_sweep(default_rotor_table(), PAPER, Environment(), bad, duration_s=1.0)


def test_fixed_pitch_is_refused():
    with pytest.raises(FowtInputError, match="fixed_blade_pitch"):
        kd_sweep.run_kd_sweep(default_rotor_table(), PAPER.replace(fixed_blade_pitch_rad=0.3), Environment(), [0.1], 1.0)


def test_default_grid():
    grid = kd_sweep.default_kd_values()
    assert grid.size == 200 and grid[0] == 0.02 and grid[-1] == 1.0
    assert grid[34] == pytest.approx(kd_sweep.PAPER_BEST_KD, abs=1e-6)  # the authors' index 34


def test_plot_kd_sweep_writes_png(sweep, tmp_path):
    path = tmp_path / "kd.png"
    kd_sweep_figures.plot_kd_sweep(sweep, str(path))
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 10_000
