"""The dashboard's Bokeh figures, drawn from a :class:`~fowt.dashboard.data.Results`.

- :func:`channel_figure`: one channel's panel, the trial's line over the ensemble's percentile
  bands (:mod:`fowt.dashboard.channels`), median and min/max envelope, all in one source whose
  ``value`` column is the only thing a trial switch replaces; :func:`stack` puts panels in one
  column on a shared time axis;
- :func:`event_window_figure`, :func:`spectra_figure`, :func:`reruns_figure`: an event's window,
  its calm/anomalous spectra and its controlled re-runs;
- :func:`distribution_grid`, :func:`extremes_grid` and :func:`heave_pitch_figure`: the
  distributions tab, with their captions. The per-trial extremes are drawn with hvPlot
  (:mod:`fowt.plot`); the PDF grid stays hand-built Bokeh: the same twelve panels from
  :func:`fowt.plot.distributions` take about six times as long to build (9-16 s against 1.5-1.8 s
  on a loaded 2-core machine), and the trajectory panels' trial switch replaces one column of one
  source per panel.

Figures only: the views (:mod:`fowt.dashboard.views`) put them in Panel panes.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from bokeh.layouts import column, gridplot, row
from bokeh.models import BoxAnnotation, ColumnDataSource, HoverTool, Legend, LegendItem, Line, Range1d, VArea
from bokeh.plotting import figure

from fowt.dashboard.channels import (
    INNER_BAND,
    MEDIAN,
    OUTER_BAND,
    PAPER_CHANNELS,
    band_key,
    channel_label,
    channel_notes,
    ordered_channels,
    percentile_index,
)
from fowt.dashboard.data import Results
from fowt.palette import COLORS
from fowt.variables import CHANNEL_NOTES

PANEL_HEIGHT = 135
#: The trajectory's colour in each study shown side by side: the shown study's, the compared one's.
STUDY_COLORS: tuple[str, str] = (COLORS["trajectory"], "#ff7f0e")
EVENT_PANEL_HEIGHT = 115
TOOLS = "xpan,xbox_zoom,xwheel_zoom,reset,save"


# -- the trajectory panels -------------------------------------------------------------------------


def _panel_figure(x_range: Any, height: int, title: str, *, name: str | None = None) -> Any:
    """A small panel: x-only tools and no toolbar of its own (the grid holding it merges them)."""
    fig = figure(
        height=height,
        sizing_mode="stretch_width",
        x_range=x_range,
        tools=TOOLS,
        toolbar_location=None,
        title=title,
        name=name,
        min_border_left=60,
        min_border_right=10,
        min_border_top=4,
        min_border_bottom=4,
        output_backend="canvas",
    )
    fig.title.text_font_size = "9pt"
    fig.title.text_font_style = "normal"
    fig.yaxis.major_label_text_font_size = "7.5pt"
    fig.xaxis.major_label_text_font_size = "7.5pt"
    fig.grid.grid_line_alpha = 0.35
    return fig


def band_source_data(time: np.ndarray, bands: Mapping[str, np.ndarray] | None, window: tuple[float, float] | None = None) -> dict[str, np.ndarray]:
    """The data of a channel's band source: ``time`` and every band array (float32)."""
    sl = _window_slice(time, window)
    data = {"time": np.asarray(time[sl], dtype=np.float32)}
    for key, values in (bands or {}).items():
        data[key] = np.asarray(values[sl], dtype=np.float32)
    return data


def _window_slice(time: np.ndarray, window: tuple[float, float] | None) -> slice:
    """The samples of ``time`` inside ``window``, and one more on each side (the lines reach its edges)."""
    if window is None:
        return slice(None)
    lo = int(np.searchsorted(time, window[0], side="left"))
    hi = int(np.searchsorted(time, window[1], side="right"))
    return slice(max(0, lo - 1), min(time.size, hi + 1))


