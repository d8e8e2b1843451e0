"""Controlled re-runs, similarity and the wind-versus-wave verdict (fowt.reruns)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from fowt.analysis import reruns
from fowt.errors import FowtInputError
from fowt.inputs.environment import Environment
from fowt.inputs.seeds import Stream, trial_seed
from fowt.model.physics import PAPER
from fowt.model.rotor import default_rotor_table
from fowt.model.run import RunSettings
from fowt.simulate import simulate_trials

pytestmark = pytest.mark.filterwarnings("ignore::fowt.model.integrate.CoarseTableWarning")

RUN = RunSettings(duration_s=150.0, spin_up_s=30.0, dt_s=0.05, output_dt_s=0.5)
ROOT = 2024
R = 3


@pytest.fixture(scope="module")
def setup() -> reruns.SimulationSetup:
    return reruns.SimulationSetup(PAPER, Environment(), RUN, default_rotor_table(), "seedsequence", ROOT)


@pytest.fixture(scope="module")
def ensemble(setup) -> xr.Dataset:
    return simulate_trials([0, 1, 2], ROOT, physics=PAPER, environment=setup.environment, run=RUN,
                           rotor_table=setup.rotor_table, progress=False)


def event_row(ensemble: xr.Dataset, trial: int) -> dict:
    row = ensemble.sel(trial=trial)
    return {"trial": trial, "category": "long_correlated", "start_s": 40.0, "end_s": 100.0,
            "wind_seed": int(row.wind_seed), "wave_seed": int(row.wave_seed)}


@pytest.fixture(scope="module")
def families(setup, ensemble) -> dict[str, xr.Dataset]:
    return reruns.run_reruns(event_row(ensemble, 1), setup, R, original=ensemble.sel(trial=[1]))


def test_identical_inputs_reproduce_the_original_bitwise(ensemble, families):
    original = families["original"].isel(realization=0)
    stored = ensemble.sel(trial=1)
    for name in stored.data_vars:
        if stored[name].dims == ("time",):
            np.testing.assert_array_equal(original[name].values, stored[name].values, err_msg=name)
    diffs = json.loads(families["original"].attrs["reproduction_max_abs_diff"])
    assert diffs["pitch"] == 0.0 and diffs["surge"] == 0.0


def test_families_keep_what_they_say_they_keep(ensemble, families):
    stored = ensemble.sel(trial=1)
    assert set(families) == set(reruns.FAMILIES)
    assert {f: ds.sizes["realization"] for f, ds in families.items()} == {
        "original": 1, "same_wind_new_waves": R, "same_waves_new_wind": R,
        "same_waves_constant_wind": 1, "same_wind_still_water": 1,
    }
    for ds in (families["same_wind_new_waves"], families["same_wind_still_water"]):
        for member in reruns.realizations(ds):
            np.testing.assert_array_equal(member["wind_speed"].values, stored["wind_speed"].values)
            assert not np.allclose(member["wave_elevation"].values, stored["wave_elevation"].values)
    for member in reruns.realizations(families["same_waves_new_wind"]):
        np.testing.assert_array_equal(member["wave_elevation"].values, stored["wave_elevation"].values)
        assert not np.allclose(member["wind_speed"].values, stored["wind_speed"].values)
    still = families["same_wind_still_water"].isel(realization=0)
    assert np.all(still["wave_elevation"].values == 0.0)
    constant = families["same_waves_constant_wind"].isel(realization=0)
    assert np.all(constant["wind_speed"].values == 20.0)
    np.testing.assert_array_equal(constant["wave_elevation"].values, stored["wave_elevation"].values)
    # new realizations differ from each other
    waves = families["same_wind_new_waves"]["wave_elevation"].values
    assert not np.allclose(waves[0], waves[1])
    assert families["same_waves_new_wind"].attrs["seed_scheme"] == reruns.SEED_SCHEME
    assert list(families["same_wind_still_water"]["wave_input"].values) == ["still water"]


def test_rerun_seeds_are_derived_deterministically(ensemble):
    event = event_row(ensemble, 2)
    plan = reruns.plan_reruns(event, 4, root_seed=ROOT)
    assert plan == reruns.plan_reruns(event, 4, root_seed=ROOT)
    waves = [r.wave_seed for r in plan.family("same_wind_new_waves")]
    winds = [r.wind_seed for r in plan.family("same_waves_new_wind")]
    assert len(set(waves)) == 4 and len(set(winds)) == 4
    assert event["wave_seed"] not in waves and event["wind_seed"] not in winds
    expected = np.random.SeedSequence(ROOT, spawn_key=(2, int(Stream.WAVES), 1001)).generate_state(1, np.uint64)[0]
    assert waves[1] == int(expected)
    assert event["wave_seed"] == trial_seed(ROOT, 2, Stream.WAVES)  # the trial's own stream: spawn_key (2, 1)
    other_root = reruns.plan_reruns(event, 4, root_seed=ROOT + 1)
    assert [r.wave_seed for r in other_root.family("same_wind_new_waves")] != waves
    with pytest.raises(FowtInputError, match="root_seed"):
        reruns.plan_reruns(event, 4)
    with pytest.raises(FowtInputError, match="n_realizations"):
        reruns.plan_reruns(event, 0, root_seed=ROOT)


def test_rerun_figure(ensemble, families, tmp_path):
    from fowt.figures import events as event_figures

    verdict = reruns.event_verdict(families, original=ensemble.sel(trial=[1]))
    assert verdict[0] in reruns.LABELS and set(verdict[1]["families"]) == set(reruns.SAME_WIND + reruns.SAME_WAVES)
    event_figures.plot_reruns(ensemble.sel(trial=[1]), families, (40.0, 100.0), str(tmp_path / "rr.png"), verdict=verdict)
    assert (tmp_path / "rr.png").stat().st_size > 1000


# ----------------------------------------------------------------------------------------------
# Synthetic trajectories where the answer is known
# ----------------------------------------------------------------------------------------------

T = np.arange(0, 1500.5, 0.5)
WINDOW = (500.0, 1000.0)


def bump() -> np.ndarray:
    """A smooth rise of the oscillation amplitude over 500..1000 s (raised-cosine ramps of 100 s)."""
    up = np.clip((T - 400.0) / 100.0, 0, 1)
    down = np.clip((1100.0 - T) / 100.0, 0, 1)
    return 0.5 - 0.5 * np.cos(np.pi * np.minimum(up, down))


def trajectory(seed: int, anomalous: bool, with_trial_dim: bool = False) -> xr.Dataset:
    """Pitch rate: a 6 s oscillation with a random slowly varying envelope, tripled in the window."""
    rng = np.random.default_rng(seed)
    wander = 1.0 + 0.15 * np.convolve(rng.standard_normal(T.size + 120), np.ones(121) / 11.0, mode="valid")
    phase = rng.uniform(0, 2 * np.pi)
    amplitude = wander * (1.0 + (2.0 * bump() if anomalous else 0.0))
    x = 0.3 * amplitude * np.sin(2 * np.pi * T / 6.0 + phase) + 0.02 * rng.standard_normal(T.size)
    ds = xr.Dataset({"pitch_rate": ("time", x, {"units": "degree s-1"})}, coords={"time": T})
    return ds.expand_dims(trial=[seed]) if with_trial_dim else ds


def test_similarity_of_identical_trajectories_is_perfect():
    a = trajectory(1, True)
    sim = reruns.similarity(a, a, WINDOW)
    assert sim["envelope_correlation"] == pytest.approx(1.0)
    assert sim["signal_correlation"] == pytest.approx(1.0)
    assert sim["persistence_ratio"] == 1.0 and sim["rms_ratio"] == 1.0 and sim["keeps"]
    assert sim["persistence_original"] > 0.9
    calm = reruns.similarity(a, trajectory(2, False), WINDOW)
    assert not calm["keeps"] and calm["persistence_ratio"] < 0.5


def test_anomaly_reproduced_only_with_the_same_wind_is_wind_driven():
    original = trajectory(1, True)
    same_wind = [trajectory(s, True) for s in range(10, 15)]
    same_waves = [trajectory(s, False) for s in range(20, 25)]
    label, numbers = reruns.verdict(original, same_wind, same_waves, WINDOW)
    assert label == "wind-driven", numbers["reason"]
    assert numbers["same_wind_keep_fraction"] == 1.0 and numbers["same_waves_keep_fraction"] == 0.0
    assert numbers["same_wind_mean_correlation"] > 0.8 and numbers["same_wind_keeps"] and numbers["same_waves_lose"]
    assert len(numbers["runs"]["same_wind"]) == 5


def test_anomaly_reproduced_only_with_the_same_waves_is_wave_driven():
    original = trajectory(1, True)
    label, numbers = reruns.verdict(original, [trajectory(s, False) for s in range(10, 15)],
                                    [trajectory(s, True) for s in range(20, 25)], WINDOW)
    assert label == "wave-driven", numbers["reason"]
    assert not numbers["same_wind_keeps"]


def test_weak_or_contradictory_evidence_is_mixed():
    original = trajectory(1, True)
    both = reruns.verdict(original, [trajectory(s, True) for s in range(10, 13)],
                          [trajectory(s, True) for s in range(20, 23)], WINDOW)
    assert both[0] == "mixed" and "both" in both[1]["reason"]
    neither = reruns.verdict(original, [trajectory(s, False) for s in range(10, 13)],
                             [trajectory(s, False) for s in range(20, 23)], WINDOW)
    assert neither[0] == "mixed" and "neither" in neither[1]["reason"]
    # 2 of 5 same-wind re-runs keep it: between lose (0.2) and keep (0.6) fractions
    half = [trajectory(10, True), trajectory(11, True), *[trajectory(s, False) for s in range(12, 15)]]
    weak = reruns.verdict(original, half, [trajectory(s, False) for s in range(20, 25)], WINDOW)
    assert weak[0] == "mixed" and "weak" in weak[1]["reason"]
    empty = reruns.verdict(original, [], [trajectory(20, False)], WINDOW)
    assert empty[0] == "mixed" and "empty" in empty[1]["reason"]
    calm = reruns.verdict(trajectory(1, False), [trajectory(10, True)], [trajectory(20, False)], WINDOW,
                          threshold=10.0)
    assert calm[0] == "mixed" and "not elevated" in calm[1]["reason"]


def test_verdict_accepts_a_trial_dim_of_size_one():
    plain = reruns.verdict(trajectory(1, True), [trajectory(s, True) for s in range(10, 13)],
                           [trajectory(s, False) for s in range(20, 23)], WINDOW)
    dims = reruns.verdict(trajectory(1, True, True), [trajectory(s, True, True) for s in range(10, 13)],
                          [trajectory(s, False, True) for s in range(20, 23)], WINDOW)
    assert plain[0] == dims[0] == "wind-driven"
    assert plain[1]["same_wind_mean_correlation"] == dims[1]["same_wind_mean_correlation"]
    stacked = xr.concat([trajectory(s, True, True) for s in range(10, 13)], dim="trial")
    with pytest.raises(FowtInputError, match="one trajectory"):
        reruns.verdict(stacked, [trajectory(10, True)], [trajectory(20, False)], WINDOW)
    # a family given as one Dataset with a realization dim is split into its members
    family = xr.concat([trajectory(s, True) for s in range(10, 13)], dim="realization")
    assert reruns.verdict(trajectory(1, True), family, [trajectory(s, False) for s in range(20, 23)],
                          WINDOW)[1]["n_same_wind"] == 3


def test_summary_table_counts_how_often_the_paper_holds():
    original = trajectory(1, True)
    wind = reruns.verdict(original, [trajectory(s, True) for s in range(10, 13)],
                          [trajectory(s, False) for s in range(20, 23)], WINDOW)
    wave = reruns.verdict(original, [trajectory(s, False) for s in range(10, 13)],
                          [trajectory(s, True) for s in range(20, 23)], WINDOW)
    records = [{"trial": 1, "category": "long_correlated", **wind[1]},
               {"trial": 2, "category": "long_correlated", **wind[1]},
               {"trial": 3, "category": "quiet_pitch", **wave[1]}]
    table = reruns.summary_table(records).set_index("category")
    assert table.loc["all", "n_events"] == 3 and table.loc["all", "wind_driven"] == 2
    assert table.loc["all", "wave_driven"] == 1 and table.loc["all", "paper_conclusion_holds"] == 2
    assert table.loc["all", "paper_conclusion_fraction"] == pytest.approx(2 / 3)
    assert table.loc["quiet_pitch", "paper_conclusion_holds"] == 0
    assert reruns.summary_table([wind, wave]).loc[0, "paper_conclusion_holds"] == 1  # (label, numbers) pairs
    per_event = reruns.verdict_table(records)
    assert list(per_event["label"]) == ["wind-driven", "wind-driven", "wave-driven"]
    assert "runs" not in per_event.columns
    per_event.to_csv(pd.io.common.StringIO())


@pytest.mark.parametrize(
    "changes, field",
    [({"keep_fraction": 0.1}, "lose_fraction"), ({"min_correlation": 2.0}, "min_correlation"),
     ({"envelope_window_s": 0.0}, "envelope_window_s"), ({"variable": ""}, "variable")],
)
def test_rule_validation_is_one_line(changes, field):
    with pytest.raises(FowtInputError) as info:
        reruns.VerdictRule(**changes)
    assert "\n" not in str(info.value) and field in str(info.value)
