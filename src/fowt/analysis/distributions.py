"""PDFs of the pooled states and of the per-trial extremes (MODEL.md §10, the paper's Fig. "density").

:func:`compute_distributions` gives, for every ensemble variable ``v``, three distributions,
indexed by the coordinate ``kind``:

- ``"state"``: the pooled states, every ``stride``-th time sample of every trial (samples 0,
  stride, 2·stride, …; with the study's 0.5 s output and stride 20, one sample every 10 s, as the
  authors did);
- ``"max"`` / ``"min"``: one value per trial, its maximum / minimum over the *whole* time axis
  (every sample, not only the strided ones).

Each is summarised by a histogram with ``bins`` equal bins over its own range, normalised as a
density (``Σ density·width = 1``), and by a Gaussian KDE (``scipy.stats.gaussian_kde``, Scott's
bandwidth, as the authors; summed by :func:`fowt.analysis.kde.gaussian_kde_on_grid`, the same
density to rounding) evaluated on ``kde_points`` points spanning the sample range widened by three
bandwidths on each side. Layout of the result:

=======================  =====================  ==============================================
variable                 dims                   meaning
=======================  =====================  ==============================================
``v_hist_density``       ``(kind, bin)``        histogram density (unit 1/unit of ``v``)
``v_hist_edges``         ``(kind, edge)``       bin edges (``edge`` = ``bin`` + 1; unit of ``v``)
``v_kde_density``        ``(kind, point)``      KDE values (1/unit of ``v``)
``v_kde_x``              ``(kind, point)``      where the KDE is evaluated (unit of ``v``)
``v_count``              ``(kind,)``            number of finite samples behind each PDF
``v_trial_max``          ``(trial,)``           each trial's maximum over time
``v_trial_min``          ``(trial,)``           each trial's minimum over time
=======================  =====================  ==============================================

``kind`` = ``["state", "max", "min"]``; ``trial`` is the ensemble's trial coordinate. Every
variable carries ``units`` and ``long_name`` derived from ``v``'s CF attrs and
``source_variable``. Dataset attrs: the ensemble's attrs plus ``n_trials``, ``n_time``, ``bins``,
``stride``, ``kde_points``, ``kde_bandwidth`` (``"scott"``), ``state_sample_spacing_s`` (when the
time axis is uniform) and ``layout``. NaNs (a diverged trial) are left out of every PDF, and
per-trial extremes skip them like ``Dataset.max("time")`` does. A PDF of fewer than two distinct
values has no KDE (NaN).

The numbers come from the one pass over the ensemble (:mod:`fowt.analysis.ensemble_pass`, in
blocks of at most ``max_block_bytes``), so a lazily opened 10 000-trial store never has to fit in
memory; the pooled states kept per variable are 1/stride of it. Pass ``summary`` to reuse a pass
made for several reductions (:func:`distributions_needs` says what this one needs).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import xarray as xr
from scipy import stats

from fowt.analysis.blocks import DEFAULT_BLOCK_BYTES, TIME_DIM, TRIAL_DIM, ensemble_variables
from fowt.analysis.ensemble_pass import EnsembleSummary, Needs, summarize_ensemble
from fowt.analysis.kde import gaussian_kde_on_grid
from fowt.errors import FowtInputError
from fowt.variables import inverse_units, ordered_variables

KINDS: tuple[str, ...] = ("state", "max", "min")
LAYOUT = (
    "v_hist_density(kind, bin), v_hist_edges(kind, edge), v_kde_density(kind, point), v_kde_x(kind, point), "
    "v_count(kind), v_trial_max(trial), v_trial_min(trial); kind = state | max | min"
)


def _positive_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise FowtInputError(f"{name}: {value!r} is not allowed; use an integer >= {minimum}")
    return int(value)


def histogram_density(samples: np.ndarray, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Density histogram (``bins`` equal bins over the sample range) and its edges; NaN if empty."""
    if samples.size == 0:
        return np.full(bins, np.nan), np.full(bins + 1, np.nan)
    density, edges = np.histogram(samples, bins=bins, density=True)
    return density, edges


