"""Controlled re-runs and the wind-versus-wave verdict from their attribution (fowt.reruns)."""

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

    label, numbers = reruns.event_verdict(families, original=ensemble.sel(trial=[1]), category="long_correlated",
                                          baseline=ensemble.sel(trial=[0, 2]))
    assert label in reruns.LABELS and list(numbers["measures"]) == list(reruns.CATEGORY_MEASURES["long_correlated"])
    peak = numbers["measures"]["peak_pitch_rate"]
    assert np.isfinite(peak["baseline"]) and peak["n_same_wind"] == R
    assert np.isfinite(numbers["measures"]["pitch_rate_envelope"]["still_water"])
    path = event_figures.plot_reruns(ensemble.sel(trial=[1]), families, (40.0, 100.0), str(tmp_path / "rr.png"),
                                     attribution=numbers, raw=("pitch",))
    assert (tmp_path / "rr.png").stat().st_size > 1000 and path.endswith("rr.png")


def test_population_reruns_match_the_event_reruns_and_ignore_batching(setup, ensemble, families):
    seeds = pd.DataFrame({"trial": [2, 1], "wind_seed": ensemble.wind_seed.sel(trial=[2, 1]).values,
                          "wave_seed": ensemble.wave_seed.sel(trial=[2, 1]).values})
    calls = []
    wind_one, waves_one = reruns.population_reruns(seeds, setup, batch_trials=1,
                                                   progress=lambda done, total: calls.append((done, total)))
    wind_all, waves_all = reruns.population_reruns(seeds, setup, batch_trials=10)
    pd.testing.assert_frame_equal(wind_one, wind_all)
    pd.testing.assert_frame_equal(waves_one, waves_all)
    assert list(wind_one.index) == [1, 2] and calls == [(1, 2), (2, 2)]
    from fowt.analysis.attribution import trial_measures

    event_run = families["same_wind_new_waves"].isel(realization=[0]).rename(realization="trial")
    expected = trial_measures(event_run.assign_coords(trial=[1]).astype(np.float32))
    pd.testing.assert_frame_equal(wind_one.loc[[1]], expected)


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


def test_identical_reruns_reproduce_the_whole_anomaly():
    a = trajectory(1, True)
    label, numbers = reruns.verdict(a, [a, a], [trajectory(2, False), trajectory(3, False)], WINDOW)
    envelope = numbers["measures"]["pitch_rate_envelope"]
    assert envelope["wind"]["estimate"] == pytest.approx(1.0)
    assert envelope["wind"]["low"] == envelope["wind"]["high"] == pytest.approx(1.0)
    assert envelope["waves_total"]["estimate"] == pytest.approx(0.0, abs=1e-12)
    assert label == "wind-dominant"


def test_anomaly_reproduced_only_with_the_same_wind_is_wind_dominant():
    original = trajectory(1, True)
    label, numbers = reruns.verdict(original, [trajectory(s, True) for s in range(10, 18)],
                                    [trajectory(s, False) for s in range(20, 28)], WINDOW,
                                    baseline=[trajectory(s, False) for s in range(30, 40)])
    assert label == "wind-dominant", numbers["reason"]
    envelope, peak = numbers["measures"]["pitch_rate_envelope"], numbers["measures"]["peak_pitch_rate"]
    assert envelope["wind"]["low"] > 0.5 and envelope["waves"]["high"] < 0.2
    assert peak["wind"]["low"] > 0.5 and peak["waves"]["high"] < 0.3
    assert numbers["primary"] == "pitch_rate_envelope" and "S_wind" in numbers["reason"]


def test_anomaly_reproduced_only_with_the_same_waves_is_wave_dominant():
    label, numbers = reruns.verdict(trajectory(1, True), [trajectory(s, False) for s in range(10, 18)],
                                    [trajectory(s, True) for s in range(20, 28)], WINDOW)
    assert label == "wave-dominant", numbers["reason"]


def test_both_or_neither_reproducing_is_undetermined():
    original = trajectory(1, True)
    both = reruns.verdict(original, [trajectory(s, True) for s in range(10, 18)],
                          [trajectory(s, True) for s in range(20, 28)], WINDOW)
    assert both[0] == "undetermined" and "difference include 0" in both[1]["reason"]
    neither = reruns.verdict(original, [trajectory(s, False) for s in range(10, 18)],
                             [trajectory(s, False) for s in range(20, 28)], WINDOW)
    assert neither[0] == "undetermined" and "neither" in neither[1]["reason"]
    empty = reruns.verdict(original, [], [trajectory(20, False)], WINDOW)
    assert empty[0] == "undetermined" and "fewer than 2" in empty[1]["reason"]


