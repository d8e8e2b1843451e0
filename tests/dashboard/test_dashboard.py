"""The dashboard's data loading and state (fowt.dashboard), on a small simulated results folder.

The folder is written with the pipeline's own writers (simulate_trials, write_block,
build_ensemble, compute_bands, compute_distributions, build_catalog), so its layout is the real
one. The browser side is in test_dashboard_browser.py.
"""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

pn = pytest.importorskip("panel")

from fowt import store
from fowt.dashboard.catalog import DashboardError, read_catalog
from fowt.dashboard.channels import CHANNEL_ORDER, DEFAULT_CHANNELS, PAPER_CHANNELS
from fowt.dashboard.data import (
    EVENT_CONTEXT_S,
    EVENT_WINDOW_S,
    HEAVE_PITCH_BINS,
    STATE_SAMPLE_STRIDE,
    TRAJECTORY_CACHE,
    Results,
    default_results_dir,
    normalize_events,
    open_results,
    verdict_markdown,
)
from fowt.dashboard.state import DashboardState, read_query
from fowt.dashboard.views import Dashboard, build_app, products_markdown
from fowt.pipeline import catalog as fcatalog

N_TRIALS = 6
BLOCK = 3
SEED_ROOT = 2024
DURATION_S = 160.0
SPIN_UP_S = 10.0
SIMULATION_HASH = "dashboardtest01"
#: trial, category (fowt.analysis.events.CATEGORIES), rank, start_s, end_s of the fixture's flagged events
EVENT_ROWS = [
    (4, "wave_surge", 1, 40.0, 80.0),
    (1, "quiet_pitch", 1, 100.0, 130.0),
    (2, "wave_surge", 2, 5.0, 30.0),
]
#: rows of EVENT_ROWS with spectra and re-runs in the fixture (the last one has neither)
DETAILED_ROWS = (0, 1)
EVENT_PRODUCTS = {"events": "events.csv", "spectra": "spectra.zarr", "reruns": "reruns.zarr"}


def display_window(row: int) -> tuple[float, float]:
    """What the page shows for EVENT_ROWS[row]: the region widened (fowt.dashboard.data.normalize_events)."""
    *_, start, end = EVENT_ROWS[row]
    pad = max(EVENT_CONTEXT_S, 0.5 * (end - start))
    return max(0.0, start - pad), min(DURATION_S - SPIN_UP_S, end + pad)


def _setup(preset_name: str = "paper"):
    from fowt.analysis.reruns import SimulationSetup
    from fowt.inputs.environment import Environment
    from fowt.model.physics import preset
    from fowt.model.rotor import default_rotor_table
    from fowt.model.run import RunSettings

    run = RunSettings(duration_s=DURATION_S, spin_up_s=SPIN_UP_S, dt_s=0.05, output_dt_s=0.5)
    return SimulationSetup(physics=preset(preset_name), environment=Environment(), run=run, rotor_table=default_rotor_table(), root_seed=SEED_ROOT)


