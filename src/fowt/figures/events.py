"""Static figures of the rare-event analysis (the paper's event, FFT, re-run and heave–pitch figures).

Every function builds a :class:`matplotlib.figure.Figure` through :mod:`fowt.plotting` (Agg, no
pyplot, the project style) and writes it atomically with :func:`fowt.figures.style.save_figure`;
each returns the path written. What each figure shows is listed in ``docs/events.md``.

- :func:`plot_event`: the nine channels of the paper's event figures (wind, wave elevation,
  surge, surge rate, heave, heave rate, pitch, pitch rate, pitch acceleration; wind-drop events
  add rotor speed and blade pitch) of one trial over the ensemble's 12.5–87.5 % and
  37.5–62.5 % bands, median and min/max envelope (:func:`fowt.analysis.bands.compute_bands` layout), the
  event window shaded; the title says when the event is cut by the record's start or end.
- :func:`plot_spectra`: the normalised |FFT| of the waves and of the wind, calm (blue) against
  anomalous (red) window (:func:`fowt.analysis.spectra.event_spectra`).
- :func:`plot_reruns`: the pitch-rate envelope of the same-wind and the same-waves re-runs (their
  spread as bands, the limiting cases dashed) against the original over the window with context,
  the raw signals on demand, and the shares with intervals (:func:`fowt.analysis.reruns.verdict`);
  the title says when the window is cut by the record's start or end.
- :func:`plot_heave_pitch`: the binned scatter(s) with percentile bands and Pearson r, and the
  conditional PDFs (:mod:`fowt.heave_pitch`).
- :func:`plot_gev`: the per-trial extremes' histogram with the fitted GEV density, and the
  return-level plot with bootstrap intervals (:func:`fowt.analysis.extremes.fit_gev`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from fowt.analysis.events import event_record_edges, moving_rms, record_edges, truncation_note
from fowt.errors import FowtInputError
from fowt.figures import style as plotting
from fowt.variables import PAPER_EVENT_CHANNELS

EVENT_VARIABLES: tuple[str, ...] = PAPER_EVENT_CHANNELS
WIND_DROP_EXTRA: tuple[str, ...] = ("rotor_speed", "blade_pitch")
#: The re-runs figure's columns: the random family and its limiting case, per frozen input.
RERUN_COLUMNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("same wind, new waves", ("same_wind_new_waves", "same_wind_still_water")),
    ("same waves, new wind", ("same_waves_new_wind", "same_waves_constant_wind")),
)
FAMILY_TITLES: dict[str, str] = {
    "same_wind_new_waves": "same wind, new waves",
    "same_wind_still_water": "same wind, still water",
    "same_waves_new_wind": "same waves, new wind",
    "same_waves_constant_wind": "same waves, constant wind",
}
WINDOW_COLOR = "#fdd49e"


def _one_trajectory(ds: xr.Dataset, what: str) -> xr.Dataset:
    for dim in ("trial", "realization"):
        if dim in ds.dims:
            if ds.sizes[dim] != 1:
                raise FowtInputError(f"{what}: give one trajectory (its {dim} dim has {ds.sizes[dim]} entries)")
            ds = ds.isel({dim: 0})
    if "time" not in ds.dims:
        raise FowtInputError(f"{what}: has no 'time' dimension")
    return ds


def _percentile_row(bands: xr.Dataset, name: str, p: float) -> np.ndarray | None:
    levels = np.asarray(bands["percentile"].values, dtype=float)
    hit = np.flatnonzero(np.isclose(levels, p, rtol=0.0, atol=1e-9))
    return None if hit.size == 0 else np.asarray(bands[name].isel(percentile=int(hit[0])).values)


def _get(event: Any, key: str, default: Any = None) -> Any:
    try:
        return event[key]
    except (KeyError, IndexError, TypeError):
        return default


def plot_event(
    ensemble_trial: xr.Dataset,
    bands: xr.Dataset | None,
    event: Mapping[str, Any],
    path: str,
    *,
    variables: Sequence[str] | None = None,
    outer: tuple[float, float] = (12.5, 87.5),
    inner: tuple[float, float] = (37.5, 62.5),
    title: str | None = None,
) -> str:
    """One trial's channels over the ensemble bands, the event window ``[start_s, end_s]`` shaded.

    The title says when the event is cut by the record's start or end (the event's
    ``starts_at_record_start`` / ``ends_at_record_end``, or its window against the trajectory's
    time axis): its duration is then a lower bound.
    """
    traj = _one_trajectory(ensemble_trial, "event trajectory")
    if variables is None:
        names = list(EVENT_VARIABLES)
        if _get(event, "category") == "wind_drop_surge":
            names += list(WIND_DROP_EXTRA)
        names = [n for n in names if n in traj.data_vars]
    else:
        names = list(variables)
        for n in names:
            if n not in traj.data_vars:
                raise FowtInputError(f"plot_event: {n!r} is not a variable of the trajectory")
    if not names:
        raise FowtInputError("plot_event: the trajectory has none of the event channels")
    bands = bands.compute() if bands is not None else None
    t = np.asarray(traj["time"].values, dtype=float)
    start, end = float(_get(event, "start_s", np.nan)), float(_get(event, "end_s", np.nan))
    with plotting.style():
        fig, axes = plotting.new_figure(len(names), ncols=3 if len(names) > 8 else None, sharex=True,
                                        panel_size=(3.8, 1.9), xlabel="time [s]")
        handles: dict[str, Any] = {}
        for ax, name in zip(axes, names):
            if np.isfinite(start) and np.isfinite(end):
                h = ax.axvspan(start, end, color=WINDOW_COLOR, alpha=0.5, linewidth=0, zorder=0)
                handles.setdefault("event window", h)
            if bands is not None and name in bands.data_vars and "percentile" in bands[name].dims:
                bt = np.asarray(bands["time"].values, dtype=float)
                for (lo, hi), color, alpha, tag in (
                    (outer, plotting.COLORS["band_outer"], 0.6, f"{outer[0]:g}–{outer[1]:g} %"),
                    (inner, plotting.COLORS["band_inner"], 0.55, f"{inner[0]:g}–{inner[1]:g} %"),
                ):
                    low, high = _percentile_row(bands, name, lo), _percentile_row(bands, name, hi)
                    if low is not None and high is not None:
                        handles.setdefault(tag, ax.fill_between(bt, low, high, color=color, alpha=alpha, linewidth=0))
                median = _percentile_row(bands, name, 50.0)
                if median is not None:
                    (h,) = ax.plot(bt, median, color=plotting.COLORS["median"], linewidth=0.6)
                    handles.setdefault("median", h)
                for suffix in ("min", "max"):
                    if f"{name}_{suffix}" in bands:
                        (h,) = ax.plot(bt, bands[f"{name}_{suffix}"].values, color=plotting.COLORS["envelope"],
                                       linewidth=0.5)
                        handles.setdefault("min / max", h)
            (h,) = ax.plot(t, traj[name].values, color=plotting.COLORS["trajectory"], linewidth=0.5)
            handles.setdefault(f"trial {_get(event, 'trial', '')}", h)
            attrs = traj[name].attrs
            ax.set_title(plotting.channel_title(name))
            ax.set_ylabel(plotting.label({"units": attrs.get("units")}, name), fontsize=7.5)
            if t.size > 1:
                ax.set_xlim(t[0], t[-1])
        category = _get(event, "category", "event")
        score = _get(event, "score")
        heading = title or (
            f"Trial {_get(event, 'trial', '?')}: {category} {start:g}–{end:g} s"
            + (f" (score {float(score):.3g})" if score is not None and np.isfinite(float(score)) else "")
        )
        note = truncation_note(*event_record_edges(event, (float(t[0]), float(t[-1]))))
        fig.suptitle(heading + (f"\n{note[:1].upper()}{note[1:]}" if note else ""))
        fig.legend(list(handles.values()), list(handles.keys()), loc="outside right upper")
        plotting.add_channel_notes(fig, names)
        plotting.save_figure(fig, path)
    return str(path)


def plot_spectra(spectra: xr.Dataset, path: str, *, band_hz: tuple[float, float] | None = None,
                 title: str | None = None) -> str:
    """Waves and wind: normalised |FFT| of the calm (blue) and anomalous (red) windows."""
    band = tuple(spectra.attrs.get("band_hz", (0.001, 0.2))) if band_hz is None else band_hz
    f = np.asarray(spectra["frequency"].values, dtype=float)
    sel = (f >= band[0]) & (f <= band[1])
    colors = {"calm": plotting.COLORS["minimum"], "anomalous": plotting.COLORS["maximum"]}
    with plotting.style():
        fig, axes = plotting.new_figure(2, ncols=2, panel_size=(4.2, 2.6))
        for ax, key, name in zip(axes, ("wave", "wind"), ("wave elevation", "hub wind")):
            for window in ("calm", "anomalous"):
                a = float(spectra["window_start_s"].sel(window=window))
                b = float(spectra["window_end_s"].sel(window=window))
                ax.plot(f[sel], spectra[f"{key}_amplitude"].sel(window=window).values[sel], color=colors[window],
                        linewidth=0.8, label=f"{window} {a:g}–{b:g} s")
            r = float(spectra[f"{key}_spectral_correlation"])
            ax.set_title(f"{name} (r = {r:.2f})")
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel("normalised |FFT|")
            ax.set_xlim(band[0], band[1])
            ax.legend(loc="upper right")
        fig.suptitle(title or f"Trial {spectra.attrs.get('trial', '?')}: spectra of the anomalous and a calm window")
        plotting.save_figure(fig, path)
    return str(path)


def _family_rows(ds: xr.Dataset | None, name: str, time_s: np.ndarray, center: float, half_width: int | None) -> np.ndarray:
    """A family's ``name`` per member on ``time_s`` (rows), as its envelope when ``half_width`` is given."""
    if ds is None:
        return np.empty((0, time_s.size))
    members = [ds.isel(realization=i) for i in range(ds.sizes["realization"])] if "realization" in ds.dims else [ds]
    rows = np.stack([np.interp(time_s, m["time"].values, m[name].values) for m in members])
    return moving_rms(rows - center, half_width) if half_width is not None else rows


