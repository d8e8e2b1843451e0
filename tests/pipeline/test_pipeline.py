"""The Snakemake pipeline end to end on config/ci.yaml, and what re-runs when something changes.

One tiny study (4 trials in blocks of 2, 60 s each) runs once per session in a scratch working
directory (:func:`base_run`, shared with tests/test_pipeline_events.py, which tests the
rare-event stages); each scenario works on a copy of it (mtimes and Snakemake's metadata
included):

- end to end: every product, the catalog, logs and benchmarks, Zarr layout and attributes;
- (a) an analysis parameter re-runs only that analysis (and the catalog);
- (b) more trials simulate only the new blocks, and the first trials stay bitwise identical,
  including the short last block being replaced by a full one;
- (c) a physics / environment / run / seed change re-simulates; Snakemake's own params/code/
  input/mtime triggers never re-simulate an unchanged simulation;
- (d) a run killed mid-simulation keeps every finished block and never reads an unfinished one;
- bad config stops before any job, with one line, and leaves results/ untouched;
- the results folder served over HTTP on 127.0.0.1 opens through fsspec.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import hashlib
import http.server
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from fowt import store
from fowt.model.rotor_sources import BUNDLED_TABLES

REPO = Path(__file__).resolve().parents[2]
BARE_PATH = "/usr/bin:/bin"
CI_CONFIG = REPO / "config" / "ci.yaml"
VARIABLES = (
    "wind_speed", "wave_elevation", "surge", "surge_velocity", "heave", "heave_velocity",
    "pitch", "pitch_rate", "pitch_acceleration", "rotor_speed", "blade_pitch", "tendon_tension",
)
ALL_RULES = {
    "rotor_table", "seeds", "simulation_spec", "simulate_block", "ensemble",
    "reductions", "steady", "kd_sweep", "catalog", "loads", "events", "event_figures", "event_spectra", "spectra", "event_reruns", "reruns",
    "attribution",
}
#: The jobs reading the ensemble, before the events checkpoint has run (the per-event jobs are
#: planned only once the events table exists).
ENSEMBLE_ANALYSES = Counter(
    reductions=1, loads=1, events=1, event_figures=1, spectra=1, reruns=1, attribution=1, tails_figure=1,
)
#: The tails simulate their own trials from the physics, environment and time grid (not the seeds).
TAILS = Counter(tails_settings=1, tails=1)


# ----------------------------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------------------------


def ci_study(*changes: dict):
    """The validated ci.yaml study (config.yaml with ci.yaml and ``changes`` merged on top)."""
    from fowt.pipeline import config as cfg

    merged = cfg.merge_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()), yaml.safe_load(CI_CONFIG.read_text()))
    for change in changes:
        merged = cfg.merge_config(merged, change)
    schema = yaml.safe_load((REPO / "src" / "fowt" / "data" / "config.schema.yaml").read_text())
    return cfg.validate_config(merged, schema, base_dir=REPO)


def _env() -> dict[str, str]:
    """The environment of a bare shell: only the system's PATH, no venv on it, so a rule that
    needed the caller's PATH to find ``fowt`` fails here as it would for a user."""
    env = {key: value for key, value in os.environ.items() if key not in ("VIRTUAL_ENV", "PYTHONPATH")}
    env["PATH"] = BARE_PATH
    env.setdefault("NUMBA_NUM_THREADS", "2")
    return env


def snakemake_cmd(workdir: Path, *args: str, extra_configs: tuple[Path, ...] = ()) -> list[str]:
    return [
        sys.executable, "-m", "snakemake",
        "--snakefile", str(REPO / "Snakefile"),
        "--directory", str(workdir),
        "--configfile", str(CI_CONFIG), *map(str, extra_configs),
        *args,
    ]


