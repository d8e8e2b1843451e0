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
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from fowt import spec as spec_json
from fowt.errors import FowtInputError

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
    from fowt.pipeline.config import merge_config

    merged: dict[str, Any] = {}
    for path in configfiles:
        data = load_yaml(path)
        if not isinstance(data, dict):
            raise FowtInputError(f"config: {path} holds {type(data).__name__}; a config file must be a mapping of keys")
        merged = merge_config(merged, data)
    return merge_config(merged, parse_overrides(overrides))


@_command
def cmd_check_config(args: argparse.Namespace) -> int:
    from fowt.pipeline import config as cfg

    files = [cfg.default_config_path()] + list(args.configfile or [])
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
    from fowt.inputs.seeds import check_root_seed, seed_table
    from fowt.store import write_text_atomic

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
    from fowt.model.rotor_sources import RotorSource, file_sha256
    from fowt.store import atomic_path

    try:
        source = RotorSource.resolve(args.source)
    except FowtInputError as exc:
        raise FowtInputError(f"rotor_table: {exc}") from None
    src = source.file()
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
    from fowt.store import write_text_atomic

    document = _json_arg("--json", args.json)
    write_text_atomic(args.output, json.dumps(document, indent=2, sort_keys=True) + "\n")
    return 0


# ----------------------------------------------------------------------------------------------
# simulate-block, ensemble
# ----------------------------------------------------------------------------------------------


def _load_rotor(path: str | os.PathLike, expected_sha256: str | None):
    from fowt.model.rotor import load_rotor_table
    from fowt.model.rotor_sources import file_sha256

    if expected_sha256:
        digest = file_sha256(path)
        if digest != expected_sha256:
            raise FowtInputError(
                f"rotor table {path}: SHA-256 {digest[:16]}… differs from the simulation's {expected_sha256[:16]}…"
            )
    return load_rotor_table(path)


@_command
def cmd_simulate_block(args: argparse.Namespace) -> int:
    from fowt import store
    from fowt.pipeline import config as cfg
    from fowt.simulate import simulate_trials

    document = _read_json("--spec", args.spec)
    spec = document.get("simulation", document)
    physics = spec_json.physics_from_dict(spec["physics"])
    environment = spec_json.environment_from_dict(spec["environment"])
    run = spec_json.run_from_dict(spec["run"])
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
        "rotor_table_license": document.get("rotor_table_license", ""),
        "block_start": args.start,
        "block_stop": args.stop,
    }
    store.write_block(ds, args.output, attrs=attrs)
    _log(f"simulate: {len(trials)} trials in {elapsed:.1f} s -> {args.output}")
    return 0


@_command
def cmd_ensemble(args: argparse.Namespace) -> int:
    from fowt import store

    seeds = read_seeds(args.seeds) if args.seeds else None
    started = time.perf_counter()
    store.build_ensemble(args.blocks, args.output, seeds=seeds)
    _log(f"ensemble: {len(args.blocks)} blocks in {time.perf_counter() - started:.1f} s -> {args.output}")
    return 0


# ----------------------------------------------------------------------------------------------
# Analyses
# ----------------------------------------------------------------------------------------------


def _provenance(stage: str, settings: Any, source: Any = None) -> dict[str, Any]:
    from fowt.model.trajectories import fowt_version
    from fowt.pipeline.config import canonical_json, config_hash

    attrs = {
        "fowt_version": fowt_version(),
        "product": stage,
        "stage_settings": canonical_json(settings),
        "stage_hash": config_hash(settings),
    }
    if source is not None:
        for key in ("config_hash", "seed_root", "physics_preset", "physics_switches", "rotor_table", "rotor_table_sha256", "rotor_table_license", "n_trials"):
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
    from fowt import store
    from fowt.analysis.bands import compute_bands
    from fowt.figures.bands import plot_bands

    ensemble = store.open_ensemble(args.ensemble)
    bands = compute_bands(ensemble, list(args.percentiles))
    _write_store(bands, args.output, _provenance("bands", {"percentiles": args.percentiles}, ensemble))
    if args.figure:
        _write_figure(plot_bands, bands, args.figure)
    _log(f"bands: percentiles {args.percentiles} -> {args.output}")
    return 0


@_command
def cmd_distributions(args: argparse.Namespace) -> int:
    from fowt import store
    from fowt.analysis.distributions import compute_distributions
    from fowt.figures.distributions import plot_distributions

    ensemble = store.open_ensemble(args.ensemble)
    dist = compute_distributions(ensemble, args.bins, args.stride)
    settings = {"bins": args.bins, "stride": args.stride}
    _write_store(dist, args.output, _provenance("distributions", settings, ensemble))
    if args.figure:
        _write_figure(plot_distributions, dist, args.figure)
    _log(f"distributions: {settings} -> {args.output}")
    return 0


@_command
def cmd_steady(args: argparse.Namespace) -> int:
    from fowt.analysis.steady import run_steady
    from fowt.figures.steady import plot_steady

    spec = _json_arg("--spec-json", args.spec_json)
    physics = spec_json.physics_from_dict(spec["physics"])
    run = spec_json.run_from_dict(spec["run"])
    rotor = _load_rotor(args.rotor_table, spec.get("rotor_table_sha256"))
    ds = run_steady(rotor, run, physics, duration_s=run.duration_s, window_s=float(spec["window_s"]), threads=args.threads)
    attrs = _provenance("steady", spec)
    attrs.update(cfg_physics_attrs(physics), rotor_table=spec.get("rotor_table_label", str(args.rotor_table)))
    attrs["rotor_table_sha256"] = spec.get("rotor_table_sha256", "")
    attrs["rotor_table_license"] = spec.get("rotor_table_license", "")
    _write_store(ds, args.output, attrs)
    if args.figure:
        _write_figure(plot_steady, ds, args.figure)
    _log(f"steady -> {args.output}")
    return 0


