"""Hashes of the study config: SHA-256 over canonical JSON, and the blocks of trials.

The simulation hash (:attr:`fowt.pipeline.study.StudyConfig.simulation_hash`) names the folder of a
simulation's blocks; each analysis stage hashes the part of the config it depends on. Canonical
JSON has sorted keys, no spaces, tuples as lists and NumPy scalars as Python numbers, so that
``{"a": 1, "b": (1, 2)}`` and ``{"b": [1, 2], "a": 1}`` hash alike.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel

from fowt.spec import to_plain

#: Bumped when the on-disk layout of a simulation block changes, so old blocks are not reused.
BLOCK_FORMAT = 1
#: Characters of the hex digest used in paths.
HASH_LENGTH = 16


def plain(value: Any) -> Any:
    """:func:`fowt.spec.to_plain`, and a settings model as the mapping of its fields."""
    if isinstance(value, BaseModel):
        return {name: plain(getattr(value, name)) for name in type(value).model_fields}
    if isinstance(value, Mapping):
        return {str(key): plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    return to_plain(value)


def canonical_json(value: Any) -> str:
    """Deterministic JSON: sorted keys, no spaces, tuples as lists, NumPy scalars as Python."""
    return json.dumps(plain(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(section: Any, length: int = HASH_LENGTH) -> str:
    """Hex SHA-256 (first ``length`` characters) of a config section's canonical JSON."""
    return hashlib.sha256(canonical_json(section).encode()).hexdigest()[:length]


def block_ranges(n_trials: int, block_size: int) -> list[tuple[int, int]]:
    """Trials ``0 … n_trials − 1`` cut into consecutive blocks of ``block_size`` (the last may be short)."""
    return [(start, min(start + block_size, n_trials)) for start in range(0, n_trials, block_size)]
