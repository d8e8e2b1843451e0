"""The products of a results folder: one registry of every file and folder the pipeline writes.

Each :class:`Product` is listed once, with where it lives under ``results/`` (a template: its
``{fields}`` are filled per simulation, block or event), its kind and media type, what it holds,
the Snakemake rule that writes it and how the STAC catalog lists it. The rules take their paths
from here (``workflow/rules/common.smk``: :func:`pattern`), the catalog its items and their assets
(:mod:`fowt.pipeline.catalog`: :func:`items`, :func:`assets_of`), and a reader asks which file
holds a product (:func:`path`, :func:`location`) or which product a file is (:func:`identify`).

Scopes: a ``study`` product is one file or folder per study (``rule all`` asks for each of
them, and the catalog waits for all but itself); an ``input`` product is a content-addressed
copy of a study input; ``block`` and ``event`` products exist once per simulation block or per
flagged event (an event folder is named by its ``event_id``: category, trial and window); a
``comparison`` product exists once per multi-study run, beside the studies' folders
(:mod:`fowt.pipeline.layout`).

Catalog: a product whose ``asset`` is ``"data"`` is an item of the catalog (the item's id is its
name); a product with ``item`` set is one more asset of that item (a folder gives one asset per
file in it, keyed ``<asset>-<file stem>``). The per-event files are listed by the stores that
gather them (their ``fowt_assets`` attribute), not here.
"""

from __future__ import annotations

import os
import re
import string
from dataclasses import dataclass
from typing import Any

from fowt.store import BLOCK_NAME, BLOCKS_DIR, ENSEMBLE_STORE, join_location

ZARR = "zarr"
NETCDF = "netcdf"
CSV = "csv"
JSON = "json"
PNG = "png"
FOLDER = "folder"
FILE = "file"
#: The media type of each kind (a folder's is that of the files in it, given per product).
MEDIA_TYPES: dict[str, str] = {
    ZARR: "application/vnd.zarr; version=3",
    NETCDF: "application/netcdf",
    CSV: "text/csv",
    JSON: "application/json",
    PNG: "image/png",
}

STUDY = "study"
INPUT = "input"
BLOCK = "block"
EVENT = "event"
#: Products of a multi-study run, beside its studies' folders (paths relative to the top ``results/``).
COMPARISON = "comparison"

#: The attribute in which a store lists the per-event files it gathered, for its catalog item
#: (JSON: a list of {key, href, media_type, roles, title}, hrefs relative to ``results/``).
ASSETS_ATTR = "fowt_assets"

DATA = "data"
#: The role of an asset that is the item's own product.
DATA_ROLES: tuple[str, ...] = ("data",)
METADATA_ROLES: tuple[str, ...] = ("metadata",)
FIGURE_ROLES: tuple[str, ...] = ("overview",)


@dataclass(frozen=True)
class Product:
    """One output of the pipeline: where it lives under ``results/``, what it is, who writes it."""

    #: unique id (a catalog item's id for the items)
    name: str
    #: path relative to ``results/``; ``{fields}`` are filled per simulation, block or event
    path: str
    kind: str
    description: str
    #: the Snakemake rule that writes it
    rule: str
    scope: str = STUDY
    #: its media type (a folder's: that of its files); default that of its kind
    media: str | None = None
    #: (folders) the glob of the files in it
    files: str | None = None
    #: the catalog item listing it, and its asset key there (``"data"``: it is the item)
    item: str | None = None
    asset: str = DATA
    roles: tuple[str, ...] = DATA_ROLES
    #: (items) the product drawn as the item's figure, the item it is computed from, and (items
    #: that are not Zarr stores) the JSON product whose top-level keys hold its provenance
    figure: str | None = None
    derived_from: str | None = None
    provenance: str | None = None
    #: the analysis section whose ``enabled`` switch the product needs (None: always made)
    enabled_by: str | None = None

    @property
    def media_type(self) -> str:
        return self.media or MEDIA_TYPES[self.kind]

    @property
    def fields(self) -> tuple[str, ...]:
        """The placeholders of :attr:`path`, in order (e.g. ``("event", "family")``)."""
        return tuple(field for _, field, _, _ in string.Formatter().parse(self.path) if field)

    @property
    def is_item(self) -> bool:
        return self.item == self.name and self.asset == DATA