def write_event_products(results: Path, setup) -> None:
    """The events table, the events' spectra and their re-runs, made with fowt.events/spectra/reruns.

    Layout (the one fowt.dashboard.data reads, docs/dashboard.md): the table has fowt.analysis.events'
    columns; ``spectra.zarr`` stacks fowt.analysis.spectra.event_spectra along ``event`` and
    ``reruns.zarr`` every fowt.analysis.reruns.run_reruns trajectory along ``run``, both identified by
    the coordinates event_id, trial, category, rank (and family, realization, label, reason for
    re-runs), as ``fowt spectra-store`` / ``fowt reruns-store`` gather them.
    """
    from fowt.analysis.attribution import flat_numbers
    from fowt.analysis.reruns import event_verdict, run_reruns
    from fowt.analysis.spectra import event_spectra
    from fowt.pipeline.stages.events import SHARE_CF

    ensemble = store.open_ensemble(results)
    kept = [i for i, row in enumerate(EVENT_ROWS) if row[0] in ensemble["trial"].values]  # a smaller ensemble: fewer events
    rows = []
    for trial, category, rank, start, end in (EVENT_ROWS[i] for i in kept):
        rows.append({
            "trial": trial, "category": category, "rank": rank, "start_s": start, "end_s": end,
            "duration_s": end - start, "score": 1.0 + rank, "peak_surge_m": float(ensemble["surge"].sel(trial=trial).max()),
            "wind_seed": int(ensemble["wind_seed"].sel(trial=trial)), "wave_seed": int(ensemble["wave_seed"].sel(trial=trial)),
            "event_id": f"{category}_trial{trial}_{start:g}-{end:g}s",
        })
    table = pd.DataFrame(rows)
    table.to_csv(results / EVENT_PRODUCTS["events"], index=False)

    spectra, runs = [], []
    for i in (i for i in DETAILED_ROWS if i in kept):
        event = table.iloc[kept.index(i)].to_dict()
        calm = (0.0, 30.0) if event["start_s"] > 40 else (110.0, 140.0)
        ds = event_spectra(event, setup, calm_window=calm, max_frequency_hz=0.25)
        # as `fowt spectra-store` gathers them: frequency(event, bin), NaN-padded
        freq = ds["frequency"].values
        ds = ds.drop_vars("frequency").rename_dims({"frequency": "bin"}).assign_coords(frequency=("bin", freq))
        ds = ds.reset_coords("frequency").expand_dims(event=[i]).assign_coords(
            event_id=("event", [event["event_id"]]), trial=("event", [event["trial"]]),
            category=("event", [event["category"]]), rank=("event", [event["rank"]]),
        )
        spectra.append(ds)
        families = run_reruns(event, setup, n_realizations=2)
        label, numbers = event_verdict(families)
        shares = flat_numbers(numbers)
        for family, fam in families.items():
            fam = fam.drop_vars([n for n in ("wind_input", "wave_input") if n in fam.coords])
            fam = fam.rename({"realization": "run"}).assign_coords(
                realization=("run", fam["realization"].values), family=("run", [family] * fam.sizes["realization"]),
            )
            n = fam.sizes["run"]
            fam = fam.assign_coords(
                event_id=("run", [event["event_id"]] * n), trial=("run", [event["trial"]] * n), category=("run", [event["category"]] * n), rank=("run", [event["rank"]] * n),
                label=("run", [label] * n), reason=("run", [numbers["reason"]] * n),
                **{name: ("run", [float(shares[name])] * n) for name in SHARE_CF},
            )
            fam.attrs = {}
            runs.append(fam.drop_vars("run"))
    n_bins = max(ds.sizes["bin"] for ds in spectra)
    spectra = [ds.assign_coords(bin=np.arange(ds.sizes["bin"])).reindex(bin=np.arange(n_bins)) for ds in spectra]
    gathered = xr.concat(spectra, dim="event", coords="different", compat="equals", combine_attrs="drop_conflicts")
    store.write_dataset(gathered.set_coords("frequency"), results / EVENT_PRODUCTS["spectra"], attrs={"product": "spectra"})
    reruns = xr.concat(runs, dim="run", coords="different", compat="equals", join="outer")
    reruns.attrs = {"product": "reruns", "variable": "pitch_rate"}
    store.write_dataset(reruns, results / EVENT_PRODUCTS["reruns"])


def build_catalog(results: Path, *, with_events: bool = True, preset_name: str = "paper") -> Path:
    """The catalog of ``results`` (fowt.pipeline.catalog's writer, with the event products when fowt.pipeline.catalog lacks them)."""
    products = tuple(p for p in fcatalog.PRODUCTS if p[0] not in EVENT_PRODUCTS)
    if with_events:
        products += tuple((item, name, None, f"fixture {item}", "ensemble") for item, name in EVENT_PRODUCTS.items() if (results / name).exists())
    saved = fcatalog.PRODUCTS
    fcatalog.PRODUCTS = products
    try:
        return fcatalog.build_catalog(
            results, results / "catalog" / "catalog.json", study={"n_trials": N_TRIALS, "preset": preset_name, "simulation_hash": SIMULATION_HASH}
        )
    finally:
        fcatalog.PRODUCTS = saved


def make_results(results: Path, *, n_trials: int = N_TRIALS, block: int = BLOCK, preset_name: str = "paper") -> Path:
    """Simulate ``n_trials`` short trials of physics preset ``preset_name`` and write a complete
    results folder with its catalog."""
    from fowt.analysis.bands import compute_bands
    from fowt.analysis.distributions import compute_distributions
    from fowt.simulate import simulate_trials

    setup = _setup(preset_name)
    blocks = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the bundled rotor table is coarse: noted, not tested here
        for start in range(0, n_trials, block):
            stop = min(n_trials, start + block)
            ds = simulate_trials(
                list(range(start, stop)), SEED_ROOT, physics=setup.physics, environment=setup.environment, run=setup.run,
                rotor_table=setup.rotor_table, progress=False, threads=1,
            )
            path = store.block_path(results, SIMULATION_HASH, start, stop)
            store.write_block(ds, path, attrs={"config_hash": SIMULATION_HASH})
            blocks.append(path)
        store.build_ensemble(blocks, results / store.ENSEMBLE_STORE)
        ensemble = store.open_ensemble(results)
        store.write_dataset(compute_bands(ensemble), results / "bands.zarr", attrs={"product": "bands"})
        store.write_dataset(compute_distributions(ensemble, bins=10, stride=4), results / "distributions.zarr", attrs={"product": "distributions"})
        write_event_products(results, setup)
    build_catalog(results, preset_name=preset_name)
    return results


