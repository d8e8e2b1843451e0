"""The Panel dashboard of a results folder: trajectories against the ensemble, events, distributions.

``fowt dashboard [RESULTS]`` (or ``panel serve dashboard/app.py [--args RESULTS]``) calls
:func:`build_app` once per browser session; everything the page does lives here, in three layers:

1. **Catalog** (:func:`read_catalog`): the results folder's STAC catalog
   (``results/catalog/catalog.json``, :mod:`fowt.catalog`) is the only list of files the dashboard
   may open. Each item's ``data`` asset is resolved relative to the item and must lie inside the
   results folder; anything else is reported as a problem and never opened. Nothing typed in the
   browser is ever turned into a path: the page only sends trial numbers, row numbers of the
   in-memory events table, channel names from a fixed list and a time window.
2. **Data** (:class:`Results`, opened once per folder and shared by the sessions through
   :func:`open_results`): the ensemble is opened lazily (consolidated metadata only) and read one
   trial at a time (:meth:`Results.trajectory`: one chunk per variable, a few tens of ms, an LRU
   of recent trials); the small analysis products (bands, distributions, events) are loaded on
   first use; the heave–pitch binned statistics are computed from the ensemble on first use.
   A product that is not listed in the catalog gives a :class:`Problem` saying what is missing
   and which command produces it.
3. **State and views** (:class:`DashboardState`, :class:`TrajectoryView`, :class:`EventsView`,
   :class:`DistributionsView`): the state holds the trial, the channels, the time window and the
   selected event; the views draw Bokeh figures from :class:`Results` and follow the state.
   Switching trial only replaces the data of one line per channel (the band sources stay).

The percentile bands are those of the paper's event figures (MODEL.md §10): 12.5–87.5 % and
37.5–62.5 % shaded, the median and the min/max envelope across trials at every time.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import logging
import math
import os
import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fowt.palette import COLORS
from fowt.variables import PAPER_EVENT_CHANNELS, VARIABLES

log = logging.getLogger("fowt.dashboard.views")

# ----------------------------------------------------------------------------------------------
# What the dashboard shows
# ----------------------------------------------------------------------------------------------

#: The nine channels of the paper's event figures, in their order.
PAPER_CHANNELS: tuple[str, ...] = PAPER_EVENT_CHANNELS
#: The trajectory browser's default channels: the paper's nine, rotor speed and blade pitch.
DEFAULT_CHANNELS: tuple[str, ...] = PAPER_CHANNELS + ("rotor_speed", "blade_pitch")
#: Short panel titles (the CF long names are long for a 140 px panel).
SHORT_NAMES: dict[str, str] = {
    "wind_speed": "wind speed",
    "wave_elevation": "wave elevation",
    "surge": "surge",
    "surge_velocity": "surge rate",
    "heave": "heave",
    "heave_velocity": "heave rate",
    "pitch": "pitch",
    "pitch_rate": "pitch rate",
    "pitch_acceleration": "pitch acceleration",
    "rotor_speed": "rotor speed",
    "blade_pitch": "blade pitch",
    "tendon_tension": "tendon tension",
}
#: The ensemble's variables in the paper's panel order (fowt.variables).
CHANNEL_ORDER: tuple[str, ...] = tuple(VARIABLES)
OUTER_BAND: tuple[float, float] = (12.5, 87.5)
INNER_BAND: tuple[float, float] = (37.5, 62.5)
MEDIAN = 50.0

CATALOG_RELPATH = Path("catalog") / "catalog.json"
RUN_ALL = "snakemake -c2"
#: product id -> (what it is, file in the results folder, Snakemake rule that writes it)
PRODUCT_INFO: dict[str, tuple[str, str, str]] = {
    "ensemble": ("the ensemble of trajectories", "ensemble.zarr", "ensemble"),
    "bands": ("the ensemble's percentile bands", "bands.zarr", "bands"),
    "distributions": ("the pooled-state and per-trial-extreme distributions", "distributions.zarr", "distributions"),
    "events": ("the flagged events", "events.csv", "events"),
    "spectra": ("the events' calm/anomalous spectra", "spectra.zarr", "spectra"),
    "reruns": ("the events' controlled re-runs", "reruns.zarr", "reruns"),
}
STATE_SAMPLE_STRIDE = 20  # the paper's pooled states: every 20th 0.5 s sample (10 s)
HEAVE_PITCH_BINS = 100
TRAJECTORY_CACHE = 16  # trials kept decoded (all channels): ~16 x 12 x 12 kB


class DashboardError(Exception):
    """A problem the page reports in words (never as a traceback)."""


@dataclasses.dataclass(frozen=True)
class Problem:
    """Something missing from the results folder: what, and the command that produces it."""

    what: str
    command: str
    detail: str = ""

    def markdown(self) -> str:
        text = f"**{self.what}**"
        if self.detail:
            text += f": {self.detail}"
        return text + f"  \nProduce it with `{self.command}` in the fowt checkout (it writes `results/`)."


def product_problem(product_id: str, reason: str = "not computed yet (not listed in the catalog)") -> Problem:
    """The :class:`Problem` of a product that cannot be shown."""
    what, file, rule = PRODUCT_INFO.get(product_id, (product_id, product_id, product_id))
    return Problem(
        what=f"{what.capitalize()} ({file})",
        command=f"{RUN_ALL} results/catalog",
        detail=f"{reason}; Snakemake rule `{rule}`, then `catalog` lists it",
    )


# ----------------------------------------------------------------------------------------------
# 1. The catalog: the only list of files the dashboard opens
# ----------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Product:
    """One catalog item: its id, the resolved path of its ``data`` asset, its other assets."""

    id: str
    path: Path
    media_type: str
    title: str
    properties: Mapping[str, Any]
    assets: Mapping[str, Path]


@dataclasses.dataclass(frozen=True)
class Catalog:
    """The products a results folder's catalog lists (and the problems found reading it)."""

    root: Path
    path: Path
    products: Mapping[str, Product]
    study: Mapping[str, Any]
    problems: tuple[Problem, ...] = ()
    mtime_ns: int = 0

    def has(self, product_id: str) -> bool:
        return product_id in self.products

    def product(self, product_id: str) -> Product:
        """The listed product; a product not in the catalog is a :class:`DashboardError`."""
        try:
            return self.products[product_id]
        except KeyError:
            raise DashboardError(product_problem(product_id).markdown()) from None


def _inside(path: Path, root: Path) -> bool:
    try:
        path.relative_to(root)
        return True
    except ValueError:
        return False


def _resolve_href(base: Path, href: Any, root: Path) -> Path | None:
    """``href`` (relative to the folder ``base``) as a path inside ``root``, or None if it is not one."""
    if not isinstance(href, str) or not href or ("://" in href and not href.startswith("file://")):
        return None
    href = href.removeprefix("file://")
    path = Path(href)
    path = (path if path.is_absolute() else base / path).resolve()
    return path if _inside(path, root) else None


def _read_json(path: Path) -> dict[str, Any]:
    with open(path, encoding="utf-8") as handle:
        data = json.load(handle)
    if not isinstance(data, dict):
        raise ValueError("not a JSON object")
    return data


def results_problem(root: Path) -> Problem | None:
    """Why ``root`` cannot be opened at all (no folder, no catalog), or None."""
    if not root.exists():
        return Problem(
            what=f"No results folder at {root}",
            command=RUN_ALL,
            detail="the pipeline has not been run here (or give another folder: `panel serve dashboard/app.py --args PATH`)",
        )
    if not root.is_dir():
        return Problem(what=f"{root} is not a folder", command=RUN_ALL, detail="give a results folder")
    if not (root / CATALOG_RELPATH).is_file():
        return Problem(
            what=f"No catalog at {root / CATALOG_RELPATH}",
            command=f"{RUN_ALL} results/catalog",
            detail="the results folder is incomplete (the catalog is written last, once every product exists)",
        )
    return None