def channel_figure(
    results: Results,
    name: str,
    x_range: Any,
    *,
    prefix: str = "",
    height: int = PANEL_HEIGHT,
    window: tuple[float, float] | None = None,
    title: str | None = None,
    trajectory_color: str = COLORS["trajectory"],
    y_range: Any = None,
) -> tuple[Any, Any]:
    """One channel's panel: bands, median, envelope (static) and a trajectory line.

    Everything is in one source named ``{prefix}trajectory-{name}`` (columns ``time``, the band
    columns of :func:`band_source_data` and ``value``, the trial; its ``tags`` hold the trial
    number shown, -1 before any): switching trial replaces the ``value`` column only. Glyphs
    are added without selection/hover variants, which keeps the page small. ``title`` defaults
    to the channel's label; a ``y_range`` shared with another panel puts both on one scale.
    Hovering the trajectory shows its value and the channel's note
    (:data:`fowt.variables.CHANNEL_NOTES`, e.g. what the paper preset stores as the pitch
    acceleration), whole: a title that long would be cut at the panel's edge.
    Returns ``(figure, source)``.
    """
    bands = (results.bands() or {}).get(name)
    fig = _panel_figure(x_range, height, title or results.label(name), name=f"{prefix}figure-{name}")
    if y_range is not None:
        fig.y_range = y_range
    data = band_source_data(results.time, bands, window)
    data["value"] = np.full(data["time"].size, np.nan, dtype=np.float32)
    source = ColumnDataSource(data, name=f"{prefix}trajectory-{name}", tags=[-1])
    for (lo, hi), color, alpha in ((OUTER_BAND, COLORS["band_outer"], 0.6), (INNER_BAND, COLORS["band_inner"], 0.55)):
        if band_key(lo) in data and band_key(hi) in data:
            fig.add_glyph(source, VArea(x="time", y1=band_key(lo), y2=band_key(hi), fill_color=color, fill_alpha=alpha))
    if band_key(MEDIAN) in data:
        fig.add_glyph(source, Line(x="time", y=band_key(MEDIAN), line_color=COLORS["median"], line_width=1.0))
    for env in ("min", "max"):
        if env in data:
            fig.add_glyph(source, Line(x="time", y=env, line_color=COLORS["envelope"], line_width=0.6))
    trajectory = fig.add_glyph(source, Line(x="time", y="value", line_color=trajectory_color, line_width=0.9))
    tooltip = _trajectory_tooltip(results.label(name), CHANNEL_NOTES.get(name))
    fig.add_tools(HoverTool(renderers=[trajectory], tooltips=tooltip, mode="vline"))
    return fig, source


def _trajectory_tooltip(label: str, note: str | None) -> str:
    """The HTML of a trajectory panel's tooltip: the value at the time, and the channel's note
    wrapped to the tooltip's width."""
    lines = [f"<div><b>{html.escape(label)}</b>: @value{{0.[000]}} at @time{{0.0}} s</div>"]
    if note:
        lines.append(f'<div style="color:#444;margin-top:3px">{html.escape(note)}</div>')
    return f'<div style="max-width:340px;white-space:normal;font-size:11px">{"".join(lines)}</div>'


def legend_html(results: Results, trial_label: str | Sequence[tuple[str, str]] = "trial") -> str:
    """The bands' legend as one line of HTML (drawn once above the stack, not in every panel).

    ``trial_label``: the trajectory's label, or ``(label, colour)`` pairs when several
    trajectories are drawn (one per study).
    """
    bands = results.bands() or {}
    present = set().union(*(set(v) for v in bands.values())) if bands else set()

    def swatch(color: str, label: str, line: bool = False) -> str:
        shape = "height:2px;margin-bottom:3px" if line else "height:10px"
        return (
            f'<span style="display:inline-block;width:18px;{shape};background:{color};vertical-align:middle"></span>'
            f'<span style="margin:0 14px 0 4px">{label}</span>'
        )

    items = []
    if {band_key(p) for p in OUTER_BAND} <= present:
        items.append(swatch(COLORS["band_outer"], "12.5–87.5 %"))
    if {band_key(p) for p in INNER_BAND} <= present:
        items.append(swatch(COLORS["band_inner"], "37.5–62.5 %"))
    if band_key(MEDIAN) in present:
        items.append(swatch(COLORS["median"], "median", line=True))
    if {"min", "max"} & present:
        items.append(swatch(COLORS["envelope"], "min / max over trials", line=True))
    lines = [(trial_label, COLORS["trajectory"])] if isinstance(trial_label, str) else list(trial_label)
    items += [swatch(color, label, line=True) for label, color in lines]
    return '<div style="font-size:12px">' + "".join(items) + _notes_html(results.channels) + "</div>"


