"""The comparison stage: every study of a multi-study run against the baseline, on the same trials."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import json_arg, log, note_figure, setting

#: The products that fill a part of :class:`fowt.analysis.compare.StudyProducts` (each is named
#: after its product); which ones a group of findings reads is fowt.pipeline.layout.COMPARISON_INPUTS.
_PARTS: tuple[str, ...] = ("extremes", "events", "verdicts", "attribution")
#: The headline findings (docs/physics.md's switch table), ``{period}`` the return period used.
HEADLINES: tuple[tuple[str, str], ...] = (
    ("surge.median", "median surge"),
    ("surge.max.return_level_{period}", "surge max, once in {period} trials"),
    ("pitch.max.return_level_{period}", "pitch max, once in {period} trials"),
    ("heave_pitch.r", "heave\u2013pitch r"),
)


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


def _present(folder: str, product: str) -> str | None:
    from fowt.pipeline import products

    location = products.location(folder, product)
    return location if os.path.exists(location) else None


def study_products(name: str, folder: str, groups: Sequence[str]) -> Any:
    """What the comparison reads of one study's results folder: the products of ``groups`` that exist."""
    import pandas as pd

    from fowt import store
    from fowt.analysis.compare import StudyProducts
    from fowt.pipeline.layout import COMPARISON_INPUTS

    parts: dict[str, Any] = {}
    for group in groups:
        for product in (p for p in COMPARISON_INPUTS[group] if p in _PARTS):
            location = _present(folder, product)
            if location is None:
                continue
            parts[product] = store.open_store(location) if location.endswith(".zarr") else pd.read_csv(location)
    criteria = _present(folder, "event_criteria")
    if "events" in parts and criteria:
        with open(criteria, encoding="utf-8") as handle:
            parts["top_k"] = json.load(handle).get("top_k")
    return StudyProducts(name=name, ensemble=store.open_ensemble(folder), **parts)


def compare_studies(
    *,
    studies: Sequence[str],
    baseline: str,
    spec_json: str,
    table: str,
    summary: str,
    headlines: str,
    figure: str,
    bands_figure: str,
) -> None:
    """Each study against ``baseline``: the findings table (CSV), one plain-language line per
    finding and the headline numbers (Markdown), the forest plot of the relative changes and the
    studies' bands overlaid."""
    from fowt import store
    from fowt.analysis.compare import compare_many
    from fowt.figures.compare import plot_findings, plot_study_bands

    spec = json_arg("--spec-json", spec_json)
    folders = _named_folders(studies)
    if baseline not in folders:
        raise FowtInputError(f"--baseline: {baseline!r} is not one of the studies ({', '.join(folders)})")
    groups = list(setting(spec, "findings"))
    loaded, excluded = common_trials([study_products(name, folder, groups) for name, folder in folders.items()])
    result = compare_many(
        loaded, baseline,
        return_periods=[float(p) for p in setting(spec, "return_periods")],
        n_boot=int(setting(spec, "n_boot")),
        confidence=float(setting(spec, "confidence")),
        tolerance=float(setting(spec, "tolerance")),
        seed=int(setting(spec, "seed")),
        stride=int(setting(spec, "stride")),
    )
    result = result[result["group"].isin(groups)].reset_index(drop=True)
    n_trials = int(loaded[0].ensemble.sizes["trial"])
    store.write_text_atomic(table, result.to_csv(index=False))
    store.write_text_atomic(summary, summary_markdown(result, baseline, excluded))
    loads = {name: _load_row(folder) for name, folder in folders.items()} if "loads" in groups else {}
    store.write_text_atomic(headlines, headlines_markdown(
        result, baseline, dict(setting(spec, "descriptions")), headline_period(setting(spec, "return_periods"), n_trials),
        loads))
    plot_findings(result, figure)
    bands = {name: store.open_product(folder, "bands") for name, folder in folders.items() if _present(folder, "bands")}
    if bands:
        plot_study_bands(bands, bands_figure)
    else:
        note_figure(bands_figure, "No bands to overlay",
                    "The comparison's findings leave out the bands (comparison.findings), so no study computed them.")
    verdicts = result["verdict"].value_counts().to_dict()
    log(f"comparison: {len(result)} findings against {baseline}: "
        + ", ".join(f"{count} {verdict}" for verdict, count in verdicts.items()) + f" -> {Path(table).parent}")


def common_trials(studies: Sequence[Any]) -> tuple[list[Any], dict[str, list[int]]]:
    """The studies restricted to the trials every one of them kept, and each study's diverged
    trials (a study run with ``diverged_trials: exclude`` leaves them out of its ensemble)."""
    import dataclasses

    import numpy as np

    from fowt import store

    diverged = {s.name: sorted(entry["trial"] for entry in store.diverged_trials(s.ensemble.attrs)) for s in studies}
    kept = np.asarray(sorted(set.intersection(*(set(s.ensemble["trial"].values.tolist()) for s in studies))))
    if all(s.ensemble.sizes["trial"] == kept.size for s in studies):
        return list(studies), diverged
    restricted = []
    for s in studies:
        parts: dict[str, Any] = {"ensemble": s.ensemble.sel(trial=kept)}
        if s.extremes is not None and "trial" in s.extremes.dims:
            parts["extremes"] = s.extremes.sel(trial=kept)
        for table in ("events", "verdicts"):  # the events of a trial another study lost go with it
            rows = getattr(s, table)
            if rows is not None and "trial" in rows:
                parts[table] = rows[rows["trial"].isin(kept)].reset_index(drop=True)
        restricted.append(dataclasses.replace(s, **parts))
    log(f"comparison: on the {kept.size} trials every study kept; diverged: "
        + ", ".join(f"{name} {len(trials)}" for name, trials in diverged.items() if trials))
    return restricted, diverged


