"""The trajectory browser: a trial's channels against the ensemble's bands, alone or beside a second study.

:class:`TrajectoryView` draws one panel per chosen channel on a shared, zoomable time axis from
the shared :class:`~fowt.dashboard.data.Results` and follows the session's
:class:`~fowt.dashboard.state.DashboardState`; switching trial only replaces the data of one
line per channel (the band sources stay). With a :class:`Comparison` (a multi-study folder's
*Compare with*) each row holds the channel in both studies, and :func:`pairing_caption` says
what the two columns share. Part of the page (:mod:`fowt.dashboard.views`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import panel as pn
from bokeh.models import Range1d

from fowt.dashboard.channels import SHORT_NAMES
from fowt.dashboard.data import Results
from fowt.dashboard.figures import STUDY_COLORS, channel_figure, stack, stack_rows, time_axis_label
from fowt.dashboard.state import DashboardState


@dataclasses.dataclass(frozen=True)
class Comparison:
    """A second study drawn beside the shown one in the trajectory browser: the names of both, the other's results."""

    shown: str
    other: str
    results: Results


class TrajectoryView:
    """The trajectory browser: one panel per chosen channel on a shared, zoomable time axis.

    With a :class:`Comparison`, each row holds the channel in both studies, each against its
    own study's bands, on one time axis and one value axis per channel (the trajectory in one
    colour per study, :data:`~fowt.dashboard.figures.STUDY_COLORS`); the compared panels'
    sources are named ``compare-trajectory-{channel}``.
    """

    def __init__(self, results: Results, state: DashboardState, comparison: Comparison | None = None):
        self.results = results
        self.state = state
        self.comparison = comparison
        t0, t1 = state.full_window
        self.x_range = Range1d(*state.window, bounds=(t0, t1), name="time-range")
        self.figures: dict[str, Any] = {}
        self.sources: dict[str, Any] = {}
        self.compare_figures: dict[str, Any] = {}
        self.compare_sources: dict[str, Any] = {}
        self.caption = pn.pane.Markdown("", name="pairing-caption", sizing_mode="stretch_width", visible=comparison is not None)
        self.pane = pn.pane.Bokeh(self._layout(), sizing_mode="stretch_width")
        self.draw_trial()
        state.param.watch(lambda e: self.draw_trial(), "trial")
        state.param.watch(lambda e: self._relayout(), "channels")
        state.param.watch(lambda e: self._set_window(), "window")

    def _figure_for(self, name: str) -> Any:
        if name not in self.figures:
            title = f"{self.results.label(name)} · {self.comparison.shown}" if self.comparison else None
            fig, source = channel_figure(self.results, name, self.x_range, title=title)
            self.figures[name], self.sources[name] = fig, source
        return self.figures[name]

    def _compare_figure_for(self, name: str) -> Any:
        """The channel's panel in the compared study (None if that study lacks it), on the shown panel's axes."""
        other = self.comparison.results
        if name not in other.channels:
            return None
        if name not in self.compare_figures:
            fig, source = channel_figure(
                other, name, self.x_range, prefix="compare-", title=f"{other.label(name)} · {self.comparison.other}",
                trajectory_color=STUDY_COLORS[1], y_range=self._figure_for(name).y_range,
            )
            self.compare_figures[name], self.compare_sources[name] = fig, source
        return self.compare_figures[name]

    def _layout(self) -> Any:
        if self.comparison is None:
            return stack([self._figure_for(name) for name in self.state.channels], time_axis_label(self.results))
        rows = [[self._figure_for(name), self._compare_figure_for(name)] for name in self.state.channels]
        return stack_rows(rows, time_axis_label(self.results))

    def _relayout(self) -> None:
        self.pane.object = self._layout()
        self.draw_trial(force=True)

    def _set_window(self) -> None:
        lo, hi = self.state.window
        self.x_range.update(start=lo, end=hi)

    def draw_trial(self, force: bool = False) -> None:
        """Put the state's trial into the trajectory sources of the shown channels (in both studies)."""
        trial = self.state.trial
        with pn.io.hold():
            _fill_sources(self.results, self.sources, self.state.channels, trial, force)
            if self.comparison is not None:
                _fill_sources(self.comparison.results, self.compare_sources, self.state.channels, trial, force)
                self.caption.object = pairing_caption(self.results, self.comparison, trial)