@pytest.fixture(scope="session")
def results_dir(tmp_path_factory) -> Path:
    return make_results(tmp_path_factory.mktemp("dashboard") / "results")


@pytest.fixture()
def results(results_dir) -> Results:
    return Results(read_catalog(results_dir))


@pytest.fixture()
def copy_results(results_dir, tmp_path) -> Path:
    target = tmp_path / "results"
    shutil.copytree(results_dir, target, symlinks=True)
    return target


# ----------------------------------------------------------------------------------------------
# Catalog
# ----------------------------------------------------------------------------------------------


def test_catalog_lists_the_products_inside_the_folder(results_dir):
    cat = read_catalog(results_dir)
    assert {"ensemble", "bands", "distributions", "events"} <= set(cat.products)
    assert cat.product("ensemble").path == (results_dir / "ensemble.zarr").resolve()
    assert cat.product("bands").path == (results_dir / "bands.zarr").resolve()
    for product in cat.products.values():
        assert product.path.is_relative_to(results_dir.resolve())
    assert not cat.problems
    assert cat.study["n_trials"] == N_TRIALS


def test_missing_folder_says_what_and_which_command(tmp_path):
    with pytest.raises(DashboardError) as info:
        read_catalog(tmp_path / "nowhere")
    text = str(info.value)
    assert "No results folder" in text and "snakemake -c2" in text


def test_folder_without_catalog_says_which_command(copy_results):
    shutil.rmtree(copy_results / "catalog")
    with pytest.raises(DashboardError) as info:
        read_catalog(copy_results)
    assert "No catalog" in str(info.value) and "snakemake -c2 results/catalog" in str(info.value)


def test_unreadable_catalog_is_a_problem_not_a_traceback(copy_results):
    (copy_results / "catalog" / "catalog.json").write_text("{not json", encoding="utf-8")
    with pytest.raises(DashboardError, match="unreadable"):
        read_catalog(copy_results)


def test_hrefs_outside_the_folder_are_never_opened(copy_results, tmp_path):
    outside = tmp_path / "outside.zarr"
    shutil.copytree(copy_results / "bands.zarr", outside)
    item = copy_results / "catalog" / "bands" / "bands.json"
    doc = json.loads(item.read_text())
    doc["assets"]["data"]["href"] = "../../../outside.zarr"
    item.write_text(json.dumps(doc))
    cat = read_catalog(copy_results)
    assert "bands" not in cat.products
    assert any("outside the results folder" in p.what for p in cat.problems)
    # an absolute href elsewhere is refused too
    doc["assets"]["data"]["href"] = str(outside)
    item.write_text(json.dumps(doc))
    assert "bands" not in read_catalog(copy_results).products
    # and the page shows the trajectories without bands, saying what is missing
    res = Results(read_catalog(copy_results))
    assert res.bands() is None
    assert "bands.zarr" in res.bands_problem().what


def test_a_product_not_in_the_catalog_is_not_opened_even_if_present(copy_results):
    build_catalog(copy_results, with_events=False)
    res = Results(read_catalog(copy_results))
    assert (copy_results / EVENT_PRODUCTS["events"]).exists()
    assert res.events() is None
    problem = res.events_problem()
    assert "not computed yet" in problem.detail and "snakemake -c2" in problem.command


# ----------------------------------------------------------------------------------------------
# Data
# ----------------------------------------------------------------------------------------------


def test_trajectory_is_the_stored_trial(results, results_dir):
    ens = store.open_ensemble(results_dir)
    for trial in (0, 4):
        got = results.trajectory(trial)
        assert list(got) == results.channels
        for name, values in got.items():
            assert values.dtype == np.float32
            np.testing.assert_array_equal(values, ens[name].sel(trial=trial).values)
    assert results.trials.tolist() == list(range(N_TRIALS))
    assert results.chunk_trials == BLOCK


def test_trajectory_rejects_unknown_trials_and_channels(results):
    for bad in (-1, N_TRIALS, "3; rm -rf /", None, 2.5, "../../etc/passwd"):
        with pytest.raises(DashboardError, match="not in the ensemble"):
            results.trajectory(bad)
    with pytest.raises(DashboardError, match="Channel"):
        results.trajectory(0, ["surge", "no_such"])


