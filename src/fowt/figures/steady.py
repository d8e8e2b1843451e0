"""The steady-state validation figure: surge, heave, pitch and rotor speed of each steady case."""

from __future__ import annotations

import numpy as np
import xarray as xr

from fowt.analysis.steady import TARGET_ROTOR_SPEED_RPM
from fowt.errors import FowtInputError
from fowt.figures import style as plotting

PLOTTED: tuple[str, ...] = ("surge", "heave", "pitch", "rotor_speed")


def plot_steady(ds: xr.Dataset, path: str, *, title: str | None = None) -> str:
    """Surge, heave, pitch and rotor speed versus time for every case, the paper's 12.1 rpm marked.

    Each panel's legend gives the case and its mean over the summary window. Returns ``path``.
    """
    ds = ds.compute()  # a product opened lazily from a store is small
    for name in PLOTTED:
        if name not in ds or "case" not in ds[name].dims:
            raise FowtInputError(f"plot_steady: the dataset has no {name!r}(case, time); pass run_steady's result")
    time = np.asarray(ds["time"].values)
    window = ds.attrs.get("summary_window_s")
    time_label = plotting.label(ds["time"].attrs, "time", units=ds["time"].attrs.get("units", "s"))
    with plotting.style():
        fig, axes = plotting.new_figure(len(PLOTTED), ncols=2, sharex=True, panel_size=(4.6, 2.4), xlabel=time_label)
        for ax, name in zip(axes, PLOTTED):
            for i, case in enumerate(ds["case"].values):
                series = ds[name].sel(case=case)
                label = str(ds["case_label"].sel(case=case).item()) if "case_label" in ds.coords else str(case)
                mean_name = f"{name}_mean"
                if mean_name in ds:
                    units = ds[name].attrs.get("units", "")
                    label += f": mean {float(ds[mean_name].sel(case=case)):.4f} {units}".rstrip()
                ax.plot(time, series.values, color=plotting.CYCLE[i % len(plotting.CYCLE)], linewidth=0.9, label=label)
            if name == "rotor_speed":
                target = float(ds.attrs.get("target_rotor_speed_rpm", TARGET_ROTOR_SPEED_RPM))
                ax.axhline(target, color=plotting.COLORS["reference"], linestyle="--", linewidth=0.9,
                           label=f"paper's target {target:g} rpm")
                # keep the approach readable: the first seconds can swing far from the target
                tail = ds[name].values[:, time >= min(time[-1], 100.0)]
                lo, hi = float(np.nanmin(tail)), float(np.nanmax(tail))
                pad = max(0.05, 0.15 * (hi - lo))
                ax.set_ylim(min(lo, target) - pad, max(hi, target) + pad)
            if window and time.size > 1:
                ax.axvspan(time[-1] - float(window), time[-1], color="0.85", alpha=0.5, linewidth=0)
            ax.set_ylabel(plotting.label({"units": ds[name].attrs.get("units")}, name))
            ax.set_title(plotting.channel_title(name))
            ax.legend(loc="best", fontsize=6.5)
            if time.size > 1:
                ax.set_xlim(time[0], time[-1])
        heading = title or (
            "Steady-state validation: still water, constant wind, fixed blade pitch and generator torque"
            + (f"\n(shaded: the last {float(window):g} s, over which the means are taken)" if window else "")
        )
        fig.suptitle(heading)
        plotting.add_channel_notes(fig, PLOTTED)
        plotting.save_figure(fig, path)
    return str(path)
