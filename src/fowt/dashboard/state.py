"""The dashboard's state: what a session's page shows, validated (:class:`DashboardState`).

The state holds the trial, the channels, the time window, the selected event and a message for
the user; input that does not fit the results (a trial not in the ensemble, an unknown channel,
an empty window) leaves it as it was and says why in ``message``. The views
(:mod:`fowt.dashboard.views`) follow it. Param only, no Panel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import param

from fowt.dashboard.catalog import DashboardError
from fowt.dashboard.channels import DEFAULT_CHANNELS, ordered_channels
from fowt.dashboard.data import Results


class DashboardState(param.Parameterized):
    """What the page shows: a trial, its channels, a time window, the selected event."""

    trial = param.Integer(default=0, doc="trial number shown in the trajectory browser")
    channels = param.List(default=list(DEFAULT_CHANNELS), item_type=str, doc="channels shown, in order")
    window = param.Range(default=(0.0, 1500.0), doc="time window shown (s)")
    event = param.Integer(default=None, allow_None=True, doc="row of the events table shown, if any")
    message = param.String(default="", doc="a note for the user (bad input, missing product)")

    def __init__(self, results: Results, **params: Any):
        self.results = results
        params.setdefault("trial", int(results.trials[0]))
        params.setdefault("channels", [c for c in DEFAULT_CHANNELS if c in results.channels] or list(results.channels[:1]))
        params.setdefault("window", (float(results.time[0]), float(results.time[-1])))
        super().__init__(**params)

    @property
    def full_window(self) -> tuple[float, float]:
        return float(self.results.time[0]), float(self.results.time[-1])

    def set_trial(self, trial: Any) -> bool:
        """Show trial number ``trial``; a number not in the ensemble leaves the state as it was."""
        try:
            self.results.trial_index(trial)
        except DashboardError as exc:
            self.message = str(exc)
            return False
        self.message = ""
        self.trial = int(trial)
        return True

    def step_trial(self, step: int) -> None:
        index = self.results.trial_index(self.trial) + int(step)
        index = min(max(index, 0), self.results.n_trials - 1)
        self.set_trial(int(self.results.trials[index]))

    def set_channels(self, channels: Sequence[str]) -> None:
        """Show ``channels`` (unknown names are dropped; kept in the paper's order)."""
        chosen = [c for c in ordered_channels(list(channels)) if c in self.results.channels]
        if not chosen:
            self.message = "Choose at least one channel."
            return
        self.message = ""
        self.channels = chosen

    def set_window(self, start: Any, stop: Any) -> None:
        """Show times ``start``..``stop`` (clipped to the run; an empty window is refused)."""
        t0, t1 = self.full_window
        try:
            lo, hi = sorted((float(start), float(stop)))
        except (TypeError, ValueError):
            self.message = "The time window must be two numbers (seconds)."
            return
        if not (math.isfinite(lo) and math.isfinite(hi)):
            self.message = "The time window must be finite."
            return
        lo, hi = max(lo, t0), min(hi, t1)
        if hi <= lo:
            self.message = f"The time window must overlap the run ({t0:g}–{t1:g} s)."
            return
        self.message = ""
        self.window = (lo, hi)

    def reset_window(self) -> None:
        self.window = self.full_window

    def select_event(self, row: int | None) -> None:
        """Show event ``row`` of the events table: its trial and its window."""
        table = self.results.events()
        if row is None or table is None:
            self.event = None
            return
        if not 0 <= int(row) < len(table):
            self.message = f"There is no event row {row}."
            return
        record = table.iloc[int(row)]
        with param.parameterized.batch_call_watchers(self):
            self.event = int(row)
            self.set_trial(int(record["trial"]))
            self.set_window(record["window_start_s"], record["window_stop_s"])


__all__ = ["DashboardState"]
