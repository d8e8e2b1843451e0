"""The dashboard's data layer: the products of a results folder, read lazily and shared by the sessions.

A :class:`Results` is opened once per folder and shared by every session through
:func:`open_results` (until the catalog changes). It opens files only through the catalog
(:mod:`fowt.dashboard.catalog`). The ensemble is opened lazily (consolidated metadata only) and
read one trial at a time (:meth:`Results.trajectory`: one chunk per variable, a few tens of ms,
an LRU of recent trials); the small analysis products (bands, distributions, events) are loaded
on first use; the heave–pitch binned statistics are computed from the ensemble on first use. A
product that is not listed in the catalog gives a :class:`~fowt.dashboard.catalog.Problem`
saying what is missing and which command produces it.

The events table is normalised here (:func:`normalize_events`) to the columns the page relies
on, and an event is matched to its spectra and re-runs by its identifying coordinates. No Panel
here: the state and views (:mod:`fowt.dashboard.state`, :mod:`fowt.dashboard.views`) build on it.
"""

from __future__ import annotations

import collections
import logging
import math
import os
import re
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fowt import store
from fowt.dashboard.catalog import CATALOG_RELPATH, Catalog, DashboardError, Problem, product_problem, read_catalog
from fowt.dashboard.channels import (
    INNER_BAND,
    MEDIAN,
    OUTER_BAND,
    band_key,
    channel_label,
    ordered_channels,
    percentile_index,
)
from fowt.errors import FowtInputError

log = logging.getLogger(__name__)

STATE_SAMPLE_STRIDE = 20  # the paper's pooled states: every 20th 0.5 s sample (10 s)
HEAVE_PITCH_BINS = 100
TRAJECTORY_CACHE = 16  # trials kept decoded (all channels): ~16 x 12 x 12 kB


