"""Per-trial extremes, the co-occurrence table and generalized-extreme-value fits (paper §III.A).

Per-trial extremes (:func:`trial_extremes`)
    For every (trial, time) variable ``v`` of the ensemble, a Dataset over ``trial`` with

    ======================  ==========  ===================================================
    variable                dims        meaning
    ======================  ==========  ===================================================
    ``v_max``               ``trial``   the trial's maximum over all its time samples
    ``v_min``               ``trial``   the trial's minimum
    ``v_time_of_max``       ``trial``   time (s, the ensemble's time axis) of the maximum
    ``v_time_of_min``       ``trial``   time of the minimum
    ======================  ==========  ===================================================

    The first occurrence wins on ties (``numpy.argmax``). NaNs are skipped; an all-NaN trial
    gives NaN values and times. Attrs: the ensemble's attrs plus ``n_trials``, ``n_time``,
    ``layout``.

Co-occurrence (:func:`cooccurrence`; pCrunch's "extreme event table")
    A *long* pandas DataFrame with one row per (trial, extreme variable, kind):

    - ``trial`` (int), ``variable`` (the channel whose extreme this row is), ``kind``
      (``"max"`` | ``"min"``), ``time_s`` (when it happened, first occurrence), ``sample``
      (its index on the time axis);
    - then one column per channel (the ensemble's variables in the paper's panel order) holding
      that channel's value at ``time_s`` in the same trial. So ``row[row.variable]`` is the
      extreme itself.

    Rows are ordered by trial, then variable (panel order), then ``max`` before ``min``. All-NaN
    trials of a variable are left out.

GEV fits (:func:`fit_gev`)
    Maximum-likelihood fit of ``scipy.stats.genextreme`` to a sample of per-trial maxima (or of
    minima, as ``-max(-x)``), made on the standardised sample (median 0, standard deviation 1) from
    its probability-weighted-moment estimate and mapped back, so the fit does not depend on the
    units or origin of the data; non-parametric bootstrap confidence intervals (resample the trials
    with replacement, refit in the same standardised space, percentile interval; refits that do not
    converge are counted in the row's ``note``) and "once in N trials" return levels: the
    level a single trial's maximum exceeds with probability 1/N, ``genextreme.isf(1/N, ...)``
    (for minima: the level a trial's minimum falls below with probability 1/N). The shape is
    reported in both conventions: ``shape_c`` is SciPy's (and pyextremes') ``c``, ``shape_xi =
    -c`` the climate convention (ξ > 0 heavy upper tail, ξ < 0 bounded). See :func:`fit_gev` for
    the keys of the result.

:func:`summarize_extremes` runs one pass over the ensemble for the extremes and the
co-occurrence table and fits a GEV to the maxima and minima of each requested variable; its
``gev`` table (one row per variable and kind) is flat and writes to CSV as is.

The extremes and the channels' values at them come from the one pass over the ensemble
(:mod:`fowt.analysis.ensemble_pass`, in blocks of at most ``max_block_bytes``), so a lazily
opened 10 000-trial store is never loaded whole; pass ``summary`` to reuse a pass made for several
reductions (:func:`extremes_needs`). Results do not depend on the block size.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from scipy import stats

from fowt.analysis import defaults
from fowt.analysis.blocks import DEFAULT_BLOCK_BYTES, TIME_DIM, TRIAL_DIM, ensemble_variables
from fowt.analysis.ensemble_pass import EXTREME_KINDS, EnsembleSummary, Needs, summarize_ensemble
from fowt.analysis.resampling import fit_gev_weighted, standardisation
from fowt.errors import FowtInputError

DEFAULT_RETURN_PERIODS = defaults.RETURN_PERIODS
KINDS: tuple[str, ...] = EXTREME_KINDS
LAYOUT = "v_max(trial), v_min(trial), v_time_of_max(trial), v_time_of_min(trial)"
PARAMETERS: tuple[str, ...] = ("shape_c", "shape_xi", "loc", "scale")

logger = logging.getLogger(__name__)


# ----------------------------------------------------------------------------------------------
# One pass over the ensemble: extremes and the values of every channel at them
# ----------------------------------------------------------------------------------------------


def _trial_coordinate(ensemble: xr.Dataset) -> np.ndarray:
    if TRIAL_DIM in ensemble.coords:
        return np.asarray(ensemble[TRIAL_DIM].values)
    return np.arange(ensemble.sizes[TRIAL_DIM])


def extremes_needs(ensemble: xr.Dataset, variables: Sequence[str] | None = None, *, with_table: bool = True) -> Needs:
    """What the extremes of ``variables`` (every one by default) need from the pass over ``ensemble``;
    ``with_table``: every channel's value at them too (the co-occurrence table)."""
    names = tuple(ensemble_variables(ensemble, variables))
    return Needs(extreme_variables=names, channels=tuple(ensemble_variables(ensemble)) if with_table else ())


