"""A static STAC catalog (pystac) of a results folder: one item per product, with its provenance.

``results/catalog/catalog.json`` links one item per product (:data:`PRODUCTS`: ``seeds``,
``ensemble``, ``bands``, ``distributions``, ``steady``, ``kd_sweep``, ``extremes``,
``heave_pitch``, ``pitch_heave``, ``heave_pitch_pdfs``, ``events``, ``spectra``, ``reruns``).
Each item's assets point at the product's files with relative links (the catalog is
self-contained: copy or serve the whole results folder and it still resolves): its ``data``, its
``figure``, the files of :data:`EXTRA_ASSETS` (tables, per-variable and per-event figures), and
the per-event files a store lists in its ``fowt_assets`` attribute (the spectra and re-runs of
each flagged event). Its properties carry the provenance the stores hold in their attributes
(for the events table, which is a CSV, those of ``events/criteria.json``):

- ``processing:software`` (fowt version) and ``processing:lineage`` (the stage), from the STAC
  processing extension;
- ``fowt:config_hash`` (the simulation hash of the blocks the product derives from),
  ``fowt:seed_root``, ``fowt:physics_preset``, ``fowt:physics_switches``, ``fowt:rotor_table`` and
  ``fowt:rotor_table_sha256``, ``fowt:stage_settings`` (what the stage was run with);
- ``derived_from`` links from the analyses to the ensemble and from the ensemble to the seeds.

The catalog root carries the whole resolved study config (``fowt:study``).

Items have no geometry (the products are not geospatial); ``datetime`` is when the product was
written.
"""

from __future__ import annotations

import datetime as dt
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fowt.errors import FowtInputError
from fowt.store import atomic_path

PROCESSING_EXTENSION = "https://stac-extensions.github.io/processing/v1.2.0/schema.json"
ZARR_MEDIA_TYPE = "application/vnd+zarr"
CATALOG_ID = "fowt-results"

#: (item id, store or file, figure, title, derived from)
PRODUCTS: tuple[tuple[str, str, str | None, str, str | None], ...] = (
    ("seeds", "seeds.csv", None, "Per-trial seeds (trial, wind_seed, wave_seed) from one root SeedSequence", None),
    ("ensemble", "ensemble.zarr", None, "Ensemble of stochastic trials, dims (trial, time)", "seeds"),
    ("bands", "bands.zarr", "figures/bands.png", "Percentile bands across the ensemble at every time", "ensemble"),
    (
        "distributions",
        "distributions.zarr",
        "figures/distributions.png",
        "Pooled-state and per-trial extreme-value distributions",
        "ensemble",
    ),
    ("steady", "steady.zarr", "figures/steady.png", "Steady validation runs (constant wind, still water)", None),
    ("kd_sweep", "kd_sweep.zarr", "figures/kd_sweep.png", "Derivative-gain sweep of the rotor-speed spread", None),
    ("extremes", "extremes.zarr", None, "Per-trial maxima and minima of every variable, and GEV fits of their extremes", "ensemble"),
    ("heave_pitch", "heave_pitch.zarr", "figures/heave_pitch.png", "Pitch binned by heave (mean, percentiles, Pearson r)", "ensemble"),
    ("pitch_heave", "pitch_heave.zarr", "figures/heave_pitch.png", "Heave binned by pitch (mean, percentiles, Pearson r)", "ensemble"),
    (
        "heave_pitch_pdfs",
        "heave_pitch_pdfs.zarr",
        "figures/heave_pitch.png",
        "PDFs of pitch at extreme heave and of heave at extreme pitch",
        "ensemble",
    ),
    ("events", "events.csv", None, "Flagged events: at most top_k per category, with windows, scores and peaks", "ensemble"),
    ("spectra", "spectra.zarr", None, "Wind and wave spectra of each flagged event against a calm window", "events"),
    ("reruns", "reruns.zarr", None, "Controlled re-runs of flagged events (same wind / same waves) and their verdicts", "events"),
)
#: More files of an item: (asset key, path or glob relative to the results folder, media type,
#: roles, title); a glob gives one asset per file, keyed ``<key>-<file stem>``. Missing files are
#: left out.
EXTRA_ASSETS: dict[str, tuple[tuple[str, str, str, tuple[str, ...], str], ...]] = {
    "extremes": (
        ("gev-table", "extremes/gev.csv", "text/csv", ("data",), "GEV fits: one row per variable and kind"),
        ("cooccurrence", "extremes/cooccurrence.csv", "text/csv", ("data",),
         "Co-occurrence: every channel at each channel's per-trial extremes"),
        ("figure", "figures/gev/*.png", "image/png", ("overview",), "GEV fit and return levels"),
    ),
    "events": (
        ("criteria", "events/criteria.json", "application/json", ("metadata",), "The detection criteria and top_k"),
        ("levels", "events/levels.json", "application/json", ("metadata",), "The pooled normal levels of the criteria"),
        ("figure", "figures/events/*.png", "image/png", ("overview",), "Event trajectory against the ensemble bands"),
    ),
    "reruns": (
        ("verdicts", "verdicts.csv", "text/csv", ("data",), "Verdict of every re-run event"),
        ("summary", "reruns_summary.csv", "text/csv", ("data",), "How often the paper's conclusion holds"),
    ),
}
#: A JSON file whose top-level keys give the provenance of a non-Zarr product.
PROVENANCE_FILES: dict[str, str] = {"events": "events/criteria.json"}
#: The attribute in which a store lists per-event assets (JSON: key, href, media_type, roles, title).
ASSETS_ATTR = "fowt_assets"
PROVENANCE_KEYS = (
    "config_hash",
    "source_config_hash",
    "seed_root",
    "physics_preset",
    "physics_switches",
    "physics_settings",
    "rotor_table",
    "rotor_table_sha256",
    "rotor_table_license",
    "wave_phases",
    "n_trials",
    "block_size",
    "stage_settings",
    "stage_hash",
    "best_kd",
)