def snakemake(workdir: Path, *args: str, extra_configs: tuple[Path, ...] = (), check: bool = True, timeout: float = 600):
    result = subprocess.run(
        snakemake_cmd(workdir, *args, extra_configs=extra_configs),
        capture_output=True, text=True, env=_env(), timeout=timeout, check=False,
    )
    if check and result.returncode != 0:
        logs = "\n".join(f"--- {p}\n{p.read_text()[-3000:]}" for p in sorted((workdir / "logs").rglob("*.log")))
        pytest.fail(f"snakemake {' '.join(args)} failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}\n{logs}")
    return result


def run(workdir: Path, *args: str, **kwargs):
    return snakemake(workdir, "--cores", "2", *args, **kwargs)


def planned_jobs(workdir: Path, *args: str, extra_configs: tuple[Path, ...] = ()) -> Counter:
    """Rule name -> job count of ``snakemake -n`` (empty when nothing is to be done)."""
    result = snakemake(workdir, "--dry-run", "--cores", "2", *args, extra_configs=extra_configs)
    text = result.stdout + result.stderr
    if "Nothing to be done" in text:
        return Counter()
    jobs: Counter = Counter()
    table = text.split("Job stats:", 1)[1]
    for line in table.splitlines()[3:]:
        match = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not match:
            break
        if match.group(1) != "total":
            jobs[match.group(1)] = int(match.group(2))
    return jobs


def override(tmp_path: Path, name: str, values: dict) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(values))
    return path


def tree_digest(path: Path) -> str:
    """SHA-256 over a file or folder: relative names and bytes (Snakemake's timestamp file excluded)."""
    digest = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for file in files:
        if file.name == ".snakemake_timestamp":
            continue
        digest.update(str(file.relative_to(path.parent)).encode())
        digest.update(file.read_bytes())
    return digest.hexdigest()


def snapshot(path: Path) -> dict[str, tuple[int, int]]:
    """Every file and folder under ``path`` with its size and mtime (ns)."""
    if not path.exists():
        return {}
    return {str(p.relative_to(path)): (p.stat().st_size, p.stat().st_mtime_ns) for p in [path, *path.rglob("*")]}


def blocks(workdir: Path) -> list[Path]:
    return sorted((workdir / "results" / "blocks").glob("*/trials-*.zarr"))


def block_digests(workdir: Path) -> dict[str, str]:
    return {str(p.relative_to(workdir)): tree_digest(p) for p in blocks(workdir)}


def ensemble_arrays(workdir: Path) -> dict[str, np.ndarray]:
    ens = store.open_ensemble(workdir / "results")
    return {name: ens[name].values for name in VARIABLES} | {"trial": ens.trial.values}


def copy_workdir(source: Path, target: Path) -> Path:
    shutil.copytree(source, target, symlinks=True, copy_function=shutil.copy2)
    return target


# ----------------------------------------------------------------------------------------------
# The base run (once per session)
# ----------------------------------------------------------------------------------------------


_BASE_RUN: dict[str, Path] = {}


def base_run(tmp_path_factory) -> Path:
    """The ci.yaml study, run once per session (the same folder for every test module using it)."""
    if "workdir" not in _BASE_RUN:
        workdir = tmp_path_factory.mktemp("pipeline") / "base"
        workdir.mkdir()
        started = time.perf_counter()
        run(workdir)
        (workdir / "elapsed.txt").write_text(f"{time.perf_counter() - started:.1f}\n")
        _BASE_RUN["workdir"] = workdir
    return _BASE_RUN["workdir"]


@pytest.fixture(scope="session")
def base(tmp_path_factory) -> Path:
    return base_run(tmp_path_factory)


@pytest.fixture
def work(base, tmp_path) -> Path:
    """A private copy of the base run."""
    return copy_workdir(base, tmp_path / "work")


# ----------------------------------------------------------------------------------------------
# Layout
# ----------------------------------------------------------------------------------------------


