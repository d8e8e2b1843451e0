"""Wind or waves? Variance-based attribution of anomalies, per event and for the whole ensemble.

The two inputs of a trial are its wind and its waves, drawn independently. Freezing one and
drawing the other anew (a controlled re-run) is the *pick-freeze* design of Sobol (1993): the
covariance between a response and its re-run with input X frozen is the variance that X alone
explains, Var(E[Y | X]).

**Per event** (:func:`event_attribution`), for each measure m of the anomaly over the window:

- series measures (the pitch-rate envelope, heave or surge deviation; sampled over the window
  widened by ``context_s``, so the onset and the decay count): for re-run r with X frozen,

      S_X,r = cov_t(y_orig, y_r) / var_t(y_orig)                        (first order, Sobol 1993)
      T_Z,r = mean_t[(ỹ_orig − ỹ_r)²] / (2 var_t(y_orig))   (total of the redrawn input Z, Jansen 1999)

  with ỹ the series less its mean over the samples; S_X is the mean over re-runs, and the
  interaction is T_X − S_X (the totals of X come from the re-runs that redraw X);
- scalar measures (the window's peak pitch rate, max surge, min heave): the share of the
  original's departure from the ensemble mean μ that the frozen input reproduces,

      A_X = (mean_r Y_r − μ) / (Y_orig − μ),

  the per-event reading of Var(E[Y | X]) / Var(Y): E[Y | X = x_orig] estimated from the re-runs.
  μ comes from independent trajectories (``baseline``: other trials of the ensemble).

Intervals are percentile bootstraps over the re-runs (each family resampled on its own). The
label comes from the first (primary) measure's intervals, never from a threshold on a single
re-run: **wind-dominant** if the interval of S_wind − S_waves lies above 0 and that of S_wind
too; **wave-dominant** in the mirror case; otherwise **undetermined**, with the reason. Still
water and constant wind are the limiting cases, reported with the same formula (one run each).
A window that reaches the first or last sample of the original's record is an event cut by the
record, of which only the part inside is measured: the result says so (``starts_at_record_start``,
``ends_at_record_end``) and so does the reason.

**Population** (:func:`population_shares`): for a random sample of trials, Y_A (the trial), Y_W
(its wind, new waves) and Y_V (its waves, new wind) of per-trial measures give

      S_wind = Janon et al. (2014): (⟨Y_A Y_W⟩ − m²) / (⟨(Y_A² + Y_W²)/2⟩ − m²),  m = ⟨(Y_A + Y_W)/2⟩
      T_wind = ⟨(Y_A − Y_V)²⟩ / (2 V)                                            (Jansen 1999)
      interaction = 1 − S_wind − S_waves          (two independent inputs: V = V_W + V_V + V_WV)

with V the variance of all three samples pooled, and bootstrap intervals over the trials. What
the indices assume and what they do not measure: docs/events.md §5.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from fowt.analysis.criteria import LABELS, AttributionRule, check_window
from fowt.analysis.events import RECORD_EDGE_COLUMNS, moving_rms, record_edges, truncation_note
from fowt.errors import FowtInputError

UNDETERMINED = LABELS[2]


@dataclass(frozen=True)
class Measure:
    """One measure of an anomaly: a series over the window with context, or one number of the window."""

    name: str
    variable: str
    #: ``envelope`` / ``deviation`` (series) or ``peak_abs`` / ``max`` / ``min`` (scalars)
    kind: str
    long_name: str

    @property
    def is_series(self) -> bool:
        return self.kind in ("envelope", "deviation")


MEASURES: dict[str, Measure] = {m.name: m for m in (
    Measure("pitch_rate_envelope", "pitch_rate", "envelope", "moving-RMS envelope of the pitch rate"),
    Measure("peak_pitch_rate", "pitch_rate", "peak_abs", "largest |pitch rate - median| in the window"),
    Measure("heave_deviation", "heave", "deviation", "heave less its median"),
    Measure("min_heave", "heave", "min", "lowest heave in the window"),
    Measure("surge_deviation", "surge", "deviation", "surge less its median"),
    Measure("max_surge", "surge", "max", "largest surge in the window"),
)}
_PITCH = ("pitch_rate_envelope", "peak_pitch_rate", "heave_deviation", "min_heave")
_SURGE = ("surge_deviation", "max_surge", "pitch_rate_envelope")
#: The measures of each event category; the first decides the label.
CATEGORY_MEASURES: dict[str, tuple[str, ...]] = {
    "wind_drop_surge": _SURGE,
    "wave_surge": _SURGE,
    "short_correlated": _PITCH,
    "long_correlated": _PITCH,
    "quiet_pitch": _PITCH[:2],
}
DEFAULT_MEASURES: tuple[str, ...] = _PITCH[:2]
#: Per-trial measures of the population attribution (whole record): name -> (variable, reduction).
POPULATION_MEASURES: dict[str, tuple[str, str]] = {
    "max_pitch_rate_envelope": ("pitch_rate", "max_envelope"),
    "max_abs_pitch": ("pitch", "max_abs"),
    "max_surge": ("surge", "max"),
    "min_heave": ("heave", "min"),
}


# ----------------------------------------------------------------------------------------------
# Intervals
# ----------------------------------------------------------------------------------------------


def _rng(rule: AttributionRule, salt: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(rule.bootstrap_seed, spawn_key=(salt,)))


def _resampled_means(values: np.ndarray, rule: AttributionRule, salt: int) -> np.ndarray:
    """``n_bootstrap`` means of ``values`` resampled with replacement (NaN when fewer than 2)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size < 2 or not np.isfinite(v).all():
        return np.full(rule.n_bootstrap, np.nan)
    index = _rng(rule, salt).integers(0, v.size, size=(rule.n_bootstrap, v.size))
    return v[index].mean(axis=1)