def kde_on_grid(samples: np.ndarray, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """``gaussian_kde(samples)`` (Scott) on ``n_points`` spanning the range ± 3 bandwidths.

    SciPy gives the bandwidth; the sum is :func:`fowt.analysis.kde.gaussian_kde_on_grid` (the same
    density to rounding, without the kernels that round to nothing).

    Returns (x, density); the density is NaN when the KDE is undefined (fewer than two distinct
    values), with x spanning the range ± 0.5.
    """
    if samples.size == 0:
        return np.full(n_points, np.nan), np.full(n_points, np.nan)
    lo, hi = float(samples.min()), float(samples.max())
    if samples.size < 2 or lo == hi:
        return np.linspace(lo - 0.5, hi + 0.5, n_points), np.full(n_points, np.nan)
    try:
        kde = stats.gaussian_kde(samples)
    except (np.linalg.LinAlgError, ValueError):  # numerically singular spread
        return np.linspace(lo - 0.5, hi + 0.5, n_points), np.full(n_points, np.nan)
    bandwidth = float(np.sqrt(kde.covariance[0, 0]))
    x = np.linspace(lo - 3.0 * bandwidth, hi + 3.0 * bandwidth, n_points)
    return x, gaussian_kde_on_grid(samples, x, bandwidth)


def _sample_spacing_s(ensemble: xr.Dataset, stride: int) -> float | None:
    if TIME_DIM not in ensemble.coords or ensemble.sizes[TIME_DIM] < 2:
        return None
    t = np.asarray(ensemble[TIME_DIM].values)
    if not np.issubdtype(t.dtype, np.number):
        return None
    step = np.diff(t.astype(float))
    if not np.allclose(step, step[0], rtol=1e-9, atol=0.0):
        return None
    return float(step[0] * stride)


def distributions_needs(ensemble: xr.Dataset, stride: int = 20, variables: Sequence[str] | None = None) -> Needs:
    """What :func:`compute_distributions` needs from the pass over ``ensemble``."""
    names = tuple(ensemble_variables(ensemble, variables))
    stride = _positive_int("stride", stride, 1)
    return Needs(extreme_variables=names, pooled=tuple((name, stride) for name in names))


def compute_distributions(
    ensemble: xr.Dataset,
    bins: int = 100,
    stride: int = 20,
    *,
    kde_points: int = 256,
    variables: Sequence[str] | None = None,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
    summary: EnsembleSummary | None = None,
) -> xr.Dataset:
    """Pooled-state and per-trial max/min PDFs (histogram + KDE) of every (trial, time) variable.

    See the module docstring for the layout. ``stride`` thins the pooled states (every
    ``stride``-th time sample of every trial); the extremes use every sample.
    """
    bins = _positive_int("bins", bins, 1)
    stride = _positive_int("stride", stride, 1)
    kde_points = _positive_int("kde_points", kde_points, 2)
    names = ensemble_variables(ensemble, variables)
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    n_time = int(ensemble.sizes[TIME_DIM])
    if summary is None:
        summary = summarize_ensemble(ensemble, distributions_needs(ensemble, stride, names),
                                     max_block_bytes=max_block_bytes)

    out: dict[str, xr.DataArray] = {}
    for name in names:
        da = ensemble[name]
        trial_max = summary.extremes[(name, "max")].value
        trial_min = summary.extremes[(name, "min")].value
        samples = {"state": summary.pooled[(name, stride)], "max": trial_max, "min": trial_min}
        densities, edges, kde_x, kde_y, counts = [], [], [], [], []
        for kind in KINDS:
            finite = samples[kind][np.isfinite(samples[kind])]
            d, e = histogram_density(finite, bins)
            x, y = kde_on_grid(finite, kde_points)
            densities.append(d)
            edges.append(e)
            kde_x.append(x)
            kde_y.append(y)
            counts.append(finite.size)

        units = da.attrs.get("units")
        long_name = str(da.attrs.get("long_name") or name.replace("_", " "))
        value_attrs = {k: v for k, v in da.attrs.items() if k in ("units", "standard_name")}
        density_attrs = {"units": inverse_units(units), "source_variable": name}
        out[f"{name}_hist_density"] = xr.DataArray(
            np.array(densities),
            dims=("kind", "bin"),
            attrs={**density_attrs, "long_name": f"histogram density of {long_name}"},
        )
        out[f"{name}_hist_edges"] = xr.DataArray(
            np.array(edges),
            dims=("kind", "edge"),
            attrs={**value_attrs, "long_name": f"{long_name} (histogram bin edges)", "source_variable": name},
        )
        out[f"{name}_kde_density"] = xr.DataArray(
            np.array(kde_y),
            dims=("kind", "point"),
            attrs={**density_attrs, "long_name": f"kernel density estimate of {long_name}"},
        )
        out[f"{name}_kde_x"] = xr.DataArray(
            np.array(kde_x),
            dims=("kind", "point"),
            attrs={**value_attrs, "long_name": f"{long_name} (KDE evaluation points)", "source_variable": name},
        )
        out[f"{name}_count"] = xr.DataArray(
            np.array(counts, dtype=np.int64),
            dims=("kind",),
            attrs={"units": "1", "long_name": f"number of samples of {long_name}", "source_variable": name},
        )
        for which, values in (("max", trial_max), ("min", trial_min)):
            word = "maximum" if which == "max" else "minimum"
            out[f"{name}_trial_{which}"] = xr.DataArray(
                values,
                dims=(TRIAL_DIM,),
                attrs={
                    **{k: v for k, v in da.attrs.items() if k != "cell_methods"},
                    "long_name": f"{long_name} (per-trial {word} over time)",
                    "cell_methods": f"time: {word}",
                    "source_variable": name,
                },
            )

    coords: dict[str, Any] = {"kind": ("kind", list(KINDS))}
    if TRIAL_DIM in ensemble.coords:
        trial = ensemble[TRIAL_DIM]
        coords[TRIAL_DIM] = xr.Variable(TRIAL_DIM, np.asarray(trial.values), attrs=dict(trial.attrs))
    attrs = dict(ensemble.attrs)
    attrs.update(
        n_trials=n_trials,
        n_time=n_time,
        bins=bins,
        stride=stride,
        kde_points=kde_points,
        kde_bandwidth="scott",
        layout=LAYOUT,
    )
    spacing = _sample_spacing_s(ensemble, stride)
    if spacing is not None:
        attrs["state_sample_spacing_s"] = spacing
    return xr.Dataset(out, coords=coords, attrs=attrs)


# ----------------------------------------------------------------------------------------------
# Figure
# ----------------------------------------------------------------------------------------------


def distribution_variables(dist: xr.Dataset) -> list[str]:
    """The ensemble variables summarised in ``dist``."""
    suffix = "_hist_density"
    names = [str(n)[: -len(suffix)] for n in dist.data_vars if str(n).endswith(suffix)]
    return ordered_variables(names)


__all__ = ["KINDS", "LAYOUT", "compute_distributions", "distribution_variables", "distributions_needs"]