def _extreme_pass(
    ensemble: xr.Dataset,
    variables: Sequence[str] | None,
    max_block_bytes: int,
    with_table: bool,
    summary: EnsembleSummary | None = None,
) -> tuple[xr.Dataset, pd.DataFrame | None]:
    names = ensemble_variables(ensemble, variables)
    channels = ensemble_variables(ensemble)
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    n_time = int(ensemble.sizes[TIME_DIM])
    times = np.asarray(ensemble[TIME_DIM].values, dtype=np.float64) if TIME_DIM in ensemble.coords else np.arange(
        n_time, dtype=np.float64
    )
    trials = _trial_coordinate(ensemble)
    if summary is None:
        summary = summarize_ensemble(ensemble, extremes_needs(ensemble, names, with_table=with_table),
                                     max_block_bytes=max_block_bytes)
    values = {n: {k: summary.extremes[(n, k)].value for k in KINDS} for n in names}
    when = {n: {k: np.where(summary.extremes[(n, k)].valid, times[summary.extremes[(n, k)].sample], np.nan)
                for k in KINDS} for n in names}

    out: dict[str, xr.DataArray] = {}
    for name in names:
        attrs = {k: v for k, v in ensemble[name].attrs.items() if k != "cell_methods"}
        long_name = str(attrs.get("long_name") or name.replace("_", " "))
        for kind in KINDS:
            word = "maximum" if kind == "max" else "minimum"
            out[f"{name}_{kind}"] = xr.DataArray(
                values[name][kind], dims=(TRIAL_DIM,),
                attrs={**attrs, "long_name": f"{long_name} (per-trial {word})", "cell_methods": f"time: {word}",
                       "source_variable": name},
            )
            out[f"{name}_time_of_{kind}"] = xr.DataArray(
                when[name][kind], dims=(TRIAL_DIM,),
                attrs={"units": "s", "long_name": f"time of the per-trial {word} of {long_name}",
                       "source_variable": name},
            )
    coords = {TRIAL_DIM: xr.Variable(TRIAL_DIM, trials, attrs=dict(ensemble[TRIAL_DIM].attrs)
                                     if TRIAL_DIM in ensemble.coords else {})}
    attrs = dict(ensemble.attrs)
    attrs.update(n_trials=n_trials, n_time=n_time, layout=LAYOUT)
    extremes = xr.Dataset(out, coords=coords, attrs=attrs)
    table = _cooccurrence_table(summary, names, channels, trials, times) if with_table else None
    return extremes, table


def _cooccurrence_table(summary: EnsembleSummary, names: Sequence[str], channels: Sequence[str],
                        trials: np.ndarray, times: np.ndarray) -> pd.DataFrame:
    """One row per (trial, variable, kind) with a finite extreme, in that order: when, and every channel there."""
    picked = [summary.extremes[(name, kind)] for name in names for kind in KINDS]

    def rows(values: list[np.ndarray]) -> np.ndarray:  # (trial, variable, kind) flattened trial-major
        return np.column_stack(values).reshape(-1)

    valid = rows([e.valid for e in picked])
    sample = rows([e.sample for e in picked])[valid]
    frame: dict[str, Any] = {
        "trial": np.repeat(trials, len(picked))[valid],
        "variable": np.tile(np.repeat(np.asarray(names, dtype=object), len(KINDS)), len(trials))[valid],
        "kind": np.tile(np.asarray(KINDS * len(names), dtype=object), len(trials))[valid],
        "time_s": times[sample],
        "sample": sample,
    }
    for channel in channels:
        frame[channel] = rows([e.channels[channel] for e in picked])[valid]
    return pd.DataFrame(frame)