def test_trajectory_cache_is_bounded(results):
    for k in range(TRAJECTORY_CACHE + 3):
        results.trajectory(k % N_TRIALS, ["surge"])
    assert len(results._trajectories) <= TRAJECTORY_CACHE


def test_bands_match_the_product(results, results_dir):
    bands = results.bands()
    product = store.open_product(results_dir, "bands")
    for name in DEFAULT_CHANNELS:
        series = bands[name]
        np.testing.assert_allclose(series["p12_5"], product[name].sel(percentile=12.5).values, rtol=1e-6)
        np.testing.assert_allclose(series["p62_5"], product[name].sel(percentile=62.5).values, rtol=1e-6)
        np.testing.assert_allclose(series["max"], product[f"{name}_max"].values, rtol=1e-6)
        assert {"p12_5", "p37_5", "p50", "p62_5", "p87_5", "min", "max"} <= set(series)
    assert results.bands_problem() is None


def test_bands_from_another_ensemble_are_reported_stale(copy_results):
    from fowt.analysis.bands import compute_bands

    ens = store.open_ensemble(copy_results)
    store.write_dataset(compute_bands(ens.isel(trial=slice(0, 2))), copy_results / "bands.zarr")
    res = Results(read_catalog(copy_results))
    assert res.bands() is not None  # still drawn...
    assert "stale" in res.bands_problem().detail  # ...with a note


def test_distributions_and_heave_pitch(results):
    from fowt.analysis.heave_pitch import binned_scatter

    dist = results.distributions()
    assert dist is not None and "surge_hist_density" in dist
    hp = results.heave_pitch()
    ref = binned_scatter(results.ensemble, "heave", "pitch", bins=HEAVE_PITCH_BINS, stride=STATE_SAMPLE_STRIDE)
    np.testing.assert_allclose(hp["y_mean"].values, ref["y_mean"].values, equal_nan=True)
    assert results.heave_pitch() is hp  # computed once


def test_events_table_is_normalized(results):
    table = results.events()
    assert len(table) == len(EVENT_ROWS)
    assert list(table["trial"]) == [r[0] for r in EVENT_ROWS]
    for row, (_, _, _, start, end) in enumerate(EVENT_ROWS):
        assert (table["event_start_s"][row], table["event_end_s"][row]) == (start, end)
        assert (table["window_start_s"][row], table["window_stop_s"][row]) == display_window(row)


def test_normalize_events_fills_windows_and_drops_unknown_trials(results):
    raw = pd.DataFrame({"trial": [1, 99, 2], "kind": ["a", "b", "c"], "time_s": [5.0, 10.0, 140.0]})
    table = normalize_events(raw, results)
    assert table["trial"].tolist() == [1, 2]
    assert table["category"].tolist() == ["a", "c"]
    assert table["event_start_s"].tolist() == [5.0, 140.0] == table["event_end_s"].tolist()
    assert table["window_start_s"].tolist() == [0.0, 140.0 - EVENT_WINDOW_S / 2]
    assert table["window_stop_s"].iloc[1] == results.time[-1]
    swapped = normalize_events(pd.DataFrame({"trial": [0], "start_s": [90.0], "end_s": [60.0]}), results)
    assert (swapped["event_start_s"][0], swapped["event_end_s"][0]) == (60.0, 90.0)
    with pytest.raises(DashboardError, match="trial"):
        normalize_events(pd.DataFrame({"x": [1]}), results)


def edge_events(end_s: float) -> pd.DataFrame:
    """Events cut by the record's start, by its end (``end_s``, its last sample), spanning it, and inside it."""
    return pd.DataFrame({"trial": [0, 1, 2, 3], "category": ["long_correlated"] * 4, "rank": [1, 2, 3, 4],
                         "start_s": [0.0, 60.0, 0.0, 40.0], "end_s": [70.0, end_s, end_s, 80.0]})


#: (starts_at_record_start, ends_at_record_end) of the rows of edge_events
EDGE_FLAGS = [(True, False), (False, True), (True, True), (False, False)]


def test_normalize_events_marks_events_cut_by_the_record(results):
    from fowt.analysis.events import RECORD_EDGE_COLUMNS

    end_s = float(results.time[-1])
    derived = normalize_events(edge_events(end_s), results)  # a table without the columns
    assert list(zip(*(derived[name] for name in RECORD_EDGE_COLUMNS))) == EDGE_FLAGS
    assert derived[list(RECORD_EDGE_COLUMNS)].dtypes.eq(bool).all()
    # the table's own columns are kept (an event the analysis saw inside the record stays so)
    stored = edge_events(end_s).assign(starts_at_record_start=False, ends_at_record_end=[False, True, False, False])
    kept = normalize_events(stored, results)
    assert kept["starts_at_record_start"].tolist() == [False] * 4
    assert kept["ends_at_record_end"].tolist() == [False, True, False, False]
    # a table without times shows the whole run, which does not make its events cut
    untimed = normalize_events(pd.DataFrame({"trial": [0]}), results)
    assert not untimed.loc[0, "starts_at_record_start"] and not untimed.loc[0, "ends_at_record_end"]


