"""Zarr v3 stores and netCDF files of the pipeline: atomic writes, the ensemble over all blocks, opening results.

Layout of a results folder (see docs/pipeline.md for the whole map)::

    results/blocks/<simhash>/trials-0000000-0000250.zarr   one simulation block (trials 0..249)
    results/ensemble.zarr                                   every trial, chunked as the blocks
    results/bands.zarr, distributions.zarr, ...             analysis products

Every store is Zarr v3 with consolidated metadata (so it opens over plain HTTP, where a folder
cannot be listed), CF ``units``/``long_name`` on every variable, and float32 on disk for the
trajectories (Blosc/zstd level 1, byte shuffle). A block's chunks are ``chunk_size`` trials ×
``time_chunk`` output samples: whole trials for the per-trial reads, a range of times for the
one pass over every trial (:mod:`fowt.analysis.ensemble_pass`).

Writes are atomic: a store is written to ``<name>.tmp-<pid>`` beside its final path and renamed
into place with :func:`os.replace` only once complete, so a reader (or a restarted pipeline)
sees either the whole store or none of it. Leftovers of killed writers are removed by the next
writer of the same path. :func:`write_atomically` is the one writer of an xarray dataset to a
``.zarr`` store or a ``.nc`` file; :func:`write_block`, :func:`write_dataset` and
:func:`write_netcdf` prepare a block, an analysis product or a per-event file for it.

xarray loads on first use (it is slow to import), so the layout constants here stay cheap to
import for the Snakefile.

The ensemble store reuses the blocks' encoded chunks: a block of ``block_size`` trials is stored
in chunks of ``chunk_size`` trials, and each full chunk file *is* a chunk of the ensemble array
(same chunk shape, same codecs), so it is hard-linked (copied when links are impossible) rather
than decoded and re-encoded. A short last chunk is re-encoded into the ensemble's edge chunk, and
so is a block written with other chunks.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fowt.checksums import has_checksums, record_checksums, verify_store
from fowt.errors import FowtInputError
from fowt.variables import VARIABLES

if TYPE_CHECKING:
    import xarray as xr

ENSEMBLE_STORE = "ensemble.zarr"
BLOCKS_DIR = "blocks"
BLOCK_NAME = "trials-{start:07d}-{stop:07d}.zarr"
TRIAL_DIM = "trial"
TIME_DIM = "time"
SEED_COORDS = ("wind_seed", "wave_seed")
ON_DISK_DTYPE = "float32"


def _compressors() -> list[Any]:
    from zarr.codecs import BloscCodec

    # Level 1: the trajectories' mantissas barely compress (ratio 1.22 against level 5's 1.30), and
    # level 5 encoded at 1.4 ms per trial against level 1's 0.3 ms; decoding costs the same.
    return [BloscCodec(cname="zstd", clevel=1, shuffle="shuffle")]


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence zarr's notes that consolidated metadata and fixed-width strings are not (yet) in the v3 spec."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
        warnings.filterwarnings("ignore", message=r".*does not have a Zarr V3 specification.*")
        yield


# ----------------------------------------------------------------------------------------------
# Paths
# ----------------------------------------------------------------------------------------------


def block_name(start: int, stop: int) -> str:
    return BLOCK_NAME.format(start=start, stop=stop)


def block_path(results: str | os.PathLike, simulation_hash: str, start: int, stop: int) -> Path:
    """``<results>/blocks/<simhash>/trials-<start>-<stop>.zarr`` (stop exclusive)."""
    return Path(results) / BLOCKS_DIR / simulation_hash / block_name(start, stop)


# ----------------------------------------------------------------------------------------------
# Atomic writes
# ----------------------------------------------------------------------------------------------


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Delete ``<path>.tmp-<pid>`` leftovers of writers that are no longer running."""
    path = Path(path)
    removed = []
    if not path.parent.is_dir():
        return removed
    for candidate in path.parent.glob(f"{path.name}.tmp-*"):
        suffix = candidate.name.rsplit(".tmp-", 1)[-1]
        pid = int(suffix) if suffix.isdigit() else -1
        if pid == os.getpid() or pid < 0 or not _pid_alive(pid):
            _remove(candidate)
            removed.append(candidate)
    return removed


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink()