def test_every_rule_has_log_benchmark_and_calls_fowt():
    text = "\n".join(p.read_text() for p in sorted((REPO / "workflow" / "rules").glob("*.smk")))
    bodies = re.split(r"^(?:rule|checkpoint) (\w+):\n", text, flags=re.MULTILINE)[1:]
    rules = dict(zip(bodies[::2], bodies[1::2]))
    assert set(rules) == ALL_RULES | {"studies", "comparison", "studies_catalog"}
    for name, body in rules.items():
        assert "    log:" in body and "    benchmark:" in body, name
        shell = body.split("    shell:", 1)[1]
        assert shell.strip().startswith('"fowt '), name
    snakefile = (REPO / "Snakefile").read_text()
    study = (REPO / "workflow" / "study.smk").read_text()
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        if smk.name == "comparison.smk":  # beside the studies, not in each
            assert f'include: "workflow/rules/{smk.name}"' in snakefile
        else:
            assert f'include: "rules/{smk.name}"' in study, smk.name
    assert re.findall(r"^rule (\w+):", snakefile, flags=re.MULTILINE) == ["all", "ensembles"]


# ----------------------------------------------------------------------------------------------
# End to end
# ----------------------------------------------------------------------------------------------


def test_end_to_end(base):
    results = base / "results"
    study = yaml.safe_load(CI_CONFIG.read_text())
    n_trials, block_size = study["n_trials"], study["block_size"]
    for name in ("ensemble", "bands", "distributions", "steady", "kd_sweep"):
        assert (results / f"{name}.zarr" / "zarr.json").is_file(), name
        assert "consolidated_metadata" in json.loads((results / f"{name}.zarr" / "zarr.json").read_text())
    for name in ("bands", "distributions", "steady", "kd_sweep"):
        assert (results / "figures" / f"{name}.png").stat().st_size > 0
    assert (results / "seeds.csv").read_text().splitlines()[0] == "trial,wind_seed,wave_seed"

    ens = store.open_ensemble(results)
    plain = xr.open_zarr(results / "ensemble.zarr")
    assert ens.sizes == plain.sizes == {"trial": n_trials, "time": 101}
    np.testing.assert_array_equal(ens.trial.values, np.arange(n_trials))
    for name in VARIABLES:
        var = ens[name]
        assert var.dtype == np.float32
        assert var.attrs["units"] and var.attrs["long_name"], name
        assert var.encoding["chunks"] == (block_size, 101)
        assert np.isfinite(var.values).all(), name
    for name, var in ens.variables.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    for key in ("fowt_version", "config_hash", "seed_root", "physics_preset", "rotor_table", "rotor_table_sha256"):
        assert ens.attrs.get(key) not in (None, ""), key
    assert ens.attrs["seed_root"] == 2024 and ens.attrs["physics_preset"] == "paper"
    seeds = np.loadtxt(results / "seeds.csv", delimiter=",", skiprows=1, dtype=np.uint64)
    np.testing.assert_array_equal(ens.wind_seed.values, seeds[:, 1])
    np.testing.assert_array_equal(ens.wave_seed.values, seeds[:, 2])
    import fowt

    xr.testing.assert_identical(fowt.open_ensemble(results).surge.load(), ens.surge.load())
    for product in ("bands", "distributions", "steady", "kd_sweep"):
        ds = store.open_product(results, product)
        assert ds.attrs["fowt_version"] and ds.attrs["product"] == product and ds.attrs["stage_hash"]
        for name, var in ds.variables.items():
            if np.issubdtype(var.dtype, np.number):
                assert "units" in var.attrs and "long_name" in var.attrs, (product, name)
    bands = store.open_product(results, "bands")
    np.testing.assert_array_equal(bands.percentile.values, study["analysis"]["bands"]["percentiles"])
    assert bands.attrs["source_config_hash"] == ens.attrs["config_hash"]

    # one block per range, named by the simulation hash; the blocks hold what the ensemble holds
    assert [p.name for p in blocks(base)] == ["trials-0000000-0000002.zarr", "trials-0000002-0000004.zarr"]
    assert {p.parent.name for p in blocks(base)} == {ens.attrs["config_hash"]}
    first = xr.open_zarr(blocks(base)[0])
    np.testing.assert_array_equal(first.surge.values, ens.surge.values[:2])

    # the catalog: one item per product, provenance, relative asset links that resolve
    catalog = json.loads((results / "catalog" / "catalog.json").read_text())
    assert catalog["type"] == "Catalog"
    items = {}
    for link in catalog["links"]:
        if link["rel"] == "item":
            path = (results / "catalog" / link["href"]).resolve()
            items[path.stem] = (path, json.loads(path.read_text()))
    assert set(items) == {
        "seeds", "ensemble", "bands", "distributions", "steady", "kd_sweep", "extremes", "heave_pitch",
        "pitch_heave", "heave_pitch_pdfs", "loads", "events", "spectra", "reruns", "attribution", "tails",
    }
    for item_id, (path, item) in items.items():
        props = item["properties"]
        assert props["processing:software"]["fowt"], item_id
        for asset in item["assets"].values():
            assert not os.path.isabs(asset["href"])
            assert (path.parent / asset["href"]).exists(), (item_id, asset["href"])
    ensemble_item = items["ensemble"][1]["properties"]
    assert ensemble_item["fowt:config_hash"] == ens.attrs["config_hash"]
    assert ensemble_item["fowt:physics_preset"] == "paper" and ensemble_item["fowt:seed_root"] == 2024
    # the paper study's default rotor table is the bundled AeroDyn one, and its provenance is recorded
    aerodyn = BUNDLED_TABLES["aerodyn"]
    provenance = {"rotor_table": "aerodyn (bundled Betti_NREL_5MW.nc)", "rotor_table_sha256": aerodyn.sha256,
                  "rotor_table_license": "BSD-2-Clause"}
    for key, value in provenance.items():
        assert ens.attrs[key] == value == ensemble_item[f"fowt:{key}"], key
        assert store.open_product(results, "steady").attrs[key] == value, key
    copies = list((results / "inputs").glob("rotor-*"))
    assert [p.name for p in copies] == [f"rotor-{aerodyn.sha256[:16]}.nc"]
    assert copies[0].read_bytes() == aerodyn.path().read_bytes()
    assert items["bands"][1]["properties"]["fowt:stage_settings"] == {"percentiles": study["analysis"]["bands"]["percentiles"]}
    assert catalog["fowt:study"]["n_trials"] == n_trials

    # every job left a log and a benchmark; nothing left to do
    assert len(list((base / "logs").rglob("*.log"))) == len(list((base / "logs" / "benchmarks").rglob("*.tsv")))
    events = list(csv.DictReader((results / "events.csv").open()))
    resolved = ci_study()
    per_event = sum(row["category"] in resolved.spectra.categories for row in events) + sum(
        row["category"] in resolved.reruns.categories for row in events
    )
    # rotor_table, seeds, simulation_spec, ensemble, reductions, steady, kd_sweep, catalog + the blocks
    # + loads, events, event_figures, spectra, reruns, attribution, tails_settings, tails, tails_figure + per event
    assert len(list((base / "logs" / "benchmarks").rglob("*.tsv"))) == 8 + n_trials // block_size + 9 + per_event
    assert planned_jobs(base) == Counter()
    assert not list((results / "blocks").rglob("*.tmp-*"))