def summary_markdown(result: Any, baseline: str, diverged: dict[str, list[int]] | None = None) -> str:
    """The findings as Markdown: per study, one line per finding, grouped; first, the trials that
    diverged in some study and were left out of every study's side of the comparison."""
    lines = [f"# The studies against {baseline}", ""]
    lost = {name: trials for name, trials in (diverged or {}).items() if trials}
    if lost:
        lines += ["Trials whose trajectory diverged (left the model's envelope) and are left out of every "
                  "study's side of the comparison: " + "; ".join(
                      f"{name}: {len(trials)} ({', '.join(map(str, trials[:10]))}{', ...' if len(trials) > 10 else ''})"
                      for name, trials in lost.items()) + ".", ""]
    for study, rows in result.groupby("study", sort=False):
        lines += [f"## {study}", ""]
        for group, group_rows in rows.groupby("group", sort=False):
            lines += [f"### {group}", ""] + [f"- {sentence}" for sentence in group_rows["sentence"]] + [""]
    return "\n".join(lines)


def headline_period(return_periods: Sequence[float], n_trials: int) -> float:
    """The return period of the headline return levels: the longest not beyond the trial count."""
    within = [float(p) for p in return_periods if float(p) <= n_trials]
    return max(within) if within else min(float(p) for p in return_periods)


def _load_row(folder: str) -> dict[str, Any] | None:
    """The first load channel's per-trial DELs of a study (loads.zarr): their median and 99th
    percentile across trials (robust where a GEV extrapolation of DELs is not), if made."""
    import numpy as np

    from fowt import store

    location = _present(folder, "loads")
    if location is None:
        return None
    loads = store.open_store(location)
    names = [name for name in loads.data_vars if str(name).endswith("_del") and loads[name].dims == ("trial",)]
    if not names:
        return None
    values = np.asarray(loads[names[0]].values, dtype=np.float64)
    median, high = np.nanpercentile(values, [50, 99])
    return {"variable": str(names[0]), "units": loads[names[0]].attrs.get("units", ""), "median": median, "p99": high}


def _value(number: float, signed: bool = False) -> str:
    if number != number:
        return "\u2013"
    return (f"{number:+.3g}" if signed else f"{number:.3g}").replace("-", "\u2212")


def _cell(row: Any, baseline_value: bool) -> str:
    """A headline cell: the baseline's value, or the study's with its paired change and interval."""
    if baseline_value:
        return f"{_value(row['baseline'])} {'' if row['units'] == '1' else row['units']}".strip()
    change = (f"{_value(row['difference'], True)} [{_value(row['difference_low'], True)}, "
              f"{_value(row['difference_high'], True)}]")
    return f"{_value(row['other'])} ({change}) {row['verdict']}"


def headlines_markdown(result: Any, baseline: str, descriptions: dict[str, str], period: float,
                       loads: dict[str, dict[str, Any] | None]) -> str:
    """The headline numbers of every study in one Markdown table: the baseline's values, then each
    study's values with the paired change from the baseline, its interval and verdict; the median
    and 99th percentile of each study's per-trial DELs of its first load channel when made."""
    heads = [(finding.format(period=f"{period:g}"), words.format(period=f"{period:g}")) for finding, words in HEADLINES]
    columns = ["study", "description", *[words for _, words in heads]]
    load_rows = {name: row for name, row in loads.items() if row}
    if load_rows:
        channel = next(iter(load_rows.values()))["variable"].removesuffix("_del")
        columns.append(f"{channel} DEL, median [99th percentile] over trials")
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    studies = [baseline, *dict.fromkeys(result["study"])]
    for study in studies:
        cells = [f"`{study}`", descriptions.get(study, "")]
        for finding, _ in heads:
            rows = result[(result["finding"] == finding) & (result["study"] == (studies[1] if study == baseline else study))]
            cells.append(_cell(rows.iloc[0], study == baseline) if len(rows) else "\u2013")
        if load_rows:
            row = load_rows.get(study)
            cells.append(f"{_value(row['median'])} [{_value(row['p99'])}] {row['units']}".strip() if row else "\u2013")
        lines.append("| " + " | ".join(cells) + " |")
    note = (f"Changes are the study minus {baseline} on the same trials, with {result.attrs.get('confidence', 0.95):.0%} "
            "paired bootstrap intervals; the verdict is docs/comparison.md's rule.")
    return "\n".join(lines) + "\n\n" + note + "\n"


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}: generated by the pipeline, do not edit -->", f"<!-- /{name} -->"


def replace_generated(text: str, name: str, block: str) -> str:
    """``text`` with the lines between the ``name`` markers replaced by ``block``."""
    begin, end = _markers(name)
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        raise FowtInputError(f"--marker: the document needs one {begin!r} line and one {end!r} line after it")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{block.strip()}\n{end}{tail}"


def insert_table(*, table: str, document: str, marker: str) -> None:
    """Copy a generated Markdown table (e.g. comparison/headlines.md) into a document, between its markers."""
    try:
        block = Path(table).read_text(encoding="utf-8")
        text = Path(document).read_text(encoding="utf-8")
    except OSError as exc:
        raise FowtInputError(f"insert-table: cannot read {exc.filename} ({exc.strerror})") from None
    from fowt import store

    store.write_text_atomic(document, replace_generated(text, marker, block))
    log(f"insert-table: {table} -> {document} ({marker})")