def cfg_physics_attrs(physics: Any) -> dict[str, Any]:
    from fowt.model.trajectories import physics_attributes

    return dict(physics_attributes(physics))


@_command
def cmd_kd_sweep(args: argparse.Namespace) -> int:
    import numpy as np

    from fowt.analysis.kd_sweep import run_kd_sweep
    from fowt.figures.kd_sweep import plot_kd_sweep

    spec = _json_arg("--spec-json", args.spec_json)
    physics = spec_json.physics_from_dict(spec["physics"])
    environment = spec_json.environment_from_dict(spec["environment"])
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
    attrs["rotor_table_license"] = spec.get("rotor_table_license", "")
    _write_store(ds, args.output, attrs)
    if args.figure:
        _write_figure(plot_kd_sweep, ds, args.figure)
    _log(f"kd sweep: {kd_values.size} gains, best K_d {ds.attrs.get('best_kd')} -> {args.output}")
    return 0


@_command
def cmd_catalog(args: argparse.Namespace) -> int:
    from fowt.pipeline.catalog import build_catalog

    study = _json_arg("--study-json", args.study_json) if args.study_json else {}
    path = build_catalog(args.results, args.output, study=study)
    _log(f"catalog -> {path}")
    return 0


# ----------------------------------------------------------------------------------------------
# Rare events: extremes, heave-pitch, flagged events (the checkpoint), per-event spectra and
# re-runs, and the stores gathering them
# ----------------------------------------------------------------------------------------------
#
# Per-event layout (the ``event_id`` column of the events table names the folder):
#
#   results/events/<event_id>/spectra.nc         fowt.analysis.spectra.event_spectra (or a note that it was skipped)
#   results/events/<event_id>/spectra.png        its figure (or the note)
#   results/events/<event_id>/reruns/<family>.nc  fowt.analysis.reruns.run_reruns, one file per family
#   results/events/<event_id>/verdict.json       fowt.analysis.reruns.event_verdict's label and numbers
#   results/events/<event_id>/reruns.png         fowt.figures.events.plot_reruns
#
# An event id encodes everything the per-event products depend on besides the ensemble and the
# stage settings (category, trial, window), so an event that a changed criterion leaves as it
# was keeps its products, and one that changes gets new ones.

#: The paper's event-figure bands (fowt.figures.events.plot_event): percentiles the bands need.
EVENT_FIGURE_PERCENTILES: tuple[float, ...] = (12.5, 37.5, 50.0, 62.5, 87.5)
EVENT_ID_COLUMN = "event_id"
SKIPPED = "skipped"


def seconds_tag(value: float) -> str:
    """``512.5`` -> ``"512.5"``, ``1000.0`` -> ``"1000"`` (milliseconds kept, no exponent)."""
    text = f"{float(value):.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def event_id(category: str, trial: int, start_s: float, end_s: float) -> str:
    """The name of an event's folder: ``<category>_trial<trial>_<start>-<end>s``."""
    return f"{category}_trial{int(trial)}_{seconds_tag(start_s)}-{seconds_tag(end_s)}s"


#: What an event id looks like (a Snakemake wildcard constraint).
EVENT_ID_PATTERN = r"[a-z_]+_trial\d+_-?[0-9.]+--?[0-9.]+s"


def read_event_rows(path: str | os.PathLike) -> list[dict[str, str]]:
    """The events table's rows as strings (stdlib csv: the Snakefile reads it without pandas)."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise FowtInputError(f"events: cannot read {path} ({exc.strerror or exc})") from None
    for row in rows:
        if EVENT_ID_COLUMN not in row or "category" not in row:
            raise FowtInputError(f"events: {path} has no {EVENT_ID_COLUMN!r} / 'category' columns; run `fowt events` again")
    return rows


def event_params(rows: Sequence[Mapping[str, str]], identifier: str) -> str:
    """An event's row as the canonical JSON a per-event job runs with: what its id encodes, and the seeds."""
    from fowt.pipeline.config import canonical_json

    for row in rows:
        if row[EVENT_ID_COLUMN] == identifier:
            return canonical_json(
                {
                    EVENT_ID_COLUMN: identifier,
                    "trial": int(row["trial"]),
                    "category": row["category"],
                    "start_s": float(row["start_s"]),
                    "end_s": float(row["end_s"]),
                    "wind_seed": int(row["wind_seed"]),
                    "wave_seed": int(row["wave_seed"]),
                }
            )
    raise FowtInputError(f"events: no event {identifier!r} in the events table")


def _json_text(value: Any) -> str:
    """Pretty JSON of plain values (NumPy scalars and tuples allowed; NaN kept as NaN)."""
    from fowt.spec import to_plain

    def default(obj: Any) -> Any:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
        raise TypeError(f"not JSON: {type(obj).__name__}")

    return json.dumps(to_plain(value), indent=2, sort_keys=True, default=default) + "\n"