def test_dev_runs_rules_from_a_bare_shell(tmp_path):
    """The README's entry point, ``./dev study``, from ``env -i PATH=/usr/bin:/bin``: its rules find ``fowt``."""
    if Path(sys.prefix).resolve() != (REPO / ".venv").resolve():
        pytest.skip("./dev uses the checkout's .venv; these tests run in another environment")
    workdir = tmp_path / "study"
    result = subprocess.run(
        ["env", "-i", f"PATH={BARE_PATH}", f"HOME={tmp_path}", str(REPO / "dev"), "study",
         "results/seeds.csv", f"results/inputs/rotor-{BUNDLED_TABLES['aerodyn'].sha256[:16]}.nc",
         "--directory", str(workdir), "--configfile", str(CI_CONFIG)],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "fowt: running the full study: snakemake -c2" in result.stderr
    assert (workdir / "results" / "seeds.csv").read_text().startswith("trial,wind_seed,wave_seed\n")
    assert "command not found" not in (workdir / "logs" / "seeds.log").read_text()


# ----------------------------------------------------------------------------------------------
# (a) analysis parameters
# ----------------------------------------------------------------------------------------------


def test_analysis_change_reruns_only_that_analysis(work, tmp_path):
    percentiles = override(tmp_path, "percentiles", {"analysis": {"bands": {"percentiles": [5.0, 50.0, 95.0]}}})
    # (one pass over the ensemble makes the bands, distributions, extremes and heave-pitch; the
    # event figures and the tails figure draw the bands and the extremes)
    drawn = Counter(reductions=1, event_figures=1, tails_figure=1, catalog=1, all=1)
    assert planned_jobs(work, extra_configs=(percentiles,)) == drawn
    bins = override(tmp_path, "bins", {"analysis": {"distributions": {"bins": 7, "stride": 4}}})
    assert planned_jobs(work, extra_configs=(bins,)) == drawn
    tails = override(tmp_path, "tails", {"analysis": {"tails": {"seed": 1}}})
    assert planned_jobs(work, extra_configs=(tails,)) == Counter(tails_settings=1, tails=1, tails_figure=1, catalog=1,
                                                                 all=1)
    window = override(tmp_path, "window", {"analysis": {"steady": {"duration_s": 60.0, "window_s": 20.0}}})
    assert planned_jobs(work, extra_configs=(window,)) == Counter(steady=1, catalog=1, all=1)
    sweep = override(tmp_path, "sweep", {"analysis": {"kd_sweep": {"kd_count": 2}}})
    assert planned_jobs(work, extra_configs=(sweep,)) == Counter(kd_sweep=1, catalog=1, all=1)

    before = block_digests(work), tree_digest(work / "results" / "ensemble.zarr")
    run(work, extra_configs=(percentiles,))
    assert (block_digests(work), tree_digest(work / "results" / "ensemble.zarr")) == before
    np.testing.assert_array_equal(store.open_product(work / "results", "bands").percentile.values, [5.0, 50.0, 95.0])
    assert planned_jobs(work, extra_configs=(percentiles,)) == Counter()


# ----------------------------------------------------------------------------------------------
# (b) more trials
# ----------------------------------------------------------------------------------------------


def test_more_trials_simulate_only_the_new_blocks(work):
    before_blocks = block_digests(work)
    before_times = {p: p.stat().st_mtime_ns for p in blocks(work)}
    before = ensemble_arrays(work)
    assert planned_jobs(work, "--config", "n_trials=8") == Counter(
        seeds=1, simulate_block=2, ensemble=1, catalog=1, all=1
    ) + ENSEMBLE_ANALYSES
    run(work, "--config", "n_trials=8")
    after_blocks = block_digests(work)
    assert {k: after_blocks[k] for k in before_blocks} == before_blocks
    assert {p: p.stat().st_mtime_ns for p in before_times} == before_times
    assert len(after_blocks) == 4
    after = ensemble_arrays(work)
    assert after["trial"].tolist() == list(range(8))
    for name in VARIABLES:
        assert after[name][:4].tobytes() == before[name].tobytes(), name
    assert planned_jobs(work, "--config", "n_trials=8") == Counter()


def test_a_block_of_several_chunks_holds_the_same_trials(work):
    before = ensemble_arrays(work)
    run(work, "--config", "block_size=4", "chunk_size=2", "time_chunk=40")
    (block,) = [p for p in blocks(work) if p.name == "trials-0000000-0000004.zarr"]
    assert xr.open_zarr(block)["surge"].encoding["chunks"] == (2, 40)
    after = ensemble_arrays(work)
    for name in before:
        assert after[name].tobytes() == before[name].tobytes(), name
    ensemble = work / "results" / "ensemble.zarr"
    for column in range(3):  # 101 samples in chunks of 40: every chunk file of the block is the ensemble's
        assert os.path.samefile(block / "pitch" / "c" / "1" / f"{column}", ensemble / "pitch" / "c" / "1" / f"{column}")
    assert "in chunks of 2, integrated 4 at a time" in next((work / "logs" / "simulate_block").rglob("trials-0000000-0000004.log")).read_text()


def test_short_last_block_is_replaced_by_a_full_one(work):
    run(work, "--config", "n_trials=5")
    short = work / "results" / "blocks"
    (simdir,) = short.iterdir()
    assert (simdir / "trials-0000004-0000005.zarr").is_dir()
    five = ensemble_arrays(work)
    assert five["trial"].tolist() == list(range(5))

    assert planned_jobs(work, "--config", "n_trials=6") == Counter(
        seeds=1, simulate_block=1, ensemble=1, catalog=1, all=1
    ) + ENSEMBLE_ANALYSES
    run(work, "--config", "n_trials=6")
    assert (simdir / "trials-0000004-0000006.zarr").is_dir()
    six = ensemble_arrays(work)
    for name in VARIABLES:
        assert six[name][:5].tobytes() == five[name].tobytes(), name
    ens = store.open_ensemble(work / "results")
    assert ens.attrs["blocks"] == [f"trials-000000{a}-000000{b}.zarr" for a, b in ((0, 2), (2, 4), (4, 6))]
    # the block layout does not change trials: trial 4 alone or with trial 5 is the same trajectory
    alone = xr.open_zarr(simdir / "trials-0000004-0000005.zarr")
    paired = xr.open_zarr(simdir / "trials-0000004-0000006.zarr")
    for name in VARIABLES:
        assert alone[name].values[0].tobytes() == paired[name].values[0].tobytes(), name
    # going back to 5 trials reuses the short block: only the ensemble and what reads it re-run
    assert planned_jobs(work, "--config", "n_trials=5") == Counter(
        seeds=1, ensemble=1, catalog=1, all=1
    ) + ENSEMBLE_ANALYSES


# ----------------------------------------------------------------------------------------------
# (c) simulation parameters, and Snakemake's own rerun triggers
# ----------------------------------------------------------------------------------------------

EVERYTHING = Counter(
    simulation_spec=1, simulate_block=2, ensemble=1, steady=1, kd_sweep=1, catalog=1, all=1
) + ENSEMBLE_ANALYSES + TAILS


@pytest.mark.parametrize(
    "change, expected",
    [
        ({"physics_overrides": {"derivative_gain": 0.25}}, EVERYTHING),
        ({"preset": "corrected"}, EVERYTHING),
        ({"environment": {"mean_wind_mps": 18.0}}, EVERYTHING - Counter(steady=1)),
        ({"run": {"duration_s": 70.0}}, EVERYTHING - Counter(steady=1, kd_sweep=1)),
        ({"seed_root": 11}, EVERYTHING - Counter(steady=1) - TAILS + Counter(seeds=1)),
        ({"wave_phases": "numpy-legacy"}, EVERYTHING - Counter(steady=1, kd_sweep=1) - TAILS),
    ],
    ids=["physics", "preset", "environment", "run", "seed", "wave_phases"],
)
def test_simulation_change_resimulates(work, tmp_path, change, expected):
    assert planned_jobs(work, extra_configs=(override(tmp_path, "change", change),)) == expected


def test_snakemake_triggers_do_not_resimulate(work, tmp_path):
    results = work / "results"
    # the same rotor table under another name: copied again, simulations kept
    table = work / "my-table.nc"
    shutil.copyfile(next((results / "inputs").iterdir()), table)
    moved = override(tmp_path, "moved", {"rotor_table": "my-table.nc"})
    jobs = planned_jobs(work, extra_configs=(moved,))
    assert "simulate_block" not in jobs and "ensemble" not in jobs
    assert set(jobs) <= {"rotor_table", "simulation_spec", "steady", "kd_sweep", "catalog", "all"}
    # newer settings files (mtime), other threads, other block-job resources: nothing re-simulates
    for path in (*results.glob("blocks/*/simulation.json"), *results.glob("inputs/*")):
        os.utime(path)
    assert planned_jobs(work) == Counter()
    assert "simulate_block" not in planned_jobs(work, "--config", "threads=2")
    # every trigger explicitly on
    triggers = ("--rerun-triggers", "mtime", "params", "input", "software-env", "code")
    assert planned_jobs(work, *triggers) == Counter()
    # other block sizes are other blocks (named by trial range)
    assert planned_jobs(work, "--config", "block_size=4")["simulate_block"] == 1
    assert planned_jobs(work, "--config", "block_size=1")["simulate_block"] == 4


# ----------------------------------------------------------------------------------------------
# (d) a killed run
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill-9"])
def test_killed_run_keeps_finished_blocks_and_never_reads_unfinished_ones(tmp_path, signum):
    workdir = tmp_path / "killed"
    workdir.mkdir()
    n_trials = 12
    pattern = "results/blocks/*/trials-*.zarr"
    proc = subprocess.Popen(
        snakemake_cmd(workdir, "--cores", "1", "--config", f"n_trials={n_trials}"),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env(), start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None and not list(workdir.glob(pattern)):
            time.sleep(0.02)
        # let the next block start writing, then signal the whole process group (like Ctrl-C does)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and proc.poll() is None and not list(workdir.glob(pattern + ".tmp-*")):
            time.sleep(0.005)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signum)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    time.sleep(0.5)  # jobs that received the signal themselves finish exiting
    done = sorted(workdir.glob(pattern))
    assert 1 <= len(done) < n_trials // 2, "the run was not interrupted mid-simulation"
    for path in done:  # every block under its final name is complete
        block = xr.open_zarr(path, consolidated=True)
        start, stop = (int(x) for x in path.stem.split("-")[1:])
        assert block.trial.values.tolist() == list(range(start, stop))
        assert all(np.isfinite(block[name].values).all() for name in VARIABLES)
    digests = {p.name: tree_digest(p) for p in done}
    simdir = done[0].parent
    # a writer of a missing block killed earlier, still lying around
    names = [f"trials-{a:07d}-{a + 2:07d}.zarr" for a in range(0, n_trials, 2)]
    missing = next(name for name in names if not (simdir / name).exists())
    stale = simdir / f"{missing}.tmp-999999999"
    (stale / "surge").mkdir(parents=True)
    (stale / "zarr.json").write_text("{ not a finished store")

    if signum == signal.SIGKILL:  # Snakemake itself was killed: its lock stays until --unlock
        snakemake(workdir, "--unlock")
    jobs = planned_jobs(workdir, "--config", f"n_trials={n_trials}")
    assert jobs["simulate_block"] == n_trials // 2 - len(done)
    run(workdir, "--config", f"n_trials={n_trials}")
    assert {p.name: tree_digest(p) for p in done} == digests
    assert not list(simdir.glob("*.tmp-*"))
    # the resumed ensemble is bitwise the one of an uninterrupted run
    uninterrupted = tmp_path / "uninterrupted"
    uninterrupted.mkdir()
    run(uninterrupted, "--config", f"n_trials={n_trials}", "--", "results/ensemble.zarr")
    ens, reference = ensemble_arrays(workdir), ensemble_arrays(uninterrupted)
    assert ens.keys() == reference.keys()
    for name, values in reference.items():
        assert ens[name].tobytes() == values.tobytes(), name


# ----------------------------------------------------------------------------------------------
# Bad input
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, field",
    [
        (("--config", "colour=blue"), "unknown key 'colour'"),
        (("--config", "n_trials=lots"), "n_trials: 'lots'"),
        (("--config", "n_trials=-3"), "n_trials: -3"),
        (("--config", "block_size=0"), "block_size: 0"),
        (("--config", "preset=betti"), "preset: 'betti'"),
        ({"run": {"spin_up_s": 90.0}}, "run.spin_up_s: 90.0 is not allowed; it must be shorter than run.duration_s"),
        ({"analysis": {"bands": {"percentiles": [50, 120]}}}, "analysis.bands.percentiles[1]: 120"),
        (("--config", "rotor_table=missing.nc"), "rotor_table: 'missing.nc'"),
    ],
    ids=["unknown-key", "wrong-type", "out-of-range", "zero-block", "bad-preset", "spin-up-too-long",
         "percentile-out-of-range", "no-rotor-file"],
)
def test_bad_config_stops_before_any_job(work, tmp_path, args, field):
    before = snapshot(work / "results"), snapshot(work / "logs")
    if isinstance(args, dict):  # nested values: as a config file
        result = run(work, extra_configs=(override(tmp_path, "bad", args),), check=False)
    else:
        result = run(work, *args, check=False)
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("fowt: error: config: ") and field in lines[0]
    assert (snapshot(work / "results"), snapshot(work / "logs")) == before


