"""The distribution figure: pooled-state PDFs against the PDFs of per-trial maxima and minima."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import xarray as xr

from fowt.analysis.distributions import KINDS, distribution_variables
from fowt.errors import FowtInputError
from fowt.figures import style as plotting

KIND_LABELS: dict[str, str] = {"state": "all states", "max": "per-trial maxima", "min": "per-trial minima"}


KIND_COLORS: dict[str, str] = {
    "state": plotting.COLORS["state"],
    "max": plotting.COLORS["maximum"],
    "min": plotting.COLORS["minimum"],
}


def plot_distributions(
    dist: xr.Dataset,
    path: str,
    *,
    variables: Sequence[str] | None = None,
    kinds: Sequence[str] = KINDS,
    log_density: bool = False,
    title: str | None = None,
    ncols: int | None = None,
) -> str:
    """One panel per variable: histograms (steps) and KDEs (lines) of the states (grey), the
    per-trial maxima (red) and minima (blue). Returns ``path``."""
    dist = dist.compute()  # a product opened lazily from a store is small
    available = distribution_variables(dist)
    names = available if variables is None else list(variables)
    for name in names:
        if name not in available:
            raise FowtInputError(f"plot_distributions: {name!r} is not a variable of the dataset")
    for kind in kinds:
        if kind not in KINDS:
            raise FowtInputError(f"plot_distributions: kind {kind!r} is not one of {', '.join(KINDS)}")

    with plotting.style():
        fig, axes = plotting.new_figure(len(names), ncols=ncols, panel_size=(3.6, 2.3))
        handles: dict[str, Any] = {}
        for ax, name in zip(axes, names):
            source_attrs = dist[f"{name}_hist_edges"].attrs
            for kind in kinds:
                density = np.asarray(dist[f"{name}_hist_density"].sel(kind=kind).values)
                edges = np.asarray(dist[f"{name}_hist_edges"].sel(kind=kind).values)
                color = KIND_COLORS[kind]
                if np.all(np.isfinite(edges)) and np.all(np.isfinite(density)):
                    ax.stairs(density, edges, fill=True, color=color, alpha=0.25, linewidth=0)
                    ax.stairs(density, edges, color=color, linewidth=0.5, alpha=0.8)
                x = np.asarray(dist[f"{name}_kde_x"].sel(kind=kind).values)
                y = np.asarray(dist[f"{name}_kde_density"].sel(kind=kind).values)
                if np.any(np.isfinite(y)):
                    (line,) = ax.plot(x, y, color=color, linewidth=1.0)
                    handles.setdefault(KIND_LABELS[kind], line)
            ax.set_xlabel(plotting.label({"units": source_attrs.get("units")}, name))
            ax.set_ylabel(
                plotting.label({"long_name": "PDF", "units": dist[f"{name}_hist_density"].attrs.get("units")})
            )
            ax.set_title(plotting.channel_title(name))
            if log_density:
                ax.set_yscale("log")
        stride = dist.attrs.get("stride")
        spacing = dist.attrs.get("state_sample_spacing_s")
        n_trials = dist.attrs.get("n_trials")
        detail = []
        if n_trials:
            detail.append(f"{n_trials} trials")
        if spacing is not None:
            detail.append(f"states every {spacing:g} s")
        elif stride:
            detail.append(f"every {stride}th sample")
        heading = title or (
            "PDFs of the states and of the per-trial extremes (steps: histogram, lines: KDE)"
            + (f"\n{', '.join(detail)}" if detail else "")
        )
        fig.suptitle(heading)
        if handles:
            fig.legend(list(handles.values()), list(handles.keys()), loc="outside right upper")
        plotting.add_channel_notes(fig, names)
        plotting.save_figure(fig, path)
    return str(path)
