"""``fowt check-config``: validate a study config as the Snakefile does, without Snakemake."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Sequence
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import PROG


def load_yaml(path: str | os.PathLike) -> Any:
    """The YAML document in ``path`` (an empty file is ``{}``)."""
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
    """The merged config dict: each ``configfile`` in turn, then the ``KEY=VALUE`` overrides."""
    from fowt.pipeline.config import merge_config

    merged: dict[str, Any] = {}
    for path in configfiles:
        data = load_yaml(path)
        if not isinstance(data, dict):
            raise FowtInputError(f"config: {path} holds {type(data).__name__}; a config file must be a mapping of keys")
        merged = merge_config(merged, data)
    return merge_config(merged, parse_overrides(overrides))


def check_config(
    *,
    configfile: Sequence[str] = (),
    config: Sequence[str] = (),
    schema: str | None = None,
    print_json: bool = False,
) -> None:
    """Validate the full study's config with ``configfile`` and ``config`` merged on top, against
    ``schema`` (default the one shipped with fowt); print a summary (and the resolved study as JSON)."""
    from fowt.pipeline import config as cfg

    merged = load_study_config([cfg.default_config_path(), *configfile], config)
    study = cfg.validate_config(merged, load_yaml(schema or cfg.default_schema_path()))
    print(
        f"config ok: {study.n_trials} trials in {len(study.blocks())} blocks of {study.block_size}; "
        f"preset {study.physics.name}; simulation hash {study.simulation_hash}"
    )
    for warning in study.warnings():
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    if print_json:
        print(json.dumps(study.study_spec(), indent=2, sort_keys=True))
