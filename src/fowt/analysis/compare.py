"""Studies of the same trials side by side: ensemble statistics, every finding, their paired differences.

Studies that draw the same wind and wave streams for trial i (same ``seed_root``, same trials)
differ only by what the user changed (a rotor table, a physics switch), so their difference is
measured pairwise: a bootstrap over trials resamples the *same* trials in both studies.

:func:`compare_ensembles` (``fowt compare``) gives the band statistics of two ensembles, per
channel ``v`` (trial × time):

- ``median``: the time mean of the per-time median across trials, mean_t P50_t(v);
- ``band_width``: the time mean of the 12.5–87.5 % band width, mean_t [P87.5_t(v) − P12.5_t(v)];
- ``envelope``: the time mean of the per-time range across trials, mean_t [max_t(v) − min_t(v)].

Each row gives both values, the relative difference (b − a)/|a| and its paired bootstrap
interval.

:func:`compare_studies` (and :func:`compare_many`, several studies against one) compares every
finding of the study from each study's products (:class:`StudyProducts`): the bands, the
per-trial extremes and their GEV return levels, the heave–pitch r, the flagged events per
category and the wind/wave attribution, each with a paired interval and a verdict (survives,
changes or reverses; docs/comparison.md). Compute only: the figures are in
:mod:`fowt.figures.compare`.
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

from fowt.analysis.attribution import POPULATION_MEASURES, population_estimates
from fowt.analysis.criteria import CATEGORIES
from fowt.analysis.extremes import fit_gev, return_level
from fowt.analysis.resampling import fit_gev_weighted, pair_sums, pooled_r, resampled_percentiles
from fowt.errors import FowtInputError

logger = logging.getLogger(__name__)

#: The channels compared by default: the paper's band figures.
CHANNELS = ("surge", "surge_velocity", "heave", "heave_velocity", "pitch", "pitch_rate", "rotor_speed")
STATISTICS = ("median", "band_width", "envelope")
BAND_PERCENTILES = (12.5, 50.0, 87.5)


def ensemble_statistics(values: np.ndarray) -> np.ndarray:
    """``[median, band_width, envelope]`` of one channel, ``values`` of shape (trial, time), in its units."""
    low, median, high = np.percentile(values, BAND_PERCENTILES, axis=0)
    return np.array([median.mean(), (high - low).mean(), (values.max(axis=0) - values.min(axis=0)).mean()])


def relative_differences(reference: np.ndarray, other: np.ndarray) -> np.ndarray:
    """(b − a) of each statistic over its scale: the reference's band width for the median, |a| otherwise."""
    scale = np.abs(np.array([reference[1], reference[1], reference[2]]))
    return (other - reference) / scale


def _paired_trials(a: xr.Dataset, b: xr.Dataset) -> None:
    if a.sizes.get("trial") != b.sizes.get("trial") or not np.array_equal(a.trial.values, b.trial.values):
        raise FowtInputError("compare: the two ensembles hold different trials; a paired comparison needs the same ones")
    for seed in ("wind_seed", "wave_seed"):
        if seed in a.coords and seed in b.coords and not np.array_equal(a[seed].values, b[seed].values):
            raise FowtInputError(f"compare: the two ensembles' {seed}s differ; compare studies of the same seed_root")


def compare_ensembles(
    a: xr.Dataset,
    b: xr.Dataset,
    names: tuple[str, str] = ("a", "b"),
    channels: Sequence[str] = CHANNELS,
    *,
    n_boot: int = 200,
    confidence: float = 0.95,
    stride: int = 1,
    seed: int = 0,
) -> pd.DataFrame:
    """One row per (channel, statistic): both studies' values, b − a, the relative difference and its interval.

    ``stride`` thins the time axis (every ``stride``-th sample) to bound the bootstrap's cost; the
    point values always use every sample.
    """
    _paired_trials(a, b)
    if n_boot < 0 or not 0.0 < confidence < 1.0 or stride < 1:
        raise FowtInputError(f"compare: n_boot {n_boot}, confidence {confidence}, stride {stride}: "
                             "use n_boot >= 0, 0 < confidence < 1 and stride >= 1")
    rng = np.random.default_rng(seed)
    n_trials = a.sizes["trial"]
    draws = rng.integers(0, n_trials, size=(n_boot, n_trials))
    tail = 100.0 * (1.0 - confidence) / 2.0
    rows = []
    for channel in channels:
        if channel not in a or channel not in b:
            raise FowtInputError(f"compare: channel {channel!r} is not in both ensembles")
        values_a = a[channel].transpose("trial", "time").values.astype(np.float64)
        values_b = b[channel].transpose("trial", "time").values.astype(np.float64)
        point_a, point_b = ensemble_statistics(values_a), ensemble_statistics(values_b)
        thin_a, thin_b = values_a[:, ::stride], values_b[:, ::stride]
        boot = np.array([
            relative_differences(ensemble_statistics(thin_a[pick]), ensemble_statistics(thin_b[pick])) for pick in draws
        ]).reshape(n_boot, len(STATISTICS))
        low, high = (np.percentile(boot, [tail, 100.0 - tail], axis=0) if n_boot else (np.full(3, np.nan),) * 2)
        relative = relative_differences(point_a, point_b)
        for k, statistic in enumerate(STATISTICS):
            rows.append({
                "channel": channel,
                "units": a[channel].attrs.get("units", ""),
                "statistic": statistic,
                names[0]: point_a[k],
                names[1]: point_b[k],
                "difference": point_b[k] - point_a[k],
                "relative_difference": relative[k],
                "ci_low": low[k],
                "ci_high": high[k],
            })
    table = pd.DataFrame(rows)
    table.attrs.update(n_trials=n_trials, n_boot=n_boot, confidence=confidence, stride=stride, studies=list(names))
    return table


