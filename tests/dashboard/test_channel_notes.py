"""The dashboard says what a channel's name does not (fowt.variables.CHANNEL_NOTES): in the
trajectory panels' tooltips, in the legend above them and in the distributions' caption."""

from __future__ import annotations

import html

import numpy as np
import pytest
import xarray as xr

pytest.importorskip("bokeh")

from bokeh.models import HoverTool, Range1d

from fowt.dashboard.channels import channel_label
from fowt.dashboard.figures import channel_figure, distribution_caption, legend_html
from fowt.variables import CHANNEL_NOTES, VARIABLES

#: the channels whose notes explain what a reader would take for a bug
QUIRKS = ("pitch_acceleration", "tendon_tension")


class ResultsStub:
    """What channel_figure and legend_html read of a fowt.dashboard.data.Results: the time axis,
    the channels, their labels and the (here absent) bands."""

    def __init__(self) -> None:
        self.time = np.arange(0.0, 50.0, 0.5)
        self.channels = list(VARIABLES)

    def bands(self) -> None:
        return None

    def label(self, name: str) -> str:
        return channel_label(name, "1")


def tooltip_text(fig) -> str:
    hovers = [tool for tool in fig.tools if isinstance(tool, HoverTool)]
    assert len(hovers) == 1
    tooltips = hovers[0].tooltips
    return tooltips if isinstance(tooltips, str) else " ".join(f"{k} {v}" for k, v in tooltips)


@pytest.mark.parametrize("name", list(VARIABLES))
def test_a_trajectory_panel_hovers_its_value_and_its_channels_note(name):
    fig, _ = channel_figure(ResultsStub(), name, Range1d(0.0, 50.0))
    text = tooltip_text(fig)
    assert "@value" in text and "@time" in text
    if name in CHANNEL_NOTES:
        assert html.escape(CHANNEL_NOTES[name]) in text
    assert "…" not in fig.title.text


def test_the_legend_above_the_panels_says_the_quirks():
    legend = legend_html(ResultsStub(), "trial 3")
    for name in QUIRKS:
        assert html.escape(CHANNEL_NOTES[name]) in legend


def test_the_distributions_caption_says_the_notes_of_the_channels_it_shows():
    dist = xr.Dataset({f"{name}_hist_density": ("bin", np.ones(3)) for name in ("surge", *QUIRKS)})
    caption = distribution_caption(dist)
    for name in ("surge", *QUIRKS):
        assert CHANNEL_NOTES[name].replace("_", r"\_") in caption
    assert CHANNEL_NOTES["heave"] not in caption
