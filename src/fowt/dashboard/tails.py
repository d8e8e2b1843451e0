"""The Tails tab: the CCDF by subset simulation, per-level diagnostics, and any stored conditional
sample simulated and drawn against the ensemble's bands.

Data and figures take Datasets and arrays (:func:`ccdf_figure`, :func:`sample_figure`,
:func:`diagnostics_frame`); :class:`TailsView` opens the catalog's ``tails`` product and puts them
in Panel panes. A sample is rebuilt from its stored lineage (bit for bit) and simulated on the
rotor table the tails ran on (the results' content-addressed copy), about a second per sample.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool
from bokeh.plotting import figure

from fowt.dashboard.channels import INNER_BAND, MEDIAN, OUTER_BAND, band_key
from fowt.dashboard.data import Results
from fowt.errors import FowtInputError
from fowt.palette import COLORS

log = logging.getLogger(__name__)
SUS_COLOR, BRUTE_COLOR = "#d62728", "#1f77b4"
#: The per-level columns shown, in order.
DIAGNOSTICS: tuple[str, ...] = ("step", "level", "probability", "lower", "upper", "cov", "cov_spread", "acceptance",
                                "correlation", "gamma", "distinct", "evaluations", "reliable", "note")


def diagnostics_frame(one: Any) -> pd.DataFrame:
    """The per-level table of one score (a :func:`fowt.analysis.tail_dataset.score_view`)."""
    columns = {name: one[name].values for name in DIAGNOSTICS if name in one}
    frame = pd.DataFrame({"step": np.arange(one.sizes["step"]), **columns})
    frame["reliable"] = frame["reliable"].astype(bool)
    return frame


def ccdf_figure(one: Any, score: Any, brute: np.ndarray | None = None) -> Any:
    """P(beyond the level) on a log axis: the runs combined with their interval, the levels, and the
    ensemble's empirical CCDF when ``brute`` (its per-trial scores) is given."""
    from fowt.analysis.tails import brute_force_ccdf

    fig = figure(height=360, sizing_mode="stretch_width", y_axis_type="log", tools="pan,box_zoom,wheel_zoom,reset,save",
                 title=f"P(beyond the level) per trial: {score.describe()}", name="tails-ccdf")
    levels = one["curve_level"].values
    keep = np.isfinite(levels) & (one["curve_probability"].values > 0)
    curve = ColumnDataSource({"level": levels[keep], "p": one["curve_probability"].values[keep],
                              "low": np.maximum(one["curve_lower"].values[keep], 1e-300),
                              "high": one["curve_upper"].values[keep]})
    fig.varea(x="level", y1="low", y2="high", source=curve, fill_color=SUS_COLOR, fill_alpha=0.2,
              legend_label="subset simulation, 95 %")
    fig.line(x="level", y="p", source=curve, color=SUS_COLOR, line_width=2, legend_label="subset simulation")
    table = diagnostics_frame(one)
    points = fig.scatter(x="level", y="probability", source=ColumnDataSource(table[["level", "probability", "cov",
                                                                                    "step"]]),
                         color=SUS_COLOR, size=7, legend_label="levels")
    fig.add_tools(HoverTool(renderers=[points], tooltips=[("level", "@step"), ("value", "@level{0.000}"),
                                                          ("P", "@probability{0.00e0}"), ("CoV", "@cov{0.00}")]))
    if brute is not None and brute.size:
        end = np.max(brute) if score.sign > 0 else np.min(brute)
        grid = np.linspace(float(levels[keep][0]), float(end), 150)
        empirical = brute_force_ccdf(brute, score, grid)
        seen = empirical["count"].to_numpy() > 0
        fig.step(grid[seen], empirical["probability"].to_numpy()[seen], mode="after", color=BRUTE_COLOR, line_width=2,
                 legend_label=f"ensemble, {brute.size:,} trials")
    fig.xaxis.axis_label = f"{score.name.replace('_', ' ')} [{score.units}]"
    fig.yaxis.axis_label = "probability per trial"
    fig.legend.location = "bottom_left" if score.sign > 0 else "bottom_right"
    return fig