# ----------------------------------------------------------------------------------------------
# Several studies of the same trials: every finding of the paper, side by side
# ----------------------------------------------------------------------------------------------

#: The channels of the band findings and the extremes fitted (the paper's).
STUDY_CHANNELS: tuple[str, ...] = ("surge", "heave", "pitch")
EXTREMES: tuple[tuple[str, str], ...] = (("surge", "max"), ("heave", "min"), ("heave", "max"), ("pitch", "max"))
GROUPS: tuple[str, ...] = ("bands", "extremes", "heave_pitch", "events", "attribution")
VERDICTS: tuple[str, ...] = ("survives", "changes", "reverses")
SHARES: tuple[str, ...] = ("wind", "waves", "interaction")
COLUMNS: tuple[str, ...] = (
    "baseline_study", "study", "finding", "group", "quantity", "units",
    "baseline", "baseline_low", "baseline_high", "other", "other_low", "other_high",
    "difference", "difference_low", "difference_high", "relative_difference", "relative_low", "relative_high",
    "scale", "scale_basis", "statistic", "verdict", "sentence",
)
_MEASURE_WORDS = {
    "max_pitch_rate_envelope": "the largest pitch-rate envelope",
    "max_abs_pitch": "the largest |pitch|",
    "max_surge": "the largest surge",
    "min_heave": "the lowest heave",
}
_SAMPLES = ("original", "same_wind", "same_waves")
_WIND_DOMINANT = "wind-dominant"


@dataclass(frozen=True)
class StudyProducts:
    """One study's products, as the comparison reads them (``None``: the product is absent).

    ``ensemble``: the (trial, time) store, lazily opened (bands and the heave–pitch r are computed
    from it, so the r's bootstrap can resample trials); ``extremes``: extremes.zarr (``v_max``,
    ``v_min`` over ``trial``); ``events``: events.csv; ``verdicts``: verdicts.csv (per re-run event:
    ``category``, ``label`` and the primary measure's ``difference`` = S_wind − S_waves);
    ``attribution``: attribution.zarr (per sampled trial and measure the original and its two
    re-runs, ``(trial, sample)``, and the shares ``estimate/low/high(measure, quantity)``);
    ``top_k``: the events' cap per category (events/criteria.json), ``None`` if unknown.
    """

    name: str
    ensemble: xr.Dataset
    extremes: xr.Dataset | None = None
    events: pd.DataFrame | None = None
    verdicts: pd.DataFrame | None = None
    attribution: xr.Dataset | None = None
    top_k: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise FowtInputError(f"study name: {self.name!r} is not allowed; give a non-empty string")
        if not isinstance(self.ensemble, xr.Dataset):
            raise FowtInputError(f"study {self.name}: ensemble is {type(self.ensemble).__name__}; "
                                 "give an xarray Dataset")
        if self.top_k is not None and (isinstance(self.top_k, bool) or not isinstance(self.top_k, (int, np.integer))
                                       or self.top_k < 1):
            raise FowtInputError(f"study {self.name}: top_k {self.top_k!r} is not allowed; use an integer >= 1 or None")


@dataclass(frozen=True)
class Estimate:
    """A value with its interval (NaN when there is none)."""

    value: float
    low: float = math.nan
    high: float = math.nan

    @property
    def has_interval(self) -> bool:
        return math.isfinite(self.low) and math.isfinite(self.high)

    def excludes_zero(self) -> bool:
        """The interval lies on one side of 0 (without an interval: the value is not 0)."""
        if self.has_interval:
            return self.low > 0 or self.high < 0
        return math.isfinite(self.value) and self.value != 0

    def contains_zero(self) -> bool:
        """0 is in the interval (without an interval: the value is 0)."""
        if self.has_interval:
            return self.low <= 0 <= self.high
        return self.value == 0


@dataclass(frozen=True)
class _Spec:
    """What a finding is: its id, words and units, and the scale its relative difference uses."""

    finding: str
    group: str
    quantity: str
    units: str
    statistic: str
    #: the sign of the value is the conclusion (a flip can be a reversal)
    signed: bool = False
    #: "|baseline|", "baseline band width" or "1" (the difference itself: r, shares, ξ)
    scale_basis: str = "|baseline|"


