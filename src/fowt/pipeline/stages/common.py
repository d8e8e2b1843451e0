"""What every stage shares: one-line errors, JSON arguments, the log, provenance, CF checks and writers.

Heavy imports (xarray, matplotlib) happen inside the functions, so the command line and the
Snakefile, which import the stages, stay fast.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NoReturn

from fowt.errors import FowtInputError

PROG = "fowt"
#: The ensemble's provenance attributes that the products read from it carry too.
SOURCE_ATTRS: tuple[str, ...] = (
    "config_hash", "seed_root", "physics_preset", "physics_switches", "physics_requested", "rotor_table",
    "rotor_table_sha256", "rotor_table_license", "n_trials",
)


# ----------------------------------------------------------------------------------------------
# Errors, arguments and the log
# ----------------------------------------------------------------------------------------------


def fail(message: str) -> NoReturn:
    """Print ``fowt: error: <message>`` and exit with status 2."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def run_reporting_errors(function: Callable[..., None], arguments: Mapping[str, Any]) -> int:
    """Call a stage with its arguments; a :class:`FowtInputError` becomes one ``fowt: error:`` line
    and exit status 2 (what a Snakemake log shows), anything else a traceback (a bug)."""
    try:
        function(**arguments)
    except FowtInputError as exc:
        fail(" ".join(str(exc).split()))
    return 0


def log(message: str) -> None:
    """One time-stamped line on stderr (the job's log)."""
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def open_ensemble(path: str) -> Any:
    """The ensemble store at ``path``, as a stage reads it: not hashed again, since the workflow
    checks the ensemble and every block (whose chunk files the ensemble links) against their
    checksums when it plans a run, and builds the ensemble only from checked blocks."""
    from fowt import store

    return store.open_ensemble(path, verify=False)


def json_arg(name: str, text: str) -> Any:
    """The JSON value of the command-line argument ``name``."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FowtInputError(f"{name}: not valid JSON ({exc.msg} at position {exc.pos})") from None


def read_json(name: str, path: str | os.PathLike) -> Any:
    """The JSON document in the file ``path`` (given as the argument ``name``)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise FowtInputError(f"{name}: cannot read {path} ({exc.strerror or exc})") from None
    return json_arg(f"{name} {path}", text)


def setting(spec: Mapping[str, Any], key: str, name: str = "--spec-json") -> Any:
    """``spec[key]``: the study config writes every setting of a stage (and owns their defaults)."""
    try:
        return spec[key]
    except KeyError:
        raise FowtInputError(f"{name}: needs {key!r} (the stage's settings, as the pipeline writes them)") from None


def json_text(value: Any) -> str:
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


# ----------------------------------------------------------------------------------------------
# Inputs and provenance
# ----------------------------------------------------------------------------------------------


def load_rotor(path: str | os.PathLike, expected_sha256: str | None) -> Any:
    """The rotor table at ``path``, refused if its SHA-256 is not the one the settings were made with."""
    from fowt.model.rotor import load_rotor_table
    from fowt.model.rotor_sources import file_sha256

    if expected_sha256:
        digest = file_sha256(path)
        if digest != expected_sha256:
            raise FowtInputError(
                f"rotor table {path}: SHA-256 {digest[:16]}… differs from the simulation's {expected_sha256[:16]}…"
            )
    return load_rotor_table(path)


def provenance(product: str, settings: Any, source: Any = None) -> dict[str, Any]:
    """A product's provenance attributes: fowt's version, its settings and their hash, and the
    provenance of the dataset ``source`` it was computed from (the ensemble's hash as ``source_config_hash``)."""
    from fowt.model.trajectories import fowt_version
    from fowt.pipeline.config import canonical_json, config_hash

    attrs = {
        "fowt_version": fowt_version(),
        "product": product,
        "stage_settings": canonical_json(settings),
        "stage_hash": config_hash(settings),
    }
    if source is not None:
        for key in SOURCE_ATTRS:
            if key in source.attrs:
                attrs[source_attr_name(key)] = source.attrs[key]
    return attrs


def source_attr_name(key: str) -> str:
    """The name a product gives the ensemble's attribute ``key`` (the ensemble's hash is its ``source_config_hash``)."""
    return f"source_{key}" if key == "config_hash" else key


def physics_attrs(physics: Any) -> dict[str, Any]:
    """The provenance attributes of the physics a stage ran (preset, switches, settings)."""
    from fowt.model.trajectories import physics_attributes

    return dict(physics_attributes(physics))


def rotor_attrs(spec: Mapping[str, Any], rotor_table: str | os.PathLike) -> dict[str, Any]:
    """The rotor table's provenance: the label the settings give (else its path), SHA-256 and license."""
    return {
        "rotor_table": spec.get("rotor_table_label", str(rotor_table)),
        "rotor_table_sha256": spec.get("rotor_table_sha256", ""),
        "rotor_table_license": spec.get("rotor_table_license", ""),
    }


# ----------------------------------------------------------------------------------------------
# Datasets: CF attributes and writing
# ----------------------------------------------------------------------------------------------


def check_cf(ds: Any, product: str) -> None:
    """Every numeric variable (coordinates included) has CF ``units`` and ``long_name``."""
    import numpy as np

    for name, var in ds.variables.items():
        if np.issubdtype(var.dtype, np.number) or np.issubdtype(var.dtype, np.bool_):
            missing = [key for key in ("units", "long_name") if key not in var.attrs]
            if missing:
                raise FowtInputError(f"{product}: variable {name!r} has no {' or '.join(missing)} attribute")


def with_cf(ds: Any, attrs: Mapping[str, Mapping[str, str]], product: str) -> Any:
    """``ds`` with ``attrs[name]`` added to the named variables (those present, existing values kept), CF-checked."""
    for name, extra in attrs.items():
        if name in ds.variables:
            for key, value in extra.items():
                ds[name].attrs.setdefault(key, value)
    check_cf(ds, product)
    return ds


def fixed_strings(ds: Any) -> Any:
    """String variables as fixed-width NumPy strings (``<U``): what readers of the stores (the
    dashboard) compare with ``astype(str)``, which NumPy's variable-width StringDType refuses."""
    import numpy as np

    for name, var in list(ds.variables.items()):
        if var.dtype.kind in "OT" and var.size and all(isinstance(v, str) for v in np.asarray(var.values).ravel()):
            ds[name] = var.astype(str)
    return ds


def write_product(ds: Any, path: str | os.PathLike, attrs: Mapping[str, Any]) -> None:
    """Write an analysis product's store atomically (:func:`fowt.store.write_dataset`), strings fixed-width."""
    from fowt import store

    store.write_dataset(fixed_strings(ds), path, attrs=attrs)


# ----------------------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------------------


def write_figure(plot: Callable[[Any, Any], Any], data: Any, path: str | os.PathLike) -> None:
    """``plot(data, tmp)`` to a temporary file beside ``path``, then renamed onto it. The temporary
    keeps the suffix (``.<stem>.tmp-<pid>.png``): matplotlib picks the format from it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        plot(data, tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def note_figure(path: str | os.PathLike, title: str, text: str) -> None:
    """A figure that says why there is nothing to plot (a skipped product has a figure too)."""
    import textwrap

    from fowt.figures import style as plotting

    with plotting.style():
        fig, (ax,) = plotting.new_figure(1, panel_size=(6.0, 2.0))
        ax.axis("off")
        ax.text(0.5, 0.5, "\n".join(textwrap.wrap(text, 90)), ha="center", va="center", transform=ax.transAxes)
        fig.suptitle(title)
        plotting.save_figure(fig, path)