#: The attribute that marks a store or netCDF file as fowt's (value "fowt"): only such outputs are replaced.
WRITER_ATTR = "created_by"
WRITER = "fowt"
#: The file that marks a folder of other outputs (figures, per-event files) as fowt's.
FOLDER_MARKER = ".fowt"


def _attributes_of(path: Path) -> Mapping[str, Any]:
    """The root attributes of the Zarr store or netCDF file at ``path`` (empty if it is neither)."""
    try:
        if path.is_dir():
            document = json.loads((path / "zarr.json").read_text(encoding="utf-8"))
            return document.get("attributes") or {}
        if path.suffix == ".nc":
            import netCDF4

            with netCDF4.Dataset(path, "r") as handle:
                return {name: handle.getncattr(name) for name in handle.ncattrs()}
    except (OSError, ValueError, AttributeError, RuntimeError):
        pass
    return {}


def written_by_fowt(path: str | os.PathLike) -> bool:
    """Whether ``path`` is an output fowt wrote: a store or netCDF file with the writer attribute (or a
    fowt version), a folder with the folder marker, or a plain file of another kind (a table, a figure:
    their formats carry no attributes)."""
    path = Path(path)
    if path.is_symlink():
        return False
    if path.is_dir() and (path / FOLDER_MARKER).is_file():
        return True
    if path.is_dir() or path.suffix == ".nc":
        attrs = _attributes_of(path)
        return attrs.get(WRITER_ATTR) == WRITER or "fowt_version" in attrs
    return path.is_file()


def check_destination(path: str | os.PathLike, *, overwrite: bool = True) -> None:
    """Raise a one-line :class:`FowtInputError` unless an output may be written at ``path``.

    Nothing is ever written through a symbolic link or over anything fowt did not write; an output
    fowt wrote is replaced only when ``overwrite``. The folder must be creatable and writable.
    """
    path = Path(path)
    if path.is_symlink():
        raise FowtInputError(f"{path}: is a symbolic link; fowt never writes through one (remove it or choose another name)")
    for parent in path.parents:
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                raise FowtInputError(f"{path}: cannot be written; {parent} is a file, not a folder")
            break
    if path.is_dir() and not any(path.iterdir()):
        return
    if path.exists():
        if not written_by_fowt(path) or (path.suffix == ".zarr" and not path.is_dir()):  # fowt's stores are folders
            kind = "folder" if path.is_dir() else "file"
            raise FowtInputError(
                f"{path}: a {kind} fowt did not write is there; it is left as it is (choose another name, or remove it)"
            )
        if not overwrite:
            raise FowtInputError(f"{path}: exists; replacing an output must be asked for (--overwrite)")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary sibling of ``path`` to write; move it onto ``path`` if the body succeeds.

    The temporary is ``<path>.tmp-<pid>``; on an exception it is deleted and ``path`` is left as
    it was. A complete output replaces an existing one only if fowt wrote it and ``overwrite``
    (:func:`check_destination`; the old one is removed afterwards). A folder written here gets the
    folder marker unless it is a Zarr store (whose attributes mark it).
    """
    path = Path(path)
    check_destination(path, overwrite=overwrite)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path)
        tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
        _remove(tmp)
        tmp.touch()
        tmp.unlink()
    except OSError as exc:
        raise FowtInputError(f"{path}: cannot be written here ({exc.strerror or exc})") from None
    try:
        yield tmp
    except BaseException:
        _remove(tmp)
        raise
    old = path.with_name(f"{path.name}.old-{os.getpid()}")
    try:
        if tmp.is_dir() and not (tmp / "zarr.json").exists():
            (tmp / FOLDER_MARKER).write_text("written by fowt\n", encoding="utf-8")
        if path.is_dir() and any(path.iterdir()):  # rename(2) cannot replace a non-empty directory: move it aside
            _remove(old)
            os.replace(path, old)
        elif path.is_dir():
            path.rmdir()
        os.replace(tmp, path)
    except OSError as exc:  # e.g. a folder onto a file: the temporary goes, what was there stays
        _remove(tmp)
        if old.exists() and not path.exists():
            os.replace(old, path)
        raise FowtInputError(f"{path}: cannot be replaced ({exc.strerror or exc}); it is left as it is") from None
    _remove(old)
    _fsync_dir(path.parent)


def _fsync_dir(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_text_atomic(path: str | os.PathLike, text: str, *, overwrite: bool = True) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (replacing a plain file only when ``overwrite``)."""
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def write_atomically(
    ds: xr.Dataset, path: str | os.PathLike, *, encoding: Mapping[str, Any] | None = None, overwrite: bool = True
) -> Path:
    """Write ``ds`` to ``path`` atomically: a ``.zarr`` store (Zarr v3, consolidated metadata) or a
    ``.nc`` file (netCDF-4), with xarray's per-variable ``encoding`` and the writer attribute.

    The dataset is written to a temporary sibling (:func:`atomic_path`) and renamed onto ``path``
    once complete, so a crash never leaves a partial output under the final name. An existing
    output is replaced only if fowt wrote it and ``overwrite`` (:func:`check_destination`).
    """
    path = Path(path)
    if path.suffix not in (".zarr", ".nc"):
        raise FowtInputError(f"{path}: not a dataset file name; use .zarr (Zarr v3) or .nc (netCDF-4)")
    ds = ds.copy(deep=False)
    ds.attrs = {**ds.attrs, WRITER_ATTR: WRITER}
    with atomic_path(path, overwrite=overwrite) as tmp, _quiet():
        if path.suffix == ".zarr":
            ds.to_zarr(tmp, mode="w-", zarr_format=3, consolidated=True, encoding=encoding)
            record_checksums(tmp)
        else:
            ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
    return path


