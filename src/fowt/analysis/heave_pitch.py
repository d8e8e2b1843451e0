"""Are heave and pitch anomalies collocated? (paper §III.B.4, MODEL.md §10 "Heave–pitch correlation").

Binned scatter (:func:`binned_scatter`)
    The pooled samples (every ``stride``-th time sample of every trial: samples 0, stride,
    2·stride, …; with the study's 0.5 s output and stride 20 one every 10 s, as the authors) of
    ``x`` (default heave) and ``y`` (default pitch) are paired; the range of ``x`` is split into
    ``bins`` equal intervals (the last one closed) and ``y`` is summarised per interval. The
    paper's figure is ``x="heave", y="pitch", bins=100``; the authors' stored script bins pitch
    into 500 intervals and averages heave (``x="pitch", y="heave", bins=500``). Layout:

    =================  ======================  ==========================================
    variable           dims                    meaning
    =================  ======================  ==========================================
    ``x_edges``        ``(edge,)``             bin edges (unit of ``x``)
    ``x_center``       ``(bin,)``              bin midpoints
    ``x_mean``         ``(bin,)``              mean ``x`` of the samples in the bin
    ``count``          ``(bin,)``              samples in the bin
    ``y_mean``         ``(bin,)``              mean ``y`` per bin (NaN if empty)
    ``y_std``          ``(bin,)``              standard deviation of ``y`` per bin
    ``y_percentile``   ``(percentile, bin)``   percentiles of ``y`` per bin (linear)
    =================  ======================  ==========================================

    Attrs: ``x``, ``y`` (variable names), ``x_units``, ``y_units``, ``pearson_r`` (Pearson's r of
    the pooled pairs), ``slope`` (least-squares slope of ``y`` on ``x``, unit y/x),
    ``binned_r`` (count-weighted correlation of the bin means with the bin centres),
    ``n_samples``, ``bins``, ``stride``, ``layout``. Pooled samples are serially correlated,
    so no p-value is given for r.

Conditional PDFs (:func:`conditional_pdfs`)
    For each direction ``given`` ∈ (a, b) with ``response`` the other variable: the PDF of the
    response over all pooled samples (kind ``all``), at the times of the given variable's
    extreme maxima (``at_max``) and at its extreme minima (``at_min``). "Extreme" is, with
    ``mode="trial"`` (default, like the paper's extreme-value PDFs), each trial's maximum /
    minimum of the given variable (one sample per trial, over all time samples); with
    ``mode="threshold"``, every pooled sample where the given variable is above its pooled
    ``1 − tail`` quantile / below its ``tail`` quantile. Layout (coordinates ``given``,
    ``kind`` = all | at_max | at_min, ``pair`` = at_max~at_min | at_max~all | at_min~all,
    ``percentile``; the coordinate ``response(given)`` names the response and
    ``response_units(given)`` its unit):

    ================  ============================  =========================================
    ``density``       ``(given, kind, bin)``        histogram density, common edges per given
    ``edges``         ``(given, edge)``             bin edges over the range of all samples
    ``count``         ``(given, kind)``             samples behind each PDF
    ``mean``          ``(given, kind)``             mean of each sample
    ``percentiles``   ``(given, kind, percentile)`` percentiles of each sample (the regions)
    ``overlap``       ``(given, pair)``             overlap coefficient Σ min(p, q)·width (1 = same)
    ``ks_statistic``  ``(given, pair)``             two-sample Kolmogorov–Smirnov statistic
    ``ks_pvalue``     ``(given, pair)``             its p-value (meaningful for mode "trial")
    ================  ============================  =========================================

    One variable holds two responses in different units along ``given``, so the stored product
    is :func:`pdfs_by_response`: the same numbers, one variable per response (``pitch_density``,
    ``pitch_edges``, ``pitch_mean``, ``pitch_percentiles``, ``pitch_count``, and for heave), each
    in its own UDUNITS unit; ``overlap``, ``ks_statistic``, ``ks_pvalue`` (dimensionless) keep
    ``given``.

Both take their samples from the one pass over the ensemble (:mod:`fowt.analysis.ensemble_pass`,
blocks of at most ``max_block_bytes``); pass ``summary`` to reuse a pass made for several
reductions (:func:`heave_pitch_needs` says what these need).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr
from scipy import stats

from fowt.analysis import defaults
from fowt.analysis.blocks import DEFAULT_BLOCK_BYTES, TRIAL_DIM, ensemble_variables
from fowt.analysis.ensemble_pass import EnsembleSummary, Needs, summarize_ensemble
from fowt.errors import FowtInputError
from fowt.variables import inverse_units

DEFAULT_PERCENTILES: tuple[float, ...] = (12.5, 37.5, 50.0, 62.5, 87.5)
BINNED_LAYOUT = (
    "x_edges(edge), x_center(bin), x_mean(bin), count(bin), y_mean(bin), y_std(bin), y_percentile(percentile, bin)"
)
PDF_LAYOUT = (
    "density(given, kind, bin), edges(given, edge), count(given, kind), mean(given, kind), "
    "percentiles(given, kind, percentile), overlap/ks_statistic/ks_pvalue(given, pair)"
)
PDF_KINDS: tuple[str, ...] = ("all", "at_max", "at_min")
PAIRS: tuple[tuple[str, str], ...] = (("at_max", "at_min"), ("at_max", "all"), ("at_min", "all"))
MODES = defaults.PDF_MODES


def _percentiles(percentiles: Sequence[float]) -> np.ndarray:
    try:
        q = np.asarray(list(percentiles), dtype=np.float64)
    except (TypeError, ValueError):
        raise FowtInputError(f"percentiles: {percentiles!r} is not allowed; give numbers from 0 to 100") from None
    if q.ndim != 1 or q.size == 0 or not np.all(np.isfinite(q)) or np.any(q < 0.0) or np.any(q > 100.0):
        raise FowtInputError(f"percentiles: {list(percentiles)!r} is not allowed; give numbers from 0 to 100")
    return np.unique(q)


def _int_at_least(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise FowtInputError(f"{name}: {value!r} is not allowed; use an integer >= {minimum}")
    return int(value)


def _pair_names(ensemble: xr.Dataset, x: str, y: str) -> None:
    if x == y:
        raise FowtInputError(f"heave-pitch: x and y are both {x!r}; give two different variables")
    ensemble_variables(ensemble, [x, y])


def heave_pitch_needs(ensemble: xr.Dataset, a: str = "heave", b: str = "pitch", *, stride: int = 20,
                      mode: str = defaults.PDF_MODE) -> Needs:
    """What :func:`binned_scatter` (both ways) and :func:`conditional_pdfs` of ``a`` and ``b`` need from
    the pass over ``ensemble``: their pooled samples and, for ``mode="trial"``, each one's extremes."""
    _pair_names(ensemble, a, b)
    stride = _int_at_least("stride", stride, 1)
    extremes = (a, b) if mode == "trial" else ()
    return Needs(extreme_variables=extremes, channels=extremes, pooled=((a, stride), (b, stride)))


