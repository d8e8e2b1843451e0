"""The studies of a results folder: ``studies.json`` of a multi-study run, or the folder itself.

A multi-study run writes one complete results folder per study and, beside them, a manifest::

    results/
      studies.json     {"baseline": "paper",
                        "studies": [{"name": "paper", "path": "paper", "description": "…", …}, …]}
      paper/           a results folder as a single-study run writes it (catalog/, ensemble.zarr, …)
      corrected/
      comparison/      the comparison products (listed on the page, not opened)

:func:`read_studies` turns either layout into a :class:`StudySet`: the manifest's studies, or
one unnamed study (the folder itself) when there is no manifest. A manifest that cannot be used
(not JSON, a study path outside the folder, a missing study folder, …) is one
:class:`~fowt.dashboard.catalog.DashboardError` naming the value and what is allowed. Study
paths obey the rule of the catalog's hrefs: inside the results folder or refused. No Panel here.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fowt.dashboard.catalog import DashboardError

MANIFEST_NAME = "studies.json"
COMPARISON_DIR = "comparison"
#: A study name is part of the page's URL (``?study=``) and of Bokeh model names: kept to these characters.
STUDY_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


@dataclasses.dataclass(frozen=True)
class Study:
    """One study: its name (``""`` for a folder without manifest), its results folder, its description."""

    name: str
    path: Path
    description: str = ""
    preset: str = ""
    simulation_hash: str = ""


@dataclasses.dataclass(frozen=True)
class StudySet:
    """The studies of a results folder and the one shown first (the baseline)."""

    root: Path
    studies: tuple[Study, ...]
    baseline: str
    manifest: Path | None = None

    @property
    def names(self) -> list[str]:
        return [study.name for study in self.studies]

    @property
    def is_multi(self) -> bool:
        """Whether the folder holds a manifest (several named studies) rather than one results folder."""
        return self.manifest is not None

    def study(self, name: str) -> Study:
        """The study called ``name`` (DashboardError naming the studies there are)."""
        for study in self.studies:
            if study.name == name:
                return study
        shown = name if len(name) <= 40 else f"{name[:36]}…"
        raise DashboardError(f"There is no study {shown!r} in this results folder; choose one of {', '.join(self.names)}.")

    def comparison_files(self) -> list[str]:
        """The names of the files in the ``comparison/`` folder beside the studies (none without manifest)."""
        folder = self.root / COMPARISON_DIR
        if not self.is_multi or not folder.is_dir():
            return []
        return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def read_studies(results: str | os.PathLike) -> StudySet:
    """The studies of ``results``: those of its ``studies.json``, else the folder as one unnamed study.

    Raises :class:`DashboardError` (one line) for a manifest that is not a JSON object with a
    non-empty ``studies`` list of ``{"name", "path"}`` objects, with unique names, paths to
    existing folders inside ``results`` and a ``baseline`` (optional: default the first study)
    that is one of them.
    """
    root = Path(results).expanduser().resolve()
    manifest = root / MANIFEST_NAME
    if not manifest.is_file():
        return StudySet(root=root, studies=(Study(name="", path=root),), baseline="")
    doc = _load_manifest(manifest)
    entries = doc.get("studies")
    if not isinstance(entries, list) or not entries:
        raise DashboardError(f"{manifest}: 'studies' must be a non-empty list of studies, not {_short(entries)}.")
    studies = tuple(_study(entry, root, manifest) for entry in entries)
    names = [study.name for study in studies]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise DashboardError(f"{manifest}: study name {duplicates[0]!r} is used twice; each study needs its own name.")
    baseline = doc.get("baseline", names[0])
    if baseline not in names:
        raise DashboardError(f"{manifest}: baseline {_short(baseline)} is not a study; choose one of {', '.join(names)}.")
    return StudySet(root=root, studies=studies, baseline=baseline, manifest=manifest)


def _load_manifest(manifest: Path) -> Mapping[str, Any]:
    try:
        doc = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise DashboardError(f"{manifest} is unreadable ({exc}).") from None
    except json.JSONDecodeError as exc:
        raise DashboardError(f"{manifest} is not valid JSON ({exc}).") from None
    if not isinstance(doc, dict):
        raise DashboardError(f"{manifest} must hold a JSON object with 'baseline' and 'studies', not {_short(doc)}.")
    return doc


def _study(entry: Any, root: Path, manifest: Path) -> Study:
    """One entry of the manifest's ``studies`` as a :class:`Study` whose folder exists inside ``root``."""
    if not isinstance(entry, dict):
        raise DashboardError(f"{manifest}: each study must be an object with 'name' and 'path', not {_short(entry)}.")
    name = entry.get("name")
    if not isinstance(name, str) or not STUDY_NAME.fullmatch(name):
        raise DashboardError(f"{manifest}: study name {_short(name)} is not allowed; "
                             "use 1 to 64 letters, digits, '_', '-' or '.', starting with a letter or digit.")
    path = _study_folder(entry.get("path"), name, root, manifest)
    return Study(name=name, path=path, description=_text(entry, "description"), preset=_text(entry, "preset"),
                 simulation_hash=_text(entry, "simulation_hash"))


def _text(entry: Mapping[str, Any], key: str) -> str:
    """An optional text field of a manifest entry ("" when absent or not text: it is only shown)."""
    value = entry.get(key)
    return value if isinstance(value, str) else ""


def _study_folder(relpath: Any, name: str, root: Path, manifest: Path) -> Path:
    """The folder of study ``name``: ``relpath`` resolved from ``root`` (symlinks too), refused outside it."""
    if not isinstance(relpath, str) or not relpath:
        raise DashboardError(f"{manifest}: study {name!r} needs a 'path', a folder relative to {root}, not {_short(relpath)}.")
    if Path(relpath).is_absolute():
        raise DashboardError(f"{manifest}: study {name!r} path {relpath!r} is absolute; give a folder relative to {root}.")
    path = (root / relpath).resolve()
    if not path.is_relative_to(root):
        raise DashboardError(f"{manifest}: study {name!r} path {relpath!r} is outside the results folder {root}; "
                             "study folders must lie inside it.")
    if not path.is_dir():
        raise DashboardError(f"{manifest}: study {name!r} has no folder at {path}; run that study or fix its 'path'.")
    return path


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:36]}…"


__all__ = ["COMPARISON_DIR", "MANIFEST_NAME", "Study", "StudySet", "read_studies"]