def _notes_html(names: Sequence[str]) -> str:
    """The notes of the channels ``names`` as a line of small print (empty if none has one)."""
    notes = channel_notes(names)
    if not notes:
        return ""
    return '<div style="font-size:11px;color:#555;margin-top:4px">' + " · ".join(map(html.escape, notes)) + "</div>"


def stack(figures: Sequence[Any], time_label: str = "time [s]") -> Any:
    """Figures in one column with one toolbar; only the last shows the time axis labels."""
    return stack_rows([[f] for f in figures], time_label)


def stack_rows(rows: Sequence[Sequence[Any]], time_label: str = "time [s]") -> Any:
    """Rows of figures (None: an empty cell) on one time axis with one toolbar; only the
    last row shows the time axis labels."""
    for i, figures in enumerate(rows):
        last = i == len(rows) - 1
        for fig in figures:
            if fig is None:
                continue
            fig.xaxis.major_label_text_font_size = "7.5pt" if last else "0pt"
            fig.xaxis.axis_label = time_label if last else None
            fig.min_border_bottom = 30 if last else 4
    return gridplot(
        [list(figures) for figures in rows], merge_tools=True, toolbar_location="right", sizing_mode="stretch_width"
    )


def time_axis_label(results: Results) -> str:
    units = results.time_attrs.get("units", "s")
    return f"time [{units}]"


# -- an event: its window, spectra and re-runs -----------------------------------------------------

FAMILY_COLORS: dict[str, str] = {
    "original": "#2ca02c",
    "same_wind_new_waves": "#1f77b4",
    "same_wind_still_water": "#17becf",
    "same_waves_new_wind": "#ff7f0e",
    "same_waves_constant_wind": "#bcbd22",
}
RERUN_CHANNELS: tuple[str, ...] = ("pitch_rate", "pitch", "surge", "heave", "wind_speed", "wave_elevation")


def _region_box(region: tuple[float, float] | None) -> Any:
    if region is None or not region[1] > region[0]:
        return None
    return BoxAnnotation(left=region[0], right=region[1], fill_color="#fdae6b", fill_alpha=0.18, line_alpha=0)


def spectra_figure(spectra: Any) -> Any:
    """Wind and wave amplitude spectra of the anomalous (red) and calm (blue) windows, side by side."""
    band = spectra.attrs.get("band_hz", (0.001, 0.2))
    try:
        band = (float(band[0]), float(band[1]))
    except (TypeError, ValueError, IndexError):
        band = (0.001, 0.2)
    freq = np.asarray(spectra["frequency"].values, dtype=float)
    windows = [str(w) for w in np.asarray(spectra["window"].values)]
    figures = []
    for name, title in (("wind_amplitude", "wind"), ("wave_amplitude", "wave elevation")):
        if name not in spectra:
            continue
        fig = _panel_figure(Range1d(*band), 240, f"{title}: normalised |FFT|", name=f"spectrum-{name}")
        fig.xaxis.axis_label = "frequency [Hz]"
        fig.min_border_bottom = 30
        values = {w: np.asarray(spectra[name].sel(window=w).values, dtype=float) for w in windows}
        # stores that stack events on a common (outer-joined) frequency grid hold NaN off each
        # event's own grid: keep the frequencies where this event has values
        keep = np.isfinite(freq) & np.any([np.isfinite(v) for v in values.values()], axis=0)
        data = {"f": freq[keep], **{w: v[keep] for w, v in values.items()}}
        source = ColumnDataSource(data, name=f"spectrum-{name}-source")
        items = []
        for w in windows:
            color = COLORS["trajectory"] if w == "anomalous" else COLORS["minimum"]
            label = w
            if "window_start_s" in spectra and "window_end_s" in spectra:
                label += f" ({float(spectra['window_start_s'].sel(window=w)):g}–{float(spectra['window_end_s'].sel(window=w)):g} s)"
            renderer = fig.add_glyph(source, Line(x="f", y=w, line_color=color, line_width=1.2))
            items.append(LegendItem(label=label, renderers=[renderer]))
        fig.add_layout(Legend(items=items, location="top_right", label_text_font_size="7.5pt", background_fill_alpha=0.7))
        figures.append(fig)
    if not figures:
        raise KeyError("no wind_amplitude or wave_amplitude variable")
    return gridplot([figures], merge_tools=True, toolbar_location="right", sizing_mode="stretch_width")


