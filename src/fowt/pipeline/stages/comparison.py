"""The comparison stage: every study of a multi-study run against the baseline, on the same trials."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import json_arg, log, setting

#: The study products each part of :class:`fowt.analysis.compare.StudyProducts` comes from.
_STORES = {"extremes": "extremes", "attribution": "attribution"}
_TABLES = {"events": "events", "verdicts": "verdicts"}


def _named_folders(studies: Sequence[str]) -> dict[str, str]:
    """``["paper=results/paper", ...]`` as ``{"paper": "results/paper", ...}``."""
    folders: dict[str, str] = {}
    for item in studies:
        name, sep, folder = item.partition("=")
        if not sep or not name or not folder:
            raise FowtInputError(f"--studies: {item!r} is not allowed; give NAME=RESULTS_FOLDER for each study")
        if name in folders:
            raise FowtInputError(f"--studies: study {name!r} is given twice; give each study once")
        folders[name] = folder
    return folders


def study_products(name: str, folder: str, findings: Sequence[str]) -> Any:
    """What the comparison reads of one study's results folder (the products that exist)."""
    import pandas as pd

    from fowt import store
    from fowt.analysis.compare import StudyProducts
    from fowt.pipeline import products

    def present(product: str) -> str | None:
        location = products.location(folder, product)
        return location if os.path.exists(location) else None

    parts: dict[str, Any] = {}
    for part, product in _STORES.items():
        location = present(product)
        parts[part] = store.open_store(location) if location else None
    for part, product in _TABLES.items():
        location = present(product)
        parts[part] = pd.read_csv(location) if location else None
    return StudyProducts(name=name, ensemble=store.open_ensemble(folder), **parts)


def compare_studies(
    *,
    studies: Sequence[str],
    baseline: str,
    spec_json: str,
    table: str,
    summary: str,
    figure: str,
    bands_figure: str,
) -> None:
    """Each study against ``baseline``: the findings table (CSV), one plain-language line per
    finding (Markdown), the forest plot of the relative changes and the studies' bands overlaid."""
    from fowt import store
    from fowt.analysis.compare import compare_many
    from fowt.figures.compare import plot_findings, plot_study_bands

    spec = json_arg("--spec-json", spec_json)
    folders = _named_folders(studies)
    if baseline not in folders:
        raise FowtInputError(f"--baseline: {baseline!r} is not one of the studies ({', '.join(folders)})")
    findings = list(setting(spec, "findings"))
    loaded = [study_products(name, folder, findings) for name, folder in folders.items()]
    result = compare_many(
        loaded, baseline,
        n_boot=int(setting(spec, "n_boot")),
        confidence=float(setting(spec, "confidence")),
        tolerance=float(setting(spec, "tolerance")),
        seed=int(setting(spec, "seed")),
        groups=findings,
    )
    store.write_text_atomic(table, result.to_csv(index=False))
    store.write_text_atomic(summary, summary_markdown(result, baseline))
    plot_findings(result, figure)
    plot_study_bands({name: store.open_product(folder, "bands") for name, folder in folders.items()}, bands_figure)
    verdicts = result["verdict"].value_counts().to_dict()
    log(f"comparison: {len(result)} findings against {baseline}: "
        + ", ".join(f"{count} {verdict}" for verdict, count in verdicts.items()) + f" -> {Path(table).parent}")


def summary_markdown(result: Any, baseline: str) -> str:
    """The findings as Markdown: per study, one line per finding, grouped."""
    lines = [f"# The studies against {baseline}", ""]
    for study, rows in result.groupby("study", sort=False):
        lines += [f"## {study}", ""]
        for group, group_rows in rows.groupby("group", sort=False):
            lines += [f"### {group}", ""] + [f"- {sentence}" for sentence in group_rows["sentence"]] + [""]
    return "\n".join(lines)
