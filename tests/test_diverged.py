"""Diverged trajectories (``diverged_trials``): stopped with an error naming them, or excluded:
NaN in the block, listed in its attributes and the ensemble's, left out when the ensemble is opened."""

from __future__ import annotations

import numpy as np
import pytest

from fowt import store
from fowt.errors import FowtInputError
from fowt.model.limits import TRAJECTORY_ENVELOPE
from fowt.simulate import check_envelope, exclude_diverged
from tests.test_store import fake_block


def clean_block(start: int, stop: int) -> object:
    """A fake block inside the model's envelope everywhere."""
    ds = fake_block(start, stop)
    for name, (low, high) in TRAJECTORY_ENVELOPE.items():
        if name in ds:
            ds[name] = ds[name].clip(max(low, -1e6) + 1e-3, min(high, 1e6) - 1e-3)
    return ds


def diverging_block(start: int, stop: int, bad: dict[int, float]) -> object:
    """A fake block whose rotor speed leaves the envelope (±60 rpm) in the trials of ``bad`` at t = value."""
    ds = clean_block(start, stop)
    for trial, at_s in bad.items():
        ds["rotor_speed"].loc[{"trial": trial, "time": slice(at_s, None)}] = -1e5
    return ds


def test_stop_names_the_earliest_diverged_trial():
    ds = diverging_block(0, 6, {4: 1.0, 2: 3.0})
    with pytest.raises(FowtInputError, match=r"^trial 4: rotor_speed is -100000 rpm at t = 1 s after the spin-up, "
                                             r"outside the model's envelope -60 \.\. 60 rpm; the trajectory diverged"):
        check_envelope(ds)
    check_envelope(clean_block(0, 6))


def test_exclude_marks_every_diverged_trial_and_leaves_the_rest_untouched():
    clean = clean_block(0, 6)
    ds = exclude_diverged(diverging_block(0, 6, {4: 1.0, 2: 3.0}))
    assert [entry["trial"] for entry in ds.attrs["diverged_trials"]] == [2, 4]
    assert ds.attrs["diverged_trials"][1]["reason"].startswith("trial 4: rotor_speed is -100000 rpm at t = 1 s")
    for name in ("surge", "rotor_speed", "pitch"):
        assert np.isnan(ds[name].sel(trial=[2, 4]).values).all(), name
        np.testing.assert_array_equal(ds[name].sel(trial=[0, 1, 3, 5]).values, clean[name].sel(trial=[0, 1, 3, 5]).values)
    assert "diverged_trials" not in exclude_diverged(clean_block(0, 6)).attrs


def test_the_ensemble_lists_every_block_s_diverged_trials_and_opening_leaves_them_out(tmp_path):
    results = tmp_path / "results"
    paths = []
    for start, stop, bad in ((0, 4, {1: 0.0}), (4, 8, {}), (8, 12, {9: 2.0, 11: 0.5})):
        path = store.block_path(results, "h" * 16, start, stop)
        store.write_block(exclude_diverged(diverging_block(start, stop, bad)), path, attrs={"config_hash": "h" * 16})
        paths.append(path)
    store.build_ensemble(paths, results / "ensemble.zarr")
    ensemble = store.open_ensemble(results)
    assert ensemble["trial"].values.tolist() == [0, 2, 3, 4, 5, 6, 7, 8, 10]
    assert ensemble.attrs["excluded_trials"] == 3
    assert [e["trial"] for e in store.diverged_trials(ensemble.attrs)] == [1, 9, 11]
    every = store.open_ensemble(results, include_diverged=True)
    assert every.sizes["trial"] == 12 and np.isnan(every["surge"].sel(trial=9).values).all()
    assert not np.isnan(ensemble["surge"].values).any()


def test_the_corrected_physics_drives_trial_7361_s_rotor_backwards_and_exclude_keeps_the_run():
    """A wind lull of trial 7361 (seed root 2024, the study's) against the corrected preset's
    controller: the rotor reverses during the spin-up (docs/studies.md)."""
    from fowt.inputs.environment import Environment
    from fowt.model.physics import preset
    from fowt.model.rotor import load_rotor_table
    from fowt.model.rotor_sources import RotorSource
    from fowt.model.run import RunSettings
    from fowt.simulate import simulate_trials

    options = dict(physics=preset("corrected"), environment=Environment(),
                   run=RunSettings(duration_s=2000.0, spin_up_s=500.0, dt_s=0.05, output_dt_s=0.5),
                   rotor_table=load_rotor_table(RotorSource.resolve("aerodyn", None).file()), progress=False)
    with pytest.raises(FowtInputError, match=r"^trial 7361: rotor_speed is -19\d{4} rpm at t = 0 s"):
        simulate_trials([7361], 2024, **options)
    ds = simulate_trials([7360, 7361], 2024, diverged="exclude", **options)
    assert [e["trial"] for e in ds.attrs["diverged_trials"]] == [7361]
    assert np.isfinite(ds["surge"].sel(trial=7360).values).all()
    with pytest.raises(FowtInputError, match="diverged: 'maybe' is not allowed; use one of stop, exclude"):
        simulate_trials([7360], 2024, diverged="maybe", **options)
