"""The dashboard's catalog layer: the results folder's STAC catalog is the only list of files it opens.

``results/catalog/catalog.json`` (written by :mod:`fowt.pipeline.catalog`) lists the products.
Each item's ``data`` asset is resolved relative to the item and must lie inside the results
folder; anything else is reported as a :class:`Problem` and never opened. Nothing typed in the
browser is ever turned into a path: the page only sends trial numbers, row numbers of the
in-memory events table, channel names from a fixed list and a time window.

A product the catalog does not list gives a :class:`Problem` saying what is missing and which
command produces it; the page shows problems in words (:class:`DashboardError`), never as a
traceback. No Panel here: the data layer (:mod:`fowt.dashboard.data`) builds on this module.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fowt.pipeline import products

CATALOG_RELPATH = Path("catalog") / "catalog.json"
RUN_ALL = "snakemake -c2"
#: The products the page shows (what each is, its file and its rule: :mod:`fowt.pipeline.products`).
SHOWN_PRODUCTS: tuple[str, ...] = ("ensemble", "bands", "distributions", "events", "spectra", "reruns")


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
    product = products.get(product_id)
    return Problem(
        what=f"{product.description} ({product.path})",
        command=f"{RUN_ALL} results/catalog",
        detail=f"{reason}; Snakemake rule `{product.rule}`, then `catalog` lists it",
    )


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


__all__ = ["Catalog", "DashboardError", "Problem", "Product", "read_catalog"]