def trial_extremes(
    ensemble: xr.Dataset,
    variables: Sequence[str] | None = None,
    *,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
) -> xr.Dataset:
    """Per-trial maximum and minimum of every (or each named) variable, and when they happen."""
    extremes, _ = _extreme_pass(ensemble, variables, max_block_bytes, with_table=False)
    return extremes


def cooccurrence(
    ensemble: xr.Dataset,
    variables: Sequence[str] | None = None,
    *,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
) -> pd.DataFrame:
    """The long co-occurrence table: every channel's value at each channel's per-trial extreme.

    ``variables`` selects whose extremes get rows; the value columns are always every channel.
    """
    _, table = _extreme_pass(ensemble, variables, max_block_bytes, with_table=True)
    assert table is not None
    return table


# ----------------------------------------------------------------------------------------------
# GEV fits
# ----------------------------------------------------------------------------------------------


def _check_sample(maxima: Any) -> np.ndarray:
    try:
        x = np.asarray(maxima, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise FowtInputError("gev: the sample must be numbers") from None
    x = x[np.isfinite(x)]
    if x.size < 10:
        raise FowtInputError(f"gev: {x.size} finite values are too few for a fit; give at least 10")
    if np.ptp(x) == 0.0:
        raise FowtInputError("gev: every value of the sample is the same; a GEV fit needs spread")
    return x


def _check_periods(return_periods: Sequence[float]) -> np.ndarray:
    try:
        periods = np.asarray(list(return_periods), dtype=np.float64)
    except (TypeError, ValueError):
        raise FowtInputError(f"return_periods: {return_periods!r} is not allowed; give numbers > 1") from None
    if periods.ndim != 1 or periods.size == 0 or not np.all(np.isfinite(periods)) or np.any(periods <= 1.0):
        raise FowtInputError(f"return_periods: {list(return_periods)!r} is not allowed; every value must be > 1")
    return periods


def _pwm_start(z: np.ndarray) -> tuple[float, float, float]:
    """Probability-weighted-moment estimates (c, loc, scale) of a (standardised) sample: the fit's start.

    Hosking, Wallis & Wood (1985): from the sample L-moments l1, l2 and L-skewness t3 = l3/l2,
    c ≈ 7.8590 ζ + 2.9554 ζ² with ζ = 2/(3 + t3) − ln 2/ln 3, scale = l2 c / ((1 − 2^−c) Γ(1 + c)),
    loc = l1 − scale (1 − Γ(1 + c))/c (the Gumbel limits at c = 0). The formula holds for |c| ≲ 0.5,
    so c is clipped there, then halved until every value lies inside the start's support (c = 0
    has no bound), where the log-likelihood is finite.
    """
    ordered = np.sort(z)
    n = ordered.size
    rank = np.arange(n, dtype=np.float64)
    b0 = ordered.mean()
    b1 = np.sum(rank / (n - 1) * ordered) / n
    b2 = np.sum(rank * (rank - 1) / ((n - 1) * (n - 2)) * ordered) / n
    l1, l2, l3 = b0, 2 * b1 - b0, 6 * b2 - 6 * b1 + b0
    zeta = 2.0 / (3.0 + l3 / l2) - math.log(2.0) / math.log(3.0)
    c = float(np.clip(7.8590 * zeta + 2.9554 * zeta**2, -0.5, 0.5))
    while abs(c) >= 1e-8:
        gamma = math.gamma(1.0 + c)
        scale = l2 * c / ((1.0 - 2.0**-c) * gamma)
        loc = l1 - scale * (1.0 - gamma) / c
        if np.all(1.0 - c * (ordered[[0, -1]] - loc) / scale > 0):
            return c, float(loc), float(scale)
        c /= 2.0
    scale = l2 / math.log(2.0)
    return 0.0, float(l1 - np.euler_gamma * scale), float(scale)


def _mle(x: np.ndarray) -> tuple[float, float, float]:
    """The maximum-likelihood (c, loc, scale) of ``x``: made on z = (x − m)/s (median, standard
    deviation) from :func:`_pwm_start`, refined by Newton's method to the likelihood's maximum
    (:func:`fowt.analysis.resampling.fit_gev_weighted`) and mapped back, loc = m + s·loc_z,
    scale = s·scale_z, c unchanged. So it does not depend on the units or the origin of x."""
    centre, spread = standardisation(x)
    c, loc_z, scale_z = _pwm_start((x - centre) / spread)
    start = (c, centre + spread * loc_z, spread * scale_z)
    fitted = fit_gev_weighted(x, np.ones((1, x.size)), start)[0]
    if not np.isfinite(fitted).all():
        raise FowtInputError(f"gev: the likelihood has no regular maximum (moment estimate shape_xi = {0.0 - c:.3g}; "
                             "toward shape_xi <= -1 it grows without bound); the sample cannot be fitted")
    return float(fitted[0]), float(fitted[1]), float(fitted[2])


def return_level(c: float, loc: float, scale: float, period: float | np.ndarray) -> np.ndarray:
    """The level a per-trial maximum exceeds with probability 1/period (GEV, SciPy's shape ``c``)."""
    return stats.genextreme.isf(1.0 / np.asarray(period, dtype=np.float64), c, loc=loc, scale=scale)


def fit_gev(
    maxima: Any,
    n_boot: int = 200,
    seed: int = 0,
    *,
    return_periods: Sequence[float] = defaults.RETURN_PERIODS,
    confidence: float = defaults.CONFIDENCE,
    kind: str = "max",
    label: str = "sample",
) -> dict[str, Any]:
    """Maximum-likelihood GEV fit of per-trial extremes, with bootstrap CIs and return levels.

    The model is SciPy's ``genextreme``: log f(x) = −log σ + (1/c − 1) log(1 − c z) − (1 − c z)^(1/c),
    z = (x − loc)/σ, shape c = −ξ (the Gumbel limit at c = 0); the once-in-N level is
    loc + σ (1 − (−log(1 − 1/N))^c)/c.

    Unit-invariant: the fit is made on the standardised sample z = (x − m)/s (m the median, s the
    standard deviation), started from its probability-weighted-moment estimate (:func:`_pwm_start`),
    refined by Newton's method to the likelihood's maximum and mapped back: loc = m + s·loc_z,
    σ = s·σ_z, c unchanged, so the return levels transform with loc and σ. A sample a·x + b (a > 0)
    gives the same ξ and the transformed loc, scale, return levels and intervals, whatever its units
    and origin. A sample whose likelihood has no maximum (it grows without bound toward ξ ≤ −1, as
    for some short, sharply bounded samples) raises :class:`FowtInputError`.

    ``kind="min"`` fits the minima as maxima of ``-x`` and reports everything back on the
    original scale: ``loc`` and the return levels are negated (a level the minimum falls *below*
    once in N trials), ``shape_*`` and ``scale`` are those of ``-x``.

    The bootstrap resamples the sample with replacement ``n_boot`` times (``numpy`` generator
    seeded with ``seed``), refits every resample at once to its likelihood's maximum in the same
    standardised space (:func:`fowt.analysis.resampling.fit_gev_weighted`, from the full-sample
    estimate) and takes the ``(1 ± confidence)/2`` percentiles. Refits that do not converge are
    left out (``n_boot_ok`` counts the rest); ``note`` then says how many, and a warning is logged
    naming ``label``. An interval of zero width (refits collapsed onto one value, which data with
    spread cannot give) is NaN instead, and ``note`` says so. ``n_boot=0`` skips the bootstrap
    (CIs are NaN).

    Returns a dict with ``kind``, ``n``, ``shape_c``, ``shape_xi``, ``loc``, ``scale``,
    ``loglik``, ``ci`` (``{parameter: (low, high)}``), ``return_periods`` (list),
    ``return_levels`` (``{N: level}``), ``return_level_ci`` (``{N: (low, high)}``),
    ``confidence``, ``n_boot``, ``n_boot_ok``, ``seed`` and ``note`` (empty when all is well).
    """
    if kind not in KINDS:
        raise FowtInputError(f"gev kind: {kind!r} is not allowed; use 'max' or 'min'")
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 0:
        raise FowtInputError(f"n_boot: {n_boot!r} is not allowed; use an integer >= 0")
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) or not 0.0 < confidence < 1.0:
        raise FowtInputError(f"confidence: {confidence!r} is not allowed; use a number between 0 and 1")
    sign = 1.0 if kind == "max" else -1.0
    x = sign * _check_sample(maxima)
    periods = _check_periods(return_periods)

    c, loc, scale = _mle(x)
    loglik = float(np.sum(stats.genextreme.logpdf(x, c, loc=loc, scale=scale)))
    levels = return_level(c, loc, scale, periods)

    rng = np.random.default_rng(seed)
    counts = np.zeros((int(n_boot), x.size))
    for b in range(int(n_boot)):
        counts[b] = np.bincount(rng.integers(0, x.size, x.size), minlength=x.size)
    boot = fit_gev_weighted(x, counts, (c, loc, scale))
    boot = boot[np.isfinite(boot).all(axis=1)]
    boot_levels = return_level(boot[:, :1], boot[:, 1:2], boot[:, 2:], periods[None, :])
    lo_q, hi_q = 50.0 * (1.0 - confidence), 50.0 * (1.0 + confidence)
    collapsed: list[str] = []

    def interval(name: str, samples: np.ndarray) -> tuple[float, float]:
        if samples.size < 2:
            return (math.nan, math.nan)
        low, high = np.percentile(samples, [lo_q, hi_q])
        if low == high:
            collapsed.append(name)
            return (math.nan, math.nan)
        return (float(low), float(high))

    ci = {
        "shape_c": interval("shape_c", boot[:, 0]),
        "shape_xi": interval("shape_xi", -boot[:, 0]),
        "loc": interval("loc", sign * boot[:, 1]),
        "scale": interval("scale", boot[:, 2]),
    }
    level_ci = {float(p): interval(f"rl_{p:g}", sign * boot_levels[:, i]) for i, p in enumerate(periods)}
    notes = []
    if boot.shape[0] < n_boot:
        notes.append(f"bootstrap: {n_boot - boot.shape[0]} of {n_boot} refits did not converge and are left out "
                     "of the intervals")
    if collapsed:
        notes.append(f"bootstrap: the refits collapsed onto one value of {', '.join(collapsed)}, whose intervals "
                     "are NaN")
    note = "; ".join(notes)
    if note:
        logger.warning("GEV fit of the %s %s (%d values): %s", label, kind, x.size, note)
    return {
        "kind": kind,
        "n": int(x.size),
        "shape_c": c,
        "shape_xi": -c,
        "loc": sign * loc,
        "scale": scale,
        "loglik": loglik,
        "ci": ci,
        "return_periods": [float(p) for p in periods],
        "return_levels": {float(p): float(sign * v) for p, v in zip(periods, levels)},
        "return_level_ci": level_ci,
        "confidence": float(confidence),
        "n_boot": int(n_boot),
        "n_boot_ok": int(boot.shape[0]),
        "seed": int(seed),
        "note": note,
    }