def _spread_panel(ax: Any, time_s: np.ndarray, runs: np.ndarray, limit: np.ndarray, original: np.ndarray,
                  color: str, limit_label: str) -> None:
    if runs.shape[0]:
        for (lo, hi), alpha in (((5, 95), 0.25), ((25, 75), 0.45)):
            ax.fill_between(time_s, *np.percentile(runs, [lo, hi], axis=0), color=color, alpha=alpha, linewidth=0,
                            label=f"re-runs {lo}–{hi} %")
        ax.plot(time_s, np.median(runs, axis=0), color=color, linewidth=0.8, label="re-runs median")
    if limit.shape[0]:
        ax.plot(time_s, limit[0], color=color, linewidth=0.8, linestyle="--", label=limit_label)
    ax.plot(time_s, original, color="black", linewidth=1.0, label="original")


def plot_reruns(
    original: xr.Dataset,
    reruns: Mapping[str, xr.Dataset],
    window: tuple[float, float],
    path: str,
    *,
    attribution: Mapping[str, Any] | None = None,
    variable: str = "pitch_rate",
    raw: Sequence[str] = (),
    margin_s: float | None = None,
    title: str | None = None,
) -> str:
    """What the re-runs share with the original, family by family (same wind | same waves).

    Top row: the moving-RMS envelope of ``variable`` (the attribution's envelope window, around
    the original's median) over the window with context: the R re-runs' 5–95 % and 25–75 %
    spread as bands and their median, the limiting case (still water / constant wind) dashed,
    the original as a black line, the window shaded. ``raw``: more rows with those variables'
    raw signals drawn the same way. Each column's legend is below it. With ``attribution``
    (:func:`fowt.analysis.reruns.verdict`'s numbers), a panel across both columns below with each
    measure's shares and intervals, and the label and its reason in the title; without it, the
    title says whether the window is cut by the record's start or end (the reason says so
    otherwise).
    """
    from fowt.figures.attribution import INPUT_STYLE, shares_panel

    orig = _one_trajectory(original, "original")
    columns = [(name, [f for f in families if f in reruns]) for name, families in RERUN_COLUMNS]
    if not any(families for _, families in columns):
        raise FowtInputError("plot_reruns: no re-run family to plot")
    a, b = float(window[0]), float(window[1])
    t = np.asarray(orig["time"].values, dtype=float)
    rule = dict((attribution or {}).get("rule", {}))
    margin = float(margin_s) if margin_s is not None else float(rule.get("context_s", max(100.0, 0.5 * (b - a))))
    shown = (t >= max(t[0], a - margin)) & (t <= min(t[-1], b + margin))
    ts = t[shown]
    half_width = max(0, round(float(rule.get("envelope_window_s", 50.0)) / (2 * float(np.median(np.diff(t))))))
    rows = [(variable, True), *((name, False) for name in raw)]
    row_series = []  # per row: the variable, its envelope's half-width (None: raw), the original's median and curve
    for name, envelope in rows:
        center = float(np.nanmedian(np.asarray(orig[name].values, dtype=float)))
        hw = half_width if envelope else None
        row_series.append((name, hw, center, _family_rows(orig, name, t, center, hw)[0][shown]))
    # The traces share the time axis and the shares panel does not, so the figure is two
    # subfigures: the two columns of traces (each with its legend below it) above the shares panel
    # spanning the full width. A grid cell of its own would leave the panel beside it empty and
    # the trace above it without a time label.
    trace_height = 2.0 * len(rows) + 1.2
    shares_height = max(1.8, 0.45 * len((attribution or {}).get("measures", ())) + 1.2)
    with plotting.style():
        fig = plotting.blank_figure((9.2, trace_height + (shares_height if attribution else 0.0) + 0.5))
        if attribution:
            traces, shares = fig.subfigures(2, 1, height_ratios=(trace_height, shares_height))
            shares_panel(shares.subplots(), attribution)
        else:
            traces = fig
        for column, (heading, families), frozen in zip(traces.subfigures(1, 2), columns, ("wind", "waves")):
            random_family = reruns.get(families[0]) if families else None
            limit_family = reruns.get(families[1]) if len(families) > 1 else None
            limit_label = FAMILY_TITLES.get(families[1], "") if len(families) > 1 else ""
            color = INPUT_STYLE[frozen]["color"]
            axes = column.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
            for ax, (name, hw, center, original_row) in zip(axes, row_series):
                ax.axvspan(a, b, color=WINDOW_COLOR, alpha=0.5, linewidth=0, zorder=0, label="window")
                _spread_panel(ax, ts, _family_rows(random_family, name, t, center, hw)[:, shown],
                              _family_rows(limit_family, name, t, center, hw)[:, shown], original_row, color,
                              limit_label)
                units = orig[name].attrs.get("units")
                long_name = f"{name.replace('_', ' ')} envelope" if hw is not None else name.replace("_", " ")
                ax.set_ylabel(plotting.label({"long_name": long_name, "units": units}), fontsize=7.5)
                ax.set_xlim(ts[0], ts[-1])
            axes[-1].set_xlabel("time [s]")
            n = random_family.sizes.get("realization", 1) if random_family is not None else 0
            column.suptitle(f"{heading} (R = {n})", fontsize=9)
            column.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3)
        heading = title or (f"Trial {next(iter(reruns.values())).attrs.get('event_trial', '?')}: controlled re-runs, "
                            f"window {a:g}–{b:g} s")
        if attribution:
            heading += f"\n{attribution['label']}: {attribution['reason']}"
        elif any(edges := record_edges((a, b), (float(t[0]), float(t[-1])))):
            heading += f"\nThe event is {truncation_note(*edges)}"
        fig.suptitle(heading, fontsize=8)
        plotting.add_channel_notes(fig, [name for name, _ in rows])
        plotting.save_figure(fig, path)
    return str(path)