def sample_figure(time: np.ndarray, values: np.ndarray, variable: str, units: str, level: float,
                  bands: Mapping[str, np.ndarray] | None = None, title: str = "") -> Any:
    """One simulated sample's channel against the ensemble's bands (when given) and the level."""
    fig = figure(height=300, sizing_mode="stretch_width", tools="xpan,xbox_zoom,xwheel_zoom,reset,save", title=title,
                 name="tails-sample")
    if bands is not None and all(band_key(p) in bands for p in (*OUTER_BAND, MEDIAN)):
        fig.varea(x=time, y1=bands[band_key(OUTER_BAND[0])], y2=bands[band_key(OUTER_BAND[1])],
                  fill_color=COLORS["band_outer"], fill_alpha=0.5, legend_label="ensemble 12.5–87.5 %")
        if all(band_key(p) in bands for p in INNER_BAND):
            fig.varea(x=time, y1=bands[band_key(INNER_BAND[0])], y2=bands[band_key(INNER_BAND[1])],
                      fill_color=COLORS["band_inner"], fill_alpha=0.5, legend_label="37.5–62.5 %")
        fig.line(time, bands[band_key(MEDIAN)], color=COLORS["median"], legend_label="median")
    fig.line(time, values, color=COLORS["trajectory"], line_width=1.5, legend_label="the conditional sample")
    fig.line([float(time[0]), float(time[-1])], [level, level], color=SUS_COLOR, line_dash="dashed", legend_label="its run's threshold")
    fig.xaxis.axis_label = "time after the spin-up [s]"
    fig.yaxis.axis_label = f"{variable.replace('_', ' ')} [{units}]"
    fig.legend.location = "top_left"
    fig.legend.click_policy = "hide"
    return fig


def rotor_for(tails: Any, root: Path) -> Any:
    """The rotor table the tails ran on: the results' copy of that content, else the bundled table of that name."""
    from fowt.model.rotor import bundled_rotor_table, load_rotor_table
    from fowt.model.rotor_sources import BUNDLED_TABLES

    digest = str(tails.attrs.get("rotor_table_sha256", ""))
    copies = sorted((root / "inputs").glob(f"rotor-{digest[:16]}*")) if digest else []
    if copies:
        return load_rotor_table(copies[0])
    label = str(tails.attrs.get("rotor_table", ""))
    for name, table in BUNDLED_TABLES.items():
        if table.sha256 == digest or label.startswith(name):
            return bundled_rotor_table(name)
    raise FowtInputError(f"tails: the rotor table {label!r} is not in {root / 'inputs'}; re-run the tails stage")


def simulate_sample(tails: Any, score: str, sample: int, rotor: Any) -> Any:
    """The trajectory of stored conditional sample ``sample`` of ``score`` (one trial)."""
    import json

    from fowt import spec
    from fowt.analysis.tail_dataset import stored_inputs
    from fowt.analysis.tails import TailModel

    simulation = json.loads(tails.attrs["simulation_spec"])
    model = TailModel(spec.physics_from_dict(simulation["physics"]), spec.environment_from_dict(simulation["environment"]),
                      spec.run_from_dict(simulation["run"]), rotor)
    return model.simulate(stored_inputs(tails, score, sample)[None, :])