@dataclass(frozen=True)
class _Design:
    """The paired bootstrap: the same resampled trials for both studies and every finding."""

    names: tuple[str, str]
    #: how often each resample (row) draws each trial (column)
    counts: np.ndarray
    confidence: float
    tolerance: float
    seed: int

    @property
    def n_boot(self) -> int:
        return int(self.counts.shape[0])

    def interval(self, point: float, draws: np.ndarray) -> Estimate:
        """The value with the percentile interval of its resampled values (NaN draws left out)."""
        finite = draws[np.isfinite(draws)]
        if finite.size < 2:
            return Estimate(float(point))
        tail = 50.0 * (1.0 - self.confidence)
        low, high = np.percentile(finite, [tail, 100.0 - tail])
        return Estimate(float(point), float(low), float(high))


def decide(baseline: Estimate, other: Estimate, difference: Estimate, relative: float, *, signed: bool,
           tolerance: float) -> str:
    """The verdict of one finding (docs/comparison.md).

    **reverses**: a signed finding whose two values have opposite signs, each study's interval and
    the paired difference's interval excluding 0; **survives**: the difference's interval contains
    0, or |relative difference| <= ``tolerance``; **changes** otherwise. Without intervals the
    values decide.
    """
    flipped = signed and baseline.value * other.value < 0
    if flipped and baseline.excludes_zero() and other.excludes_zero() and difference.excludes_zero():
        return "reverses"
    if difference.contains_zero() or abs(relative) <= tolerance:
        return "survives"
    return "changes"


def _number(x: float, signed: bool = False) -> str:
    if not math.isfinite(x):
        return "n/a"
    return (f"{x:+.4g}" if signed else f"{x:.4g}").replace("-", "\u2212")


def _sentence(spec: _Spec, a: Estimate, b: Estimate, d: Estimate, relative: Estimate, names: tuple[str, str],
              verdict: str) -> str:
    unit = "" if spec.units in ("", "1") else f" {spec.units}"
    text = (f"{spec.quantity}: {_number(a.value)}{unit} ({names[0]}) vs {_number(b.value)}{unit} ({names[1]}), "
            f"{_number(d.value, True)}{unit} [{_number(d.low, True)}, {_number(d.high, True)}]")
    if spec.scale_basis != "1" and math.isfinite(relative.value):
        words = "" if spec.scale_basis == "|baseline|" else f" of the {spec.scale_basis}"
        text += f", {_number(100 * relative.value, True)} %{words}"
    return f"{text}: {verdict}."


def _row(spec: _Spec, a: Estimate, b: Estimate, d: Estimate, scale: float, design: _Design) -> dict[str, Any]:
    """One finding's row; the relative difference is the difference (and its interval) over ``scale``."""
    usable = math.isfinite(scale) and scale != 0
    relative = Estimate(*(x / scale if usable else math.nan for x in (d.value, d.low, d.high)))
    verdict = decide(a, b, d, relative.value, signed=spec.signed, tolerance=design.tolerance)
    return {
        "baseline_study": design.names[0], "study": design.names[1],
        "finding": spec.finding, "group": spec.group, "quantity": spec.quantity, "units": spec.units,
        "baseline": a.value, "baseline_low": a.low, "baseline_high": a.high,
        "other": b.value, "other_low": b.low, "other_high": b.high,
        "difference": d.value, "difference_low": d.low, "difference_high": d.high,
        "relative_difference": relative.value, "relative_low": relative.low, "relative_high": relative.high,
        "scale": scale, "scale_basis": spec.scale_basis, "statistic": spec.statistic, "verdict": verdict,
        "sentence": _sentence(spec, a, b, d, relative, design.names, verdict),
    }


def _paired_row(spec: _Spec, point: tuple[float, float], draws: tuple[np.ndarray, np.ndarray], scale: float,
                design: _Design) -> dict[str, Any]:
    """A finding from the two studies' values on the same resampled trials: b − a per resample."""
    a, b = design.interval(point[0], draws[0]), design.interval(point[1], draws[1])
    return _row(spec, a, b, design.interval(point[1] - point[0], draws[1] - draws[0]), scale, design)


# -- bands --------------------------------------------------------------------------------------


def _band_point(values: np.ndarray) -> np.ndarray:
    """[median, band width] of a (trial, time) float32/64 array, every sample, in column blocks."""
    median, width = 0.0, 0.0
    for start in range(0, values.shape[1], 256):
        low, mid, high = np.percentile(values[:, start:start + 256].astype(np.float64), BAND_PERCENTILES, axis=0)
        median, width = median + mid.sum(), width + (high - low).sum()
    return np.array([median, width]) / values.shape[1]