def gev_pdf(fit: Mapping[str, Any], x: np.ndarray) -> np.ndarray:
    """The fitted density at ``x`` (on the original scale, for maxima or minima)."""
    x = np.asarray(x, dtype=np.float64)
    if fit["kind"] == "max":
        return stats.genextreme.pdf(x, fit["shape_c"], loc=fit["loc"], scale=fit["scale"])
    return stats.genextreme.pdf(-x, fit["shape_c"], loc=-fit["loc"], scale=fit["scale"])


def gev_row(variable: str, fit: Mapping[str, Any], units: str | None = None) -> dict[str, Any]:
    """A flat table row of a :func:`fit_gev` result (``rl_<N>``, ``rl_<N>_low``, ``rl_<N>_high``; its ``note``)."""
    row: dict[str, Any] = {"variable": variable, "kind": fit["kind"], "units": units or "", "n": fit["n"]}
    for p in PARAMETERS:
        row[p] = fit[p]
        row[f"{p}_low"], row[f"{p}_high"] = fit["ci"][p]
    row["loglik"] = fit["loglik"]
    for period in fit["return_periods"]:
        tag = f"rl_{period:g}"
        row[tag] = fit["return_levels"][period]
        row[f"{tag}_low"], row[f"{tag}_high"] = fit["return_level_ci"][period]
    row.update(confidence=fit["confidence"], n_boot=fit["n_boot"], n_boot_ok=fit["n_boot_ok"], seed=fit["seed"],
               note=fit["note"])
    return row


