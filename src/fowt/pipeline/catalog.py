"""A static STAC catalog (pystac) of a results folder: one item per product, with its provenance.

``results/catalog/catalog.json`` links one item per product that is an item of the products
registry (:func:`fowt.pipeline.products.items`: ``seeds``, ``ensemble``, ``bands``,
``distributions``, ``steady``, ``kd_sweep``, ``extremes``, ``heave_pitch``, ``pitch_heave``,
``heave_pitch_pdfs``, ``events``, ``spectra``, ``reruns``). Each item's assets point at the
product's files with relative links (the catalog is self-contained: copy or serve the whole
results folder and it still resolves): its ``data``, its ``figure``, the products the registry
lists as more assets of the item (tables, the simulation's sources, folders of per-variable and
per-event figures: one asset per file), and the per-event files a store lists in its
:data:`~fowt.pipeline.products.ASSETS_ATTR` attribute (the spectra and re-runs of each flagged
event). Its properties carry the provenance the stores hold in their attributes (for the events
table, which is a CSV, those of its ``provenance`` product, ``events/criteria.json``):

- ``processing:software`` (fowt version) and ``processing:lineage`` (the stage), from the STAC
  processing extension;
- ``fowt:config_hash`` (the simulation hash of the blocks the product derives from),
  ``fowt:seed_root``, ``fowt:physics_preset``, ``fowt:physics_switches``, ``fowt:rotor_table`` and
  ``fowt:rotor_table_sha256``, ``fowt:stage_settings`` (what the stage was run with);
- ``derived_from`` links from the analyses to the ensemble and from the ensemble to the seeds.

The catalog root carries the whole resolved study config (``fowt:study``).

Zarr items also carry the datacube extension (``cube:dimensions`` and ``cube:variables``, built
from the store's metadata: each dimension's extent, step and unit, each variable's dimensions,
unit and description), and their ``data`` asset, typed ``application/vnd.zarr; version=3``,
carries the xarray-assets extension's ``xarray:open_kwargs`` (``engine``, ``consolidated``,
``zarr_format``): ``xr.open_dataset(asset.href, **asset.extra_fields["xarray:open_kwargs"])``
opens it from the catalog alone, locally or over HTTP.

Items have no geometry (the products are not geospatial); ``datetime`` is when the product was
written.
"""

from __future__ import annotations

import datetime as dt
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from fowt.errors import FowtInputError
from fowt.pipeline import products
from fowt.store import atomic_path, write_text_atomic

PROCESSING_EXTENSION = "https://stac-extensions.github.io/processing/v1.2.0/schema.json"
XARRAY_ASSETS_EXTENSION = "https://stac-extensions.github.io/xarray-assets/v1.0.0/schema.json"
#: How xarray opens a Zarr asset of the catalog (the xarray-assets extension's ``xarray:open_kwargs``).
ZARR_OPEN_KWARGS: dict[str, Any] = {"engine": "zarr", "consolidated": True, "zarr_format": 3}
#: At most this many values of a dimension are listed in ``cube:dimensions`` (else its extent only).
MAX_LISTED_VALUES = 50
CATALOG_ID = "fowt-results"


class CatalogItem(NamedTuple):
    """One item of the catalog: its id, file and figure (relative to ``results/``), title, source item."""

    id: str
    path: str
    figure: str | None
    title: str
    derived_from: str | None

    @classmethod
    def of(cls, product: products.Product) -> CatalogItem:
        figure = products.path(product.figure) if product.figure else None
        return cls(product.name, products.path(product.name), figure, product.description, product.derived_from)


