"""The study configuration: validated, typed, and hashed by the parts each stage depends on.

This module is YAML-free: it takes the config as a plain ``dict`` (what Snakemake's ``config`` or a
YAML loader gives) and returns a :class:`StudyConfig`. Validation has two layers, both run before
any job starts:

1. the JSON schema (``fowt/data/config.schema.yaml``, :func:`default_schema_path`): keys, types and ranges;
2. Python checks: values that must agree with each other (spin-up shorter than the run, a stride
   shorter than the output series, ...), physics overrides against :class:`~fowt.model.physics.Physics`
   and the rotor table file; the rare-event analyses' settings through the library's own
   validators: ``analysis.events.criteria`` by :meth:`fowt.analysis.criteria.EventCriteria.from_mapping`
   and ``analysis.reruns.verdict`` by :class:`fowt.analysis.criteria.VerdictRule` (their one-line errors are
   re-worded to name the config field, e.g. ``config: analysis.events.criteria.normal_quantile:
   1.5 is not allowed; ...``).

Every failure is a :class:`~fowt.errors.FowtInputError` with one line naming the field and what is
allowed, e.g. ``config: n_trials: -5 is not allowed; use an integer from 1 to 1000000``.

Hashes (:func:`config_hash`) are SHA-256 over canonical JSON. The simulation hash covers exactly
what changes a trajectory: the resolved physics, the environment, the time grid, the seed root,
the wave-phase method and the rotor table's *content*. Trial count, block size, threads and the
analysis settings are not in it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from fowt.errors import FowtInputError
from fowt.inputs.environment import TURBULENCE_CLASSES, WIND_MODELS, Environment
from fowt.model.physics import Physics, preset
from fowt.model.rotor_sources import DEFAULT_ROTOR_TABLE, ROTOR_TABLE_CHOICES, RotorSource
from fowt.model.run import RunSettings
from fowt.spec import to_plain

#: Bumped when the on-disk layout of a simulation block changes, so old blocks are not reused.
BLOCK_FORMAT = 1
#: Characters of the hex digest used in paths.
HASH_LENGTH = 16
MAX_TRIALS = 1_000_000
WAVE_PHASES = ("seedsequence", "numpy-legacy")


def default_config_path() -> Path:
    """The full study's config, shipped with the package (``config/config.yaml`` in a checkout)."""
    return Path(str(resources.files("fowt").joinpath("data", "config.yaml")))


def default_schema_path() -> Path:
    """The JSON schema of the study config, shipped with the package."""
    return Path(str(resources.files("fowt").joinpath("data", "config.schema.yaml")))


# ----------------------------------------------------------------------------------------------
# Hashing
# ----------------------------------------------------------------------------------------------


