"""The K_d sweep figure: the rotor-speed spread against the derivative gain, with the paper's best gain."""

from __future__ import annotations

import numpy as np
import xarray as xr

from fowt.analysis.kd_sweep import PAPER_BEST_KD, PAPER_BEST_STD_RPM
from fowt.errors import FowtInputError
from fowt.figures import style as plotting


def plot_kd_sweep(ds: xr.Dataset, path: str, *, title: str | None = None) -> str:
    """Std of the rotor speed versus K_d, our minimum marked, the paper's K_d shown for reference."""
    if "rotor_speed_std" not in ds or "kd" not in ds.coords:
        raise FowtInputError("plot_kd_sweep: the dataset has no rotor_speed_std(kd); pass run_kd_sweep's result")
    ds = ds.compute()  # a product opened lazily from a store is small
    kd = np.asarray(ds["kd"].values)
    std = np.asarray(ds["rotor_speed_std"].values)
    best = int(ds.attrs.get("best_index", int(np.nanargmin(std))))
    units = ds["rotor_speed_std"].attrs.get("units", "rpm")
    with plotting.style():
        fig, (ax,) = plotting.new_figure(1, panel_size=(6.0, 3.4))
        ax.plot(kd, std, color=plotting.CYCLE[0], marker="o", markersize=2.5, linewidth=0.9, label="this sweep")
        ax.plot(kd[best], std[best], marker="*", markersize=11, color=plotting.COLORS["maximum"], linestyle="none",
                label=f"minimum: {std[best]:.4f} {units} at K_d = {kd[best]:.4f}")
        paper_kd = ds.attrs.get("paper_best_kd", PAPER_BEST_KD)
        paper_std = ds.attrs.get("paper_best_std_rpm", PAPER_BEST_STD_RPM)
        ax.axvline(paper_kd, color=plotting.COLORS["reference"], linestyle="--", linewidth=0.9,
                   label=f"paper: minimum {paper_std:.4f} rpm at K_d = {paper_kd:.4f} (their wind)")
        ax.set_xlabel(plotting.label(ds["kd"].attrs, "kd"))
        ax.set_ylabel(plotting.label({"long_name": "std of rotor speed", "units": units}))
        ax.legend(loc="best")
        seed = ds.attrs.get("root_seed")
        duration = ds.attrs.get("duration_s")
        heading = title or (
            "K_d tuning: rotor-speed standard deviation versus derivative gain\n"
            f"one {duration:g} s run per K_d on our own wind and wave realisation"
            + (f" (root seed {seed})" if seed is not None else "")
            + ";\nthe paper's minimum came from the authors' TurbSim wind, so the location of ours differs"
        ) if duration is not None else "K_d tuning: rotor-speed standard deviation versus derivative gain"
        ax.set_title(heading, fontsize=8)
        plotting.save_figure(fig, path)
    return str(path)