def _binned_panel(ax: Any, binned: xr.Dataset) -> None:
    x = binned["x_center"].values
    pct = [float(p) for p in binned["percentile"].values]
    for (lo, hi), color, alpha in (((12.5, 87.5), plotting.COLORS["band_outer"], 0.6),
                                   ((37.5, 62.5), plotting.COLORS["band_inner"], 0.55)):
        if lo in pct and hi in pct:
            ax.fill_between(x, binned["y_percentile"].sel(percentile=lo).values,
                            binned["y_percentile"].sel(percentile=hi).values, color=color, alpha=alpha, linewidth=0,
                            label=f"{lo:g}–{hi:g} %", step="mid")
    ax.scatter(x, binned["y_mean"].values, s=6, color=plotting.COLORS["trajectory"], label="bin mean", zorder=3)
    xs, ys = binned.attrs.get("x", "x"), binned.attrs.get("y", "y")
    ax.set_xlabel(plotting.label({"long_name": xs.replace("_", " "), "units": binned.attrs.get("x_units")}))
    ax.set_ylabel(plotting.label({"long_name": f"{ys.replace('_', ' ')} (per bin)", "units": binned.attrs.get("y_units")}))
    ax.set_title(f"{ys} binned by {xs} ({binned.sizes['bin']} bins), r = {binned.attrs.get('pearson_r', float('nan')):.3f}")
    plotting.legend_outside(ax)


