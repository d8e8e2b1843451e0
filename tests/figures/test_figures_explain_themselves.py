"""The figures explain themselves: no title cut with "…", every channel's note
(fowt.variables.CHANNEL_NOTES) said whole where the channel is shown, legends off the data, every
axes with tick labels named, no panel left empty.

Each figure is rendered to a PNG from a small synthetic ensemble carrying the paper preset's
attributes (the pitch acceleration a per-sample difference, the tension the negative diagnostic),
and the Figure behind it is inspected after its draw.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.legend import Legend
from matplotlib.text import Text

from fowt.analysis import heave_pitch, reruns
from fowt.analysis.bands import compute_bands
from fowt.analysis.distributions import compute_distributions
from fowt.analysis.extremes import fit_gev
from fowt.figures import style
from fowt.figures.bands import plot_bands
from fowt.figures.distributions import plot_distributions
from fowt.figures.events import (
    EVENT_VARIABLES,
    WIND_DROP_EXTRA,
    plot_event,
    plot_gev,
    plot_heave_pitch,
    plot_reruns,
)
from fowt.figures.steady import plot_steady
from fowt.model.trajectories import PAPER_TENSION_NAME
from fowt.variables import CHANNEL_NOTES, PAPER_ACCELERATION_ATTRS, VARIABLES, cf_attrs

#: mean and spread of each synthetic channel, near the study's values
LEVELS: dict[str, tuple[float, float]] = {
    "wind_speed": (20.0, 2.0), "wave_elevation": (0.0, 1.0), "surge": (10.0, 1.0), "surge_velocity": (0.0, 0.2),
    "heave": (0.0, 0.05), "heave_velocity": (0.0, 0.02), "pitch": (1.0, 0.3), "pitch_rate": (0.0, 0.2),
    "pitch_acceleration": (0.0, 0.05), "rotor_speed": (12.0, 0.3), "blade_pitch": (10.0, 2.0),
    "tendon_tension": (-3.8e6, 2e4),
}
DT_S = 0.5


def paper_attrs(name: str) -> dict[str, str]:
    """The attributes the paper preset stores (fowt.model.trajectories.to_dataset)."""
    attrs = cf_attrs(name)
    if name == "pitch_acceleration":
        attrs.update(PAPER_ACCELERATION_ATTRS)
    if name == "tendon_tension":
        attrs["long_name"] = PAPER_TENSION_NAME
    return attrs


def smooth_noise(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Unit-variance noise smoothed over 21 samples, along the last axis."""
    raw = rng.standard_normal((*shape[:-1], shape[-1] + 20))
    return np.apply_along_axis(lambda row: np.convolve(row, np.ones(21) / np.sqrt(21), "valid"), -1, raw)


@pytest.fixture(scope="module")
def ensemble() -> xr.Dataset:
    rng = np.random.default_rng(0)
    n_trials, n_time = 30, 401
    data = {name: (("trial", "time"), mean + spread * smooth_noise(rng, (n_trials, n_time)), paper_attrs(name))
            for name, (mean, spread) in LEVELS.items()}
    time = ("time", np.arange(n_time) * DT_S, {"units": "s", "long_name": "time since the end of the spin-up"})
    return xr.Dataset(data, coords={"trial": np.arange(n_trials), "time": time})


@pytest.fixture(scope="module")
def bands(ensemble) -> xr.Dataset:
    return compute_bands(ensemble, (12.5, 37.5, 50, 62.5, 87.5))


#: the re-runs' record and the event's window on it
RERUN_TIME = np.arange(0.0, 600.5, DT_S)
RERUN_WINDOW = (250.0, 400.0)


def rerun_trajectory(seed: int, anomalous: bool) -> xr.Dataset:
    """Pitch rate and heave: oscillations whose amplitude triples over the window when ``anomalous``."""
    rng = np.random.default_rng(seed)
    ramp = np.clip(np.minimum(RERUN_TIME - 200.0, 450.0 - RERUN_TIME) / 50.0, 0.0, 1.0)
    amplitude = 1.0 + 0.1 * smooth_noise(rng, RERUN_TIME.shape) + (2.0 * ramp if anomalous else 0.0)
    pitch_rate = 0.3 * amplitude * np.sin(2 * np.pi * RERUN_TIME / 6.0 + rng.uniform(0, 2 * np.pi))
    heave = 0.05 * amplitude * np.sin(2 * np.pi * RERUN_TIME / 20.0 + rng.uniform(0, 2 * np.pi))
    return xr.Dataset({"pitch_rate": ("time", pitch_rate, paper_attrs("pitch_rate")),
                       "heave": ("time", heave, paper_attrs("heave"))}, coords={"time": RERUN_TIME})


