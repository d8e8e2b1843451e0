"""The simulation stages: the seeds table, the rotor-table copy, the settings file, blocks, the ensemble."""

from __future__ import annotations

import csv
import io
import json
import os
import time
from pathlib import Path
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import json_arg, load_rotor, log, read_json


def seeds(*, seed_root: int, n_trials: int, output: str) -> None:
    """Write the seeds of trials 0 … ``n_trials`` − 1 from the root ``seed_root`` as CSV (trial, wind_seed, wave_seed)."""
    from fowt.inputs.seeds import check_root_seed, seed_table
    from fowt.store import write_text_atomic

    root = check_root_seed(seed_root)
    if n_trials < 1:
        raise FowtInputError(f"--n-trials: {n_trials} is not allowed; use an integer >= 1")
    table = seed_table(root, range(n_trials))
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["trial", "wind_seed", "wave_seed"])
    for row in zip(table["trial"], table["wind_seed"], table["wave_seed"]):
        writer.writerow([int(v) for v in row])
    write_text_atomic(output, buffer.getvalue())
    log(f"seeds: {n_trials} trials from root {root} -> {output}")


def read_seeds(path: str | os.PathLike) -> dict[str, Any]:
    """The seeds table written by :func:`seeds` as columns (int64 trial, uint64 seeds)."""
    import numpy as np

    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise FowtInputError(f"seeds: cannot read {path} ({exc.strerror or exc})") from None
    try:
        return {
            "trial": np.array([int(r["trial"]) for r in rows], dtype=np.int64),
            "wind_seed": np.array([int(r["wind_seed"]) for r in rows], dtype=np.uint64),
            "wave_seed": np.array([int(r["wave_seed"]) for r in rows], dtype=np.uint64),
        }
    except (KeyError, ValueError, TypeError) as exc:
        raise FowtInputError(f"seeds: {path} is not a seeds table (columns trial, wind_seed, wave_seed): {exc}") from None


def rotor_table(*, source: str, output: str, sha256: str = "") -> None:
    """Copy the rotor table ``source`` (a bundled table's name or a path) to its content-addressed
    place in the results, refused if its SHA-256 is no longer ``sha256`` (the one the workflow planned with)."""
    from fowt.model.rotor_sources import RotorSource, file_sha256
    from fowt.store import atomic_path

    try:
        resolved = RotorSource.resolve(source)
    except FowtInputError as exc:
        raise FowtInputError(f"rotor_table: {exc}") from None
    src = resolved.file()
    digest = file_sha256(src)
    if sha256 and digest != sha256:
        raise FowtInputError(
            f"rotor_table: {src} changed since the workflow started (SHA-256 {digest[:16]}…, "
            f"expected {sha256[:16]}…); start snakemake again"
        )
    with atomic_path(output) as tmp:
        tmp.write_bytes(src.read_bytes())
    log(f"rotor table: {resolved.label} -> {output}")


def write_json(*, document: str, output: str) -> None:
    """Write the JSON text ``document`` (a stage's settings) to ``output``, pretty-printed and atomically."""
    from fowt.store import write_text_atomic

    value = json_arg("--json", document)
    write_text_atomic(output, json.dumps(value, indent=2, sort_keys=True) + "\n")


def _check_block_folder(output: str, simulation_hash: str) -> None:
    """A block is written under its own simulation's hash: a folder named by another hash is refused."""
    from fowt.pipeline.config import HASH_LENGTH

    folder = Path(output).parent.name
    if len(folder) == HASH_LENGTH and all(ch in "0123456789abcdef" for ch in folder) and folder != simulation_hash:
        raise FowtInputError(
            f"--output: {output} is in the folder of simulation {folder}, but --spec describes simulation "
            f"{simulation_hash}; a block must be written under its own simulation hash"
        )