def _pdf_panel(ax: Any, pdfs: xr.Dataset, given: str) -> None:
    edges = pdfs["edges"].sel(given=given).values
    response = str(pdfs["response"].sel(given=given).values)
    units = str(pdfs["response_units"].sel(given=given).values)
    colors = {"all": plotting.COLORS["state"], "at_max": plotting.COLORS["maximum"], "at_min": plotting.COLORS["minimum"]}
    names = {"all": "all states", "at_max": f"at {given} maxima", "at_min": f"at {given} minima"}
    pct = [float(p) for p in pdfs["percentile"].values]
    if 12.5 in pct and 87.5 in pct:
        lo = float(pdfs["percentiles"].sel(given=given, kind="all", percentile=12.5))
        hi = float(pdfs["percentiles"].sel(given=given, kind="all", percentile=87.5))
        ax.axvspan(lo, hi, color=plotting.COLORS["band_outer"], alpha=0.35, linewidth=0, label="12.5–87.5 % (all)")
    for kind in ("all", "at_max", "at_min"):
        d = pdfs["density"].sel(given=given, kind=kind).values
        if np.all(np.isfinite(d)):
            ax.stairs(d, edges, color=colors[kind], linewidth=0.9,
                      label=f"{names[kind]} (n = {int(pdfs['count'].sel(given=given, kind=kind))})")
    ov = float(pdfs["overlap"].sel(given=given, pair="at_max~at_min"))
    ax.set_title(f"{response} at extreme {given} (overlap max/min {ov:.2f})")
    ax.set_xlabel(plotting.label({"long_name": response.replace("_", " "), "units": units}))
    ax.set_ylabel("PDF")
    plotting.legend_outside(ax)