# ----------------------------------------------------------------------------------------------
# Writing stores
# ----------------------------------------------------------------------------------------------


def _check_cf(ds: xr.Dataset) -> None:
    for name, var in ds.variables.items():
        if name == TRIAL_DIM:
            var.attrs.setdefault("long_name", "trial number")
            var.attrs.setdefault("units", "1")
        if "long_name" not in var.attrs:
            raise FowtInputError(f"dataset: variable {name!r} has no long_name attribute; every variable needs CF units and long_name")
        if "units" not in var.attrs and np.issubdtype(var.dtype, np.floating):
            raise FowtInputError(f"dataset: variable {name!r} has no units attribute; every variable needs CF units and long_name")
        if "units" not in var.attrs:
            var.attrs["units"] = "1"


def _json_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Attributes as JSON-representable values (Zarr v3 attributes are JSON)."""
    out: dict[str, Any] = {}
    for key, value in attrs.items():
        if isinstance(value, np.generic):
            value = value.item()
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, tuple):
            value = list(value)
        elif isinstance(value, Path):
            value = str(value)
        elif isinstance(value, Mapping):
            value = json.dumps(value, sort_keys=True)
        out[str(key)] = value
    return out


def as_stored(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with its (trial, time) variables in the on-disk dtype (float32), as a block stores them:
    a block job holds its simulated batches in it until it writes them."""
    return ds.assign({name: var.astype(ON_DISK_DTYPE) for name, var in ds.data_vars.items()
                      if var.dims == (TRIAL_DIM, TIME_DIM) and np.issubdtype(var.dtype, np.floating)})


def prepare_block(ds: xr.Dataset, attrs: Mapping[str, Any] | None = None, chunk_trials: int | None = None,
                  chunk_times: int | None = None) -> tuple[xr.Dataset, dict[str, Any]]:
    """The dataset to store for a block (seeds as coordinates, CF checked) and its Zarr encoding:
    chunks of ``chunk_trials`` trials × ``chunk_times`` time samples (default: the whole block × all times)."""
    ds = ds.copy()
    seeds = [name for name in SEED_COORDS if name in ds.data_vars]
    if seeds:
        ds = ds.set_coords(seeds)
    for name in SEED_COORDS:
        if name in ds.coords:
            ds[name].attrs.setdefault("units", "1")
    ds.attrs = _json_attrs({**ds.attrs, **(attrs or {})})
    _check_cf(ds)
    n_trials = int(ds.sizes[TRIAL_DIM])
    n_time = int(ds.sizes[TIME_DIM])
    encoding: dict[str, Any] = {}
    for name, var in ds.data_vars.items():
        if var.dims == (TRIAL_DIM, TIME_DIM):
            encoding[name] = {
                "dtype": ON_DISK_DTYPE,
                "chunks": (max(1, min(n_trials, chunk_trials or n_trials)), max(1, min(n_time, chunk_times or n_time))),
                "compressors": _compressors(),
            }
    return ds, encoding