def _summary(ensemble: xr.Dataset, summary: EnsembleSummary | None, needs: Needs,
             max_block_bytes: int) -> EnsembleSummary:
    return summary if summary is not None else summarize_ensemble(ensemble, needs, max_block_bytes=max_block_bytes)


def _pooled_pairs(summary: EnsembleSummary, x: str, y: str, stride: int) -> tuple[np.ndarray, np.ndarray]:
    xv, yv = summary.pooled[(x, stride)], summary.pooled[(y, stride)]
    keep = np.isfinite(xv) & np.isfinite(yv)
    return xv[keep], yv[keep]


def _bin_index(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Index of the equal-width bin of each value; the last bin is closed on the right."""
    idx = np.searchsorted(edges, values, side="right") - 1
    return np.clip(idx, 0, edges.size - 2)


def binned_scatter(
    ensemble: xr.Dataset,
    x: str = "heave",
    y: str = "pitch",
    bins: int = 100,
    stride: int = 20,
    percentiles: Sequence[float] = DEFAULT_PERCENTILES,
    *,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
    summary: EnsembleSummary | None = None,
) -> xr.Dataset:
    """Mean (and percentiles) of ``y`` in ``bins`` equal intervals of ``x``; layout in the module doc."""
    bins = _int_at_least("bins", bins, 1)
    stride = _int_at_least("stride", stride, 1)
    q = _percentiles(percentiles)
    _pair_names(ensemble, x, y)
    summary = _summary(ensemble, summary, Needs(pooled=((x, stride), (y, stride))), max_block_bytes)
    xv, yv = _pooled_pairs(summary, x, y, stride)
    if xv.size < 2:
        raise FowtInputError(f"heave-pitch: only {xv.size} finite ({x}, {y}) pairs; need at least 2")
    lo, hi = float(xv.min()), float(xv.max())
    if lo == hi:
        raise FowtInputError(f"heave-pitch: {x} is constant ({lo:g}); it cannot be binned")
    edges = np.linspace(lo, hi, bins + 1)
    idx = _bin_index(xv, edges)
    order = np.argsort(idx, kind="stable")
    idx_sorted, y_sorted, x_sorted = idx[order], yv[order], xv[order]
    bounds = np.searchsorted(idx_sorted, np.arange(bins + 1))
    count = np.diff(bounds)
    y_mean = np.full(bins, np.nan)
    y_std = np.full(bins, np.nan)
    x_mean = np.full(bins, np.nan)
    y_pct = np.full((q.size, bins), np.nan)
    for b in range(bins):
        s = slice(bounds[b], bounds[b + 1])
        if count[b] == 0:
            continue
        seg = y_sorted[s]
        y_mean[b] = seg.mean()
        y_std[b] = seg.std()
        x_mean[b] = x_sorted[s].mean()
        y_pct[:, b] = np.percentile(seg, q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = float(np.corrcoef(xv, yv)[0, 1]) if np.std(yv) > 0 else float("nan")
    slope = float(np.polyfit(xv, yv, 1)[0])
    centers = 0.5 * (edges[:-1] + edges[1:])
    filled = count > 0
    binned_r = float("nan")
    if filled.sum() > 2:
        w = count[filled].astype(float)
        cx, cy = centers[filled], y_mean[filled]
        mx, my = np.average(cx, weights=w), np.average(cy, weights=w)
        cov = np.average((cx - mx) * (cy - my), weights=w)
        var = np.average((cx - mx) ** 2, weights=w) * np.average((cy - my) ** 2, weights=w)
        binned_r = float(cov / np.sqrt(var)) if var > 0 else float("nan")

    x_attrs, y_attrs = ensemble[x].attrs, ensemble[y].attrs
    x_units, y_units = str(x_attrs.get("units", "")), str(y_attrs.get("units", ""))
    x_name = str(x_attrs.get("long_name") or x.replace("_", " "))
    y_name = str(y_attrs.get("long_name") or y.replace("_", " "))
    ds = xr.Dataset(
        {
            "x_edges": ("edge", edges, {"units": x_units, "long_name": f"{x_name} (bin edges)"}),
            "x_center": ("bin", centers, {"units": x_units, "long_name": f"{x_name} (bin centre)"}),
            "x_mean": ("bin", x_mean, {"units": x_units, "long_name": f"mean {x_name} in the bin"}),
            "count": ("bin", count.astype(np.int64), {"units": "1", "long_name": "samples in the bin"}),
            "y_mean": ("bin", y_mean, {"units": y_units, "long_name": f"mean {y_name} in the bin"}),
            "y_std": ("bin", y_std, {"units": y_units, "long_name": f"standard deviation of {y_name} in the bin"}),
            "y_percentile": (("percentile", "bin"), y_pct,
                             {"units": y_units, "long_name": f"percentiles of {y_name} in the bin"}),
        },
        coords={
            "bin": np.arange(bins),
            "percentile": ("percentile", q, {"units": "percent", "long_name": "percentile within the bin"}),
        },
        attrs={
            "x": x, "y": y, "x_units": x_units, "y_units": y_units,
            "pearson_r": r, "slope": slope, "binned_r": binned_r,
            "n_samples": int(xv.size), "bins": bins, "stride": stride,
            "percentiles": [float(v) for v in q], "layout": BINNED_LAYOUT,
        },
    )
    return ds


def _overlap(p: np.ndarray, q: np.ndarray, widths: np.ndarray) -> float:
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        return float("nan")
    return float(np.sum(np.minimum(p, q) * widths))


def conditional_pdfs(
    ensemble: xr.Dataset,
    a: str = "heave",
    b: str = "pitch",
    *,
    mode: str = defaults.PDF_MODE,
    tail: float = defaults.PDF_TAIL,
    bins: int = 100,
    stride: int = 20,
    percentiles: Sequence[float] = DEFAULT_PERCENTILES,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
    summary: EnsembleSummary | None = None,
) -> xr.Dataset:
    """PDFs of ``b`` at extreme ``a`` and of ``a`` at extreme ``b`` against their pooled PDFs.

    Layout and the meaning of ``mode`` / ``tail`` in the module docstring.
    """
    if mode not in MODES:
        raise FowtInputError(f"mode: {mode!r} is not allowed; use 'trial' or 'threshold'")
    if isinstance(tail, bool) or not isinstance(tail, (int, float)) or not 0.0 < tail < 0.5:
        raise FowtInputError(f"tail: {tail!r} is not allowed; use a fraction between 0 and 0.5")
    bins = _int_at_least("bins", bins, 1)
    stride = _int_at_least("stride", stride, 1)
    q = _percentiles(percentiles)
    _pair_names(ensemble, a, b)
    summary = _summary(ensemble, summary, heave_pitch_needs(ensemble, a, b, stride=stride, mode=mode), max_block_bytes)
    at_ext: dict[tuple[str, str], list[np.ndarray]] = {}
    if mode == "trial":
        for given, response in ((a, b), (b, a)):
            for kind in ("max", "min"):
                extreme = summary.extremes[(given, kind)]
                at_ext[(given, f"at_{kind}")] = [extreme.channels[response][extreme.valid]]
    pa, pb = summary.pooled[(a, stride)], summary.pooled[(b, stride)]
    both = np.isfinite(pa) & np.isfinite(pb)
    pa, pb = pa[both], pb[both]
    if pa.size < 2:
        raise FowtInputError(f"conditional PDFs: only {pa.size} finite ({a}, {b}) pairs; need at least 2")
    pooled_values = {a: pa, b: pb}
    if mode == "threshold":
        for given, response in ((a, b), (b, a)):
            gv, rv = pooled_values[given], pooled_values[response]
            lo, hi = np.quantile(gv, [tail, 1.0 - tail])
            at_ext[(given, "at_max")] = [rv[gv >= hi]]
            at_ext[(given, "at_min")] = [rv[gv <= lo]]

    givens = [a, b]
    density = np.full((2, 3, bins), np.nan)
    edges_all = np.full((2, bins + 1), np.nan)
    count = np.zeros((2, 3), dtype=np.int64)
    mean = np.full((2, 3), np.nan)
    pct = np.full((2, 3, q.size), np.nan)
    overlap = np.full((2, len(PAIRS)), np.nan)
    ks_stat = np.full((2, len(PAIRS)), np.nan)
    ks_p = np.full((2, len(PAIRS)), np.nan)
    responses, units = [], []
    for gi, given in enumerate(givens):
        response = b if given == a else a
        responses.append(response)
        units.append(str(ensemble[response].attrs.get("units", "")))
        samples = {"all": pooled_values[response]}
        for kind in ("at_max", "at_min"):
            parts = at_ext[(given, kind)]
            s = np.concatenate(parts) if parts else np.empty(0)
            samples[kind] = s[np.isfinite(s)]
        union = np.concatenate([samples[k] for k in PDF_KINDS])
        lo, hi = float(union.min()), float(union.max())
        if lo == hi:
            lo, hi = lo - 0.5, hi + 0.5
        edges = np.linspace(lo, hi, bins + 1)
        edges_all[gi] = edges
        widths = np.diff(edges)
        for ki, kind in enumerate(PDF_KINDS):
            s = samples[kind]
            count[gi, ki] = s.size
            if s.size:
                hist, _ = np.histogram(s, bins=edges)
                density[gi, ki] = hist / (s.size * widths)
                mean[gi, ki] = s.mean()
                pct[gi, ki] = np.percentile(s, q)
        for pi, (k1, k2) in enumerate(PAIRS):
            i1, i2 = PDF_KINDS.index(k1), PDF_KINDS.index(k2)
            overlap[gi, pi] = _overlap(density[gi, i1], density[gi, i2], widths)
            if samples[k1].size and samples[k2].size:
                result = stats.ks_2samp(samples[k1], samples[k2])
                ks_stat[gi, pi], ks_p[gi, pi] = float(result.statistic), float(result.pvalue)

    pair_names = [f"{k1}~{k2}" for k1, k2 in PAIRS]
    return xr.Dataset(
        {
            "density": (("given", "kind", "bin"), density,
                         {"long_name": "histogram density of the response (per unit of response_units)"}),
            "edges": (("given", "edge"), edges_all, {"long_name": "bin edges of the response (in response_units)"}),
            "count": (("given", "kind"), count, {"units": "1", "long_name": "samples behind the PDF"}),
            "mean": (("given", "kind"), mean, {"long_name": "mean of the response (in response_units)"}),
            "percentiles": (("given", "kind", "percentile"), pct,
                            {"long_name": "percentiles of the response (in response_units)"}),
            "overlap": (("given", "pair"), overlap, {"units": "1", "long_name": "overlap coefficient of two PDFs"}),
            "ks_statistic": (("given", "pair"), ks_stat, {"units": "1", "long_name": "two-sample KS statistic"}),
            "ks_pvalue": (("given", "pair"), ks_p, {"units": "1", "long_name": "two-sample KS p-value"}),
        },
        coords={
            "given": givens,
            "kind": list(PDF_KINDS),
            "pair": pair_names,
            "percentile": ("percentile", q, {"units": "percent"}),
            "response": ("given", responses),
            "response_units": ("given", units),
        },
        attrs={
            "a": a, "b": b, "mode": mode, "tail": float(tail), "bins": bins, "stride": stride,
            "n_trials": int(ensemble.sizes[TRIAL_DIM]), "percentiles": [float(v) for v in q], "layout": PDF_LAYOUT,
        },
    )


def pdfs_by_response(pdfs: xr.Dataset) -> xr.Dataset:
    """:func:`conditional_pdfs`' result with one variable per response, each in its own unit
    (``<response>_density`` in the inverse of the response's unit, ``<response>_edges``,
    ``_mean``, ``_percentiles`` in it, ``<response>_count``); the dimensionless comparisons keep
    their ``given`` axis."""
    out = pdfs[["overlap", "ks_statistic", "ks_pvalue"]].drop_vars(["response", "response_units"])
    for given in pdfs["given"].values:
        response = str(pdfs["response"].sel(given=given).values)
        units = str(pdfs["response_units"].sel(given=given).values)
        for name, long_name, unit in (
            ("density", f"histogram density of {response} (at extreme {given})", inverse_units(units)),
            ("edges", f"{response} (histogram bin edges)", units),
            ("mean", f"mean of {response} (at extreme {given})", units),
            ("percentiles", f"percentiles of {response} (at extreme {given})", units),
            ("count", f"samples behind each PDF of {response}", "1"),
        ):
            var = pdfs[name].sel(given=given, drop=True).drop_vars(["response", "response_units"], errors="ignore")
            out[f"{response}_{name}"] = var.assign_attrs(long_name=long_name, units=unit, response=response,
                                                         given=str(given))
    return out.assign_attrs(pdfs.attrs)


__all__ = ["DEFAULT_PERCENTILES", "binned_scatter", "conditional_pdfs", "heave_pitch_needs", "pdfs_by_response"]
