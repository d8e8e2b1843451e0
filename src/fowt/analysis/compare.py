"""Two studies of the same trials side by side: ensemble statistics and their paired differences.

Studies that draw the same wind and wave streams for trial i (same ``seed_root``, same trials)
differ only by what the user changed (a rotor table, a physics switch), so their difference is
measured pairwise: a bootstrap over trials resamples the *same* trials in both studies.

The statistics are those the paper's band figures show, per channel ``v`` (trial × time):

- ``median``: the time mean of the per-time median across trials, mean_t P50_t(v);
- ``band_width``: the time mean of the 12.5–87.5 % band width, mean_t [P87.5_t(v) − P12.5_t(v)];
- ``envelope``: the time mean of the per-time range across trials, mean_t [max_t(v) − min_t(v)].

Each row gives both values, the relative difference (b − a)/|a| and its paired bootstrap
interval. Compute only: the figure is :func:`fowt.figures.style.plot_comparison`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from fowt.errors import FowtInputError

#: The channels compared by default: the paper's band figures.
CHANNELS = ("surge", "surge_velocity", "heave", "heave_velocity", "pitch", "pitch_rate", "rotor_speed")
STATISTICS = ("median", "band_width", "envelope")
BAND_PERCENTILES = (12.5, 50.0, 87.5)


def ensemble_statistics(values: np.ndarray) -> np.ndarray:
    """``[median, band_width, envelope]`` of one channel, ``values`` of shape (trial, time), in its units."""
    low, median, high = np.percentile(values, BAND_PERCENTILES, axis=0)
    return np.array([median.mean(), (high - low).mean(), (values.max(axis=0) - values.min(axis=0)).mean()])


def relative_differences(reference: np.ndarray, other: np.ndarray) -> np.ndarray:
    """(b − a) of each statistic over its scale: the reference's band width for the median, |a| otherwise."""
    scale = np.abs(np.array([reference[1], reference[1], reference[2]]))
    return (other - reference) / scale


def _paired_trials(a: xr.Dataset, b: xr.Dataset) -> None:
    if a.sizes.get("trial") != b.sizes.get("trial") or not np.array_equal(a.trial.values, b.trial.values):
        raise FowtInputError("compare: the two ensembles hold different trials; a paired comparison needs the same ones")
    for seed in ("wind_seed", "wave_seed"):
        if seed in a.coords and seed in b.coords and not np.array_equal(a[seed].values, b[seed].values):
            raise FowtInputError(f"compare: the two ensembles' {seed}s differ; compare studies of the same seed_root")


def compare_ensembles(
    a: xr.Dataset,
    b: xr.Dataset,
    names: tuple[str, str] = ("a", "b"),
    channels: Sequence[str] = CHANNELS,
    *,
    n_boot: int = 200,
    confidence: float = 0.95,
    stride: int = 1,
    seed: int = 0,
) -> pd.DataFrame:
    """One row per (channel, statistic): both studies' values, b − a, the relative difference and its interval.

    ``stride`` thins the time axis (every ``stride``-th sample) to bound the bootstrap's cost; the
    point values always use every sample.
    """
    _paired_trials(a, b)
    if n_boot < 0 or not 0.0 < confidence < 1.0 or stride < 1:
        raise FowtInputError(f"compare: n_boot {n_boot}, confidence {confidence}, stride {stride}: "
                             "use n_boot >= 0, 0 < confidence < 1 and stride >= 1")
    rng = np.random.default_rng(seed)
    n_trials = a.sizes["trial"]
    draws = rng.integers(0, n_trials, size=(n_boot, n_trials))
    tail = 100.0 * (1.0 - confidence) / 2.0
    rows = []
    for channel in channels:
        if channel not in a or channel not in b:
            raise FowtInputError(f"compare: channel {channel!r} is not in both ensembles")
        values_a = a[channel].transpose("trial", "time").values.astype(np.float64)
        values_b = b[channel].transpose("trial", "time").values.astype(np.float64)
        point_a, point_b = ensemble_statistics(values_a), ensemble_statistics(values_b)
        thin_a, thin_b = values_a[:, ::stride], values_b[:, ::stride]
        boot = np.array([
            relative_differences(ensemble_statistics(thin_a[pick]), ensemble_statistics(thin_b[pick])) for pick in draws
        ]).reshape(n_boot, len(STATISTICS))
        low, high = (np.percentile(boot, [tail, 100.0 - tail], axis=0) if n_boot else (np.full(3, np.nan),) * 2)
        relative = relative_differences(point_a, point_b)
        for k, statistic in enumerate(STATISTICS):
            rows.append({
                "channel": channel,
                "units": a[channel].attrs.get("units", ""),
                "statistic": statistic,
                names[0]: point_a[k],
                names[1]: point_b[k],
                "difference": point_b[k] - point_a[k],
                "relative_difference": relative[k],
                "ci_low": low[k],
                "ci_high": high[k],
            })
    table = pd.DataFrame(rows)
    table.attrs.update(n_trials=n_trials, n_boot=n_boot, confidence=confidence, stride=stride, studies=list(names))
    return table