def _band_draws(thin: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """[median, band width] of every resample, shape (resample, 2)."""
    low, mid, high = np.moveaxis(resampled_percentiles(thin, counts, BAND_PERCENTILES), 1, 0)
    return np.stack([mid.mean(axis=1), (high - low).mean(axis=1)], axis=1)


def _band_findings(pair: tuple[StudyProducts, StudyProducts], design: _Design, stride: int,
                   thinned: dict[str, tuple[np.ndarray, np.ndarray]]) -> list[dict[str, Any]]:
    rows = []
    statistic = (f"time mean over every sample; paired bootstrap over trials ({design.n_boot} resamples of the same "
                 f"trials in both studies, every {stride}-th time sample)")
    for channel in STUDY_CHANNELS:
        if not all(channel in s.ensemble for s in pair):
            continue
        values = [np.asarray(s.ensemble[channel].transpose("trial", "time").values) for s in pair]
        for study, v in zip(pair, values):
            if not np.isfinite(v).all():
                raise FowtInputError(f"compare: study {study.name}: {channel} has values that are not finite; "
                                     "the band statistics need finite ones")
        thinned[channel] = tuple(v[:, ::stride].astype(np.float64) for v in values)
        points = [_band_point(v) for v in values]
        del values
        draws = [_band_draws(t, design.counts) for t in thinned[channel]]
        units = str(pair[0].ensemble[channel].attrs.get("units", ""))
        words = channel.replace("_", " ")
        median = _Spec(f"{channel}.median", "bands", f"Median {words}", units, statistic, signed=True,
                       scale_basis="baseline band width")
        width = _Spec(f"{channel}.band_width", "bands", f"12.5\u201387.5 % band width of {words}", units, statistic)
        rows.append(_paired_row(median, (points[0][0], points[1][0]), (draws[0][:, 0], draws[1][:, 0]),
                                points[0][1], design))
        rows.append(_paired_row(width, (points[0][1], points[1][1]), (draws[0][:, 1], draws[1][:, 1]),
                                abs(points[0][1]), design))
    return rows


# -- heave-pitch ---------------------------------------------------------------------------------


def _heave_pitch_findings(thinned: Mapping[str, tuple[np.ndarray, np.ndarray]], design: _Design,
                          stride: int) -> list[dict[str, Any]]:
    if "heave" not in thinned or "pitch" not in thinned:
        return []
    sums = [pair_sums(h, p) for h, p in zip(thinned["heave"], thinned["pitch"])]
    spec = _Spec("heave_pitch.r", "heave_pitch", "Heave\u2013pitch Pearson r", "1",
                 f"Pearson r of the pooled states (every {stride}-th sample of every trial); paired bootstrap over "
                 f"trials ({design.n_boot} resamples)", signed=True, scale_basis="1")
    points = tuple(float(pooled_r(s.sum(axis=0))) for s in sums)
    return [_paired_row(spec, points, tuple(pooled_r(design.counts @ s) for s in sums), 1.0, design)]


# -- extremes ------------------------------------------------------------------------------------


def _gev_draws(sample: np.ndarray, kind: str, counts: np.ndarray,
               periods: np.ndarray) -> tuple[dict[str, Any], np.ndarray, np.ndarray]:
    """The fit of a sample (``fit_gev``, the likelihood's maximum) and, per resample, ξ and the return
    levels (resample × period), on the original scale; ``n_failed``: the resamples whose refit did not
    converge (NaN, left out of the intervals).

    Both the fit and the refits are made on the standardised sample (:func:`fit_gev`,
    :func:`fowt.analysis.resampling.fit_gev_weighted`), so they do not depend on the units or origin."""
    sign = 1.0 if kind == "max" else -1.0
    fit = fit_gev(sample, n_boot=0, return_periods=periods, kind=kind)
    start = (fit["shape_c"], sign * fit["loc"], fit["scale"])
    params = fit_gev_weighted(sign * sample, counts, start)
    with np.errstate(invalid="ignore"):
        levels = sign * return_level(params[:, :1], params[:, 1:2], params[:, 2:], periods[None, :])
    n_failed = int((~np.isfinite(params).all(axis=1)).sum())
    point = {"shape_xi": -start[0], "levels": sign * return_level(*start, periods), "n_failed": n_failed}
    return point, -params[:, 0], levels


def _extreme_findings(pair: tuple[StudyProducts, StudyProducts], design: _Design,
                      periods: np.ndarray) -> list[dict[str, Any]]:
    if any(s.extremes is None for s in pair):
        return []
    for study in pair:
        trials = study.extremes["trial"].values if "trial" in study.extremes.coords else None
        if trials is None or not np.array_equal(trials, study.ensemble["trial"].values):
            raise FowtInputError(f"compare: study {study.name}: its extremes hold other trials than its ensemble")
    rows, levels = [], {}
    for variable, kind in EXTREMES:
        name = f"{variable}_{kind}"
        if not all(name in s.extremes for s in pair):
            continue
        samples = [np.asarray(s.extremes[name].values, dtype=np.float64) for s in pair]
        units = str(pair[0].extremes[name].attrs.get("units", ""))
        found, levels[(variable, kind)] = _extreme_rows(variable, kind, samples, units, design, periods)
        rows += found
    if levels.get(("heave", "min")) and levels.get(("heave", "max")):
        rows += _asymmetry_rows(levels[("heave", "min")], levels[("heave", "max")], periods, design)
    return rows


_Levels = tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def _extreme_rows(variable: str, kind: str, samples: list[np.ndarray], units: str, design: _Design,
                  periods: np.ndarray) -> tuple[list[dict[str, Any]], _Levels | None]:
    """The mean, ξ and return-level rows of one extreme, and both studies' (point, resampled) return levels."""
    word = "maximum" if kind == "max" else "minimum"
    words = variable.replace("_", " ")
    paired = f"paired bootstrap over trials ({design.n_boot} resamples of the same trials in both studies)"
    prefix = f"{variable}.{kind}"
    # an all-NaN trial has no extreme: each study's finite trials, drawn as often as the resample draws them
    finite = [np.isfinite(s) for s in samples]
    means = [float(s[f].mean()) for s, f in zip(samples, finite)]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_draws = tuple(design.counts[:, f] @ s[f] / design.counts[:, f].sum(axis=1)
                           for s, f in zip(samples, finite))
    rows = [_paired_row(_Spec(f"{prefix}.mean", "extremes", f"Mean per-trial {word} of {words}", units,
                              f"mean over trials; {paired}"), tuple(means), mean_draws, abs(means[0]), design)]
    try:
        fits = [_gev_draws(s[f], kind, design.counts[:, f], periods) for s, f in zip(samples, finite)]
    except FowtInputError:
        return rows, None  # a sample without spread has no GEV (e.g. blade pitch at its limit)
    gev = f"GEV maximum likelihood; {paired}, both refitted on each resample"
    failed = [(name, fit[0]["n_failed"]) for name, fit in zip(design.names, fits) if fit[0]["n_failed"]]
    if failed:
        said = ", ".join(f"{n} in study {name}" for name, n in failed)
        gev += f"; refits that did not converge are left out: {said}"
        logger.warning("compare: GEV of the %s %s: %s of %d bootstrap refits did not converge", words, word, said,
                       design.n_boot)
    xi = _Spec(f"{prefix}.shape_xi", "extremes", f"GEV shape \u03be of the per-trial {word} of {words}", "1",
               gev, signed=True, scale_basis="1")
    rows.append(_paired_row(xi, (fits[0][0]["shape_xi"], fits[1][0]["shape_xi"]), (fits[0][1], fits[1][1]), 1.0,
                            design))
    for j, period in enumerate(periods):
        spec = _Spec(f"{prefix}.return_level_{period:g}", "extremes",
                     f"Once-in-{period:g}-trials {word} of {words}", units, gev)
        point = (float(fits[0][0]["levels"][j]), float(fits[1][0]["levels"][j]))
        rows.append(_paired_row(spec, point, (fits[0][2][:, j], fits[1][2][:, j]), abs(point[0]), design))
    return rows, tuple((fit[0]["levels"], fit[2]) for fit in fits)


def _asymmetry_rows(minimum: _Levels, maximum: _Levels, periods: np.ndarray, design: _Design) -> list[dict[str, Any]]:
    """Which way heave goes further once in N trials: −(its minimum's level) − its maximum's level
    (m from the rest position; > 0: down further than up). Its sign is the ordering of the two levels."""
    statistic = ("from the two GEV return levels of each study; paired bootstrap over trials "
                 f"({design.n_boot} resamples, both extremes refitted on each)")
    rows = []
    for j, period in enumerate(periods):
        spec = _Spec(f"heave.asymmetry.return_level_{period:g}", "extremes",
                     f"Once-in-{period:g}-trials heave down minus up (\u2212minimum \u2212 maximum)", "m",
                     statistic, signed=True)
        point = tuple(float(-low[0][j] - high[0][j]) for low, high in zip(minimum, maximum))
        draws = tuple(-low[1][:, j] - high[1][:, j] for low, high in zip(minimum, maximum))
        rows.append(_paired_row(spec, point, draws, abs(point[0]), design))
    return rows


# -- events --------------------------------------------------------------------------------------


def _per_trial_counts(study: StudyProducts, category: str) -> np.ndarray:
    trials = np.asarray(study.ensemble["trial"].values)
    flagged = study.events.loc[study.events["category"] == category, "trial"].to_numpy()
    position = pd.Index(trials).get_indexer(flagged)
    if (position < 0).any():
        raise FowtInputError(f"compare: study {study.name}: events.csv flags trial {flagged[position < 0][0]}, "
                             "which is not in its ensemble")
    return np.bincount(position, minlength=trials.size).astype(np.float64)


def _event_findings(pair: tuple[StudyProducts, StudyProducts], design: _Design) -> list[dict[str, Any]]:
    if any(s.events is None for s in pair):
        return []
    for study in pair:
        missing = {"trial", "category"} - set(study.events.columns)
        if missing:
            raise FowtInputError(f"compare: study {study.name}: events.csv has no {sorted(missing)[0]!r} column")
    rows = []
    caps = [s.top_k if s.top_k is not None else s.events.attrs.get("top_k") for s in pair]
    for category in CATEGORIES:
        per_trial = [_per_trial_counts(s, category) for s in pair]
        totals = tuple(float(c.sum()) for c in per_trial)
        capped = any(cap is not None and total >= cap for cap, total in zip(caps, totals))
        words = _category_words(category)
        statistic = _event_statistic(caps, capped, design)
        spec = _Spec(f"events.{category}.count", "events", f"Flagged {words} events", "1", statistic)
        if capped:
            a, b = Estimate(totals[0]), Estimate(totals[1])
            rows.append(_row(spec, a, b, Estimate(totals[1] - totals[0]), abs(totals[0]), design))
        else:
            rows.append(_paired_row(spec, totals, tuple(design.counts @ c for c in per_trial), abs(totals[0]), design))
    return rows


def _category_words(category: str) -> str:
    """``long_correlated`` → "long-correlated", ``wind_drop_surge`` → "wind-drop surge"."""
    head, _, tail = category.rpartition("_")
    return f"{head.replace('_', '-')}-{tail}" if tail == "correlated" else f"{head.replace('_', '-')} {tail}"


def _event_statistic(caps: Sequence[int | None], capped: bool, design: _Design) -> str:
    cap = "unknown" if any(c is None for c in caps) else " and ".join(dict.fromkeys(str(c) for c in caps))
    text = f"rows of events.csv per category (it keeps at most top_k = {cap} per category)"
    if capped:
        return text + "; a count at the cap is a lower bound of the total, which is not stored: no interval"
    return text + f"; paired bootstrap over trials ({design.n_boot} resamples)"


# -- attribution ---------------------------------------------------------------------------------


def _population_arrays(ds: xr.Dataset, measure: str) -> np.ndarray | None:
    """The (sample, trial) values original / same wind / same waves of a measure, if stored."""
    if measure not in ds.data_vars or set(ds[measure].dims) != {"trial", "sample"}:
        return None
    da = ds[measure].transpose("sample", "trial")
    if list(da["sample"].values) != list(_SAMPLES):
        da = da.sel(sample=list(_SAMPLES))
    return np.asarray(da.values, dtype=np.float64)


def _stored_share(ds: xr.Dataset, measure: str, quantity: str) -> Estimate:
    if "estimate" not in ds or measure not in ds["measure"].values or quantity not in ds["quantity"].values:
        return Estimate(math.nan)
    cell = {"measure": measure, "quantity": quantity}
    return Estimate(*(float(ds[k].sel(cell).values) if k in ds else math.nan for k in ("estimate", "low", "high")))


def _share_values(arrays: np.ndarray, pick: np.ndarray | None = None) -> dict[str, np.ndarray]:
    original, wind, waves = arrays if pick is None else (a[pick] for a in arrays)
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = population_estimates(original, wind, waves)
    return {**{q: shares[q] for q in SHARES}, "wind_minus_waves": shares["wind"] - shares["waves"]}


def _attribution_findings(pair: tuple[StudyProducts, StudyProducts], design: _Design) -> list[dict[str, Any]]:
    if any(s.attribution is None for s in pair):
        return []
    rows = []
    for measure in POPULATION_MEASURES:
        arrays = [_population_arrays(s.attribution, measure) for s in pair]
        same_trials = all(a is not None for a in arrays) and np.array_equal(
            pair[0].attribution["trial"].values, pair[1].attribution["trial"].values)
        if same_trials:
            rows += _paired_share_rows(measure, arrays, design)
        elif all("measure" in s.attribution.coords and measure in s.attribution["measure"].values for s in pair):
            rows += _stored_share_rows(measure, pair, design)
    return rows


def _share_spec(measure: str, quantity: str, statistic: str) -> _Spec:
    words = {"wind": "Wind's share", "waves": "Waves' share", "interaction": "Interaction share",
             "wind_minus_waves": "Wind minus waves share"}[quantity]
    return _Spec(f"attribution.{measure}.{quantity}", "attribution",
                 f"{words} of {_MEASURE_WORDS.get(measure, measure)}", "1", statistic,
                 signed=quantity == "wind_minus_waves", scale_basis="1")


def _paired_share_rows(measure: str, arrays: list[np.ndarray], design: _Design) -> list[dict[str, Any]]:
    n = arrays[0].shape[1]
    pick = np.random.default_rng(np.random.SeedSequence(design.seed, spawn_key=(1,))).integers(
        0, n, size=(design.n_boot, n))
    statistic = (f"population Sobol shares of {n} sampled trials (the same trials and re-run seeds in both "
                 f"studies); paired bootstrap over them ({design.n_boot} resamples)")
    points = [_share_values(a) for a in arrays]
    draws = [_share_values(a, pick) for a in arrays]
    return [_paired_row(_share_spec(measure, q, statistic), (float(points[0][q]), float(points[1][q])),
                        (draws[0][q], draws[1][q]), 1.0, design) for q in (*SHARES, "wind_minus_waves")]


def _stored_share_rows(measure: str, pair: tuple[StudyProducts, StudyProducts],
                       design: _Design) -> list[dict[str, Any]]:
    statistic = ("each study's stored share and interval (no paired per-trial data); the difference's interval is "
                 "the conservative [other low − baseline high, other high − baseline low]")
    rows = []
    for quantity in SHARES:
        a, b = (_stored_share(s.attribution, measure, quantity) for s in pair)
        if not (math.isfinite(a.value) and math.isfinite(b.value)):
            continue
        d = Estimate(b.value - a.value, b.low - a.high, b.high - a.low)
        rows.append(_row(_share_spec(measure, quantity, statistic), a, b, d, 1.0, design))
    return rows


def _verdict_findings(pair: tuple[StudyProducts, StudyProducts], design: _Design) -> list[dict[str, Any]]:
    """The re-run events' labels and S_wind − S_waves per category. Studies that re-ran the same
    events (same ``event_id``s) are resampled together; otherwise each study's events on their own."""
    if any(s.verdicts is None or not {"category", "label"} <= set(s.verdicts.columns) for s in pair):
        return []
    rng = np.random.default_rng(np.random.SeedSequence(design.seed, spawn_key=(2,)))
    shared = [c for c in CATEGORIES if all((s.verdicts["category"] == c).any() for s in pair)]
    rows = []
    for category in shared:
        tables, same_events = _category_verdicts(pair, category)
        values = {"wind_dominant": [(t["label"] == _WIND_DOMINANT).to_numpy(float) for t in tables]}
        if all("difference" in t for t in tables):
            values["wind_minus_waves"] = [t["difference"].to_numpy(float) for t in tables]
        picks = [rng.integers(0, len(t), size=(design.n_boot, len(t))) for t in tables]
        if same_events:
            picks[1] = picks[0]
        for key, series in values.items():
            draws = [v[pick].mean(axis=1) for v, pick in zip(series, picks)]
            a, b = (design.interval(float(v.mean()), d) for v, d in zip(series, draws))
            d = design.interval(b.value - a.value, draws[1] - draws[0])
            spec = _verdict_spec(category, key, [len(t) for t in tables], same_events, design)
            rows.append(_row(spec, a, b, d, 1.0, design))
    return rows


def _category_verdicts(pair: tuple[StudyProducts, StudyProducts], category: str) -> tuple[list[pd.DataFrame], bool]:
    """Each study's verdicts of a category, aligned by event id when both re-ran the same events."""
    tables = [s.verdicts[s.verdicts["category"] == category] for s in pair]
    if not all("event_id" in t for t in tables) or set(tables[0]["event_id"]) != set(tables[1]["event_id"]):
        return tables, False
    return [t.set_index("event_id").sort_index() for t in tables], True


def _verdict_spec(category: str, key: str, sizes: list[int], same_events: bool, design: _Design) -> _Spec:
    words = _category_words(category)
    quantity = (f"Wind-dominant fraction of the re-run {words} events" if key == "wind_dominant"
                else f"Mean S_wind \u2212 S_waves of the re-run {words} events")
    how = (f"the same {sizes[0]} events in both studies: paired bootstrap over them" if same_events else
           f"{sizes[0]} and {sizes[1]} events, not the same ones: unpaired bootstrap over each study's events")
    statistic = f"over the re-run events of verdicts.csv; {how} ({design.n_boot} resamples)"
    return _Spec(f"attribution.{category}.{key}", "attribution", quantity, "1", statistic,
                 signed=key == "wind_minus_waves", scale_basis="1")


# -- the comparison --------------------------------------------------------------------------------


def _design(pair: tuple[StudyProducts, StudyProducts], n_boot: int, confidence: float, seed: int,
            tolerance: float) -> _Design:
    n = int(pair[0].ensemble.sizes["trial"])
    draws = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,))).integers(0, n, size=(n_boot, n))
    counts = np.stack([np.bincount(d, minlength=n) for d in draws]) if n_boot else np.zeros((0, n), dtype=np.int64)
    return _Design((pair[0].name, pair[1].name), counts, confidence, tolerance, seed)


