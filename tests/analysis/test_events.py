"""Event detection and classification (fowt.events) on synthetic ensembles with injected events."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from fowt.analysis import events
from fowt.errors import FowtInputError

N_TRIALS, N_TIME, DT = 60, 3001, 0.5
WIND_DROP, LONG, SHORT, WAVE = 7, 11, 13, 17  # the trials with injected events
T = np.arange(N_TIME) * DT


def smooth_noise(rng: np.random.Generator, shape: tuple[int, int], width_s: float) -> np.ndarray:
    """Zero-mean, unit-variance Gaussian noise correlated over about ``width_s``."""
    white = rng.standard_normal((shape[0], shape[1] + 200))
    k = np.exp(-0.5 * (np.arange(-100, 101) * DT / width_s) ** 2)
    out = np.stack([np.convolve(w, k, mode="valid") for w in white])[:, : shape[1]]
    return out / out.std()


def oscillation(rng: np.random.Generator, shape: tuple[int, int], period_s: float) -> np.ndarray:
    """A narrow-band oscillation with a slowly wandering envelope (unit variance)."""
    a, b = smooth_noise(rng, shape, 8.0), smooth_noise(rng, shape, 8.0)
    w = 2 * np.pi / period_s
    return (a * np.cos(w * T) + b * np.sin(w * T)) / np.sqrt(2)


def bump(start: float, end: float, ramp: float = 20.0) -> np.ndarray:
    """1 inside [start, end], 0 outside, with raised-cosine ramps."""
    up = np.clip((T - start + ramp) / ramp, 0, 1)
    down = np.clip((end + ramp - T) / ramp, 0, 1)
    return 0.5 - 0.5 * np.cos(np.pi * np.minimum(up, down))


def synthetic_ensemble(seed: int = 1, inject: bool = True) -> xr.Dataset:
    rng = np.random.default_rng(seed)
    shape = (N_TRIALS, N_TIME)
    wind = 20.0 + 2.9 * smooth_noise(rng, shape, 4.0)
    rotor = 12.1 + 0.12 * smooth_noise(rng, shape, 3.0)
    blade = 17.5 + 2.5 * smooth_noise(rng, shape, 4.0)
    surge = 2.2 + 0.8 * smooth_noise(rng, shape, 5.0)
    surge_rate = 0.3 * oscillation(rng, shape, 9.0)
    waves = 1.0 * oscillation(rng, shape, 8.0)
    heave = -0.02 + 0.04 * oscillation(rng, shape, 8.0)
    pitch_osc = oscillation(rng, shape, 6.0)
    pitch = 0.1 + 0.25 * pitch_osc
    pitch_rate = 0.35 * oscillation(rng, shape, 6.0)
    pitch_acc = 0.3 * oscillation(rng, shape, 6.0)
    if inject:
        # a sudden wind drop 20 -> 6 m/s at 500 s; the rotor collapses, the blade pitch hits 0, a large surge
        drop = bump(505.0, 540.0, ramp=8.0)
        wind[WIND_DROP] = wind[WIND_DROP] * (1 - drop) + 6.0 * drop
        rotor[WIND_DROP] -= 2.0 * bump(515.0, 560.0, ramp=15.0)
        blade[WIND_DROP] = np.maximum(blade[WIND_DROP] - 30.0 * bump(505.0, 545.0, ramp=8.0), 0.0)
        surge[WIND_DROP] += 3.0 * bump(520.0, 560.0, ramp=15.0)
        # a persistent pitch oscillation 300..900 s, with unremarkable wind and waves
        persist = 1.0 + 1.8 * bump(300.0, 900.0)
        pitch[LONG] = 0.1 + 0.25 * pitch_osc[LONG] * persist
        pitch_rate[LONG] *= persist
        pitch_acc[LONG] *= persist
        wind[LONG] = 20.0 + 0.6 * (wind[LONG] - 20.0)
        waves[LONG] *= 0.6
        # a short, strong burst of platform motion 600..680 s
        burst = 1.0 + 4.0 * bump(600.0, 680.0, ramp=10.0)
        heave[SHORT] *= burst
        pitch_rate[SHORT] *= burst
        # a large wave and surge excursion at 1000 s without any rotor trouble
        crest = bump(995.0, 1010.0, ramp=5.0)
        waves[WAVE] += 6.0 * crest * np.sin(2 * np.pi * T / 8.0)
        surge[WAVE] += 6.0 * bump(1000.0, 1015.0, ramp=5.0)
    data = {
        "wind_speed": (wind, "m s-1"), "wave_elevation": (waves, "m"), "surge": (surge, "m"),
        "surge_velocity": (surge_rate, "m s-1"), "heave": (heave, "m"), "pitch": (pitch, "degree"),
        "pitch_rate": (pitch_rate, "degree s-1"), "pitch_acceleration": (pitch_acc, "degree s-1 per sample"),
        "rotor_speed": (rotor, "rpm"), "blade_pitch": (blade, "degree"),
    }
    ds = xr.Dataset(
        {k: (("trial", "time"), v.astype(np.float32), {"units": u}) for k, (v, u) in data.items()},
        coords={"trial": np.arange(N_TRIALS), "time": ("time", T, {"units": "s"})},
    )
    ds["wind_seed"] = ("trial", np.arange(N_TRIALS, dtype=np.uint64) + 10**18)
    ds["wave_seed"] = ("trial", np.arange(N_TRIALS, dtype=np.uint64) + 2 * 10**18)
    return ds


@pytest.fixture(scope="module")
def ensemble() -> xr.Dataset:
    return synthetic_ensemble()


@pytest.fixture(scope="module")
def table(ensemble) -> pd.DataFrame:
    return events.detect_events(ensemble, top_k=10)


def first(table: pd.DataFrame, category: str) -> pd.Series:
    rows = table[table.category == category]
    assert len(rows), f"no {category} event"
    return rows.iloc[0]


def test_layout_and_ordering(table):
    assert list(table.columns) == list(events.EVENT_COLUMNS)
    assert set(table.category) <= set(events.CATEGORIES)
    order = [events.CATEGORIES.index(c) for c in table.category]
    assert order == sorted(order)
    for _, rows in table.groupby("category"):
        assert list(rows["rank"]) == list(range(1, len(rows) + 1))
        assert np.all(np.diff(rows["score"].values) <= 0)
    assert (table.end_s >= table.start_s).all() and np.allclose(table.duration_s, table.end_s - table.start_s)
    assert table["wind_seed"].dtype == np.uint64
    assert table.attrs["criteria"]["long_min_duration_s"] == 500.0
    assert "median" in table.attrs["levels"]


def test_injected_wind_drop_is_a_wind_drop_surge_event(table):
    row = first(table, "wind_drop_surge")
    assert row.trial == WIND_DROP
    assert row.start_s <= 505.0 and row.end_s >= 540.0
    assert row.min_wind_speed_mps < 8.0 and row.min_rotor_speed_rpm < 10.9 and row.min_blade_pitch_deg <= 0.5
    assert row.peak_surge_m > 4.5
    assert row.wind_seed == 10**18 + WIND_DROP
    # nothing else in the ensemble collapses the rotor: it is the only wind-drop event
    assert (table.category == "wind_drop_surge").sum() == 1
    # the wave category excludes rotor collapses
    assert not ((table.category == "wave_surge") & (table.trial == WIND_DROP)).any()


def test_injected_persistent_pitch_oscillation_is_long_correlated_and_quiet(table):
    row = first(table, "long_correlated")
    assert row.trial == LONG
    # it covers the injected 300..900 s; background elevation of the same trial within a merge gap
    # (30 s) may chain onto it, so allow up to 200 s more on either side
    assert 100.0 <= row.start_s <= 320.0 and 880.0 <= row.end_s <= 1100.0
    assert row.duration_s >= 500.0
    quiet = first(table, "quiet_pitch")
    assert quiet.trial == LONG and quiet.start_s == pytest.approx(row.start_s, abs=30.0)
    # the short burst is not long-correlated
    assert not ((table.category == "long_correlated") & (table.trial == SHORT)).any()


def test_injected_burst_is_short_correlated(table):
    row = first(table, "short_correlated")
    assert row.trial == SHORT
    assert row.start_s <= 600.0 and 680.0 <= row.end_s and row.duration_s <= 200.0


def test_injected_wave_is_a_wave_surge_event(table):
    row = first(table, "wave_surge")
    assert row.trial == WAVE
    assert row.start_s <= 1000.0 <= row.end_s
    assert abs(row.peak_wave_elevation_m) > 5.0


def test_without_injections_nothing_is_long_correlated_nor_a_wind_drop():
    clean = events.detect_events(synthetic_ensemble(inject=False), top_k=10)
    assert not (clean.category == "wind_drop_surge").any()
    assert not (clean.category == "long_correlated").any()


def test_bounded_to_top_k_and_deterministic(ensemble, table):
    small = events.detect_events(ensemble, top_k=2)
    assert small.groupby("category").size().max() <= 2
    for cat, rows in small.groupby("category"):
        big = table[table.category == cat].head(len(rows))
        pd.testing.assert_frame_equal(rows.reset_index(drop=True), big.reset_index(drop=True))
    again = events.detect_events(ensemble, top_k=10)
    pd.testing.assert_frame_equal(again, table)
    # block size changes where the reading starts and ends, never the result
    chunked = events.detect_events(ensemble, top_k=10, max_block_bytes=3 * 8 * N_TIME * 30)
    pd.testing.assert_frame_equal(chunked, table)


def test_levels_can_be_reused_and_round_trip(ensemble, table):
    levels = events.normal_levels(ensemble)
    again = events.NormalLevels.from_dict(levels.to_dict())
    assert again == levels
    pd.testing.assert_frame_equal(events.detect_events(ensemble, top_k=10, levels=again), table)
    assert levels.blade_pitch_floor_deg == 0.0
    with pytest.raises(FowtInputError, match="envelope_window_s"):
        events.detect_events(ensemble, events.EventCriteria(envelope_window_s=80.0), levels=levels)


def test_signals():
    x = np.zeros((1, 21))
    x[0, 10] = 3.0
    rms = events.moving_rms(x, 2)
    np.testing.assert_allclose(rms[0, 8:13], np.sqrt(9 / 5))
    assert rms[0, 7] == 0.0 and rms[0, 13] == 0.0
    np.testing.assert_allclose(events.moving_rms(np.ones((1, 5)), 3), 1.0)  # shrinking ends
    w = np.array([[20.0, 21.0, 15.0, 14.0, 18.0, 19.0]])
    np.testing.assert_allclose(events.wind_drop_mps(w, 2), [[0, 0, 6, 7, 0, 0]])
    np.testing.assert_allclose(events.wind_drop_mps(w, 3), [[0, 0, 6, 7, 3, 0]])
    assert events.regions(np.array([0, 1, 1, 0, 0, 1, 0, 1], bool)) == [(1, 2), (5, 5), (7, 7)]
    assert events.regions(np.array([0, 1, 1, 0, 0, 1, 0, 1], bool), merge_gap=1) == [(1, 2), (5, 7)]


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"normal_quantile": 1.5}, "normal_quantile"),
        ({"anomaly_quantile": 0.5}, "anomaly_quantile"),
        ({"envelope_window_s": -1.0}, "envelope_window_s"),
        ({"merge_gap_s": float("nan")}, "merge_gap_s"),
        ({"short_max_duration_s": 600.0}, "short_max_duration_s"),
        ({"stats_stride": 0}, "stats_stride"),
        ({"platform_variables": ()}, "platform_variables"),
        ({"wind_drop_sigma": True}, "wind_drop_sigma"),
    ],
)
def test_criteria_validation_errors_are_one_line(changes, field):
    with pytest.raises(FowtInputError) as info:
        events.EventCriteria(**changes)
    message = str(info.value)
    assert "\n" not in message and field in message and message.startswith("event criteria:")


def test_criteria_from_mapping_and_docs():
    c = events.EventCriteria.from_mapping({"long_min_duration_s": 400, "platform_variables": ["pitch"]})
    assert c.long_min_duration_s == 400 and c.platform_variables == ("pitch",)
    with pytest.raises(FowtInputError, match="unknown setting 'long_min'"):
        events.EventCriteria.from_mapping({"long_min": 1})
    docs = events.criteria_table(events.EventCriteria())
    assert (docs["doc"] != "").all() and len(docs) == len(events.EventCriteria().to_dict())


def test_missing_variables_and_bad_arguments(ensemble):
    with pytest.raises(FowtInputError, match="rotor_speed"):
        events.detect_events(ensemble.drop_vars("rotor_speed"))
    with pytest.raises(FowtInputError, match="top_k"):
        events.detect_events(ensemble, top_k=0)
    with pytest.raises(FowtInputError, match="category"):
        events.detect_events(ensemble, categories=["gusts"])
    only = events.detect_events(ensemble.drop_vars("rotor_speed"), categories=["short_correlated"])
    assert set(only.category) == {"short_correlated"}


def test_event_figure(ensemble, table, tmp_path):
    from fowt.analysis import bands
    from fowt.figures import events as event_figures

    b = bands.compute_bands(ensemble, (12.5, 37.5, 50, 62.5, 87.5))
    row = first(table, "wind_drop_surge")
    path = event_figures.plot_event(ensemble.sel(trial=[row.trial]), b, row, str(tmp_path / "event.png"))
    assert (tmp_path / "event.png").stat().st_size > 1000 and path.endswith("event.png")
    with pytest.raises(FowtInputError):
        event_figures.plot_event(ensemble.isel(trial=[0, 1]), b, row, str(tmp_path / "x.png"))


#: trial -> the span (s) of an injected persistent platform oscillation: cut by the record's start,
#: by its end, spanning the whole record (0..1500 s), and inside it
EDGE_SPANS = {0: (0.0, 700.0), 1: (800.0, 1500.0), 2: (0.0, 1500.0), 3: (400.0, 1000.0)}
#: trial -> (starts_at_record_start, ends_at_record_end) of its event
EDGE_FLAGS = {0: (True, False), 1: (False, True), 2: (True, True), 3: (False, False)}


@pytest.fixture(scope="module")
def edge_table() -> pd.DataFrame:
    """The long-correlated events of trials whose platform oscillates 2.8 times harder over
    EDGE_SPANS, judged against an ensemble without injections."""
    calm = synthetic_ensemble(inject=False)
    levels = events.normal_levels(calm, categories=["long_correlated"])
    cases = calm.isel(trial=list(EDGE_SPANS))
    factor = np.stack([1.0 + 1.8 * bump(*EDGE_SPANS[int(t)]) for t in cases.trial.values])
    for name in events.EventCriteria().platform_variables:
        median = levels.median[name]
        scaled = median + (cases[name].values.astype(np.float64) - median) * factor
        cases[name] = (("trial", "time"), scaled.astype(np.float32), cases[name].attrs)
    return events.detect_events(cases, categories=["long_correlated"], levels=levels)


def test_events_cut_by_the_record_edges_are_marked(edge_table):
    assert list(edge_table.columns) == list(events.EVENT_COLUMNS)
    assert set(events.RECORD_EDGE_COLUMNS) <= set(edge_table.columns)
    assert sorted(edge_table.trial) == sorted(EDGE_SPANS), edge_table[["trial", "start_s", "end_s"]]
    for row in edge_table.itertuples():
        assert (row.starts_at_record_start, row.ends_at_record_end) == EDGE_FLAGS[row.trial], row
        assert (row.start_s == T[0]) == row.starts_at_record_start
        assert (row.end_s == T[-1]) == row.ends_at_record_end
    assert edge_table[list(events.RECORD_EDGE_COLUMNS)].dtypes.eq(bool).all()
    spanning = edge_table[edge_table.trial == 2].iloc[0]
    assert spanning.duration_s == T[-1] - T[0]


def test_record_edge_columns_read_back_from_csv(edge_table, tmp_path):
    import csv

    edge_table.to_csv(tmp_path / "events.csv", index=False)
    record = (float(T[0]), float(T[-1]))
    again = pd.read_csv(tmp_path / "events.csv")
    assert again[list(events.RECORD_EDGE_COLUMNS)].dtypes.eq(bool).all()
    with open(tmp_path / "events.csv", newline="") as handle:
        text_rows = list(csv.DictReader(handle))  # what the workflow reads: strings
    for frame_row, text_row in zip(again.to_dict("records"), text_rows):
        expected = EDGE_FLAGS[int(frame_row["trial"])]
        assert events.event_record_edges(frame_row, record) == expected
        assert events.event_record_edges(text_row, record) == expected
    # a row without the columns (a per-event job's parameters) is judged by its window
    assert events.event_record_edges({"start_s": 0.0, "end_s": 700.0}, record) == (True, False)
    assert events.event_record_edges({"start_s": 800.0, "end_s": 1500.0}, record) == (False, True)
    assert events.event_record_edges({"start_s": 0.5, "end_s": 1499.5}, record) == (False, False)
    assert events.event_record_edges({}, record) == (False, False)


def test_truncation_note():
    assert events.truncation_note(False, False) == ""
    assert events.truncation_note(True, False) == "cut by the record's start: its duration is a lower bound"
    assert events.truncation_note(False, True) == "cut by the record's end: its duration is a lower bound"
    assert "spans the whole record" in events.truncation_note(True, True)
    assert events.record_edges((0.0, 10.0), (0.0, 1500.0)) == (True, False)
    assert events.record_edges((1400.0, 1500.0 - 1e-9), (0.0, 1500.0)) == (False, True)


def test_event_figure_title_says_when_the_event_is_cut(ensemble, edge_table, monkeypatch, tmp_path):
    from fowt.figures import events as event_figures
    from fowt.figures import style

    titles = {}
    monkeypatch.setattr(style, "save_figure", lambda fig, path, **_: titles.setdefault(path, fig.get_suptitle()))
    for row in edge_table.itertuples(index=False):
        path = str(tmp_path / f"trial{row.trial}.png")
        event_figures.plot_event(ensemble.sel(trial=[row.trial]), None, row._asdict(), path,
                                 variables=["pitch"])
    notes = {path: title.partition("\n")[2] for path, title in titles.items()}
    assert notes[str(tmp_path / "trial0.png")] == "Cut by the record's start: its duration is a lower bound"
    assert notes[str(tmp_path / "trial1.png")] == "Cut by the record's end: its duration is a lower bound"
    assert "spans the whole record" in notes[str(tmp_path / "trial2.png")]
    assert notes[str(tmp_path / "trial3.png")] == ""