def _nc_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Attributes netCDF can hold: strings and numbers (mappings and lists of strings as JSON, booleans as 0/1)."""
    import numpy as np

    out: dict[str, Any] = {}
    for key, value in attrs.items():
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        elif isinstance(value, np.generic):
            value = value.item()
        elif value is None:
            value = ""
        elif isinstance(value, Mapping) or (
            isinstance(value, (list, tuple)) and not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            value = json.dumps(value, sort_keys=True, default=str)
        elif isinstance(value, Path):
            value = str(value)
        out[str(key)] = value
    return out


def _fixed_strings(ds: Any) -> Any:
    """String variables as fixed-width NumPy strings (``<U``): what readers of the stores (the
    dashboard) compare with ``astype(str)``, which NumPy's variable-width StringDType refuses."""
    import numpy as np

    for name, var in list(ds.variables.items()):
        if var.dtype.kind in "OT" and var.size and all(isinstance(v, str) for v in np.asarray(var.values).ravel()):
            ds[name] = var.astype(str)
    return ds


def _write_store(ds: Any, path: str | os.PathLike, attrs: Mapping[str, Any]) -> None:
    """:func:`fowt.store.write_dataset`, quiet about Zarr's note that fixed-width strings have no v3 spec yet."""
    import warnings

    from fowt import store

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*does not have a Zarr V3 specification.*")
        store.write_dataset(_fixed_strings(ds), path, attrs=attrs)


def _check_cf(ds: Any, product: str) -> None:
    """Every numeric variable (coordinates included) has CF ``units`` and ``long_name``."""
    import numpy as np

    for name, var in ds.variables.items():
        if np.issubdtype(var.dtype, np.number) or np.issubdtype(var.dtype, np.bool_):
            missing = [key for key in ("units", "long_name") if key not in var.attrs]
            if missing:
                raise FowtInputError(f"{product}: variable {name!r} has no {' or '.join(missing)} attribute")


def _cf(ds: Any, attrs: Mapping[str, Mapping[str, str]], product: str) -> Any:
    """``ds`` with ``attrs[name]`` added to the named variables (those present), CF-checked."""
    for name, extra in attrs.items():
        if name in ds.variables:
            for key, value in extra.items():
                ds[name].attrs.setdefault(key, value)
    _check_cf(ds, product)
    return ds


def write_netcdf_atomic(ds: Any, path: str | os.PathLike, attrs: Mapping[str, Any] | None = None) -> Path:
    """Write a netCDF-4 file (compressed) to a temporary sibling, then rename it into place."""
    from fowt.store import atomic_path

    path = Path(path)
    ds = ds.copy()
    ds.attrs = _nc_attrs({**ds.attrs, **(attrs or {})})
    for var in ds.variables.values():
        var.attrs = _nc_attrs(var.attrs)
        var.encoding = {}
    encoding = {
        name: {"zlib": True, "complevel": 4}
        for name, var in ds.data_vars.items()
        if var.ndim > 0 and var.dtype.kind in "fiu"
    }
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
    return path


def _open_netcdf(path: str | os.PathLike) -> Any:
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise FowtInputError(f"{path}: not a readable netCDF file ({exc})") from None


def _note_figure(path: str | os.PathLike, title: str, text: str) -> None:
    """A figure that says why there is nothing to plot (a skipped product has a figure too)."""
    import textwrap

    from fowt.figures import style as plotting

    with plotting.style():
        fig, (ax,) = plotting.new_figure(1, panel_size=(6.0, 2.0))
        ax.axis("off")
        ax.text(0.5, 0.5, "\n".join(textwrap.wrap(text, 90)), ha="center", va="center", transform=ax.transAxes)
        fig.suptitle(title)
        plotting.save_figure(fig, path)


def _event_from_json(text: str) -> dict[str, Any]:
    event = _json_arg("--event-json", text)
    for key in ("trial", "category", "start_s", "end_s"):
        if key not in event:
            raise FowtInputError(f"--event-json: needs {key!r} (a row of the events table)")
    return event


def _trial_of(ensemble: Any, event: Mapping[str, Any]) -> Any:
    """The event's trial from the ensemble (dims trial=1, time), its seeds checked against the event's."""
    import numpy as np

    trial = int(event["trial"])
    if trial not in set(np.asarray(ensemble["trial"].values).tolist()):
        raise FowtInputError(f"event: trial {trial} is not in the ensemble; the events table is from another run")
    traj = ensemble.sel(trial=[trial]).load()
    for name in ("wind_seed", "wave_seed"):
        if name in traj.coords and name in event and int(traj[name].values[0]) != int(event[name]):
            raise FowtInputError(f"event: trial {trial}'s {name} differs from the ensemble's; the events table is from another run")
    return traj


def _event_attrs(event: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "event_id": str(event.get(EVENT_ID_COLUMN, "")),
        "event_trial": int(event["trial"]),
        "event_category": str(event["category"]),
        "window_start_s": float(event["start_s"]),
        "window_end_s": float(event["end_s"]),
    }


# -- extremes -------------------------------------------------------------------------------------


