"""The dashboard's page: its views, one :class:`Dashboard` per browser session, and :func:`build_app`.

``fowt dashboard [RESULTS]`` (or ``panel serve dashboard/app.py [--args RESULTS]``) runs
:func:`servable_page`, which calls :func:`build_app` once per browser session. The views
(:class:`~fowt.dashboard.trajectories.TrajectoryView`, :class:`EventsView`,
:class:`DistributionsView`) draw the figures of :mod:`fowt.dashboard.figures` from the shared
:class:`~fowt.dashboard.data.Results` and follow the session's
:class:`~fowt.dashboard.state.DashboardState`. Switching trial only replaces the data of one
line per channel (the band sources stay). A multi-study folder (``studies.json``) gives the
:class:`StudiesPage`: the study selectors around the chosen study's :class:`Dashboard`. A
folder that cannot be opened gives :func:`error_page`, which says what is missing and how to
make it; the page never shows a traceback.
"""

from __future__ import annotations

import logging
import os
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlencode

import numpy as np
import panel as pn
from panel.io.location import Location
from panel.io.state import set_curdoc

from fowt.dashboard.catalog import RUN_ALL, SHOWN_PRODUCTS, DashboardError
from fowt.dashboard.data import (
    EVENT_ADDED_COLUMNS,
    Results,
    default_results_dir,
    event_shares,
    open_results,
    verdict_markdown,
)
from fowt.dashboard.figures import (
    STUDY_COLORS,
    distribution_caption,
    distribution_grid,
    event_window_figure,
    extremes_grid,
    heave_pitch_caption,
    heave_pitch_figure,
    legend_html,
    reruns_figure,
    shares_figure,
    spectra_figure,
)
from fowt.dashboard.state import DashboardState, page_parameters, read_query
from fowt.dashboard.studies import COMPARISON_DIR, MANIFEST_NAME, StudySet, read_studies
from fowt.dashboard.tails import TailsView
from fowt.dashboard.trajectories import Comparison, TrajectoryView
from fowt.pipeline import products

log = logging.getLogger(__name__)