def write_block(ds: xr.Dataset, path: str | os.PathLike, attrs: Mapping[str, Any] | None = None,
                chunk_trials: int | None = None, chunk_times: int | None = None) -> Path:
    """Write one simulation block atomically, all its trials at once (:func:`block_writer`)."""
    with block_writer(path, attrs, chunk_trials, chunk_times) as append:
        append(ds)
    return Path(path)


@contextlib.contextmanager
def block_writer(path: str | os.PathLike, attrs: Mapping[str, Any] | None = None, chunk_trials: int | None = None,
                 chunk_times: int | None = None) -> Iterator[Callable[[xr.Dataset], None]]:
    """Write a block batch by batch: yields ``append(ds)`` for consecutive batches of its trials.

    Whole chunks of ``chunk_trials`` trials (float32, ``chunk_times`` samples long) go to the temporary store as soon as the
    batches fill them, so a job holds at most a batch and a chunk whatever its block's size (``None``:
    one chunk, written at the end). The store gets the diverged trials of all batches, is
    consolidated, checksummed and renamed onto ``path`` when the body ends, deleted if it fails."""
    import xarray as xr
    import zarr

    pending: list[xr.Dataset] = []
    diverged: list[dict[str, Any]] = []

    def flush(tmp: Path, n_trials: int) -> None:
        whole = pending[0] if len(pending) == 1 else xr.concat(
            pending, dim=TRIAL_DIM, data_vars="minimal", coords="minimal", compat="equals", combine_attrs="override")
        pending[:] = [whole.isel({TRIAL_DIM: slice(n_trials, None)})] if n_trials < whole.sizes[TRIAL_DIM] else []
        prepared, encoding = prepare_block(whole.isel({TRIAL_DIM: slice(0, n_trials)}), attrs, chunk_trials, chunk_times)
        prepared.attrs = {**{k: v for k, v in prepared.attrs.items() if k != DIVERGED_ATTR}, WRITER_ATTR: WRITER}
        with _quiet():
            if tmp.exists():
                prepared.to_zarr(tmp, append_dim=TRIAL_DIM, zarr_format=3, consolidated=False)
            else:
                prepared.to_zarr(tmp, mode="w-", zarr_format=3, consolidated=False, encoding=encoding)

    with atomic_path(path) as tmp:
        def append(ds: xr.Dataset) -> None:
            if TRIAL_DIM not in ds.dims or TIME_DIM not in ds.dims:
                raise FowtInputError(f"block: dataset needs dims ({TRIAL_DIM}, {TIME_DIM}); it has {tuple(ds.dims)}")
            diverged.extend(diverged_trials(ds.attrs))
            pending.append(as_stored(ds))
            held = sum(part.sizes[TRIAL_DIM] for part in pending)
            if chunk_trials and held >= chunk_trials:
                flush(tmp, held - held % chunk_trials)

        yield append
        if pending:
            flush(tmp, sum(part.sizes[TRIAL_DIM] for part in pending))
        if not tmp.exists():
            raise FowtInputError(f"block: {path} would hold no trials; give it at least one")
        if diverged:
            zarr.open_group(tmp, mode="r+", zarr_format=3).attrs[DIVERGED_ATTR] = diverged
        with _quiet():
            zarr.consolidate_metadata(tmp, zarr_format=3)
        record_checksums(tmp)


def write_dataset(ds: xr.Dataset, path: str | os.PathLike, attrs: Mapping[str, Any] | None = None) -> Path:
    """Write an analysis product atomically (Zarr v3, compressed, consolidated); dtypes are kept."""
    ds = ds.copy()
    ds.attrs = _json_attrs({**ds.attrs, **(attrs or {})})
    for var in ds.variables.values():
        var.attrs.update(_json_attrs(var.attrs))
        var.encoding.pop("chunks", None)
        var.encoding.pop("preferred_chunks", None)
    encoding = {
        name: {"compressors": _compressors()}
        for name, var in ds.variables.items()
        if np.issubdtype(var.dtype, np.number) and var.ndim > 0
    }
    return write_atomically(ds, path, encoding=encoding)


