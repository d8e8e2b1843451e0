"""The tails figure: per score, the CCDF by subset simulation against brute force and a GEV fit,
the wind-or-waves question in the tail, and the typical extreme against the ensemble bands."""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from fowt.analysis.scores import Score, from_extremes
from fowt.figures import style as plotting

SUS_COLOR, BRUTE_COLOR, GEV_COLOR = "#d62728", "#1f77b4", "#2ca02c"
#: Bootstrap refits of the figure's GEV return levels.
GEV_BOOT = 100


def brute_force_values(extremes: xr.Dataset, score: Score) -> np.ndarray | None:
    """The score of every ensemble trial from the extremes store, None when it lacks the variable."""
    names = (f"{score.variable}_max", f"{score.variable}_min")
    if not all(name in extremes for name in names):
        return None
    values = from_extremes(score, extremes[names[0]].values, extremes[names[1]].values)
    return values[np.isfinite(values)]


def _ccdf_panel(ax: Any, one: xr.Dataset, score: Score, brute: np.ndarray | None) -> None:
    from fowt.analysis.tails import brute_force_ccdf

    levels = one["curve_level"].values
    keep = np.isfinite(levels)
    for row in one["curve_run_probability"].values:
        ax.plot(levels[keep], row[keep], color=SUS_COLOR, alpha=0.25, linewidth=0.5)
    ax.fill_between(levels[keep], one["curve_lower"].values[keep], one["curve_upper"].values[keep], color=SUS_COLOR,
                    alpha=0.2, linewidth=0)
    ax.plot(levels[keep], one["curve_probability"].values[keep], color=SUS_COLOR,
            label=f"subset simulation ({one.sizes['run']} runs, 95 %)")
    table = {k: one[k].values for k in ("level", "probability", "lower", "upper")}
    valid = np.isfinite(table["level"])
    ax.errorbar(table["level"][valid], table["probability"][valid],
                yerr=[table["probability"][valid] - table["lower"][valid], table["upper"][valid] - table["probability"][valid]],
                color=SUS_COLOR, marker="o", markersize=3, linestyle="none", capsize=2)
    if brute is not None and brute.size:
        grid = np.linspace(np.min(levels[keep]), np.max(brute) if score.sign > 0 else np.min(brute), 120)
        empirical = brute_force_ccdf(brute, score, grid)
        seen = empirical["count"].to_numpy() > 0
        ax.fill_between(grid[seen], empirical["lower"][seen], empirical["upper"][seen], color=BRUTE_COLOR, alpha=0.2,
                        linewidth=0)
        ax.step(grid[seen], empirical["probability"][seen], where="post", color=BRUTE_COLOR,
                label=f"brute force ({brute.size:,} trials, 95 %)")
        _gev_marks(ax, brute, score, table["probability"][valid])
    if "diverged_probability" in one and float(one["diverged_probability"]) > 0:
        ax.axhspan(float(one["diverged_lower"]), float(one["diverged_upper"]), color="0.5", alpha=0.25, linewidth=0,
                   label=f"P(the trial diverges) = {float(one['diverged_probability']):.2g}")
    ax.set_yscale("log")
    ax.set_xlabel(f"{score.name.replace('_', ' ')} [{score.units}]")
    ax.set_ylabel("P(beyond the level) per trial")
    ax.set_title(f"How rare: {score.describe()}", loc="left")
    ax.legend(loc="upper right" if score.sign > 0 else "upper left", frameon=False)


def _gev_marks(ax: Any, brute: np.ndarray, score: Score, probabilities: np.ndarray) -> None:
    from fowt.analysis.extremes import fit_gev
    from fowt.errors import FowtInputError

    periods = [1.0 / p for p in probabilities if 0 < p < 1]
    try:
        fit = fit_gev(brute, GEV_BOOT, return_periods=periods,
                      kind="min" if score.sense == "min" else "max")
    except FowtInputError:
        return
    levels = np.array([fit["return_levels"][float(p)] for p in periods])
    low = np.array([fit["return_level_ci"][float(p)][0] for p in periods])
    high = np.array([fit["return_level_ci"][float(p)][1] for p in periods])
    y = 1.0 / np.array(periods)
    finite = np.isfinite(low) & np.isfinite(high)
    ax.errorbar(levels, y, xerr=[np.where(finite, np.abs(levels - low), 0), np.where(finite, np.abs(high - levels), 0)],
                color=GEV_COLOR, marker="s", markersize=3, linestyle="none", capsize=2,
                label="GEV of the brute-force maxima (95 %)")