def _check_options(return_periods: Sequence[float], n_boot: int, confidence: float, stride: int,
                   tolerance: float) -> np.ndarray:
    for field, value, ok, allowed in (
        ("n_boot", n_boot, isinstance(n_boot, (int, np.integer)) and not isinstance(n_boot, bool) and n_boot >= 0,
         "an integer >= 0"),
        ("confidence", confidence, isinstance(confidence, (int, float)) and 0.0 < confidence < 1.0,
         "a number between 0 and 1"),
        ("stride", stride, isinstance(stride, (int, np.integer)) and not isinstance(stride, bool) and stride >= 1,
         "an integer >= 1"),
        ("tolerance", tolerance, isinstance(tolerance, (int, float)) and tolerance >= 0.0, "a number >= 0"),
    ):
        if not ok:
            raise FowtInputError(f"compare: {field}: {value!r} is not allowed; use {allowed}")
    periods = np.asarray(list(return_periods), dtype=np.float64)
    if periods.ndim != 1 or not np.all(np.isfinite(periods)) or np.any(periods <= 1.0):
        raise FowtInputError(f"compare: return_periods: {list(return_periods)!r} is not allowed; give numbers > 1")
    return periods


def compare_studies(
    baseline: StudyProducts,
    other: StudyProducts,
    *,
    return_periods: Sequence[float] = (100, 1000, 10000),
    n_boot: int = 200,
    confidence: float = 0.95,
    seed: int = 0,
    stride: int = 20,
    tolerance: float = 0.1,
) -> pd.DataFrame:
    """Every finding of ``baseline`` against ``other`` (same trials, same seeds): one row each (:data:`COLUMNS`).

    Findings, by group (ids as ``finding``; docs/comparison.md):

    - bands: ``<v>.median`` (mean_t P50_t, scale: the baseline's band width) and ``<v>.band_width``
      (mean_t [P87.5_t − P12.5_t]) of surge, heave and pitch;
    - extremes: ``<v>.<max|min>.mean`` (mean per-trial extreme), ``.shape_xi`` (GEV ξ) and
      ``.return_level_<N>`` (once in N trials) of surge max, heave min and max, pitch max, and
      ``heave.asymmetry.return_level_<N>`` (−min level − max level: the ordering of the two);
    - heave_pitch: ``heave_pitch.r``, Pearson r of the states pooled every ``stride``-th sample;
    - events: ``events.<category>.count``, the rows of events.csv (at most top_k);
    - attribution: ``attribution.<measure>.<wind|waves|interaction|wind_minus_waves>`` (population
      Sobol shares) and ``attribution.<category>.<wind_dominant|wind_minus_waves>`` (re-run events).

    Intervals: a paired percentile bootstrap: ``n_boot`` resamples of the trials (seeded), each
    applied to both studies, so b − a per resample gives the difference's interval; GEV fits are
    refitted on each resample; the bands' resamples use every ``stride``-th time sample. The
    relative difference is the difference (and its interval) over ``scale``: |baseline|, the
    baseline's band width for medians, 1 for r, ξ and shares.

    Verdict (:func:`decide`): **reverses** when a signed finding (median, r, ξ, heave asymmetry,
    wind − waves) has opposite signs in the two studies with both studies' intervals and the
    difference's excluding 0; **survives** when the difference's interval contains 0 or
    |relative difference| <= ``tolerance``; **changes** otherwise.

    A product missing in either study gives no rows for its group. Different trials or seeds in
    the two ensembles are a :class:`FowtInputError`.
    """
    periods = _check_options(return_periods, n_boot, confidence, stride, tolerance)
    pair = (baseline, other)
    _paired_trials(baseline.ensemble, other.ensemble)
    design = _design(pair, int(n_boot), float(confidence), int(seed), float(tolerance))
    thinned: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    rows = _band_findings(pair, design, int(stride), thinned)
    rows += _extreme_findings(pair, design, periods)
    rows += _heave_pitch_findings(thinned, design, int(stride))
    rows += _event_findings(pair, design)
    rows += _attribution_findings(pair, design) + _verdict_findings(pair, design)
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table.attrs.update(studies=[baseline.name, other.name], n_trials=int(baseline.ensemble.sizes["trial"]),
                       n_boot=int(n_boot), confidence=float(confidence), stride=int(stride),
                       tolerance=float(tolerance), seed=int(seed))
    return table


def compare_many(studies: Sequence[StudyProducts], baseline: str, **options: Any) -> pd.DataFrame:
    """:func:`compare_studies` of every study but ``baseline`` against it, stacked (``study`` names the other)."""
    names = [s.name for s in studies]
    if len(set(names)) != len(names):
        raise FowtInputError(f"compare: study names {names} repeat; give each study its own name")
    if baseline not in names:
        raise FowtInputError(f"compare: baseline {baseline!r} is not a study; use one of {', '.join(names)}")
    reference = studies[names.index(baseline)]
    tables = [compare_studies(reference, s, **options) for s in studies if s.name != baseline]
    if not tables:
        raise FowtInputError(f"compare: only the baseline {baseline!r} is given; give at least one other study")
    table = pd.concat(tables, ignore_index=True)
    table.attrs.update({**tables[0].attrs, "studies": names, "baseline": baseline})
    return table