def _families(reruns: Any) -> list[str]:
    return [str(f) for f in np.asarray(reruns["family"].values).ravel()]


def _envelope_panel(fig: Any, time: np.ndarray, runs: np.ndarray, limit: np.ndarray | None, color: str,
                    family: str, limit_name: str) -> list[Any]:
    """The re-runs' 5–95 % band and median, and the limiting case dashed; the legend items."""
    items = []
    if runs.shape[0]:
        low, median, high = np.percentile(runs, [5, 50, 95], axis=0).astype(np.float32)
        source = ColumnDataSource({"time": time.astype(np.float32), "low": low, "median": median, "high": high},
                                  name=f"rerun-envelope-{family}")
        band = fig.add_glyph(source, VArea(x="time", y1="low", y2="high", fill_color=color, fill_alpha=0.3))
        line = fig.add_glyph(source, Line(x="time", y="median", line_color=color, line_width=1.2))
        items += [LegendItem(label=f"{family.replace('_', ' ')}: 5–95 % and median (R = {runs.shape[0]})",
                             renderers=[band, line])]
    if limit is not None:
        source = ColumnDataSource({"time": time.astype(np.float32), "value": limit.astype(np.float32)},
                                  name=f"rerun-envelope-{limit_name}")
        r = fig.add_glyph(source, Line(x="time", y="value", line_color=color, line_width=1.0, line_dash="dashed"))
        items.append(LegendItem(label=limit_name.replace("_", " "), renderers=[r]))
    return items


def reruns_figure(
    results: Results, reruns: Any, trial: int, window: tuple[float, float], region: tuple[float, float] | None,
    *, raw: bool = False,
) -> Any:
    """What the re-runs share with the stored trajectory over the event's window.

    One panel per frozen input (same wind | same waves): the moving-RMS envelope of the re-runs'
    pitch rate (the attribution's envelope window, around the stored trajectory's median), the R
    re-runs' 5–95 % spread as a band with its median, the limiting case (still water / constant
    wind) dashed and the stored trajectory's envelope in black. ``raw``: the raw channels below,
    every re-run a line coloured by family.
    """
    from fowt.analysis.events import moving_rms

    variable = str(reruns.attrs.get("variable", "pitch_rate"))
    if variable not in reruns.data_vars or variable not in results.channels:
        raise KeyError(f"no {variable} over (run, time)")
    time_r = np.asarray(reruns["time"].values, dtype=float)
    sl = _window_slice(time_r, window)
    stored = np.interp(time_r, results.time, results.trajectory(trial, [variable])[variable])
    center = float(np.nanmedian(stored))
    half_width = max(0, round(float(reruns.attrs.get("envelope_window_s", 50.0)) / (2 * float(np.median(np.diff(time_r))))))
    values = reruns[variable].transpose("run", "time").values.astype(float)
    families = np.asarray(_families(reruns))
    x_range = Range1d(*window, bounds=window)
    figures = []
    for frozen, (random_family, limit_family) in (("wind", ("same_wind_new_waves", "same_wind_still_water")),
                                                   ("waves", ("same_waves_new_wind", "same_waves_constant_wind"))):
        fig = _panel_figure(x_range, EVENT_PANEL_HEIGHT + 40, f"{variable.replace('_', ' ')} envelope, same {frozen}",
                            name=f"rerun-envelope-same-{frozen}")
        box = _region_box(region)
        if box is not None:
            fig.add_layout(box)
        runs = moving_rms(values[families == random_family] - center, half_width)[:, sl]
        limit = values[families == limit_family]
        color = FAMILY_COLORS[random_family]
        items = _envelope_panel(fig, time_r[sl], runs, moving_rms(limit[0] - center, half_width)[sl] if len(limit) else None,
                                color, random_family, limit_family)
        source = ColumnDataSource({"time": time_r[sl].astype(np.float32),
                                   "value": moving_rms(stored - center, half_width)[sl].astype(np.float32)},
                                  name=f"rerun-envelope-stored-{frozen}")
        items.append(LegendItem(label="stored trajectory", renderers=[
            fig.add_glyph(source, Line(x="time", y="value", line_color="black", line_width=1.6))]))
        fig.add_layout(Legend(items=items, location="top_left", label_text_font_size="7.5pt", background_fill_alpha=0.7))
        figures.append(fig)
    if raw:
        figures += _raw_reruns(results, reruns, trial, window, region, x_range)
    return stack(figures, time_axis_label(results))