class EventsView:
    """The flagged events: a filterable table; a row shows its window, spectra and re-runs.

    The table's ``starts_at_record_start`` / ``ends_at_record_end`` columns mark the events cut
    by the record's edges, and a selected one says so above its window: its duration is a lower
    bound.

    The tab is filled on its first visit (:meth:`build`); from then on every pane of the detail
    is only updated (``object``, ``visible``), never replaced. (The tabs are not ``dynamic``: a
    pane updated while its tab is detached from the page gets Panel's CDN stylesheets, which a
    machine without internet cannot load.)
    """

    def __init__(self, results: Results, state: DashboardState):
        self.results = results
        self.state = state
        self.table = results.events()
        self.widget = None
        self.filter = None
        self.built = False
        self.panel = pn.Column(sizing_mode="stretch_width", name="events")

    def build(self) -> None:
        """Fill the tab (on its first visit: the first render of the page does not wait for it)."""
        if self.built:
            return
        self.built = True
        if self.table is None:
            problem = self.results.events_problem()
            self.panel.objects = [
                pn.pane.Alert(
                    "### Events: not computed yet\n\n" + (problem.markdown() if problem else ""),
                    alert_type="warning",
                    name="events-missing",
                    sizing_mode="stretch_width",
                )
            ]
            return
        categories = sorted(self.table["category"].unique().tolist())
        self.filter = pn.widgets.MultiChoice(label="Categories", options=categories, value=categories, width=400)
        shown = self.table.copy()
        for column in shown.columns:
            kind = shown[column].dtype.kind
            if kind == "f":
                shown[column] = shown[column].round(4)
            elif kind in "iu" and len(shown) and shown[column].abs().max() > 2**53:
                shown[column] = shown[column].astype(str)  # seeds: JavaScript numbers would round them
        self.widget = pn.widgets.Tabulator(
            shown,
            disabled=True,
            selectable=1,
            show_index=False,
            pagination="remote",
            page_size=12,
            layout="fit_data_table",
            hidden_columns=list(EVENT_ADDED_COLUMNS),
            sizing_mode="stretch_width",
        )
        self.widget.add_filter(self.filter, "category")
        self.widget.param.watch(self._on_selection, "selection")
        self.summary = pn.pane.Markdown(
            "Select an event in the table to see its window, its spectra and its re-runs.",
            sizing_mode="stretch_width",
            name="event-summary",
        )
        self.legend = pn.pane.HTML("", sizing_mode="stretch_width", visible=False)
        self.window_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.spectra_title = pn.pane.Markdown("### Spectra: calm vs anomalous window", visible=False)
        self.spectra_note = pn.pane.Markdown("", visible=False, name="spectra-note")
        self.spectra_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.reruns_title = pn.pane.Markdown("### Controlled re-runs: what the same wind and the same waves reproduce",
                                             visible=False)
        self.verdict = pn.pane.Markdown("", visible=False, name="event-verdict", sizing_mode="stretch_width")
        self.shares_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self.raw = pn.widgets.Checkbox(label="show the raw signals of every re-run", value=False, visible=False)
        self.raw.param.watch(lambda _: self._redraw_reruns(), "value")
        self.reruns_pane = pn.pane.Bokeh(None, sizing_mode="stretch_width", visible=False)
        self._reruns_args: tuple[Any, ...] | None = None
        self.detail = pn.Column(
            self.summary, self.legend, self.window_pane,
            self.spectra_title, self.spectra_note, self.spectra_pane,
            self.reruns_title, self.verdict, self.shares_pane, self.raw, self.reruns_pane,
            sizing_mode="stretch_width", name="event-detail",
        )
        self.panel.objects = [
            pn.Row(self.filter, pn.pane.Markdown(f"{len(self.table)} events; select a row.", name="events-count")),
            self.widget,
            self.detail,
        ]

    def _on_selection(self, event: Any) -> None:
        rows = event.new or []
        if rows:
            self.show(int(rows[-1]))

    def show(self, row: int) -> None:
        """Navigate to event ``row``: the state's trial and window, and the detail below the table."""
        from fowt.analysis.events import RECORD_EDGE_COLUMNS, truncation_note

        self.state.select_event(row)
        if self.state.event != row:
            return
        record = self.table.iloc[row].to_dict()
        trial = int(record["trial"])
        window = (float(record["window_start_s"]), float(record["window_stop_s"]))
        region = (float(record["event_start_s"]), float(record["event_end_s"]))
        fields = ", ".join(
            f"{k} {_fmt(v)}" for k, v in record.items() if k not in EVENT_ADDED_COLUMNS and k not in ("trial", "category")
        )
        note = truncation_note(*(bool(record[name]) for name in RECORD_EDGE_COLUMNS))
        with pn.io.hold():
            self.summary.object = (
                f"### Trial {trial}: {record['category']} ({region[0]:g}–{region[1]:g} s)\n\n"
                + (f"**The event is {note}.**\n\n" if note else "")
                + f"Shown {window[0]:g}–{window[1]:g} s (the flagged region shaded). {fields}"
            )
            self.legend.object = legend_html(self.results, f"trial {trial}")
            self.legend.visible = True
            self.window_pane.visible = True  # (before object: a Bokeh pane keeps visible=False once it has one)
            self.window_pane.object = event_window_figure(self.results, trial, window, region=region)
            self._show_spectra(record)
            self._show_reruns(record, window, region)

    def _show_spectra(self, record: Mapping[str, Any]) -> None:
        spectra, why = self.results.event_spectra(record)
        self.spectra_title.visible = True
        self.spectra_note.object = why or ""
        self.spectra_note.visible = spectra is None
        self.spectra_pane.visible = spectra is not None
        if spectra is not None:
            try:
                self.spectra_pane.object = spectra_figure(spectra)
            except (KeyError, ValueError) as exc:
                self.spectra_pane.visible = False
                self.spectra_note.object = f"The spectra store has an unexpected layout ({exc})."
                self.spectra_note.visible = True

    def _show_reruns(self, record: Mapping[str, Any], window: tuple[float, float], region: tuple[float, float]) -> None:
        reruns, why = self.results.event_reruns(record)
        self.reruns_title.visible = True
        text = verdict_markdown(record, reruns)
        self.verdict.object = text + ("\n\n" + why if why else "")
        self.verdict.visible = True
        self.reruns_pane.visible = self.raw.visible = reruns is not None
        shares = event_shares(record, reruns)
        self.shares_pane.visible = bool(shares)
        if shares:
            self.shares_pane.object = shares_figure(shares)
        self._reruns_args = (reruns, int(record["trial"]), window, region) if reruns is not None else None
        self._redraw_reruns()

    def _redraw_reruns(self) -> None:
        if self._reruns_args is None:
            return
        reruns, trial, window, region = self._reruns_args
        try:
            self.reruns_pane.object = reruns_figure(self.results, reruns, trial, window, region, raw=self.raw.value)
        except (KeyError, ValueError) as exc:
            self.reruns_pane.visible = False
            self.verdict.object += f"\n\nThe re-runs store has an unexpected layout ({exc})."


