"""The study configuration: validated, typed, and hashed by the parts each stage depends on.

This module is YAML-free: it takes the config as a plain ``dict`` (what Snakemake's ``config`` or a
YAML loader gives) and returns a :class:`StudyConfig`, the one typed model of the study
(:mod:`fowt.pipeline.study`): every key's type, default, range and description, and the rules
that relate keys (spin-up shorter than the run, whole numbers of dt steps, strides shorter than
the series, the rotor table's file and checksum, the event criteria and the verdict rule, checked
by the library's own classes), live next to its fields. The JSON schema
``fowt/data/config.schema.yaml`` (:func:`default_schema_path`) is generated from it
(:mod:`fowt.pipeline.schema`).

Every failure is a :class:`~fowt.errors.FowtInputError` with one line naming the field and what is
allowed, e.g. ``config: n_trials: -5 is not allowed; use an integer from 1 to 1000000``.

Hashes (:func:`config_hash`) are SHA-256 over canonical JSON (:mod:`fowt.pipeline.hashing`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from fowt.errors import FowtInputError
from fowt.pipeline.fields import RuleError, show
from fowt.pipeline.hashing import BLOCK_FORMAT, HASH_LENGTH, block_ranges, canonical_json, config_hash
from fowt.pipeline.library import MAX_COMPONENTS, PHYSICS_OVERRIDE_KEYS
from fowt.pipeline.schema import config_schema, default_schema_path, describe, field_name, properties, subschema
from fowt.pipeline.study import (
    ANALYSIS_KEYS,
    HEAVE_PITCH_MODES,
    MAX_TRIALS,
    TOP_LEVEL_KEYS,
    WAVE_PHASES,
    AnalysisSettings,
    BandsSettings,
    DistributionSettings,
    EventsSettings,
    ExtremesSettings,
    HeavePitchSettings,
    KdSweepSettings,
    RerunsSettings,
    SpectraSettings,
    SteadySettings,
    StudyConfig,
)
from fowt.spec import to_plain

__all__ = [
    "ANALYSIS_KEYS", "BLOCK_FORMAT", "HASH_LENGTH", "HEAVE_PITCH_MODES", "MAX_COMPONENTS", "MAX_TRIALS",
    "PHYSICS_OVERRIDE_KEYS", "TOP_LEVEL_KEYS", "WAVE_PHASES",
    "AnalysisSettings", "BandsSettings", "DistributionSettings", "EventsSettings", "ExtremesSettings",
    "HeavePitchSettings", "KdSweepSettings", "RerunsSettings", "SpectraSettings", "SteadySettings", "StudyConfig",
    "block_ranges", "canonical_json", "config_hash", "config_schema", "default_config_path", "default_schema_path",
    "describe", "field_name", "format_error", "format_validation_error", "merge_config", "study_configs", "validate_config",
]


def default_config_path() -> Path:
    """The full study's config, shipped with the package (``config/config.yaml`` in a checkout)."""
    return Path(str(resources.files("fowt").joinpath("data", "config.yaml")))


# ----------------------------------------------------------------------------------------------
# Validation
# ----------------------------------------------------------------------------------------------


def validate_config(
    config: Mapping[str, Any],
    schema: Mapping[str, Any] | None = None,
    *,
    base_dir: str | os.PathLike | None = None,
) -> StudyConfig:
    """Validate ``config`` with the study model; return the typed study.

    ``schema`` (the parsed ``config.schema.yaml``) is accepted for compatibility and not used: the
    schema is generated from the same model that validates. ``base_dir`` resolves a relative
    ``rotor_table`` (default: the working directory). Raises :class:`FowtInputError` with a
    one-line message starting ``config:``.
    """
    if not isinstance(config, Mapping):
        raise FowtInputError(f"config: {type(config).__name__} is not allowed; the config must be a mapping of keys")
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    try:
        return StudyConfig.model_validate(to_plain(config), context={"base_dir": base})
    except ValidationError as exc:
        raise FowtInputError(format_validation_error(exc)) from None


def study_configs(
    config: Mapping[str, Any],
    schema: Mapping[str, Any] | None = None,
    *,
    base_dir: str | os.PathLike | None = None,
) -> tuple[StudyConfig, dict[str, StudyConfig]]:
    """The config and its studies: ``(config, {name: study})``.

    Without ``studies`` or ``grid`` the config is its own one study, named ``""`` (its results in
    ``results/``). Each declared study (those of ``studies``, then the grid's points) is the config with the study's keys merged over it (``physics_overrides``
    and ``environment`` key by key) and no ``studies`` of its own, validated as a config; its
    errors name the study (``config: studies.corrected: physics_overrides.x: ...``).
    """
    base = validate_config(config, schema, base_dir=base_dir)
    declared = base.declared_studies()
    if not declared:
        return base, {"": base}
    shared = {key: value for key, value in config.items() if key not in ("studies", "grid", "comparison")}
    studies = {}
    for name, variant in declared.items():
        merged = merge_config(shared, to_plain(variant.given()))
        if "preset" in variant.given() and "physics_overrides" not in variant.given():
            merged["physics_overrides"] = dict(config.get("physics_overrides") or {})
        try:
            studies[name] = validate_config(merged, base_dir=base_dir)
        except FowtInputError as exc:
            raise FowtInputError(str(exc).replace("config: ", f"config: studies.{name}: ", 1)) from None
    return base, studies


def _rule(error: Mapping[str, Any]) -> RuleError | None:
    found = (error.get("ctx") or {}).get("error")
    return found if error["type"] == "value_error" and isinstance(found, RuleError) else None


def format_validation_error(exc: ValidationError) -> str:
    """The first error of ``exc`` in one line naming the field, the value and what is allowed.

    First means: a key, type or range error before a rule relating keys (as a schema check would
    come first), and the one highest in the document before those below it.
    """

    def rank(error: Mapping[str, Any]) -> tuple[bool, int]:
        rule = _rule(error)
        return (rule is not None and rule.text is not None, len(error["loc"]))

    return format_error(min(exc.errors(include_url=False), key=rank))


def _where(path: tuple[Any, ...]) -> str:
    return f"in {field_name(path)}" if path else "at the top level"


def format_error(error: Mapping[str, Any]) -> str:
    """One pydantic error (an item of ``ValidationError.errors()``) as a ``config:`` line."""
    loc = tuple(error["loc"])
    kind = error["type"]
    schema = config_schema()
    if kind == "extra_forbidden":
        allowed = ", ".join(properties(subschema(schema, loc[:-1])))
        return f"config: unknown key {loc[-1]!r} {_where(loc[:-1])}; allowed: {allowed}"
    if kind == "missing":
        return f"config: missing key {loc[-1]!r} {_where(loc[:-1])}; give {describe(subschema(schema, loc))}"
    rule = _rule(error)
    if rule is not None and rule.text is not None:  # a rule of a validator (fowt.pipeline.fields.fail)
        name = field_name((*loc, *rule.path))
        return f"config: {name}: {rule.text}" if name else f"config: {rule.text}"
    name = field_name(loc) or "config"
    if kind == "value_error" and rule is None:
        return f"config: {name}: {' '.join(str((error.get('ctx') or {}).get('error', error['msg'])).split())}"
    return f"config: {name}: {show(error['input'])} is not allowed; use {describe(subschema(schema, loc))}"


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