def _fill_sources(results: Results, sources: Mapping[str, Any], channels: Sequence[str], trial: int, force: bool) -> None:
    """Trial ``trial`` of ``results`` into the ``value`` column of ``sources`` (tagged with it);
    a trial not in that ensemble empties the line (tag -1)."""
    names = [n for n in channels if n in sources]
    data = results.trajectory(trial, names) if results.has_trial(trial) else None
    tag = trial if data is not None else -1
    for name in names:
        source = sources[name]
        if force or source.tags != [tag]:
            source.data["value"] = data[name] if data is not None else np.full(source.data["time"].size, np.nan, dtype=np.float32)
            source.tags = [tag]


#: The recorded inputs whose agreement between two studies the pairing caption states.
INPUT_CHANNELS: tuple[str, ...] = ("wind_speed", "wave_elevation")


def pairing_caption(results: Results, comparison: Comparison, trial: int) -> str:
    """What the two columns of the compared trajectories share: the trial's seeds and inputs.

    The studies of one manifest draw the same wind and wave seeds for trial *i*, but their
    physics may turn a seed into a different sea (the corrected preset's wave band, the wave
    direction): the caption compares the recorded wind and wave elevation, not only the seeds.
    """
    other = comparison.results
    shown, compared = f"**{comparison.shown}**", f"**{comparison.other}**"
    if not other.has_trial(trial):
        lo, hi = int(other.trials.min()), int(other.trials.max())
        return (f"Trial {trial} is not in {compared}'s ensemble (trials {lo}–{hi}): its panels show only "
                f"{compared}'s bands. Choose a trial from {lo} to {hi} to see it in both studies.")
    seeds, other_seeds = results.trial_seeds(trial), other.trial_seeds(trial)
    if seeds and other_seeds and seeds != other_seeds:
        return (f"**The studies are not paired at trial {trial}:** {shown} has {_seed_text(seeds)}, {compared} has "
                f"{_seed_text(other_seeds)}; the two columns do not see the same wind and waves.")
    known = f" ({_seed_text(seeds)})" if seeds else ""
    text = (f"Trials are paired: trial {trial} draws the same wind and wave seeds in {shown} (left) and "
            f"{compared} (right){known}. ")
    same, different = _input_agreement(results, other, trial)
    if same and not different:
        text += f"Its {_and(same)} are the same in both, so the columns differ by the models alone. "
    elif different:
        text += (f"Its {_and(different)} differ{'s' if len(different) == 1 else ''}: the two studies turn the same seed "
                 "into different inputs (their wind or wave settings differ). ")
    return text + "Each panel's bands are its own study's ensemble; the two panels of a row share their axes."


def _input_agreement(results: Results, other: Results, trial: int) -> tuple[list[str], list[str]]:
    """The recorded inputs (:data:`INPUT_CHANNELS`) of ``trial`` that agree, and that differ, between two studies
    on one time axis; an input either lacks, or a different time axis, is neither."""
    names = [n for n in INPUT_CHANNELS if n in results.channels and n in other.channels]
    if not names or results.time.shape != other.time.shape or not np.allclose(results.time, other.time):
        return [], []
    mine, theirs = results.trajectory(trial, names), other.trajectory(trial, names)
    agree = {n: bool(np.allclose(mine[n], theirs[n], rtol=1e-5, atol=1e-6, equal_nan=True)) for n in names}
    labels = {n: SHORT_NAMES.get(n, n) for n in names}
    return [labels[n] for n in names if agree[n]], [labels[n] for n in names if not agree[n]]


def _and(words: Sequence[str]) -> str:
    return " and ".join(words)


def _seed_text(seeds: Mapping[str, int]) -> str:
    return ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in seeds.items())


__all__ = ["Comparison", "TrajectoryView", "pairing_caption"]