class Results:
    """The products of one results folder, as listed by its catalog.

    Every file is opened through :meth:`Catalog.product`, i.e. only the catalog's hrefs. The
    ensemble stays on disk (lazy); one trial is read per request. Thread-safe.
    """

    def __init__(self, catalog: Catalog):
        self.catalog = catalog
        self.root = catalog.root
        self._lock = threading.RLock()
        self._ensemble = None
        self._bands: Any = None
        self._bands_problem: Problem | None = None
        self._bands_loaded = False
        self._dist: Any = None
        self._dist_loaded = False
        self._dist_problem: Problem | None = None
        self._events: Any = None
        self._events_loaded = False
        self._events_problem: Problem | None = None
        self._heave_pitch: Any = None
        self._heave_pitch_lock = threading.Lock()
        self._trajectories: collections.OrderedDict[int, dict[str, np.ndarray]] = collections.OrderedDict()
        self._event_stores: dict[str, tuple[Any, Problem | None]] = {}
        self._open_ensemble()

    # -- products the catalog does not give ------------------------------------------------------

    def refusal(self, product_id: str) -> str | None:
        """Why the catalog's entry of ``product_id`` was refused (e.g. it points outside the results folder), if it was."""
        for problem in self.catalog.problems:
            href = re.search(r"href '([^']*)'", problem.detail or "")
            named = f"{product_id!r}" in problem.what or (href is not None and Path(href.group(1)).stem == product_id)
            if named:
                return f"{problem.what} ({problem.detail})" if problem.detail else problem.what
        return None

    def missing(self, product_id: str) -> Problem:
        """The :class:`Problem` of a product not in the catalog: refused (and why), or not computed yet."""
        reason = self.refusal(product_id)
        return product_problem(product_id, f"refused by the catalog: {reason}") if reason else product_problem(product_id)

    # -- the ensemble ---------------------------------------------------------------------------

    def _open_ensemble(self) -> None:
        if not self.catalog.has("ensemble"):
            raise DashboardError(self.missing("ensemble").markdown())
        path = self.catalog.product("ensemble").path
        try:
            ds = store.open_ensemble(path)  # verified against its checksums
        except (FowtInputError, OSError, ValueError) as exc:
            raise DashboardError(product_problem("ensemble", f"listed in the catalog but unreadable ({exc})").markdown()) from None
        if "trial" not in ds.dims or "time" not in ds.dims:
            raise DashboardError(product_problem("ensemble", "it has no (trial, time) dimensions").markdown())
        self._ensemble = ds
        self.trials = np.asarray(ds["trial"].values).astype(np.int64) if "trial" in ds.coords else np.arange(ds.sizes["trial"])
        self._trial_index = {int(t): i for i, t in enumerate(self.trials)}
        self.time = np.asarray(ds["time"].values, dtype=np.float64)
        self.time_attrs = dict(ds["time"].attrs)
        self.channels = ordered_channels(
            [str(n) for n, v in ds.data_vars.items() if set(v.dims) == {"trial", "time"} and np.issubdtype(v.dtype, np.number)]
        )
        if not self.channels:
            raise DashboardError(product_problem("ensemble", "it holds no (trial, time) variable").markdown())
        if self.trials.size == 0 or self.time.size == 0:
            raise DashboardError(product_problem("ensemble", "it is empty (no trials or no time samples)").markdown())
        self.attrs = {name: dict(ds[name].attrs) for name in self.channels}
        self.seeds = {name: np.asarray(ds[name].values) for name in ("wind_seed", "wave_seed") if name in ds.coords}
        self.chunk_trials = self._chunk_trials(ds)

    @staticmethod
    def _chunk_trials(ds: Any) -> int | None:
        for var in ds.data_vars.values():
            chunks = var.encoding.get("chunks") or var.encoding.get("preferred_chunks")
            if isinstance(chunks, Mapping):
                return int(chunks.get("trial", 0)) or None
            if chunks:
                return int(chunks[var.dims.index("trial")])
        return None

    @property
    def ensemble(self) -> Any:
        return self._ensemble

    @property
    def n_trials(self) -> int:
        return int(self.trials.size)

    def has_trial(self, trial: Any) -> bool:
        try:
            return int(trial) in self._trial_index and float(trial) == int(trial)
        except (TypeError, ValueError, OverflowError):
            return False

    def trial_index(self, trial: Any) -> int:
        """The position of trial number ``trial`` in the ensemble (DashboardError if absent)."""
        if not self.has_trial(trial):
            lo, hi = int(self.trials.min()), int(self.trials.max())
            shown = repr(trial) if len(repr(trial)) <= 24 else f"{repr(trial)[:20]}… ({len(repr(trial))} characters)"
            raise DashboardError(f"Trial {shown} is not in the ensemble; choose a trial number from {lo} to {hi}.")
        return self._trial_index[int(trial)]

    def label(self, name: str) -> str:
        """``"surge [m]"``: the short name and the CF unit."""
        return channel_label(name, self.attrs.get(name, {}).get("units"))

    def trajectory(self, trial: Any, channels: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """Trial ``trial``'s series (float32, on the ensemble's time axis) for ``channels``.

        Reads one chunk per channel not yet cached; keeps the last :data:`TRAJECTORY_CACHE`
        trials decoded.
        """
        index = self.trial_index(trial)
        names = list(self.channels if channels is None else channels)
        unknown = [n for n in names if n not in self.channels]
        if unknown:
            raise DashboardError(f"Channel {unknown[0]!r} is not in the ensemble; available: {', '.join(self.channels)}.")
        with self._lock:
            cached = self._trajectories.get(index)
            if cached is not None:
                self._trajectories.move_to_end(index)
            else:
                cached = {}
                self._trajectories[index] = cached
                while len(self._trajectories) > TRAJECTORY_CACHE:
                    self._trajectories.popitem(last=False)
            missing = [n for n in names if n not in cached]
        for name in missing:
            var = self._ensemble[name].variable
            if var.dims != ("trial", "time"):
                var = var.transpose("trial", "time")
            values = np.asarray(var[index].values, dtype=np.float32)
            with self._lock:
                cached[name] = values
        return {n: cached[n] for n in names}

    def trial_seeds(self, trial: Any) -> dict[str, int]:
        index = self.trial_index(trial)
        return {name: int(values[index]) for name, values in self.seeds.items()}

    # -- bands ----------------------------------------------------------------------------------

    def bands(self) -> dict[str, dict[str, np.ndarray]] | None:
        """Per channel: the band arrays on the ensemble's time axis (``p12.5``, …, ``min``, ``max``).

        None (and :meth:`bands_problem` says why) when the catalog does not list the bands.
        """
        with self._lock:
            if not self._bands_loaded:
                self._bands, self._bands_problem = self._load_bands()
                self._bands_loaded = True
            return self._bands

    def bands_problem(self) -> Problem | None:
        self.bands()
        return self._bands_problem

    def _load_bands(self) -> tuple[dict[str, dict[str, np.ndarray]] | None, Problem | None]:
        if not self.catalog.has("bands"):
            return None, self.missing("bands")
        try:
            ds = store.open_store(self.catalog.product("bands").path)
        except (FowtInputError, OSError, ValueError) as exc:
            return None, product_problem("bands", f"listed but unreadable ({exc})")
        if "percentile" not in ds.coords or "time" not in ds.coords:
            return None, product_problem("bands", "it has no percentile/time coordinates")
        levels = np.asarray(ds["percentile"].values, dtype=float)
        time_b = np.asarray(ds["time"].values, dtype=float)
        same_axis = time_b.shape == self.time.shape and np.allclose(time_b, self.time)
        if not same_axis:
            return None, product_problem("bands", "its time axis differs from the ensemble's (stale); re-run")
        out: dict[str, dict[str, np.ndarray]] = {}
        wanted = (OUTER_BAND[0], INNER_BAND[0], MEDIAN, INNER_BAND[1], OUTER_BAND[1])
        for name in self.channels:
            if name not in ds.data_vars:
                continue
            da = ds[name].transpose("percentile", "time")
            rows = {p: percentile_index(levels, p) for p in wanted}
            take = [i for i in rows.values() if i is not None]
            values = np.asarray(da.isel(percentile=take).values, dtype=np.float32) if take else np.empty((0, time_b.size))
            series: dict[str, np.ndarray] = {}
            for p, i in rows.items():
                if i is not None:
                    series[band_key(p)] = values[take.index(i)]
            for env in ("min", "max"):
                if f"{name}_{env}" in ds.data_vars:
                    series[env] = np.asarray(ds[f"{name}_{env}"].values, dtype=np.float32)
            out[name] = series
        bands_n_trials = int(ds.attrs.get("n_trials", 0) or 0)
        problem = None
        if bands_n_trials and bands_n_trials != self.n_trials:
            problem = product_problem(
                "bands", f"computed from {bands_n_trials} trials but the ensemble has {self.n_trials} (stale)"
            )
        return out, problem

    # -- distributions --------------------------------------------------------------------------

    def distributions(self) -> Any:
        """The distributions product (in memory), or None (see :meth:`distributions_problem`)."""
        with self._lock:
            if not self._dist_loaded:
                self._dist_loaded = True
                if not self.catalog.has("distributions"):
                    self._dist_problem = self.missing("distributions")
                else:
                    try:
                        self._dist = store.open_store(self.catalog.product("distributions").path).drop_vars(
                            lambda ds: [n for n in ds.data_vars if str(n).endswith(("_trial_max", "_trial_min"))]
                        ).load()
                    except (FowtInputError, OSError, ValueError, KeyError) as exc:
                        self._dist_problem = product_problem("distributions", f"listed but unreadable ({exc})")
            return self._dist

    def distributions_problem(self) -> Problem | None:
        self.distributions()
        return self._dist_problem

    @property
    def heave_pitch_ready(self) -> bool:
        """Whether :meth:`heave_pitch` returns at once (the statistics are loaded or computed)."""
        return self._heave_pitch is not None

    def heave_pitch(self, bins: int = HEAVE_PITCH_BINS, stride: int = STATE_SAMPLE_STRIDE) -> Any:
        """The paper's heave–pitch binned scatter (:func:`fowt.analysis.heave_pitch.binned_scatter` layout).

        The catalog's ``heave_pitch`` product when it lists one; otherwise computed from the
        ensemble (``bins`` equal heave bins, every ``stride``-th sample), one chunk of trials at a
        time, once per folder.
        """
        with self._heave_pitch_lock:  # not self._lock: trials stay readable while this runs
            if self._heave_pitch is not None:
                return self._heave_pitch
            if self.catalog.has("heave_pitch"):
                try:
                    ds = store.open_store(self.catalog.product("heave_pitch").path).load()
                    if {"x_center", "y_mean", "y_percentile", "count"} <= set(ds.variables):
                        self._heave_pitch = ds
                        return ds
                except (FowtInputError, OSError, ValueError, KeyError):
                    log.warning("dashboard: the heave_pitch product is unreadable; computing it from the ensemble")
            for name in ("heave", "pitch"):
                if name not in self.channels:
                    raise DashboardError(f"The ensemble has no {name!r} variable; the heave–pitch scatter needs heave and pitch.")
            from fowt.analysis.heave_pitch import binned_scatter  # scipy.stats takes ~1 s to import: not unless needed

            try:
                self._heave_pitch = binned_scatter(self._ensemble, "heave", "pitch", bins=bins, stride=stride)
            except FowtInputError as exc:
                raise DashboardError(f"The heave–pitch scatter cannot be computed: {exc}") from None
            return self._heave_pitch

    # -- events, spectra, re-runs ----------------------------------------------------------------

    def events(self) -> Any:
        """The flagged-events table (pandas), or None (see :meth:`events_problem`)."""
        with self._lock:
            if not self._events_loaded:
                self._events_loaded = True
                self._events, self._events_problem = self._load_events()
            return self._events

    def events_problem(self) -> Problem | None:
        self.events()
        return self._events_problem

    def _load_events(self) -> tuple[Any, Problem | None]:
        if not self.catalog.has("events"):
            return None, self.missing("events")
        path = self.catalog.product("events").path
        try:
            table = read_events_table(path)
        except (OSError, ValueError, ImportError, DashboardError) as exc:
            return None, product_problem("events", f"listed but unreadable ({exc})")
        table = normalize_events(table, self)
        return table, None

    def _event_store(self, product_id: str) -> tuple[Any, Problem | None]:
        with self._lock:
            stores = self._event_stores
            if product_id in stores:
                return stores[product_id]
            if not self.catalog.has(product_id):
                stores[product_id] = (None, self.missing(product_id))
            else:
                try:
                    stores[product_id] = (store.open_store(self.catalog.product(product_id).path), None)
                except (FowtInputError, OSError, ValueError, KeyError) as exc:
                    stores[product_id] = (None, product_problem(product_id, f"listed but unreadable ({exc})"))
            return stores[product_id]

    def event_spectra(self, record: Mapping[str, Any]) -> tuple[Any, str | None]:
        """The spectra of one event (a :func:`fowt.analysis.spectra.event_spectra` Dataset) or why there are none.

        The spectra store stacks the events along ``event``, each identified by the coordinates
        ``event_id``, ``trial``, ``category``, ``rank`` along it (those present); the frequency
        may be a coordinate per event (``frequency(event, bin)``, NaN-padded).
        """
        ds, problem = self._event_store("spectra")
        if ds is None:
            return None, problem.markdown() if problem else "no spectra"
        if "event" not in ds.dims:
            return None, "The spectra store has no `event` dimension; the page cannot tell the events apart."
        hits = _matching(ds, "event", _event_keys(record))
        if hits.size == 0:
            return None, f"No spectra for this event (trial {int(record['trial'])}) in the spectra store."
        return ds.isel(event=int(hits[0])).load(), None

    def event_reruns(self, record: Mapping[str, Any]) -> tuple[Any, str | None]:
        """The controlled re-runs of one event or why there are none.

        The re-runs store stacks every re-run trajectory along ``run`` (dims ``(run, time)``,
        the output variables), each with the coordinates ``event_id``, ``trial``, ``category``,
        ``rank`` of its event (those present), ``family`` (:data:`fowt.analysis.reruns.FAMILIES`),
        ``realization`` and the verdict's ``label`` and ``reason``.
        """
        ds, problem = self._event_store("reruns")
        if ds is None:
            return None, problem.markdown() if problem else "no re-runs"
        if "run" not in ds.dims or "family" not in ds.coords:
            return None, "The re-runs store has no `run` dimension with a `family` coordinate; the page cannot show it."
        hits = _matching(ds, "run", _event_keys(record))
        if hits.size == 0:
            return None, f"No re-runs for this event (trial {int(record['trial'])}) in the re-runs store."
        return ds.isel(run=hits).load(), None


# -- the events table -----------------------------------------------------------------------------

EVENT_CATEGORY_COLUMNS = ("category", "kind", "type")
EVENT_START_COLUMNS = ("start_s", "event_start_s", "window_start_s", "t_start_s")
EVENT_STOP_COLUMNS = ("end_s", "event_end_s", "window_end_s", "window_stop_s", "stop_s", "t_end_s")
EVENT_TIME_COLUMNS = ("time_s", "t_peak_s", "peak_time_s")
EVENT_WINDOW_S = 200.0  # shown around an event that has a time but no region
EVENT_CONTEXT_S = 25.0  # at least this much shown on each side of an event's region
#: the columns the page adds to the events table (hidden in the table)
EVENT_ADDED_COLUMNS = ("event_start_s", "event_end_s", "window_start_s", "window_stop_s")
#: columns of a verdict, in the events table or the re-runs store
VERDICT_COLUMNS = ("label", "verdict")


def read_events_table(path: Path) -> Any:
    """The events table from the catalog's file (Parquet or CSV)."""
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        return pd.read_parquet(path)
    if suffix in (".csv", ".txt"):
        return pd.read_csv(path)
    raise DashboardError(f"events: {path.name} is neither Parquet nor CSV")


def _first_column(table: Any, names: Sequence[str]) -> str | None:
    for name in names:
        if name in table.columns:
            return name
    return None


def normalize_events(table: Any, results: Results | None = None) -> Any:
    """The events table (:data:`fowt.analysis.events.EVENT_COLUMNS`) with the columns the page relies on.

    - ``category`` (``"event"`` when the table has none);
    - ``event_start_s`` / ``event_end_s``: the flagged region (``start_s`` / ``end_s``; a peak
      time alone gives a zero-length region; nothing gives the whole run);
    - ``window_start_s`` / ``window_stop_s``: what is shown, the region widened by half its
      length and at least :data:`EVENT_CONTEXT_S` on each side (a peak time: ±
      :data:`EVENT_WINDOW_S` / 2), clipped to the run;
    - ``starts_at_record_start`` / ``ends_at_record_end``: the event is cut by the record's start
      / end (:data:`fowt.analysis.events.RECORD_EDGE_COLUMNS`): the table's own columns, or, for a
      table without them, the region against the run's first and last sample (a table without
      times: not cut).

    Rows whose ``trial`` is not in the ensemble are dropped and the index is reset: rows are
    addressed by position only.
    """
    from fowt.analysis.events import RECORD_EDGE_COLUMNS, event_record_edges

    table = pd.DataFrame(table).copy()
    if "trial" not in table.columns:
        raise DashboardError("events: the table has no 'trial' column")
    table["trial"] = pd.to_numeric(table["trial"], errors="coerce")
    table = table[table["trial"].notna()].copy()
    table["trial"] = table["trial"].astype(np.int64)
    category = _first_column(table, EVENT_CATEGORY_COLUMNS)
    table["category"] = table[category].astype(str) if category else "event"
    t0, t1 = (float(results.time[0]), float(results.time[-1])) if results is not None else (0.0, math.inf)
    start = _first_column(table, EVENT_START_COLUMNS)
    stop = _first_column(table, EVENT_STOP_COLUMNS)
    peak = _first_column(table, EVENT_TIME_COLUMNS)
    if start and stop:
        lo = pd.to_numeric(table[start], errors="coerce")
        hi = pd.to_numeric(table[stop], errors="coerce")
        pad = np.maximum(EVENT_CONTEXT_S, 0.5 * (hi - lo).fillna(0.0).clip(lower=0.0))
    elif peak:
        lo = hi = pd.to_numeric(table[peak], errors="coerce")
        pad = pd.Series(EVENT_WINDOW_S / 2, index=table.index)
    else:
        lo = pd.Series(t0, index=table.index)
        hi = pd.Series(t1, index=table.index)
        pad = pd.Series(0.0, index=table.index)
    lo, hi = lo.fillna(t0).clip(lower=t0, upper=t1), hi.fillna(t1).clip(lower=t0, upper=t1)
    swapped = hi < lo
    lo, hi = lo.where(~swapped, hi), hi.where(~swapped, lo)
    table["event_start_s"], table["event_end_s"] = lo.astype(float), hi.astype(float)
    table["window_start_s"] = (lo - pad).clip(lower=t0).astype(float)
    table["window_stop_s"] = (hi + pad).clip(upper=t1).astype(float)
    empty = table["window_stop_s"] <= table["window_start_s"]
    table.loc[empty, "window_start_s"] = t0
    table.loc[empty, "window_stop_s"] = t1
    # a table without the columns is judged by its region; a row without a region is not cut
    known = bool((start and stop) or peak)
    judged = table.assign(start_s=table["event_start_s"] if known else math.nan,
                          end_s=table["event_end_s"] if known else math.nan)
    edges = [event_record_edges(row, (t0, t1)) for row in judged.to_dict("records")]
    for position, name in enumerate(RECORD_EDGE_COLUMNS):
        table[name] = np.array([pair[position] for pair in edges], dtype=bool)
    if results is not None:
        table = table[table["trial"].map(results.has_trial)]
    return table.reset_index(drop=True)


def _event_keys(record: Mapping[str, Any]) -> dict[str, Any]:
    """What identifies an event across products: its ``event_id`` and trial, category, rank (those present)."""
    keys: dict[str, Any] = {"trial": int(record["trial"])}
    for name in ("event_id", "category", "rank"):
        value = record.get(name)
        if value is not None and not (isinstance(value, float) and math.isnan(value)):
            keys[name] = value
    return keys


def _matching(ds: Any, dim: str, keys: Mapping[str, Any]) -> np.ndarray:
    """Positions along ``dim`` of ``ds`` whose coordinates (event_id, trial, category, rank) match ``keys``."""
    n = int(ds.sizes[dim])
    hit = np.ones(n, dtype=bool)
    used = 0
    for name, value in keys.items():
        if name in ds.coords and ds[name].dims == (dim,):
            values = np.asarray(ds[name].values)
            if values.dtype.kind in "iuf":
                hit &= values.astype(float) == float(value)
            else:
                hit &= values.astype(str) == str(value)
            used += 1
    if used == 0 or "trial" not in ds.coords:
        return np.empty(0, dtype=int)
    return np.flatnonzero(hit)


def _present(value: Any) -> bool:
    if value is None or (isinstance(value, str) and not value):
        return False
    return not (isinstance(value, (float, np.floating)) and math.isnan(value))


def _first(reruns: Any, name: str) -> Any:
    """A per-run coordinate's (or attribute's) value for one event's re-runs."""
    if name in reruns.coords:
        return np.asarray(reruns[name].values).ravel()[0]
    return reruns.attrs.get(name)


def event_shares(record: Mapping[str, Any], reruns: Any = None) -> dict[str, float]:
    """The event's primary shares (``wind_share``, ``wind_share_low``, … as the verdict table
    names them) from the events table's columns, else from the re-runs store's coordinates."""
    names = [f"{n}{end}" for n in ("wind_share", "waves_share", "difference") for end in ("", "_low", "_high")]
    names += ["still_water_share", "constant_wind_share"]
    out = {}
    for name in names:
        value = record.get(name)
        if not _present(value) and reruns is not None:
            value = _first(reruns, name)
        if _present(value):
            out[name] = float(value)
    return out


def verdict_markdown(record: Mapping[str, Any], reruns: Any = None) -> str:
    """The verdict of an event (wind-dominant / wave-dominant / undetermined), its reason and the
    shares with their intervals, as Markdown.

    From the events table's ``label``/``verdict`` and ``reason`` columns, else from the re-runs
    store (attrs, or ``label``/``reason`` coordinates along ``run``).
    """
    label = reason = None
    for name in VERDICT_COLUMNS:
        if _present(record.get(name)):
            label, reason = str(record[name]), record.get("reason")
            break
    if label is None and reruns is not None:
        for name in VERDICT_COLUMNS:
            if _present(_first(reruns, name)):
                label, reason = str(_first(reruns, name)), _first(reruns, "reason")
                break
    if label is None:
        return "**Verdict:** not available."
    text = f"**Verdict: {label}**" + (f": {reason}" if _present(reason) else "")
    shares = event_shares(record, reruns)
    rows = [
        f"| {title} | {shares[key]:.2f} | {shares.get(key + '_low', math.nan):.2f} – {shares.get(key + '_high', math.nan):.2f} |"
        for key, title in (("wind_share", "same wind"), ("waves_share", "same waves"), ("difference", "difference"))
        if key in shares
    ]
    rows += [f"| {title} | {shares[key]:.2f} | (one run) |"
             for key, title in (("still_water_share", "still water"), ("constant_wind_share", "constant wind"))
             if key in shares]
    if rows:
        text += "\n\n| share of the anomaly reproduced by | estimate | interval |\n|---|---|---|\n" + "\n".join(rows)
    return text


# -- sharing the data between sessions ------------------------------------------------------------

_RESULTS: dict[Path, Results] = {}
_RESULTS_LOCK = threading.Lock()


def open_results(results: str | os.PathLike) -> Results:
    """The :class:`Results` of a folder, shared by every session until its catalog changes."""
    root = Path(results).expanduser().resolve()
    with _RESULTS_LOCK:
        cached = _RESULTS.get(root)
        if cached is not None:
            try:
                if (root / CATALOG_RELPATH).stat().st_mtime_ns == cached.catalog.mtime_ns:
                    return cached
            except OSError:
                pass
            _RESULTS.pop(root, None)
    opened = Results(read_catalog(root))
    with _RESULTS_LOCK:
        _RESULTS[root] = opened
    return opened


def default_results_dir(argv: Sequence[str] = (), cwd: str | os.PathLike | None = None) -> Path:
    """The results folder to open: ``argv[0]`` if given, else ``./results`` (the pipeline's)."""
    if argv:
        return Path(argv[0]).expanduser()
    return Path(cwd or os.getcwd()) / "results"


__all__ = ["Results", "default_results_dir", "event_shares", "normalize_events", "open_results", "verdict_markdown"]