def _netcdf_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Attributes netCDF can hold: strings and numbers (mappings and lists of strings as JSON, booleans as 0/1)."""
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


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike, attrs: Mapping[str, Any] | None = None) -> Path:
    """Write a per-event file atomically (netCDF-4, numeric data zlib-compressed, attributes made netCDF-safe)."""
    ds = ds.copy()
    ds.attrs = _netcdf_attrs({**ds.attrs, **(attrs or {})})
    for var in ds.variables.values():
        var.attrs = _netcdf_attrs(var.attrs)
        var.encoding = {}
    encoding = {
        name: {"zlib": True, "complevel": 4}
        for name, var in ds.data_vars.items()
        if var.ndim > 0 and var.dtype.kind in "fiu"
    }
    return write_atomically(ds, path, encoding=encoding)


# ----------------------------------------------------------------------------------------------
# The ensemble
# ----------------------------------------------------------------------------------------------


def _link_or_copy(source: Path, target: Path) -> None:
    """Hard-link ``source`` to ``target``, or copy it when links are not possible."""
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(source, target)
    except OSError:
        shutil.copyfile(source, target)


def build_ensemble(
    blocks: Sequence[str | os.PathLike],
    output: str | os.PathLike,
    *,
    seeds: Mapping[str, np.ndarray] | None = None,
    attrs: Mapping[str, Any] | None = None,
) -> Path:
    """One store over all ``blocks`` (in trial order), chunked as the first block is, written atomically.

    ``seeds`` (columns ``trial``, ``wind_seed``, ``wave_seed``, e.g. the seeds stage's table) are
    checked against the seeds each block recorded. Returns the output path.
    """
    import xarray as xr
    import zarr

    if not blocks:
        raise FowtInputError("ensemble: no blocks given; give at least one simulation block")
    for path in blocks:  # leftovers of writers killed before these blocks were (re)made
        remove_stale_temporaries(path)
    for path in blocks:  # a chunk is linked, not copied: a corrupted one must not enter the ensemble
        problems = verify_store(path)
        if problems:
            raise FowtInputError(f"ensemble: block {path}: {problems[0]}; delete the block and run the pipeline again")
    with _quiet():
        opened = [(Path(p), xr.open_zarr(p, consolidated=True, chunks=None)) for p in blocks]
    opened.sort(key=lambda item: int(item[1][TRIAL_DIM].values[0]) if item[1].sizes[TRIAL_DIM] else 0)
    first_path, first = opened[0]
    names = [str(n) for n, v in first.data_vars.items() if v.dims == (TRIAL_DIM, TIME_DIM)]
    time = first[TIME_DIM]
    block_size = int(first.sizes[TRIAL_DIM])
    chunk, time_chunk = map(int, zarr.open_array(first_path / names[0], mode="r", zarr_format=3).chunks)
    trials_parts = []
    for index, (path, ds) in enumerate(opened):
        if [str(n) for n, v in ds.data_vars.items() if v.dims == (TRIAL_DIM, TIME_DIM)] != names:
            raise FowtInputError(f"ensemble: block {path} has different variables from {first_path}")
        if not np.array_equal(ds[TIME_DIM].values, time.values):
            raise FowtInputError(f"ensemble: block {path} has a different time axis from {first_path}")
        if ds.attrs.get("config_hash") != first.attrs.get("config_hash"):
            raise FowtInputError(
                f"ensemble: block {path} has config_hash {ds.attrs.get('config_hash')!r}, "
                f"not {first.attrs.get('config_hash')!r}; all blocks must come from one simulation"
            )
        n = int(ds.sizes[TRIAL_DIM])
        if n > block_size or (n < block_size and index != len(opened) - 1):
            raise FowtInputError(
                f"ensemble: block {path} has {n} trials; every block but the last must have {block_size}"
            )
        trials_parts.append(ds[TRIAL_DIM].values)
    trials = np.concatenate(trials_parts).astype(np.int64)
    if np.any(np.diff(trials) <= 0):
        raise FowtInputError("ensemble: the blocks' trials overlap or are out of order; each trial must appear once")

    seed_values = {
        name: np.concatenate([ds[name].values for _, ds in opened]).astype(np.uint64)
        for name in SEED_COORDS
        if all(name in ds.coords for _, ds in opened)
    }
    if seeds is not None:
        table_trials = np.asarray(seeds["trial"], dtype=np.int64)
        index = {int(t): i for i, t in enumerate(table_trials)}
        missing = [int(t) for t in trials if int(t) not in index]
        if missing:
            raise FowtInputError(f"ensemble: trial {missing[0]} is not in the seeds table; the table must cover every trial")
        rows = np.array([index[int(t)] for t in trials], dtype=np.int64)
        for name in SEED_COORDS:
            table = np.asarray(seeds[name], dtype=np.uint64)[rows]
            if name in seed_values and not np.array_equal(seed_values[name], table):
                bad = int(trials[np.argmax(seed_values[name] != table)])
                raise FowtInputError(
                    f"ensemble: trial {bad}'s {name} in its block differs from the seeds table; "
                    "the blocks and the table must come from the same seed_root"
                )
            seed_values[name] = table

    scaffold = xr.Dataset(
        coords={TRIAL_DIM: (TRIAL_DIM, trials, dict(first[TRIAL_DIM].attrs)), TIME_DIM: time.variable},
        attrs=_json_attrs(
            {
                **{k: v for k, v in first.attrs.items() if k not in ("block_start", "block_stop", DIVERGED_ATTR)},
                **({DIVERGED_ATTR: diverged} if (diverged := [e for _, ds in opened for e in diverged_trials(ds.attrs)]) else {}),
                "n_trials": int(trials.size),
                "block_size": block_size,
                "chunk_size": chunk,
                "time_chunk": time_chunk,
                "n_blocks": len(opened),
                "blocks": [path.name for path, _ in opened],
                **(attrs or {}),
            }
        ),
    )
    for name, values in seed_values.items():
        scaffold = scaffold.assign_coords({name: (TRIAL_DIM, values, dict(first[name].attrs) if name in first.coords else {})})
    for name in scaffold.variables:
        scaffold[name].encoding = {}

    output = Path(output)
    n_time = int(time.size)
    with atomic_path(output) as tmp, _quiet():
        scaffold.to_zarr(tmp, mode="w-", zarr_format=3, consolidated=False)
        root = zarr.open_group(tmp, mode="r+", zarr_format=3)
        for name in names:
            template = zarr.open_array(first_path / name, mode="r", zarr_format=3)
            target = root.create_array(
                name,
                shape=(int(trials.size), n_time),
                chunks=(chunk, time_chunk),
                dtype=template.dtype,
                compressors=template.compressors,
                filters=template.filters,
                serializer=template.serializer,
                fill_value=template.metadata.fill_value,
                attributes=dict(template.attrs),
                dimension_names=(TRIAL_DIM, TIME_DIM),
            )
            start = 0
            for path, ds in opened:
                n = int(ds.sizes[TRIAL_DIM])
                source = zarr.open_array(path / name, mode="r", zarr_format=3)
                same_encoding = (
                    start % chunk == 0
                    and source.metadata.chunk_grid == target.metadata.chunk_grid
                    and source.metadata.codecs == target.metadata.codecs
                    and source.metadata.data_type == target.metadata.data_type
                    and _same_fill(source.metadata.fill_value, target.metadata.fill_value)
                    and source.metadata.chunk_key_encoding == target.metadata.chunk_key_encoding
                )
                for low in range(0, n, chunk) if same_encoding else ():
                    high = min(n, low + chunk)
                    if high - low < chunk:  # a short last chunk: the ensemble's edge chunk is re-encoded
                        target[start + low : start + high, :] = source[low:high, :]
                        continue
                    for column in range(-(-n_time // time_chunk)):
                        chunk_file = path / name / source.metadata.encode_chunk_key((low // chunk, column))
                        if chunk_file.is_file():  # a missing chunk file is an all-fill chunk: nothing to store
                            _link_or_copy(chunk_file, tmp / name / target.metadata.encode_chunk_key(((start + low) // chunk, column)))
                if not same_encoding:
                    target[start : start + n, :] = source[...]
                start += n
        zarr.consolidate_metadata(tmp, zarr_format=3)
        record_checksums(tmp)
        # Read back every variable's metadata and the seeds, so a broken store never gets its name.
        check = xr.open_zarr(tmp, consolidated=True, chunks=None)
        if set(names) - set(check.data_vars) or check.sizes[TRIAL_DIM] != trials.size:
            raise FowtInputError(f"ensemble: the assembled store at {tmp} is incomplete")
    return output


def _chunk_block(ds_attrs: Mapping[str, Any], problem: str) -> str:
    """The simulation block an ensemble chunk problem (``chunk <var>/c/<k>/<j> ...``) comes from, if known."""
    parts = problem.split()[1].split("/") if problem.startswith("chunk ") else []
    blocks = ds_attrs.get("blocks") or []
    if len(parts) < 3 or parts[1] != "c" or not parts[2].isdigit():
        return ""
    index = int(parts[2]) * int(ds_attrs.get("chunk_size") or 1) // int(ds_attrs.get("block_size") or 1)
    return f" (simulation block {blocks[index]})" if index < len(blocks) else ""


def discard_corrupted(stores: Sequence[str | os.PathLike]) -> list[str]:
    """Remove each of ``stores`` (fowt's own outputs, e.g. simulation blocks) that fails
    :func:`verify_store`, so that the pipeline makes it again; one line per store removed."""
    removed = []
    for store in map(Path, stores):
        if not store.is_dir() or not has_checksums(store) or not written_by_fowt(store):
            continue
        problems = verify_store(store)
        if problems:
            shutil.rmtree(store)
            removed.append(f"{store}: {problems[0]}; removed, to be made again")
    return removed


def _same_fill(a: Any, b: Any) -> bool:
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True))
    except TypeError:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))


# ----------------------------------------------------------------------------------------------
# Opening results (local folders or http(s) URLs)
# ----------------------------------------------------------------------------------------------


def _is_url(location: str) -> bool:
    return "://" in location


def join_location(results: str | os.PathLike, relative: str) -> str:
    """``relative`` (``/``-separated) inside the results folder ``results``: a path, or a URL when ``results`` is one."""
    text = os.fspath(results)
    if _is_url(text):
        return f"{text.rstrip('/')}/{relative}"
    return str(Path(text) / relative)


def product_location(results: str | os.PathLike, store_name: str) -> str:
    """The store ``store_name`` inside ``results`` (a folder or URL), or ``results`` itself if it is a ``.zarr``."""
    stripped = os.fspath(results).rstrip("/")
    if stripped.endswith(".zarr"):
        return stripped
    return join_location(results, store_name)


def open_store(location: str | os.PathLike, *, storage_options: Mapping[str, Any] | None = None, **kwargs: Any) -> xr.Dataset:
    """Open one of fowt's Zarr stores (a path or an http(s)/fsspec URL) with consolidated metadata.

    Anything else (no store there, not Zarr v3, no consolidated metadata, an unreachable URL) is a
    one-line :class:`FowtInputError` naming the location and what was expected.
    """
    import xarray as xr

    location = os.fspath(location)
    kwargs.setdefault("chunks", None)
    expected = "a Zarr v3 store with consolidated metadata, as fowt writes them"
    if not _is_url(location):
        path = Path(location)
        if not path.exists():
            raise FowtInputError(f"results: {location} does not exist; run the pipeline first (snakemake -c2)")
        if not (path / "zarr.json").is_file():
            raise FowtInputError(f"results: {location} is not a Zarr v3 store (no zarr.json); expected {expected}")
        try:
            document = json.loads((path / "zarr.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise FowtInputError(f"results: {location}/zarr.json cannot be read ({exc}); expected {expected}") from None
        if not isinstance(document, dict) or not document.get("consolidated_metadata"):
            raise FowtInputError(
                f"results: {location} has no consolidated metadata; expected {expected} "
                "(zarr.consolidate_metadata adds it)"
            )
    options = dict(storage_options or {})
    try:
        with _quiet():
            return xr.open_zarr(
                location,
                consolidated=True,
                zarr_format=3,
                storage_options=options or None,
                **kwargs,
            )
    except (FileNotFoundError, KeyError) as exc:
        raise FowtInputError(f"results: no Zarr store at {location} ({type(exc).__name__}: {exc}); expected {expected}") from None
    except ImportError as exc:
        raise FowtInputError(f"results: {location} needs {exc.name or exc} to be read (pip install 'fowt[remote]')") from None
    except Exception as exc:  # fsspec and aiohttp raise their own errors for unreachable hosts
        reason = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise FowtInputError(f"results: cannot open {location} ({type(exc).__name__}: {reason}); expected {expected}") from None


#: The attribute of a block or ensemble listing its diverged trials (fowt.simulate.exclude_diverged).
DIVERGED_ATTR = "diverged_trials"


def diverged_trials(attrs: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The ``[{"trial": id, "reason": text}, ...]`` recorded in a store's attributes (empty: none)."""
    value = attrs.get(DIVERGED_ATTR) or []
    return json.loads(value) if isinstance(value, str) else list(value)


def open_ensemble(results: str | os.PathLike, *, include_diverged: bool = False, verify: bool = True,
                  **kwargs: Any) -> xr.Dataset:
    """The ensemble of a results folder (or its URL): dims ``(trial, time)``.

    ``results`` is the folder (``results``), its URL (``http://host/results``) or the store
    itself (``…/ensemble.zarr``). Variables are loaded lazily; pass ``chunks={}`` for dask arrays
    chunked like the store (``chunk_size`` trials per chunk), ``storage_options`` for fsspec.
    Trials that diverged (a study run with ``diverged_trials: exclude``) are left out unless
    ``include_diverged``; ``attrs["excluded_trials"]`` is how many were. A local store is checked
    against its checksums first unless ``verify`` is false (every chunk is read: 0.9 s at 10,000
    trials). A store that is not a fowt ensemble is a one-line :class:`FowtInputError`.
    """
    location = product_location(results, ENSEMBLE_STORE)
    ds = open_store(location, **kwargs)
    if verify and not _is_url(location):
        problems = verify_store(location)
        if problems:
            raise FowtInputError(
                f"results: {location}: {problems[0]}{_chunk_block(ds.attrs, problems[0])}; "
                "run the pipeline again (snakemake -c2) to make it again"
            )
    trajectories = [name for name, var in ds.data_vars.items() if var.dims == (TRIAL_DIM, TIME_DIM) and name in VARIABLES]
    if not trajectories:
        found = f"variables {sorted(map(str, ds.data_vars))[:5]}, dims {dict(ds.sizes)}"
        raise FowtInputError(
            f"results: {location} is not a fowt ensemble ({found}); expected fowt's variables "
            f"({', '.join(list(VARIABLES)[:3])}, ...) over dims ({TRIAL_DIM}, {TIME_DIM})"
        )
    excluded = [entry["trial"] for entry in diverged_trials(ds.attrs)]
    if excluded and not include_diverged:
        ds = ds.drop_sel({TRIAL_DIM: excluded})
        ds.attrs["excluded_trials"] = len(excluded)
    return ds


#: The ensemble attributes its manifest repeats: what its analyses' results depend on.
MANIFEST_ATTRS = ("config_hash", "n_trials", "block_size", "blocks", DIVERGED_ATTR)


def ensemble_manifest(store: str | os.PathLike) -> dict[str, Any]:
    """What the ensemble store at ``store`` holds: its simulation hash, trials, blocks and diverged
    trials (the attributes :data:`MANIFEST_ATTRS`), and the store's name.

    The pipeline's analyses take the manifest as their input instead of the store: rebuilding an
    ensemble of the same blocks rewrites the manifest's file but not what it says, so it triggers
    nothing downstream (docs/pipeline.md, "What re-runs").
    """
    with open(Path(store) / "zarr.json", encoding="utf-8") as handle:
        attrs = json.load(handle).get("attributes", {})
    return {"store": Path(store).name, **{key: attrs[key] for key in MANIFEST_ATTRS if key in attrs}}


#: How the manifests of a results folder's ensembles are named (``ensemble-<key>.json``).
MANIFEST_GLOB = "ensemble-*.json"


def write_manifest(store: str | os.PathLike, manifest: str | os.PathLike) -> Path:
    """Write :func:`ensemble_manifest` of ``store`` to ``manifest`` (atomically), then remove the
    other manifests beside it: only the ensemble's current one may exist, or a later return to an
    earlier configuration would find its manifest and take the ensemble as unchanged."""
    manifest = Path(manifest)
    write_text_atomic(manifest, json.dumps(ensemble_manifest(store), indent=2, sort_keys=True) + "\n")
    for other in manifest.parent.glob(MANIFEST_GLOB):
        if other != manifest:
            other.unlink()
    return manifest


def open_product(results: str | os.PathLike, name: str, **kwargs: Any) -> xr.Dataset:
    """An analysis product (``bands``, ``distributions``, ``steady``, ``kd_sweep``) of a results folder or URL."""
    return open_store(product_location(results, f"{name}.zarr"), **kwargs)