def canonical_json(value: Any) -> str:
    """Deterministic JSON: sorted keys, no spaces, tuples as lists, NumPy scalars as Python."""
    return json.dumps(to_plain(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(section: Any, length: int = HASH_LENGTH) -> str:
    """Hex SHA-256 (first ``length`` characters) of a config section's canonical JSON."""
    return hashlib.sha256(canonical_json(section).encode()).hexdigest()[:length]


# ----------------------------------------------------------------------------------------------
# Typed settings
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BandsSettings:
    percentiles: tuple[float, ...]


@dataclass(frozen=True)
class DistributionSettings:
    bins: int
    stride: int


@dataclass(frozen=True)
class SteadySettings:
    """Steady runs last ``duration_s`` (nothing discarded); summaries are over the last ``window_s``."""

    duration_s: float
    window_s: float


@dataclass(frozen=True)
class KdSweepSettings:
    kd_min: float
    kd_max: float
    kd_count: int
    duration_s: float

    @property
    def kd_values(self) -> np.ndarray:
        return np.linspace(self.kd_min, self.kd_max, self.kd_count)


@dataclass(frozen=True)
class ExtremesSettings:
    """Per-trial extremes of every variable; GEV fits (``n_boot`` bootstrap refits) of ``variables``."""

    variables: tuple[str, ...]
    n_boot: int
    seed: int
    return_periods: tuple[float, ...]
    confidence: float


@dataclass(frozen=True)
class HeavePitchSettings:
    """Binned scatter (``bins`` equal intervals, every ``stride``-th sample) and conditional PDFs."""

    bins: int
    stride: int
    pdf_bins: int
    pdf_mode: str
    tail: float


@dataclass(frozen=True)
class EventsSettings:
    """Event detection: every :class:`fowt.analysis.criteria.EventCriteria` field (resolved) and ``top_k`` per category."""

    top_k: int
    criteria: Mapping[str, Any]

    def event_criteria(self) -> Any:
        from fowt.analysis.criteria import EventCriteria

        return EventCriteria.from_mapping(self.criteria)


@dataclass(frozen=True)
class SpectraSettings:
    """Which flagged events get calm-versus-anomalous spectra, and the highest frequency stored."""

    categories: tuple[str, ...]
    max_frequency_hz: float


@dataclass(frozen=True)
class RerunsSettings:
    """Controlled re-runs: R realizations per random family, for the events of ``categories``;
    ``verdict`` holds every :class:`fowt.analysis.criteria.VerdictRule` field (resolved)."""

    realizations: int
    categories: tuple[str, ...]
    verdict: Mapping[str, Any]

    def verdict_rule(self) -> Any:
        from fowt.analysis.criteria import VerdictRule

        return VerdictRule(**self.verdict)


@dataclass(frozen=True)
class StudyConfig:
    """The whole study, typed and validated."""

    n_trials: int
    block_size: int
    seed_root: int
    physics: Physics
    physics_overrides: Mapping[str, Any]
    environment: Environment
    run: RunSettings
    wave_phases: str
    rotor: RotorSource
    threads: int
    bands: BandsSettings
    distributions: DistributionSettings
    steady: SteadySettings
    kd_sweep: KdSweepSettings
    extremes: ExtremesSettings
    heave_pitch: HeavePitchSettings
    events: EventsSettings
    spectra: SpectraSettings
    reruns: RerunsSettings

    # -- blocks ---------------------------------------------------------------------------------

    def blocks(self) -> list[tuple[int, int]]:
        """``(start, stop)`` of every block: block k holds trials k·B … min((k+1)·B, N) − 1."""
        return block_ranges(self.n_trials, self.block_size)

    # -- what each stage depends on ---------------------------------------------------------------

    def simulation_spec(self) -> dict[str, Any]:
        """Everything a trajectory depends on (and nothing else): the input of the simulation hash."""
        return {
            "block_format": BLOCK_FORMAT,
            "physics": to_plain(self.physics),
            "environment": to_plain(self.environment),
            "run": to_plain(self.run),
            "seed_root": self.seed_root,
            "wave_phases": self.wave_phases,
            "rotor_table_sha256": self.rotor.sha256,
        }

    @property
    def simulation_hash(self) -> str:
        return config_hash(self.simulation_spec())

    def steady_run(self) -> RunSettings:
        """The steady runs' time grid: the study's dt and output step, the steady duration, no spin-up."""
        return RunSettings(
            duration_s=self.steady.duration_s,
            spin_up_s=0.0,
            dt_s=self.run.dt_s,
            output_dt_s=self.run.output_dt_s,
        )

    def steady_spec(self) -> dict[str, Any]:
        """What the steady runs depend on: physics, rotor table, dt and output step, duration and window."""
        return {
            "physics": to_plain(self.physics),
            "run": to_plain(self.steady_run()),
            "window_s": self.steady.window_s,
            "rotor_table_sha256": self.rotor.sha256,
        }

    def kd_sweep_spec(self) -> dict[str, Any]:
        return {
            "physics": to_plain(self.physics),
            "environment": to_plain(self.environment),
            "kd_sweep": to_plain(self.kd_sweep),
            "seed_root": self.seed_root,
            "rotor_table_sha256": self.rotor.sha256,
        }

    # The rare-event analyses read the ensemble only: their settings are all they depend on (besides
    # the ensemble itself, an input of their rules).

    def extremes_spec(self) -> dict[str, Any]:
        return to_plain(self.extremes)

    def heave_pitch_spec(self) -> dict[str, Any]:
        return to_plain(self.heave_pitch)

    def events_spec(self) -> dict[str, Any]:
        """What the detection depends on: the resolved criteria and top_k."""
        return {"top_k": self.events.top_k, "criteria": to_plain(self.events.criteria)}

    def spectra_spec(self) -> dict[str, Any]:
        """What one event's spectra depend on (besides the event and the ensemble)."""
        return {"max_frequency_hz": self.spectra.max_frequency_hz}

    def reruns_spec(self) -> dict[str, Any]:
        """What one event's re-runs and verdict depend on (besides the event, the ensemble and the rotor table)."""
        return {"realizations": self.reruns.realizations, "verdict": to_plain(self.reruns.verdict)}

    def study_spec(self) -> dict[str, Any]:
        """The whole resolved study (for provenance, not for paths)."""
        return {
            "n_trials": self.n_trials,
            "block_size": self.block_size,
            "seed_root": self.seed_root,
            "preset": self.physics.name,
            "physics_overrides": dict(self.physics_overrides),
            "physics": to_plain(self.physics),
            "environment": to_plain(self.environment),
            "run": to_plain(self.run),
            "wave_phases": self.wave_phases,
            "rotor_table": self.rotor.label,
            "rotor_table_sha256": self.rotor.sha256,
            "threads": self.threads,
            "analysis": {
                "bands": to_plain(self.bands),
                "distributions": to_plain(self.distributions),
                "steady": to_plain(self.steady),
                "kd_sweep": to_plain(self.kd_sweep),
                "extremes": to_plain(self.extremes),
                "heave_pitch": to_plain(self.heave_pitch),
                "events": to_plain(self.events),
                "spectra": to_plain(self.spectra),
                "reruns": to_plain(self.reruns),
            },
        }

    @property
    def study_hash(self) -> str:
        spec = self.study_spec()
        spec.pop("threads")
        spec.pop("rotor_table")
        return config_hash(spec)


def block_ranges(n_trials: int, block_size: int) -> list[tuple[int, int]]:
    """Trials ``0 … n_trials − 1`` cut into consecutive blocks of ``block_size`` (the last may be short)."""
    return [(start, min(start + block_size, n_trials)) for start in range(0, n_trials, block_size)]


# ----------------------------------------------------------------------------------------------
# (De)serialising settings for the stage commands
# ----------------------------------------------------------------------------------------------


# ----------------------------------------------------------------------------------------------
# Validation
# ----------------------------------------------------------------------------------------------


def validate_config(
    config: Mapping[str, Any],
    schema: Mapping[str, Any] | None = None,
    *,
    base_dir: str | os.PathLike | None = None,
) -> StudyConfig:
    """Check ``config`` against the JSON schema and the Python rules; return the typed study.

    ``schema`` is the parsed ``config.schema.yaml`` (None skips the schema layer: the Python
    layer still checks every field, with the same messages for the common errors). ``base_dir``
    resolves a relative ``rotor_table`` (default: the working directory). Raises
    :class:`FowtInputError` with a one-line message starting ``config:``.
    """
    if not isinstance(config, Mapping):
        raise FowtInputError(f"config: {type(config).__name__} is not allowed; the config must be a mapping of keys")
    if schema is not None:
        check_schema(config, schema)
    return _build(config, Path(base_dir) if base_dir is not None else Path.cwd(), schema)


def check_schema(config: Mapping[str, Any], schema: Mapping[str, Any]) -> None:
    """Raise :class:`FowtInputError` for the first (best) JSON-schema violation, in one line."""
    import jsonschema

    validator_cls = jsonschema.validators.validator_for(schema)
    validator = validator_cls(schema)
    errors = list(validator.iter_errors(to_plain(config)))
    if not errors:
        return
    # Report the error highest in the document (shortest path), then the earliest by key order.
    error = min(errors, key=lambda e: (len(e.absolute_path), [str(p) for p in e.absolute_path]))
    error = jsonschema.exceptions.best_match([e for e in errors if list(e.absolute_path) == list(error.absolute_path)]) or error
    raise FowtInputError(format_schema_error(error))


def field_name(path: Sequence[Any]) -> str:
    """``['analysis', 'bands', 'percentiles', 2]`` → ``analysis.bands.percentiles[2]``."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def format_schema_error(error: Any) -> str:
    """One line naming the field, the value and what is allowed."""
    path = list(error.absolute_path)
    name = field_name(path)
    where = f" in {name}" if name else " at the top level"
    schema = error.schema if isinstance(error.schema, Mapping) else {}
    if error.validator == "additionalProperties":
        allowed = sorted(schema.get("properties", {}))
        unknown = sorted(set(error.instance) - set(allowed))
        key = unknown[0] if unknown else "?"
        return f"config: unknown key {key!r}{where}; allowed: {', '.join(allowed)}"
    if error.validator == "required":
        missing = [k for k in error.validator_value if k not in error.instance]
        key = missing[0] if missing else "?"
        sub = schema.get("properties", {}).get(key, {})
        return f"config: missing key {key!r}{where}; give {describe(sub)}"
    if error.validator in ("minItems", "maxItems", "uniqueItems"):
        return f"config: {name}: {_show(error.instance)} is not allowed; use {describe(schema)}"
    return f"config: {name or 'config'}: {_show(error.instance)} is not allowed; use {describe(schema)}"


def _show(value: Any) -> str:
    """A value as the user wrote it (YAML spelling for booleans and null)."""
    if isinstance(value, (bool, np.bool_)):
        text = "true" if value else "false"
    elif value is None:
        text = "null"
    else:
        text = repr(to_plain(value))
    return text if len(text) <= 60 else text[:57] + "..."


def describe(schema: Mapping[str, Any]) -> str:
    """A short English description of what a (sub)schema allows."""
    if "x-allowed" in schema:
        return str(schema["x-allowed"])
    if "enum" in schema:
        options = ", ".join("null" if v is None else repr(v) for v in schema["enum"])
        return f"one of {options}"
    if "const" in schema:
        return repr(schema["const"])
    if "anyOf" in schema or "oneOf" in schema:
        options = schema.get("anyOf") or schema.get("oneOf")
        return " or ".join(describe(option) for option in options)
    types = schema.get("type")
    if isinstance(types, list):
        parts = [describe({**schema, "type": t}) for t in types if t != "null"]
        text = " or ".join(parts)
        return text + " or null" if "null" in types else text
    if types == "null":
        return "null"
    if types == "boolean":
        return "true or false"
    if types in ("integer", "number"):
        noun = "an integer" if types == "integer" else "a number"
        return noun + _range_text(schema)
    if types == "string":
        return "a string" + (" (a file path)" if schema.get("format") == "path" else "")
    if types == "array":
        items = schema.get("items", {})
        count = ""
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        if lo is not None and lo == hi:
            count = f"{lo} "
        elif lo:
            count = f"at least {lo} "
        unique = ", no repeats" if schema.get("uniqueItems") else ""
        inner = describe(items) if items else "values"
        return f"a list of {count}values, each {inner}{unique}"
    if types == "object":
        props = schema.get("properties")
        if props:
            return f"a mapping with keys {', '.join(sorted(props))}"
        return "a mapping"
    return "a valid value"


def _range_text(schema: Mapping[str, Any]) -> str:
    lo, hi = schema.get("minimum"), schema.get("maximum")
    xlo, xhi = schema.get("exclusiveMinimum"), schema.get("exclusiveMaximum")
    if lo is not None and hi is not None:
        return f" from {lo} to {hi}"
    parts = []
    if lo is not None:
        parts.append(f">= {lo}")
    if xlo is not None:
        parts.append(f"> {xlo}")
    if hi is not None:
        parts.append(f"<= {hi}")
    if xhi is not None:
        parts.append(f"< {xhi}")
    return " " + " and ".join(parts) if parts else ""


# ----------------------------------------------------------------------------------------------
# The Python layer: types, ranges and consistency
# ----------------------------------------------------------------------------------------------

TOP_LEVEL_KEYS = (
    "n_trials",
    "block_size",
    "seed_root",
    "preset",
    "physics_overrides",
    "wave_phases",
    "rotor_table",
    "environment",
    "run",
    "threads",
    "analysis",
)
ANALYSIS_KEYS = (
    "bands",
    "distributions",
    "steady",
    "kd_sweep",
    "extremes",
    "heave_pitch",
    "events",
    "spectra",
    "reruns",
)
EXTREMES_KEYS = ("variables", "n_boot", "seed", "return_periods", "confidence")
HEAVE_PITCH_KEYS = ("bins", "stride", "pdf_bins", "pdf_mode", "tail")
HEAVE_PITCH_MODES = ("trial", "threshold")
EVENTS_KEYS = ("top_k", "criteria")
SPECTRA_KEYS = ("categories", "max_frequency_hz")
RERUNS_KEYS = ("realizations", "categories", "verdict")
MAX_TOP_K = 1000
MAX_REALIZATIONS = 1000


def _fail(name: str, value: Any, allowed: str) -> FowtInputError:
    return FowtInputError(f"config: {name}: {_show(value)} is not allowed; {allowed}")


def _int(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    ok = not isinstance(value, bool) and (
        isinstance(value, (int, np.integer)) or (isinstance(value, float) and value.is_integer())
    )
    if not ok or value < lo or (hi is not None and value > hi):
        span = f"from {lo} to {hi}" if hi is not None else f">= {lo}"
        raise _fail(name, value, f"use an integer {span}")
    return int(value)


def _number(name: str, value: Any, *, lo: float | None = None, lo_open: bool = False, hi: float | None = None) -> float:
    ok = not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value <= hi
    if not ok:
        bounds = []
        if lo is not None:
            bounds.append(f"> {lo:g}" if lo_open else f">= {lo:g}")
        if hi is not None:
            bounds.append(f"<= {hi:g}")
        span = " " + " and ".join(bounds) if bounds else ""
        raise _fail(name, value, f"use a finite number{span}")
    return float(value)


def _mapping(name: str, value: Any, keys: Sequence[str]) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise _fail(name, value, f"use a mapping with keys {', '.join(sorted(keys))}")
    unknown = sorted(set(map(str, value)) - set(keys))
    if unknown:
        where = "at the top level" if name == "config" else f"in {name}"
        raise FowtInputError(f"config: unknown key {unknown[0]!r} {where}; allowed: {', '.join(sorted(keys))}")
    return value


def _require(section: Mapping[str, Any], key: str, prefix: str) -> Any:
    if key not in section:
        where = f" in {prefix}" if prefix else " at the top level"
        raise FowtInputError(f"config: missing key {key!r}{where}")
    return section[key]


def _typed_fields(cls: type, values: dict[str, Any], prefix: str) -> dict[str, Any]:
    """Coerce ``values`` to ``cls``'s field types (int → float where a float is expected), checking types."""
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key not in fields:
            raise FowtInputError(
                f"config: unknown key {key!r} in {prefix}; allowed: {', '.join(sorted(fields - {'name'}))}"
            )
        out[key] = _coerce(f"{prefix}.{key}", value, hints[key])
    return out


def _coerce(name: str, value: Any, hint: Any) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            try:
                return _coerce(name, value, inner[0])
            except FowtInputError as exc:
                raise FowtInputError(str(exc).replace("; use ", "; use null or ", 1)) from None
    if origin is typing.Literal:
        if value not in args:
            raise _fail(name, value, f"use one of {', '.join(repr(a) for a in args)}")
        return value
    if hint is bool:
        if not isinstance(value, (bool, np.bool_)):
            raise _fail(name, value, "use true or false")
        return bool(value)
    if hint is float:
        return _number(name, value)
    if hint is int:
        return _int(name, value, -(2**63))
    if hint is str:
        if not isinstance(value, str):
            raise _fail(name, value, "use a string")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise _fail(name, value, "use a list of numbers")
        return tuple(_number(f"{name}[{i}]", v) for i, v in enumerate(value))
    return value


def _build(config: Mapping[str, Any], base_dir: Path, schema: Mapping[str, Any] | None) -> StudyConfig:
    _mapping("config", config, TOP_LEVEL_KEYS)
    n_trials = _int("n_trials", _require(config, "n_trials", ""), 1, MAX_TRIALS)
    block_size = _int("block_size", _require(config, "block_size", ""), 1, MAX_TRIALS)
    seed_root = _int("seed_root", _require(config, "seed_root", ""), 0, 2**128 - 1)
    preset_name = _require(config, "preset", "")
    if preset_name not in ("paper", "corrected"):
        raise _fail("preset", preset_name, "use one of 'paper', 'corrected'")
    overrides = dict(_mapping("physics_overrides", config.get("physics_overrides"), _physics_override_keys()))
    typed_overrides = _typed_fields(Physics, overrides, "physics_overrides") if overrides else {}
    if "wave_components" in typed_overrides:
        typed_overrides["wave_components"] = _int("physics_overrides.wave_components", overrides["wave_components"], 2, 20000)
    physics = _wrap("physics_overrides", lambda: preset(preset_name, **typed_overrides))

    wave_phases = config.get("wave_phases", "seedsequence")
    if wave_phases not in WAVE_PHASES:
        raise _fail("wave_phases", wave_phases, f"use one of {', '.join(repr(p) for p in WAVE_PHASES)}")

    rotor = _rotor_source(config.get("rotor_table", DEFAULT_ROTOR_TABLE), base_dir)

    env_values = dict(_mapping("environment", _require(config, "environment", ""), _fields(Environment)))
    env_typed = _typed_fields(Environment, env_values, "environment")
    for key, options in (("wind_model", WIND_MODELS), ("turbulence_class", TURBULENCE_CLASSES)):
        if key in env_typed and env_typed[key] not in options:
            raise _fail(f"environment.{key}", env_typed[key], f"use one of {', '.join(repr(o) for o in options)}")
    for key in ("mean_wind_mps", "hub_height_m"):
        if key in env_typed:
            _number(f"environment.{key}", env_typed[key], lo=0.0, lo_open=True)
    if env_typed.get("wave_reference_wind_mps") is not None:
        _number("environment.wave_reference_wind_mps", env_typed["wave_reference_wind_mps"], lo=0.0, lo_open=True)
    environment = _wrap("environment", lambda: Environment(**env_typed))

    run = _run_settings(_require(config, "run", ""))

    threads = _int("threads", config.get("threads", 1), 1, 1024)

    analysis = _mapping("analysis", _require(config, "analysis", ""), ANALYSIS_KEYS)
    bands = _bands(_mapping("analysis.bands", _require(analysis, "bands", "analysis"), ("percentiles",)))
    distributions = _distributions(
        _mapping("analysis.distributions", _require(analysis, "distributions", "analysis"), ("bins", "stride")), run
    )
    steady = _steady(_mapping("analysis.steady", _require(analysis, "steady", "analysis"), ("duration_s", "window_s")), run)
    kd = _kd_sweep(
        _mapping(
            "analysis.kd_sweep",
            _require(analysis, "kd_sweep", "analysis"),
            ("kd_min", "kd_max", "kd_count", "duration_s"),
        ),
        run,
    )
    extremes = _extremes(_mapping("analysis.extremes", _require(analysis, "extremes", "analysis"), EXTREMES_KEYS))
    heave_pitch = _heave_pitch(
        _mapping("analysis.heave_pitch", _require(analysis, "heave_pitch", "analysis"), HEAVE_PITCH_KEYS), run
    )
    events = _events(_mapping("analysis.events", _require(analysis, "events", "analysis"), EVENTS_KEYS))
    spectra = _spectra(_mapping("analysis.spectra", _require(analysis, "spectra", "analysis"), SPECTRA_KEYS))
    reruns = _reruns(_mapping("analysis.reruns", _require(analysis, "reruns", "analysis"), RERUNS_KEYS))
    return StudyConfig(
        n_trials=n_trials,
        block_size=block_size,
        seed_root=seed_root,
        physics=physics,
        physics_overrides=typed_overrides,
        environment=environment,
        run=run,
        wave_phases=wave_phases,
        rotor=rotor,
        threads=threads,
        bands=bands,
        distributions=distributions,
        steady=steady,
        kd_sweep=kd,
        extremes=extremes,
        heave_pitch=heave_pitch,
        events=events,
        spectra=spectra,
        reruns=reruns,
    )


def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _physics_override_keys() -> tuple[str, ...]:
    return tuple(name for name in _fields(Physics) if name != "name")


def _wrap(section: str, build: typing.Callable[[], Any]) -> Any:
    """Build a dataclass; its own one-line error gets the config section in front."""
    try:
        return build()
    except FowtInputError as exc:
        message = str(exc)
        if message.startswith("config:"):
            raise
        raise FowtInputError(f"config: {section}: {message}") from None


def _run_settings(section: Any) -> RunSettings:
    values = dict(_mapping("run", section, _fields(RunSettings)))
    for key in _fields(RunSettings):
        _require(values, key, "run")
    duration = _number("run.duration_s", values["duration_s"], lo=0.0, lo_open=True)
    spin_up = _number("run.spin_up_s", values["spin_up_s"], lo=0.0)
    dt = _number("run.dt_s", values["dt_s"], lo=0.0, lo_open=True)
    output_dt = _number("run.output_dt_s", values["output_dt_s"], lo=0.0, lo_open=True)
    if spin_up >= duration:
        raise _fail("run.spin_up_s", values["spin_up_s"], f"it must be shorter than run.duration_s ({duration:g} s)")
    if output_dt < dt:
        raise _fail("run.output_dt_s", values["output_dt_s"], f"it must be at least run.dt_s ({dt:g} s)")
    if output_dt > duration - spin_up:
        raise _fail(
            "run.output_dt_s", values["output_dt_s"],
            f"it must be at most the kept time run.duration_s - run.spin_up_s ({duration - spin_up:g} s)",
        )
    for key, value in (("duration_s", duration), ("spin_up_s", spin_up), ("output_dt_s", output_dt)):
        steps = value / dt
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise _fail(f"run.{key}", values[key], f"it must be a whole number of steps of run.dt_s ({dt:g} s)")
    kept = round((duration - spin_up) / dt)
    stride = round(output_dt / dt)
    if kept % stride:
        raise _fail(
            "run.output_dt_s", values["output_dt_s"],
            f"the kept time run.duration_s - run.spin_up_s ({duration - spin_up:g} s) must be a whole number of output steps",
        )
    return _wrap("run", lambda: RunSettings(duration_s=duration, spin_up_s=spin_up, dt_s=dt, output_dt_s=output_dt))


def _rotor_source(value: Any, base_dir: Path) -> RotorSource:
    if not isinstance(value, str) or not value.strip():
        raise _fail("rotor_table", value, f"use {ROTOR_TABLE_CHOICES}")
    try:
        return RotorSource.resolve(value, base_dir)
    except FowtInputError as exc:
        raise FowtInputError(f"config: rotor_table: {exc}") from None


def _bands(section: Mapping[str, Any]) -> BandsSettings:
    values = _require(section, "percentiles", "analysis.bands")
    if not isinstance(values, (list, tuple)) or not values:
        raise _fail("analysis.bands.percentiles", values, "use a non-empty list of numbers from 0 to 100")
    percentiles = tuple(_number(f"analysis.bands.percentiles[{i}]", v, lo=0.0, hi=100.0) for i, v in enumerate(values))
    if len(set(percentiles)) != len(percentiles):
        raise _fail("analysis.bands.percentiles", list(values), "use each percentile once")
    return BandsSettings(percentiles=percentiles)


def _distributions(section: Mapping[str, Any], run: RunSettings) -> DistributionSettings:
    bins = _int("analysis.distributions.bins", _require(section, "bins", "analysis.distributions"), 1, 100_000)
    stride = _int("analysis.distributions.stride", _require(section, "stride", "analysis.distributions"), 1)
    if stride > run.n_outputs:
        raise _fail(
            "analysis.distributions.stride", stride,
            f"use at most the number of output samples per trial ({run.n_outputs})",
        )
    return DistributionSettings(bins=bins, stride=stride)


def _steady(section: Mapping[str, Any], run: RunSettings) -> SteadySettings:
    prefix = "analysis.steady"
    duration = _number(f"{prefix}.duration_s", _require(section, "duration_s", prefix), lo=0.0, lo_open=True)
    window = _number(f"{prefix}.window_s", _require(section, "window_s", prefix), lo=0.0, lo_open=True)
    if window > duration:
        raise _fail(f"{prefix}.window_s", section["window_s"], f"it must be at most {prefix}.duration_s ({duration:g} s)")
    for unit, step in (("run.dt_s", run.dt_s), ("run.output_dt_s", run.output_dt_s)):
        steps = duration / step
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise _fail(f"{prefix}.duration_s", section["duration_s"], f"it must be a whole number of steps of {unit} ({step:g} s)")
    _wrap(prefix, lambda: RunSettings(duration_s=duration, spin_up_s=0.0, dt_s=run.dt_s, output_dt_s=run.output_dt_s))
    return SteadySettings(duration_s=duration, window_s=window)


def _kd_sweep(section: Mapping[str, Any], run: RunSettings) -> KdSweepSettings:
    prefix = "analysis.kd_sweep"
    kd_min = _number(f"{prefix}.kd_min", _require(section, "kd_min", prefix), lo=0.0)
    kd_max = _number(f"{prefix}.kd_max", _require(section, "kd_max", prefix), lo=0.0)
    count = _int(f"{prefix}.kd_count", _require(section, "kd_count", prefix), 1, 10_000)
    duration = _number(f"{prefix}.duration_s", _require(section, "duration_s", prefix), lo=0.0, lo_open=True)
    if kd_max < kd_min or (count > 1 and kd_max == kd_min):
        raise _fail(f"{prefix}.kd_max", section["kd_max"], f"it must be greater than {prefix}.kd_min ({kd_min:g})")
    steps = duration / run.dt_s
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise _fail(f"{prefix}.duration_s", section["duration_s"], f"it must be a whole number of steps of run.dt_s ({run.dt_s:g} s)")
    return KdSweepSettings(kd_min=kd_min, kd_max=kd_max, kd_count=count, duration_s=duration)


def _name_list(name: str, value: Any, allowed: Sequence[str], what: str, *, allow_empty: bool) -> tuple[str, ...]:
    """A list of names from ``allowed``, each once (empty only where ``allow_empty``)."""
    choices = ", ".join(repr(item) for item in allowed)
    if isinstance(value, str) or not isinstance(value, (list, tuple)) or (not value and not allow_empty):
        raise _fail(name, value, f"use a {'' if allow_empty else 'non-empty '}list of {what}, each one of {choices}")
    for i, item in enumerate(value):
        if item not in allowed:
            raise _fail(f"{name}[{i}]", item, f"use one of {choices}")
    if len(set(value)) != len(value):
        raise _fail(name, list(value), f"name each of the {what} once")
    return tuple(value)


def _variable_list(name: str, value: Any) -> tuple[str, ...]:
    """A non-empty list of output variable names (fowt.variables.VARIABLES), each once."""
    from fowt.variables import VARIABLES

    return _name_list(name, value, tuple(VARIABLES), "output variables", allow_empty=False)


def _category_list(name: str, value: Any) -> tuple[str, ...]:
    """A list of event categories (fowt.analysis.criteria.CATEGORIES), each once; empty = none."""
    from fowt.analysis.criteria import CATEGORIES

    return _name_list(name, value, tuple(CATEGORIES), "event categories", allow_empty=True)


def _library_error(prefix: str, library: str, exc: FowtInputError) -> FowtInputError:
    """A library's one-line error (``<library>: <field>: ...``) as a config error naming the config field."""
    message = " ".join(str(exc).split())
    if message.startswith(f"{library}: "):
        message = message[len(library) + 2 :]
    if message.startswith("unknown setting "):
        key = message.split()[2].rstrip(";")
        allowed = message.split("allowed: ", 1)[-1]
        return FowtInputError(f"config: unknown key {key} in {prefix}; allowed: {allowed}")
    head, sep, rest = message.partition(": ")
    if sep and head.isidentifier():
        return FowtInputError(f"config: {prefix}.{head}: {rest}")
    return FowtInputError(f"config: {prefix}: {message}")


def _extremes(section: Mapping[str, Any]) -> ExtremesSettings:
    prefix = "analysis.extremes"
    variables = _variable_list(f"{prefix}.variables", _require(section, "variables", prefix))
    n_boot = _int(f"{prefix}.n_boot", _require(section, "n_boot", prefix), 0, 100_000)
    seed = _int(f"{prefix}.seed", section.get("seed", 0), 0, 2**63 - 1)
    periods_value = section.get("return_periods", [10, 100, 1000, 10000])
    if isinstance(periods_value, str) or not isinstance(periods_value, (list, tuple)) or not periods_value:
        raise _fail(f"{prefix}.return_periods", periods_value, "use a non-empty list of numbers of trials > 1")
    periods = tuple(
        _number(f"{prefix}.return_periods[{i}]", v, lo=1.0, lo_open=True) for i, v in enumerate(periods_value)
    )
    if len(set(periods)) != len(periods):
        raise _fail(f"{prefix}.return_periods", list(periods_value), "give each return period once")
    confidence = _number(f"{prefix}.confidence", section.get("confidence", 0.95), lo=0.0, lo_open=True)
    if confidence >= 1.0:
        raise _fail(f"{prefix}.confidence", section.get("confidence"), "use a number between 0 and 1 (exclusive)")
    return ExtremesSettings(
        variables=variables, n_boot=n_boot, seed=seed, return_periods=periods, confidence=confidence
    )


def _heave_pitch(section: Mapping[str, Any], run: RunSettings) -> HeavePitchSettings:
    prefix = "analysis.heave_pitch"
    bins = _int(f"{prefix}.bins", _require(section, "bins", prefix), 1, 100_000)
    stride = _int(f"{prefix}.stride", _require(section, "stride", prefix), 1)
    if stride > run.n_outputs:
        raise _fail(f"{prefix}.stride", stride, f"use at most the number of output samples per trial ({run.n_outputs})")
    pdf_bins = _int(f"{prefix}.pdf_bins", section.get("pdf_bins", bins), 1, 100_000)
    mode = section.get("pdf_mode", "trial")
    if mode not in HEAVE_PITCH_MODES:
        raise _fail(f"{prefix}.pdf_mode", mode, f"use one of {', '.join(repr(m) for m in HEAVE_PITCH_MODES)}")
    tail = _number(f"{prefix}.tail", section.get("tail", 0.01), lo=0.0, lo_open=True)
    if tail >= 0.5:
        raise _fail(f"{prefix}.tail", section.get("tail"), "use a fraction between 0 and 0.5 (exclusive)")
    return HeavePitchSettings(bins=bins, stride=stride, pdf_bins=pdf_bins, pdf_mode=mode, tail=tail)


def _events(section: Mapping[str, Any]) -> EventsSettings:
    """``analysis.events``: ``top_k`` and the criteria, checked by :class:`fowt.analysis.criteria.EventCriteria` itself."""
    from fowt.analysis.criteria import EventCriteria

    prefix = "analysis.events"
    top_k = _int(f"{prefix}.top_k", _require(section, "top_k", prefix), 1, MAX_TOP_K)
    fields = {f.name: f for f in dataclasses.fields(EventCriteria)}
    values = dict(_mapping(f"{prefix}.criteria", section.get("criteria"), tuple(fields)))
    for key in ("platform_variables", "pitch_variables"):
        if key in values:
            values[key] = _variable_list(f"{prefix}.criteria.{key}", values[key])
    if "stats_stride" in values:
        values["stats_stride"] = _int(f"{prefix}.criteria.stats_stride", values["stats_stride"], 1)
    for key, value in values.items():
        if key not in ("platform_variables", "pitch_variables", "stats_stride"):
            values[key] = _number(f"{prefix}.criteria.{key}", value)
    try:
        criteria = EventCriteria.from_mapping(values)
    except FowtInputError as exc:
        raise _library_error(f"{prefix}.criteria", "event criteria", exc) from None
    return EventsSettings(top_k=top_k, criteria=criteria.to_dict())


def _spectra(section: Mapping[str, Any]) -> SpectraSettings:
    prefix = "analysis.spectra"
    categories = _category_list(f"{prefix}.categories", _require(section, "categories", prefix))
    top = _number(f"{prefix}.max_frequency_hz", section.get("max_frequency_hz", 1.0), lo=0.0, lo_open=True)
    return SpectraSettings(categories=categories, max_frequency_hz=top)


def _reruns(section: Mapping[str, Any]) -> RerunsSettings:
    """``analysis.reruns``: R, the categories, and the verdict rule (checked by :class:`fowt.analysis.criteria.VerdictRule`)."""
    from fowt.analysis.criteria import VerdictRule

    prefix = "analysis.reruns"
    realizations = _int(f"{prefix}.realizations", _require(section, "realizations", prefix), 1, MAX_REALIZATIONS)
    categories = _category_list(f"{prefix}.categories", _require(section, "categories", prefix))
    fields = tuple(f.name for f in dataclasses.fields(VerdictRule))
    values = dict(_mapping(f"{prefix}.verdict", section.get("verdict"), fields))
    if "variable" in values:
        from fowt.variables import VARIABLES

        if values["variable"] not in VARIABLES:
            raise _fail(f"{prefix}.verdict.variable", values["variable"], f"use one of {', '.join(VARIABLES)}")
    for key, value in values.items():
        if key != "variable":
            values[key] = _number(f"{prefix}.verdict.{key}", value)
    try:
        rule = VerdictRule(**values)
    except FowtInputError as exc:
        raise _library_error(f"{prefix}.verdict", "verdict rule", exc) from None
    return RerunsSettings(realizations=realizations, categories=categories, verdict=dataclasses.asdict(rule))


# ----------------------------------------------------------------------------------------------
# Merging config files (what Snakemake does with --configfile / --config)
# ----------------------------------------------------------------------------------------------


def merge_config(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive merge of mappings (later values win; lists are replaced), like Snakemake's."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge_config(out[key], value)
        else:
            out[key] = value
    return out