@_command
def cmd_extremes(args: argparse.Namespace) -> int:
    from fowt import store
    from fowt.analysis.extremes import summarize_extremes
    from fowt.figures.events import plot_gev

    spec = _json_arg("--spec-json", args.spec_json)
    ensemble = store.open_ensemble(args.ensemble)
    started = time.perf_counter()
    summary = summarize_extremes(
        ensemble,
        list(spec["variables"]),
        n_boot=int(spec["n_boot"]),
        seed=int(spec.get("seed", 0)),
        return_periods=[float(p) for p in spec.get("return_periods", (10, 100, 1000, 10000))],
        confidence=float(spec.get("confidence", 0.95)),
    )
    attrs = _provenance("extremes", spec, ensemble)
    extremes = _cf(summary.extremes, {}, "extremes")
    _write_store(extremes, args.output, attrs)
    store.write_text_atomic(args.gev, summary.gev.to_csv(index=False))
    store.write_text_atomic(args.cooccurrence, summary.cooccurrence.to_csv(index=False))
    with store.atomic_path(args.figures_dir) as tmp:
        tmp.mkdir(parents=True)
        for row in summary.gev.to_dict("records"):
            variable, kind = row["variable"], row["kind"]
            path = tmp / f"{variable}_{kind}.png"
            fit = summary.fits.get((variable, kind))
            if fit is None:
                _note_figure(path, f"Generalized extreme value fit: {variable} per-trial {kind}ima",
                             f"No fit: {row.get('note') or 'the sample cannot be fitted'}")
            else:
                plot_gev(summary.extremes[f"{variable}_{kind}"].values, fit, str(path), variable=variable,
                         units=str(ensemble[variable].attrs.get("units", "")))
    fitted = len(summary.fits)
    _log(f"extremes: {len(summary.gev)} GEV rows ({fitted} fitted), {len(summary.cooccurrence)} co-occurrence rows "
         f"in {time.perf_counter() - started:.1f} s -> {args.output}")
    return 0


# -- heave-pitch ----------------------------------------------------------------------------------


@_command
def cmd_heave_pitch(args: argparse.Namespace) -> int:
    from fowt import store
    from fowt.analysis.heave_pitch import binned_scatter, conditional_pdfs
    from fowt.figures.events import plot_heave_pitch

    spec = _json_arg("--spec-json", args.spec_json)
    ensemble = store.open_ensemble(args.ensemble)
    bins, stride = int(spec["bins"]), int(spec["stride"])
    heave_pitch = binned_scatter(ensemble, "heave", "pitch", bins=bins, stride=stride)
    pitch_heave = binned_scatter(ensemble, "pitch", "heave", bins=bins, stride=stride)
    pdfs = conditional_pdfs(
        ensemble, "heave", "pitch", mode=str(spec.get("pdf_mode", "trial")), tail=float(spec.get("tail", 0.01)),
        bins=int(spec.get("pdf_bins", bins)), stride=stride,
    )
    binned_cf = {
        "bin": {"units": "1", "long_name": "bin index"},
        "percentile": {"long_name": "percentile within the bin"},
    }
    pdf_cf = {"percentile": {"long_name": "percentile of the response"}}
    attrs = _provenance("heave_pitch", spec, ensemble)
    _write_store(_cf(heave_pitch, binned_cf, "heave_pitch"), args.output, attrs)
    _write_store(_cf(pitch_heave, binned_cf, "pitch_heave"), args.swapped, {**attrs, "product": "pitch_heave"})
    _write_store(_cf(pdfs, pdf_cf, "heave_pitch_pdfs"), args.pdfs, {**attrs, "product": "heave_pitch_pdfs"})
    if args.figure:
        plot_heave_pitch([heave_pitch, pitch_heave], pdfs, args.figure)
    _log(f"heave-pitch: r = {heave_pitch.attrs['pearson_r']:.3f} ({heave_pitch.attrs['n_samples']} pairs) -> {args.output}")
    return 0


# -- events (the checkpoint) -----------------------------------------------------------------------


@_command
def cmd_events(args: argparse.Namespace) -> int:
    from fowt import store
    from fowt.analysis.events import EventCriteria, criteria_table, detect_events, normal_levels

    spec = _json_arg("--spec-json", args.spec_json)
    criteria = EventCriteria.from_mapping(spec.get("criteria"))
    top_k = int(spec["top_k"])
    ensemble = store.open_ensemble(args.ensemble)
    started = time.perf_counter()
    levels = normal_levels(ensemble, criteria)
    table = detect_events(ensemble, criteria, top_k=top_k, levels=levels)
    table[EVENT_ID_COLUMN] = [
        event_id(row.category, row.trial, row.start_s, row.end_s) for row in table.itertuples(index=False)
    ]
    if table[EVENT_ID_COLUMN].duplicated().any():  # pragma: no cover - regions of one category are disjoint
        raise FowtInputError("events: two events share an id (category, trial and window)")
    provenance = _provenance("events", spec, ensemble)
    store.write_text_atomic(
        args.criteria,
        _json_text({**provenance, "top_k": top_k, "criteria": criteria.to_dict(),
                    "criteria_table": criteria_table(criteria).to_dict("records")}),
    )
    store.write_text_atomic(args.levels, _json_text({**provenance, "levels": levels.to_dict()}))
    store.write_text_atomic(args.output, table.to_csv(index=False))
    counts = table["category"].value_counts().to_dict() if len(table) else {}
    _log(f"events: {len(table)} flagged (top {top_k} per category: {counts}) in {time.perf_counter() - started:.1f} s "
         f"-> {args.output}")
    return 0


def _read_events_frame(path: str | os.PathLike) -> Any:
    import pandas as pd

    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise FowtInputError(f"events: cannot read {path} ({exc})") from None
    if EVENT_ID_COLUMN not in table.columns:
        raise FowtInputError(f"events: {path} has no {EVENT_ID_COLUMN!r} column; run `fowt events` again")
    return table