def _attribution_panel(ax: Any, one: xr.Dataset) -> None:
    if "tail_probability" not in one or not np.isfinite(one["tail_probability"].values).any():
        ax.axis("off")
        ax.text(0.5, 0.5, "no wind-or-waves re-runs", ha="center", va="center", transform=ax.transAxes)
        return
    valid = np.isfinite(one["tail_probability"].values)
    labels = [f"P ≈ {p:.0e}\n{v}" for p, v in zip(one["tail_probability"].values[valid], one["tail_verdict"].values[valid])]
    x = np.arange(valid.sum())
    for offset, kept, color in ((-0.12, "wind", "#1f77b4"), (0.12, "waves", "#2ca02c")):
        mean = one[f"tail_p_given_{kept}"].values[valid]
        low, high = (one[f"tail_p_given_{kept}_{end}"].values[valid] for end in ("lower", "upper"))
        ax.errorbar(x + offset, mean, yerr=[mean - low, high - mean], marker="o", linestyle="none", capsize=3,
                    color=color, label=f"its {kept} kept, the other input new")
    ax.axhline(0.5, color="black", linewidth=0.5, linestyle=":")
    ax.set_xticks(x, labels)
    ax.set_xlim(-0.6, len(x) - 0.4)
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("P(the extreme recurs)")
    ax.set_title("Made by the wind, the waves, or both?", loc="left")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.32), frameon=False, ncols=2)


def _typical_panel(ax: Any, one: xr.Dataset, score: Score, bands: xr.Dataset | None) -> None:
    name = f"typical_{score.variable}"
    if name not in one or "time" not in one.coords:
        ax.axis("off")
        return
    t = one["time"].values
    if bands is not None and score.variable in bands and "percentile" in bands[score.variable].dims:
        band = bands[score.variable]
        percentiles = band["percentile"].values
        if {12.5, 87.5, 50.0} <= set(float(p) for p in percentiles):
            ax.fill_between(band["time"].values, band.sel(percentile=12.5).values, band.sel(percentile=87.5).values,
                            color="0.8", linewidth=0, label="ensemble 12.5–87.5 %")
            ax.plot(band["time"].values, band.sel(percentile=50.0).values, color="0.4", linewidth=0.6,
                    label="ensemble median")
    ax.plot(t, one[name].values, color=SUS_COLOR, linewidth=0.8, label="typical extreme (mean conditional input)")
    ax.axhline(float(one["level"].values[np.isfinite(one["level"].values)][-1]), color=SUS_COLOR, linewidth=0.5,
               linestyle="--", label="the last level")
    ax.set_xlabel("time after the spin-up [s]")
    ax.set_ylabel(f"{score.variable.replace('_', ' ')} [{score.units}]")
    ax.set_title("The typical extreme against the ensemble", loc="left")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), frameon=False, ncols=2)


def plot_tails(tails: xr.Dataset, path: Any, *, extremes: xr.Dataset | None = None, bands: xr.Dataset | None = None) -> Any:
    """One row of three panels per score of ``tails`` (tails.zarr)."""
    from fowt.analysis.tail_dataset import score_view, scores_of

    names = scores_of(tails)
    with plotting.style():
        fig, axes = plotting.new_figure(3 * len(names), ncols=3, panel_size=(4.6, 3.4))
        for row, name in enumerate(names):
            score = Score.parse(name)
            one = score_view(tails, name)
            brute = brute_force_values(extremes, score) if extremes is not None else None
            _ccdf_panel(axes[3 * row], one, score, brute)
            _attribution_panel(axes[3 * row + 1], one)
            _typical_panel(axes[3 * row + 2], one, score, bands)
        return plotting.save_figure(fig, path)


__all__ = ["brute_force_values", "plot_tails"]
