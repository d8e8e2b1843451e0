"""fowt.figures.compare: several studies' bands overlaid, and the findings' forest plot."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from fowt.analysis.bands import compute_bands
from fowt.analysis.compare import StudyProducts, compare_many
from fowt.errors import FowtInputError
from fowt.figures.compare import plot_findings, plot_study_bands


def motions(offset: float = 0.0, n_trials: int = 60, n_time: int = 40) -> xr.Dataset:
    rng = np.random.default_rng(0)
    data = {name: (("trial", "time"), rng.normal(offset + i, 1.0, size=(n_trials, n_time)), {"units": "m"})
            for i, name in enumerate(("surge", "heave", "pitch"))}
    coords = {"trial": np.arange(n_trials), "time": np.arange(n_time) * 0.5}
    return xr.Dataset(data, coords=coords)


def test_the_study_bands_overlay_every_study(tmp_path):
    bands = {"paper": compute_bands(motions()), "corrected": compute_bands(motions(0.3))}
    path = plot_study_bands(bands, tmp_path / "bands.png")
    assert path == tmp_path / "bands.png" and path.stat().st_size > 10_000
    with pytest.raises(FowtInputError, match="no percentile band of 'tendon_tension'"):
        plot_study_bands(bands, tmp_path / "x.png", variables=("tendon_tension",))


def test_the_forest_plot_draws_every_finding_of_every_study(tmp_path):
    studies = [StudyProducts(name, motions(offset)) for name, offset in (("paper", 0.0), ("corrected", 0.4),
                                                                         ("same", 0.0))]
    table = compare_many(studies, "paper", n_boot=20, stride=4)
    assert set(table["verdict"]) == {"survives", "changes"}
    path = plot_findings(table, tmp_path / "findings.png")
    assert path.stat().st_size > 10_000
    with pytest.raises(FowtInputError, match="lacks 'verdict'"):
        plot_findings(table.drop(columns="verdict"), tmp_path / "x.png")