def _fmt(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{value:.4g}"
    return str(value)


class DistributionsView:
    """Pooled-state vs per-trial-extreme PDFs per variable, and the heave–pitch binned scatter.

    Built on the first visit of its tab. The heave–pitch statistics need a pass over the
    ensemble (about 1–2 s for 10 000 trials) unless the catalog lists them: in a served page
    that pass runs in a worker thread and the figure appears when it is done, so the page (and
    every other session) stays responsive.
    """

    def __init__(self, results: Results):
        self.results = results
        self.pdf_note = pn.pane.Alert("", alert_type="warning", visible=False, name="distributions-missing", sizing_mode="stretch_width")
        self.pdf_caption = pn.pane.Markdown("", visible=False, sizing_mode="stretch_width")
        self.pdf_pane = pn.pane.Bokeh(None, visible=False, sizing_mode="stretch_width")
        self.ext_caption = pn.pane.Markdown("", visible=False, sizing_mode="stretch_width")
        self.ext_pane = pn.pane.Bokeh(None, visible=False, sizing_mode="stretch_width")
        self.hp_caption = pn.pane.Markdown("", visible=False, sizing_mode="stretch_width", name="heave-pitch-caption")
        self.hp_note = pn.pane.Alert("", alert_type="warning", visible=False, sizing_mode="stretch_width")
        self.hp_pane = pn.pane.Bokeh(None, visible=False, sizing_mode="stretch_width")
        self.panel = pn.Column(
            self.pdf_note, self.pdf_caption, self.pdf_pane, self.ext_caption, self.ext_pane,
            self.hp_caption, self.hp_note, self.hp_pane,
            sizing_mode="stretch_width", name="distributions",
        )
        self.built = False
        self.worker: threading.Thread | None = None

    def build(self) -> None:
        if self.built:
            return
        self.built = True
        dist = self.results.distributions()
        if dist is None:
            problem = self.results.distributions_problem()
            self.pdf_note.object = "### Distributions: not computed yet\n\n" + (problem.markdown() if problem else "")
            self.pdf_note.visible = True
        else:
            self.pdf_caption.visible = self.pdf_pane.visible = True
            self.pdf_caption.object = distribution_caption(dist)
            self.pdf_pane.object = distribution_grid(self.results, dist)
        self._show_extremes()
        self.hp_caption.object = (
            f"### Heave–pitch binned scatter\n\nComputing from the {self.results.n_trials} trials of the ensemble "
            "(once per results folder)…"
        )
        self.hp_caption.visible = True
        doc = pn.state.curdoc
        if doc is None or doc.session_context is None or self.results.heave_pitch_ready:
            self._show_heave_pitch(self._compute_heave_pitch())
            return

        def work() -> None:
            outcome = self._compute_heave_pitch()

            def deliver() -> None:
                with set_curdoc(doc):
                    self._show_heave_pitch(outcome)

            doc.add_next_tick_callback(deliver)

        self.worker = threading.Thread(target=work, name="fowt-heave-pitch", daemon=True)
        self.worker.start()

    def _show_extremes(self) -> None:
        """The per-trial extremes' histograms, when the catalog lists the extremes store."""
        from fowt import store

        if not self.results.catalog.has("extremes"):
            return
        extremes = store.open_store(self.results.catalog.product("extremes").path)
        self.ext_caption.visible = self.ext_pane.visible = True
        self.ext_caption.object = (f"### Per-trial extremes\n\nHistograms of each trial's extreme over its "
                                   f"{extremes.attrs.get('n_time', '?')} samples ({extremes.sizes.get('trial', '?')} trials).")
        self.ext_pane.object = extremes_grid(extremes)

    def _compute_heave_pitch(self) -> Any:
        try:
            return self.results.heave_pitch()
        except DashboardError as exc:
            return exc
        except Exception as exc:  # shown in words, logged with its traceback
            log.exception("dashboard: heave-pitch statistics failed")
            return DashboardError(f"The heave–pitch statistics failed: {type(exc).__name__}: {exc}")

    def _show_heave_pitch(self, outcome: Any) -> None:
        if isinstance(outcome, Exception):
            self.hp_caption.object = "### Heave–pitch binned scatter"
            self.hp_note.object = str(outcome)
            self.hp_note.visible = True
            return
        self.hp_caption.object = f"### Heave–pitch binned scatter\n\n{heave_pitch_caption(outcome)}"
        self.hp_pane.visible = True
        self.hp_pane.object = heave_pitch_figure(self.results, outcome)


# -- the page -------------------------------------------------------------------------------------


def products_markdown(results: Results) -> str:
    """The catalog's products and their status, as a Markdown table."""
    lines = ["| product | file | status |", "| --- | --- | --- |"]
    for product_id in SHOWN_PRODUCTS:
        if results.catalog.has(product_id):
            product = results.catalog.product(product_id)
            rel = os.path.relpath(product.path, results.root)
            status = "listed" if product.path.exists() else f"listed but missing: run `{RUN_ALL} results/catalog`"
            lines.append(f"| {product_id} | `{rel}` | {status} |")
        else:
            product = products.get(product_id)
            refused = results.refusal(product_id)
            status = f"refused: {refused}" if refused else f"not computed yet: `{RUN_ALL} results/catalog` (rule `{product.rule}`)"
            lines.append(f"| {product_id} | `{product.path}` | {status} |")
    for product_id, product in results.catalog.products.items():
        if product_id == "heave_pitch":
            lines.append(f"| heave_pitch | `{os.path.relpath(product.path, results.root)}` | listed (Distributions tab) |")
        elif product_id not in SHOWN_PRODUCTS:
            lines.append(f"| {product_id} | `{os.path.relpath(product.path, results.root)}` | listed (not shown) |")
    if not results.catalog.has("heave_pitch"):
        lines.append("| heave_pitch | — | computed from the ensemble when the Distributions tab is first opened |")
    text = "### Products of the catalog\n\n" + "\n".join(lines) + f"\n\nCatalog: `{results.catalog.path}`"
    if results.catalog.problems:
        text += "\n\n**Catalog problems**\n\n" + "\n".join(f"- {p.markdown()}" for p in results.catalog.problems)
    return text


def study_summary(results: Results) -> str:
    study = results.catalog.study
    bits = [f"**{results.n_trials} trials**", f"{results.time[0]:g}–{results.time[-1]:g} s"]
    for key, label in (("preset", "preset"), ("rotor_table", "rotor table"), ("simulation_hash", "simulation")):
        if study.get(key):
            bits.append(f"{label} `{study[key]}`")
    integrated = study.get("physics") or {}
    for name, requested in (study.get("physics_requested") or {}).items():
        bits.append(f"`{name}` integrated as `{integrated.get(name)!r}` (requested `{requested!r}`)")
    return f"Results `{results.root}`: " + ", ".join(bits)


def error_page(message: str, results: str | os.PathLike | None = None) -> Any:
    """The page shown when the results cannot be opened: what is missing and how to make it."""
    where = f"\n\nResults folder: `{Path(results).expanduser().resolve()}`" if results is not None else ""
    return pn.Column(
        pn.pane.Markdown("# fowt dashboard"),
        pn.pane.Alert(f"### The results cannot be shown\n\n{message}{where}", alert_type="danger", name="error"),
        pn.pane.Markdown(
            "Run the pipeline in the checkout (`snakemake -c2`, or `snakemake -c2 --configfile config/quick.yaml` "
            "for a one-minute demo), then reload this page. Another folder: `panel serve dashboard/app.py --args PATH`."
        ),
        sizing_mode="stretch_width",
        name="error-page",
    )


class Dashboard:
    """The whole page for one session: controls, tabs and the views behind them."""

    def __init__(
        self,
        results: Results,
        *,
        trial: Any = None,
        channels: Sequence[str] | None = None,
        window: tuple[float, float] | None = None,
        tab: int = 0,
        comparison: Comparison | None = None,
    ):
        self.results = results
        self.state = DashboardState(results)
        if channels is not None:
            self.state.set_channels(channels)
        if window is not None:
            self.state.set_window(*window)
        if trial is not None:
            self.state.set_trial(trial)
        self.trajectories = TrajectoryView(results, self.state, comparison)
        self.events = EventsView(results, self.state)
        self.distributions = DistributionsView(results)
        self.tails = TailsView(results)
        self.message = pn.pane.Alert(self.state.message, alert_type="warning", visible=bool(self.state.message), name="message",
                                     sizing_mode="stretch_width")
        self.state.param.watch(self._show_message, "message")

        t0, t1 = self.state.full_window
        trials = results.trials
        # No start/end: the browser would clamp a number out of range silently; the state says so instead.
        self.trial_input = pn.widgets.IntInput(label=f"Trial ({int(trials.min())}–{int(trials.max())})", value=self.state.trial, width=140)
        self.prev_button = pn.widgets.Button(label="◀ previous", width=95)
        self.next_button = pn.widgets.Button(label="next ▶", width=95)
        self.channel_select = pn.widgets.MultiChoice(label="Channels", options=list(results.channels), value=list(self.state.channels), width=270)
        self.window_slider = pn.widgets.EditableRangeSlider(label="Time window [s]", start=t0, end=t1, value=self.state.window, step=float(np.median(np.diff(results.time))) if results.time.size > 1 else 1.0, width=270)
        self.reset_button = pn.widgets.Button(label="Whole run", width=95)
        self.trial_info = pn.pane.Markdown(self._trial_info(), name="trial-info", width=270)
        self.trial_input.param.watch(lambda e: self._from_trial_input(e.new), "value")
        self.prev_button.on_click(lambda e: self.state.step_trial(-1))
        self.next_button.on_click(lambda e: self.state.step_trial(+1))
        self.channel_select.param.watch(lambda e: self.state.set_channels(e.new), "value")
        self.window_slider.param.watch(lambda e: self.state.set_window(*e.new), "value")
        self.reset_button.on_click(lambda e: self.state.reset_window())
        self.state.param.watch(self._sync_widgets, ["trial", "channels", "window"])

        band_problem = results.bands_problem()
        notes = [pn.pane.Alert(band_problem.markdown(), alert_type="warning", name="bands-missing")] if band_problem else []
        controls = pn.Column(
            self.trial_input,
            pn.Row(self.prev_button, self.next_button),
            self.trial_info,
            self.channel_select,
            self.window_slider,
            self.reset_button,
            width=300,
        )
        self.tabs = pn.Tabs(
            ("Trajectories", pn.Row(controls, pn.Column(*notes, *self._comparison_notes(comparison), pn.pane.HTML(self._legend(comparison), name="legend"), self.trajectories.caption, self.trajectories.pane, sizing_mode="stretch_width"), sizing_mode="stretch_width")),
            ("Events", self.events.panel),
            ("Distributions", self.distributions.panel),
            ("Tails", self.tails.panel),
            ("Products", pn.pane.Markdown(products_markdown(results), name="products")),
            dynamic=False,  # a hidden dynamic tab detaches its models; Panel then gives updated panes CDN stylesheets
            sizing_mode="stretch_width",
            name="tabs",
        )
        self.tabs.param.watch(self._on_tab, "active")
        self.tabs.active = tab
        self.layout = pn.Column(
            pn.pane.Markdown(f"# fowt: trajectories against the ensemble\n{study_summary(results)}", name="header"),
            self.message,
            self.tabs,
            sizing_mode="stretch_width",
            name="dashboard",
        )

    def _legend(self, comparison: Comparison | None) -> str:
        if comparison is None:
            return legend_html(self.results)
        return legend_html(self.results, [(f"trial in {comparison.shown}", STUDY_COLORS[0]),
                                          (f"trial in {comparison.other}", STUDY_COLORS[1])])

    @staticmethod
    def _comparison_notes(comparison: Comparison | None) -> list[Any]:
        """The compared study's missing or stale bands, which its panels are then drawn without."""
        problem = comparison.results.bands_problem() if comparison is not None else None
        if problem is None:
            return []
        return [pn.pane.Alert(f"{comparison.other}: {problem.markdown()}", alert_type="warning", name="compare-bands-missing")]

    def say(self, text: str) -> None:
        """Add ``text`` to the page's message (after what it already says)."""
        self.state.message = " ".join(part for part in (self.state.message, text) if part)

    # -- wiring ----------------------------------------------------------------------------------

    def _from_trial_input(self, value: Any) -> None:
        if value is None or value == self.state.trial:  # the box put back after a refusal keeps its message
            return
        if not self.state.set_trial(value):
            self.trial_input.value = self.state.trial

    def _sync_widgets(self, *events: Any) -> None:
        self.trial_input.value = self.state.trial
        self.channel_select.value = list(self.state.channels)
        if tuple(self.window_slider.value) != tuple(self.state.window):
            self.window_slider.value = tuple(self.state.window)
        self.trial_info.object = self._trial_info()
        update_url(trial=self.state.trial)

    def _show_message(self, event: Any) -> None:
        self.message.object = event.new
        self.message.visible = bool(event.new)

    def _trial_info(self) -> str:
        seeds = self.results.trial_seeds(self.state.trial)
        text = f"**Trial {self.state.trial}** of {self.results.n_trials}"
        if seeds:
            text += "  \n" + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in seeds.items())
        table = self.results.events()
        if table is not None:
            hits = table[table["trial"] == self.state.trial]
            if len(hits):
                text += "  \nflagged: " + ", ".join(sorted(set(hits["category"].astype(str))))
        return text

    def _on_tab(self, event: Any) -> None:
        if event.new == 1:
            self.events.build()
        if event.new == 2:
            self.distributions.build()
        if event.new == 3:
            self.tails.build()

    def servable(self) -> Any:
        return self.layout