def read_catalog(results: str | os.PathLike) -> Catalog:
    """The products listed in ``<results>/catalog/catalog.json``.

    Raises :class:`DashboardError` (with the problem in words) when the folder or the catalog is
    missing or unreadable; an item or asset that cannot be used (unreadable, or an href outside
    the results folder) is left out and reported in :attr:`Catalog.problems`.
    """
    root = Path(results).expanduser().resolve()
    problem = results_problem(root)
    if problem is not None:
        raise DashboardError(problem.markdown())
    path = root / CATALOG_RELPATH
    try:
        catalog = _read_json(path)
        mtime_ns = path.stat().st_mtime_ns
    except (OSError, ValueError) as exc:
        raise DashboardError(
            Problem(f"The catalog {path} is unreadable", f"{RUN_ALL} results/catalog", str(exc)).markdown()
        ) from None
    problems: list[Problem] = []
    products: dict[str, Product] = {}
    for link in catalog.get("links", []) or []:
        if not isinstance(link, dict) or link.get("rel") != "item":
            continue
        item_path = _resolve_href(path.parent, link.get("href"), root)
        if item_path is None:
            problems.append(Problem("A catalog item outside the results folder", f"{RUN_ALL} results/catalog", f"href {link.get('href')!r} ignored"))
            continue
        try:
            item = _read_json(item_path)
        except (OSError, ValueError) as exc:
            problems.append(Problem(f"Catalog item {item_path.name} is unreadable", f"{RUN_ALL} results/catalog", str(exc)))
            continue
        item_id = str(item.get("id", item_path.stem))
        assets: dict[str, Path] = {}
        data_media, data_title = "", ""
        for key, asset in (item.get("assets") or {}).items():
            if not isinstance(asset, dict):
                continue
            asset_path = _resolve_href(item_path.parent, asset.get("href"), root)
            if asset_path is None:
                problems.append(
                    Problem(
                        f"Asset {key!r} of catalog item {item_id!r} is outside the results folder",
                        f"{RUN_ALL} results/catalog",
                        f"href {asset.get('href')!r} ignored",
                    )
                )
                continue
            assets[str(key)] = asset_path
            if key == "data":
                data_media, data_title = str(asset.get("type", "")), str(asset.get("title", ""))
        if "data" not in assets:
            problems.append(Problem(f"Catalog item {item_id!r} has no usable data asset", f"{RUN_ALL} results/catalog"))
            continue
        properties = dict(item.get("properties") or {})
        products[item_id] = Product(
            id=item_id,
            path=assets["data"],
            media_type=data_media,
            title=str(properties.get("title") or data_title or item_id),
            properties=properties,
            assets=assets,
        )
    study = catalog.get("fowt:study") if isinstance(catalog.get("fowt:study"), dict) else {}
    return Catalog(root=root, path=path, products=products, study=study, problems=tuple(problems), mtime_ns=mtime_ns)


# ----------------------------------------------------------------------------------------------
# 2. Data: the products, read lazily and shared by the sessions
# ----------------------------------------------------------------------------------------------


def _percentile_index(levels: np.ndarray, p: float) -> int | None:
    hit = np.flatnonzero(np.isclose(levels, p, rtol=0.0, atol=1e-9))
    return int(hit[0]) if hit.size else None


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
        self._hp_lock = threading.Lock()
        self._cache: collections.OrderedDict[int, dict[str, np.ndarray]] = collections.OrderedDict()
        self._open_ensemble()

    # -- the ensemble ---------------------------------------------------------------------------

    def _open_ensemble(self) -> None:
        from fowt import store
        from fowt.errors import FowtInputError

        if not self.catalog.has("ensemble"):
            raise DashboardError(product_problem("ensemble").markdown())
        path = self.catalog.product("ensemble").path
        try:
            ds = store.open_store(path)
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
            raise DashboardError(f"Trial {trial!r} is not in the ensemble; choose a trial number from {lo} to {hi}.")
        return self._trial_index[int(trial)]

    def label(self, name: str) -> str:
        """``"surge [m]"``: the short name and the CF unit."""
        units = self.attrs.get(name, {}).get("units")
        short = SHORT_NAMES.get(name, name.replace("_", " "))
        return short if units in (None, "", "1") else f"{short} [{units}]"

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
            cached = self._cache.get(index)
            if cached is not None:
                self._cache.move_to_end(index)
            else:
                cached = {}
                self._cache[index] = cached
                while len(self._cache) > TRAJECTORY_CACHE:
                    self._cache.popitem(last=False)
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
        from fowt import store
        from fowt.errors import FowtInputError

        if not self.catalog.has("bands"):
            return None, product_problem("bands")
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
            rows = {p: _percentile_index(levels, p) for p in wanted}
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
        self.bands_n_trials = int(ds.attrs.get("n_trials", 0) or 0)
        problem = None
        if self.bands_n_trials and self.bands_n_trials != self.n_trials:
            problem = product_problem(
                "bands", f"computed from {self.bands_n_trials} trials but the ensemble has {self.n_trials} (stale)"
            )
        return out, problem

    # -- distributions --------------------------------------------------------------------------

    def distributions(self) -> Any:
        """The distributions product (in memory), or None (see :meth:`distributions_problem`)."""
        from fowt import store
        from fowt.errors import FowtInputError

        with self._lock:
            if not self._dist_loaded:
                self._dist_loaded = True
                if not self.catalog.has("distributions"):
                    self._dist_problem = product_problem("distributions")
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

    def heave_pitch(self, bins: int = HEAVE_PITCH_BINS, stride: int = STATE_SAMPLE_STRIDE) -> Any:
        """The paper's heave–pitch binned scatter (:func:`fowt.analysis.heave_pitch.binned_scatter` layout).

        The catalog's ``heave_pitch`` product when it lists one; otherwise computed from the
        ensemble (``bins`` equal heave bins, every ``stride``-th sample), one chunk of trials at a
        time, once per folder.
        """
        from fowt import store
        from fowt.errors import FowtInputError

        with self._hp_lock:  # not self._lock: trials stay readable while this runs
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
            from fowt.analysis.heave_pitch import binned_scatter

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
            return None, product_problem("events")
        path = self.catalog.product("events").path
        try:
            table = read_events_table(path)
        except (OSError, ValueError, ImportError, DashboardError) as exc:
            return None, product_problem("events", f"listed but unreadable ({exc})")
        table = normalize_events(table, self)
        return table, None

    def _event_store(self, product_id: str) -> tuple[Any, Problem | None]:
        from fowt import store
        from fowt.errors import FowtInputError

        with self._lock:
            cache = self.__dict__.setdefault("_stores", {})
            if product_id in cache:
                return cache[product_id]
            if not self.catalog.has(product_id):
                cache[product_id] = (None, product_problem(product_id))
            else:
                try:
                    cache[product_id] = (store.open_store(self.catalog.product(product_id).path), None)
                except (FowtInputError, OSError, ValueError, KeyError) as exc:
                    cache[product_id] = (None, product_problem(product_id, f"listed but unreadable ({exc})"))
            return cache[product_id]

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

    def product_problem_for(self, product_id: str) -> Problem | None:
        return None if self.catalog.has(product_id) else product_problem(product_id)