def _item(name: str, path: str, kind: str, description: str, rule: str, **catalog: Any) -> Product:
    """A product that is an item of the catalog (its own data asset)."""
    return Product(name, path, kind, description, rule, item=name, **catalog)


def _figure(name: str, path: str, description: str, rule: str, **options: Any) -> Product:
    """A figure file shown by items (their ``figure``)."""
    return Product(name, path, PNG, description, rule, **options)


PRODUCTS: tuple[Product, ...] = (
    # -- the simulation ------------------------------------------------------------------------
    _item("seeds", "seeds.csv", CSV, "Per-trial seeds (trial, wind_seed, wave_seed) from one root SeedSequence", "seeds"),
    Product("simulation_spec", f"{BLOCKS_DIR}/{{simulation_hash}}/simulation.json", JSON,
            "Simulation settings (the hashed spec)", "simulation_spec",
            item="ensemble", asset="simulation-spec", roles=METADATA_ROLES),
    Product("rotor_table", "inputs/rotor-{sha256:.16}{suffix}", FILE, "Rotor table (C_p, C_t)", "rotor_table",
            scope=INPUT, media=MEDIA_TYPES[NETCDF], item="ensemble", asset="rotor-table", roles=METADATA_ROLES),
    Product("block", f"{BLOCKS_DIR}/{{simulation_hash}}/{BLOCK_NAME}", ZARR, "Simulation block", "simulate_block",
            scope=BLOCK, item="ensemble", asset="block", roles=("data", "source")),
    _item("ensemble", ENSEMBLE_STORE, ZARR, "Ensemble of stochastic trials, dims (trial, time)", "ensemble",
          derived_from="seeds"),
    Product("ensemble_manifest", "ensemble-{ensemble_key}.json", JSON,
            "What the ensemble holds (simulation, trials, blocks): the input of its analyses", "ensemble",
            item="ensemble", asset="manifest", roles=METADATA_ROLES),
    # -- the analyses of the ensemble and the validation runs ------------------------------------
    _item("bands", "bands.zarr", ZARR, "Percentile bands across the ensemble at every time", "reductions",
          figure="bands_figure", derived_from="ensemble"),
    _figure("bands_figure", "figures/bands.png", "The percentile bands of every channel", "reductions"),
    _item("distributions", "distributions.zarr", ZARR, "Pooled-state and per-trial extreme-value distributions",
          "reductions", figure="distributions_figure", derived_from="ensemble"),
    _figure("distributions_figure", "figures/distributions.png", "The pooled-state and extreme-value PDFs",
            "reductions"),
    _item("steady", "steady.zarr", ZARR, "Steady validation runs (constant wind, still water)", "steady",
          figure="steady_figure"),
    _figure("steady_figure", "figures/steady.png", "The steady states against the wind speed", "steady"),
    _item("kd_sweep", "kd_sweep.zarr", ZARR, "Derivative-gain sweep of the rotor-speed spread", "kd_sweep",
          figure="kd_sweep_figure"),
    _figure("kd_sweep_figure", "figures/kd_sweep.png", "The rotor-speed spread against K_d", "kd_sweep"),
    # -- extremes and heave-pitch ------------------------------------------------------------------
    _item("extremes", "extremes.zarr", ZARR,
          "Per-trial maxima and minima of every variable, and GEV fits of their extremes", "reductions",
          derived_from="ensemble"),
    Product("gev_table", "extremes/gev.csv", CSV, "GEV fits: one row per variable and kind", "reductions",
            item="extremes", asset="gev-table"),
    Product("cooccurrence", "extremes/cooccurrence.csv", CSV,
            "Co-occurrence: every channel at each channel's per-trial extremes", "reductions",
            item="extremes", asset="cooccurrence"),
    Product("gev_figures", "figures/gev", FOLDER, "GEV fit and return levels", "reductions",
            media=MEDIA_TYPES[PNG], files="*.png", item="extremes", asset="figure", roles=FIGURE_ROLES),
    _item("heave_pitch", "heave_pitch.zarr", ZARR, "Pitch binned by heave (mean, percentiles, Pearson r)",
          "reductions", figure="heave_pitch_figure", derived_from="ensemble"),
    _item("pitch_heave", "pitch_heave.zarr", ZARR, "Heave binned by pitch (mean, percentiles, Pearson r)",
          "reductions", figure="heave_pitch_figure", derived_from="ensemble"),
    _item("heave_pitch_pdfs", "heave_pitch_pdfs.zarr", ZARR,
          "PDFs of pitch at extreme heave and of heave at extreme pitch", "reductions",
          figure="heave_pitch_figure", derived_from="ensemble"),
    _figure("heave_pitch_figure", "figures/heave_pitch.png", "The heave-pitch scatters and conditional PDFs",
            "reductions"),
    # -- fatigue loads -----------------------------------------------------------------------------
    _item("loads", "loads.zarr", ZARR,
          "Damage-equivalent loads per trial (rainflow counting) and their distribution", "loads",
          derived_from="ensemble"),
    Product("loads_table", "loads/gev.csv", CSV, "GEV fits and return levels of the per-trial DELs", "loads",
            item="loads", asset="gev-table"),
    # -- flagged events (the checkpoint) -------------------------------------------------------------
    _item("events", "events.csv", CSV,
          "Flagged events: at most top_k per category, with windows, scores and peaks", "events",
          derived_from="ensemble", provenance="event_criteria"),
    Product("event_criteria", "events/criteria.json", JSON, "The detection criteria and top_k", "events",
            item="events", asset="criteria", roles=METADATA_ROLES),
    Product("event_levels", "events/levels.json", JSON, "The pooled normal levels of the criteria", "events",
            item="events", asset="levels", roles=METADATA_ROLES),
    Product("event_figures", "figures/events", FOLDER, "Event trajectory against the ensemble bands",
            "event_figures", media=MEDIA_TYPES[PNG], files="*.png", item="events", asset="figure", roles=FIGURE_ROLES),
    # -- per event: spectra, and the store gathering them ------------------------------------------------
    Product("event_spectra", "events/{event}/spectra.nc", NETCDF,
            "One event's wind and wave spectra against a calm window (or why there is none)", "event_spectra",
            scope=EVENT),
    Product("event_spectra_figure", "events/{event}/spectra.png", PNG, "One event's spectra figure (or the note)",
            "event_spectra", scope=EVENT),
    _item("spectra", "spectra.zarr", ZARR, "Wind and wave spectra of each flagged event against a calm window",
          "spectra", derived_from="events"),
    Product("spectra_figures", "figures/spectra", FOLDER, "The spectra figures of the current events", "spectra",
            media=MEDIA_TYPES[PNG], files="*.png"),
    # -- per event: controlled re-runs and the verdict, and the stores gathering them ------------------------
    Product("event_reruns", "events/{event}/reruns/{family}.nc", NETCDF, "One family of one event's re-runs",
            "event_reruns", scope=EVENT),
    Product("event_verdict", "events/{event}/verdict.json", JSON,
            "One event's attribution: shares with intervals per measure, the label and its reason", "event_reruns", scope=EVENT),
    Product("event_reruns_figure", "events/{event}/reruns.png", PNG, "One event's re-runs figure", "event_reruns",
            scope=EVENT),
    _item("reruns", "reruns.zarr", ZARR,
          "Controlled re-runs of flagged events (same wind / same waves), their shares and verdicts", "reruns",
          derived_from="events"),
    Product("verdicts", "verdicts.csv", CSV, "Shares with intervals and the verdict of every re-run event", "reruns",
            item="reruns", asset="verdicts"),
    Product("reruns_summary", "reruns_summary.csv", CSV, "How often and how strongly the paper's conclusion holds", "reruns",
            item="reruns", asset="summary"),
    Product("reruns_figures", "figures/reruns", FOLDER, "The re-runs figures of the current events", "reruns",
            media=MEDIA_TYPES[PNG], files="*.png"),
    # -- the ensemble's attribution: re-runs of sampled trials ----------------------------------------------
    _item("attribution", "attribution.zarr", ZARR,
          "Wind, wave and interaction shares of per-trial anomaly measures, with intervals, from re-runs of "
          "sampled trials", "attribution", figure="attribution_figure", derived_from="ensemble"),
    Product("attribution_table", "attribution.csv", CSV, "The ensemble's shares: one row per measure and quantity",
            "attribution", item="attribution", asset="table"),
    _figure("attribution_figure", "figures/attribution.png", "The ensemble's wind / wave shares with intervals",
            "attribution"),
    # -- tail probabilities by subset simulation (analysis.tails.enabled) ---------------------------------
    Product("tails_settings", "tails/settings.json", JSON, "The tails stage's settings: analysis.tails, the "
            "integrated physics, the environment, the time grid and the rotor table's checksum", "tails_settings",
            item="tails", asset="settings", roles=METADATA_ROLES, enabled_by="tails"),
    _item("tails", "tails.zarr", ZARR, "Probabilities per trial down to the target by subset simulation: the CCDF "
          "with intervals, per-level diagnostics, every conditional sample's lineage, the wind-or-waves re-runs in "
          "the tail and the typical extreme", "tails", figure="tails_figure", provenance="tails_settings",
          enabled_by="tails"),
    Product("tails_table", "tails.csv", CSV, "One row per score and level: level, probability, cov, 95 % interval "
            "and the level's diagnostics", "tails", item="tails", asset="table", enabled_by="tails"),
    Product("tails_attribution", "tails_attribution.csv", CSV, "Per score and tail level: P(exceed | this wind), "
            "P(exceed | these waves) with intervals, and the verdict", "tails", item="tails", asset="attribution",
            enabled_by="tails"),
    _figure("tails_figure", "figures/tails.png", "The CCDF by subset simulation against brute force and a GEV fit, "
            "the wind-or-waves question in the tail, the typical extreme", "tails_figure", enabled_by="tails"),
    # -- the catalog of all of them ----------------------------------------------------------------------
    Product("catalog", "catalog", FOLDER, "STAC catalog: catalog.json and one item per product", "catalog",
            media=MEDIA_TYPES[JSON], files="**/*.json"),
    # -- several studies: the manifest and the comparison (beside the studies' folders) ------------------
    Product("studies", "studies.json", JSON, "The studies of the run: name, folder, description, simulation hash, "
            "baseline", "studies", scope=COMPARISON),
    Product("comparison_table", "comparison/findings.csv", CSV, "Each finding in each study against the baseline: "
            "values, paired difference and interval, survives / changes / reverses", "comparison", scope=COMPARISON),
    Product("comparison_summary", "comparison/summary.md", FILE, "The findings in plain language, one line each",
            "comparison", scope=COMPARISON, media="text/markdown"),
    Product("comparison_headlines", "comparison/headlines.md", FILE, "The headline numbers of every study in one "
            "table (median surge, return levels, heave-pitch r), with their changes", "comparison", scope=COMPARISON,
            media="text/markdown"),
    Product("comparison_figure", "comparison/findings.png", PNG, "Relative change of each finding with its paired "
            "interval, by verdict", "comparison", scope=COMPARISON),
    Product("comparison_bands_figure", "comparison/bands.png", PNG, "The studies' ensemble bands overlaid",
            "comparison", scope=COMPARISON),
    Product("studies_catalog", "catalog", FOLDER, "STAC catalog of the studies (each study's catalog as a child) "
            "and the comparison", "studies_catalog", scope=COMPARISON, media="application/json", files="*.json"),
)

