"""The pipeline's stage commands (``fowt seeds``, ``fowt simulate-block``, ... ``fowt catalog``).

Snakemake rules (``workflow/rules/*.smk``) shell out to these; each one reads its inputs, calls the
library, and writes its outputs atomically. :func:`register` adds them to the ``fowt`` command's
subparsers; ``python -m fowt.stages`` runs them without the console script (the conda
deployment of the workflow uses that). Bad input prints one ``fowt: error: …`` line and exits
with status 2.

Heavy imports (xarray, zarr, numba) happen inside the commands, so ``fowt check-config`` and the
Snakefile's validation stay fast.
"""

from __future__ import annotations

import argparse
import csv
import functools
import io
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .errors import FowtInputError

PROG = "fowt"


def _fail(message: str) -> None:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def _command(func: Callable[[argparse.Namespace], int | None]) -> Callable[[argparse.Namespace], int]:
    """Run a stage; a :class:`FowtInputError` becomes one ``fowt: error:`` line and exit status 2."""

    @functools.wraps(func)
    def wrapper(args: argparse.Namespace) -> int:
        try:
            return int(func(args) or 0)
        except FowtInputError as exc:
            _fail(" ".join(str(exc).split()))
        return 2  # pragma: no cover

    return wrapper


def _log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def _json_arg(name: str, text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FowtInputError(f"{name}: not valid JSON ({exc.msg} at position {exc.pos})") from None


def _read_json(name: str, path: str | os.PathLike) -> Any:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise FowtInputError(f"{name}: cannot read {path} ({exc.strerror or exc})") from None
    return _json_arg(f"{name} {path}", text)


# ----------------------------------------------------------------------------------------------
# check-config
# ----------------------------------------------------------------------------------------------


def load_yaml(path: str | os.PathLike) -> Any:
    import yaml

    try:
        with open(path, encoding="utf-8") as handle:
            return yaml.safe_load(handle) or {}
    except OSError as exc:
        raise FowtInputError(f"config: cannot read {path} ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise FowtInputError(f"config: {path}{where} is not valid YAML ({getattr(exc, 'problem', None) or exc})") from None


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs (values parsed as YAML; dotted keys for nested fields), like ``--config``."""
    import yaml

    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise FowtInputError(f"--config: {item!r} is not allowed; use KEY=VALUE, e.g. n_trials=40")
        key, _, text = item.partition("=")
        value = yaml.safe_load(text) if text else None
        target = out
        parts = key.split(".")
        for part in parts[:-1]:
            target = target.setdefault(part, {})
        target[parts[-1]] = value
    return out


def load_study_config(configfiles: Sequence[str | os.PathLike], overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The merged config dict: the default config, then each ``configfile``, then ``KEY=VALUE`` overrides."""
    from .config import merge_config

    merged: dict[str, Any] = {}
    for path in configfiles:
        data = load_yaml(path)
        if not isinstance(data, dict):
            raise FowtInputError(f"config: {path} holds {type(data).__name__}; a config file must be a mapping of keys")
        merged = merge_config(merged, data)
    return merge_config(merged, parse_overrides(overrides))


def _default_configfile() -> Path:
    from .config import default_schema_path

    return default_schema_path().parents[2] / "config" / "config.yaml"


@_command
def cmd_check_config(args: argparse.Namespace) -> int:
    from . import config as cfg

    files = [_default_configfile()] + list(args.configfile or [])
    merged = load_study_config(files, args.config or [])
    schema = load_yaml(args.schema or cfg.default_schema_path())
    study = cfg.validate_config(merged, schema)
    blocks = study.blocks()
    print(
        f"config ok: {study.n_trials} trials in {len(blocks)} blocks of {study.block_size}; "
        f"preset {study.physics.name}; simulation hash {study.simulation_hash}"
    )
    if args.json:
        print(json.dumps(study.study_spec(), indent=2, sort_keys=True))
    return 0


# ----------------------------------------------------------------------------------------------
# seeds, rotor table, simulation spec
# ----------------------------------------------------------------------------------------------


@_command
def cmd_seeds(args: argparse.Namespace) -> int:
    from .seeds import check_root_seed, seed_table
    from .store import write_text_atomic

    root = check_root_seed(args.seed_root)
    if args.n_trials < 1:
        raise FowtInputError(f"--n-trials: {args.n_trials} is not allowed; use an integer >= 1")
    table = seed_table(root, range(args.n_trials))
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["trial", "wind_seed", "wave_seed"])
    for row in zip(table["trial"], table["wind_seed"], table["wave_seed"]):
        writer.writerow([int(v) for v in row])
    write_text_atomic(args.output, buffer.getvalue())
    _log(f"seeds: {args.n_trials} trials from root {root} -> {args.output}")
    return 0


def read_seeds(path: str | os.PathLike) -> dict[str, Any]:
    """The seeds table written by ``fowt seeds`` as columns (int64 trial, uint64 seeds)."""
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


@_command
def cmd_rotor_table(args: argparse.Namespace) -> int:
    """Copy the configured rotor table to its content-addressed place in the results."""
    from .config import BUNDLED, RotorSource, file_sha256
    from .store import atomic_path

    source = RotorSource(path=None if args.source == BUNDLED else Path(args.source), sha256=args.sha256)
    src = source.file()
    if not src.is_file():
        raise FowtInputError(f"rotor_table: {src} does not exist; give an existing .txt or .nc rotor table")
    digest = file_sha256(src)
    if args.sha256 and digest != args.sha256:
        raise FowtInputError(
            f"rotor_table: {src} changed since the workflow started (SHA-256 {digest[:16]}…, "
            f"expected {args.sha256[:16]}…); start snakemake again"
        )
    with atomic_path(args.output) as tmp:
        tmp.write_bytes(src.read_bytes())
    _log(f"rotor table: {source.label} -> {args.output}")
    return 0


@_command
def cmd_write_json(args: argparse.Namespace) -> int:
    """Write a JSON document (a stage's settings) to a file, pretty-printed and atomically."""
    from .store import write_text_atomic

    document = _json_arg("--json", args.json)
    write_text_atomic(args.output, json.dumps(document, indent=2, sort_keys=True) + "\n")
    return 0


# ----------------------------------------------------------------------------------------------
# simulate-block, ensemble
# ----------------------------------------------------------------------------------------------


def _load_rotor(path: str | os.PathLike, expected_sha256: str | None):
    from .config import file_sha256
    from .rotor import load_rotor_table

    if expected_sha256:
        digest = file_sha256(path)
        if digest != expected_sha256:
            raise FowtInputError(
                f"rotor table {path}: SHA-256 {digest[:16]}… differs from the simulation's {expected_sha256[:16]}…"
            )
    return load_rotor_table(path)


@_command
def cmd_simulate_block(args: argparse.Namespace) -> int:
    from . import config as cfg
    from . import store
    from .simulate import simulate_trials

    document = _read_json("--spec", args.spec)
    spec = document.get("simulation", document)
    physics = cfg.physics_from_dict(spec["physics"])
    environment = cfg.environment_from_dict(spec["environment"])
    run = cfg.run_from_dict(spec["run"])
    if not 0 <= args.start < args.stop:
        raise FowtInputError(f"--start/--stop: {args.start}/{args.stop} is not allowed; use 0 <= start < stop")
    rotor = _load_rotor(args.rotor_table, spec.get("rotor_table_sha256"))
    simulation_hash = cfg.config_hash(spec)
    folder = Path(args.output).parent.name
    if len(folder) == cfg.HASH_LENGTH and all(ch in "0123456789abcdef" for ch in folder) and folder != simulation_hash:
        raise FowtInputError(
            f"--output: {args.output} is in the folder of simulation {folder}, but --spec describes simulation "
            f"{simulation_hash}; a block must be written under its own simulation hash"
        )
    trials = list(range(args.start, args.stop))
    _log(f"simulate: trials {args.start}..{args.stop - 1} ({len(trials)}), simulation {simulation_hash}")
    started = time.perf_counter()
    ds = simulate_trials(
        trials,
        int(spec["seed_root"]),
        physics=physics,
        environment=environment,
        run=run,
        rotor_table=rotor,
        wave_phases=spec.get("wave_phases", "seedsequence"),
        threads=args.threads,
        progress=not args.no_progress,
    )
    elapsed = time.perf_counter() - started
    attrs = {
        "config_hash": simulation_hash,
        "simulation_spec": cfg.canonical_json(spec),
        "rotor_table": document.get("rotor_table", ds.attrs.get("rotor_table", str(args.rotor_table))),
        "rotor_table_sha256": spec.get("rotor_table_sha256", ""),
        "block_start": args.start,
        "block_stop": args.stop,
    }
    store.write_block(ds, args.output, attrs=attrs)
    _log(f"simulate: {len(trials)} trials in {elapsed:.1f} s -> {args.output}")
    return 0


@_command
def cmd_ensemble(args: argparse.Namespace) -> int:
    from . import store

    seeds = read_seeds(args.seeds) if args.seeds else None
    started = time.perf_counter()
    store.build_ensemble(args.blocks, args.output, seeds=seeds)
    _log(f"ensemble: {len(args.blocks)} blocks in {time.perf_counter() - started:.1f} s -> {args.output}")
    return 0


# ----------------------------------------------------------------------------------------------
# Analyses
# ----------------------------------------------------------------------------------------------


def _provenance(stage: str, settings: Any, source: Any = None) -> dict[str, Any]:
    from .config import canonical_json, config_hash
    from .outputs import fowt_version

    attrs = {
        "fowt_version": fowt_version(),
        "product": stage,
        "stage_settings": canonical_json(settings),
        "stage_hash": config_hash(settings),
    }
    if source is not None:
        for key in ("config_hash", "seed_root", "physics_preset", "physics_switches", "rotor_table", "rotor_table_sha256", "n_trials"):
            if key in source.attrs:
                attrs[f"source_{key}" if key == "config_hash" else key] = source.attrs[key]
    return attrs


def _write_figure(plot: Callable[[Any, Any], Any], data: Any, path: str | os.PathLike) -> None:
    """Plot to a temporary file beside ``path`` (same suffix, so the format is right), then rename it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        plot(data, tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


@_command
def cmd_bands(args: argparse.Namespace) -> int:
    from . import store
    from .bands import compute_bands, plot_bands

    ensemble = store.open_ensemble(args.ensemble)
    bands = compute_bands(ensemble, list(args.percentiles))
    store.write_dataset(bands, args.output, attrs=_provenance("bands", {"percentiles": args.percentiles}, ensemble))
    if args.figure:
        _write_figure(plot_bands, bands, args.figure)
    _log(f"bands: percentiles {args.percentiles} -> {args.output}")
    return 0


@_command
def cmd_distributions(args: argparse.Namespace) -> int:
    from . import store
    from .distributions import compute_distributions, plot_distributions

    ensemble = store.open_ensemble(args.ensemble)
    dist = compute_distributions(ensemble, args.bins, args.stride)
    settings = {"bins": args.bins, "stride": args.stride}
    store.write_dataset(dist, args.output, attrs=_provenance("distributions", settings, ensemble))
    if args.figure:
        _write_figure(plot_distributions, dist, args.figure)
    _log(f"distributions: {settings} -> {args.output}")
    return 0


@_command
def cmd_steady(args: argparse.Namespace) -> int:
    from . import config as cfg
    from . import store
    from .steady import plot_steady, run_steady

    spec = _json_arg("--spec-json", args.spec_json)
    physics = cfg.physics_from_dict(spec["physics"])
    run = cfg.run_from_dict(spec["run"])
    rotor = _load_rotor(args.rotor_table, spec.get("rotor_table_sha256"))
    ds = run_steady(rotor, run, physics, duration_s=run.duration_s, window_s=float(spec["window_s"]), threads=args.threads)
    attrs = _provenance("steady", spec)
    attrs.update(cfg_physics_attrs(physics), rotor_table=spec.get("rotor_table_label", str(args.rotor_table)))
    attrs["rotor_table_sha256"] = spec.get("rotor_table_sha256", "")
    store.write_dataset(ds, args.output, attrs=attrs)
    if args.figure:
        _write_figure(plot_steady, ds, args.figure)
    _log(f"steady -> {args.output}")
    return 0


def cfg_physics_attrs(physics: Any) -> dict[str, Any]:
    from .outputs import physics_attributes

    return dict(physics_attributes(physics))


@_command
def cmd_kd_sweep(args: argparse.Namespace) -> int:
    import numpy as np

    from . import config as cfg
    from . import store
    from .kd_sweep import plot_kd_sweep, run_kd_sweep

    spec = _json_arg("--spec-json", args.spec_json)
    physics = cfg.physics_from_dict(spec["physics"])
    environment = cfg.environment_from_dict(spec["environment"])
    sweep = spec["kd_sweep"]
    kd_values = np.linspace(float(sweep["kd_min"]), float(sweep["kd_max"]), int(sweep["kd_count"]))
    rotor = _load_rotor(args.rotor_table, spec.get("rotor_table_sha256"))
    ds = run_kd_sweep(
        rotor, physics, environment, kd_values, float(sweep["duration_s"]), int(spec["seed_root"]), threads=args.threads
    )
    attrs = _provenance("kd_sweep", spec)
    attrs.update(cfg_physics_attrs(physics), seed_root=int(spec["seed_root"]))
    attrs["rotor_table"] = spec.get("rotor_table_label", str(args.rotor_table))
    attrs["rotor_table_sha256"] = spec.get("rotor_table_sha256", "")
    store.write_dataset(ds, args.output, attrs=attrs)
    if args.figure:
        _write_figure(plot_kd_sweep, ds, args.figure)
    _log(f"kd sweep: {kd_values.size} gains, best K_d {ds.attrs.get('best_kd')} -> {args.output}")
    return 0


@_command
def cmd_catalog(args: argparse.Namespace) -> int:
    from .catalog import build_catalog

    study = _json_arg("--study-json", args.study_json) if args.study_json else {}
    path = build_catalog(args.results, args.output, study=study)
    _log(f"catalog -> {path}")
    return 0


# ----------------------------------------------------------------------------------------------
# Parser
# ----------------------------------------------------------------------------------------------


def _percentile_list(text: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a list of numbers") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the pipeline's stage commands to the ``fowt`` command's subparsers."""

    def add(name: str, func: Callable, help_text: str) -> argparse.ArgumentParser:
        parser = subparsers.add_parser(name, help=help_text, description=help_text)
        parser.set_defaults(func=func)
        return parser

    p = add("check-config", cmd_check_config, "Validate a study config (as Snakemake will) and print a summary.")
    p.add_argument("--configfile", nargs="+", metavar="FILE", help="config files merged on top of config/config.yaml")
    p.add_argument("--config", nargs="+", metavar="KEY=VALUE", help="overrides, e.g. n_trials=40 run.duration_s=100")
    p.add_argument("--schema", metavar="FILE", help="JSON schema (default: workflow/schemas/config.schema.yaml)")
    p.add_argument("--json", action="store_true", help="also print the resolved study as JSON")

    p = add("seeds", cmd_seeds, "Write the per-trial seed table (trial, wind_seed, wave_seed) as CSV.")
    p.add_argument("--seed-root", type=int, required=True)
    p.add_argument("--n-trials", type=int, required=True)
    p.add_argument("--output", required=True)

    p = add("rotor-table", cmd_rotor_table, "Copy the configured rotor table into the results (content-addressed).")
    p.add_argument("--source", required=True, help="path, or 'bundled' for the bundled ROSCO table")
    p.add_argument("--sha256", default="", help="expected SHA-256 of the file")
    p.add_argument("--output", required=True)

    p = add("write-json", cmd_write_json, "Write a stage's settings (JSON) to a file.")
    p.add_argument("--json", required=True)
    p.add_argument("--output", required=True)

    p = add("simulate-block", cmd_simulate_block, "Simulate trials start..stop-1 into one Zarr block (atomically).")
    p.add_argument("--spec", required=True, help="simulation.json written by the pipeline")
    p.add_argument("--rotor-table", required=True)
    p.add_argument("--start", type=int, required=True)
    p.add_argument("--stop", type=int, required=True, help="first trial not in the block")
    p.add_argument("--output", required=True)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--no-progress", action="store_true")

    p = add("ensemble", cmd_ensemble, "Assemble the blocks into one ensemble store (one chunk per block).")
    p.add_argument("blocks", nargs="+")
    p.add_argument("--seeds", help="the seeds table to check and store with the trials")
    p.add_argument("--output", required=True)

    p = add("bands", cmd_bands, "Percentile bands across the ensemble at every time.")
    p.add_argument("--ensemble", required=True, help="results folder, URL or ensemble.zarr")
    p.add_argument("--percentiles", type=_percentile_list, required=True, help="e.g. '12.5 50 87.5'")
    p.add_argument("--output", required=True)
    p.add_argument("--figure")

    p = add("distributions", cmd_distributions, "Pooled-state and extreme-value distributions.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--bins", type=int, required=True)
    p.add_argument("--stride", type=int, required=True)
    p.add_argument("--output", required=True)
    p.add_argument("--figure")

    p = add("steady", cmd_steady, "Steady (constant wind, still water) validation runs.")
    p.add_argument("--spec-json", required=True)
    p.add_argument("--rotor-table", required=True)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--output", required=True)
    p.add_argument("--figure")

    p = add("kd-sweep", cmd_kd_sweep, "Derivative-gain sweep of the rotor-speed spread.")
    p.add_argument("--spec-json", required=True)
    p.add_argument("--rotor-table", required=True)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--output", required=True)
    p.add_argument("--figure")

    p = add("catalog", cmd_catalog, "Write the static STAC catalog of the results.")
    p.add_argument("--results", required=True)
    p.add_argument("--study-json")
    p.add_argument("--output", required=True)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description="fowt pipeline stages")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one stage command (``python -m fowt.stages COMMAND ...``)."""
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