def _interval(estimate: float, resampled: np.ndarray, confidence: float) -> dict[str, float]:
    if not np.isfinite(resampled).all():
        return {"estimate": float(estimate), "low": math.nan, "high": math.nan}
    tail = 50.0 * (1.0 - confidence)
    low, high = np.percentile(resampled, [tail, 100.0 - tail])
    return {"estimate": float(estimate), "low": float(low), "high": float(high)}


def mean_interval(values: Sequence[float], rule: AttributionRule = AttributionRule(), salt: int = 0) -> dict[str, float]:
    """The mean of ``values`` with its percentile-bootstrap interval at ``rule.confidence``."""
    v = np.asarray(values, dtype=np.float64)
    estimate = float(v.mean()) if v.size else math.nan
    return _interval(estimate, _resampled_means(v, rule, salt), rule.confidence)


# ----------------------------------------------------------------------------------------------
# Measures of one trajectory
# ----------------------------------------------------------------------------------------------


def _single(ds: xr.Dataset, what: str) -> xr.Dataset:
    """A single-trajectory Dataset over ``time``: a ``trial`` / ``realization`` dim of size one is dropped."""
    if not isinstance(ds, xr.Dataset):
        raise FowtInputError(f"{what}: must be an xarray Dataset with a 'time' coordinate")
    if "time" not in ds.dims:
        raise FowtInputError(f"{what}: has no 'time' dimension")
    for dim in list(ds.dims):
        if dim != "time":
            if ds.sizes[dim] != 1:
                raise FowtInputError(f"{what}: give one trajectory (its {dim!r} dim has {ds.sizes[dim]} entries)")
            ds = ds.isel({dim: 0})
    return ds


def trajectories(runs: Any, what: str) -> list[xr.Dataset]:
    """Single-trajectory Datasets from a list of them, or from a Dataset with a ``realization``,
    ``run`` or ``trial`` dim (``None``: none)."""
    if runs is None:
        return []
    items = [runs] if isinstance(runs, xr.Dataset) else list(runs)
    out: list[xr.Dataset] = []
    for item in items:
        if not isinstance(item, xr.Dataset):
            raise FowtInputError(f"{what}: give xarray Datasets (or a list of them)")
        dim = next((d for d in ("realization", "run", "trial") if d in item.dims), None)
        out += [item] if dim is None else [item.isel({dim: i}) for i in range(item.sizes[dim])]
    return [_single(ds, f"{what}[{i}]") for i, ds in enumerate(out)]


@dataclass(frozen=True)
class _Grid:
    """The original's time axis and where the window (and the window with context) lie on it."""

    time_s: np.ndarray
    inside: np.ndarray
    context: np.ndarray
    half_width: int

    @classmethod
    def of(cls, original: xr.Dataset, window: tuple[float, float], rule: AttributionRule) -> _Grid:
        t = np.asarray(original["time"].values, dtype=np.float64)
        if t.size < 3:
            raise FowtInputError("original: needs at least 3 time samples")
        inside = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
        if not inside.any():
            raise FowtInputError(f"window: {window[0]:g}..{window[1]:g} s does not overlap the original's time axis")
        context = (t >= window[0] - rule.context_s - 1e-9) & (t <= window[1] + rule.context_s + 1e-9)
        dt = float(np.median(np.diff(t)))
        return cls(t, inside, context, max(0, round(rule.envelope_window_s / (2 * dt))))