def test_events_view_says_which_events_are_cut_by_the_record(copy_results):
    from fowt.analysis.events import RECORD_EDGE_COLUMNS

    end_s = float(Results(read_catalog(copy_results)).time[-1])
    edge_events(end_s).to_csv(copy_results / EVENT_PRODUCTS["events"], index=False)
    build_catalog(copy_results)
    app = Dashboard(Results(read_catalog(copy_results)))
    view = app.events
    app.tabs.active = 1
    assert set(RECORD_EDGE_COLUMNS) <= set(view.widget.value.columns)
    assert not set(RECORD_EDGE_COLUMNS) & set(view.widget.hidden_columns)
    notes = []
    for row in range(len(EDGE_FLAGS)):
        view.widget.selection = [row]
        notes.append(view.summary.object)
    assert "**The event is cut by the record's start: its duration is a lower bound.**" in notes[0]
    assert "**The event is cut by the record's end: its duration is a lower bound.**" in notes[1]
    assert "spans the whole record" in notes[2]
    assert "The event is" not in notes[3]


def test_open_results_is_shared_until_the_catalog_changes(copy_results):
    first = open_results(copy_results)
    assert open_results(copy_results) is first
    build_catalog(copy_results)
    assert open_results(copy_results) is not first


def test_default_results_dir(tmp_path):
    assert default_results_dir([], cwd=tmp_path) == tmp_path / "results"
    assert default_results_dir(["/data/run1"]) == Path("/data/run1")


def test_the_trial_of_the_url():
    assert read_query({"trial": [b"42"]}).trial == 42
    assert read_query({"trial": ["7"]}).trial == 7
    assert read_query({}).trial is None
    for bad in (b"x", b"1e9", b"../../x", b"9" * 40):  # kept as text: the page says it is no trial
        assert read_query({"trial": [bad]}).trial == bad.decode()


@pytest.mark.parametrize("raw", [b"9" * 5000, b"-3", b"-" + b"9" * 30, b"100000", b"1e9", b"../../x", b"\xff\xfe", b""])
def test_an_absurd_trial_in_the_url_is_a_message_on_the_page(results_dir, raw):
    query = read_query({"trial": [raw]})
    page = build_app(results_dir, trial=query.trial, notes=query.notes)
    alert = next(obj for obj in page.select(pn.pane.Alert) if obj.name == "message")
    if raw:
        assert alert.visible and ("is not in the ensemble; choose a trial number from" in alert.object
                                  or "The URL's trial" in alert.object)
        assert len(alert.object) < 200
    else:
        assert not alert.visible


@pytest.mark.parametrize("typed", [10**6, -1, 10**40])
def test_a_trial_out_of_range_in_the_trial_box_says_so(results, typed):
    app = Dashboard(results)
    shown = app.state.trial
    app.trial_input.value = typed
    assert app.state.trial == shown and app.trial_input.value == shown
    assert app.message.visible and "not in the ensemble" in app.message.object


def test_a_product_refused_for_pointing_outside_the_folder_says_so(copy_results):
    item = copy_results / "catalog" / "bands" / "bands.json"
    doc = json.loads(item.read_text())
    doc["assets"]["data"]["href"] = "../../../outside.zarr"
    item.write_text(json.dumps(doc))
    res = Results(read_catalog(copy_results))
    problem = res.bands_problem()
    assert "outside the results folder" in problem.detail and "not computed yet" not in problem.detail
    assert "refused" in products_markdown(res) and "outside the results folder" in products_markdown(res)


# ----------------------------------------------------------------------------------------------
# State
# ----------------------------------------------------------------------------------------------


def test_state_trial(results):
    state = DashboardState(results)
    assert state.trial == 0 and state.channels == list(DEFAULT_CHANNELS)
    assert state.set_trial(3) and state.trial == 3
    assert not state.set_trial(999) and state.trial == 3 and "not in the ensemble" in state.message
    assert state.set_trial("5") and state.trial == 5 and state.message == ""
    state.step_trial(+1)
    assert state.trial == 5  # the last
    state.step_trial(-10)
    assert state.trial == 0