@dataclass(frozen=True)
class ExtremesSummary:
    """:func:`summarize_extremes`' products.

    ``extremes``: the :func:`trial_extremes` Dataset; ``cooccurrence``: the :func:`cooccurrence`
    table; ``gev``: one row per (variable, kind) of :func:`gev_row`; ``fits``: the full
    :func:`fit_gev` dicts keyed ``(variable, kind)``.
    """

    extremes: xr.Dataset
    cooccurrence: pd.DataFrame
    gev: pd.DataFrame
    fits: dict[tuple[str, str], dict[str, Any]]


def summarize_extremes(
    ensemble: xr.Dataset,
    variables: Sequence[str] | None = None,
    *,
    n_boot: int = 200,
    seed: int = defaults.BOOTSTRAP_SEED,
    return_periods: Sequence[float] = defaults.RETURN_PERIODS,
    confidence: float = defaults.CONFIDENCE,
    kinds: Sequence[str] = KINDS,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
    summary: EnsembleSummary | None = None,
) -> ExtremesSummary:
    """Extremes and co-occurrence of every variable (one pass), GEV fits of ``variables``' extremes.

    ``variables=None`` fits every (trial, time) variable. Variables whose extremes cannot be fitted
    (fewer than 10 finite trials, or no spread, e.g. blade pitch always reaching its 0° limit)
    get a row with NaN parameters and the reason in ``note``. ``summary``: a pass over the ensemble
    made with (at least) :func:`extremes_needs` for every variable, else one is made here.
    """
    for kind in kinds:
        if kind not in KINDS:
            raise FowtInputError(f"gev kind: {kind!r} is not allowed; use 'max' or 'min'")
    fit_names = ensemble_variables(ensemble, variables)
    extremes, table = _extreme_pass(ensemble, None, max_block_bytes, with_table=True, summary=summary)
    assert table is not None
    rows, fits = [], {}
    for i, name in enumerate(fit_names):
        for kind in kinds:
            sample = extremes[f"{name}_{kind}"].values
            try:
                fit = fit_gev(sample, n_boot, seed + 1000 * i + (kind == "min"), return_periods=return_periods,
                              confidence=confidence, kind=kind, label=name)
            except FowtInputError as error:
                rows.append({"variable": name, "kind": kind, "units": ensemble[name].attrs.get("units", ""),
                             "n": int(np.isfinite(sample).sum()), "note": str(error)})
                continue
            fits[(name, kind)] = fit
            rows.append(gev_row(name, fit, ensemble[name].attrs.get("units")))
    return ExtremesSummary(extremes=extremes, cooccurrence=table, gev=pd.DataFrame(rows), fits=fits)


__all__ = [
    "DEFAULT_RETURN_PERIODS",
    "ExtremesSummary",
    "cooccurrence",
    "extremes_needs",
    "fit_gev",
    "gev_pdf",
    "gev_row",
    "return_level",
    "summarize_extremes",
    "trial_extremes",
]