def _values(ds: xr.Dataset, variable: str, grid: _Grid, what: str) -> np.ndarray:
    if variable not in ds.data_vars:
        raise FowtInputError(f"{what}: has no variable {variable!r}")
    t = np.asarray(ds["time"].values, dtype=np.float64)
    x = np.asarray(ds[variable].values, dtype=np.float64)
    if t.shape != grid.time_s.shape or not np.allclose(t, grid.time_s, rtol=0, atol=1e-6):
        x = np.interp(grid.time_s, t, x, left=np.nan, right=np.nan)
    return x


def measure_value(x: np.ndarray, center: float, measure: Measure, grid: _Grid) -> np.ndarray | float:
    """The series (over the window with context) or the scalar (over the window) of ``measure``."""
    deviation = x - center
    if measure.kind == "envelope":
        return moving_rms(np.nan_to_num(deviation), grid.half_width)[grid.context]
    if measure.kind == "deviation":
        return deviation[grid.context]
    inside = x[grid.inside]
    if measure.kind == "peak_abs":
        return float(np.nanmax(np.abs(deviation[grid.inside])))
    return float(np.nanmax(inside) if measure.kind == "max" else np.nanmin(inside))


def _check_measures(measures: Sequence[str]) -> list[Measure]:
    chosen = list(dict.fromkeys(measures))
    if not chosen:
        raise FowtInputError("measures: give at least one of " + ", ".join(MEASURES))
    for name in chosen:
        if name not in MEASURES:
            raise FowtInputError(f"measure: {name!r} is not allowed; use one of {', '.join(MEASURES)}")
    return [MEASURES[name] for name in chosen]


# ----------------------------------------------------------------------------------------------
# Per event
# ----------------------------------------------------------------------------------------------


def _first_order(y_orig: np.ndarray, y_run: np.ndarray) -> float:
    variance = float(np.var(y_orig))
    if variance == 0 or not np.isfinite(y_run).all():
        return math.nan
    return float(np.mean((y_orig - y_orig.mean()) * (y_run - y_run.mean())) / variance)


def _total(y_orig: np.ndarray, y_run: np.ndarray) -> float:
    variance = float(np.var(y_orig))
    if variance == 0 or not np.isfinite(y_run).all():
        return math.nan
    return float(np.mean(((y_orig - y_orig.mean()) - (y_run - y_run.mean())) ** 2) / (2 * variance))


def _difference(a: np.ndarray, b: np.ndarray, rule: AttributionRule) -> dict[str, float]:
    estimate = float(np.mean(a) - np.mean(b)) if a.size and b.size else math.nan
    return _interval(estimate, _resampled_means(a, rule, 1) - _resampled_means(b, rule, 2), rule.confidence)


def _label(wind: Mapping[str, float], waves: Mapping[str, float], difference: Mapping[str, float],
           n_wind: int, n_waves: int) -> tuple[str, str]:
    """The label and its reason from the intervals of S_wind, S_waves and their difference."""
    if min(n_wind, n_waves) < 2:
        return UNDETERMINED, "a family has fewer than 2 re-runs, so there is no interval"
    if not all(math.isfinite(d["low"]) for d in (wind, waves, difference)):
        return UNDETERMINED, "the original does not vary over the window, or a re-run is not finite"

    def text(name: str, d: Mapping[str, float]) -> str:
        return f"{name} {d['estimate']:.2f} [{d['low']:.2f}, {d['high']:.2f}]"

    numbers = f"{text('S_wind', wind)}, {text('S_waves', waves)}, difference {text('', difference).strip()}"
    if difference["low"] > 0 and wind["low"] > 0:
        return LABELS[0], f"the wind's share is larger, its interval above 0: {numbers}"
    if difference["high"] < 0 and waves["low"] > 0:
        return LABELS[1], f"the waves' share is larger, its interval above 0: {numbers}"
    if wind["low"] <= 0 and waves["low"] <= 0:
        return UNDETERMINED, f"neither input alone reproduces the anomaly (both intervals reach 0): {numbers}"
    return UNDETERMINED, f"the intervals of the difference include 0: {numbers}"