class TailsView:
    """The Tails tab, built on its first visit."""

    def __init__(self, results: Results):
        self.results = results
        self.note = pn.pane.Alert("", alert_type="warning", visible=False, name="tails-missing", sizing_mode="stretch_width")
        self.caption = pn.pane.Markdown("", sizing_mode="stretch_width", name="tails-caption")
        self.score_select = pn.widgets.Select(label="Score", options=[], width=220)
        self.ccdf_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width")
        self.table = pn.widgets.Tabulator(pd.DataFrame(), disabled=True, show_index=False, height=230,
                                          sizing_mode="stretch_width", name="tails-diagnostics")
        self.level_select = pn.widgets.Select(label="Level", options={}, width=220)
        self.sample_input = pn.widgets.IntInput(label="Conditional sample", value=0, start=0, width=160)
        self.simulate_button = pn.widgets.Button(label="Simulate it", width=120)
        self.sample_note = pn.pane.Markdown("", sizing_mode="stretch_width", name="tails-sample-note")
        self.sample_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.panel = pn.Column(self.note, self.caption, self.score_select, self.ccdf_pane, self.table,
                               pn.Row(self.level_select, self.sample_input, self.simulate_button), self.sample_note,
                               self.sample_pane, sizing_mode="stretch_width", name="tails")
        self.tails: Any = None
        self.one: Any = None  # the shown score's part of the store (score_view)
        self.built = False

    def build(self) -> None:
        if self.built:
            return
        self.built = True
        from fowt import store
        from fowt.analysis.tail_dataset import scores_of

        if not self.results.catalog.has("tails"):
            self.note.object = ("### Tails: not computed\n\nSet `analysis.tails.enabled: true` in the config (or run "
                                "`fowt tails`, docs/tails.md): probabilities down to 1e-6 per trial by subset simulation.")
            self.note.visible = True
            for widget in (self.score_select, self.table, self.level_select, self.sample_input, self.simulate_button):
                widget.visible = False
            return
        self.tails = store.open_store(self.results.catalog.product("tails").path)
        self.score_select.options = scores_of(self.tails)
        self.score_select.value = scores_of(self.tails)[0]
        self.score_select.param.watch(lambda event: self.show_score(event.new), "value")
        self.level_select.param.watch(lambda event: self._bound_samples(), "value")
        self.simulate_button.on_click(lambda event: self.show_sample())
        self.show_score(self.score_select.value)

    def _brute_force(self, score: Any) -> np.ndarray | None:
        from fowt import store
        from fowt.figures.tails import brute_force_values

        if not self.results.catalog.has("extremes"):
            return None
        return brute_force_values(store.open_store(self.results.catalog.product("extremes").path), score)

    def show_score(self, name: str) -> None:
        from fowt.analysis.scores import Score

        from fowt.analysis.tail_dataset import score_view

        score = Score.parse(name)
        self.one = one = score_view(self.tails, name)
        table = diagnostics_frame(one)
        last = table.iloc[-1]
        self.caption.object = (
            f"### Tails: {score.describe()}\n\n{one.sizes['run']} independent runs of subset simulation, "
            f"{int(one.attrs['evaluations']):,} trials in all (the wind-or-waves re-runs not counted). The last level, **{last['level']:.4g} {score.units}**, is "
            f"exceeded with probability {last['probability']:.2g} per trial [{last['lower']:.2g}, {last['upper']:.2g}]."
            + ("" if table["reliable"].all() else " Some levels are flagged unreliable: see their note.")
            + (f" Trials leave the model's envelope (diverge) with probability {float(one['diverged_probability']):.2g} "
               f"[{float(one['diverged_lower']):.2g}, {float(one['diverged_upper']):.2g}] per trial."
               if "diverged_probability" in one and float(one["diverged_probability"]) > 0 else "")
        )
        self.ccdf_pane.object = ccdf_figure(one, score, self._brute_force(score))
        self.table.value = table
        self.level_select.options = {f"level {int(s)} ({lv:.4g} {score.units})": int(s)
                                     for s, lv in zip(table["step"], table["level"])}
        self.level_select.value = int(table["step"].iloc[-1])
        self._bound_samples()

    def _samples_at(self, step: int) -> np.ndarray:
        return np.flatnonzero(self.one["sample_step"].values == step)

    def _bound_samples(self) -> None:
        count = self._samples_at(int(self.level_select.value)).size
        self.sample_input.end = max(count - 1, 0)
        self.sample_input.value = min(self.sample_input.value, max(count - 1, 0))
        self.sample_note.object = f"{count} conditional samples above this level are stored; pick one and simulate it."

    def show_sample(self) -> None:
        from fowt.analysis.scores import Score

        score = Score.parse(self.score_select.value)
        indices = self._samples_at(int(self.level_select.value))
        if indices.size == 0:
            self.sample_note.object = "No conditional sample is stored at this level."
            return
        index = int(indices[min(max(int(self.sample_input.value), 0), indices.size - 1)])
        try:
            ds = simulate_sample(self.tails, score.name, index, rotor_for(self.tails, self.results.root))
        except FowtInputError as exc:
            self.sample_note.object = f"Cannot simulate it: {exc}"
            return
        one = self.one
        value = float(score.values(ds)[0])
        # the sample's own run's threshold: the table's level is the mean over the runs
        run = int(one["sample_run"].values[index])
        level = float(one["run_threshold"].values[int(np.flatnonzero(one["run"].values == run)[0]),
                                                   int(self.level_select.value)])
        bands = (self.results.bands() or {}).get(score.variable)
        stored = float(one["sample_value"].values[index])
        agreement = "exactly as stored" if value == stored else f"but {stored:.6g} was stored"
        self.sample_note.object = (f"Sample {index} (run {run}, whose threshold here is {level:.6g} {score.units}): "
                                   f"{score.name} = {value:.6g} {score.units}, {agreement}.")
        self.sample_pane.visible = True  # before object: a Bokeh pane keeps visible=False once it has one
        self.sample_pane.object = sample_figure(ds["time"].values, ds[score.variable].values[0], score.variable,
                                                score.units, level, bands, title=f"conditional sample {index}")
