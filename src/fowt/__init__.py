"""fowt: stochastic simulation and rare-event analysis of a floating offshore wind turbine.

The common entry points are importable from the package; modules load on first use, so
``import fowt`` stays cheap (the numba kernel compiles or loads from its cache only when a
simulation runs).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["open_ensemble", "simulate_trials", "simulate_series", "preset", "PAPER", "CORRECTED"]

_EXPORTS = {
    "open_ensemble": "fowt.store",
    "simulate_trials": "fowt.simulate",
    "simulate_series": "fowt.simulate",
    "preset": "fowt.model.physics",
    "PAPER": "fowt.model.physics",
    "CORRECTED": "fowt.model.physics",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'fowt' has no attribute {name!r}")