def test_verdict_accepts_a_trial_dim_of_size_one():
    plain = reruns.verdict(trajectory(1, True), [trajectory(s, True) for s in range(10, 13)],
                           [trajectory(s, False) for s in range(20, 23)], WINDOW)
    dims = reruns.verdict(trajectory(1, True, True), [trajectory(s, True, True) for s in range(10, 13)],
                          [trajectory(s, False, True) for s in range(20, 23)], WINDOW)
    assert plain[0] == dims[0] == "wind-dominant"
    assert json.dumps(plain[1]["measures"]) == json.dumps(dims[1]["measures"])
    stacked = xr.concat([trajectory(s, True, True) for s in range(10, 13)], dim="trial")
    with pytest.raises(FowtInputError, match="one trajectory"):
        reruns.verdict(stacked, [trajectory(10, True)], [trajectory(20, False)], WINDOW)
    family = xr.concat([trajectory(s, True) for s in range(10, 13)], dim="realization")
    numbers = reruns.verdict(trajectory(1, True), family, [trajectory(s, False) for s in range(20, 22)], WINDOW)[1]
    assert numbers["measures"]["pitch_rate_envelope"]["n_same_wind"] == 3
    assert numbers["measures"]["pitch_rate_envelope"]["n_same_waves"] == 2


def test_verdict_table_has_one_flat_row_per_event():
    original = trajectory(1, True)
    wind = reruns.verdict(original, [trajectory(s, True) for s in range(10, 13)],
                          [trajectory(s, False) for s in range(20, 23)], WINDOW)
    wave = reruns.verdict(original, [trajectory(s, False) for s in range(10, 13)],
                          [trajectory(s, True) for s in range(20, 23)], WINDOW)
    table = reruns.verdict_table([wind, wave])
    assert list(table["label"]) == ["wind-dominant", "wave-dominant"]
    assert {"wind_share", "wind_share_low", "waves_share_high", "pitch_rate_envelope_interaction"} <= set(table.columns)
    assert "measures" not in table.columns
    summary = reruns.summary_table([{**wind[1], "category": "long_correlated"}, {**wave[1], "category": "quiet_pitch"}])
    assert summary.set_index("category").loc["all", "paper_conclusion_fraction"] == 0.5


def test_event_verdict_refuses_an_unknown_category(families):
    with pytest.raises(FowtInputError, match="category 'yaw'"):
        reruns.event_verdict(families, category="yaw")


@pytest.mark.parametrize(
    ("window", "flags", "note"),
    [
        ((0.0, 1000.0), (True, False), "the event is cut by the record's start: its duration is a lower bound"),
        ((500.0, 1500.0), (False, True), "the event is cut by the record's end: its duration is a lower bound"),
        ((0.0, 1500.0), (True, True), "it spans the whole record"),
        (WINDOW, (False, False), None),
    ],
    ids=["start", "end", "both", "inside"],
)
def test_verdict_says_when_the_window_is_cut_by_the_record(window, flags, note):
    original = trajectory(1, True)
    label, numbers = reruns.verdict(original, [trajectory(s, True) for s in range(10, 13)],
                                    [trajectory(s, False) for s in range(20, 23)], window)
    assert (numbers["starts_at_record_start"], numbers["ends_at_record_end"]) == flags
    cut = "these shares cover only its part inside the record"
    if note is None:
        assert "record" not in numbers["reason"]
    else:
        assert note in numbers["reason"] and numbers["reason"].endswith(cut)
        assert numbers["reason"].startswith(numbers["measures"]["pitch_rate_envelope"]["reason"])
    row = reruns.verdict_table([(label, numbers)]).iloc[0]
    assert (row["starts_at_record_start"], row["ends_at_record_end"]) == flags
    assert row["reason"] == numbers["reason"]


def test_rerun_figure_title_says_when_the_window_is_cut(monkeypatch, tmp_path):
    from fowt.figures import events as event_figures
    from fowt.figures import style

    titles = []
    monkeypatch.setattr(style, "save_figure", lambda fig, path, **_: titles.append(fig.get_suptitle()))
    families = {"same_wind_new_waves": xr.concat([trajectory(s, True) for s in range(10, 13)], dim="realization"),
                "same_waves_new_wind": xr.concat([trajectory(s, False) for s in range(20, 23)], dim="realization")}
    for window in ((1000.0, 1500.0), WINDOW):
        event_figures.plot_reruns(trajectory(1, True), families, window, str(tmp_path / "rr.png"))
    assert titles[0].endswith("\nThe event is cut by the record's end: its duration is a lower bound")
    assert "record" not in titles[1]
