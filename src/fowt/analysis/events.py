"""Flagged events: automatic detection and classification of the paper's anomalies (§III.B).

Every criterion is a field of :class:`EventCriteria` (units in the name; defaults and the reasons
for them in ``docs/events.md``). "Normal" is never an absolute number: the levels are pooled
ensemble statistics (:class:`NormalLevels`, from :func:`normal_levels`), so the criteria are
scale-free and carry over to other presets, wind speeds or seas.

Signals (per trial, on the ensemble's uniform time axis)
    - deviation of channel ``c``: ``c(t) − median_c`` (``median_c`` pooled over trials and time);
    - envelope ``e_c(t)``: the centred moving RMS of the deviation over ``envelope_window_s``
      (shorter at the record ends, where only the available samples count);
    - envelope ratios ``r_c(t) = e_c(t) / L_c(q)`` with ``L_c(q)`` the pooled quantile ``q`` of
      ``e_c``; the *platform* ratio is the largest over ``platform_variables`` (pitch, pitch
      rate, heave), the *pitch* ratio the largest over ``pitch_variables``. At
      ``q = normal_quantile`` a ratio ≥ 1 means "no longer normal" (elevated); at
      ``q = anomaly_quantile`` it means "anomalous";
    - wind drop ``d(t) = max(wind over [t − wind_drop_window_s, t]) − wind(t)`` (m/s);
    - absolute deviations ``|surge − median|``, ``|surge_velocity − median|``,
      ``|wave_elevation − median|``.

Regions are maximal runs of samples meeting a condition; runs at most ``merge_gap_s`` apart are
merged. A region's ``start_s`` / ``end_s`` are the times of its first / last sample.

The record's edges: the output record starts after the spin-up and ends with the run, so an
event whose window reaches its first or last sample may have begun earlier or go on later
(:func:`record_edges`; :func:`truncation_note` words it for figures, pages and verdicts).

Categories (one anomaly may be flagged in more than one)
    ``wind_drop_surge``   a rotor collapse (rotor speed ≤ (1 − ``rotor_drop_fraction``) ×
                          median) such that, from ``wind_drop_lookback_s`` before it to its end,
                          the wind dropped suddenly (``d ≥ wind_drop_sigma`` × pooled wind std)
                          and the blade pitch reached its lower limit (the ensemble's lowest
                          blade pitch + ``blade_pitch_tolerance_deg``), and up to
                          ``wind_drop_response_s`` after it ``|surge − median|`` reached its
                          pooled ``wind_drop_surge_quantile``. Window: look-back to response
                          (overlapping windows merged). Score: the surge excursion / its level.
    ``wave_surge``        ``|surge − median|`` or ``|surge_velocity − median|`` at or above its
                          pooled ``surge_quantile``, while within ± ``wave_context_s`` the
                          ``|wave elevation − median|`` reaches its pooled ``wave_quantile`` and
                          the rotor does not collapse. Window: the excursion ± context. Score:
                          the larger excursion / its level.
    ``short_correlated``  a platform-elevated region (normal ratio ≥ 1) that is anomalous
                          somewhere (anomaly ratio ≥ 1), lasts at most ``short_max_duration_s``
                          and ends before the record does (the return to normal is seen).
                          Score: the peak anomaly ratio.
    ``long_correlated``   a platform-elevated, somewhere anomalous region lasting at least
                          ``long_min_duration_s``. Score: duration / ``long_min_duration_s`` ×
                          the mean normal ratio over the region.
    ``quiet_pitch``       a pitch-elevated, somewhere anomalous region lasting at least
                          ``quiet_min_duration_s`` while, over the region widened by half an
                          envelope window, the wind and wave envelopes stay below their pooled
                          ``quiet_input_quantile``, ``|wave elevation − median|`` stays below its
                          pooled ``quiet_wave_quantile`` and the rotor does not collapse. Score:
                          duration / ``quiet_min_duration_s`` × the mean pitch normal ratio.

Output of :func:`detect_events`: a DataFrame with the columns :data:`EVENT_COLUMNS`, at most
``top_k`` rows per category (the highest scores), ordered by category (:data:`CATEGORIES`
order), then score (descending), trial, start; ``rank`` counts from 1 within a category.
``starts_at_record_start`` / ``ends_at_record_end`` (booleans) say whether the window reaches the
record's first / last sample: the event is cut there, and ``duration_s`` is a lower bound. The
``peak_*`` / ``min_*`` columns are measured over ``[start_s, end_s]`` alike for every category:
``peak_<channel>`` is the signed value where ``|channel − median|`` is largest, ``min_*`` are
minima, ``wind_drop_mps`` the largest ``d``, ``peak_envelope_ratio`` /
``peak_pitch_envelope_ratio`` the largest platform / pitch *normal* ratio. ``wind_seed`` /
``wave_seed`` come from the ensemble (what regenerates the trial's inputs). ``df.attrs`` holds
``criteria``, ``levels`` (plain dicts), ``top_k`` and ``categories``.

The ensemble is read three times in blocks of whole trials (pooled raw samples, pooled envelope
samples, detection), at most ``max_block_bytes`` of float64 working arrays per block; the pooled
statistics use every ``stats_stride``-th sample (default every 10th: 5 s at the study's 0.5 s).
The result does not depend on the block size.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from fowt.analysis.blocks import (
    DEFAULT_BLOCK_BYTES,
    TIME_DIM,
    TRIAL_DIM,
    block_length,
    chunk_hint,
    iter_blocks,
    read_block,
)
from fowt.analysis.criteria import CATEGORIES, EventCriteria, field_docs
from fowt.errors import FowtInputError

EVENT_COLUMNS: tuple[str, ...] = (
    "trial",
    "category",
    "rank",
    "start_s",
    "end_s",
    "duration_s",
    "starts_at_record_start",
    "ends_at_record_end",
    "score",
    "peak_envelope_ratio",
    "peak_pitch_envelope_ratio",
    "wind_drop_mps",
    "min_wind_speed_mps",
    "min_rotor_speed_rpm",
    "min_blade_pitch_deg",
    "peak_surge_m",
    "peak_surge_velocity_mps",
    "peak_heave_m",
    "peak_pitch_deg",
    "peak_pitch_rate_degps",
    "peak_wave_elevation_m",
    "wind_seed",
    "wave_seed",
)
#: peak column -> (ensemble variable, how it is measured)
PEAK_COLUMNS: dict[str, tuple[str, str]] = {
    "min_wind_speed_mps": ("wind_speed", "min"),
    "min_rotor_speed_rpm": ("rotor_speed", "min"),
    "min_blade_pitch_deg": ("blade_pitch", "min"),
    "peak_surge_m": ("surge", "dev"),
    "peak_surge_velocity_mps": ("surge_velocity", "dev"),
    "peak_heave_m": ("heave", "dev"),
    "peak_pitch_deg": ("pitch", "dev"),
    "peak_pitch_rate_degps": ("pitch_rate", "dev"),
    "peak_wave_elevation_m": ("wave_elevation", "dev"),
}
#: The columns saying that an event is cut by the record's start / end (its duration a lower bound).
RECORD_EDGE_COLUMNS: tuple[str, str] = ("starts_at_record_start", "ends_at_record_end")
#: How far (s) a window's end may lie inside the record and still reach its edge: event times are
#: the record's own sample times, so only a round trip through text can move them, and by far less.
RECORD_EDGE_TOLERANCE_S = 1e-6
WIND, WAVES, SURGE, SURGE_RATE = "wind_speed", "wave_elevation", "surge", "surge_velocity"
ROTOR, BLADE = "rotor_speed", "blade_pitch"


# ----------------------------------------------------------------------------------------------
# Criteria
# ----------------------------------------------------------------------------------------------


def criteria_table(criteria: EventCriteria) -> pd.DataFrame:
    """One row per criterion: ``name``, ``value``, ``doc`` (from the dataclass field comments)."""
    docs = field_docs(EventCriteria)
    return pd.DataFrame(
        [{"name": f.name, "value": getattr(criteria, f.name), "doc": docs.get(f.name, "")}
         for f in dataclasses.fields(criteria)]
    )


# ----------------------------------------------------------------------------------------------
# Signals
# ----------------------------------------------------------------------------------------------


def time_step_s(ensemble: xr.Dataset | xr.DataArray) -> float:
    """The uniform step of the time axis, or an input error."""
    t = np.asarray(ensemble[TIME_DIM].values, dtype=np.float64)
    if t.size < 2:
        raise FowtInputError("events: the time axis needs at least two samples")
    step = np.diff(t)
    if not np.allclose(step, step[0], rtol=1e-6, atol=0.0) or step[0] <= 0:
        raise FowtInputError("events: the time axis must be uniform and increasing")
    return float(step[0])


def moving_rms(deviation: np.ndarray, half_width: int) -> np.ndarray:
    """Centred moving RMS over ``2·half_width + 1`` samples along the last axis (shrinks at the ends)."""
    x = np.asarray(deviation, dtype=np.float64)
    n = x.shape[-1]
    sq = np.concatenate([np.zeros(x.shape[:-1] + (1,)), np.cumsum(x * x, axis=-1)], axis=-1)
    idx = np.arange(n)
    lo = np.clip(idx - half_width, 0, n)
    hi = np.clip(idx + half_width + 1, 0, n)
    total = sq[..., hi] - sq[..., lo]
    return np.sqrt(np.maximum(total, 0.0) / (hi - lo))


def wind_drop_mps(wind: np.ndarray, window: int) -> np.ndarray:
    """``max(wind[t − window … t]) − wind(t)`` along the last axis (≥ 0)."""
    w = np.asarray(wind, dtype=np.float64)
    running = w.copy()
    for k in range(1, min(window, w.shape[-1] - 1) + 1):
        np.maximum(running[..., k:], w[..., :-k], out=running[..., k:])
    return running - w


def regions(mask: np.ndarray, merge_gap: int = 0) -> list[tuple[int, int]]:
    """Runs of True as inclusive ``(first, last)`` sample pairs; runs ≤ ``merge_gap`` apart merge."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    d = np.diff(m.astype(np.int8), prepend=np.int8(0), append=np.int8(0))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    merged: list[list[int]] = []
    for s, e in zip(starts.tolist(), ends.tolist()):
        if merged and s - merged[-1][1] - 1 <= merge_gap:
            merged[-1][1] = e
        else:
            merged.append([s, e])
    return [(a, b) for a, b in merged]