def _measure_attribution(measure: Measure, y_orig: Any, wind_runs: list[Any], wave_runs: list[Any],
                         limits: Mapping[str, Any], baseline: float, rule: AttributionRule) -> dict[str, Any]:
    if measure.is_series:
        wind = np.array([_first_order(y_orig, y) for y in wind_runs])
        waves = np.array([_first_order(y_orig, y) for y in wave_runs])
        totals = {"wind_total": np.array([_total(y_orig, y) for y in wave_runs]),
                  "waves_total": np.array([_total(y_orig, y) for y in wind_runs])}
        limit_shares = {k: _first_order(y_orig, y) for k, y in limits.items()}
        extra: dict[str, Any] = {"original_std": float(np.std(y_orig))}
    else:
        departure = y_orig - baseline
        usable = math.isfinite(departure) and departure != 0

        def share(y: float) -> float:
            return (y - baseline) / departure if usable else math.nan

        wind, waves = np.array([share(y) for y in wind_runs]), np.array([share(y) for y in wave_runs])
        totals, limit_shares = {}, {k: share(y) for k, y in limits.items()}
        extra = {"original_value": float(y_orig), "baseline": float(baseline)}
    out: dict[str, Any] = {
        "measure": measure.name,
        "variable": measure.variable,
        "kind": "series" if measure.is_series else "scalar",
        "n_same_wind": int(wind.size),
        "n_same_waves": int(waves.size),
        "wind": mean_interval(wind, rule, 3),
        "waves": mean_interval(waves, rule, 4),
        "difference": _difference(wind, waves, rule),
        **{name: mean_interval(values, rule, 5 + i) for i, (name, values) in enumerate(totals.items())},
        "still_water": limit_shares.get("still_water", math.nan),
        "constant_wind": limit_shares.get("constant_wind", math.nan),
        **extra,
    }
    if totals:
        out["interaction"] = _difference(totals["wind_total"], wind, rule)
    out["label"], out["reason"] = _label(out["wind"], out["waves"], out["difference"], wind.size, waves.size)
    return out


def _baseline_value(measure: Measure, baseline: Sequence[xr.Dataset], grid: _Grid, center: float) -> float:
    """The ensemble mean μ of a scalar measure: its mean over independent trajectories."""
    values = [measure_value(_values(ds, measure.variable, grid, f"baseline[{i}]"), center, measure, grid)
              for i, ds in enumerate(baseline)]
    return float(np.mean(values)) if values else math.nan


def event_attribution(
    original: xr.Dataset,
    same_wind: Sequence[xr.Dataset] | xr.Dataset,
    same_waves: Sequence[xr.Dataset] | xr.Dataset,
    window: tuple[float, float],
    *,
    measures: Sequence[str] = DEFAULT_MEASURES,
    still_water: xr.Dataset | None = None,
    constant_wind: xr.Dataset | None = None,
    baseline: Sequence[xr.Dataset] | xr.Dataset = (),
    rule: AttributionRule = AttributionRule(),
) -> dict[str, Any]:
    """Each measure's shares of the anomaly in ``window`` (module docstring) and the label.

    ``original``: one trajectory over ``time``; ``same_wind`` / ``same_waves``: lists of them
    or Datasets with a ``realization`` / ``run`` / ``trial`` dim, in any number (re-runs on
    another time axis are interpolated onto the original's). ``baseline``: independent trajectories
    (other trials) for the scalar measures' ensemble mean; without them the scalar shares are
    NaN. Returns ``{"label", "reason", "primary", "window_start_s", "window_end_s",
    "starts_at_record_start", "ends_at_record_end", "rule", "measures": {name: {...}}}``; each
    measure has ``wind``, ``waves``, ``difference`` (and for series ``wind_total``,
    ``waves_total``, ``interaction``) as ``{"estimate", "low", "high"}``. The two booleans say
    whether the window reaches the first / last sample of the original: the event is cut there,
    the measures see only its part inside the record, and the reason ends saying so.
    """
    w = check_window(window)
    chosen = _check_measures(measures)
    orig = _single(original, "original")
    grid = _Grid.of(orig, w, rule)
    runs = {"same_wind": trajectories(same_wind, "same_wind"), "same_waves": trajectories(same_waves, "same_waves")}
    independent = trajectories(baseline, "baseline")
    limits = {k: _single(v, k) for k, v in (("still_water", still_water), ("constant_wind", constant_wind))
              if v is not None}
    results: dict[str, Any] = {}
    for measure in chosen:
        x_orig = _values(orig, measure.variable, grid, "original")
        center = float(np.nanmedian(x_orig))

        def of(ds: xr.Dataset, what: str, measure: Measure = measure, center: float = center) -> Any:
            return measure_value(_values(ds, measure.variable, grid, what), center, measure, grid)

        results[measure.name] = _measure_attribution(
            measure,
            of(orig, "original"),
            [of(r, f"same_wind[{i}]") for i, r in enumerate(runs["same_wind"])],
            [of(r, f"same_waves[{i}]") for i, r in enumerate(runs["same_waves"])],
            {k: of(v, k) for k, v in limits.items()},
            math.nan if measure.is_series else _baseline_value(measure, independent, grid, center),
            rule,
        )
    primary = results[chosen[0].name]
    edges = record_edges(w, (float(grid.time_s[0]), float(grid.time_s[-1])))
    reason = primary["reason"]
    if any(edges):
        reason += f"; the event is {truncation_note(*edges)}, and these shares cover only its part inside the record"
    return {
        "label": primary["label"],
        "reason": reason,
        "primary": chosen[0].name,
        "window_start_s": w[0],
        "window_end_s": w[1],
        **dict(zip(RECORD_EDGE_COLUMNS, edges)),
        "rule": rule.to_dict(),
        "measures": results,
    }


