"""The dashboard's Tails tab: the CCDF and diagnostics of a results folder's tails, any stored
conditional sample simulated to its stored score."""

from __future__ import annotations

import shutil

import pytest

from fowt.cli import main
from fowt.dashboard.data import open_results
from fowt.dashboard.tails import TailsView, diagnostics_frame
from tests.dashboard.test_dashboard import DURATION_S, SPIN_UP_S, build_catalog, make_results


@pytest.fixture(scope="module")
def tails_results(tmp_path_factory):
    results = make_results(tmp_path_factory.mktemp("tails-dashboard") / "results")
    out = results.parent / "tails-run"
    assert main(["tails", "--score", "max_surge", "--target", "1e-2", "--p0", "0.25", "--n-per-level", "16",
                 "--runs", "2", "--duration", f"{DURATION_S:g}", "--spin-up", f"{SPIN_UP_S:g}", "--quiet",
                 "--out", str(out)]) == 0
    shutil.copytree(out / "tails.zarr", results / "tails.zarr")
    build_catalog(results)
    return results


def test_the_tab_shows_the_ccdf_and_every_level(tails_results):
    view = TailsView(open_results(tails_results))
    view.build()
    assert not view.note.visible
    assert view.score_select.options == ["max_surge"]
    assert "per-trial maximum of surge" in view.caption.object and "exceeded with probability" in view.caption.object
    assert view.ccdf_pane.object is not None and view.ccdf_pane.object.y_scale.__class__.__name__ == "LogScale"
    assert list(view.table.value["step"]) == [0, 1, 2, 3]
    assert len(view.level_select.options) == 4


def test_a_chosen_sample_is_simulated_to_its_stored_score(tails_results):
    view = TailsView(open_results(tails_results))
    view.build()
    view.level_select.value = 2
    view.sample_input.value = 1
    view.show_sample()
    assert view.sample_pane.visible and view.sample_pane.object is not None, view.sample_note.object
    assert view.sample_note.object.endswith("m, exactly as stored."), view.sample_note.object


def test_without_tails_the_tab_says_how_to_make_them(tmp_path):
    results = make_results(tmp_path / "results")
    view = TailsView(open_results(results))
    view.build()
    assert view.note.visible and "analysis.tails.enabled: true" in view.note.object


def test_diagnostics_flag_reliability(tails_results):
    from fowt import store
    from fowt.analysis.tail_dataset import score_view

    frame = diagnostics_frame(score_view(store.open_store(tails_results / "tails.zarr"), "max_surge"))
    assert frame["reliable"].dtype == bool and {"acceptance", "distinct", "note"} <= set(frame.columns)