def plot_heave_pitch(
    binned: xr.Dataset | Sequence[xr.Dataset],
    pdfs: xr.Dataset | None,
    path: str,
    *,
    title: str | None = None,
) -> str:
    """Binned scatter panel(s) (each a :func:`fowt.analysis.heave_pitch.binned_scatter`) and the conditional PDFs."""
    scatters = [binned] if isinstance(binned, xr.Dataset) else list(binned)
    givens = list(pdfs["given"].values) if pdfs is not None else []
    n = len(scatters) + len(givens)
    with plotting.style():
        # each panel's legend sits to its right (off the data), hence the wide panels
        fig, axes = plotting.new_figure(n, ncols=2 if n > 1 else 1, panel_size=(5.6, 3.0))
        for ax, ds in zip(axes, scatters):
            _binned_panel(ax, ds)
        for ax, given in zip(axes[len(scatters):], givens):
            _pdf_panel(ax, pdfs, str(given))
        fig.suptitle(title or "Are heave and pitch anomalies collocated?")
        shown = [name for ds in scatters for name in (ds.attrs.get("x"), ds.attrs.get("y"))] + [str(g) for g in givens]
        plotting.add_channel_notes(fig, shown)
        plotting.save_figure(fig, path)
    return str(path)


def plot_gev(
    extremes: Any,
    fit: Mapping[str, Any],
    path: str,
    *,
    variable: str = "",
    units: str | None = None,
    bins: int = 50,
    title: str | None = None,
) -> str:
    """Histogram of the per-trial extremes with the fitted GEV density; return levels vs N trials."""
    from fowt.analysis.extremes import gev_pdf, return_level

    x = np.asarray(extremes, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        raise FowtInputError("plot_gev: need at least two finite extremes")
    kind = fit["kind"]
    sign = 1.0 if kind == "max" else -1.0
    word = "maxima" if kind == "max" else "minima"
    with plotting.style():
        fig, axes = plotting.new_figure(2, ncols=2, panel_size=(4.2, 2.8))
        ax = axes[0]
        ax.hist(x, bins=bins, density=True, color=plotting.COLORS["maximum" if kind == "max" else "minimum"],
                alpha=0.35, label=f"per-trial {word} (n = {x.size})")
        grid = np.linspace(x.min() - 0.1 * np.ptp(x), x.max() + 0.1 * np.ptp(x), 400)
        ax.plot(grid, gev_pdf(fit, grid), color="black", linewidth=1.0,
                label=f"GEV ξ = {fit['shape_xi']:.3f}, μ = {fit['loc']:.3g}, σ = {fit['scale']:.3g}")
        ax.set_xlabel(plotting.label({"long_name": variable.replace("_", " ") or "value", "units": units}))
        ax.set_ylabel("PDF")
        ax.legend(loc="upper right")
        ax.set_title(f"{plotting.channel_title(variable)} per-trial {word}")
        ax = axes[1]
        ordered = np.sort(sign * x)
        n = ordered.size
        periods_emp = 1.0 / (1.0 - np.arange(1, n + 1) / (n + 1.0))
        ax.scatter(periods_emp, sign * ordered, s=4, color=plotting.COLORS["state"], label="empirical (Weibull)")
        top = max(max(fit["return_periods"]), periods_emp[-1]) * 1.5
        periods = np.logspace(np.log10(1.01), np.log10(top), 200)
        c, loc, scale = fit["shape_c"], sign * fit["loc"], fit["scale"]
        ax.plot(periods, sign * return_level(c, loc, scale, periods), color="black", linewidth=1.0, label="GEV fit")
        rp = np.array(fit["return_periods"])
        levels = np.array([fit["return_levels"][p] for p in fit["return_periods"]])
        ci = np.array([fit["return_level_ci"][p] for p in fit["return_periods"]])
        if np.all(np.isfinite(ci)):
            ax.errorbar(rp, levels, yerr=[levels - ci[:, 0].clip(max=levels), ci[:, 1].clip(min=levels) - levels],
                        fmt="o", color=plotting.COLORS["trajectory"], markersize=3, capsize=2,
                        label=f"{100 * fit['confidence']:g} % bootstrap CI")
        ax.set_xscale("log")
        ax.set_xlabel("return period [trials]")
        ax.set_ylabel(plotting.label({"long_name": "return level", "units": units}))
        ax.set_title("once in N trials")
        ax.legend(loc="best")
        fig.suptitle(title or f"Generalized extreme value fit: {variable} per-trial {word}")
        plotting.add_channel_notes(fig, [variable])
        plotting.save_figure(fig, path)
    return str(path)


__all__ = ["EVENT_VARIABLES", "plot_event", "plot_gev", "plot_heave_pitch", "plot_reruns", "plot_spectra"]
