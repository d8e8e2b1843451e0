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

The numbers come from the one pass over the ensemble (:func:`fowt.analysis.ensemble_pass.summarize_ensemble`),
which reads every trial of a range of times at once; pass ``summary`` to reuse a pass made for
several reductions (:func:`bands_needs` says what this one needs). Blocks only change where a
computation starts and ends, never its values, so the result is the same for any block size.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import xarray as xr

from fowt.analysis.blocks import DEFAULT_BLOCK_BYTES, TIME_DIM, TRIAL_DIM, ensemble_variables, time_variable
from fowt.analysis.ensemble_pass import EnsembleSummary, Needs, summarize_ensemble
from fowt.errors import FowtInputError
from fowt.variables import ordered_variables

DEFAULT_PERCENTILES: tuple[float, ...] = (1.0, 5.0, 12.5, 37.5, 50.0, 62.5, 87.5, 95.0, 99.0)
LAYOUT = "v(percentile, time) percentiles across trials; v_min(time), v_max(time) envelopes"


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


def _envelope_attrs(attrs: dict[str, Any], name: str, which: str) -> dict[str, Any]:
    out = dict(attrs)
    base = attrs.get("long_name") or name.replace("_", " ")
    out["long_name"] = f"{base} ({which} over trials)"
    out["cell_methods"] = f"trial: {which}"
    out["source_variable"] = name
    return out


def bands_needs(ensemble: xr.Dataset, percentiles: Sequence[float] = DEFAULT_PERCENTILES,
                variables: Sequence[str] | None = None) -> Needs:
    """What :func:`compute_bands` needs from the pass over ``ensemble``."""
    return Needs(band_variables=tuple(ensemble_variables(ensemble, variables)),
                 percentiles=tuple(_check_percentiles(percentiles).tolist()))


def compute_bands(
    ensemble: xr.Dataset,
    percentiles: Sequence[float] = DEFAULT_PERCENTILES,
    *,
    variables: Sequence[str] | None = None,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
    summary: EnsembleSummary | None = None,
) -> xr.Dataset:
    """Per-time percentiles and min/max across trials of every (trial, time) variable.

    ``ensemble`` may be in memory, dask-backed or lazily opened from Zarr; ``summary`` is a pass over
    it made with (at least) :func:`bands_needs`, else one is made here, in blocks of at most
    ``max_block_bytes``. ``variables`` restricts the reduction to some variables. The layout of
    the result is described in the module docstring.
    """
    q = _check_percentiles(percentiles)
    names = ensemble_variables(ensemble, variables)
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    if summary is None:
        summary = summarize_ensemble(ensemble, bands_needs(ensemble, q, names), max_block_bytes=max_block_bytes)

    out: dict[str, xr.DataArray] = {}
    for name in names:
        da = ensemble[name]
        stats = summary.band(name, q)
        attrs = dict(da.attrs)
        attrs.update(cell_methods="trial: percentile", source_variable=name, n_missing=stats.n_missing)
        out[name] = xr.DataArray(stats.percentiles, dims=("percentile", TIME_DIM), attrs=attrs)
        envelope_attrs = {k: v for k, v in attrs.items() if k != "cell_methods"}
        out[f"{name}_min"] = xr.DataArray(stats.minimum, dims=(TIME_DIM,),
                                          attrs=_envelope_attrs(envelope_attrs, name, "minimum"))
        out[f"{name}_max"] = xr.DataArray(stats.maximum, dims=(TIME_DIM,),
                                          attrs=_envelope_attrs(envelope_attrs, name, "maximum"))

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


def band_variables(bands: xr.Dataset) -> list[str]:
    """The ensemble variables summarised in ``bands`` (those with a ``percentile`` dim)."""
    names = [str(n) for n, da in bands.data_vars.items() if "percentile" in da.dims and TIME_DIM in da.dims]
    return ordered_variables(names)


__all__ = [
    "DEFAULT_PERCENTILES",
    "LAYOUT",
    "band_variables",
    "bands_needs",
    "compute_bands",
    "ensemble_variables",
]
