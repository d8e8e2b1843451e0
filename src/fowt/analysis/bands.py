"""Across-ensemble percentile bands at every time (MODEL.md §10, the paper's band figures).

:func:`compute_bands` reduces an ensemble with dims ``(trial, time)`` to per-time statistics
across the trials. Layout of the result (one block of variables per ensemble variable ``v``):

=====================  =====================  ==============================================
variable               dims                   meaning
=====================  =====================  ==============================================
``v``                  ``(percentile, time)``  percentiles of ``v`` across the trials
``v_min``              ``(time,)``             minimum across the trials (envelope)
``v_max``              ``(time,)``             maximum across the trials (envelope)
=====================  =====================  ==============================================

- Coordinates: ``time`` (copied from the ensemble, with its attrs) and ``percentile`` (float, in
  percent, sorted ascending, e.g. 1, 5, 12.5, 37.5, 50, 62.5, 87.5, 95, 99).
- Each variable keeps the ensemble variable's CF attrs (``units``, ``long_name``, ...) and adds
  ``cell_methods`` (``"trial: percentile"``, ``"trial: minimum"``, ``"trial: maximum"``); the
  envelopes' ``long_name`` says "minimum/maximum over trials"; ``source_variable`` names ``v``.
- Dataset attrs: the ensemble's attrs, plus ``n_trials`` (int), ``percentiles`` (list),
  ``percentile_method`` (``"linear"``: NumPy's default, the authors' ``np.percentile``) and
  ``layout`` (a one-line reminder of the table above).
- Values are float64 whatever the ensemble's dtype. Missing values (NaN, e.g. a diverged trial)
  are ignored per time sample; the count is in the variable's ``n_missing`` attr.

The computation streams over blocks of time samples: each block holds *all* trials of a range of
times (percentiles at a time need every trial), at most ``max_block_bytes`` of float64. The
block length is aligned with the store's time chunks when it can be. Blocks only change where a
computation starts and ends, never its values, so the result is the same for any block size.
The default budget (256 MiB) takes a whole 10 000 × 3001 variable in one block; peak memory is
about three times the block (the float64 block, NumPy's partition copy, the read buffers).
"""

from __future__ import annotations

import warnings
from typing import Any, Sequence

import numpy as np
import xarray as xr

from fowt.analysis.blocks import (
    DEFAULT_BLOCK_BYTES,
    TIME_DIM,
    TRIAL_DIM,
    block_length,
    chunk_hint,
    ensemble_variables,
    iter_blocks,
    read_block,
    time_variable,
)
from fowt.errors import FowtInputError
from fowt.variables import ordered_variables

DEFAULT_PERCENTILES: tuple[float, ...] = (1.0, 5.0, 12.5, 37.5, 50.0, 62.5, 87.5, 95.0, 99.0)
LAYOUT = "v(percentile, time) percentiles across trials; v_min(time), v_max(time) envelopes"


# ----------------------------------------------------------------------------------------------
# Helpers shared with fowt.analysis.distributions: which variables, and how to walk an ensemble in blocks
# ----------------------------------------------------------------------------------------------














def _check_percentiles(percentiles: Sequence[float]) -> np.ndarray:
    try:
        q = np.asarray(list(percentiles), dtype=np.float64)
    except (TypeError, ValueError):
        raise FowtInputError(f"percentiles: {percentiles!r} is not allowed; give numbers from 0 to 100") from None
    if q.ndim != 1 or q.size == 0:
        raise FowtInputError("percentiles: give at least one number from 0 to 100")
    if not np.all(np.isfinite(q)) or np.any(q < 0.0) or np.any(q > 100.0):
        raise FowtInputError(f"percentiles: {list(percentiles)!r} is not allowed; every value must be from 0 to 100")
    q = np.unique(q)  # sorted, without repeats
    return q


def _block_statistics(block: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Percentiles (len(q), n), min (n) and max (n) over axis 0, and the count of NaNs."""
    missing = np.isnan(block)
    n_missing = int(missing.sum())
    if n_missing == 0:
        return np.percentile(block, q, axis=0), block.min(axis=0), block.max(axis=0), 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns give NaN, as they should
        return (
            np.nanpercentile(block, q, axis=0),
            np.nanmin(block, axis=0),
            np.nanmax(block, axis=0),
            n_missing,
        )


def _envelope_attrs(attrs: dict[str, Any], name: str, which: str) -> dict[str, Any]:
    out = dict(attrs)
    base = attrs.get("long_name") or name.replace("_", " ")
    out["long_name"] = f"{base} ({which} over trials)"
    out["cell_methods"] = f"trial: {which}"
    out["source_variable"] = name
    return out


def compute_bands(
    ensemble: xr.Dataset,
    percentiles: Sequence[float] = DEFAULT_PERCENTILES,
    *,
    variables: Sequence[str] | None = None,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
) -> xr.Dataset:
    """Per-time percentiles and min/max across trials of every (trial, time) variable.

    ``ensemble`` may be in memory, dask-backed or lazily opened from Zarr; it is read in blocks
    of time samples (all trials each) of at most ``max_block_bytes`` float64. ``variables``
    restricts the reduction to some variables. The layout of the result is described in the
    module docstring.
    """
    q = _check_percentiles(percentiles)
    names = ensemble_variables(ensemble, variables)
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    n_time = int(ensemble.sizes[TIME_DIM])

    out: dict[str, xr.DataArray] = {}
    for name in names:
        da = ensemble[name]
        values = np.empty((q.size, n_time))
        lowest = np.empty(n_time)
        highest = np.empty(n_time)
        n_missing = 0
        length = block_length(n_time, n_trials, max_block_bytes, chunk_hint(da, TIME_DIM))
        for sl in iter_blocks(n_time, length):
            block = read_block(da, time=sl)
            values[:, sl], lowest[sl], highest[sl], missing = _block_statistics(block, q)
            n_missing += missing
            del block
        attrs = dict(da.attrs)
        attrs.update(cell_methods="trial: percentile", source_variable=name, n_missing=n_missing)
        out[name] = xr.DataArray(values, dims=("percentile", TIME_DIM), attrs=attrs)
        envelope_attrs = {k: v for k, v in attrs.items() if k != "cell_methods"}
        out[f"{name}_min"] = xr.DataArray(lowest, dims=(TIME_DIM,), attrs=_envelope_attrs(envelope_attrs, name, "minimum"))
        out[f"{name}_max"] = xr.DataArray(highest, dims=(TIME_DIM,), attrs=_envelope_attrs(envelope_attrs, name, "maximum"))

    coords = {
        TIME_DIM: time_variable(ensemble),
        "percentile": xr.Variable(
            "percentile", q, attrs={"units": "percent", "long_name": "percentile across trials"}
        ),
    }
    attrs = dict(ensemble.attrs)
    attrs.update(
        n_trials=n_trials,
        percentiles=[float(v) for v in q],
        percentile_method="linear",
        layout=LAYOUT,
    )
    return xr.Dataset(out, coords=coords, attrs=attrs)


# ----------------------------------------------------------------------------------------------
# Figure
# ----------------------------------------------------------------------------------------------


def band_variables(bands: xr.Dataset) -> list[str]:
    """The ensemble variables summarised in ``bands`` (those with a ``percentile`` dim)."""
    names = [str(n) for n, da in bands.data_vars.items() if "percentile" in da.dims and TIME_DIM in da.dims]
    return ordered_variables(names)








__all__ = [
    "DEFAULT_PERCENTILES",
    "LAYOUT",
    "band_variables",
    "compute_bands",
    "ensemble_variables",
    
]
