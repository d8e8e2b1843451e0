"""The pipeline's rare-event stages on config/ci.yaml: extremes, heave-pitch, the events checkpoint,
per-event spectra and re-runs, the stores gathering them, the figures and ``snakemake --report``.

ci.yaml loosens the event criteria to its 50 s records, so the tiny study flags wave-surge, short-
and long-correlated events: the spectra of some are computed and those of the whole-record ones
are skipped (no room for a calm window), and the long-correlated ones are re-run. The study runs
once per session (:func:`test_pipeline.base_run`, shared with tests/test_pipeline.py); tests that
change something work on a copy.

- every new product exists, opens, carries CF attributes and provenance, and is in the catalog;
- the dashboard's reader (fowt.dashboard) finds each event's spectra and re-runs;
- a changed detection threshold re-plans the detection and the per-event stages, never a
  simulation or the ensemble; an event it leaves unchanged keeps its spectra and re-runs;
- re-run and spectra settings re-run only their own stages; extremes and heave-pitch settings the
  reductions (one pass for the bands, distributions, extremes and heave-pitch), whose products
  are those of the four stages run alone;
- ``snakemake --report`` writes one HTML file;
- bad values of the new config sections stop Snakemake with one line naming the field.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from test_pipeline import (
    CI_CONFIG,
    REPO,
    base_run,
    ci_study,
    copy_workdir,
    override,
    planned_jobs,
    run,
)

from fowt import store
from fowt.analysis.events import CATEGORIES, EVENT_COLUMNS, EventCriteria, NormalLevels
from fowt.analysis.reruns import FAMILIES, AttributionRule
from fowt.errors import FowtInputError
from fowt.pipeline.config import validate_config
from fowt.pipeline.stages import EVENT_ID_PATTERN, event_id, seconds_tag
from fowt.variables import VARIABLES

SCHEMA = yaml.safe_load((REPO / "src" / "fowt" / "data" / "config.schema.yaml").read_text())
DEFAULT = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
PER_EVENT_STAGES = {"event_spectra", "event_reruns"}
SIMULATION_STAGES = {"simulate_block", "simulation_spec", "ensemble", "seeds"}


@pytest.fixture(scope="session")
def base(tmp_path_factory) -> Path:
    return base_run(tmp_path_factory)


@pytest.fixture
def work(base, tmp_path) -> Path:
    return copy_workdir(base, tmp_path / "work")


def events_table(workdir: Path) -> pd.DataFrame:
    return pd.read_csv(workdir / "results" / "events.csv")


def selected(table: pd.DataFrame, categories) -> list[str]:
    return [e for e, c in zip(table["event_id"], table["category"]) if c in categories]


def assert_cf(ds: xr.Dataset, what: str) -> None:
    for name, var in ds.variables.items():
        if np.issubdtype(var.dtype, np.number):
            assert var.attrs.get("units") not in (None, "") and var.attrs.get("long_name"), (what, name)


def mtimes(paths) -> dict[str, int]:
    return {str(p): p.stat().st_mtime_ns for p in paths}


# ----------------------------------------------------------------------------------------------
# The config
# ----------------------------------------------------------------------------------------------


def test_config_lists_every_criterion_and_attribution_field_at_the_library_defaults():
    criteria = DEFAULT["analysis"]["events"]["criteria"]
    assert criteria == EventCriteria().to_dict()
    assert DEFAULT["analysis"]["reruns"]["attribution"] == dataclasses.asdict(AttributionRule())
    analysis = SCHEMA["properties"]["analysis"]["properties"]
    assert set(analysis["events"]["properties"]["criteria"]["properties"]) == {f.name for f in dataclasses.fields(EventCriteria)}
    assert set(analysis["reruns"]["properties"]["attribution"]["properties"]) == {
        f.name for f in dataclasses.fields(AttributionRule)}
    for section in ("spectra", "reruns"):
        assert analysis[section]["properties"]["categories"]["items"]["enum"] == list(CATEGORIES)
    assert analysis["extremes"]["properties"]["variables"]["items"]["enum"] == list(VARIABLES)
    study = validate_config(DEFAULT, SCHEMA, base_dir=REPO)
    assert study.events.top_k == 5 and study.events.event_criteria() == EventCriteria()
    assert study.reruns.realizations == 32 and study.reruns.categories == ("long_correlated", "quiet_pitch")
    assert study.reruns.population_trials == 200 and study.reruns.attribution_rule() == AttributionRule()
    assert set(study.spectra.categories) == set(CATEGORIES)


def test_event_ids_name_category_trial_and_window():
    import re

    assert seconds_tag(512.5) == "512.5" and seconds_tag(1000.0) == "1000" and seconds_tag(0.0) == "0"
    assert seconds_tag(123456.25) == "123456.25"
    name = event_id("quiet_pitch", 42, 512.5, 1000.0)
    assert name == "quiet_pitch_trial42_512.5-1000s"
    assert re.fullmatch(EVENT_ID_PATTERN, name)
    assert re.fullmatch(EVENT_ID_PATTERN, event_id("wind_drop_surge", 0, 0.0, 37.25))


BAD_EVENT_CONFIG = [
    ({"events": {"top_k": 0}}, "analysis.events.top_k: 0"),
    ({"events": {"criteria": {"normal_quantile": 1.5}}}, "analysis.events.criteria.normal_quantile: 1.5"),
    ({"events": {"criteria": {"anomaly_quantile": 0.5}}}, "analysis.events.criteria.anomaly_quantile: 0.5 is not allowed; it must be >= normal_quantile"),
    ({"events": {"criteria": {"long_min_duration_s": 5.0}}}, "analysis.events.criteria.short_max_duration_s: 8.0 is not allowed; it must be shorter than long_min_duration_s"),
    ({"events": {"criteria": {"threshold": 3}}}, "unknown key 'threshold' in analysis.events.criteria"),
    ({"events": {"criteria": {"platform_variables": ["pitch", "yaw"]}}}, "analysis.events.criteria.platform_variables[1]: 'yaw'"),
    ({"events": {"criteria": {"stats_stride": 0}}}, "analysis.events.criteria.stats_stride: 0"),
    ({"reruns": {"realizations": 1}}, "analysis.reruns.realizations: 1"),
    ({"reruns": {"categories": ["long_correlated", "storm"]}}, "analysis.reruns.categories[1]: 'storm'"),
    ({"reruns": {"population_trials": 1}}, "analysis.reruns.population_trials: 1"),
    ({"reruns": {"attribution": {"confidence": 1.5}}}, "analysis.reruns.attribution.confidence: 1.5"),
    ({"reruns": {"attribution": {"n_bootstrap": 3}}}, "analysis.reruns.attribution.n_bootstrap: 3"),
    ({"reruns": {"attribution": {"keep_fraction": 0.6}}}, "unknown key 'keep_fraction' in analysis.reruns.attribution"),
    ({"spectra": {"categories": ["gust"]}}, "analysis.spectra.categories[0]: 'gust'"),
    ({"spectra": {"max_frequency_hz": 0}}, "analysis.spectra.max_frequency_hz: 0"),
    ({"extremes": {"n_boot": -1}}, "analysis.extremes.n_boot: -1"),
    ({"extremes": {"variables": []}}, "analysis.extremes.variables"),
    ({"extremes": {"variables": ["surge", "yaw"]}}, "analysis.extremes.variables[1]: 'yaw'"),
    ({"extremes": {"return_periods": [1, 10]}}, "analysis.extremes.return_periods[0]: 1"),
    ({"heave_pitch": {"stride": 1000}}, "analysis.heave_pitch.stride: 1000"),
    ({"heave_pitch": {"pdf_mode": "peaks"}}, "analysis.heave_pitch.pdf_mode: 'peaks'"),
    ({"heave_pitch": {"tail": 0.5}}, "analysis.heave_pitch.tail: 0.5"),
]


@pytest.mark.parametrize("use_schema", [True, False], ids=["schema", "python"])
@pytest.mark.parametrize("change, expected", BAD_EVENT_CONFIG, ids=[str(i) for i in range(len(BAD_EVENT_CONFIG))])
def test_bad_analysis_values_give_one_line_naming_the_field(change, expected, use_schema):
    with pytest.raises(FowtInputError) as info:
        if use_schema:
            ci_study({"analysis": change})
        else:
            from fowt.pipeline import config as cfg

            merged = cfg.merge_config(cfg.merge_config(DEFAULT, yaml.safe_load(CI_CONFIG.read_text())), {"analysis": change})
            validate_config(merged, None, base_dir=REPO)
    message = str(info.value)
    assert "\n" not in message and message.startswith("config: ")
    assert expected in message, message
    assert "allowed" in message or "must" in message


@pytest.mark.parametrize(
    "change, field",
    [
        ({"analysis": {"events": {"criteria": {"normal_quantile": 1.5}}}}, "analysis.events.criteria.normal_quantile: 1.5"),
        ({"analysis": {"reruns": {"realizations": 0}}}, "analysis.reruns.realizations: 0"),
        ({"analysis": {"reruns": {"attribution": {"confidence": 0.0}}}}, "analysis.reruns.attribution.confidence: 0"),
    ],
    ids=["criterion", "realizations", "attribution-rule"],
)
def test_bad_event_config_stops_snakemake_with_one_line(tmp_path, change, field):
    result = run(tmp_path, extra_configs=(override(tmp_path, "bad", change),), check=False)
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fowt: error: config: ") and field in lines[0], result.stderr
    assert not (tmp_path / "results").exists() and not (tmp_path / "logs").exists()


# ----------------------------------------------------------------------------------------------
# The products
# ----------------------------------------------------------------------------------------------


def test_events_table_criteria_and_levels(base):
    results = base / "results"
    study = ci_study()
    table = events_table(base)
    assert list(table.columns) == [*EVENT_COLUMNS, "event_id"]
    assert len(table) >= 1, "ci.yaml must flag at least one event"
    assert set(table["category"]) <= set(CATEGORIES)
    assert table.groupby("category").size().max() <= study.events.top_k
    assert (table["end_s"] >= table["start_s"]).all()
    for row in table.itertuples():
        assert row.event_id == event_id(row.category, row.trial, row.start_s, row.end_s)
    ens = store.open_ensemble(results)
    np.testing.assert_array_equal(table["wind_seed"].astype(np.uint64), ens.wind_seed.sel(trial=table["trial"].values).values)
    # the record-edge flags say whether the window reaches the record's first / last sample
    first, last = float(ens["time"].values[0]), float(ens["time"].values[-1])
    assert table["starts_at_record_start"].dtype == bool and table["ends_at_record_end"].dtype == bool
    assert (table["starts_at_record_start"] == (table["start_s"] == first)).all()
    assert (table["ends_at_record_end"] == (table["end_s"] == last)).all()
    criteria = json.loads((results / "events" / "criteria.json").read_text())
    assert EventCriteria.from_mapping(criteria["criteria"]) == study.events.event_criteria()
    assert criteria["top_k"] == study.events.top_k and criteria["source_config_hash"] == ens.attrs["config_hash"]
    assert {row["name"] for row in criteria["criteria_table"]} == {f.name for f in dataclasses.fields(EventCriteria)}
    levels = NormalLevels.from_dict(json.loads((results / "events" / "levels.json").read_text())["levels"])
    assert levels.n_trials == ens.sizes["trial"]
    # the event figures: one per event, nothing else
    assert sorted(p.stem for p in (results / "figures" / "events").glob("*.png")) == sorted(table["event_id"])


def test_spectra_per_event_and_gathered(base):
    results = base / "results"
    table = events_table(base)
    chosen = selected(table, ci_study().spectra.categories)
    assert chosen
    spectra = store.open_product(results, "spectra")
    assert_cf(spectra, "spectra")
    assert spectra.attrs["product"] == "spectra" and spectra.attrs["source_config_hash"]
    skipped = json.loads(spectra.attrs["skipped"])
    computed = list(spectra["event_id"].values.astype(str)) if spectra.sizes.get("event") else []
    assert sorted(computed + list(skipped)) == sorted(chosen)
    assert computed and skipped, "ci.yaml's events should exercise both computed and skipped spectra"
    for identifier in chosen:
        per_event = xr.open_dataset(results / "events" / identifier / "spectra.nc")
        assert per_event.attrs["event_id"] == identifier and per_event.attrs["status"] in ("ok", "skipped")
        assert (results / "figures" / "spectra" / f"{identifier}.png").stat().st_size > 0
        if per_event.attrs["status"] == "ok":
            assert_cf(per_event, identifier)
            assert set(per_event.window.values) == {"anomalous", "calm"}
            row = spectra.isel(event=computed.index(identifier))
            n = per_event.sizes["frequency"]
            np.testing.assert_array_equal(row.frequency.values[:n], per_event.frequency.values)
            assert np.isnan(row.frequency.values[n:]).all()
            np.testing.assert_array_equal(row.wave_amplitude.values[:, :n], per_event.wave_amplitude.values)
            assert int(row["rank"]) == int(table.set_index("event_id").loc[identifier, "rank"])
        else:
            assert "calm window" in per_event.attrs["reason"] and skipped[identifier] == per_event.attrs["reason"]
    assert sorted(p.stem for p in (results / "figures" / "spectra").glob("*.png")) == sorted(chosen)


def test_reruns_verdicts_and_summary(base):
    results = base / "results"
    table = events_table(base)
    study = ci_study()
    chosen = selected(table, study.reruns.categories)
    assert chosen, "ci.yaml must flag an event of a re-run category"
    reruns = store.open_product(results, "reruns")
    assert_cf(reruns, "reruns")
    assert reruns.attrs["variable"] == "pitch_rate"
    r = study.reruns.realizations
    per_event = 2 * r + 3  # original, R new waves, R new winds, constant wind, still water
    assert reruns.sizes["run"] == per_event * len(chosen)
    assert sorted(set(reruns["event_id"].values.astype(str))) == sorted(chosen)
    families = Counter(reruns["family"].values.astype(str))
    assert families == Counter({f: (r if "new" in f else 1) * len(chosen) for f in FAMILIES})
    ens = store.open_ensemble(results)
    verdicts = pd.read_csv(results / "verdicts.csv")
    assert sorted(verdicts["event_id"]) == sorted(chosen)
    assert set(verdicts["label"]) <= {"wind-dominant", "wave-dominant", "undetermined"}
    for column in ("wind_share", "wind_share_low", "wind_share_high", "waves_share", "difference_low",
                   "still_water_share", "constant_wind_share"):
        assert column in verdicts.columns, column
    assert (verdicts["wind_share_low"] <= verdicts["wind_share"]).all()
    assert (verdicts["n_same_wind"] == r).all() and (verdicts["primary"] == "pitch_rate_envelope").all()
    # a verdict says whether its event is cut by the record's edges, as the events table does
    edges = ["starts_at_record_start", "ends_at_record_end"]
    pd.testing.assert_frame_equal(verdicts.set_index("event_id").loc[chosen, edges],
                                  table.set_index("event_id").loc[chosen, edges])
    for identifier in chosen:
        folder = results / "events" / identifier
        for family in FAMILIES:
            ds = xr.open_dataset(folder / "reruns" / f"{family}.nc")
            assert ds.attrs["family"] == family and ds.attrs["event_id"] == identifier
            assert_cf(ds, f"{identifier}/{family}")
        original = reruns.isel(run=np.flatnonzero((reruns.event_id.values.astype(str) == identifier)
                                                  & (reruns.family.values.astype(str) == "original")))
        trial = int(original.trial.values[0])
        # the original re-run reproduces the stored (float32) trial
        np.testing.assert_allclose(original.pitch.values[0], ens.pitch.sel(trial=trial).values, atol=1e-5)
        document = json.loads((folder / "verdict.json").read_text())
        assert document["label"] == str(original.label.values[0]) == verdicts.set_index("event_id").loc[identifier, "label"]
        assert document["rerun_trajectories"] == per_event and document["baseline_trials"] == study.n_trials - 1
        measures = document["numbers"]["measures"]
        assert set(measures) == {"pitch_rate_envelope", "peak_pitch_rate", "heave_deviation", "min_heave"}
        assert document["numbers"]["primary"] == "pitch_rate_envelope"
        assert np.isfinite(measures["peak_pitch_rate"]["baseline"])
        assert (results / "figures" / "reruns" / f"{identifier}.png").stat().st_size > 0
    summary = pd.read_csv(results / "reruns_summary.csv")
    assert summary.iloc[0]["category"] == "all" and summary.iloc[0]["n_events"] == len(chosen)
    assert {"paper_conclusion_fraction", "wind_dominant", "wave_dominant", "undetermined", "mean_wind_share",
            "mean_waves_share"} <= set(summary.columns)


def test_population_attribution(base):
    results = base / "results"
    study = ci_study()
    ds = store.open_product(results, "attribution")
    assert_cf(ds, "attribution")
    n = min(study.reruns.population_trials, study.n_trials)
    assert ds.sizes["trial"] == n and list(ds["sample"].values) == ["original", "same_wind", "same_waves"]
    assert ds.attrs["rerun_trajectories"] == 2 * n
    ens = store.open_ensemble(results)
    # the originals' measures are the stored trials'
    original = ds["max_abs_pitch"].sel(sample="original")
    stored = np.abs(ens.pitch.sel(trial=ds.trial.values)).max("time")
    np.testing.assert_allclose(original.values, stored.values, rtol=1e-6)
    table = pd.read_csv(results / "attribution.csv")
    assert set(table["quantity"]) == {"wind", "waves", "interaction", "wind_total", "waves_total"}
    assert set(table["measure"]) == {"max_pitch_rate_envelope", "max_abs_pitch", "max_surge", "min_heave"}
    assert (table["low"] <= table["high"]).all()
    assert (results / "figures" / "attribution.png").stat().st_size > 0


def test_extremes_and_heave_pitch(base):
    results = base / "results"
    study = ci_study()
    extremes = store.open_product(results, "extremes")
    assert_cf(extremes, "extremes")
    assert extremes.sizes["trial"] == study.n_trials and "surge_max" in extremes and "tendon_tension_min" in extremes
    assert extremes.attrs["product"] == "extremes" and extremes.attrs["stage_hash"]
    gev = pd.read_csv(results / "extremes" / "gev.csv")
    assert [(r.variable, r.kind) for r in gev.itertuples()] == [(v, k) for v in study.extremes.variables for k in ("max", "min")]
    # 4 trials are too few for a GEV fit: each row says so, and each figure is a note
    assert gev["note"].str.contains("too few").all()
    assert sorted(p.name for p in (results / "figures" / "gev").glob("*.png")) == sorted(
        f"{v}_{k}.png" for v in study.extremes.variables for k in ("max", "min")
    )
    cooccurrence = pd.read_csv(results / "extremes" / "cooccurrence.csv")
    assert len(cooccurrence) == study.n_trials * len(VARIABLES) * 2
    np.testing.assert_allclose(
        cooccurrence.query("variable == 'surge' and kind == 'max'")["surge"].values, extremes.surge_max.values, rtol=1e-6
    )
    for name, x, y in (("heave_pitch", "heave", "pitch"), ("pitch_heave", "pitch", "heave")):
        ds = store.open_product(results, name)
        assert_cf(ds, name)
        assert (ds.attrs["x"], ds.attrs["y"]) == (x, y) and -1 <= ds.attrs["pearson_r"] <= 1
        assert ds.sizes["bin"] == study.heave_pitch.bins
    pdfs = store.open_product(results, "heave_pitch_pdfs")
    assert_cf(pdfs, "heave_pitch_pdfs")
    assert list(pdfs.kind.values) == ["all", "at_max", "at_min"]
    assert (results / "figures" / "heave_pitch.png").stat().st_size > 0


def test_the_reductions_one_pass_makes_what_the_four_stages_make_alone(base, tmp_path):
    from fowt.pipeline.config import canonical_json
    from fowt.pipeline.stages import analyses

    results, study = base / "results", ci_study()
    analyses.bands(ensemble=str(results), percentiles=study.bands.percentiles, output=str(tmp_path / "bands.zarr"))
    analyses.distributions(ensemble=str(results), bins=study.distributions.bins, stride=study.distributions.stride,
                           output=str(tmp_path / "distributions.zarr"))
    analyses.extremes(ensemble=str(results), spec_json=canonical_json(study.extremes_spec()),
                      output=str(tmp_path / "extremes.zarr"), gev=str(tmp_path / "gev.csv"),
                      cooccurrence=str(tmp_path / "cooccurrence.csv"), figures_dir=str(tmp_path / "gev"))
    analyses.heave_pitch(ensemble=str(results), spec_json=canonical_json(study.heave_pitch_spec()),
                         output=str(tmp_path / "heave_pitch.zarr"), swapped=str(tmp_path / "pitch_heave.zarr"),
                         pdfs=str(tmp_path / "heave_pitch_pdfs.zarr"))
    for name in ("bands", "distributions", "extremes", "heave_pitch", "pitch_heave", "heave_pitch_pdfs"):
        xr.testing.assert_identical(store.open_store(tmp_path / f"{name}.zarr").load().drop_attrs(deep=False),
                                    store.open_product(results, name).load().drop_attrs(deep=False))
    for table in ("gev.csv", "cooccurrence.csv"):
        assert (tmp_path / table).read_text() == (results / "extremes" / table).read_text()
    assert "reductions: one pass over 4 trials" in (base / "logs" / "reductions.log").read_text()


def test_catalog_lists_the_new_products_and_their_files(base):
    results = base / "results"
    catalog = json.loads((results / "catalog" / "catalog.json").read_text())
    items = {}
    for link in catalog["links"]:
        if link["rel"] == "item":
            path = (results / "catalog" / link["href"]).resolve()
            items[path.stem] = (path, json.loads(path.read_text()))
    for name in ("extremes", "heave_pitch", "pitch_heave", "heave_pitch_pdfs", "events", "spectra", "reruns",
                 "attribution"):
        assert name in items, name
    hrefs = {}
    for item_id, (path, item) in items.items():
        for key, asset in item["assets"].items():
            assert not os.path.isabs(asset["href"])
            target = (path.parent / asset["href"]).resolve()
            assert target.exists() and target.is_relative_to(results.resolve()), (item_id, key)
            hrefs.setdefault(item_id, set()).add(target.relative_to(results.resolve()).as_posix())
    table = events_table(base)
    study = ci_study()
    assert {"events.csv", "events/criteria.json", "events/levels.json"} <= hrefs["events"]
    assert {f"figures/events/{e}.png" for e in table["event_id"]} <= hrefs["events"]
    assert {f"figures/spectra/{e}.png" for e in selected(table, study.spectra.categories)} <= hrefs["spectra"]
    assert {f"events/{e}/spectra.nc" for e in selected(table, study.spectra.categories)} <= hrefs["spectra"]
    chosen = selected(table, study.reruns.categories)
    assert {f"figures/reruns/{e}.png" for e in chosen} | {f"events/{e}/reruns/original.nc" for e in chosen} <= hrefs["reruns"]
    assert {"verdicts.csv", "reruns_summary.csv"} <= hrefs["reruns"]
    assert {"attribution.csv", "figures/attribution.png"} <= hrefs["attribution"]
    assert {"extremes/gev.csv", "extremes/cooccurrence.csv", "figures/gev/surge_max.png"} <= hrefs["extremes"]
    derived = {item_id: [l["href"] for l in item["links"] if l["rel"] == "derived_from"] for item_id, (_, item) in items.items()}
    assert any("events" in href for href in derived["spectra"]) and any("ensemble" in h for h in derived["events"])
    events_props = items["events"][1]["properties"]
    assert events_props["fowt:source_config_hash"] == items["ensemble"][1]["properties"]["fowt:config_hash"]
    assert events_props["fowt:stage_settings"]["top_k"] == study.events.top_k


def test_the_dashboard_finds_each_events_spectra_and_reruns(base):
    pytest.importorskip("panel")
    import fowt.dashboard.data as fd

    results = fd.Results(fd.read_catalog(base / "results"))
    table = results.events()
    assert table is not None and len(table) == len(events_table(base))
    study = ci_study()
    spectra = store.open_product(base / "results", "spectra")
    computed = set(spectra["event_id"].values.astype(str)) if spectra.sizes.get("event") else set()
    for i in range(len(table)):
        record = table.iloc[i].to_dict()
        ds, why = results.event_spectra(record)
        assert (ds is not None) == (record["event_id"] in computed), why
        if ds is not None:
            assert ds.attrs.get("band_hz") is not None and {"wind_amplitude", "wave_amplitude"} <= set(ds.data_vars)
        runs, why = results.event_reruns(record)
        assert (runs is not None) == (record["category"] in study.reruns.categories), why
        if runs is not None:
            assert set(runs["family"].values.astype(str)) == set(FAMILIES)
            assert fd.verdict_markdown(record, runs).startswith("**Verdict: ")
    heave_pitch = results.heave_pitch()
    assert heave_pitch.attrs["product"] == "heave_pitch"  # the catalog's product, not recomputed


# ----------------------------------------------------------------------------------------------
# What re-runs when
# ----------------------------------------------------------------------------------------------


def test_detection_threshold_reruns_detection_spectra_and_reruns_never_the_ensemble(work, tmp_path):
    results = work / "results"
    before = events_table(work)
    change = override(tmp_path, "threshold", {"analysis": {"events": {"criteria": {"surge_quantile": 0.995}}}})
    jobs = planned_jobs(work, extra_configs=(change,))
    assert jobs == Counter(events=1, event_figures=1, spectra=1, reruns=1, catalog=1, all=1)
    assert not SIMULATION_STAGES & set(jobs)
    study = ci_study()
    kept_reruns = [results / "events" / e / "verdict.json" for e in selected(before, study.reruns.categories)]
    kept = mtimes(kept_reruns + [results / "ensemble.zarr" / "zarr.json", results / "extremes.zarr" / "zarr.json"])
    run(work, extra_configs=(change,))
    after = events_table(work)
    assert json.loads((results / "events" / "criteria.json").read_text())["criteria"]["surge_quantile"] == 0.995
    # the wave-surge events changed; the long-correlated ones (re-run) did not, and kept their re-runs
    assert set(selected(after, study.reruns.categories)) == set(selected(before, study.reruns.categories))
    assert mtimes(kept_reruns + [results / "ensemble.zarr" / "zarr.json", results / "extremes.zarr" / "zarr.json"]) == kept
    spectra = store.open_product(results, "spectra")
    listed = set(spectra["event_id"].values.astype(str)) | set(json.loads(spectra.attrs["skipped"]))
    assert listed == set(selected(after, study.spectra.categories))
    assert sorted(p.stem for p in (results / "figures" / "events").glob("*.png")) == sorted(after["event_id"])
    assert planned_jobs(work, extra_configs=(change,)) == Counter()


@pytest.mark.parametrize(
    "change, expected, population",
    [
        ({"reruns": {"realizations": 4}}, "event_reruns", 0),
        ({"reruns": {"attribution": {"confidence": 0.9}}}, "event_reruns", 1),
        ({"reruns": {"population_trials": 3}}, "event_reruns", 1),
        ({"spectra": {"max_frequency_hz": 0.5}}, "event_spectra", 0),
    ],
    ids=["realizations", "attribution-rule", "population-trials", "spectra"],
)
def test_per_event_settings_rerun_only_the_per_event_stage(work, tmp_path, change, expected, population):
    table = events_table(work)
    study = ci_study()
    categories = study.reruns.categories if expected == "event_reruns" else study.spectra.categories
    gather = "reruns" if expected == "event_reruns" else "spectra"
    jobs = planned_jobs(work, extra_configs=(override(tmp_path, "change", {"analysis": change}),))
    assert jobs == Counter({expected: len(selected(table, categories)), gather: 1, "attribution": population,
                            "catalog": 1, "all": 1})


@pytest.mark.parametrize(
    "change, stage",
    [({"extremes": {"n_boot": 5}}, "reductions"), ({"heave_pitch": {"bins": 7}}, "reductions")],
    ids=["extremes", "heave_pitch"],
)
def test_extremes_and_heave_pitch_settings_rerun_only_the_reductions(work, tmp_path, change, stage):
    jobs = planned_jobs(work, extra_configs=(override(tmp_path, "change", {"analysis": change}),))
    # (the bands and extremes are written again, so the event figures and the tails figure drawing
    # them are made again)
    assert jobs == Counter({stage: 1, "event_figures": 1, "tails_figure": 1, "catalog": 1, "all": 1})


def test_no_selected_categories_gives_empty_stores(work, tmp_path):
    change = override(tmp_path, "none", {"analysis": {"spectra": {"categories": []}, "reruns": {"categories": []}}})
    assert planned_jobs(work, extra_configs=(change,)) == Counter(spectra=1, reruns=1, catalog=1, all=1)
    run(work, extra_configs=(change,))
    results = work / "results"
    assert store.open_product(results, "spectra").sizes.get("event", 0) == 0
    assert store.open_product(results, "reruns").sizes.get("run", 0) == 0
    assert list((results / "figures" / "spectra").glob("*.png")) == [] == list((results / "figures" / "reruns").glob("*.png"))
    summary = list(csv.DictReader((results / "reruns_summary.csv").open()))
    assert summary[0]["category"] == "all" and summary[0]["n_events"] == "0"


# ----------------------------------------------------------------------------------------------
# snakemake --report
# ----------------------------------------------------------------------------------------------


def test_report_is_one_html_file(work):
    from test_pipeline import snakemake

    result = snakemake(work, "--report", "results/report.html")
    report = work / "results" / "report.html"
    assert report.stat().st_size > 100_000, result.stderr[-2000:]
    text = report.read_text(errors="replace")
    assert "<html" in text[:2000].lower()
    table = events_table(work)
    for name in ("heave_pitch.png", "steady.png", "kd_sweep.png", "surge_max.png", "tails.png",
                 f"{table['event_id'][0]}.png"):
        assert name in text, name
    # every caption renders: docutils marks what it cannot parse "problematic" and says why in a
    # "System Message" (an undefined |substitution| in a caption did, unseen)
    for marker in ("problematic", "System Message", "Undefined substitution"):
        assert marker not in text and marker not in result.stderr, marker
