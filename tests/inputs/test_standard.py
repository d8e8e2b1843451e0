"""A trial as a function of its standard-normal inputs reproduces the seeded trial."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fowt.errors import FowtInputError
from fowt.inputs import seeds as sd
from fowt.inputs import standard
from fowt.inputs.environment import Environment
from fowt.inputs.wind import components_from_normals, synthesize_components, wind_normal_count
from fowt.model.physics import preset
from fowt.model.rotor import bundled_rotor_table
from fowt.model.run import RunSettings
from fowt.simulate import input_space, simulate_inputs, simulate_trials

RUN = RunSettings(duration_s=40.0, spin_up_s=10.0, dt_s=0.05, output_dt_s=0.5)


def test_the_study_space_has_the_issue_s_dimension():
    study_run = RunSettings(duration_s=2000.0, spin_up_s=500.0, dt_s=0.05, output_dt_s=0.5)
    space = input_space(preset("paper"), study_run)
    assert (space.n_wind, space.n_waves, space.dimension) == (80_000, 400, 80_400)


@pytest.mark.parametrize("n_samples", [2, 7, 40001])
def test_wind_from_its_normals_is_the_synthesis_bit_for_bit(n_samples):
    drawn = synthesize_components(20.0, n_samples, 0.05, np.random.default_rng(5))
    normals = np.random.default_rng(5).standard_normal(wind_normal_count(n_samples))
    given = components_from_normals(20.0, n_samples, 0.05, normals)
    for a, b in zip(drawn, given):
        np.testing.assert_array_equal(a, b)


def test_phases_round_trip_to_rounding():
    phases = 2.0 * math.pi * np.random.default_rng(1).random(100_000)
    back = standard.phases_from_normals(standard.normals_from_phases(phases))
    assert np.max(np.abs(back - phases)) < 2e-15


def test_a_trial_from_its_inputs_reproduces_the_seeded_trial():
    physics, environment, table = preset("paper"), Environment(), bundled_rotor_table()
    seeded = simulate_trials([3, 11], 2024, physics=physics, environment=environment, run=RUN,
                             rotor_table=table, progress=False)
    space = input_space(physics, RUN)
    rows = sd.seed_table(2024, [3, 11])
    inputs = np.stack([standard.trial_inputs(w, v, space) for w, v in zip(rows["wind_seed"], rows["wave_seed"])])
    rebuilt = simulate_inputs(inputs, physics=physics, environment=environment, run=RUN, rotor_table=table)
    np.testing.assert_array_equal(rebuilt["wind_speed"].values, seeded["wind_speed"].values)
    for name in ("surge", "heave", "pitch", "tendon_tension", "wave_elevation"):
        scale = float(np.max(np.abs(seeded[name].values)))
        assert np.max(np.abs(rebuilt[name].values - seeded[name].values)) <= 1e-9 * scale, name


def test_the_inputs_change_the_trial():
    physics, environment, table = preset("paper"), Environment(), bundled_rotor_table()
    space = input_space(physics, RUN)
    inputs = np.random.default_rng(0).standard_normal((2, space.dimension))
    moved = inputs.copy()
    moved[:, space.n_wind:] = -moved[:, space.n_wind:]
    a = simulate_inputs(inputs, physics=physics, environment=environment, run=RUN, rotor_table=table)
    b = simulate_inputs(moved, physics=physics, environment=environment, run=RUN, rotor_table=table)
    np.testing.assert_array_equal(a["wind_speed"].values, b["wind_speed"].values)
    assert not np.allclose(a["wave_elevation"].values, b["wave_elevation"].values)


def test_inputs_of_the_wrong_size_are_named():
    space = standard.InputSpace(8, 3)
    with pytest.raises(FowtInputError, match=r"^inputs: last dimension 10 is not allowed; this space has 11"):
        space.split(np.zeros(10))