def simulate_block(
    *,
    spec: str,
    rotor_table: str,
    start: int,
    stop: int,
    output: str,
    threads: int | None = None,
    no_progress: bool = False,
) -> None:
    """Simulate trials ``start`` … ``stop`` − 1 of the simulation ``spec`` (simulation.json) into one
    Zarr block, written atomically, with the rotor table at ``rotor_table`` on ``threads`` threads."""
    from fowt import spec as spec_json
    from fowt import store
    from fowt.pipeline.config import canonical_json, config_hash
    from fowt.simulate import simulate_trials

    document = read_json("--spec", spec)
    simulation = document.get("simulation", document)
    physics = spec_json.physics_from_dict(simulation["physics"])
    environment = spec_json.environment_from_dict(simulation["environment"])
    run = spec_json.run_from_dict(simulation["run"])
    if not 0 <= start < stop:
        raise FowtInputError(f"--start/--stop: {start}/{stop} is not allowed; use 0 <= start < stop")
    rotor = load_rotor(rotor_table, simulation.get("rotor_table_sha256"))
    simulation_hash = config_hash(simulation)
    _check_block_folder(output, simulation_hash)
    chunk = min(int(document.get("chunk_size") or stop - start), stop - start)
    batch = min(integration_batch(chunk), stop - start)
    log(f"simulate: trials {start}..{stop - 1} ({stop - start}) in chunks of {chunk}, integrated {batch} at a time, "
        f"simulation {simulation_hash}")
    attrs = {
        "config_hash": simulation_hash,
        "simulation_spec": canonical_json(simulation),
        "rotor_table": document.get("rotor_table", rotor.source),
        "rotor_table_sha256": simulation.get("rotor_table_sha256", ""),
        "rotor_table_license": document.get("rotor_table_license", ""),
        **({"physics_requested": canonical_json(document["physics_requested"])} if document.get("physics_requested") else {}),
        "block_start": start,
        "block_stop": stop,
    }
    started = time.perf_counter()
    with store.block_writer(output, attrs, chunk, document.get("time_chunk")) as append:
        for first in range(start, stop, batch):
            part = simulate_trials(
                range(first, min(first + batch, stop)),
                int(simulation["seed_root"]),
                physics=physics,
                environment=environment,
                run=run,
                rotor_table=rotor,
                wave_phases=simulation["wave_phases"],
                threads=threads,
                progress=not no_progress,
                diverged=document.get("diverged_trials", "stop"),
            )
            append(part)
            for entry in store.diverged_trials(part.attrs):
                log(f"simulate: excluded {entry['reason']}")
            if stop - start > batch:
                log(f"simulate: {min(first + batch, stop) - start} of {stop - start} trials done "
                    f"({time.perf_counter() - started:.1f} s)")
    log(f"simulate: {stop - start} trials in {time.perf_counter() - started:.1f} s -> {output}")


def integration_batch(chunk_trials: int) -> int:
    """Trials a block job integrates at once: ``chunk_trials`` rounded up to whole kernel calls,
    so that only a block's last call has idle lanes (a chunk of 250 would leave 6 of 256 idle)."""
    from fowt.model.integrate import TRAJECTORIES_PER_CALL

    return -(-chunk_trials // TRAJECTORIES_PER_CALL) * TRAJECTORIES_PER_CALL


def ensemble(*, blocks: list[str], output: str, seeds: str | None = None, manifest: str | None = None) -> None:
    """Assemble the simulation ``blocks`` into one ensemble store (chunked as the blocks), their seeds
    checked against the seeds table ``seeds`` and stored with the trials; ``manifest``: where to
    write what it holds (:func:`fowt.store.ensemble_manifest`)."""
    from fowt import store

    table = read_seeds(seeds) if seeds else None
    started = time.perf_counter()
    store.build_ensemble(blocks, output, seeds=table)
    if manifest:
        store.write_manifest(output, manifest)
    log(f"ensemble: {len(blocks)} blocks in {time.perf_counter() - started:.1f} s -> {output}")