def _raw_reruns(results: Results, reruns: Any, trial: int, window: tuple[float, float],
                region: tuple[float, float] | None, x_range: Any) -> list[Any]:
    """The raw channels of every re-run (coloured by family) over the stored trajectory (red)."""
    names = [n for n in RERUN_CHANNELS if n in reruns.data_vars and "time" in reruns[n].dims and n in results.channels]
    time_r = np.asarray(reruns["time"].values, dtype=float)
    sl_r, sl_e = _window_slice(time_r, window), _window_slice(results.time, window)
    stored = results.trajectory(trial, names)
    families = _families(reruns)
    realizations = np.asarray(reruns["realization"].values).ravel() if "realization" in reruns.coords \
        else np.zeros(len(families), dtype=int)
    figures = []
    for name in names:
        fig = _panel_figure(x_range, EVENT_PANEL_HEIGHT, results.label(name), name=f"rerun-figure-{name}")
        box = _region_box(region)
        if box is not None:
            fig.add_layout(box)
        values = reruns[name].transpose("run", "time").values
        for k, family in enumerate(families):
            source = ColumnDataSource(
                {"time": time_r[sl_r].astype(np.float32), "value": np.asarray(values[k, sl_r], dtype=np.float32)},
                name=f"rerun-{name}-{family}-{int(realizations[k])}",
            )
            fig.add_glyph(source, Line(x="time", y="value", line_color=FAMILY_COLORS.get(family, "#9467bd"),
                                       line_width=0.8, line_alpha=0.8))
        source = ColumnDataSource(
            {"time": results.time[sl_e].astype(np.float32), "value": stored[name][sl_e]}, name=f"rerun-stored-{name}"
        )
        fig.add_glyph(source, Line(x="time", y="value", line_color=COLORS["trajectory"], line_width=1.6))
        figures.append(fig)
    return figures


def shares_figure(shares: Mapping[str, float]) -> Any:
    """The event's shares with their intervals (whiskers): same wind, same waves, their
    difference; the limiting cases (still water, constant wind) as crosses."""
    rows = [(key, title) for key, title in (("wind_share", "same wind"), ("waves_share", "same waves"),
                                            ("difference", "difference")) if key in shares]
    if not rows:
        raise KeyError("no shares")
    labels = [title for _, title in rows]
    fig = figure(height=60 + 32 * len(rows), sizing_mode="stretch_width", y_range=labels[::-1],
                 tools="", toolbar_location=None, name="event-shares", x_axis_label="share of the anomaly [1]")
    source = ColumnDataSource({
        "y": labels,
        "estimate": [shares[k] for k, _ in rows],
        "low": [shares.get(f"{k}_low", np.nan) for k, _ in rows],
        "high": [shares.get(f"{k}_high", np.nan) for k, _ in rows],
    }, name="event-shares-source")
    fig.segment(x0="low", x1="high", y0="y", y1="y", source=source, line_color=COLORS["median"], line_width=2)
    fig.scatter(x="estimate", y="y", source=source, size=9, color=COLORS["median"])
    for key, title, color in (("still_water_share", "same wind", FAMILY_COLORS["same_wind_still_water"]),
                              ("constant_wind_share", "same waves", FAMILY_COLORS["same_waves_constant_wind"])):
        if key in shares and title in labels:
            fig.scatter(x=[shares[key]], y=[title], marker="x", size=10, color=color, legend_label=key.replace("_", " "))
    fig.add_layout(BoxAnnotation(left=0, right=0, line_color="black"))
    return fig