#: The "Compare with" selector's value for no second study.
NO_COMPARISON = ""


class StudiesPage:
    """A multi-study results folder (``studies.json``): the study selectors above the chosen study's page.

    *Study* switches every tab to that study's folder; *Compare with* draws the same trial in a
    second study beside it (:class:`Comparison`). Each switch builds the study's
    :class:`Dashboard` anew (keeping the trial, channels, window and tab) from the shared
    :class:`~fowt.dashboard.data.Results` of :func:`open_results`: no store is reopened, and
    switching trial within a study stays what it was. A study that cannot be shown leaves the
    page as it was and says why.
    """

    def __init__(self, studies: StudySet, *, study: str | None = None, compare: str | None = None, trial: Any = None,
                 notes: Sequence[str] = ()):
        self.studies = studies
        self.study = ""
        self.compare = NO_COMPARISON
        self.dashboard: Dashboard | None = None
        self.message = pn.pane.Alert("", alert_type="warning", visible=False, name="study-message", sizing_mode="stretch_width")
        self.study_select = pn.widgets.Select(name="Study", options=studies.names, value=studies.baseline, width=200)
        self.compare_select = pn.widgets.Select(name="Compare with", options={"none": NO_COMPARISON, **{n: n for n in studies.names}},
                                                value=NO_COMPARISON, width=200)
        self.description = pn.pane.Markdown("", name="study-description", sizing_mode="stretch_width")
        self.body = pn.Column(sizing_mode="stretch_width", name="study-body")
        notes = list(notes)  # the URL's, then the selectors'
        study = self._known(study, studies.baseline, f"Showing the baseline, {studies.baseline}.", notes)
        compare = self._known(compare, NO_COMPARISON, "Comparing with none.", notes)
        if compare == study:
            notes.append(f"{study} is the study shown; compare it with another study.")
            compare = NO_COMPARISON
        self.select(study, compare, trial=trial)
        self._say(" ".join(part for part in (*notes, self.message.object) if part))
        self.study_select.param.watch(lambda e: e.new != self.study and self._choose_study(e.new), "value")
        self.compare_select.param.watch(lambda e: e.new != self.compare and self.select(self.study, e.new), "value")
        self.layout = pn.Column(
            pn.Row(self.study_select, self.compare_select, self.description, sizing_mode="stretch_width"),
            self.message,
            self.body,
            sizing_mode="stretch_width",
            name="studies-page",
        )

    def _choose_study(self, name: str) -> bool:
        """Show study ``name``; choosing the compared study swaps the two."""
        return self.select(name, self.study if name == self.compare else self.compare)

    def _known(self, name: str | None, fallback: str, instead: str, notes: list[str]) -> str:
        """``name`` if it is a study (or ``fallback`` if None); else ``fallback``, and a note saying so."""
        if name is None:
            return fallback
        try:
            return self.studies.study(name).name
        except DashboardError as exc:
            notes.append(f"{exc} {instead}")
            return fallback

    def select(self, study: str, compare: str = NO_COMPARISON, *, trial: Any = None) -> bool:
        """Show ``study``, compared with study ``compare`` (:data:`NO_COMPARISON`: none).

        A study that cannot be opened leaves the page as it was (its error page if nothing was
        shown yet) and says why; so does comparing a study with itself.
        """
        if compare == study:
            self._say(f"{study} is the study shown; compare it with another study.")
            self._sync_selectors()
            return False
        try:
            results = self._open(study)
            comparison = Comparison(study, compare, self._open(compare)) if compare != NO_COMPARISON else None
        except DashboardError as exc:
            if self.dashboard is None and compare != NO_COMPARISON:  # the first page: the study alone, saying why
                shown = self.select(study, NO_COMPARISON, trial=trial)
                self._say(" ".join(part for part in (self.message.object, str(exc)) if part))
                return shown
            return self._refuse(study, str(exc))
        self._say("")
        self.dashboard = Dashboard(results, comparison=comparison, **self._carried(trial))
        self.study, self.compare = study, compare
        self.body.objects = [self.dashboard.layout]
        self.description.object = self._description()
        self._sync_selectors()
        update_url(**self.query())
        return True

    def _open(self, name: str) -> Results:
        """The shared results of study ``name`` (DashboardError naming the study if they cannot be opened)."""
        study = self.studies.study(name)
        try:
            return open_results(study.path)
        except DashboardError as exc:
            raise DashboardError(f"Study {name!r} cannot be shown. {exc}") from None

    def _refuse(self, study: str, why: str) -> bool:
        self._say(why)
        if self.dashboard is None:  # nothing shown yet: the study's error page, the selectors still usable
            self.study = study
            self.body.objects = [error_page(why)]
        self._sync_selectors()
        return False

    def _carried(self, trial: Any) -> dict[str, Any]:
        """What the new study's page keeps of the page it replaces: trial, channels, window, tab."""
        if self.dashboard is None:
            return {"trial": trial}
        state = self.dashboard.state
        return {"trial": state.trial if trial is None else trial, "channels": list(state.channels),
                "window": tuple(state.window), "tab": self.dashboard.tabs.active}

    def query(self) -> dict[str, Any]:
        """The URL's query parameters of what is shown (``compare`` None: removed)."""
        trial = self.dashboard.state.trial if self.dashboard is not None else None
        return {"study": self.study, "compare": self.compare or None, "trial": trial}

    def _description(self) -> str:
        text = " · ".join(self._study_line(name) for name in (self.study, self.compare) if name)
        files = self.studies.comparison_files()
        if files:
            text += f"  \nComparison products in `{self.studies.root / COMPARISON_DIR}`: " + ", ".join(f"`{f}`" for f in files)
        return text

    def _study_line(self, name: str) -> str:
        study = self.studies.study(name)
        role = " (baseline)" if name == self.studies.baseline else ""
        return f"**{name}**{role}" + (f": {study.description}" if study.description else "")

    def _say(self, text: str) -> None:
        self.message.object = text
        self.message.visible = bool(text)

    def _sync_selectors(self) -> None:
        self.study_select.value = self.study
        self.compare_select.value = self.compare


