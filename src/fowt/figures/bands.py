"""The band figures (MODEL.md §10): per-variable percentile bands, median and envelope, optionally a trajectory."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import xarray as xr

from fowt.analysis.bands import band_variables
from fowt.analysis.blocks import TIME_DIM, TRIAL_DIM
from fowt.errors import FowtInputError
from fowt.figures import style as plotting


def _percentile_row(bands: xr.Dataset, name: str, p: float) -> np.ndarray | None:
    levels = np.asarray(bands["percentile"].values, dtype=float)
    hit = np.flatnonzero(np.isclose(levels, p, rtol=0.0, atol=1e-9))
    if hit.size == 0:
        return None
    return np.asarray(bands[name].isel(percentile=int(hit[0])).values)


def _trajectory_series(trajectory: xr.Dataset | None, name: str) -> xr.DataArray | None:
    if trajectory is None or name not in trajectory:
        return None
    da = trajectory[name]
    if TRIAL_DIM in da.dims:
        if da.sizes[TRIAL_DIM] != 1:
            raise FowtInputError("trajectory: give one trial (its trial dim has more than one entry)")
        da = da.isel({TRIAL_DIM: 0})
    if da.dims != (TIME_DIM,):
        raise FowtInputError(f"trajectory: variable {name!r} must have the single dim 'time', not {da.dims}")
    return da


def plot_bands(
    bands: xr.Dataset,
    path: str,
    *,
    variables: Sequence[str] | None = None,
    trajectory: xr.Dataset | None = None,
    trajectory_label: str = "trajectory",
    outer: tuple[float, float] = (12.5, 87.5),
    inner: tuple[float, float] = (37.5, 62.5),
    title: str | None = None,
    ncols: int | None = None,
) -> str:
    """The paper-style band figure: one panel per variable on a shared time axis.

    Each panel shades the ``outer`` (default 12.5–87.5 %) and ``inner`` (37.5–62.5 %) bands,
    draws the median and the min/max envelope across trials, and optionally one ``trajectory``
    (a Dataset with the same variables over ``time``, e.g. an event trial) on top. Bands whose
    percentiles are not in ``bands`` are left out. Returns ``path``.
    """
    bands = bands.compute()  # a product opened lazily from a store is small
    names = band_variables(bands) if variables is None else list(variables)
    missing = [n for n in names if n not in band_variables(bands)]
    if missing:
        raise FowtInputError(f"plot_bands: {missing[0]!r} is not a band variable of the dataset")
    time = np.asarray(bands[TIME_DIM].values)
    time_label = plotting.label(bands[TIME_DIM].attrs, "time", units=bands[TIME_DIM].attrs.get("units", "s"))

    with plotting.style():
        fig, axes = plotting.new_figure(
            len(names), ncols=ncols, sharex=True, panel_size=(4.0, 1.9), xlabel=time_label
        )
        handles: dict[str, Any] = {}
        for ax, name in zip(axes, names):
            da = bands[name]
            for (lo, hi), color, alpha, tag in (
                (outer, plotting.COLORS["band_outer"], 0.6, "outer"),
                (inner, plotting.COLORS["band_inner"], 0.55, "inner"),
            ):
                low, high = _percentile_row(bands, name, lo), _percentile_row(bands, name, hi)
                if low is not None and high is not None:
                    h = ax.fill_between(time, low, high, color=color, alpha=alpha, linewidth=0)
                    handles.setdefault(f"{lo:g}–{hi:g} %", h)
            median = _percentile_row(bands, name, 50.0)
            if median is not None:
                (h,) = ax.plot(time, median, color=plotting.COLORS["median"], linewidth=0.8)
                handles.setdefault("median", h)
            for suffix in ("min", "max"):
                env = f"{name}_{suffix}"
                if env in bands:
                    (h,) = ax.plot(time, bands[env].values, color=plotting.COLORS["envelope"], linewidth=0.5)
                    handles.setdefault("min / max", h)
            series = _trajectory_series(trajectory, name)
            if series is not None:
                (h,) = ax.plot(
                    np.asarray(series[TIME_DIM].values), series.values, color=plotting.COLORS["trajectory"],
                    linewidth=0.5, alpha=0.85,
                )
                handles.setdefault(trajectory_label, h)
            ax.set_ylabel(plotting.label({"units": da.attrs.get("units")}, name), fontsize=7.5)
            ax.set_title(plotting.channel_title(name))
            if time.size > 1:
                ax.set_xlim(time[0], time[-1])
        n_trials = bands.attrs.get("n_trials")
        heading = title or "Ensemble percentile bands across trials" + (f" (n = {n_trials})" if n_trials else "")
        fig.suptitle(heading)
        if handles:
            fig.legend(list(handles.values()), list(handles.keys()), loc="outside right upper")
        plotting.add_channel_notes(fig, names)
        plotting.save_figure(fig, path)
    return str(path)