@_command
def cmd_event_figures(args: argparse.Namespace) -> int:
    import numpy as np

    from fowt import store
    from fowt.figures.events import plot_event

    table = _read_events_frame(args.events)
    ensemble = store.open_ensemble(args.ensemble)
    bands = store.open_store(args.bands).load()
    have = np.asarray(bands["percentile"].values, dtype=float)
    missing = [p for p in EVENT_FIGURE_PERCENTILES if not np.isclose(have, p, rtol=0, atol=1e-9).any()]
    if missing:
        _log(f"event figures: warning: the bands lack the percentiles {missing}; their bands are not drawn "
             "(add them to analysis.bands.percentiles)")
    with store.atomic_path(args.output_dir) as tmp:
        tmp.mkdir(parents=True)
        for row in table.to_dict("records"):
            traj = _trial_of(ensemble, row)
            plot_event(traj, bands, row, str(tmp / f"{row[EVENT_ID_COLUMN]}.png"))
    _log(f"event figures: {len(table)} -> {args.output_dir}")
    return 0


# -- per event: spectra ----------------------------------------------------------------------------


@_command
def cmd_event_spectra(args: argparse.Namespace) -> int:
    import xarray as xr

    from fowt import store
    from fowt.analysis.reruns import SimulationSetup
    from fowt.analysis.spectra import event_spectra, find_calm_window
    from fowt.figures.events import plot_spectra

    event = _event_from_json(args.event_json)
    spec = _json_arg("--spec-json", args.spec_json)
    ensemble = store.open_ensemble(args.ensemble)
    traj = _trial_of(ensemble, event)
    event = {**event, "wind_seed": int(traj["wind_seed"].values[0]), "wave_seed": int(traj["wave_seed"].values[0])}
    attrs = {**_provenance("spectra", spec, ensemble), **_event_attrs(event)}
    window = (float(event["start_s"]), float(event["end_s"]))
    title = f"Trial {event['trial']}: {event['category']} {window[0]:g}–{window[1]:g} s"
    try:
        calm = find_calm_window(traj, window)
    except FowtInputError as exc:
        reason = " ".join(str(exc).split())
        write_netcdf_atomic(xr.Dataset(), args.output, attrs={**attrs, "status": SKIPPED, "reason": reason})
        _note_figure(args.figure, f"{title}: no spectra", f"Skipped: {reason}.")
        _log(f"event spectra: {event.get(EVENT_ID_COLUMN)} skipped ({reason})")
        return 0
    setup = SimulationSetup.from_attrs(ensemble.attrs)
    ds = event_spectra(event, setup, calm_window=calm, max_frequency_hz=float(spec.get("max_frequency_hz", 1.0)))
    ds = _cf(
        ds,
        {
            "window_start_s": {"long_name": "start of the window (output time)"},
            "window_end_s": {"long_name": "end of the window (output time)"},
        },
        "spectra",
    )
    write_netcdf_atomic(ds, args.output, attrs={**attrs, "status": "ok", "reason": ""})
    plot_spectra(ds, args.figure, title=f"{title}: spectra of the anomalous and a calm window")
    _log(f"event spectra: {event.get(EVENT_ID_COLUMN)} calm {calm[0]:g}–{calm[1]:g} s, "
         f"r(wind) {float(ds['wind_spectral_correlation']):.2f}, r(waves) {float(ds['wave_spectral_correlation']):.2f}")
    return 0


# -- per event: controlled re-runs and the verdict -------------------------------------------------


RERUN_COORDS_CF: dict[str, dict[str, str]] = {
    "realization": {"units": "1", "long_name": "re-run realization number within its family"},
    "wind_seed": {"units": "1", "long_name": "seed of the re-run's wind stream (0: constant wind)"},
    "wave_seed": {"units": "1", "long_name": "seed of the re-run's wave stream (0: still water)"},
}


@_command
def cmd_event_reruns(args: argparse.Namespace) -> int:
    from fowt import store
    from fowt.analysis.reruns import FAMILIES, SimulationSetup, VerdictRule, event_verdict, run_reruns
    from fowt.figures.events import plot_reruns

    event = _event_from_json(args.event_json)
    spec = _json_arg("--spec-json", args.spec_json)
    rule = VerdictRule(**spec.get("verdict", {}))
    realizations = int(spec["realizations"])
    ensemble = store.open_ensemble(args.ensemble)
    stored = _trial_of(ensemble, event)
    event = {**event, "wind_seed": int(stored["wind_seed"].values[0]), "wave_seed": int(stored["wave_seed"].values[0])}
    rotor = _load_rotor(args.rotor_table, ensemble.attrs.get("rotor_table_sha256"))
    setup = SimulationSetup.from_attrs(ensemble.attrs, rotor)
    started = time.perf_counter()
    families = run_reruns(event, setup, realizations, original=stored, threads=args.threads)
    elapsed = time.perf_counter() - started
    label, numbers = event_verdict(families, original=stored, rule=rule)
    attrs = {**_provenance("reruns", spec, ensemble), **_event_attrs(event), "verdict": label,
             "reason": numbers.get("reason", "")}
    out_dir = Path(args.output_dir)
    for family in FAMILIES:
        ds = _cf(families[family], RERUN_COORDS_CF, "reruns")
        write_netcdf_atomic(ds, out_dir / f"{family}.nc", attrs=attrs)
    reproduction = json.loads(families["original"].attrs.get("reproduction_max_abs_diff", "{}"))
    document = {
        **attrs,
        "label": label,
        "event": {k: event[k] for k in (EVENT_ID_COLUMN, "trial", "category", "start_s", "end_s", "wind_seed", "wave_seed")
                  if k in event},
        "realizations": realizations,
        "reproduction_max_abs_diff": reproduction,
        "numbers": numbers,
    }
    store.write_text_atomic(args.verdict, _json_text(document))
    plot_reruns(stored, families, (float(event["start_s"]), float(event["end_s"])), args.figure, verdict=(label, numbers))
    _log(f"event re-runs: {event.get(EVENT_ID_COLUMN)}: {sum(ds.sizes['realization'] for ds in families.values())} "
         f"trajectories in {elapsed:.1f} s; verdict {label} ({numbers.get('reason')})")
    return 0