def test_bad_config_in_an_empty_folder_creates_no_results(tmp_path):
    result = run(tmp_path, "--config", "n_trials=0", check=False)
    assert result.returncode != 0 and result.stderr.startswith("fowt: error: config: n_trials: 0")
    assert not (tmp_path / "results").exists() and not (tmp_path / "logs").exists()


# ----------------------------------------------------------------------------------------------
# Remote access: the results folder over plain HTTP
# ----------------------------------------------------------------------------------------------


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # keep the test output clean
        pass


def test_results_open_over_http(base):
    handler = functools.partial(_QuietHandler, directory=str(base / "results"))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}"
        remote = store.open_ensemble(url)
        local = store.open_ensemble(base / "results")
        assert remote.sizes == local.sizes
        for name in ("surge", "pitch", "rotor_speed"):
            np.testing.assert_array_equal(remote[name].values, local[name].values)
        assert remote.attrs["config_hash"] == local.attrs["config_hash"]
        plain = xr.open_zarr(f"{url}/ensemble.zarr", consolidated=True)
        np.testing.assert_array_equal(plain.heave.values, local.heave.values)
        bands = store.open_product(url, "bands")
        xr.testing.assert_equal(bands.load(), store.open_product(base / "results", "bands").load())

        import fsspec

        with fsspec.open(f"{url}/catalog/catalog.json") as handle:
            catalog = json.load(handle)
        item_href = next(link["href"] for link in catalog["links"] if link["rel"] == "item" and "bands" in link["href"])
        with fsspec.open(f"{url}/catalog/{item_href}") as handle:
            item = json.load(handle)
        asset = item["assets"]["data"]["href"]
        item_url = f"{url}/catalog/{item_href}".rsplit("/", 1)[0]
        resolved = os.path.normpath(f"{item_url.split('://', 1)[1]}/{asset}")
        assert store.open_store(f"http://{resolved}").sizes == bands.sizes
    finally:
        server.shutdown()
        server.server_close()


# ----------------------------------------------------------------------------------------------
# The SLURM profile
# ----------------------------------------------------------------------------------------------


def test_slurm_profile_groups_simulation_blocks(tmp_path):
    """The documented first step on a cluster: the simulations up to the ensemble, 10 blocks per job.

    (The whole DAG at once holds the events checkpoint, and Snakemake then applies
    group-components twice, snakemake/snakemake#1628; docs/pipeline.md, SLURM.)
    """
    pytest.importorskip("snakemake_executor_plugin_slurm")
    result = snakemake(
        tmp_path, "--workflow-profile", str(REPO / "workflow" / "profiles" / "slurm"), "--dry-run",
        "--config", "n_trials=40", "--", "results/ensemble.zarr",
    )
    text = result.stdout + result.stderr
    assert text.count("Group job sim") == 2  # 20 blocks, 10 per SLURM job
    assert re.search(r"^simulate_block\s+20$", text, flags=re.MULTILINE)
    assert not (tmp_path / "results").exists()