def test_state_channels_and_window(results):
    state = DashboardState(results)
    state.set_channels(["pitch", "wind_speed", "nonsense"])
    assert state.channels == ["wind_speed", "pitch"]
    state.set_channels([])
    assert state.channels == ["wind_speed", "pitch"] and state.message
    state.set_window(100, 20)
    assert state.window == (20.0, 100.0)
    state.set_window(-50, 1e9)
    assert state.window == state.full_window
    before = state.window
    for bad in (("a", 3), (float("nan"), 4), (1e6, 2e6)):
        state.set_window(*bad)
        assert state.window == before and state.message
    state.reset_window()
    assert state.window == state.full_window


def test_state_select_event(results):
    state = DashboardState(results)
    state.select_event(1)
    trial = EVENT_ROWS[1][0]
    assert state.event == 1 and state.trial == trial and state.window == display_window(1)
    state.select_event(42)
    assert state.event == 1 and "no event row" in state.message


# ----------------------------------------------------------------------------------------------
# Page
# ----------------------------------------------------------------------------------------------


def test_switching_trial_redraws_with_that_trials_data(results, results_dir):
    app = Dashboard(results)
    ens = store.open_ensemble(results_dir)
    view = app.trajectories
    assert set(view.sources) == set(DEFAULT_CHANNELS)
    app.trial_input.value = 4  # as the browser does
    assert app.state.trial == 4
    for name, source in view.sources.items():
        assert source.tags == [4]
        np.testing.assert_array_equal(source.data["value"], ens[name].sel(trial=4).values)
    app.next_button.clicks += 1
    assert app.state.trial == 5 and view.sources["surge"].tags == [5]
    assert "Trial 5" in app.trial_info.object


def test_channels_and_window_widgets(results):
    app = Dashboard(results)
    app.channel_select.value = ["surge", "tendon_tension"]
    assert app.state.channels == ["surge", "tendon_tension"]
    figures = [row[0] for row in app.trajectories.pane.object.children]
    assert [f.name for f in figures] == ["figure-surge", "figure-tendon_tension"]
    assert app.trajectories.sources["tendon_tension"].tags == [app.state.trial]
    app.window_slider.value = (30.0, 60.0)
    assert (app.trajectories.x_range.start, app.trajectories.x_range.end) == (30.0, 60.0)
    app.reset_button.clicks += 1
    assert app.window_slider.value == app.state.full_window