def ordered_channels(names: Sequence[str]) -> list[str]:
    """``names`` in the paper's panel order, unknown names after them alphabetically."""
    rank = {name: i for i, name in enumerate(CHANNEL_ORDER)}
    return sorted(dict.fromkeys(names), key=lambda n: (rank.get(n, len(rank)), n))


def band_key(p: float) -> str:
    """The column name of percentile ``p`` in a band source (``12.5`` -> ``"p12_5"``)."""
    return "p" + f"{p:g}".replace(".", "_")


# -- events table ---------------------------------------------------------------------------------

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
    import pandas as pd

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
      :data:`EVENT_WINDOW_S` / 2), clipped to the run.

    Rows whose ``trial`` is not in the ensemble are dropped and the index is reset: rows are
    addressed by position only.
    """
    import pandas as pd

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
    """Positions along ``dim`` of ``ds`` whose coordinates (trial, category, rank) match ``keys``."""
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


# ----------------------------------------------------------------------------------------------
# 3. State and views (Panel + Bokeh)
# ----------------------------------------------------------------------------------------------

import panel as pn  # (here: the data layer above does not need Panel)
import param

PANEL_HEIGHT = 135
EVENT_PANEL_HEIGHT = 115
TOOLS = "xpan,xbox_zoom,xwheel_zoom,reset,save"


class DashboardState(param.Parameterized):
    """What the page shows: a trial, its channels, a time window, the selected event."""

    trial = param.Integer(default=0, doc="trial number shown in the trajectory browser")
    channels = param.List(default=list(DEFAULT_CHANNELS), item_type=str, doc="channels shown, in order")
    window = param.Range(default=(0.0, 1500.0), doc="time window shown (s)")
    event = param.Integer(default=None, allow_None=True, doc="row of the events table shown, if any")
    message = param.String(default="", doc="a note for the user (bad input, missing product)")

    def __init__(self, results: Results, **params: Any):
        self.results = results
        params.setdefault("trial", int(results.trials[0]))
        params.setdefault("channels", [c for c in DEFAULT_CHANNELS if c in results.channels] or list(results.channels[:1]))
        params.setdefault("window", (float(results.time[0]), float(results.time[-1])))
        super().__init__(**params)

    @property
    def full_window(self) -> tuple[float, float]:
        return float(self.results.time[0]), float(self.results.time[-1])

    def set_trial(self, trial: Any) -> bool:
        """Show trial number ``trial``; a number not in the ensemble leaves the state as it was."""
        try:
            self.results.trial_index(trial)
        except DashboardError as exc:
            self.message = str(exc)
            return False
        self.message = ""
        self.trial = int(trial)
        return True

    def step_trial(self, step: int) -> None:
        index = self.results.trial_index(self.trial) + int(step)
        index = min(max(index, 0), self.results.n_trials - 1)
        self.set_trial(int(self.results.trials[index]))

    def set_channels(self, channels: Sequence[str]) -> None:
        """Show ``channels`` (unknown names are dropped; kept in the paper's order)."""
        chosen = [c for c in ordered_channels(list(channels)) if c in self.results.channels]
        if not chosen:
            self.message = "Choose at least one channel."
            return
        self.message = ""
        self.channels = chosen

    def set_window(self, start: Any, stop: Any) -> None:
        """Show times ``start``..``stop`` (clipped to the run; an empty window is refused)."""
        t0, t1 = self.full_window
        try:
            lo, hi = sorted((float(start), float(stop)))
        except (TypeError, ValueError):
            self.message = "The time window must be two numbers (seconds)."
            return
        if not (math.isfinite(lo) and math.isfinite(hi)):
            self.message = "The time window must be finite."
            return
        lo, hi = max(lo, t0), min(hi, t1)
        if hi <= lo:
            self.message = f"The time window must overlap the run ({t0:g}–{t1:g} s)."
            return
        self.message = ""
        self.window = (lo, hi)

    def reset_window(self) -> None:
        self.window = self.full_window

    def select_event(self, row: int | None) -> None:
        """Show event ``row`` of the events table: its trial and its window."""
        table = self.results.events()
        if row is None or table is None:
            self.event = None
            return
        if not 0 <= int(row) < len(table):
            self.message = f"There is no event row {row}."
            return
        record = table.iloc[int(row)]
        with param.parameterized.batch_call_watchers(self):
            self.event = int(row)
            self.set_trial(int(record["trial"]))
            self.set_window(record["window_start_s"], record["window_stop_s"])


# -- Bokeh builders --------------------------------------------------------------------------------


def _figure(x_range: Any, height: int, title: str, *, name: str | None = None) -> Any:
    from bokeh.plotting import figure

    fig = figure(
        height=height,
        sizing_mode="stretch_width",
        x_range=x_range,
        tools=TOOLS,
        toolbar_location=None,
        title=title,
        name=name,
        min_border_left=60,
        min_border_right=10,
        min_border_top=4,
        min_border_bottom=4,
        output_backend="canvas",
    )
    fig.title.text_font_size = "9pt"
    fig.title.text_font_style = "normal"
    fig.yaxis.major_label_text_font_size = "7.5pt"
    fig.xaxis.major_label_text_font_size = "7.5pt"
    fig.grid.grid_line_alpha = 0.35
    return fig


def band_source_data(time: np.ndarray, bands: Mapping[str, np.ndarray] | None, window: tuple[float, float] | None = None) -> dict[str, np.ndarray]:
    """The data of a channel's band source: ``time`` and every band array (float32)."""
    sl = _window_slice(time, window)
    data = {"time": np.asarray(time[sl], dtype=np.float32)}
    for key, values in (bands or {}).items():
        data[key] = np.asarray(values[sl], dtype=np.float32)
    return data


def _window_slice(time: np.ndarray, window: tuple[float, float] | None, margin: float = 0.0) -> slice:
    if window is None:
        return slice(None)
    lo = int(np.searchsorted(time, window[0] - margin, side="left"))
    hi = int(np.searchsorted(time, window[1] + margin, side="right"))
    return slice(max(0, lo - 1), min(time.size, hi + 1))


def channel_figure(
    results: Results,
    name: str,
    x_range: Any,
    *,
    prefix: str = "",
    height: int = PANEL_HEIGHT,
    window: tuple[float, float] | None = None,
) -> tuple[Any, Any]:
    """One channel's panel: bands, median, envelope (static) and a trajectory line.

    Everything is in one source named ``{prefix}trajectory-{name}`` (columns ``time``, the band
    columns of :func:`band_source_data` and ``value``, the trial; its ``tags`` hold the trial
    number shown, -1 before any): switching trial replaces the ``value`` column only. Glyphs
    are added without selection/hover variants, which keeps the page small. Returns
    ``(figure, source)``.
    """
    from bokeh.models import ColumnDataSource, Line, VArea

    bands = (results.bands() or {}).get(name)
    fig = _figure(x_range, height, results.label(name), name=f"{prefix}figure-{name}")
    data = band_source_data(results.time, bands, window)
    data["value"] = np.full(data["time"].size, np.nan, dtype=np.float32)
    source = ColumnDataSource(data, name=f"{prefix}trajectory-{name}", tags=[-1])
    for (lo, hi), color, alpha in ((OUTER_BAND, COLORS["band_outer"], 0.6), (INNER_BAND, COLORS["band_inner"], 0.55)):
        if band_key(lo) in data and band_key(hi) in data:
            fig.add_glyph(source, VArea(x="time", y1=band_key(lo), y2=band_key(hi), fill_color=color, fill_alpha=alpha))
    if band_key(MEDIAN) in data:
        fig.add_glyph(source, Line(x="time", y=band_key(MEDIAN), line_color=COLORS["median"], line_width=1.0))
    for env in ("min", "max"):
        if env in data:
            fig.add_glyph(source, Line(x="time", y=env, line_color=COLORS["envelope"], line_width=0.6))
    fig.add_glyph(source, Line(x="time", y="value", line_color=COLORS["trajectory"], line_width=0.9))
    return fig, source


def legend_html(results: Results, trial_label: str = "trial") -> str:
    """The bands' legend as one line of HTML (drawn once above the stack, not in every panel)."""
    bands = results.bands() or {}
    present = set().union(*(set(v) for v in bands.values())) if bands else set()

    def swatch(color: str, label: str, line: bool = False) -> str:
        shape = "height:2px;margin-bottom:3px" if line else "height:10px"
        return (
            f'<span style="display:inline-block;width:18px;{shape};background:{color};vertical-align:middle"></span>'
            f'<span style="margin:0 14px 0 4px">{label}</span>'
        )

    items = []
    if {band_key(p) for p in OUTER_BAND} <= present:
        items.append(swatch(COLORS["band_outer"], "12.5–87.5 %"))
    if {band_key(p) for p in INNER_BAND} <= present:
        items.append(swatch(COLORS["band_inner"], "37.5–62.5 %"))
    if band_key(MEDIAN) in present:
        items.append(swatch(COLORS["median"], "median", line=True))
    if {"min", "max"} & present:
        items.append(swatch(COLORS["envelope"], "min / max over trials", line=True))
    items.append(swatch(COLORS["trajectory"], trial_label, line=True))
    return '<div style="font-size:12px">' + "".join(items) + "</div>"


def stack(figures: Sequence[Any], time_label: str = "time [s]") -> Any:
    """Figures in one column with one toolbar; only the last shows the time axis labels."""
    from bokeh.layouts import gridplot

    for i, fig in enumerate(figures):
        last = i == len(figures) - 1
        fig.xaxis.major_label_text_font_size = "7.5pt" if last else "0pt"
        fig.xaxis.axis_label = time_label if last else None
        fig.min_border_bottom = 30 if last else 4
    return gridplot(
        [[f] for f in figures], merge_tools=True, toolbar_location="right", sizing_mode="stretch_width"
    )


def _time_label(results: Results) -> str:
    units = results.time_attrs.get("units", "s")
    return f"time [{units}]"


class TrajectoryView:
    """The trajectory browser: one panel per chosen channel on a shared, zoomable time axis."""

    def __init__(self, results: Results, state: DashboardState):
        from bokeh.models import Range1d

        self.results = results
        self.state = state
        t0, t1 = state.full_window
        self.x_range = Range1d(*state.window, bounds=(t0, t1), name="time-range")
        self.figures: dict[str, Any] = {}
        self.sources: dict[str, Any] = {}
        self.shown_trial: int | None = None
        self.last_switch_s: float = float("nan")
        self.pane = pn.pane.Bokeh(self._layout(), sizing_mode="stretch_width")
        self.draw_trial()
        state.param.watch(lambda e: self.draw_trial(), "trial")
        state.param.watch(lambda e: self._relayout(), "channels")
        state.param.watch(lambda e: self._set_window(), "window")

    def _figure_for(self, name: str) -> Any:
        if name not in self.figures:
            fig, source = channel_figure(self.results, name, self.x_range)
            self.figures[name], self.sources[name] = fig, source
        return self.figures[name]

    def _layout(self) -> Any:
        return stack([self._figure_for(name) for name in self.state.channels], _time_label(self.results))

    def _relayout(self) -> None:
        self.pane.object = self._layout()
        self.draw_trial(force=True)

    def _set_window(self) -> None:
        lo, hi = self.state.window
        self.x_range.update(start=lo, end=hi)

    def draw_trial(self, force: bool = False) -> None:
        """Put the state's trial into the trajectory sources of the shown channels."""
        started = time.perf_counter()
        trial = self.state.trial
        names = [n for n in self.state.channels if n in self.sources]
        data = self.results.trajectory(trial, names)
        with pn.io.hold():
            for name in names:
                source = self.sources[name]
                if force or source.tags != [trial]:
                    source.data["value"] = data[name]
                    source.tags = [trial]
        self.shown_trial = trial
        self.last_switch_s = time.perf_counter() - started


FAMILY_COLORS: dict[str, str] = {
    "original": "#2ca02c",
    "same_wind_new_waves": "#1f77b4",
    "same_wind_still_water": "#17becf",
    "same_waves_new_wind": "#ff7f0e",
    "same_waves_constant_wind": "#bcbd22",
}
RERUN_CHANNELS: tuple[str, ...] = ("pitch_rate", "pitch", "surge", "heave", "wind_speed", "wave_elevation")


class EventsView:
    """The flagged events: a filterable table; a row shows its window, spectra and re-runs.

    The tab is filled on its first visit (:meth:`build`); from then on every pane of the detail
    is only updated (``object``, ``visible``), never replaced. (The tabs are not ``dynamic``: a
    pane updated while its tab is detached from the page gets Panel's CDN stylesheets, which a
    machine without internet cannot load.)
    """

    def __init__(self, results: Results, state: DashboardState):
        self.results = results
        self.state = state
        self.table = results.events()
        self.widget = None
        self.filter = None
        self.built = False
        self.panel = pn.Column(sizing_mode="stretch_width", name="events")

    def build(self) -> None:
        """Fill the tab (on its first visit: the first render of the page does not wait for it)."""
        if self.built:
            return
        self.built = True
        if self.table is None:
            problem = self.results.events_problem()
            self.panel.objects = [
                pn.pane.Alert(
                    "### Events: not computed yet\n\n" + (problem.markdown() if problem else ""),
                    alert_type="warning",
                    name="events-missing",
                    sizing_mode="stretch_width",
                )
            ]
            return
        categories = sorted(self.table["category"].unique().tolist())
        self.filter = pn.widgets.MultiChoice(label="Categories", options=categories, value=categories, width=400)
        shown = self.table.copy()
        for column in shown.columns:
            kind = shown[column].dtype.kind
            if kind == "f":
                shown[column] = shown[column].round(4)
            elif kind in "iu" and len(shown) and shown[column].abs().max() > 2**53:
                shown[column] = shown[column].astype(str)  # seeds: JavaScript numbers would round them
        self.widget = pn.widgets.Tabulator(
            shown,
            disabled=True,
            selectable=1,
            show_index=False,
            pagination="remote",
            page_size=12,
            layout="fit_data_table",
            hidden_columns=list(EVENT_ADDED_COLUMNS),
            sizing_mode="stretch_width",
        )
        self.widget.add_filter(self.filter, "category")
        self.widget.param.watch(self._on_selection, "selection")
        self.summary = pn.pane.Markdown(
            "Select an event in the table to see its window, its spectra and its re-runs.",
            sizing_mode="stretch_width",
            name="event-summary",
        )
        self.legend = pn.pane.HTML("", sizing_mode="stretch_width", visible=False)
        self.window_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.spectra_title = pn.pane.Markdown("### Spectra: calm vs anomalous window", visible=False)
        self.spectra_note = pn.pane.Markdown("", visible=False, name="spectra-note")
        self.spectra_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.reruns_title = pn.pane.Markdown("### Controlled re-runs over the original", visible=False)
        self.verdict = pn.pane.Markdown("", visible=False, name="event-verdict", sizing_mode="stretch_width")
        self.reruns_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.detail = pn.Column(
            self.summary, self.legend, self.window_pane,
            self.spectra_title, self.spectra_note, self.spectra_pane,
            self.reruns_title, self.verdict, self.reruns_pane,
            sizing_mode="stretch_width", name="event-detail",
        )
        self.panel.objects = [
            pn.Row(self.filter, pn.pane.Markdown(f"{len(self.table)} events; select a row.", name="events-count")),
            self.widget,
            self.detail,
        ]

    def _on_selection(self, event: Any) -> None:
        rows = event.new or []
        if rows:
            self.show(int(rows[-1]))

    def show(self, row: int) -> None:
        """Navigate to event ``row``: the state's trial and window, and the detail below the table."""
        self.state.select_event(row)
        if self.state.event != row:
            return
        record = self.table.iloc[row].to_dict()
        trial = int(record["trial"])
        window = (float(record["window_start_s"]), float(record["window_stop_s"]))
        region = (float(record["event_start_s"]), float(record["event_end_s"]))
        fields = ", ".join(
            f"{k} {_fmt(v)}" for k, v in record.items() if k not in EVENT_ADDED_COLUMNS and k not in ("trial", "category")
        )
        with pn.io.hold():
            self.summary.object = (
                f"### Trial {trial}: {record['category']} ({region[0]:g}–{region[1]:g} s)\n\n"
                f"Shown {window[0]:g}–{window[1]:g} s (the flagged region shaded). {fields}"
            )
            self.legend.object = legend_html(self.results, f"trial {trial}")
            self.legend.visible = True
            self.window_pane.visible = True  # (before object: a Bokeh pane keeps visible=False once it has one)
            self.window_pane.object = event_window_figure(self.results, trial, window, region=region)
            self._show_spectra(record)
            self._show_reruns(record, window, region)

    def _show_spectra(self, record: Mapping[str, Any]) -> None:
        spectra, why = self.results.event_spectra(record)
        self.spectra_title.visible = True
        self.spectra_note.object = why or ""
        self.spectra_note.visible = spectra is None
        self.spectra_pane.visible = spectra is not None
        if spectra is not None:
            try:
                self.spectra_pane.object = spectra_figure(spectra)
            except (KeyError, ValueError) as exc:
                self.spectra_pane.visible = False
                self.spectra_note.object = f"The spectra store has an unexpected layout ({exc})."
                self.spectra_note.visible = True

    def _show_reruns(self, record: Mapping[str, Any], window: tuple[float, float], region: tuple[float, float]) -> None:
        reruns, why = self.results.event_reruns(record)
        self.reruns_title.visible = True
        text = verdict_markdown(record, reruns)
        self.verdict.object = text + ("\n\n" + why if why else "")
        self.verdict.visible = True
        self.reruns_pane.visible = reruns is not None
        if reruns is not None:
            try:
                self.reruns_pane.object = reruns_figure(self.results, reruns, int(record["trial"]), window, region)
            except (KeyError, ValueError) as exc:
                self.reruns_pane.visible = False
                self.verdict.object = text + f"\n\nThe re-runs store has an unexpected layout ({exc})."


def _fmt(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{value:.4g}"
    return str(value)


def _present(value: Any) -> bool:
    if value is None or (isinstance(value, str) and not value):
        return False
    return not (isinstance(value, (float, np.floating)) and math.isnan(value))


def verdict_markdown(record: Mapping[str, Any], reruns: Any = None) -> str:
    """The verdict of an event (wind-driven / wave-driven / mixed) and its reason, as Markdown.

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
            if name in reruns.attrs:
                label, reason = str(reruns.attrs[name]), reruns.attrs.get("reason")
                break
            if name in reruns.coords:
                label = str(np.asarray(reruns[name].values).ravel()[0])
                if "reason" in reruns.coords:
                    reason = str(np.asarray(reruns["reason"].values).ravel()[0])
                break
    if label is None:
        return "**Verdict:** not available."
    text = f"**Verdict: {label}**" + (f": {reason}" if _present(reason) else "")
    fractions = [
        f"{name.replace('_', ' ')} {float(record[name]):.2f}"
        for name in ("same_wind_keep_fraction", "same_waves_keep_fraction")
        if _present(record.get(name))
    ]
    return text + (f" ({', '.join(fractions)})" if fractions else "")


def _region_box(region: tuple[float, float] | None) -> Any:
    from bokeh.models import BoxAnnotation

    if region is None or not region[1] > region[0]:
        return None
    return BoxAnnotation(left=region[0], right=region[1], fill_color="#fdae6b", fill_alpha=0.18, line_alpha=0)


def spectra_figure(spectra: Any) -> Any:
    """Wind and wave amplitude spectra of the anomalous (red) and calm (blue) windows, side by side."""
    from bokeh.layouts import gridplot
    from bokeh.models import ColumnDataSource, Legend, LegendItem, Line, Range1d

    band = spectra.attrs.get("band_hz", (0.001, 0.2))
    try:
        band = (float(band[0]), float(band[1]))
    except (TypeError, ValueError, IndexError):
        band = (0.001, 0.2)
    freq = np.asarray(spectra["frequency"].values, dtype=float)
    windows = [str(w) for w in np.asarray(spectra["window"].values)]
    figures = []
    for name, title in (("wind_amplitude", "wind"), ("wave_amplitude", "wave elevation")):
        if name not in spectra:
            continue
        fig = _figure(Range1d(*band), 240, f"{title}: normalised |FFT|", name=f"spectrum-{name}")
        fig.xaxis.axis_label = "frequency [Hz]"
        fig.min_border_bottom = 30
        values = {w: np.asarray(spectra[name].sel(window=w).values, dtype=float) for w in windows}
        # stores that stack events on a common (outer-joined) frequency grid hold NaN off each
        # event's own grid: keep the frequencies where this event has values
        keep = np.isfinite(freq) & np.any([np.isfinite(v) for v in values.values()], axis=0)
        data = {"f": freq[keep], **{w: v[keep] for w, v in values.items()}}
        source = ColumnDataSource(data, name=f"spectrum-{name}-source")
        items = []
        for w in windows:
            color = COLORS["trajectory"] if w == "anomalous" else COLORS["minimum"]
            label = w
            if "window_start_s" in spectra and "window_end_s" in spectra:
                label += f" ({float(spectra['window_start_s'].sel(window=w)):g}–{float(spectra['window_end_s'].sel(window=w)):g} s)"
            renderer = fig.add_glyph(source, Line(x="f", y=w, line_color=color, line_width=1.2))
            items.append(LegendItem(label=label, renderers=[renderer]))
        fig.add_layout(Legend(items=items, location="top_right", label_text_font_size="7.5pt", background_fill_alpha=0.7))
        figures.append(fig)
    if not figures:
        raise KeyError("no wind_amplitude or wave_amplitude variable")
    return gridplot([figures], merge_tools=True, toolbar_location="right", sizing_mode="stretch_width")


def reruns_figure(
    results: Results, reruns: Any, trial: int, window: tuple[float, float], region: tuple[float, float] | None
) -> Any:
    """The event's re-runs (coloured by family) over the stored trajectory (red), stacked by channel."""
    from bokeh.models import ColumnDataSource, Legend, LegendItem, Line, Range1d

    variable = str(reruns.attrs.get("variable", "pitch_rate"))
    names = [variable] + [c for c in RERUN_CHANNELS if c != variable]
    names = [n for n in names if n in reruns.data_vars and "time" in reruns[n].dims and n in results.channels]
    if not names:
        raise KeyError("no output variable over (run, time)")
    time_r = np.asarray(reruns["time"].values, dtype=float)
    sl_r = _window_slice(time_r, window)
    sl_e = _window_slice(results.time, window)
    stored = results.trajectory(trial, names)
    families = [str(f) for f in np.asarray(reruns["family"].values).ravel()]
    if "realization" in reruns.coords:
        realizations = np.asarray(reruns["realization"].values).ravel()
    else:
        realizations = np.zeros(len(families), dtype=int)
    x_range = Range1d(*window, bounds=window)
    figures = []
    for i, name in enumerate(names):
        fig = _figure(x_range, EVENT_PANEL_HEIGHT + (30 if i == 0 else 0), results.label(name), name=f"rerun-figure-{name}")
        box = _region_box(region)
        if box is not None:
            fig.add_layout(box)
        values = reruns[name].transpose("run", "time").values
        items: dict[str, list[Any]] = {}
        for k, family in enumerate(families):
            source = ColumnDataSource(
                {"time": time_r[sl_r].astype(np.float32), "value": np.asarray(values[k, sl_r], dtype=np.float32)},
                name=f"rerun-{name}-{family}-{int(realizations[k])}",
            )
            color = FAMILY_COLORS.get(family, "#9467bd")
            r = fig.add_glyph(source, Line(x="time", y="value", line_color=color, line_width=0.8, line_alpha=0.8))
            items.setdefault(family.replace("_", " "), []).append(r)
        source = ColumnDataSource(
            {"time": results.time[sl_e].astype(np.float32), "value": stored[name][sl_e]}, name=f"rerun-stored-{name}"
        )
        r = fig.add_glyph(source, Line(x="time", y="value", line_color=COLORS["trajectory"], line_width=1.6))
        items["stored trajectory"] = [r]
        if i == 0:
            legend = Legend(
                items=[LegendItem(label=k, renderers=v) for k, v in items.items()],
                orientation="horizontal", label_text_font_size="7.5pt", border_line_alpha=0, padding=2, margin=0,
            )
            fig.add_layout(legend, "above")
        figures.append(fig)
    return stack(figures, _time_label(results))


def event_window_figure(
    results: Results,
    trial: int,
    window: tuple[float, float],
    channels: Sequence[str] = PAPER_CHANNELS,
    *,
    region: tuple[float, float] | None = None,
) -> Any:
    """The paper's event figure: the nine channels of ``trial`` over ``window`` against the bands,
    with the flagged ``region`` shaded. Sources are named ``event-trajectory-{channel}``."""
    from bokeh.models import Range1d

    names = [c for c in channels if c in results.channels]
    x_range = Range1d(*window, bounds=window)
    data = results.trajectory(trial, names)
    sl = _window_slice(results.time, window)
    figures = []
    for name in names:
        fig, source = channel_figure(results, name, x_range, prefix="event-", height=EVENT_PANEL_HEIGHT, window=window)
        box = _region_box(region)
        if box is not None:
            fig.add_layout(box)
        source.data["value"] = data[name][sl]
        source.tags = [trial]
        figures.append(fig)
    return stack(figures, _time_label(results))


class DistributionsView:
    """Pooled-state vs per-trial-extreme PDFs per variable, and the heave–pitch binned scatter.

    Built on the first visit of its tab. The heave–pitch statistics need a pass over the
    ensemble (about 1–2 s for 10 000 trials) unless the catalog lists them: in a served page
    that pass runs in a worker thread and the figure appears when it is done, so the page (and
    every other session) stays responsive.
    """

    def __init__(self, results: Results):
        self.results = results
        self.pdf_note = pn.pane.Alert("", alert_type="warning", visible=False, name="distributions-missing", sizing_mode="stretch_width")
        self.pdf_caption = pn.pane.Markdown("", visible=False, sizing_mode="stretch_width")
        self.pdf_pane = pn.pane.Bokeh(None, visible=False, sizing_mode="stretch_width")
        self.hp_caption = pn.pane.Markdown("", visible=False, sizing_mode="stretch_width", name="heave-pitch-caption")
        self.hp_note = pn.pane.Alert("", alert_type="warning", visible=False, sizing_mode="stretch_width")
        self.hp_pane = pn.pane.Bokeh(None, visible=False, sizing_mode="stretch_width")
        self.panel = pn.Column(
            self.pdf_note, self.pdf_caption, self.pdf_pane, self.hp_caption, self.hp_note, self.hp_pane,
            sizing_mode="stretch_width", name="distributions",
        )
        self.built = False
        self.worker: threading.Thread | None = None

    def build(self) -> None:
        if self.built:
            return
        self.built = True
        dist = self.results.distributions()
        if dist is None:
            problem = self.results.distributions_problem()
            self.pdf_note.object = "### Distributions: not computed yet\n\n" + (problem.markdown() if problem else "")
            self.pdf_note.visible = True
        else:
            self.pdf_caption.visible = self.pdf_pane.visible = True
            self.pdf_caption.object = distribution_caption(dist)
            self.pdf_pane.object = distribution_grid(self.results, dist)
        self.hp_caption.object = (
            f"### Heave–pitch binned scatter\n\nComputing from the {self.results.n_trials} trials of the ensemble "
            "(once per results folder)…"
        )
        self.hp_caption.visible = True
        doc = pn.state.curdoc
        if doc is None or doc.session_context is None or self.results._heave_pitch is not None:
            self._show_heave_pitch(self._heave_pitch())
            return

        def work() -> None:
            outcome = self._heave_pitch()

            def deliver() -> None:
                from panel.io.state import set_curdoc

                with set_curdoc(doc):
                    self._show_heave_pitch(outcome)

            doc.add_next_tick_callback(deliver)

        self.worker = threading.Thread(target=work, name="fowt-heave-pitch", daemon=True)
        self.worker.start()

    def _heave_pitch(self) -> Any:
        try:
            return self.results.heave_pitch()
        except DashboardError as exc:
            return exc
        except Exception as exc:  # shown in words, logged with its traceback
            log.exception("dashboard: heave-pitch statistics failed")
            return DashboardError(f"The heave–pitch statistics failed: {type(exc).__name__}: {exc}")

    def _show_heave_pitch(self, outcome: Any) -> None:
        if isinstance(outcome, Exception):
            self.hp_caption.object = "### Heave–pitch binned scatter"
            self.hp_note.object = str(outcome)
            self.hp_note.visible = True
            return
        self.hp_caption.object = f"### Heave–pitch binned scatter\n\n{heave_pitch_caption(outcome)}"
        self.hp_pane.visible = True
        self.hp_pane.object = heave_pitch_figure(self.results, outcome)


def distribution_caption(dist: Any) -> str:
    n = dist.attrs.get("n_trials")
    spacing = dist.attrs.get("state_sample_spacing_s")
    bits = [f"{n} trials" if n else "", f"states every {spacing:g} s" if spacing else ""]
    detail = ", ".join(b for b in bits if b)
    return (
        "### PDFs of the states and of the per-trial extremes\n\n"
        "Grey: all states pooled; red: each trial's maximum; blue: each trial's minimum. "
        "Steps: histogram; lines: Gaussian KDE." + (f" ({detail})" if detail else "")
    )


KINDS: tuple[str, ...] = ("state", "max", "min")  # fowt.analysis.distributions.KINDS (not imported: matplotlib)
KIND_STYLE: dict[str, tuple[str, str]] = {
    "state": (COLORS["state"], "all states"),
    "max": (COLORS["maximum"], "per-trial maxima"),
    "min": (COLORS["minimum"], "per-trial minima"),
}


def distribution_grid(results: Results, dist: Any, ncols: int = 3) -> Any:
    """One panel per variable: histogram (bars) and KDE (line) of the states, maxima and minima."""
    from bokeh.layouts import column, row
    from bokeh.models import ColumnDataSource
    from bokeh.plotting import figure

    suffix = "_hist_density"
    names = ordered_channels([str(n)[: -len(suffix)] for n in dist.data_vars if str(n).endswith(suffix)])
    figures = []
    for i, name in enumerate(names):
        units = dist[f"{name}_hist_edges"].attrs.get("units")
        title = SHORT_NAMES.get(name, name.replace("_", " ")) + (f" [{units}]" if units not in (None, "", "1") else "")
        fig = figure(
            height=220, sizing_mode="stretch_width", tools="xpan,xbox_zoom,xwheel_zoom,reset,save", title=title,
            name=f"pdf-{name}", toolbar_location="right", min_border_left=50,
        )
        fig.toolbar.autohide = True
        fig.title.text_font_size = "9pt"
        fig.yaxis.axis_label = "PDF"
        fig.axis.major_label_text_font_size = "7.5pt"
        for kind in KINDS:
            if kind not in [str(k) for k in dist["kind"].values]:
                continue
            color, label = KIND_STYLE[kind]
            density = np.asarray(dist[f"{name}_hist_density"].sel(kind=kind).values, dtype=float)
            edges = np.asarray(dist[f"{name}_hist_edges"].sel(kind=kind).values, dtype=float)
            if np.all(np.isfinite(edges)) and np.all(np.isfinite(density)):
                fig.quad(
                    left=edges[:-1], right=edges[1:], bottom=0, top=density,
                    fill_color=color, fill_alpha=0.25, line_color=color, line_alpha=0.5, line_width=0.5,
                )
            x = np.asarray(dist[f"{name}_kde_x"].sel(kind=kind).values, dtype=float)
            y = np.asarray(dist[f"{name}_kde_density"].sel(kind=kind).values, dtype=float)
            if np.any(np.isfinite(y)):
                kw = {"legend_label": label} if i == 0 else {}
                fig.line(x="x", y="y", source=ColumnDataSource({"x": x, "y": y}), line_color=color, line_width=1.2, **kw)
        if i == 0 and fig.legend:
            fig.legend.label_text_font_size = "7.5pt"
            fig.legend.background_fill_alpha = 0.6
            fig.legend.padding = 2
        figures.append(fig)
    rows = [row(*figures[k : k + ncols], sizing_mode="stretch_width") for k in range(0, len(figures), ncols)]
    return column(*rows, sizing_mode="stretch_width")


def heave_pitch_caption(stats: Any) -> str:
    r = float(stats.attrs.get("pearson_r", float("nan")))
    r_text = "undefined" if not np.isfinite(r) else f"{r:.3f}"
    return (
        f"{stats.attrs.get('x', 'heave')} in {stats.sizes.get('bin', '?')} equal bins; per bin the mean "
        f"{stats.attrs.get('y', 'pitch')} (dots), its median and its 12.5–87.5 % and 37.5–62.5 % bands, from "
        f"{stats.attrs.get('n_samples', '?')} pooled states (every {stats.attrs.get('stride', '?')}th sample of "
        f"every trial). Pearson's r = {r_text}."
    )


def heave_pitch_figure(results: Results, stats: Any) -> Any:
    """The binned scatter: mean pitch per heave bin, with the per-bin percentile bands."""
    from bokeh.models import ColumnDataSource, HoverTool
    from bokeh.plotting import figure

    x, y = str(stats.attrs.get("x", "heave")), str(stats.attrs.get("y", "pitch"))
    fig = figure(height=380, sizing_mode="stretch_width", tools="pan,box_zoom,wheel_zoom,reset,save", name="heave-pitch")
    fig.xaxis.axis_label = results.label(x)
    fig.yaxis.axis_label = results.label(y)
    data = {
        "x": np.asarray(stats["x_center"].values, dtype=float),
        "mean": np.asarray(stats["y_mean"].values, dtype=float),
        "count": np.asarray(stats["count"].values),
    }
    levels = np.asarray(stats["percentile"].values, dtype=float) if "percentile" in stats.coords else np.empty(0)
    pct = stats["y_percentile"].transpose("percentile", "bin").values if levels.size else None
    for p in (*OUTER_BAND, *INNER_BAND, MEDIAN):
        i = _percentile_index(levels, p)
        if i is not None:
            data[band_key(p)] = np.asarray(pct[i], dtype=float)
    source = ColumnDataSource(data, name="heave-pitch-bins")
    for (lo, hi), color, label in ((OUTER_BAND, COLORS["band_outer"], "12.5–87.5 %"), (INNER_BAND, COLORS["band_inner"], "37.5–62.5 %")):
        if band_key(lo) in data and band_key(hi) in data:
            fig.varea(x="x", y1=band_key(lo), y2=band_key(hi), source=source, fill_color=color, fill_alpha=0.5, legend_label=label)
    if band_key(MEDIAN) in data:
        fig.line(x="x", y=band_key(MEDIAN), source=source, line_color=COLORS["median"], legend_label="median")
    dots = fig.scatter(x="x", y="mean", source=source, size=5, color=COLORS["trajectory"], legend_label="mean per bin")
    fig.add_tools(HoverTool(renderers=[dots], tooltips=[(x, "@x{0.0000}"), (f"mean {y}", "@mean{0.0000}"), ("samples", "@count")]))
    fig.legend.label_text_font_size = "7.5pt"
    fig.legend.orientation = "horizontal"
    fig.legend.location = "top_left"
    return fig


# -- the page -------------------------------------------------------------------------------------


def products_markdown(results: Results) -> str:
    """The catalog's products and their status, as a Markdown table."""
    lines = ["| product | file | status |", "| --- | --- | --- |"]
    for product_id, (what, file, rule) in PRODUCT_INFO.items():
        if results.catalog.has(product_id):
            product = results.catalog.product(product_id)
            rel = os.path.relpath(product.path, results.root)
            status = "listed" if product.path.exists() else f"listed but missing: run `{RUN_ALL} results/catalog`"
            lines.append(f"| {product_id} | `{rel}` | {status} |")
        else:
            lines.append(f"| {product_id} | `{file}` | not computed yet: `{RUN_ALL} results/catalog` (rule `{rule}`) |")
    for product_id, product in results.catalog.products.items():
        if product_id == "heave_pitch":
            lines.append(f"| heave_pitch | `{os.path.relpath(product.path, results.root)}` | listed (Distributions tab) |")
        elif product_id not in PRODUCT_INFO:
            lines.append(f"| {product_id} | `{os.path.relpath(product.path, results.root)}` | listed (not shown) |")
    if not results.catalog.has("heave_pitch"):
        lines.append("| heave_pitch | — | computed from the ensemble when the Distributions tab is first opened |")
    text = "### Products of the catalog\n\n" + "\n".join(lines) + f"\n\nCatalog: `{results.catalog.path}`"
    if results.catalog.problems:
        text += "\n\n**Catalog problems**\n\n" + "\n".join(f"- {p.markdown()}" for p in results.catalog.problems)
    return text


def study_summary(results: Results) -> str:
    study = results.catalog.study
    bits = [f"**{results.n_trials} trials**", f"{results.time[0]:g}–{results.time[-1]:g} s"]
    for key, label in (("preset", "preset"), ("simulation_hash", "simulation")):
        if study.get(key):
            bits.append(f"{label} `{study[key]}`")
    return f"Results `{results.root}`: " + ", ".join(bits)


def error_page(message: str, results: str | os.PathLike | None = None) -> Any:
    """The page shown when the results cannot be opened: what is missing and how to make it."""
    where = f"\n\nResults folder: `{Path(results).expanduser().resolve()}`" if results is not None else ""
    return pn.Column(
        pn.pane.Markdown("# fowt dashboard"),
        pn.pane.Alert(f"### The results cannot be shown\n\n{message}{where}", alert_type="danger", name="error"),
        pn.pane.Markdown(
            "Run the pipeline in the checkout (`snakemake -c2`, or `snakemake -c2 --configfile config/quick.yaml` "
            "for a one-minute demo), then reload this page. Another folder: `panel serve dashboard/app.py --args PATH`."
        ),
        sizing_mode="stretch_width",
        name="error-page",
    )


class Dashboard:
    """The whole page for one session: controls, tabs and the views behind them."""

    def __init__(self, results: Results, *, trial: int | None = None):
        self.results = results
        self.state = DashboardState(results)
        if trial is not None:
            self.state.set_trial(trial)
        self.trajectories = TrajectoryView(results, self.state)
        self.events = EventsView(results, self.state)
        self.distributions = DistributionsView(results)
        self.message = pn.pane.Alert("", alert_type="warning", visible=False, name="message", sizing_mode="stretch_width")
        self.state.param.watch(self._show_message, "message")

        t0, t1 = self.state.full_window
        trials = results.trials
        self.trial_input = pn.widgets.IntInput(label="Trial", value=self.state.trial, start=int(trials.min()), end=int(trials.max()), width=140)
        self.prev_button = pn.widgets.Button(label="◀ previous", width=95)
        self.next_button = pn.widgets.Button(label="next ▶", width=95)
        self.channel_select = pn.widgets.MultiChoice(label="Channels", options=list(results.channels), value=list(self.state.channels), width=270)
        self.window_slider = pn.widgets.EditableRangeSlider(label="Time window [s]", start=t0, end=t1, value=self.state.window, step=float(np.median(np.diff(results.time))) if results.time.size > 1 else 1.0, width=270)
        self.reset_button = pn.widgets.Button(label="Whole run", width=95)
        self.trial_info = pn.pane.Markdown(self._trial_info(), name="trial-info", width=270)
        self.trial_input.param.watch(lambda e: self._from_trial_input(e.new), "value")
        self.prev_button.on_click(lambda e: self.state.step_trial(-1))
        self.next_button.on_click(lambda e: self.state.step_trial(+1))
        self.channel_select.param.watch(lambda e: self.state.set_channels(e.new), "value")
        self.window_slider.param.watch(lambda e: self.state.set_window(*e.new), "value")
        self.reset_button.on_click(lambda e: self.state.reset_window())
        self.state.param.watch(self._sync_widgets, ["trial", "channels", "window"])

        band_problem = results.bands_problem()
        notes = [pn.pane.Alert(band_problem.markdown(), alert_type="warning", name="bands-missing")] if band_problem else []
        controls = pn.Column(
            self.trial_input,
            pn.Row(self.prev_button, self.next_button),
            self.trial_info,
            self.channel_select,
            self.window_slider,
            self.reset_button,
            width=300,
        )
        self.tabs = pn.Tabs(
            ("Trajectories", pn.Row(controls, pn.Column(*notes, pn.pane.HTML(legend_html(results), name="legend"), self.trajectories.pane, sizing_mode="stretch_width"), sizing_mode="stretch_width")),
            ("Events", self.events.panel),
            ("Distributions", self.distributions.panel),
            ("Products", pn.pane.Markdown(products_markdown(results), name="products")),
            dynamic=False,  # a hidden dynamic tab detaches its models; Panel then gives updated panes CDN stylesheets
            sizing_mode="stretch_width",
            name="tabs",
        )
        self.tabs.param.watch(self._on_tab, "active")
        self.layout = pn.Column(
            pn.pane.Markdown(f"# fowt: trajectories against the ensemble\n{study_summary(results)}", name="header"),
            self.message,
            self.tabs,
            sizing_mode="stretch_width",
            name="dashboard",
        )

    # -- wiring ----------------------------------------------------------------------------------

    def _from_trial_input(self, value: Any) -> None:
        if value is None:
            return
        if not self.state.set_trial(value):
            self.trial_input.value = self.state.trial

    def _sync_widgets(self, *events: Any) -> None:
        self.trial_input.value = self.state.trial
        self.channel_select.value = list(self.state.channels)
        if tuple(self.window_slider.value) != tuple(self.state.window):
            self.window_slider.value = tuple(self.state.window)
        self.trial_info.object = self._trial_info()
        if pn.state.location is not None and pn.state.curdoc is not None:
            try:
                pn.state.location.update_query(trial=self.state.trial)
            except Exception:  # the URL is a convenience; never break the page for it
                log.debug("could not update the URL", exc_info=True)

    def _show_message(self, event: Any) -> None:
        self.message.object = event.new
        self.message.visible = bool(event.new)

    def _trial_info(self) -> str:
        seeds = self.results.trial_seeds(self.state.trial)
        text = f"**Trial {self.state.trial}** of {self.results.n_trials}"
        if seeds:
            text += "  \n" + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in seeds.items())
        table = self.results.events()
        if table is not None:
            hits = table[table["trial"] == self.state.trial]
            if len(hits):
                text += "  \nflagged: " + ", ".join(sorted(set(hits["category"].astype(str))))
        return text

    def _on_tab(self, event: Any) -> None:
        if event.new == 1:
            self.events.build()
        if event.new == 2:
            self.distributions.build()

    def servable(self) -> Any:
        return self.layout


def build_app(results: str | os.PathLike | None = None, *, trial: Any = None) -> Any:
    """The dashboard of ``results`` (a folder), or a page saying what is missing. Never raises."""
    pn.extension("tabulator", notifications=False)
    if results is None:
        results = default_results_dir()
    try:
        opened = open_results(results)
        start = None
        if trial is not None and opened.has_trial(trial):
            start = int(trial)
        return Dashboard(opened, trial=start).layout
    except DashboardError as exc:
        return error_page(str(exc), results)
    except Exception as exc:  # never a traceback in the page; the log has it
        log.exception("dashboard: could not open %s", results)
        return error_page(f"Unexpected error while opening the results: {type(exc).__name__}: {exc}", results)


def servable_page(argv: Sequence[str] = ()) -> None:
    """Mark the dashboard of ``argv[0]`` (default ``./results``) servable: the body of a ``panel serve`` script."""
    build_app(default_results_dir(argv), trial=trial_from_query(pn.state.session_args)).servable(title="fowt dashboard")


def trial_from_query(args: Mapping[str, Any]) -> int | None:
    """The ``?trial=N`` of the page's URL as an int (anything else: None)."""
    values = args.get("trial") if args else None
    if not values:
        return None
    raw = values[0] if isinstance(values, (list, tuple)) else values
    if isinstance(raw, bytes):
        raw = raw.decode("utf-8", "replace")
    raw = str(raw).strip()
    if not raw.lstrip("-").isdigit() or len(raw) > 12:
        return None
    return int(raw)


__all__ = [
    "Catalog",
    "Dashboard",
    "DashboardError",
    "DashboardState",
    "Problem",
    "Results",
    "build_app",
    "default_results_dir",
    "normalize_events",
    "open_results",
    "read_catalog",
    "servable_page",
    "trial_from_query",
]