# -- the stores over all events (what the dashboard reads) ------------------------------------------


def _event_lookup(table: Any) -> dict[str, dict[str, Any]]:
    return {str(row[EVENT_ID_COLUMN]): row for row in table.to_dict("records")}


def _link_figures(pairs: Sequence[tuple[Path, str]], output_dir: str | os.PathLike) -> None:
    """A folder of ``<name>`` files hard-linked (or copied) from the per-event figures, written atomically."""
    import shutil

    from fowt.store import atomic_path

    with atomic_path(output_dir) as tmp:
        tmp.mkdir(parents=True)
        for source, name in pairs:
            try:
                os.link(source, tmp / name)
            except OSError:
                shutil.copyfile(source, tmp / name)


def _asset(key: str, href: str, media: str, roles: Sequence[str], title: str) -> dict[str, Any]:
    return {"key": key, "href": href, "media_type": media, "roles": list(roles), "title": title}


def _gather_provenance(product: str, args: argparse.Namespace) -> dict[str, Any]:
    """A gathered store's provenance: its settings, and the ensemble's provenance via the detection's."""
    spec = _json_arg("--spec-json", args.spec_json)
    attrs = _provenance(product, spec)
    detection = _read_json("--criteria", args.criteria)
    for key in ("source_config_hash", "seed_root", "physics_preset", "physics_switches", "rotor_table",
                "rotor_table_sha256", "rotor_table_license", "n_trials"):
        if key in detection:
            attrs[key] = detection[key]
    attrs["events_stage_hash"] = detection.get("stage_hash", "")
    return attrs


def _results_relative(path: str | os.PathLike, results: str | os.PathLike) -> str:
    return Path(os.path.relpath(Path(path).resolve(), Path(results).resolve())).as_posix()


@_command
def cmd_spectra_store(args: argparse.Namespace) -> int:
    import numpy as np
    import xarray as xr


    table = _read_events_frame(args.events)
    lookup = _event_lookup(table)
    results = Path(args.output).parent
    parts, skipped, figures, assets = [], {}, [], []
    for path in map(Path, args.spectra):
        identifier = path.parent.name
        row = lookup.get(identifier)
        if row is None:
            raise FowtInputError(f"spectra: {path} belongs to no event of {args.events}")
        figure = path.with_name("spectra.png")
        figures.append((figure, f"{identifier}.png"))
        figure_href = f"{Path(args.figures_dir).name}/{identifier}.png"
        assets.append(_asset(f"figure-{identifier}", f"figures/{figure_href}", "image/png", ["overview"],
                             f"Spectra: {identifier}"))
        assets.append(_asset(f"source-{identifier}", _results_relative(path, results), "application/netcdf",
                             ["data", "source"], f"Spectra of event {identifier}"))
        ds = _open_netcdf(path)
        if ds.attrs.get("status") == SKIPPED:
            skipped[identifier] = str(ds.attrs.get("reason", ""))
            continue
        freq = np.asarray(ds["frequency"].values)
        ds = ds.drop_vars("frequency").rename_dims({"frequency": "bin"})
        ds = ds.assign_coords(bin=np.arange(freq.size), frequency=("bin", freq, {"units": "Hz", "long_name": "frequency"}))
        parts.append((identifier, row, ds))
    n_bins = max((ds.sizes["bin"] for _, _, ds in parts), default=0)
    stacked = []
    for index, (identifier, row, ds) in enumerate(parts):
        ds = ds.reindex(bin=np.arange(n_bins))
        ds["frequency"].attrs.update(units="Hz", long_name="frequency (NaN past the event's last bin)")
        keep = {k: ds.attrs[k] for k in ("band_hz", "dt_s", "remove_mean", "layout") if k in ds.attrs}
        ds.attrs = keep
        ds = ds.reset_coords("frequency").expand_dims(event=[index]).assign_coords(
            event_id=("event", [identifier]),
            trial=("event", [int(row["trial"])], {"units": "1", "long_name": "trial number"}),
            category=("event", [str(row["category"])]),
            rank=("event", [int(row["rank"])], {"units": "1", "long_name": "rank of the event in its category"}),
            start_s=("event", [float(row["start_s"])], {"units": "s", "long_name": "start of the event window"}),
            end_s=("event", [float(row["end_s"])], {"units": "s", "long_name": "end of the event window"}),
        )
        stacked.append(ds)
    if stacked:
        out = xr.concat(stacked, dim="event", coords="different", compat="equals", combine_attrs="drop_conflicts")
    else:
        out = xr.Dataset(coords={"event": ("event", np.zeros(0, dtype=np.int64))})
    if "frequency" in out.data_vars:
        out = out.set_coords("frequency")
    out["event"].attrs.update(units="1", long_name="event index in this store")
    if "bin" in out.coords or "bin" in out.dims:
        out = out.assign_coords(bin=("bin", np.arange(out.sizes["bin"]), {"units": "1", "long_name": "frequency bin index"}))
    out = _cf(out, {}, "spectra")
    attrs = {
        **_gather_provenance("spectra", args),
        "n_events": len(stacked),
        "skipped": json.dumps(skipped, sort_keys=True),
        "layout": "wind_amplitude/wave_amplitude(event, window, bin), frequency(event, bin) (NaN-padded), "
                  "window_start_s/window_end_s/wind_peak_hz/wave_peak_hz(event, window), "
                  "wind/wave_spectral_correlation(event); event coords event_id, trial, category, rank, start_s, end_s",
        "fowt_assets": json.dumps(assets),
    }
    _write_store(out, args.output, attrs)
    _link_figures(figures, args.figures_dir)
    _log(f"spectra: {len(stacked)} events, {len(skipped)} skipped -> {args.output}")
    return 0