def test_selecting_an_event_row_navigates_to_it(results):
    app = Dashboard(results)
    view = app.events
    assert view.widget is None  # filled on the first visit of its tab
    app.tabs.active = 1
    assert view.widget is not None and len(view.widget.value) == len(EVENT_ROWS)
    detail = list(view.detail.objects)
    view.widget.selection = [0]
    trial, category, _, start, end = EVENT_ROWS[0]
    assert app.state.trial == trial and app.state.window == display_window(0)
    assert app.trajectories.sources["surge"].tags == [trial]
    assert f"Trial {trial}: {category}" in view.summary.object
    assert list(view.detail.objects) == detail  # panes are updated, never replaced
    # the event figure: the paper's nine channels over the window, the region shaded
    figure = view.window_pane.object
    assert [row[0].name for row in figure.children] == [f"event-figure-{c}" for c in PAPER_CHANNELS]
    panel = figure.children[0][0]
    boxes = [r for r in panel.center if type(r).__name__ == "BoxAnnotation"]
    assert [(b.left, b.right) for b in boxes] == [(start, end)]
    source = panel.select_one({"name": "event-trajectory-wind_speed"})
    assert source.tags == [trial] and source.data["time"][0] <= display_window(0)[0]
    # spectra: calm vs anomalous, wind and waves
    assert view.spectra_pane.visible and not view.spectra_note.visible
    names = [f.name for f in view.spectra_pane.object.select({"type": __import__("bokeh.models", fromlist=["Plot"]).Plot})]
    assert sorted(names) == ["spectrum-wave_amplitude", "spectrum-wind_amplitude"]
    shown = view.spectra_pane.object.select_one({"name": "spectrum-wind_amplitude-source"}).data
    stored = results.event_spectra(view.table.iloc[0].to_dict())[0]
    assert str(stored["event_id"].values) == view.table["event_id"][0]
    n_bins = int(np.isfinite(stored["frequency"].values).sum())
    assert len(shown["f"]) == n_bins and np.all(np.isfinite(shown["f"]))  # the NaN padding is left out
    np.testing.assert_allclose(shown["anomalous"], stored["wind_amplitude"].sel(window="anomalous").values[:n_bins])
    # re-runs over the original, with the verdict and the shares
    assert view.reruns_pane.visible and view.shares_pane.visible and view.raw.visible
    assert "**Verdict: " in view.verdict.object and "| same wind |" in view.verdict.object
    assert view.shares_pane.object.name == "event-shares"
    sources = __import__("bokeh.models", fromlist=["ColumnDataSource"]).ColumnDataSource
    reruns = view.reruns_pane.object
    assert [f[0].name for f in reruns.children] == ["rerun-envelope-same-wind", "rerun-envelope-same-waves"]
    runs = {m.name for m in reruns.select({"type": sources})}
    assert {"rerun-envelope-same_wind_new_waves", "rerun-envelope-same_wind_still_water",
            "rerun-envelope-same_waves_new_wind", "rerun-envelope-stored-wind"} <= runs
    envelope = reruns.select_one({"name": "rerun-envelope-same_wind_new_waves"}).data
    assert (envelope["low"] <= envelope["median"]).all() and (envelope["median"] <= envelope["high"]).all()
    # the raw signals on demand
    view.raw.value = True
    reruns = view.reruns_pane.object
    runs = {m.name for m in reruns.select({"type": sources})}
    assert {"rerun-pitch_rate-original-0", "rerun-pitch_rate-same_wind_new_waves-1", "rerun-stored-pitch_rate"} <= runs
    # the original family reproduces the stored trajectory (float32 store)
    original = reruns.select_one({"name": "rerun-pitch_rate-original-0"}).data["value"]
    stored = reruns.select_one({"name": "rerun-stored-pitch_rate"}).data["value"]
    np.testing.assert_allclose(original, stored, rtol=1e-4, atol=1e-5)
    # the second event has fewer frequency bins than the first: its NaN padding is not drawn
    view.widget.selection = [1]
    shown = view.spectra_pane.object.select_one({"name": "spectrum-wave_amplitude-source"}).data
    stored = results.event_spectra(view.table.iloc[1].to_dict())[0]
    assert np.isnan(stored["frequency"].values).any()
    assert len(shown["f"]) == int(np.isfinite(stored["frequency"].values).sum()) and np.all(np.isfinite(shown["calm"]))
    # an event without spectra or re-runs says so
    view.widget.selection = [2]
    assert app.state.trial == EVENT_ROWS[2][0]
    assert view.spectra_note.visible and "No spectra for this event" in view.spectra_note.object
    assert not view.reruns_pane.visible and "No re-runs for this event" in view.verdict.object
    # filtering by category keeps the rows of that category
    view.filter.value = ["quiet_pitch"]
    assert view.widget.current_view["category"].tolist() == ["quiet_pitch"]


def test_event_products_missing_from_the_catalog(copy_results):
    build_catalog(copy_results, with_events=False)
    res = Results(read_catalog(copy_results))
    record = {"trial": 4, "category": "wave_surge", "rank": 1}
    spectra, why = res.event_spectra(record)
    assert spectra is None and "spectra.zarr" in why and "snakemake -c2" in why
    reruns, why = res.event_reruns(record)
    assert reruns is None and "reruns.zarr" in why


def test_verdict_markdown():
    text = verdict_markdown({"label": "wind-dominant", "reason": "the wind's share is larger", "wind_share": 0.6,
                             "wind_share_low": 0.5, "wind_share_high": 0.7, "still_water_share": 0.55})
    assert text.startswith("**Verdict: wind-dominant**: the wind's share is larger\n\n| share of the anomaly")
    assert "| same wind | 0.60 | 0.50 – 0.70 |" in text and "| still water | 0.55 | (one run) |" in text
    assert verdict_markdown({"verdict": float("nan")}) == "**Verdict:** not available."
    ds = xr.Dataset(coords={"label": ("run", ["undetermined"]), "reason": ("run", ["the intervals overlap"]),
                            "waves_share": ("run", [0.1])})
    assert verdict_markdown({}, ds).startswith("**Verdict: undetermined**: the intervals overlap\n\n")
    assert "| same waves | 0.10 | nan – nan |" in verdict_markdown({}, ds)


def plots(model) -> list:
    """The Bokeh plots (figures) inside a layout."""
    from bokeh.models import Plot

    return list(model.select({"type": Plot}))


def test_distributions_tab_builds_on_first_visit(results):
    app = Dashboard(results)
    view = app.distributions
    assert not view.built
    app.tabs.active = 2
    assert view.built and view.worker is None  # no server session: computed in place
    assert view.pdf_pane.visible and view.pdf_pane.object is not None
    assert not view.ext_pane.visible  # the fixture's catalog lists no extremes
    assert view.hp_pane.visible and view.hp_pane.object.name == "heave-pitch"
    assert "Pearson's r" in view.hp_caption.object


