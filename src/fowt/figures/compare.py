"""The figure of :mod:`fowt.compare`: each statistic's relative difference between two studies."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from fowt.analysis.compare import STATISTICS
from fowt.figures.style import COLORS, new_figure, save_figure, style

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
