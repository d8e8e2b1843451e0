"""Multi-study results folders in the dashboard: the manifest, the study selector, the comparison.

Two small results folders of the same seeds, written with the pipeline's writers by
test_dashboard.make_results: ``paper`` (6 trials, the paper preset) and ``corrected`` (4 trials,
the corrected preset), beside a ``studies.json`` and a ``comparison/`` folder.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from urllib.parse import parse_qs

import numpy as np
import pytest

pn = pytest.importorskip("panel")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_dashboard import EVENT_ROWS, N_TRIALS, make_results

from fowt import store
from fowt.dashboard.catalog import DashboardError
from fowt.dashboard.data import open_results
from fowt.dashboard.studies import MANIFEST_NAME, read_studies
from fowt.dashboard.state import read_query
from fowt.dashboard.views import Dashboard, StudiesPage, build_app

CORRECTED_TRIALS = 4
DESCRIPTIONS = {"paper": "the authors' model, quirk for quirk", "corrected": "every quirk fixed"}


def manifest(**changes) -> dict:
    """The manifest of the fixture's two studies, with ``changes`` to its top level."""
    doc = {
        "baseline": "paper",
        "studies": [{"name": name, "path": name, "description": text, "preset": name, "simulation_hash": f"hash-{name}"}
                    for name, text in DESCRIPTIONS.items()],
    }
    return {**doc, **changes}


def make_studies(root: Path) -> Path:
    """The two studies' results folders under ``root``, their manifest and a comparison folder."""
    make_results(root / "paper")
    make_results(root / "corrected", n_trials=CORRECTED_TRIALS, block=2, preset_name="corrected")
    (root / "comparison").mkdir()
    (root / "comparison" / "table.csv").write_text("channel,statistic\n")
    (root / MANIFEST_NAME).write_text(json.dumps(manifest()))
    return root


@pytest.fixture(scope="session")
def studies_dir(tmp_path_factory) -> Path:
    return make_studies(tmp_path_factory.mktemp("studies") / "results")


@pytest.fixture()
def manifest_dir(studies_dir, tmp_path) -> Path:
    """A copy of the fixture's studies, for manifests to be broken in."""
    root = tmp_path / "results"
    for name in DESCRIPTIONS:
        shutil.copytree(studies_dir / name, root / name, symlinks=True)
    (root / MANIFEST_NAME).write_text(json.dumps(manifest()))
    return root


def stored(root: Path, name: str, trial: int) -> np.ndarray:
    return store.open_ensemble(root)[name].sel(trial=trial).values


# ----------------------------------------------------------------------------------------------
# The manifest
# ----------------------------------------------------------------------------------------------


def test_the_manifest_lists_the_studies_and_the_baseline(studies_dir):
    studies = read_studies(studies_dir)
    assert studies.is_multi and studies.manifest == studies_dir.resolve() / MANIFEST_NAME
    assert studies.names == ["paper", "corrected"] and studies.baseline == "paper"
    corrected = studies.study("corrected")
    assert corrected.path == (studies_dir / "corrected").resolve()
    assert corrected.description == DESCRIPTIONS["corrected"] and corrected.simulation_hash == "hash-corrected"
    assert studies.comparison_files() == ["table.csv"]
    with pytest.raises(DashboardError, match="no study 'other'.*paper, corrected"):
        studies.study("other")


def test_a_folder_without_manifest_is_one_unnamed_study(studies_dir):
    studies = read_studies(studies_dir / "paper")
    assert not studies.is_multi and studies.names == [""] and studies.baseline == ""
    assert studies.studies[0].path == (studies_dir / "paper").resolve()
    assert studies.comparison_files() == []


def test_the_baseline_defaults_to_the_first_study(manifest_dir):
    doc = manifest()
    del doc["baseline"]
    (manifest_dir / MANIFEST_NAME).write_text(json.dumps(doc))
    assert read_studies(manifest_dir).baseline == "paper"


def _study(name: str, path: str) -> dict:
    return {"name": name, "path": path}


BAD_MANIFESTS = {
    "not JSON": ("{not json", "is not valid JSON"),
    "not an object": ("[1, 2]", "must hold a JSON object"),
    "no studies": (json.dumps({"studies": []}), "'studies' must be a non-empty list"),
    "a study not an object": (json.dumps({"studies": ["paper"]}), "each study must be an object"),
    "path traversal": (json.dumps({"studies": [_study("x", "../x")]}), "path '../x' is outside the results folder"),
    "nested traversal": (json.dumps({"studies": [_study("x", "paper/../../x")]}), "is outside the results folder"),
    "absolute path": (json.dumps({"studies": [_study("x", "/etc")]}), "path '/etc' is absolute"),
    "no path": (json.dumps({"studies": [{"name": "x"}]}), "study 'x' needs a 'path'"),
    "missing folder": (json.dumps({"studies": [_study("gone", "gone")]}), "study 'gone' has no folder at"),
    "bad name": (json.dumps({"studies": [_study("a b", "paper")]}), "study name 'a b' is not allowed"),
    "duplicate names": (json.dumps({"studies": [_study("p", "paper"), _study("p", "corrected")]}), "'p' is used twice"),
    "unknown baseline": (json.dumps({"baseline": "nope", "studies": [_study("paper", "paper")]}),
                         "baseline 'nope' is not a study; choose one of paper"),
}