def event_window_figure(
    results: Results,
    trial: int,
    window: tuple[float, float],
    channels: Sequence[str] = PAPER_CHANNELS,
    *,
    region: tuple[float, float] | None = None,
) -> Any:
    """The paper's event figure: the nine channels of ``trial`` over ``window`` against the bands,
    with the flagged ``region`` shaded. Sources are named ``event-trajectory-{channel}``."""
    names = [c for c in channels if c in results.channels]
    x_range = Range1d(*window, bounds=window)
    data = results.trajectory(trial, names)
    sl = _window_slice(results.time, window)
    figures = []
    for name in names:
        fig, source = channel_figure(results, name, x_range, prefix="event-", height=EVENT_PANEL_HEIGHT, window=window)
        box = _region_box(region)
        if box is not None:
            fig.add_layout(box)
        source.data["value"] = data[name][sl]
        source.tags = [trial]
        figures.append(fig)
    return stack(figures, time_axis_label(results))


# -- the distributions tab ------------------------------------------------------------------------


def _distribution_channels(dist: Any) -> list[str]:
    """The channels with PDFs in the distributions product ``dist``, in the paper's order."""
    suffix = "_hist_density"
    return ordered_channels([str(n)[: -len(suffix)] for n in dist.data_vars if str(n).endswith(suffix)])


def distribution_caption(dist: Any) -> str:
    n = dist.attrs.get("n_trials")
    spacing = dist.attrs.get("state_sample_spacing_s")
    bits = [f"{n} trials" if n else "", f"states every {spacing:g} s" if spacing else ""]
    detail = ", ".join(b for b in bits if b)
    notes = channel_notes(_distribution_channels(dist))
    return (
        "### PDFs of the states and of the per-trial extremes\n\n"
        "Grey: all states pooled; red: each trial's maximum; blue: each trial's minimum. "
        "Steps: histogram; lines: Gaussian KDE." + (f" ({detail})" if detail else "")
        + "".join(f"\n\n{note}".replace("_", r"\_") for note in notes)  # Q_t is no emphasis
    )


#: colour and legend label of each kind of :data:`fowt.analysis.distributions.KINDS`, in its order
KIND_STYLE: dict[str, tuple[str, str]] = {
    "state": (COLORS["state"], "all states"),
    "max": (COLORS["maximum"], "per-trial maxima"),
    "min": (COLORS["minimum"], "per-trial minima"),
}


def distribution_grid(results: Results, dist: Any, ncols: int = 3) -> Any:
    """One panel per variable: histogram (bars) and KDE (line) of the states, maxima and minima."""
    names = _distribution_channels(dist)
    figures = []
    for i, name in enumerate(names):
        title = channel_label(name, dist[f"{name}_hist_edges"].attrs.get("units"))
        fig = figure(
            height=220, sizing_mode="stretch_width", tools=TOOLS, title=title,
            name=f"pdf-{name}", toolbar_location="right", min_border_left=50,
        )
        fig.toolbar.autohide = True
        fig.title.text_font_size = "9pt"
        fig.yaxis.axis_label = "PDF"
        fig.axis.major_label_text_font_size = "7.5pt"
        for kind, (color, label) in KIND_STYLE.items():
            if kind not in [str(k) for k in dist["kind"].values]:
                continue
            density = np.asarray(dist[f"{name}_hist_density"].sel(kind=kind).values, dtype=float)
            edges = np.asarray(dist[f"{name}_hist_edges"].sel(kind=kind).values, dtype=float)
            if np.all(np.isfinite(edges)) and np.all(np.isfinite(density)):
                fig.quad(
                    left=edges[:-1], right=edges[1:], bottom=0, top=density,
                    fill_color=color, fill_alpha=0.25, line_color=color, line_alpha=0.5, line_width=0.5,
                )
            x = np.asarray(dist[f"{name}_kde_x"].sel(kind=kind).values, dtype=float)
            y = np.asarray(dist[f"{name}_kde_density"].sel(kind=kind).values, dtype=float)
            if np.any(np.isfinite(y)):
                kw = {"legend_label": label} if i == 0 else {}
                fig.line(x="x", y="y", source=ColumnDataSource({"x": x, "y": y}), line_color=color, line_width=1.2, **kw)
        if i == 0 and fig.legend:
            fig.legend.label_text_font_size = "7.5pt"
            fig.legend.background_fill_alpha = 0.6
            fig.legend.padding = 2
        figures.append(fig)
    rows = [row(*figures[k : k + ncols], sizing_mode="stretch_width") for k in range(0, len(figures), ncols)]
    return column(*rows, sizing_mode="stretch_width")


