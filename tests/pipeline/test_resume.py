"""Resuming and verifying on the ci.yaml study: a block Snakemake left marked incomplete though it
was finished is kept by the plain command, and a corrupted block is simulated again rather than served."""

from __future__ import annotations

import base64
import subprocess
import sys
from collections import Counter

import pytest
from test_pipeline import base_run, blocks, ensemble_arrays, planned_jobs, run, tree_digest

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_run(tmp_path_factory)


@pytest.fixture
def work(base, tmp_path):
    import shutil

    return shutil.copytree(base, tmp_path / "work", symlinks=True, copy_function=shutil.copy2)


def mark_incomplete(workdir, path):
    """What Snakemake 9 leaves in .snakemake/incomplete for an output whose job it did not see finish."""
    folder = workdir / ".snakemake" / "incomplete"
    folder.mkdir(parents=True, exist_ok=True)
    name = base64.urlsafe_b64encode(str(path.relative_to(workdir)).encode()).decode()
    (folder / name).write_text('{"external_jobid": null}')
    return folder / name


def test_a_finished_block_left_marked_incomplete_is_kept_by_the_plain_command(work):
    block = blocks(work)[0]
    digest = tree_digest(block)
    mark = mark_incomplete(work, block)
    assert planned_jobs(work).get("simulate_block", 0) == 0
    assert not mark.exists() and tree_digest(block) == digest


def test_a_block_marked_incomplete_but_damaged_is_simulated_again(work, base):
    block = blocks(work)[1]
    (block / "surge" / "c" / "0" / "0").unlink()
    mark_incomplete(work, block)
    assert planned_jobs(work)["simulate_block"] == 1
    run(work)
    assert ensemble_arrays(work)["surge"].tobytes() == ensemble_arrays(base)["surge"].tobytes()


def test_a_corrupted_block_is_simulated_again_and_verify_agrees(work, base):
    chunk = blocks(work)[0] / "pitch" / "c" / "0" / "0"
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF
    chunk.write_bytes(bytes(data))
    check = subprocess.run([sys.executable, "-m", "fowt.cli", "verify", str(work / "results")], capture_output=True, text=True)
    assert check.returncode == 1 and "pitch/c/0/0 is corrupted" in check.stdout
    # the block comes back as it was, so nothing that reads the ensemble re-runs
    assert planned_jobs(work) == Counter(simulate_block=1, ensemble=1, catalog=1, all=1)
    run(work)
    assert subprocess.run([sys.executable, "-m", "fowt.cli", "verify", str(work / "results")]).returncode == 0
    for name, values in ensemble_arrays(base).items():
        assert ensemble_arrays(work)[name].tobytes() == values.tobytes(), name


def test_a_deleted_ensemble_is_rebuilt_and_nothing_downstream_re_runs(work, base):
    import shutil

    results = work / "results"
    (manifest_path,) = results.glob("ensemble-*.json")
    manifest = manifest_path.read_text()
    products = {name: tree_digest(results / name) for name in ("bands.zarr", "extremes.zarr", "events.csv")}
    shutil.rmtree(results / "ensemble.zarr")
    assert planned_jobs(work) == Counter(ensemble=1, catalog=1, all=1)
    run(work)
    assert [p.name for p in results.glob("ensemble-*.json")] == [manifest_path.name]
    assert manifest_path.read_text() == manifest
    assert {name: tree_digest(results / name) for name in products} == products
    for name, values in ensemble_arrays(base).items():
        assert ensemble_arrays(work)[name].tobytes() == values.tobytes(), name
    assert planned_jobs(work) == Counter()