def update_url(**values: Any) -> None:
    """Set the page URL's query parameters (None removes one); outside a served page, nothing."""
    if pn.state.location is None or pn.state.curdoc is None:
        return
    try:
        query = {**pn.state.location.query_params, **values}
        pn.state.location.search = "?" + urlencode({k: v for k, v in query.items() if v is not None})
    except Exception:  # the URL is a convenience; never break the page for it
        log.debug("could not update the URL", exc_info=True)


def build_app(results: str | os.PathLike | None = None, *, trial: Any = None, study: str | None = None,
              compare: str | None = None, notes: Sequence[str] = ()) -> Any:
    """The dashboard of ``results`` (a folder), or a page saying what is missing. Never raises.

    A folder with a ``studies.json`` gives the :class:`StudiesPage` (showing ``study``, default
    the baseline, compared with ``compare``); a single results folder the :class:`Dashboard`,
    where a ``study`` or ``compare`` is a message. ``notes`` (on the URL) are shown as messages.
    """
    pn.extension("tabulator", notifications=False)
    if results is None:
        results = default_results_dir()
    try:
        studies = read_studies(results)
        if studies.is_multi:
            return StudiesPage(studies, study=study, compare=compare, trial=trial, notes=notes).layout
        dashboard = Dashboard(open_results(results), trial=trial)
        if study is not None or compare is not None:
            dashboard.say(f"This results folder holds one study (no {MANIFEST_NAME}): the URL's study and compare are ignored.")
        dashboard.say(" ".join(notes))
        return dashboard.layout
    except DashboardError as exc:
        return error_page(str(exc), results)
    except Exception as exc:  # never a traceback in the page; the log has it
        log.exception("dashboard: could not open %s", results)
        return error_page(f"Unexpected error while opening the results: {type(exc).__name__}: {exc}", results)