#: The items the catalog lists, in order: the registry's (a caller may narrow them, or add its own
#: as plain tuples of the same five fields, as the dashboard's tests do).
PRODUCTS: tuple[CatalogItem, ...] = tuple(CatalogItem.of(product) for product in products.items())
#: (key, file, media type, roles, title) of one asset.
Asset = tuple[str, Path, str, list[str], str]
PROVENANCE_KEYS = (
    "config_hash",
    "source_config_hash",
    "seed_root",
    "physics_preset",
    "physics_switches",
    "physics_settings",
    "physics_requested",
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
    entries = [CatalogItem._make(entry) for entry in PRODUCTS]
    items: dict[str, pystac.Item] = {}
    assets_for: dict[str, list[Asset]] = {}
    for entry in entries:
        path = results / entry.path
        if not path.exists():
            continue
        product = products.get(entry.id)
        attrs = _provenance_attrs(results, product, path)
        items[entry.id] = pystac.Item(
            id=entry.id,
            geometry=None,
            bbox=None,
            datetime=_mtime(path),
            properties=_properties(entry, attrs, {} if product.kind == products.ZARR else study),
            stac_extensions=[PROCESSING_EXTENSION],
        )
        assets_for[entry.id] = _item_assets(results, entry, product, attrs)
        if product.kind == products.ZARR:
            _add_datacube(items[entry.id], path)
        catalog.add_item(items[entry.id])
    if not items:
        raise FowtInputError(f"catalog: no products in {results}; run the pipeline first")
    for entry in entries:
        if entry.id in items and entry.derived_from in items:
            link = pystac.Link(rel="derived_from", target=items[entry.derived_from], media_type=pystac.MediaType.GEOJSON)
            items[entry.id].add_link(link)
    _save(catalog, items, assets_for, output)
    return output


def _add_datacube(item: Any, path: Path) -> None:
    """The datacube extension of a Zarr item, from the store's metadata (coordinates read, data not)."""
    import numpy as np
    from pystac.extensions.datacube import DatacubeExtension, Dimension, Variable

    from fowt.store import open_store

    ds = open_store(path)
    dimensions = {}
    for name, size in ds.sizes.items():
        props: dict[str, Any] = {"type": "other", "description": f"{size} values"}
        if name in ds.coords:
            coord = ds[name]
            props["description"] = str(coord.attrs.get("long_name", name))
            values = np.asarray(coord.values)
            if values.dtype.kind in "iuf" and values.size:
                props["extent"] = [values.min().item(), values.max().item()]
                steps = np.diff(values)
                if values.size > 1 and np.allclose(steps, steps[0]):
                    props["step"] = steps[0].item()
            if values.size <= MAX_LISTED_VALUES:
                props["values"] = [v.item() if isinstance(v, np.generic) else str(v) for v in values]
            if "units" in coord.attrs:
                props["unit"] = str(coord.attrs["units"])
        dimensions[str(name)] = Dimension.from_dict(props)
    variables = {}
    for name, var in ds.variables.items():
        if name in ds.dims:
            continue
        props = {"dimensions": [str(d) for d in var.dims],
                 "type": "data" if name in ds.data_vars else "auxiliary",
                 "description": str(var.attrs.get("long_name", name))}
        if "units" in var.attrs:
            props["unit"] = str(var.attrs["units"])
        variables[str(name)] = Variable(props)
    DatacubeExtension.ext(item, add_if_missing=True).apply(dimensions=dimensions, variables=variables)


def _save(catalog: Any, items: Mapping[str, Any], assets_for: Mapping[str, list[Asset]], output: Path) -> None:
    """Save the catalog folder (the folder of ``output``) whole: every item with its assets' relative links."""
    import pystac

    # Written beside its final place and renamed into it: the temporary folder is a sibling of
    # the catalog folder, so the relative links computed there hold after the rename.
    with atomic_path(output.parent) as tmp:
        tmp.mkdir(parents=True)
        # (a file href: a folder name with a dot, like catalog.tmp-123, would be taken for a file)
        catalog.normalize_hrefs(str(tmp.resolve() / "catalog.json"))
        for item_id, item in items.items():
            item_dir = Path(item.get_self_href()).parent
            for key, path, media, roles, title in assets_for[item_id]:
                href = os.path.relpath(path.resolve(), item_dir)
                extra = {"xarray:open_kwargs": dict(ZARR_OPEN_KWARGS)} if media == products.MEDIA_TYPES[products.ZARR] else None
                item.add_asset(key, pystac.Asset(href=href, media_type=str(media), roles=roles, title=title,
                                                 extra_fields=extra))
                if extra and XARRAY_ASSETS_EXTENSION not in item.stac_extensions:
                    item.stac_extensions.append(XARRAY_ASSETS_EXTENSION)
        catalog.save(catalog_type=pystac.CatalogType.SELF_CONTAINED)
        written = tmp / "catalog.json"
        if written.name != output.name:
            written.rename(tmp / output.name)


def _provenance_attrs(results: Path, product: products.Product, path: Path) -> dict[str, Any]:
    """Where an item's provenance is: a store's root attributes, else the top-level keys of its
    ``provenance`` product (a JSON file), else nothing."""
    if product.kind == products.ZARR:
        return _zarr_attrs(path)
    return _json_attrs(results / products.path(product.provenance)) if product.provenance else {}


def _properties(entry: CatalogItem, attrs: Mapping[str, Any], study: Mapping[str, Any]) -> dict[str, Any]:
    """An item's properties: its title, lineage and software, the provenance in ``attrs``, and
    (where those lack them) the seed root and trial count of ``study``."""
    properties: dict[str, Any] = {"title": entry.title, "processing:lineage": f"fowt pipeline stage {entry.id!r}"}
    properties["processing:software"] = {"fowt": attrs.get("fowt_version", _fowt_version())}
    for key in PROVENANCE_KEYS:
        if key in attrs:
            properties[f"fowt:{key}"] = _maybe_json(attrs[key])
    for key in ("seed_root", "n_trials"):
        if key in study:
            properties.setdefault(f"fowt:{key}", study[key])
    return properties


def _item_assets(results: Path, entry: CatalogItem, product: products.Product, attrs: Mapping[str, Any]) -> list[Asset]:
    """An item's assets: its data, its figure, (the ensemble) the simulation's sources, and the rest."""
    assets: list[Asset] = [(products.DATA, results / entry.path, product.media_type, list(product.roles), entry.title)]
    if entry.figure and (results / entry.figure).exists():
        assets.append(("figure", results / entry.figure, products.MEDIA_TYPES[products.PNG], list(products.FIGURE_ROLES),
                       f"Figure: {entry.title}"))
    if entry.id == "ensemble":
        assets.extend(_simulation_assets(results, attrs))
    assets.extend(_extra_assets(results, entry.id, attrs))
    return assets


def _json_attrs(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return {}
    return data if isinstance(data, dict) else {}


def _registry_assets(results: Path, item_id: str) -> list[Asset]:
    """The products the registry lists as more assets of the item (not the simulation's sources),
    those that exist: a file, or each file of a folder (keyed ``<asset>-<file stem>``)."""
    out: list[Asset] = []
    for product in products.assets_of(item_id):
        if product.fields:
            continue  # the simulation's sources: _simulation_assets
        path = results / product.path
        if product.kind == products.FOLDER:
            for file in sorted(path.glob(product.files or "*")):
                if file.is_file():
                    out.append((f"{product.asset}-{file.stem}", file, product.media_type, list(product.roles),
                                f"{product.description}: {file.stem}"))
        elif path.exists():
            out.append((product.asset, path, product.media_type, list(product.roles), product.description))
    return out


def _listed_assets(results: Path, attrs: Mapping[str, Any]) -> list[Asset]:
    """The per-event files a store lists in its :data:`~fowt.pipeline.products.ASSETS_ATTR`
    attribute, those that exist inside the results folder."""
    out: list[Asset] = []
    listed = _maybe_json(attrs.get(products.ASSETS_ATTR, []))
    for asset in listed if isinstance(listed, list) else []:
        try:
            path = (results / str(asset["href"])).resolve()
            key = str(asset["key"])
        except (KeyError, TypeError):
            continue
        if path.exists() and path.is_relative_to(results.resolve()):
            out.append((key, path, str(asset.get("media_type", "application/octet-stream")),
                        list(asset.get("roles", ["data"])), str(asset.get("title", key))))
    return out


def _extra_assets(results: Path, item_id: str, attrs: Mapping[str, Any]) -> list[Asset]:
    """The item's registry assets, then the files its store lists; the first of each key, never ``data`` or ``figure``."""
    seen: set[str] = set()
    unique = []
    for asset in _registry_assets(results, item_id) + _listed_assets(results, attrs):
        if asset[0] not in seen and asset[0] not in (products.DATA, "figure"):
            seen.add(asset[0])
            unique.append(asset)
    return unique


def _simulation_assets(results: Path, attrs: Mapping[str, Any]) -> list[Asset]:
    """The ensemble's sources (its attributes name them): the simulation spec, the rotor table and every
    block; and its manifest."""
    simulation_hash = attrs.get("config_hash")
    if not simulation_hash:
        return []
    out: list[Asset] = []
    spec = products.get("simulation_spec")
    spec_path = results / products.path(spec.name, simulation_hash=simulation_hash)
    if spec_path.exists():
        out.append((spec.asset, spec_path, spec.media_type, list(spec.roles), spec.description))
    manifest = products.get("ensemble_manifest")
    for path in sorted(results.glob(products.path(manifest.name, ensemble_key="*"))):
        out.append((manifest.asset, path, manifest.media_type, list(manifest.roles), manifest.description))
    rotor = products.get("rotor_table")
    sha = str(attrs.get("rotor_table_sha256", ""))
    for table in sorted(results.glob(products.path(rotor.name, sha256=sha, suffix="*"))) if sha else []:
        media = "text/plain" if table.suffix == ".txt" else rotor.media_type  # a ROSCO text table
        out.append((rotor.asset, table, media, list(rotor.roles), rotor.description))
    block = products.get("block")
    folder = Path(products.pattern(block.name, simulation_hash=simulation_hash)).parent
    for name in attrs.get("blocks", []):
        found = products.identify((folder / name).as_posix())
        if found and found[0] is block and (results / folder / name).exists():
            start, stop = found[1]["start"], found[1]["stop"]
            out.append((f"{block.asset}-{start}-{stop}", results / folder / name, block.media_type, list(block.roles),
                        f"{block.description}, trials {int(start)}..{int(stop) - 1}"))
    return out


def build_studies_catalog(results: str | os.PathLike, output: str | os.PathLike, manifest: Mapping[str, Any]) -> Path:
    """The catalog of a multi-study results folder: each study's own catalog as a child (linked,
    not copied: each study folder stays a complete results folder) and the comparison as an item."""
    import pystac

    results = Path(results)
    output = Path(output)
    names = [study["name"] for study in manifest["studies"]]
    catalog = pystac.Catalog(
        id=f"{CATALOG_ID}-studies",
        title="fowt: several studies on the same trials, compared",
        description=f"Studies {', '.join(names)} against the baseline {manifest['baseline']}",
        extra_fields={"fowt:studies": dict(manifest), "fowt:version": _fowt_version()},
    )
    compared = [p for p in products.of_scope(products.COMPARISON) if (results / p.path).exists()]
    items: dict[str, Any] = {}
    assets_for: dict[str, list[Asset]] = {}
    if compared:
        items["comparison"] = pystac.Item(
            id="comparison", geometry=None, bbox=None, datetime=max(_mtime(results / p.path) for p in compared),
            properties={"title": "Each study against the baseline", "fowt:baseline": manifest["baseline"]},
        )
        assets_for["comparison"] = [
            (p.name, results / p.path, p.media_type,
             list(products.FIGURE_ROLES if p.kind == products.PNG else products.DATA_ROLES), p.description)
            for p in compared
        ]
        catalog.add_item(items["comparison"])
    _save(catalog, items, assets_for, output)
    _link_children(output, results, names)
    return output


def _link_children(output: Path, results: Path, names: Sequence[str]) -> None:
    """Each study's own catalog as a ``child`` link of the saved root, relative to it. Written into
    the JSON rather than through pystac, which would save a copy of each child beside the root."""
    root = json.loads(output.read_text(encoding="utf-8"))
    for name in names:
        child = results / name / "catalog" / "catalog.json"
        if child.is_file():
            root["links"].append({"rel": "child", "href": os.path.relpath(child.resolve(), output.parent.resolve()),
                                  "type": "application/json", "title": f"study {name}"})
    write_text_atomic(output, json.dumps(root, indent=2) + "\n")
