"""The comparison figures: band statistics of two studies (:func:`plot_comparison`), several studies'
bands overlaid (:func:`plot_study_bands`) and the findings' forest plot (:func:`plot_findings`)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from fowt.analysis.compare import BAND_PERCENTILES, GROUPS, STATISTICS, STUDY_CHANNELS, VERDICTS
from fowt.errors import FowtInputError
from fowt.figures.style import COLORS, CYCLE, label, new_figure, save_figure, style

_STATISTIC_COLORS = {"median": COLORS["median"], "band_width": COLORS["band_inner"], "envelope": COLORS["envelope"]}


def plot_comparison(table: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Dots with paired-bootstrap intervals: the relative differences in percent, per channel and statistic."""
    names = table.attrs.get("studies", ["a", "b"])
    channels = list(dict.fromkeys(table["channel"]))
    with style():
        fig, (ax,) = new_figure(1, panel_size=(7.0, 0.45 * len(channels) + 1.0))
        for k, statistic in enumerate(STATISTICS):
            rows = table[table["statistic"] == statistic].set_index("channel").loc[channels]
            y = np.arange(len(channels)) + (k - 1) * 0.22
            value = 100.0 * rows["relative_difference"].to_numpy()
            err = 100.0 * np.abs(rows[["ci_low", "ci_high"]].to_numpy().T - rows["relative_difference"].to_numpy())
            label = "median shift / band width" if statistic == "median" else statistic.replace("_", " ")
            ax.errorbar(value, y, xerr=err, fmt="o", ms=3.5, capsize=2, color=_STATISTIC_COLORS[statistic], label=label)
        ax.axvline(0.0, color="black", lw=0.6)
        ax.set_yticks(np.arange(len(channels)), [c.replace("_", " ") for c in channels])
        ax.invert_yaxis()
        ax.set_xlabel(f"{names[1]} against {names[0]}: relative difference [%]")
        ax.set_title(f"{names[1]} against {names[0]}: {table.attrs.get('n_trials', '?')} paired trials, "
                     f"{100 * table.attrs.get('confidence', 0.95):.0f} % bootstrap intervals")
        ax.legend(loc="best")
        return save_figure(fig, path)


#: One colour per verdict of :func:`fowt.analysis.compare.compare_studies`.
VERDICT_COLORS: dict[str, str] = dict(zip(VERDICTS, ("#2ca02c", "#ff7f0e", "#d62728")))


def plot_study_bands(bands: Mapping[str, xr.Dataset], path: str | os.PathLike,
                     variables: Sequence[str] = STUDY_CHANNELS) -> Path:
    """Each study's 12.5–87.5 % band (shaded) and median (line) over time, one colour per study, a panel per variable.

    ``bands``: study name → its bands product (``v(percentile, time)``, :mod:`fowt.analysis.bands`).
    """
    if not bands:
        raise FowtInputError("study bands: no study given; give {name: bands dataset}")
    for name, ds in bands.items():
        missing = [v for v in variables if v not in ds or "percentile" not in ds[v].dims]
        if missing:
            raise FowtInputError(f"study bands: {name!r} has no percentile band of {missing[0]!r}")
    with style():
        fig, axes = new_figure(len(variables), ncols=1, panel_size=(7.0, 1.9), sharex=True, xlabel="time [s]")
        for ax, variable in zip(axes, variables):
            for k, (name, ds) in enumerate(bands.items()):
                _draw_band(ax, ds, variable, name, CYCLE[k % len(CYCLE)])
            # the short name: the long CF names do not fit beside a 2-inch panel
            ax.set_ylabel(label({"units": next(iter(bands.values()))[variable].attrs.get("units")}, variable))
        axes[0].legend(loc="upper right", ncols=min(4, 2 * len(bands)))
        axes[0].set_title("12.5\u201387.5 % bands (shaded) and medians across trials, per study")
        return save_figure(fig, path)