@_command
def cmd_reruns_store(args: argparse.Namespace) -> int:
    import numpy as np
    import xarray as xr

    from fowt import store
    from fowt.analysis.reruns import FAMILIES, summary_table, verdict_table

    table = _read_events_frame(args.events)
    lookup = _event_lookup(table)
    results = Path(args.output).parent
    runs, records, figures, assets = [], [], [], []
    variable = str(_json_arg("--spec-json", args.spec_json).get("verdict", {}).get("variable", "pitch_rate"))
    for path in map(Path, args.verdicts):
        identifier = path.parent.name
        row = lookup.get(identifier)
        if row is None:
            raise FowtInputError(f"re-runs: {path} belongs to no event of {args.events}")
        document = _read_json("verdict", path)
        numbers = dict(document.get("numbers", {}))
        label = str(document.get("label", numbers.get("label", "mixed")))
        reason = str(numbers.get("reason", ""))
        records.append({
            EVENT_ID_COLUMN: identifier, "trial": int(row["trial"]), "category": str(row["category"]),
            "rank": int(row["rank"]), "start_s": float(row["start_s"]), "end_s": float(row["end_s"]),
            "score": float(row["score"]), **numbers, "label": label,
            "reproduction_max_abs_diff_pitch": document.get("reproduction_max_abs_diff", {}).get("pitch", np.nan),
        })
        figures.append((path.with_name("reruns.png"), f"{identifier}.png"))
        assets.append(_asset(f"figure-{identifier}", f"figures/{Path(args.figures_dir).name}/{identifier}.png",
                             "image/png", ["overview"], f"Re-runs: {identifier}"))
        assets.append(_asset(f"verdict-{identifier}", _results_relative(path, results), "application/json",
                             ["metadata"], f"Verdict of event {identifier}"))
        for family in FAMILIES:
            source = path.parent / "reruns" / f"{family}.nc"
            assets.append(_asset(f"source-{identifier}-{family}", _results_relative(source, results),
                                 "application/netcdf", ["data", "source"], f"Re-runs {family} of event {identifier}"))
            ds = _open_netcdf(source)
            n = ds.sizes["realization"]
            ds = ds.rename_dims({"realization": "run"}).drop_vars("realization").assign_coords(
                realization=("run", ds["realization"].values, RERUN_COORDS_CF["realization"]),
                family=("run", [family] * n),
                event_id=("run", [identifier] * n),
                trial=("run", np.full(n, int(row["trial"]), dtype=np.int64), {"units": "1", "long_name": "trial number of the event"}),
                category=("run", [str(row["category"])] * n),
                rank=("run", np.full(n, int(row["rank"]), dtype=np.int64), {"units": "1", "long_name": "rank of the event in its category"}),
                label=("run", [label] * n),
                reason=("run", [reason] * n),
            )
            ds.attrs = {}
            runs.append(ds)
    if runs:
        out = xr.concat(runs, dim="run", coords="different", compat="equals", join="exact", combine_attrs="override")
        out.attrs = {}
    else:
        out = xr.Dataset(coords={"run": ("run", np.zeros(0, dtype=np.int64))})
    out = out.assign_coords(run=("run", np.arange(out.sizes["run"]), {"units": "1", "long_name": "re-run index in this store"}))
    for name in list(out.data_vars):  # float32 like the ensemble (the per-event files keep float64)
        if out[name].dtype == np.float64 and "time" in out[name].dims:
            out[name] = out[name].astype(np.float32)
    out = _cf(out, {}, "reruns")
    attrs = {
        **_gather_provenance("reruns", args),
        "variable": variable,
        "n_events": len(records),
        "layout": "output variables (run, time); run coords family, realization, wind_seed, wave_seed, wind_input, "
                  "wave_input, event_id, trial, category, rank, label, reason",
        "fowt_assets": json.dumps(assets),
    }
    _write_store(out, args.output, attrs)
    verdicts = verdict_table(records) if records else _empty_verdicts()
    store.write_text_atomic(args.verdict_table, verdicts.to_csv(index=False))
    summary = summary_table(records) if records else summary_table([])
    store.write_text_atomic(args.summary, summary.to_csv(index=False))
    _link_figures(figures, args.figures_dir)
    if records:
        top = summary.iloc[0]
        _log(f"re-runs: {len(records)} events; the paper's conclusion holds for {int(top['paper_conclusion_holds'])} "
             f"of {int(top['n_events'])} -> {args.output}")
    else:
        _log(f"re-runs: no events to re-run -> {args.output}")
    return 0