class PageLocation(Location):
    """Panel's Location (the browser's URL, kept in sync), reading the query as the page does.

    Panel's own reading converts every value that looks like a number and raises on some a visitor
    can type (more than 4300 digits, "²"). It runs whenever the URL changes, and the browser sends
    its URL as soon as it connects: such a URL would leave a traceback in the log and a page that
    never finishes. This one keeps the page's parameters as bounded text
    (:func:`~fowt.dashboard.state.page_parameters`).
    """

    @property
    def query_params(self) -> dict[str, str]:
        return page_parameters(self.search)


def servable_page(argv: Sequence[str] = ()) -> None:
    """Mark the dashboard of ``argv[0]`` (default ``./results``) servable: the body of a ``panel serve`` script.

    The URL's query (``?trial=&study=&compare=``) is read by :func:`~fowt.dashboard.state.read_query`;
    what it cannot use is a note on the page.
    """
    query = read_query(pn.state.session_args)
    request = pn.state.curdoc.session_context.request
    # Served (with its PageLocation) before it is filled: the studies page writes the URL while it
    # is built, and the first use of the URL would otherwise make Panel's own Location.
    page = pn.Column(sizing_mode="stretch_width", name="page")
    page.servable(title="fowt dashboard", location=PageLocation(pathname=request.path))
    page.objects = [build_app(default_results_dir(argv), trial=query.trial, study=query.study, compare=query.compare,
                              notes=query.notes)]


__all__ = ["Comparison", "Dashboard", "PageLocation", "StudiesPage", "build_app", "error_page", "servable_page"]