def shares_table(attribution: Mapping[str, Any]) -> pd.DataFrame:
    """One row per (measure, quantity) of an :func:`event_attribution` result: estimate, low, high."""
    rows = []
    for name, result in attribution["measures"].items():
        for quantity in ("wind", "waves", "difference", "wind_total", "waves_total", "interaction"):
            if quantity in result:
                rows.append({"measure": name, "quantity": quantity, **result[quantity]})
        for quantity in ("still_water", "constant_wind"):
            rows.append({"measure": name, "quantity": quantity, "estimate": result[quantity],
                         "low": math.nan, "high": math.nan})
    return pd.DataFrame(rows, columns=["measure", "quantity", "estimate", "low", "high"])


def flat_numbers(attribution: Mapping[str, Any]) -> dict[str, Any]:
    """The scalar numbers of an :func:`event_attribution` result as ``<measure>_<quantity>[_low|_high]``,
    and the primary measure's as ``wind_share``, ``waves_share``, ``difference``, ``interaction``
    (each with ``_low`` / ``_high``), ``still_water_share`` and ``constant_wind_share``; and
    ``starts_at_record_start`` / ``ends_at_record_end``."""
    row: dict[str, Any] = {"label": attribution["label"], "reason": attribution["reason"],
                           "primary": attribution["primary"]}
    # a verdict stored before the record's edges were checked has no such keys: nothing is claimed
    row.update({name: attribution[name] for name in RECORD_EDGE_COLUMNS if name in attribution})
    for name, result in attribution["measures"].items():
        row[f"{name}_label"] = result["label"]
        for key, value in result.items():
            if isinstance(value, Mapping):
                row[f"{name}_{key}"] = value["estimate"]
                row[f"{name}_{key}_low"], row[f"{name}_{key}_high"] = value["low"], value["high"]
            elif key in ("still_water", "constant_wind", "n_same_wind", "n_same_waves"):
                row[f"{name}_{key}"] = value
    primary = attribution["measures"][attribution["primary"]]
    for key, column in (("wind", "wind_share"), ("waves", "waves_share"), ("difference", "difference"),
                        ("interaction", "interaction")):
        if key in primary:
            row[column] = primary[key]["estimate"]
            row[f"{column}_low"], row[f"{column}_high"] = primary[key]["low"], primary[key]["high"]
    row["still_water_share"], row["constant_wind_share"] = primary["still_water"], primary["constant_wind"]
    row["n_same_wind"], row["n_same_waves"] = primary["n_same_wind"], primary["n_same_waves"]
    return row


# ----------------------------------------------------------------------------------------------
# Population
# ----------------------------------------------------------------------------------------------


def population_sample(trials: Sequence[int], size: int, root_seed: int) -> np.ndarray:
    """A random sample of ``size`` of ``trials`` (sorted), fixed by the ensemble's root seed alone."""
    pool = np.unique(np.asarray(trials, dtype=np.int64))
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 2:
        raise FowtInputError(f"population sample size: {size!r} is not allowed; use an integer >= 2")
    rng = np.random.default_rng(np.random.SeedSequence(int(root_seed), spawn_key=(2**31 - 1,)))
    return np.sort(rng.choice(pool, size=min(int(size), pool.size), replace=False))


