"""Several studies in one workflow (config `studies`): one results folder per study on the same
seeds, the manifest, the comparison, and what re-runs when a study is added or changed."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from fowt import store
from fowt.errors import FowtInputError
from tests.pipeline.test_pipeline import REPO, planned_jobs, run

TWO_STUDIES = {
    "studies": {
        "paper": {"description": "the authors' model"},
        "corrected": {"description": "every slip fixed", "preset": "corrected"},
    },
    "comparison": {"baseline": "paper", "n_boot": 20},
}


def override(folder, name, values):
    """A config file of ``values``, its studies in the order given."""
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(values, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def studies_run(tmp_path_factory):
    """The ci.yaml study as two studies, paper and corrected, run once."""
    workdir = tmp_path_factory.mktemp("studies") / "run"
    workdir.mkdir()
    config = override(workdir.parent, "two", TWO_STUDIES)
    run(workdir, extra_configs=(config,), timeout=1200)
    return workdir, config


def test_each_study_has_a_complete_results_folder_on_the_same_seeds(studies_run):
    workdir, _ = studies_run
    results = workdir / "results"
    manifest = json.loads((results / "studies.json").read_text())
    assert manifest["baseline"] == "paper"
    assert [s["name"] for s in manifest["studies"]] == ["paper", "corrected"]
    assert [s["preset"] for s in manifest["studies"]] == ["paper", "corrected"]
    hashes = {s["name"]: s["simulation_hash"] for s in manifest["studies"]}
    assert hashes["paper"] != hashes["corrected"]
    paper, corrected = (store.open_ensemble(results / name) for name in ("paper", "corrected"))
    assert (paper.attrs["physics_preset"], corrected.attrs["physics_preset"]) == ("paper", "corrected")
    for name in ("paper", "corrected"):
        assert (results / name / "blocks" / hashes[name]).is_dir(), name
    for seed in ("wind_seed", "wave_seed"):
        np.testing.assert_array_equal(paper[seed].values, corrected[seed].values)
    # the same wind drives both; the physics differ
    np.testing.assert_array_equal(paper.wind_speed.values[:, 0], corrected.wind_speed.values[:, 0])
    assert not np.array_equal(paper.surge.values, corrected.surge.values)
    for name in ("paper", "corrected"):
        assert (results / name / "catalog" / "catalog.json").is_file(), name
        assert (workdir / "logs" / "studies" / name).is_dir(), name
    assert not (results / "ensemble.zarr").exists()


def test_comparison_table_summary_and_figures(studies_run):
    workdir, _ = studies_run
    folder = workdir / "results" / "comparison"
    table = pd.read_csv(folder / "findings.csv")
    assert set(table["study"]) == {"corrected"}
    assert set(table["verdict"]) <= {"survives", "changes", "reverses"}
    assert {"bands", "extremes", "heave_pitch"} <= set(table["group"])
    assert table["sentence"].str.len().min() > 0
    summary = (folder / "summary.md").read_text()
    assert "## corrected" in summary and all(sentence in summary for sentence in table["sentence"])
    for figure in ("findings.png", "bands.png"):
        assert (folder / figure).stat().st_size > 10_000, figure
    headlines = (folder / "headlines.md").read_text()
    assert headlines.count("\n|") >= 3 and "corrected" in headlines
    from fowt.pipeline import products

    made = {p.name for p in products.of_scope(products.COMPARISON) if (workdir / "results" / p.path).exists()}
    assert made == {p.name for p in products.of_scope(products.COMPARISON)}
    catalog = json.loads((workdir / "results" / "catalog" / "catalog.json").read_text())
    children = [link["href"] for link in catalog["links"] if link["rel"] == "child"]
    assert sorted(children) == ["../corrected/catalog/catalog.json", "../paper/catalog/catalog.json"]
    assert any(link["rel"] == "item" for link in catalog["links"])


def test_adding_a_study_simulates_only_that_study(studies_run, tmp_path):
    workdir, _ = studies_run
    three = override(tmp_path, "three", {**TWO_STUDIES, "studies": {
        **TWO_STUDIES["studies"], "linear": {"physics_overrides": {"nearest_lookup": False}}}})
    jobs = planned_jobs(workdir, extra_configs=(three,))
    assert jobs["linear_simulate_block"] == 2
    assert not [rule for rule in jobs if rule.startswith(("paper_", "corrected_"))], jobs
    assert jobs["comparison"] == 1 and jobs["studies"] == 1


def test_changing_one_study_resimulates_only_it(studies_run, tmp_path):
    workdir, _ = studies_run
    changed = override(tmp_path, "changed", {**TWO_STUDIES, "studies": {
        **TWO_STUDIES["studies"], "corrected": {"preset": "corrected", "environment": {"mean_wind_mps": 18.0}}}})
    jobs = planned_jobs(workdir, extra_configs=(changed,))
    assert jobs["corrected_simulate_block"] == 2
    assert not [rule for rule in jobs if rule.startswith("paper_")], jobs


def test_changing_the_comparison_reruns_only_it(studies_run, tmp_path):
    workdir, _ = studies_run
    looser = override(tmp_path, "looser", {**TWO_STUDIES, "comparison": {**TWO_STUDIES["comparison"], "tolerance": 0.5}})
    assert planned_jobs(workdir, extra_configs=(looser,)) == {"comparison": 1, "studies_catalog": 1, "all": 1}


@pytest.mark.parametrize(("studies", "message"), [
    ({"Paper": {}}, "config: studies.Paper: 'Paper' is not allowed; use a name of 1-40 lower-case letters"),
    ({"comparison": {}}, "config: studies.comparison: 'comparison' is not allowed"),
    ({"a": {"n_trials": 5}}, "config: unknown key 'n_trials' in studies.a; allowed: description, environment"),
    ({"a": {"physics_overrides": {"nearest_lookup": "x"}}}, "config: studies.a: physics_overrides.nearest_lookup"),
    ({"a": {"environment": {"mean_wind_mps": 1e6}}}, "config: studies.a: environment.mean_wind_mps: 1000000.0 is not allowed"),
])
def test_bad_studies_are_one_line_naming_the_study(studies, message):
    from fowt.pipeline import config as cfg

    merged = cfg.merge_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()), {"studies": studies})
    with pytest.raises(FowtInputError) as error:
        cfg.study_configs(merged)
    assert str(error.value).startswith(message) and "\n" not in str(error.value)


def test_a_baseline_that_is_not_a_study_is_refused():
    from fowt.pipeline import config as cfg

    merged = cfg.merge_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                              {"studies": {"a": {}}, "comparison": {"baseline": "b"}})
    with pytest.raises(FowtInputError, match=r"^config: comparison.baseline: 'b' is not allowed; use one of the studies \(a\)$"):
        cfg.study_configs(merged)


def test_shipped_multi_study_configs_validate():
    from fowt.pipeline import config as cfg

    default = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    for name, expected in (("compare.yaml", {"paper", "corrected"}), ("switches.yaml", None), ("dlc.yaml", None)):
        merged = cfg.merge_config(default, yaml.safe_load((REPO / "config" / name).read_text()))
        _, studies = cfg.study_configs(merged, base_dir=REPO)
        if expected:
            assert set(studies) == expected
        assert len({study.simulation_hash for study in studies.values()}) == len(studies), name
        assert len({study.seed_root for study in studies.values()}) == 1


def test_a_design_load_grid_is_one_study_per_point():
    from fowt.pipeline import config as cfg

    merged = cfg.merge_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()), {
        "studies": {"reference": {}},
        "grid": {"mean_wind_mps": [12, 24.5], "turbulence_class": ["A", "B"],
                 "sea_states": {"calm": {"significant_wave_height_m": 2.0, "peak_period_s": 8.0}, "wind": {}}}})
    _, studies = cfg.study_configs(merged)
    assert list(studies) == ["reference"] + [f"u{u}_{c}_{s}" for u in ("12", "24p5") for c in "ab" for s in ("calm", "wind")]
    point = studies["u24p5_b_calm"].environment
    assert (point.mean_wind_mps, point.turbulence_class, point.significant_wave_height_m, point.peak_period_s) == (
        24.5, "B", 2.0, 8.0)
    assert studies["u12_a_wind"].environment.significant_wave_height_m is None
    assert len({study.simulation_hash for study in studies.values()}) == len(studies)


def test_a_grid_point_named_like_a_study_is_refused():
    from fowt.pipeline import config as cfg

    merged = cfg.merge_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()), {
        "studies": {"u12_b_wind": {}}, "grid": {"mean_wind_mps": [12]}})
    with pytest.raises(FowtInputError, match="the grid point 'u12_b_wind' has the name of a study"):
        cfg.study_configs(merged)


def test_a_small_grid_runs_and_its_summary_has_a_row_per_point(tmp_path):
    workdir = tmp_path / "run"
    workdir.mkdir()
    grid = override(tmp_path, "grid", {"grid": {"mean_wind_mps": [18, 24], "sea_states": {
        "calm": {"significant_wave_height_m": 2.0, "peak_period_s": 8.0}}},
        "comparison": {"findings": ["extremes", "loads"], "study_products": False, "n_boot": 20}})
    run(workdir, extra_configs=(grid,), timeout=1200)
    results = workdir / "results"
    winds = {}
    for point in ("u18_b_calm", "u24_b_calm"):
        ensemble = store.open_ensemble(results / point)
        assert ensemble.attrs["significant_wave_height_m"] == 2.0, point
        winds[point] = float(ensemble.wind_speed.mean())
        assert (results / point / "extremes.zarr").is_dir() and (results / point / "loads.zarr").is_dir(), point
        assert not (results / point / "events.csv").exists(), point
    assert 16 < winds["u18_b_calm"] < 20 < winds["u24_b_calm"]
    rows = [line for line in (results / "comparison" / "headlines.md").read_text().splitlines() if line.startswith("| `")]
    assert [row.split("`")[1] for row in rows] == ["u18_b_calm", "u24_b_calm"]
    assert all(row.endswith(" N |") for row in rows), rows  # each point's tendon DEL


def test_a_grid_plans_each_point_and_the_summary(tmp_path):
    grid = override(tmp_path, "grid", {"grid": {"mean_wind_mps": [12, 24], "sea_states": {
        "calm": {"significant_wave_height_m": 2.0, "peak_period_s": 8.0}}},
        "comparison": {"findings": ["extremes", "loads"], "study_products": False}})
    jobs = planned_jobs(tmp_path, extra_configs=(grid,))
    for point in ("u12_b_calm", "u24_b_calm"):
        assert jobs[f"{point}_simulate_block"] == 2 and jobs[f"{point}_reductions"] == 1 and jobs[f"{point}_loads"] == 1
        assert f"{point}_events" not in jobs and f"{point}_catalog" not in jobs
    assert jobs["comparison"] == 1 and jobs["studies_catalog"] == 1