_BY_NAME: dict[str, Product] = {product.name: product for product in PRODUCTS}


def get(name: str) -> Product:
    """The product called ``name`` (a :class:`KeyError` naming the known ones if there is none)."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"no product {name!r}; the products are {', '.join(_BY_NAME)}") from None


def pattern(name: str, **values: Any) -> str:
    """``name``'s path under ``results/`` with the given fields filled and the others left as
    ``{field}`` (Snakemake wildcards): ``pattern("event_reruns", family="original")`` is
    ``"events/{event}/reruns/original.nc"``."""
    parts = []
    for literal, field, spec, _ in string.Formatter().parse(get(name).path):
        parts.append(literal)
        if field:
            parts.append(format(values[field], spec) if field in values else f"{{{field}}}")
    return "".join(parts)


def path(name: str, **values: Any) -> str:
    """``name``'s path under ``results/``, every field given: ``path("block", simulation_hash=h,
    start=0, stop=250)`` is ``"blocks/<h>/trials-0000000-0000250.zarr"``."""
    missing = [field for field in get(name).fields if field not in values]
    if missing:
        raise KeyError(f"product {name!r}: its path needs {', '.join(missing)}")
    return pattern(name, **values)


def location(results: str | os.PathLike, name: str, **values: Any) -> str:
    """Where ``name`` is in the results folder ``results`` (a path, or a URL when ``results`` is one)."""
    return join_location(results, path(name, **values))


def of_scope(scope: str) -> tuple[Product, ...]:
    """The products of one scope (:data:`STUDY`, :data:`INPUT`, :data:`BLOCK`, :data:`EVENT`,
    :data:`COMPARISON`), in order."""
    return tuple(product for product in PRODUCTS if product.scope == scope)


def items() -> tuple[Product, ...]:
    """The catalog's items, in the catalog's order."""
    return tuple(product for product in PRODUCTS if product.is_item)


def assets_of(item: str) -> tuple[Product, ...]:
    """The products listed as more assets of the catalog item ``item``, in order."""
    return tuple(product for product in PRODUCTS if product.item == item and not product.is_item)


def _regex(product: Product) -> re.Pattern[str]:
    """A regular expression matching the product's paths: a group per field, within one path
    component (digits for an integer field, as long as a ``.N`` precision cuts a string field)."""
    parts = []
    for literal, field, spec, _ in string.Formatter().parse(product.path):
        parts.append(re.escape(literal))
        if field:
            cut = re.fullmatch(r"\.(\d+)", spec or "")
            if cut:
                parts.append(f"(?P<{field}>[^/]{{{cut.group(1)}}})")
            elif spec and spec.endswith("d"):  # an integer (a block's trial range)
                parts.append(f"(?P<{field}>\\d+)")
            else:
                parts.append(f"(?P<{field}>[^/]+)")
    return re.compile("".join(parts))


#: The products of a study's results folder (the comparison's live beside the studies' folders).
_REGEXES: dict[str, re.Pattern[str]] = {
    product.name: _regex(product) for product in PRODUCTS if product.scope != COMPARISON
}


def identify(relative: str | os.PathLike) -> tuple[Product, dict[str, str]] | None:
    """Which product of a study's results folder the path ``relative`` (to it, ``/``-separated) is,
    and its fields; None if none.

    A file inside a folder product is not that product (``figures/gev/surge_max.png`` is None).
    """
    text = os.fspath(relative).replace(os.sep, "/")
    for name, regex in _REGEXES.items():
        match = regex.fullmatch(text)
        if match:
            return _BY_NAME[name], match.groupdict()
    return None