def test_distributions_tab_shows_the_extremes_the_catalog_lists(copy_results):
    from fowt.analysis.extremes import trial_extremes

    store.write_dataset(trial_extremes(store.open_ensemble(copy_results)), copy_results / "extremes.zarr")
    build_catalog(copy_results)
    app = Dashboard(Results(read_catalog(copy_results)))
    app.tabs.active = 2
    assert app.distributions.ext_pane.visible and len(plots(app.distributions.ext_pane.object)) == 3
    assert "Per-trial extremes" in app.distributions.ext_caption.object


def test_distributions_missing(copy_results):
    shutil.rmtree(copy_results / "distributions.zarr")
    build_catalog(copy_results)
    app = Dashboard(Results(read_catalog(copy_results)))
    app.tabs.active = 2
    assert app.distributions.pdf_note.visible and "not computed yet" in app.distributions.pdf_note.object
    assert app.distributions.hp_pane.visible  # computed from the ensemble all the same


def test_colours_and_order_match_fowt_plotting():
    from fowt.dashboard import figures as dashboard_figures
    from fowt.figures import style as plotting

    assert CHANNEL_ORDER == plotting.VARIABLE_ORDER
    assert dashboard_figures.COLORS is plotting.COLORS


def test_build_app_never_raises(tmp_path, copy_results):
    page = build_app(tmp_path / "missing")
    assert page.name == "error-page"
    assert "snakemake -c2" in page.objects[1].object
    shutil.rmtree(copy_results / "ensemble.zarr")
    build_catalog(copy_results)
    page = build_app(copy_results)
    assert page.name == "error-page"
    assert "ensemble.zarr" in page.objects[1].object and "not computed yet" in page.objects[1].object


def test_catalog_listing_a_deleted_store(copy_results):
    shutil.rmtree(copy_results / "ensemble.zarr")  # listed, but gone
    page = build_app(copy_results)
    assert page.name == "error-page" and "unreadable" in page.objects[1].object


def test_incomplete_folder_without_events_shows_how_to_make_them(copy_results):
    build_catalog(copy_results, with_events=False)
    app = Dashboard(Results(read_catalog(copy_results)))
    app.tabs.active = 1
    assert app.events.widget is None
    text = app.events.panel.objects[0].object
    assert "not computed yet" in text and "snakemake -c2" in text


def test_only_catalog_products_are_opened(results_dir, monkeypatch):
    """Whatever the page is asked (trials, events, channels, tabs), it opens only listed products."""
    opened: list[Path] = []
    real = store.open_store

    def spy(location, **kwargs):
        opened.append(Path(location).resolve())
        return real(location, **kwargs)

    monkeypatch.setattr(store, "open_store", spy)
    monkeypatch.setattr(xr, "open_dataset", lambda *a, **k: pytest.fail("open_dataset called"))
    page_results = Results(read_catalog(results_dir))
    app = Dashboard(page_results)
    for trial in (1, "../../etc/passwd", 10**9, 3):
        app.state.set_trial(trial)
    app.tabs.active = 1
    app.events.widget.selection = [2]
    app.channel_select.value = ["surge", "../secret", "heave"]
    app.tabs.active = 2
    allowed = {p.path for p in page_results.catalog.products.values()}
    assert opened and set(opened) <= allowed


def test_study_summary_names_the_rotor_table_and_what_the_table_overruled():
    from types import SimpleNamespace

    from fowt.dashboard.views import study_summary

    study = {"preset": "paper", "rotor_table": "rosco (bundled Cp_Ct_Cq.NREL5MW.txt)", "simulation_hash": "abc",
             "physics": {"nearest_lookup": False}, "physics_requested": {"nearest_lookup": True}}
    results = SimpleNamespace(catalog=SimpleNamespace(study=study), n_trials=4, time=np.array([0.0, 50.0]), root="r")
    text = study_summary(results)
    assert "rotor table `rosco (bundled Cp_Ct_Cq.NREL5MW.txt)`" in text
    assert "`nearest_lookup` integrated as `False` (requested `True`)" in text
    del study["physics_requested"]
    assert "requested" not in study_summary(results)


def test_a_corrupted_ensemble_chunk_is_named_on_the_page(copy_results):
    chunk = next((copy_results / "ensemble.zarr" / "surge" / "c").rglob("*"))
    while chunk.is_dir():
        chunk = next(chunk.iterdir())
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF
    chunk.write_bytes(bytes(data))
    page = build_app(copy_results)
    text = page.objects[1].object
    assert "is corrupted" in text and "surge/c/" in text