def _zarr_attrs(path: Path) -> dict[str, Any]:
    """The root attributes of a Zarr v3 store (from its zarr.json, without opening arrays)."""
    try:
        meta = json.loads((path / "zarr.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise FowtInputError(f"catalog: {path} is not a readable Zarr v3 store ({exc})") from None
    return dict(meta.get("attributes", {}))


def _maybe_json(value: Any) -> Any:
    if isinstance(value, str) and value[:1] in "{[":
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            return value
    return value


def _mtime(path: Path) -> dt.datetime:
    return dt.datetime.fromtimestamp(path.stat().st_mtime, tz=dt.UTC).replace(microsecond=0)


def _fowt_version() -> str:
    from fowt.model.trajectories import fowt_version

    return fowt_version()


def build_catalog(
    results: str | os.PathLike,
    output: str | os.PathLike,
    *,
    study: Mapping[str, Any] | None = None,
) -> Path:
    """Write the catalog of ``results`` to ``output`` (``…/catalog.json``) and its items beside it."""
    import pystac

    results = Path(results)
    output = Path(output)
    catalog_dir = output.parent
    study = dict(study or {})
    description = (
        f"fowt results: {study.get('n_trials', '?')} trials, preset {study.get('preset', '?')}, "
        f"simulation hash {study.get('simulation_hash', '?')}"
    )
    catalog = pystac.Catalog(
        id=CATALOG_ID,
        title="fowt: floating offshore wind turbine stochastic study",
        description=description,
        extra_fields={"fowt:study": study, "fowt:version": _fowt_version()},
    )
    items: dict[str, pystac.Item] = {}
    assets_for: dict[str, list[tuple[str, Path, str, list[str], str]]] = {}
    for item_id, name, figure, title, _ in PRODUCTS:
        path = results / name
        if not path.exists():
            continue
        properties: dict[str, Any] = {"title": title, "processing:lineage": f"fowt pipeline stage {item_id!r}"}
        if path.suffix == ".zarr":
            attrs = _zarr_attrs(path)
            properties["processing:software"] = {"fowt": attrs.get("fowt_version", _fowt_version())}
            for key in PROVENANCE_KEYS:
                if key in attrs:
                    properties[f"fowt:{key}"] = _maybe_json(attrs[key])
            media, roles = ZARR_MEDIA_TYPE, ["data"]
        else:
            attrs = _json_attrs(results / PROVENANCE_FILES[item_id]) if item_id in PROVENANCE_FILES else {}
            properties["processing:software"] = {"fowt": attrs.get("fowt_version", _fowt_version())}
            for key in PROVENANCE_KEYS:
                if key in attrs:
                    properties[f"fowt:{key}"] = _maybe_json(attrs[key])
            if "seed_root" in study:
                properties.setdefault("fowt:seed_root", study["seed_root"])
            if "n_trials" in study:
                properties.setdefault("fowt:n_trials", study["n_trials"])
            media, roles = "text/csv", ["data"]
        item = pystac.Item(
            id=item_id,
            geometry=None,
            bbox=None,
            datetime=_mtime(path),
            properties=properties,
            stac_extensions=[PROCESSING_EXTENSION],
        )
        assets = [("data", path, media, roles, title)]
        if figure and (results / figure).exists():
            assets.append(("figure", results / figure, pystac.MediaType.PNG, ["overview"], f"Figure: {title}"))
        if item_id == "ensemble":
            assets.extend(_simulation_assets(results, path))
        assets.extend(_extra_assets(results, item_id, attrs))
        assets_for[item_id] = assets
        items[item_id] = item
        catalog.add_item(item)
    if not items:
        raise FowtInputError(f"catalog: no products in {results}; run the pipeline first")
    for item_id, _, _, _, source in PRODUCTS:
        if item_id in items and source in items:
            items[item_id].add_link(pystac.Link(rel="derived_from", target=items[source], media_type=pystac.MediaType.GEOJSON))

    # Written beside its final place and renamed into it: the temporary folder is a sibling of
    # the catalog folder, so the relative links computed there hold after the rename.
    with atomic_path(catalog_dir) as tmp:
        tmp.mkdir(parents=True)
        # (a file href: a folder name with a dot, like catalog.tmp-123, would be taken for a file)
        catalog.normalize_hrefs(str(tmp.resolve() / "catalog.json"))
        for item_id, item in items.items():
            item_dir = Path(item.get_self_href()).parent
            for key, path, media, roles, title in assets_for[item_id]:
                href = os.path.relpath(path.resolve(), item_dir)
                item.add_asset(key, pystac.Asset(href=href, media_type=str(media), roles=roles, title=title))
        catalog.save(catalog_type=pystac.CatalogType.SELF_CONTAINED)
        written = tmp / "catalog.json"
        if written.name != output.name:
            written.rename(tmp / output.name)
    return output


def _json_attrs(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return {}
    return data if isinstance(data, dict) else {}


def _extra_assets(results: Path, item_id: str, attrs: Mapping[str, Any]) -> list[tuple[str, Path, str, list[str], str]]:
    """:data:`EXTRA_ASSETS` of an item that exist, and the per-event files its store lists (``fowt_assets``)."""
    out: list[tuple[str, Path, str, list[str], str]] = []
    for key, pattern, media, roles, title in EXTRA_ASSETS.get(item_id, ()):
        if any(ch in pattern for ch in "*?["):
            for path in sorted(results.glob(pattern)):
                if path.is_file():
                    out.append((f"{key}-{path.stem}", path, media, list(roles), f"{title}: {path.stem}"))
        elif (results / pattern).exists():
            out.append((key, results / pattern, media, list(roles), title))
    listed = _maybe_json(attrs.get(ASSETS_ATTR, []))
    for asset in listed if isinstance(listed, list) else []:
        try:
            path = (results / str(asset["href"])).resolve()
            key = str(asset["key"])
        except (KeyError, TypeError):
            continue
        if path.exists() and path.is_relative_to(results.resolve()):
            out.append((key, path, str(asset.get("media_type", "application/octet-stream")),
                        list(asset.get("roles", ["data"])), str(asset.get("title", key))))
    seen: set[str] = set()
    unique = []
    for asset in out:  # asset keys are unique within an item
        if asset[0] not in seen and asset[0] not in ("data", "figure"):
            seen.add(asset[0])
            unique.append(asset)
    return unique


def _simulation_assets(results: Path, ensemble: Path) -> list[tuple[str, Path, str, list[str], str]]:
    """The ensemble's sources: the simulation spec, the rotor table and every block."""
    attrs = _zarr_attrs(ensemble)
    simulation_hash = attrs.get("config_hash")
    out: list[tuple[str, Path, str, list[str], str]] = []
    if not simulation_hash:
        return out
    block_dir = results / "blocks" / str(simulation_hash)
    spec = block_dir / "simulation.json"
    if spec.exists():
        out.append(("simulation-spec", spec, "application/json", ["metadata"], "Simulation settings (the hashed spec)"))
    sha = str(attrs.get("rotor_table_sha256", ""))
    for table in sorted((results / "inputs").glob(f"rotor-{sha[:16]}*")) if sha else []:
        out.append(("rotor-table", table, "text/plain" if table.suffix == ".txt" else "application/netcdf", ["metadata"], "Rotor table (C_p, C_t)"))
    for name in attrs.get("blocks", []):
        block = block_dir / name
        parts = block.stem.split("-")
        if block.exists() and len(parts) == 3 and parts[1].isdigit() and parts[2].isdigit():
            out.append(
                (
                    f"block-{parts[1]}-{parts[2]}",
                    block,
                    ZARR_MEDIA_TYPE,
                    ["data", "source"],
                    f"Simulation block, trials {int(parts[1])}..{int(parts[2]) - 1}",
                )
            )
    return out