# ----------------------------------------------------------------------------------------------
# The record's edges
# ----------------------------------------------------------------------------------------------


def record_edges(window: tuple[float, float], record: tuple[float, float]) -> tuple[bool, bool]:
    """``(starts_at_record_start, ends_at_record_end)``: whether ``window`` (start, end in s)
    reaches the first / last sample time of ``record`` (first, last in s)."""
    return (bool(float(window[0]) <= float(record[0]) + RECORD_EDGE_TOLERANCE_S),
            bool(float(window[1]) >= float(record[1]) - RECORD_EDGE_TOLERANCE_S))


def _stored_flag(value: Any) -> bool | None:
    """A stored boolean (Python or NumPy, or the text ``True`` / ``False`` of a CSV) or None."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, str) and value in ("True", "False"):
        return value == "True"
    return None


def event_record_edges(event: Mapping[str, Any], record: tuple[float, float]) -> tuple[bool, bool]:
    """An events-table row's ``(starts_at_record_start, ends_at_record_end)``: its own columns,
    or, for a row without them (a per-event job's parameters, a table written before them), its
    window against ``record`` (the first and last sample times, s); a row without a window is
    not cut."""
    stored = [_stored_flag(event.get(name)) for name in RECORD_EDGE_COLUMNS]
    if stored[0] is not None and stored[1] is not None:
        return stored[0], stored[1]
    return record_edges((event.get("start_s", math.nan), event.get("end_s", math.nan)), record)


def truncation_note(starts_at_record_start: bool, ends_at_record_end: bool) -> str:
    """What to say of an event cut by the record's edges, e.g. ``cut by the record's start: its
    duration is a lower bound``; ``""`` for an event inside the record."""
    if starts_at_record_start and ends_at_record_end:
        edge = "cut by the record's start and end (it spans the whole record)"
    elif starts_at_record_start:
        edge = "cut by the record's start"
    elif ends_at_record_end:
        edge = "cut by the record's end"
    else:
        return ""
    return f"{edge}: its duration is a lower bound"


# ----------------------------------------------------------------------------------------------
# Normal levels (pooled ensemble statistics)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NormalLevels:
    """Pooled ensemble statistics the criteria are relative to.

    ``median[v]``: pooled median of variable ``v``; ``abs_dev[v][q]``: pooled quantile ``q`` of
    ``|v − median|``; ``envelope[v][q]``: pooled quantile ``q`` of ``v``'s envelope;
    ``wind_std_mps``: pooled wind standard deviation; ``blade_pitch_floor_deg``: the ensemble's
    lowest blade pitch (every sample); ``n_trials``, ``n_samples`` (pooled samples per variable).
    """

    median: dict[str, float]
    abs_dev: dict[str, dict[float, float]]
    envelope: dict[str, dict[float, float]]
    wind_std_mps: float
    blade_pitch_floor_deg: float
    n_trials: int
    n_samples: int
    envelope_window_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "median": dict(self.median),
            "abs_dev": {v: {str(q): x for q, x in d.items()} for v, d in self.abs_dev.items()},
            "envelope": {v: {str(q): x for q, x in d.items()} for v, d in self.envelope.items()},
            "wind_std_mps": self.wind_std_mps,
            "blade_pitch_floor_deg": self.blade_pitch_floor_deg,
            "n_trials": self.n_trials,
            "n_samples": self.n_samples,
            "envelope_window_s": self.envelope_window_s,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> NormalLevels:
        return cls(
            median={k: float(v) for k, v in data["median"].items()},
            abs_dev={v: {float(q): float(x) for q, x in d.items()} for v, d in data["abs_dev"].items()},
            envelope={v: {float(q): float(x) for q, x in d.items()} for v, d in data["envelope"].items()},
            wind_std_mps=float(data["wind_std_mps"]),
            blade_pitch_floor_deg=float(data["blade_pitch_floor_deg"]),
            n_trials=int(data["n_trials"]),
            n_samples=int(data["n_samples"]),
            envelope_window_s=float(data["envelope_window_s"]),
        )

    def envelope_level(self, variable: str, q: float) -> float:
        return self.envelope[variable][float(q)]


def _requirements(criteria: EventCriteria, categories: Sequence[str]) -> tuple[list[str], list[str]]:
    """(variables needed, envelope variables needed) for the chosen categories."""
    need: list[str] = []
    env: list[str] = []
    for cat in categories:
        if cat == "wind_drop_surge":
            need += [WIND, ROTOR, BLADE, SURGE]
        elif cat == "wave_surge":
            need += [SURGE, SURGE_RATE, WAVES, WIND, ROTOR]
        elif cat in ("short_correlated", "long_correlated"):
            need += list(criteria.platform_variables)
            env += list(criteria.platform_variables)
        elif cat == "quiet_pitch":
            need += [*criteria.pitch_variables, WIND, WAVES, ROTOR]
            env += [*criteria.pitch_variables, WIND, WAVES]
    if env:  # peak_* ratio columns
        env += [v for v in (*criteria.platform_variables, *criteria.pitch_variables) if v not in env]
        need += env
    return list(dict.fromkeys(need)), list(dict.fromkeys(env))


def _check_categories(categories: Sequence[str] | None) -> list[str]:
    if categories is None:
        return list(CATEGORIES)
    chosen = list(dict.fromkeys(categories))
    for cat in chosen:
        if cat not in CATEGORIES:
            raise FowtInputError(f"event category: {cat!r} is not allowed; use one of {', '.join(CATEGORIES)}")
    if not chosen:
        raise FowtInputError("event categories: give at least one")
    return chosen


def _check_variables(ensemble: xr.Dataset, names: Iterable[str]) -> None:
    for dim in (TRIAL_DIM, TIME_DIM):
        if dim not in ensemble.dims:
            raise FowtInputError(f"events: the ensemble has no {dim!r} dimension")
    for name in names:
        if name not in ensemble.data_vars or set(ensemble[name].dims) != {TRIAL_DIM, TIME_DIM}:
            raise FowtInputError(f"events: variable {name!r} (trial, time) is missing from the ensemble")
    if ensemble.sizes[TRIAL_DIM] < 1:
        raise FowtInputError("events: the ensemble has no trials")


def _block_trials(ensemble: xr.Dataset, names: Sequence[str], n_arrays: int, max_block_bytes: int) -> int:
    n_trials, n_time = int(ensemble.sizes[TRIAL_DIM]), int(ensemble.sizes[TIME_DIM])
    return block_length(n_trials, n_time * max(1, n_arrays), max_block_bytes, chunk_hint(ensemble[names[0]], TRIAL_DIM))


def _quantile_set(criteria: EventCriteria) -> tuple[dict[str, set[float]], set[float]]:
    dev = {
        SURGE: {criteria.wind_drop_surge_quantile, criteria.surge_quantile},
        SURGE_RATE: {criteria.surge_quantile},
        WAVES: {criteria.wave_quantile, criteria.quiet_wave_quantile},
    }
    env = {criteria.normal_quantile, criteria.anomaly_quantile, criteria.quiet_input_quantile}
    return dev, env


def normal_levels(
    ensemble: xr.Dataset,
    criteria: EventCriteria = EventCriteria(),
    *,
    categories: Sequence[str] | None = None,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
) -> NormalLevels:
    """The pooled statistics of :class:`NormalLevels` (two passes over the ensemble)."""
    chosen = _check_categories(categories)
    need, env_vars = _requirements(criteria, chosen)
    peak_vars = [v for v, _ in PEAK_COLUMNS.values() if v in ensemble.data_vars]
    names = list(dict.fromkeys([*need, *peak_vars]))
    _check_variables(ensemble, names)
    dt = time_step_s(ensemble)
    stride = criteria.stats_stride
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    length = _block_trials(ensemble, names, len(names), max_block_bytes)

    pooled: dict[str, list[np.ndarray]] = {n: [] for n in names}
    blade_floor = math.inf
    for sl in iter_blocks(n_trials, length):
        for n in names:
            block = read_block(ensemble[n], trial=sl)
            pooled[n].append(block[:, ::stride].ravel().astype(np.float32))
            if n == BLADE:
                finite = block[np.isfinite(block)]
                if finite.size:
                    blade_floor = min(blade_floor, float(finite.min()))
            del block
    samples = {n: _finite(np.concatenate(p)) for n, p in pooled.items()}
    del pooled
    median = {n: float(np.median(s)) if s.size else math.nan for n, s in samples.items()}
    dev_q, env_q = _quantile_set(criteria)
    abs_dev = {}
    for n, qs in dev_q.items():
        if n in samples and samples[n].size:
            d = np.abs(samples[n].astype(np.float64) - median[n])
            abs_dev[n] = {float(q): float(v) for q, v in zip(sorted(qs), np.quantile(d, sorted(qs)))}
    wind_std = float(np.std(samples[WIND].astype(np.float64))) if WIND in samples and samples[WIND].size else math.nan
    n_samples = int(max((s.size for s in samples.values()), default=0))
    del samples

    envelope: dict[str, dict[float, float]] = {}
    if env_vars:
        half = _half_width(criteria, dt)
        env_pooled: dict[str, list[np.ndarray]] = {n: [] for n in env_vars}
        for sl in iter_blocks(n_trials, length):
            for n in env_vars:
                e = moving_rms(read_block(ensemble[n], trial=sl) - median[n], half)
                env_pooled[n].append(e[:, ::stride].ravel().astype(np.float32))
                del e
        for n in env_vars:
            s = _finite(np.concatenate(env_pooled[n])).astype(np.float64)
            qs = sorted(env_q)
            envelope[n] = {float(q): float(v) for q, v in zip(qs, np.quantile(s, qs))} if s.size else {
                float(q): math.nan for q in qs
            }
    return NormalLevels(
        median=median,
        abs_dev=abs_dev,
        envelope=envelope,
        wind_std_mps=wind_std,
        blade_pitch_floor_deg=blade_floor if math.isfinite(blade_floor) else math.nan,
        n_trials=n_trials,
        n_samples=n_samples,
        envelope_window_s=float(criteria.envelope_window_s),
    )


def _finite(x: np.ndarray) -> np.ndarray:
    return x[np.isfinite(x)]


def _half_width(criteria: EventCriteria, dt: float) -> int:
    return max(0, round(criteria.envelope_window_s / (2.0 * dt)))


def _samples(seconds: float, dt: float) -> int:
    return max(0, round(seconds / dt))


def _positive_level(value: float) -> float:
    """A level to divide by: tiny positive when the pooled level is zero (a constant channel)."""
    return value if value > 0 else np.finfo(np.float64).tiny


# ----------------------------------------------------------------------------------------------
# Detection
# ----------------------------------------------------------------------------------------------


def _ratio(variables: Sequence[str], levels: NormalLevels, q: float, envelopes: Mapping[str, np.ndarray]) -> np.ndarray:
    out = None
    for v in variables:
        r = envelopes[v] / _positive_level(levels.envelope_level(v, q))
        out = r if out is None else np.maximum(out, r)
    assert out is not None
    return out


def _signed_peak(x: np.ndarray, center: float) -> float:
    finite = np.isfinite(x)
    if not finite.any():
        return math.nan
    dev = np.where(finite, np.abs(x - center), -np.inf)
    return float(x[int(np.argmax(dev))])


def _nanmin(x: np.ndarray) -> float:
    finite = x[np.isfinite(x)]
    return float(finite.min()) if finite.size else math.nan


def _nanmax(x: np.ndarray) -> float:
    finite = x[np.isfinite(x)]
    return float(finite.max()) if finite.size else math.nan


def _candidate(
    trial: Any, category: str, i0: int, i1: int, score: float, times: np.ndarray, row: int,
    blocks: Mapping[str, np.ndarray], signals: Mapping[str, np.ndarray], levels: NormalLevels,
    seeds: Mapping[str, np.ndarray],
) -> dict[str, Any]:
    s = slice(i0, i1 + 1)
    window = (float(times[i0]), float(times[i1]))
    out: dict[str, Any] = {
        "trial": trial,
        "category": category,
        "start_s": window[0],
        "end_s": window[1],
        "duration_s": window[1] - window[0],
        **dict(zip(RECORD_EDGE_COLUMNS, record_edges(window, (float(times[0]), float(times[-1]))))),
        "score": float(score),
    }
    for col, key in (("peak_envelope_ratio", "platform"), ("peak_pitch_envelope_ratio", "pitch"),
                     ("wind_drop_mps", "drop")):
        out[col] = _nanmax(signals[key][row, s]) if key in signals else math.nan
    for col, (var, how) in PEAK_COLUMNS.items():
        if var not in blocks:
            out[col] = math.nan
        elif how == "min":
            out[col] = _nanmin(blocks[var][row, s])
        else:
            out[col] = _signed_peak(blocks[var][row, s], levels.median.get(var, 0.0))
    for name in ("wind_seed", "wave_seed"):
        out[name] = seeds[name][row] if name in seeds else None
    return out


def _sort_key(row: Mapping[str, Any]) -> tuple:
    score = row["score"]
    return (-(score if np.isfinite(score) else -np.inf), _trial_key(row["trial"]), row["start_s"])


def _trial_key(trial: Any) -> Any:
    try:
        return (0, float(trial))
    except (TypeError, ValueError):
        return (1, str(trial))


def _padded(found: list[tuple[int, int]], before: int, after: int, n: int) -> list[tuple[int, int, int, int]]:
    """Regions widened by (before, after) samples, overlapping windows merged.

    Returns ``(window_first, window_last, core_first, core_last)``: the merged window and the
    span of the regions inside it.
    """
    out: list[list[int]] = []
    for a, b in found:
        i0, i1 = max(0, a - before), min(n - 1, b + after)
        if out and i0 <= out[-1][1]:
            out[-1][1] = max(out[-1][1], i1)
            out[-1][3] = b
        else:
            out.append([i0, i1, a, b])
    return [tuple(w) for w in out]  # type: ignore[misc]


def _detect_trial(
    row: int, trial: Any, times: np.ndarray, blocks: Mapping[str, np.ndarray], signals: Mapping[str, np.ndarray],
    criteria: EventCriteria, levels: NormalLevels, chosen: Sequence[str], dt: float, seeds: Mapping[str, np.ndarray],
) -> list[dict[str, Any]]:
    n = times.size
    gap = _samples(criteria.merge_gap_s, dt)
    found: list[dict[str, Any]] = []

    def add(category: str, i0: int, i1: int, score: float) -> None:
        found.append(_candidate(trial, category, i0, i1, score, times, row, blocks, signals, levels, seeds))

    drop_threshold = criteria.wind_drop_sigma * levels.wind_std_mps if WIND in blocks else math.inf
    drop = signals.get("drop")
    rotor_collapse = (1.0 - criteria.rotor_drop_fraction) * levels.median.get(ROTOR, math.nan)

    if "wind_drop_surge" in chosen:
        surge_level = levels.abs_dev[SURGE][criteria.wind_drop_surge_quantile]
        blade_limit = levels.blade_pitch_floor_deg + criteria.blade_pitch_tolerance_deg
        before, after = _samples(criteria.wind_drop_lookback_s, dt), _samples(criteria.wind_drop_response_s, dt)
        collapse = blocks[ROTOR][row] <= rotor_collapse
        for i0, i1, _, b in _padded(regions(collapse, gap), before, after, n):
            lead = slice(i0, b + 1)  # from the look-back to the end of the collapse
            dropped = _nanmax(drop[row, lead]) >= drop_threshold
            at_limit = _nanmin(blocks[BLADE][row, lead]) <= blade_limit
            surge_exc = _nanmax(np.abs(blocks[SURGE][row, i0 : i1 + 1] - levels.median[SURGE]))
            if dropped and at_limit and surge_exc >= surge_level:
                add("wind_drop_surge", i0, i1, surge_exc / _positive_level(surge_level))

    if "wave_surge" in chosen:
        s_level = levels.abs_dev[SURGE][criteria.surge_quantile]
        v_level = levels.abs_dev[SURGE_RATE][criteria.surge_quantile]
        w_level = levels.abs_dev[WAVES][criteria.wave_quantile]
        s_exc = np.abs(blocks[SURGE][row] - levels.median[SURGE]) / _positive_level(s_level)
        v_exc = np.abs(blocks[SURGE_RATE][row] - levels.median[SURGE_RATE]) / _positive_level(v_level)
        excess = np.fmax(s_exc, v_exc)
        pad = _samples(criteria.wave_context_s, dt)
        for i0, i1, a, b in _padded(regions(excess >= 1.0, gap), pad, pad, n):
            s = slice(i0, i1 + 1)
            waves = _nanmax(np.abs(blocks[WAVES][row, s] - levels.median[WAVES]))
            collapsed = _nanmin(blocks[ROTOR][row, s]) <= rotor_collapse
            if waves >= w_level and not collapsed:
                add("wave_surge", i0, i1, _nanmax(excess[a : b + 1]))

    if "short_correlated" in chosen or "long_correlated" in chosen:
        ratio, peak = signals["platform"][row], signals["platform_peak"][row]
        for a, b in regions(ratio >= 1.0, gap):
            top = _nanmax(peak[a : b + 1])
            if not top >= 1.0:
                continue  # elevated, but never anomalous
            duration = times[b] - times[a]
            if "short_correlated" in chosen and duration <= criteria.short_max_duration_s and b < n - 1:
                add("short_correlated", a, b, top)
            if "long_correlated" in chosen and duration >= criteria.long_min_duration_s:
                add("long_correlated", a, b, duration / criteria.long_min_duration_s * float(np.nanmean(ratio[a : b + 1])))

    if "quiet_pitch" in chosen:
        ratio, peak = signals["pitch"][row], signals["pitch_peak"][row]
        half = _half_width(criteria, dt)
        quiet_wave = levels.abs_dev[WAVES][criteria.quiet_wave_quantile]
        for a, b in regions(ratio >= 1.0, gap):
            duration = times[b] - times[a]
            if duration < criteria.quiet_min_duration_s or not _nanmax(peak[a : b + 1]) >= 1.0:
                continue
            s = slice(max(0, a - half), min(n, b + half + 1))
            calm_wind = _nanmax(signals["wind_env"][row, s]) < 1.0 and _nanmin(blocks[ROTOR][row, s]) > rotor_collapse
            calm_sea = _nanmax(signals["wave_env"][row, s]) < 1.0 and _nanmax(
                np.abs(blocks[WAVES][row, s] - levels.median[WAVES])
            ) < quiet_wave
            if calm_wind and calm_sea:
                add("quiet_pitch", a, b, duration / criteria.quiet_min_duration_s * float(np.nanmean(ratio[a : b + 1])))
    return found


def detect_events(
    ensemble: xr.Dataset,
    criteria: EventCriteria = EventCriteria(),
    top_k: int = 20,
    *,
    categories: Sequence[str] | None = None,
    levels: NormalLevels | None = None,
    max_block_bytes: int = DEFAULT_BLOCK_BYTES,
) -> pd.DataFrame:
    """Flag and classify events in every trial; at most ``top_k`` per category (module docstring).

    ``levels`` (from :func:`normal_levels`) may be given to judge trials against another
    ensemble's statistics (e.g. a subset against the full study); by default they are computed
    from ``ensemble`` itself.
    """
    if isinstance(top_k, bool) or not isinstance(top_k, (int, np.integer)) or top_k < 1:
        raise FowtInputError(f"top_k: {top_k!r} is not allowed; use an integer >= 1")
    if not isinstance(criteria, EventCriteria):
        raise FowtInputError("events: criteria must be an EventCriteria")
    chosen = _check_categories(categories)
    need, env_vars = _requirements(criteria, chosen)
    peak_vars = [v for v, _ in PEAK_COLUMNS.values() if v in ensemble.data_vars]
    names = list(dict.fromkeys([*need, *peak_vars]))
    _check_variables(ensemble, names)
    dt = time_step_s(ensemble)
    if levels is None:
        levels = normal_levels(ensemble, criteria, categories=chosen, max_block_bytes=max_block_bytes)
    _check_levels(levels, criteria, env_vars, need)
    times = np.asarray(ensemble[TIME_DIM].values, dtype=np.float64)
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    trial_ids = np.asarray(ensemble[TRIAL_DIM].values) if TRIAL_DIM in ensemble.coords else np.arange(n_trials)
    seed_arrays = {
        name: np.asarray(ensemble[name].values)
        for name in ("wind_seed", "wave_seed")
        if name in ensemble.variables and ensemble[name].dims == (TRIAL_DIM,)
    }
    length = _block_trials(ensemble, names, len(names) + len(env_vars) + 6, max_block_bytes)
    half = _half_width(criteria, dt)
    kept: dict[str, list[dict[str, Any]]] = {c: [] for c in chosen}
    for sl in iter_blocks(n_trials, length):
        blocks = {n: read_block(ensemble[n], trial=sl) for n in names}
        envelopes = {v: moving_rms(blocks[v] - levels.median[v], half) for v in env_vars}
        signals: dict[str, np.ndarray] = {}
        if WIND in blocks:
            signals["drop"] = wind_drop_mps(blocks[WIND], _samples(criteria.wind_drop_window_s, dt))
        if "short_correlated" in chosen or "long_correlated" in chosen or env_vars:
            for key, variables in (("platform", criteria.platform_variables), ("pitch", criteria.pitch_variables)):
                signals[key] = _ratio(variables, levels, criteria.normal_quantile, envelopes)
                signals[f"{key}_peak"] = _ratio(variables, levels, criteria.anomaly_quantile, envelopes)
        if "quiet_pitch" in chosen:
            signals["wind_env"] = envelopes[WIND] / _positive_level(levels.envelope_level(WIND, criteria.quiet_input_quantile))
            signals["wave_env"] = envelopes[WAVES] / _positive_level(
                levels.envelope_level(WAVES, criteria.quiet_input_quantile)
            )
        seeds = {k: v[sl] for k, v in seed_arrays.items()}
        for row in range(sl.stop - sl.start):
            trial = trial_ids[sl.start + row]
            trial = int(trial) if np.issubdtype(np.asarray(trial).dtype, np.integer) else trial
            for event in _detect_trial(row, trial, times, blocks, signals, criteria, levels, chosen, dt, seeds):
                kept[event["category"]].append(event)
        for cat in chosen:  # bound the memory: keep only the best top_k so far
            kept[cat] = sorted(kept[cat], key=_sort_key)[:top_k]
        del blocks, envelopes, signals

    rows = []
    for cat in chosen:
        for rank, event in enumerate(kept[cat], start=1):
            rows.append({**event, "rank": rank})
    table = pd.DataFrame(rows, columns=list(EVENT_COLUMNS))
    for name in ("wind_seed", "wave_seed"):
        if name in seed_arrays and len(table):
            table[name] = table[name].astype(seed_arrays[name].dtype)
    table["rank"] = table["rank"].astype(np.int64)
    for name in RECORD_EDGE_COLUMNS:  # boolean even when no event is flagged
        table[name] = table[name].astype(bool)
    table.attrs["criteria"] = criteria.to_dict()
    table.attrs["levels"] = levels.to_dict()
    table.attrs["top_k"] = int(top_k)
    table.attrs["categories"] = list(chosen)
    return table


def _check_levels(levels: NormalLevels, criteria: EventCriteria, env_vars: Sequence[str], need: Sequence[str]) -> None:
    if not isinstance(levels, NormalLevels):
        raise FowtInputError("events: levels must be a NormalLevels (from fowt.analysis.events.normal_levels)")
    dev_q, env_q = _quantile_set(criteria)
    for v in env_vars:
        if v not in levels.envelope or any(float(q) not in levels.envelope[v] for q in env_q):
            raise FowtInputError(f"events: levels lack the envelope quantiles of {v!r}; recompute them with these criteria")
    for v in need:
        if v not in levels.median:
            raise FowtInputError(f"events: levels lack the median of {v!r}; recompute them with these criteria")
    for v, qs in dev_q.items():
        if v in need and (v not in levels.abs_dev or any(float(q) not in levels.abs_dev[v] for q in qs)):
            raise FowtInputError(f"events: levels lack the |{v} - median| quantiles; recompute them with these criteria")
    if abs(levels.envelope_window_s - criteria.envelope_window_s) > 1e-12 and env_vars:
        raise FowtInputError(
            f"events: levels were computed with envelope_window_s {levels.envelope_window_s:g}, "
            f"not {criteria.envelope_window_s:g}; recompute them"
        )


def event_window(event: Mapping[str, Any]) -> tuple[float, float]:
    """``(start_s, end_s)`` of an events-table row (a Series or a mapping)."""
    return float(event["start_s"]), float(event["end_s"])


__all__ = [
    "CATEGORIES",
    "EVENT_COLUMNS",
    "RECORD_EDGE_COLUMNS",
    "EventCriteria",
    "NormalLevels",
    "criteria_table",
    "detect_events",
    "event_record_edges",
    "event_window",
    "moving_rms",
    "normal_levels",
    "record_edges",
    "regions",
    "truncation_note",
    "wind_drop_mps",
]