def rerun_families() -> dict[str, xr.Dataset]:
    def family(seeds: range, anomalous: bool) -> xr.Dataset:
        return xr.concat([rerun_trajectory(s, anomalous) for s in seeds], dim="realization")

    families = {"same_wind_new_waves": family(range(10, 15), True),
                "same_wind_still_water": family(range(40, 41), True),
                "same_waves_new_wind": family(range(20, 25), False),
                "same_waves_constant_wind": family(range(41, 42), False)}
    for ds in families.values():
        ds.attrs["event_trial"] = 7
    return families


def steady_cases() -> xr.Dataset:
    """Two steady cases settling on their means (fowt.analysis.steady.run_steady's layout)."""
    time = np.arange(401) * DT_S
    data: dict[str, tuple] = {}
    for name in ("surge", "heave", "pitch", "rotor_speed"):
        mean, spread = LEVELS[name]
        rows = np.stack([mean + (k + 1) * spread * np.exp(-time / 30.0) for k in range(2)])
        data[name] = (("case", "time"), rows, cf_attrs(name))
        data[f"{name}_mean"] = (("case",), rows[:, -100:].mean(axis=1), cf_attrs(name))
    coords = {"case": [0, 1], "case_label": ("case", ["11 m/s", "20 m/s"]), "time": ("time", time, {"units": "s"})}
    return xr.Dataset(data, coords=coords, attrs={"summary_window_s": 50.0})


# -- each figure, with the channels it shows -------------------------------------------------------


def draw_bands(ensemble, bands, path):
    plot_bands(bands, path)
    return list(VARIABLES)


def draw_distributions(ensemble, bands, path):
    plot_distributions(compute_distributions(ensemble, bins=20, stride=4), path)
    return list(VARIABLES)


def draw_event(ensemble, bands, path):
    event = {"trial": 3, "category": "wind_drop_surge", "start_s": 60.0, "end_s": 120.0, "score": 2.5}
    plot_event(ensemble.sel(trial=[3]), bands, event, path)
    return [*EVENT_VARIABLES, *WIND_DROP_EXTRA]


def gev_drawer(name: str) -> Callable:
    def draw_gev(ensemble, bands, path):
        maxima = ensemble[name].max("time").values
        plot_gev(maxima, fit_gev(maxima, n_boot=20, kind="max"), path, variable=name,
                 units=ensemble[name].attrs["units"])
        return [name]
    return draw_gev


def draw_heave_pitch(ensemble, bands, path):
    scatters = [heave_pitch.binned_scatter(ensemble, "heave", "pitch", bins=15, stride=4),
                heave_pitch.binned_scatter(ensemble, "pitch", "heave", bins=15, stride=4)]
    plot_heave_pitch(scatters, heave_pitch.conditional_pdfs(ensemble, bins=15, stride=4), path)
    return ["heave", "pitch"]


def draw_reruns(ensemble, bands, path, raw=()):
    families = rerun_families()
    original = rerun_trajectory(1, True)
    _, numbers = reruns.verdict(original, families["same_wind_new_waves"], families["same_waves_new_wind"],
                                RERUN_WINDOW)
    plot_reruns(original, families, RERUN_WINDOW, path, attribution=numbers, raw=raw)
    return ["pitch_rate", *raw]


def draw_reruns_with_raw_heave(ensemble, bands, path):
    return draw_reruns(ensemble, bands, path, raw=("heave",))


def draw_steady(ensemble, bands, path):
    plot_steady(steady_cases(), path)
    return ["surge", "heave", "pitch", "rotor_speed"]