def _draw_band(ax: Any, ds: xr.Dataset, variable: str, name: str, color: str) -> None:
    band = ds[variable].load()
    time = np.asarray(ds["time"].values, dtype=np.float64)
    low, median, high = (np.asarray(band.sel(percentile=p, method="nearest").values) for p in BAND_PERCENTILES)
    ax.fill_between(time, low, high, color=color, alpha=0.25, lw=0, label=f"{name} 12.5\u201387.5 %")
    ax.plot(time, median, color=color, lw=1.0, label=f"{name} median")


def plot_findings(table: pd.DataFrame, path: str | os.PathLike) -> Path:
    """A forest plot of :func:`fowt.analysis.compare.compare_studies`' table: per finding (and study) the
    relative difference in percent with its interval, coloured by verdict, grouped, ±tolerance shaded."""
    needed = {"finding", "group", "relative_difference", "relative_low", "relative_high", "verdict", "study"}
    if not needed <= set(table.columns):
        raise FowtInputError(f"findings: the table lacks {sorted(needed - set(table.columns))[0]!r}; "
                             "give compare_studies' or compare_many's table")
    rows = table[np.isfinite(table["relative_difference"].to_numpy(float))].copy()
    if rows.empty:
        raise FowtInputError("findings: no finding has a relative difference to plot")
    rows["_group"] = rows["group"].map({g: i for i, g in enumerate(GROUPS)}).fillna(len(GROUPS))
    rows = rows.sort_values(["_group"], kind="stable").reset_index(drop=True)
    several = rows["study"].nunique() > 1
    labels = [f"{f} ({s})" if several else f for f, s in zip(rows["finding"], rows["study"])]
    tolerance = 100.0 * float(table.attrs.get("tolerance", 0.1))
    with style():
        fig, (ax,) = new_figure(1, panel_size=(7.5, 0.17 * len(rows) + 1.2))
        ax.axvspan(-tolerance, tolerance, color="0.9", lw=0, label=f"\u00b1{tolerance:g} % (tolerance)")
        ax.axvline(0.0, color="black", lw=0.6)
        for verdict, color in VERDICT_COLORS.items():
            _draw_verdict(ax, rows, verdict, color)
        _group_separators(ax, rows)
        ax.set_yticks(np.arange(len(rows)), labels, fontsize=6)
        ax.set_ylim(len(rows) - 0.5, -0.5)
        names = table.attrs.get("studies", [])
        ax.set_xlabel("difference over its scale [%] (|baseline|; band width for medians; 1 for r, \u03be and shares)")
        ax.set_title(f"Findings against {names[0] if names else 'the baseline'}: paired bootstrap intervals")
        ax.legend(loc="lower right")
        return save_figure(fig, path)


def _draw_verdict(ax: Any, rows: pd.DataFrame, verdict: str, color: str) -> None:
    chosen = rows[rows["verdict"] == verdict]
    if chosen.empty:
        return
    value = 100.0 * chosen["relative_difference"].to_numpy(float)
    bounds = 100.0 * chosen[["relative_low", "relative_high"]].to_numpy(float).T
    # a finding without an interval (a count at the top_k cap) is a bare dot
    err = np.where(np.isfinite(bounds), np.abs(bounds - value), 0.0)
    ax.errorbar(value, chosen.index.to_numpy(), xerr=err, fmt="o", ms=3, capsize=1.5, lw=0.8, color=color,
                label=verdict)


def _group_separators(ax: Any, rows: pd.DataFrame) -> None:
    starts = np.flatnonzero(rows["group"].to_numpy() != np.roll(rows["group"].to_numpy(), 1))
    for start in starts:
        if start:
            ax.axhline(start - 0.5, color="0.6", lw=0.5)
        ax.annotate(str(rows["group"].iloc[start]), xy=(0.005, start - 0.45), xycoords=("axes fraction", "data"),
                    ha="left", va="top", fontsize=6.5, color="0.35", style="italic")
