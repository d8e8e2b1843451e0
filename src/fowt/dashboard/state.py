"""The dashboard's state: what a session's page shows, validated (:class:`DashboardState`).

The state holds the trial, the channels, the time window, the selected event and a message for
the user; input that does not fit the results (a trial not in the ensemble, an unknown channel,
an empty window) leaves it as it was and says why in ``message``. The views
(:mod:`fowt.dashboard.views`) follow it. :func:`read_query` reads the page's URL
(``?trial=&study=&compare=``) the same way: what it cannot use becomes a note. Param only, no Panel.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any
from urllib.parse import parse_qsl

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


#: The query parameters of the page's URL, in the order it writes them.
PAGE_PARAMETERS = ("trial", "study", "compare")
#: The longest value read from the URL, checked before it is decoded: a study name has at most
#: 64 characters (fowt.dashboard.studies), a trial number far fewer. Anything longer is no value
#: the page could use, whatever it holds.
MAX_PARAMETER_CHARS = 64
#: A trial number as the URL may give it: ASCII digits only (``str.isdigit`` also accepts "²",
#: which ``int`` refuses), at most 12 of them.
TRIAL_NUMBER = re.compile(r"-?[0-9]{1,12}")


@dataclass(frozen=True)
class PageQuery:
    """What the page's URL asks for (None: not asked, or not usable) and a note per unusable part."""

    trial: int | str | None = None
    study: str | None = None
    compare: str | None = None
    notes: tuple[str, ...] = ()


def read_query(args: Mapping[str, Sequence[bytes | str]]) -> PageQuery:
    """The page's parameters in ``args`` (the URL's query: name -> values, as Panel's ``session_args``).

    Never raises. A parameter given more than once, longer than :data:`MAX_PARAMETER_CHARS`
    (measured before decoding) or not UTF-8 is ignored, and so is a parameter the page does not
    read; each gets a note. A trial that is not a number is kept as text, for the page to say it
    is no trial of the ensemble.
    """
    values: dict[str, str] = {}
    notes: list[str] = []
    unknown = [name for name in args if name not in PAGE_PARAMETERS]
    if unknown:
        listed = ", ".join(_shown(name) for name in unknown[:3])
        if len(unknown) > 3:
            listed += f" and {len(unknown) - 3} more"
        notes.append(f"The URL's {listed} {'is' if len(unknown) == 1 else 'are'} not read by this page "
                     f"(its parameters are {', '.join(PAGE_PARAMETERS)}).")
    for name in PAGE_PARAMETERS:
        given = list(args.get(name) or ())
        if len(given) > 1:
            notes.append(f"The URL gives {name} {len(given)} times; give it once. It is ignored.")
            continue
        if not given:
            continue
        raw = given[0]
        if len(raw) > MAX_PARAMETER_CHARS:
            notes.append(f"The URL's {name} is {len(raw):,} characters long; the page reads values of at most "
                         f"{MAX_PARAMETER_CHARS}. It is ignored.")
            continue
        try:
            text = (raw.decode("utf-8") if isinstance(raw, bytes) else str(raw)).strip()
        except UnicodeDecodeError:
            notes.append(f"The URL's {name} is not UTF-8 text. It is ignored.")
            continue
        if text:
            values[name] = text
    trial = values.get("trial")
    return PageQuery(trial=int(trial) if trial is not None and TRIAL_NUMBER.fullmatch(trial) else trial,
                     study=values.get("study"), compare=values.get("compare"), notes=tuple(notes))


def page_parameters(search: str) -> dict[str, str]:
    """The page's parameters in a URL's query string (``?trial=3&study=paper``), as text; any other
    parameter, or any value longer than :data:`MAX_PARAMETER_CHARS`, is left out. Never raises."""
    return {name: value for name, value in parse_qsl(search.removeprefix("?"))
            if name in PAGE_PARAMETERS and len(value) <= MAX_PARAMETER_CHARS}


def _shown(text: str, limit: int = 24) -> str:
    """``text`` quoted, cut to ``limit`` characters: a URL can hold anything, a note stays one line."""
    return repr(text) if len(text) <= limit else f"{text[:limit - 4]!r}…"


__all__ = ["MAX_PARAMETER_CHARS", "PAGE_PARAMETERS", "DashboardState", "PageQuery", "page_parameters", "read_query"]