FIGURES: dict[str, Callable] = {
    "bands": draw_bands,
    "distributions": draw_distributions,
    "event": draw_event,
    "gev_pitch_acceleration": gev_drawer("pitch_acceleration"),
    "gev_tendon_tension": gev_drawer("tendon_tension"),
    "heave_pitch": draw_heave_pitch,
    "reruns": draw_reruns,
    "reruns_raw": draw_reruns_with_raw_heave,
    "steady": draw_steady,
}
#: the figures whose legends were drawn on the data (the figure-level legends of the others too)
LEGEND_FIGURES = ("heave_pitch", "reruns", "reruns_raw", "bands", "distributions", "event")


@pytest.fixture(scope="module")
def rendered(ensemble, bands, tmp_path_factory):
    """``render(name) -> (figure, channels shown)``: the figure as saved to a PNG, drawn again for
    the layout to be measured; each figure is rendered once for all the tests."""
    folder = tmp_path_factory.mktemp("figures")
    save = style.save_figure
    cache: dict[str, tuple] = {}

    def render(name):
        if name not in cache:
            saved = []

            def keep(fig, path, **kwargs):
                saved.append(fig)
                return save(fig, path, **kwargs)

            path = folder / f"{name}.png"
            with pytest.MonkeyPatch.context() as patch:
                patch.setattr(style, "save_figure", keep)
                channels = FIGURES[name](ensemble, bands, str(path))
            assert path.stat().st_size > 10_000
            fig = saved[-1]
            fig.canvas.draw()
            cache[name] = fig, channels
        return cache[name]

    return render


def texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def all_axes(fig) -> list[Axes]:
    """Every axes of ``fig``, those of its subfigures too."""
    return fig.findobj(Axes)


def legends(fig) -> list[Legend]:
    """Every legend of ``fig``: of the figure, its subfigures and its axes."""
    return fig.findobj(Legend)


@pytest.mark.parametrize("name", list(FIGURES))
def test_no_text_is_cut_and_every_shown_channel_has_its_note(rendered, name):
    fig, channels = rendered(name)
    cut = [text for text in texts(fig) if "…" in text]
    assert not cut, f"{name}: texts cut with an ellipsis: {cut}"
    said = " ".join(" ".join(texts(fig)).split())  # the caption wraps its lines
    for channel in channels:
        if channel in CHANNEL_NOTES:
            assert CHANNEL_NOTES[channel] in said, f"{name}: the note of {channel} is not said whole"


@pytest.mark.parametrize("name", LEGEND_FIGURES)
def test_legends_are_off_the_data(rendered, name):
    fig, _ = rendered(name)
    renderer = fig.canvas.get_renderer()
    found = legends(fig)
    assert found, f"{name}: no legend"
    for legend in found:
        box = legend.get_window_extent(renderer)
        for ax in all_axes(fig):
            assert not box.overlaps(ax.get_window_extent(renderer)), (
                f"{name}: the legend {[t.get_text() for t in legend.get_texts()][:3]} lies on the axes "
                f"{ax.get_title()!r}")


@pytest.mark.parametrize("name", list(FIGURES))
def test_every_axes_with_tick_labels_names_its_x_axis_and_none_is_empty(rendered, name):
    fig, _ = rendered(name)
    for ax in all_axes(fig):
        shows_ticks = any(label.get_visible() and label.get_text() for label in ax.get_xticklabels())
        if shows_ticks:
            assert ax.get_xlabel(), f"{name}: the axes {ax.get_title()!r} shows x ticks but no x label"
        assert ax.has_data() or (not ax.axison and ax.texts), f"{name}: the axes {ax.get_title()!r} is empty"


@pytest.mark.parametrize("name", ["reruns", "reruns_raw"])
def test_the_rerun_shares_panel_spans_both_columns(rendered, name):
    fig, _ = rendered(name)
    renderer = fig.canvas.get_renderer()
    axes = all_axes(fig)
    shares = [ax for ax in axes if ax.get_xlabel().startswith("share")]
    traces = [ax.get_window_extent(renderer) for ax in axes if ax.get_xlabel() != shares[0].get_xlabel()]
    assert len(shares) == 1 and len(traces) == 2 * (2 if name == "reruns_raw" else 1)
    box = shares[0].get_window_extent(renderer)
    left_middle = min(0.5 * (t.x0 + t.x1) for t in traces)
    right_middle = max(0.5 * (t.x0 + t.x1) for t in traces)
    assert box.x0 < left_middle and box.x1 > right_middle, "the shares panel leaves a quadrant empty"