@pytest.mark.parametrize("case", list(BAD_MANIFESTS))
def test_a_bad_manifest_is_one_clear_message(manifest_dir, case):
    text, expected = BAD_MANIFESTS[case]
    (manifest_dir / MANIFEST_NAME).write_text(text)
    with pytest.raises(DashboardError) as info:
        read_studies(manifest_dir)
    message = str(info.value)
    assert expected in message and MANIFEST_NAME in message
    assert "\n" not in message
    page = build_app(manifest_dir)  # on the page: the message, never a traceback
    assert page.name == "error-page" and expected in page.objects[1].object


def test_a_study_folder_linked_from_outside_is_refused(manifest_dir, tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (manifest_dir / "escape").symlink_to(outside, target_is_directory=True)
    (manifest_dir / MANIFEST_NAME).write_text(json.dumps({"studies": [_study("escape", "escape")]}))
    with pytest.raises(DashboardError, match="outside the results folder"):
        read_studies(manifest_dir)


# ----------------------------------------------------------------------------------------------
# The study selector
# ----------------------------------------------------------------------------------------------


def test_the_page_opens_on_the_baseline(studies_dir):
    page = StudiesPage(read_studies(studies_dir))
    assert page.study == "paper" and page.study_select.value == "paper" and page.compare_select.value == ""
    assert page.dashboard.results is open_results(studies_dir / "paper")
    assert "**paper** (baseline): the authors' model" in page.description.object
    assert "`table.csv`" in page.description.object
    assert not page.message.visible


def test_selecting_a_study_switches_every_view(studies_dir):
    page = StudiesPage(read_studies(studies_dir), trial=2)
    paper_surge = page.dashboard.trajectories.sources["surge"].data["value"].copy()
    page.dashboard.tabs.active = 2  # the distributions tab, kept across the switch
    page.study_select.value = "corrected"  # as the browser does
    app = page.dashboard
    corrected = open_results(studies_dir / "corrected")
    assert page.study == "corrected" and app.results is corrected
    assert app.state.trial == 2 and app.tabs.active == 2
    for name, source in app.trajectories.sources.items():
        np.testing.assert_array_equal(source.data["value"], stored(studies_dir / "corrected", name, 2))
    assert not np.allclose(app.trajectories.sources["surge"].data["value"], paper_surge)  # another model
    # the bands, events, distributions and products are the corrected study's
    bands = app.trajectories.sources["surge"].data["p12_5"]
    np.testing.assert_allclose(bands, corrected.bands()["surge"]["p12_5"])
    assert not np.allclose(bands, open_results(studies_dir / "paper").bands()["surge"]["p12_5"])
    assert app.distributions.built and app.distributions.results is corrected
    app.tabs.active = 1
    in_corrected = [row for row in EVENT_ROWS if row[0] < CORRECTED_TRIALS]
    assert len(app.events.table) == len(in_corrected) < len(EVENT_ROWS)
    assert str((studies_dir / "corrected").resolve()) in app.layout.objects[0].object
    assert "**corrected**: every quirk fixed" in page.description.object


def test_switching_study_reopens_no_store(studies_dir, monkeypatch):
    page = StudiesPage(read_studies(studies_dir), compare="corrected")
    opened = []
    for name in ("open_ensemble", "open_store"):
        real = getattr(store, name)
        monkeypatch.setattr(store, name, lambda *a, _real=real, **k: opened.append(a) or _real(*a, **k))
    for study, compare in (("paper", ""), ("corrected", ""), ("paper", ""), ("paper", "corrected")):
        page.compare_select.value, page.study_select.value = compare, study
        page.dashboard.state.set_trial(1)
        assert (page.study, page.compare) == (study, compare) and page.dashboard.trajectories.sources["surge"].tags == [1]
    page.study_select.value = "corrected"  # the compared study: the two swap
    assert (page.study, page.compare) == ("corrected", "paper")
    assert opened == []


def test_a_trial_not_in_the_chosen_study_is_a_message(studies_dir):
    page = StudiesPage(read_studies(studies_dir), trial=N_TRIALS - 1)
    page.study_select.value = "corrected"
    app = page.dashboard
    assert app.state.trial == 0
    assert app.message.visible and f"Trial {N_TRIALS - 1} is not in the ensemble" in app.message.object


def test_an_unknown_study_in_the_url_is_a_message(studies_dir):
    page = StudiesPage(read_studies(studies_dir), study="nope", compare="../x")
    assert page.study == "paper" and page.compare == ""
    assert page.message.visible
    assert "There is no study 'nope'" in page.message.object and "Showing the baseline, paper" in page.message.object
    assert "There is no study '../x'" in page.message.object and "Comparing with none" in page.message.object


def test_a_study_that_cannot_be_opened_leaves_the_page_as_it_was(manifest_dir):
    shutil.rmtree(manifest_dir / "corrected" / "catalog")
    page = StudiesPage(read_studies(manifest_dir))
    shown = page.dashboard
    page.study_select.value = "corrected"
    assert page.dashboard is shown and page.study == "paper" and page.study_select.value == "paper"
    assert page.message.visible and "Study 'corrected' cannot be shown" in page.message.object
    assert "No catalog" in page.message.object
    page.compare_select.value = "corrected"
    assert page.compare == "" and page.compare_select.value == "" and page.dashboard is shown
    # asked for by the URL: the study alone, saying why
    page = StudiesPage(read_studies(manifest_dir), compare="corrected")
    assert page.study == "paper" and page.compare == "" and page.dashboard is not None
    assert "Study 'corrected' cannot be shown" in page.message.object
    # a broken baseline: its error page below the selectors, which still switch
    page = StudiesPage(read_studies(manifest_dir), study="corrected")
    assert page.dashboard is None and page.body.objects[0].name == "error-page"
    page.study_select.value = "paper"
    assert page.dashboard is not None and page.body.objects[0] is page.dashboard.layout


def test_comparing_a_study_with_itself_is_a_message(studies_dir):
    page = StudiesPage(read_studies(studies_dir))
    page.compare_select.value = "paper"
    assert page.compare == "" and page.compare_select.value == ""
    assert "compare it with another study" in page.message.object
    page = StudiesPage(read_studies(studies_dir), study="corrected", compare="corrected")
    assert (page.study, page.compare) == ("corrected", "") and page.dashboard is not None
    assert "compare it with another study" in page.message.object


# ----------------------------------------------------------------------------------------------
# Compare with
# ----------------------------------------------------------------------------------------------


def test_compare_draws_the_trial_in_both_studies_against_their_own_bands(studies_dir):
    page = StudiesPage(read_studies(studies_dir), trial=3)
    page.compare_select.value = "corrected"
    view = page.dashboard.trajectories
    paper, corrected = open_results(studies_dir / "paper"), open_results(studies_dir / "corrected")
    assert view.comparison.other == "corrected" and view.comparison.results is corrected
    assert set(view.compare_sources) == set(view.sources)
    for name in view.sources:
        left, right = view.sources[name], view.compare_sources[name]
        assert left.tags == right.tags == [3]
        np.testing.assert_array_equal(left.data["value"], stored(studies_dir / "paper", name, 3))
        np.testing.assert_array_equal(right.data["value"], stored(studies_dir / "corrected", name, 3))
        for key in ("p12_5", "p50", "max"):
            np.testing.assert_allclose(left.data[key], paper.bands()[name][key])
            np.testing.assert_allclose(right.data[key], corrected.bands()[name][key])
    assert not np.allclose(view.sources["pitch"].data["value"], view.compare_sources["pitch"].data["value"])
    # each row: the channel in both studies, on one time axis and one value axis
    rows = view.pane.object.children
    figures = {}
    for fig, row, col in rows:
        figures.setdefault(row, {})[col] = fig
    assert len(figures) == len(page.dashboard.state.channels)
    for pair in figures.values():
        left, right = pair[0], pair[1]
        assert right.name == left.name.replace("figure-", "compare-figure-", 1)
        assert left.x_range is right.x_range is view.x_range and left.y_range is right.y_range
        assert left.title.text.endswith("· paper") and right.title.text.endswith("· corrected")
    # the legend names both studies; the caption says the trials are paired
    legend = next(obj for obj in page.dashboard.layout.select(pn.pane.HTML) if obj.name == "legend").object
    assert "trial in paper" in legend and "trial in corrected" in legend
    seeds = paper.trial_seeds(3)
    assert seeds == corrected.trial_seeds(3)
    caption = view.caption.object
    assert view.caption.visible and "Trials are paired: trial 3 draws the same wind and wave seeds" in caption
    assert f"wind seed {seeds['wind_seed']}" in caption
    # the corrected preset's wave band turns the same wave seed into another sea: said, not hidden
    np.testing.assert_array_equal(view.sources["wind_speed"].data["value"], view.compare_sources["wind_speed"].data["value"])
    assert not np.allclose(view.sources["wave_elevation"].data["value"], view.compare_sources["wave_elevation"].data["value"])
    assert "Its wave elevation differs" in caption and "models alone" not in caption
    # a trial switch redraws both columns
    page.dashboard.trial_input.value = 1
    np.testing.assert_array_equal(view.compare_sources["surge"].data["value"], stored(studies_dir / "corrected", "surge", 1))
    assert "trial 1 draws the same wind and wave seeds" in view.caption.object


def test_studies_with_the_same_inputs_differ_by_the_models_alone(manifest_dir):
    doc = manifest()
    doc["studies"].append({"name": "again", "path": "paper"})  # the same trajectories under another name
    (manifest_dir / MANIFEST_NAME).write_text(json.dumps(doc))
    page = StudiesPage(read_studies(manifest_dir), compare="again", trial=2)
    caption = page.dashboard.trajectories.caption.object
    assert "Its wind speed and wave elevation are the same in both, so the columns differ by the models alone" in caption


def test_compare_with_a_trial_beyond_the_other_ensemble(studies_dir):
    page = StudiesPage(read_studies(studies_dir), compare="corrected", trial=N_TRIALS - 1)
    view = page.dashboard.trajectories
    assert page.dashboard.state.trial == N_TRIALS - 1
    np.testing.assert_array_equal(view.sources["surge"].data["value"], stored(studies_dir / "paper", "surge", N_TRIALS - 1))
    right = view.compare_sources["surge"]
    assert right.tags == [-1] and np.isnan(right.data["value"]).all()
    assert np.isfinite(right.data["p50"]).all()  # the bands stay
    assert f"Trial {N_TRIALS - 1} is not in **corrected**'s ensemble (trials 0–{CORRECTED_TRIALS - 1})" in view.caption.object
    page.dashboard.state.step_trial(-N_TRIALS)
    assert right.tags == [0] and "Trials are paired" in view.caption.object


def test_seeds_that_differ_are_said(studies_dir, monkeypatch):
    page = StudiesPage(read_studies(studies_dir), compare="corrected", trial=1)
    corrected = page.dashboard.trajectories.comparison.results
    monkeypatch.setitem(corrected.seeds, "wave_seed", corrected.seeds["wave_seed"] + 1)
    page.dashboard.state.set_trial(2)
    assert "**The studies are not paired at trial 2:**" in page.dashboard.trajectories.caption.object


# ----------------------------------------------------------------------------------------------
# The URL and the single-study folder
# ----------------------------------------------------------------------------------------------


def test_the_study_round_trips_through_the_url(studies_dir):
    from bokeh.document import Document
    from panel.io.state import set_curdoc

    args = {key: [v.encode() for v in values] for key, values in parse_qs("study=corrected&trial=3&compare=paper").items()}
    query = read_query(args)
    assert (query.study, query.compare, query.trial, query.notes) == ("corrected", "paper", 3, ())
    assert read_query({"study": [b"  "]}).study is None and read_query({}).study is None
    with set_curdoc(Document()):
        page = StudiesPage(read_studies(studies_dir), study=query.study, compare=query.compare, trial=query.trial)
        assert page.study == "corrected" and page.compare == "paper" and page.dashboard.state.trial == 3
        assert parse_qs(pn.state.location.search.lstrip("?")) == {"study": ["corrected"], "compare": ["paper"], "trial": ["3"]}
        page.compare_select.value = ""
        page.study_select.value = "paper"
        page.dashboard.trial_input.value = 5
        assert parse_qs(pn.state.location.search.lstrip("?")) == {"study": ["paper"], "trial": ["5"]}
    assert page.query() == {"study": "paper", "compare": None, "trial": 5}
    again = StudiesPage(read_studies(studies_dir), **{k: v for k, v in page.query().items() if v is not None})
    assert again.query() == page.query()


def test_a_single_study_folder_behaves_as_before(studies_dir):
    folder = studies_dir / "paper"
    page = build_app(folder, trial=2)
    assert page.name == "dashboard"  # the Dashboard itself: no selectors
    assert not [w for w in page.select(pn.widgets.Select) if w.name in ("Study", "Compare with")]
    app = Dashboard(open_results(folder), trial=2)
    assert app.trajectories.comparison is None and not app.trajectories.caption.visible
    assert not app.trajectories.compare_sources
    np.testing.assert_array_equal(app.trajectories.sources["surge"].data["value"], stored(folder, "surge", 2))
    assert [row[0].name for row in app.trajectories.pane.object.children][:2] == ["figure-wind_speed", "figure-wave_elevation"]
    alert = next(obj for obj in build_app(folder, study="corrected").select(pn.pane.Alert) if obj.name == "message")
    assert alert.visible and "holds one study (no studies.json)" in alert.object