def trial_measures(trajectories: xr.Dataset, envelope_window_s: float = AttributionRule.envelope_window_s) -> pd.DataFrame:
    """:data:`POPULATION_MEASURES` of each trajectory (dims ``run`` or ``trial`` × ``time``), one row each."""
    dim = next(d for d in trajectories.dims if d != "time")
    t = np.asarray(trajectories["time"].values, dtype=np.float64)
    half_width = max(0, round(envelope_window_s / (2 * float(np.median(np.diff(t))))))
    out = {}
    for name, (variable, reduction) in POPULATION_MEASURES.items():
        x = np.asarray(trajectories[variable].transpose(dim, "time").values, dtype=np.float64)
        deviation = x - np.median(x, axis=1, keepdims=True)
        if reduction == "max_envelope":
            out[name] = moving_rms(deviation, half_width).max(axis=1)
        elif reduction == "max_abs":
            out[name] = np.abs(x).max(axis=1)
        else:
            out[name] = x.max(axis=1) if reduction == "max" else x.min(axis=1)
    return pd.DataFrame(out, index=pd.Index(np.asarray(trajectories[dim].values), name=dim))


def population_estimates(a: np.ndarray, w: np.ndarray, v: np.ndarray) -> dict[str, np.ndarray]:
    """The estimators of the module docstring along the last axis (samples)."""

    def janon(y: np.ndarray, z: np.ndarray) -> np.ndarray:
        m = ((y + z) / 2).mean(axis=-1)
        return ((y * z).mean(axis=-1) - m**2) / (((y**2 + z**2) / 2).mean(axis=-1) - m**2)

    pooled = np.concatenate([a, w, v], axis=-1)
    variance = pooled.var(axis=-1)
    s_wind, s_waves = janon(a, w), janon(a, v)
    return {
        "wind": s_wind,
        "waves": s_waves,
        "interaction": 1.0 - s_wind - s_waves,
        "wind_total": ((a - v) ** 2).mean(axis=-1) / (2 * variance),
        "waves_total": ((a - w) ** 2).mean(axis=-1) / (2 * variance),
    }


def population_shares(original: pd.DataFrame, same_wind: pd.DataFrame, same_waves: pd.DataFrame,
                      rule: AttributionRule = AttributionRule()) -> pd.DataFrame:
    """The ensemble's wind, wave and interaction shares of each measure (module docstring).

    The three tables have one row per sampled trial (the same index: the trial, its same-wind
    and its same-waves re-run) and one column per measure. Rows are matched by index and sorted,
    so the result does not depend on their order. One row per (measure, quantity): ``estimate``,
    ``low``, ``high``, ``n_trials``.
    """
    index = original.index.sort_values()
    for name, table in (("same_wind", same_wind), ("same_waves", same_waves)):
        if not table.index.sort_values().equals(index):
            raise FowtInputError(f"population: {name} has other trials than the originals")
    a, w, v = (t.loc[index] for t in (original, same_wind, same_waves))
    if len(index) < 2:
        raise FowtInputError(f"population: {len(index)} trials; needs at least 2")
    resample = _rng(rule, 9).integers(0, len(index), size=(rule.n_bootstrap, len(index)))
    rows = []
    for measure in original.columns:
        arrays = [np.asarray(t[measure], dtype=np.float64) for t in (a, w, v)]
        # a measure (or a resample of it) without variance has no shares: NaN, not a warning
        with np.errstate(invalid="ignore", divide="ignore"):
            estimates = population_estimates(*arrays)
            resampled = population_estimates(*(x[resample] for x in arrays))
        for quantity, estimate in estimates.items():
            rows.append({"measure": measure, "quantity": quantity, "n_trials": len(index),
                         **_interval(float(estimate), resampled[quantity], rule.confidence)})
    return pd.DataFrame(rows, columns=["measure", "quantity", "estimate", "low", "high", "n_trials"])


__all__ = [
    "CATEGORY_MEASURES",
    "DEFAULT_MEASURES",
    "MEASURES",
    "POPULATION_MEASURES",
    "Measure",
    "event_attribution",
    "flat_numbers",
    "mean_interval",
    "population_sample",
    "population_shares",
    "trajectories",
    "shares_table",
    "trial_measures",
]