def _empty_verdicts() -> Any:
    import pandas as pd

    return pd.DataFrame(columns=[EVENT_ID_COLUMN, "trial", "category", "rank", "start_s", "end_s", "label", "reason"])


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
    p.add_argument("--configfile", nargs="+", metavar="FILE", help="config files merged on top of the full study's config (config/config.yaml)")
    p.add_argument("--config", nargs="+", metavar="KEY=VALUE", help="overrides, e.g. n_trials=40 run.duration_s=100")
    p.add_argument("--schema", metavar="FILE", help="JSON schema (default: the one shipped with fowt)")
    p.add_argument("--json", action="store_true", help="also print the resolved study as JSON")

    p = add("seeds", cmd_seeds, "Write the per-trial seed table (trial, wind_seed, wave_seed) as CSV.")
    p.add_argument("--seed-root", type=int, required=True)
    p.add_argument("--n-trials", type=int, required=True)
    p.add_argument("--output", required=True)

    p = add("rotor-table", cmd_rotor_table, "Copy the configured rotor table into the results (content-addressed).")
    p.add_argument("--source", required=True, help="a bundled table's name (aerodyn, rosco) or a path")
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

    p = add("extremes", cmd_extremes, "Per-trial extremes, the co-occurrence table and GEV fits with bootstrap intervals.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--spec-json", required=True, help="variables, n_boot, seed, return_periods, confidence")
    p.add_argument("--output", required=True, help="the per-trial extremes store (.zarr)")
    p.add_argument("--gev", required=True, help="GEV table (.csv), one row per variable and kind")
    p.add_argument("--cooccurrence", required=True, help="co-occurrence table (.csv)")
    p.add_argument("--figures-dir", required=True, help="folder of <variable>_<max|min>.png figures (written whole)")

    p = add("heave-pitch", cmd_heave_pitch, "Heave-pitch binned scatter both ways and conditional PDFs.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--spec-json", required=True, help="bins, stride, pdf_bins, pdf_mode, tail")
    p.add_argument("--output", required=True, help="pitch binned by heave (.zarr)")
    p.add_argument("--swapped", required=True, help="heave binned by pitch (.zarr)")
    p.add_argument("--pdfs", required=True, help="conditional PDFs (.zarr)")
    p.add_argument("--figure")

    p = add("events", cmd_events, "Flag and classify events (at most top_k per category): the events table.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--spec-json", required=True, help="top_k and criteria (fowt.analysis.events.EventCriteria fields)")
    p.add_argument("--output", required=True, help="the events table (.csv)")
    p.add_argument("--criteria", required=True, help="the criteria used (.json)")
    p.add_argument("--levels", required=True, help="the pooled normal levels (.json)")

    p = add("event-figures", cmd_event_figures, "One figure per flagged event: its trial against the ensemble bands.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--bands", required=True, help="the bands store (results/bands.zarr)")
    p.add_argument("--events", required=True, help="the events table")
    p.add_argument("--output-dir", required=True, help="folder of <event_id>.png figures (written whole)")

    p = add("event-spectra", cmd_event_spectra, "Wind and wave spectra of one event's window against a calm window.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--event-json", required=True, help="the event (trial, category, start_s, end_s, seeds)")
    p.add_argument("--spec-json", required=True, help="max_frequency_hz")
    p.add_argument("--output", required=True, help="the spectra (.nc; a note when there is no calm window)")
    p.add_argument("--figure", required=True)

    p = add("event-reruns", cmd_event_reruns, "Controlled re-runs of one event (every family, one batch) and their verdict.")
    p.add_argument("--ensemble", required=True)
    p.add_argument("--rotor-table", required=True, help="the ensemble's rotor table (its SHA-256 is checked)")
    p.add_argument("--event-json", required=True)
    p.add_argument("--spec-json", required=True, help="realizations and verdict (fowt.analysis.reruns.VerdictRule fields)")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--output-dir", required=True, help="folder of <family>.nc files")
    p.add_argument("--verdict", required=True, help="the verdict (.json)")
    p.add_argument("--figure", required=True)

    p = add("spectra-store", cmd_spectra_store, "Gather the events' spectra into one store (and their figures into one folder).")
    p.add_argument("--events", required=True)
    p.add_argument("--criteria", required=True, help="the detection's criteria.json (provenance)")
    p.add_argument("--spec-json", required=True, help="the spectra settings (provenance)")
    p.add_argument("--output", required=True, help="results/spectra.zarr")
    p.add_argument("--figures-dir", required=True)
    p.add_argument("spectra", nargs="*", help="per-event spectra.nc files (their figure is the spectra.png beside each)")

    p = add("reruns-store", cmd_reruns_store, "Gather the events' re-runs and verdicts: store, verdict table, summary.")
    p.add_argument("--events", required=True)
    p.add_argument("--criteria", required=True, help="the detection's criteria.json (provenance)")
    p.add_argument("--spec-json", required=True, help="the re-run settings (provenance)")
    p.add_argument("--output", required=True, help="results/reruns.zarr")
    p.add_argument("--verdict-table", required=True, help="one row per event (.csv)")
    p.add_argument("--summary", required=True, help="how often the paper's conclusion holds (.csv)")
    p.add_argument("--figures-dir", required=True)
    p.add_argument("verdicts", nargs="*", help="per-event verdict.json files (their re-runs are in reruns/ beside each)")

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
    """Run one stage command (``python -m fowt.pipeline.stages COMMAND ...``)."""
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