#: The per-trial extremes the distributions tab shows, when the catalog lists them.
EXTREME_PANELS: tuple[tuple[str, str], ...] = (("surge", "max"), ("heave", "min"), ("pitch", "max"))


def extremes_grid(extremes: Any) -> Any:
    """Histograms of the per-trial extremes of :data:`EXTREME_PANELS` with hvPlot
    (:func:`fowt.plot.extremes`), rendered to plain Bokeh models."""
    import holoviews as hv

    from fowt import plot

    panels = [plot.extremes(extremes, name, kind) for name, kind in EXTREME_PANELS if f"{name}_{kind}" in extremes]
    layout = panels[0]
    for panel in panels[1:]:
        layout = layout + panel
    return hv.render(layout.cols(3), backend="bokeh")


def heave_pitch_caption(stats: Any) -> str:
    r = float(stats.attrs.get("pearson_r", float("nan")))
    r_text = "undefined" if not np.isfinite(r) else f"{r:.3f}"
    return (
        f"{stats.attrs.get('x', 'heave')} in {stats.sizes.get('bin', '?')} equal bins; per bin the mean "
        f"{stats.attrs.get('y', 'pitch')} (dots), its median and its 12.5–87.5 % and 37.5–62.5 % bands, from "
        f"{stats.attrs.get('n_samples', '?')} pooled states (every {stats.attrs.get('stride', '?')}th sample of "
        f"every trial). Pearson's r = {r_text}."
    )


def heave_pitch_figure(results: Results, stats: Any) -> Any:
    """The binned scatter: mean pitch per heave bin, with the per-bin percentile bands."""
    x, y = str(stats.attrs.get("x", "heave")), str(stats.attrs.get("y", "pitch"))
    fig = figure(height=380, sizing_mode="stretch_width", tools="pan,box_zoom,wheel_zoom,reset,save", name="heave-pitch")
    fig.xaxis.axis_label = results.label(x)
    fig.yaxis.axis_label = results.label(y)
    data = {
        "x": np.asarray(stats["x_center"].values, dtype=float),
        "mean": np.asarray(stats["y_mean"].values, dtype=float),
        "count": np.asarray(stats["count"].values),
    }
    levels = np.asarray(stats["percentile"].values, dtype=float) if "percentile" in stats.coords else np.empty(0)
    pct = stats["y_percentile"].transpose("percentile", "bin").values if levels.size else None
    for p in (*OUTER_BAND, *INNER_BAND, MEDIAN):
        i = percentile_index(levels, p)
        if i is not None:
            data[band_key(p)] = np.asarray(pct[i], dtype=float)
    source = ColumnDataSource(data, name="heave-pitch-bins")
    for (lo, hi), color, label in ((OUTER_BAND, COLORS["band_outer"], "12.5–87.5 %"), (INNER_BAND, COLORS["band_inner"], "37.5–62.5 %")):
        if band_key(lo) in data and band_key(hi) in data:
            fig.varea(x="x", y1=band_key(lo), y2=band_key(hi), source=source, fill_color=color, fill_alpha=0.5, legend_label=label)
    if band_key(MEDIAN) in data:
        fig.line(x="x", y=band_key(MEDIAN), source=source, line_color=COLORS["median"], legend_label="median")
    dots = fig.scatter(x="x", y="mean", source=source, size=5, color=COLORS["trajectory"], legend_label="mean per bin")
    fig.add_tools(HoverTool(renderers=[dots], tooltips=[(x, "@x{0.0000}"), (f"mean {y}", "@mean{0.0000}"), ("samples", "@count")]))
    fig.legend.label_text_font_size = "7.5pt"
    fig.legend.orientation = "horizontal"
    fig.legend.location = "top_left"
    return fig
