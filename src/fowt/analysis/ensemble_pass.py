"""One pass over an ensemble: what the bands, distributions, extremes and heave–pitch reductions need.

Those four analyses reduce the same (trial, time) variables. :func:`summarize_ensemble` reads the
ensemble once and keeps what a :class:`Needs` asks for:

- per-time statistics across the trials: percentiles (NumPy's linear method), minimum, maximum,
  and the count of NaNs (the bands);
- per-trial extremes: for each variable and kind (``max``, ``min``), the value, its sample index
  (the first one, as ``argmax`` over the whole row gives) and the value of each requested channel
  at that sample (the extremes and their co-occurrence table, the distributions' per-trial
  extremes, the heave–pitch PDFs at each trial's extreme);
- pooled samples: every ``stride``-th sample (0, stride, 2·stride, …) of every trial, in the order
  a read of whole trials gives (trial by trial), so their PDFs and fits are the same to the bit.

It reads blocks of *every* trial over a range of times, every variable wanted at once, of at most
``max_block_bytes`` in the stored dtype (float32 for a store; float64 otherwise), with the range a
whole number of the store's time chunks when one chunk fits: then each stored chunk is decoded
exactly once. Memory is the block plus what is kept, which grows with the trials, not with their
length × number: per trial, 2 extremes × channels per variable and ``n_time / stride`` pooled
samples per variable (about 170 MB at 10,000 trials and the study's settings, beside a block of
250 MB at most). A NaN (a diverged trial) is skipped by every statistic; a trial without a finite
sample has NaN extremes and sample index −1.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from fowt.analysis.blocks import (
    DEFAULT_BLOCK_BYTES,
    TIME_DIM,
    TRIAL_DIM,
    block_length,
    chunk_hint,
    ensemble_variables,
    iter_blocks,
    read_block,
)

EXTREME_KINDS: tuple[str, ...] = ("max", "min")


def _union(*groups: Sequence) -> tuple:
    return tuple(dict.fromkeys(item for group in groups for item in group))


@dataclass(frozen=True)
class Needs:
    """What reductions need from the pass; ``a | b`` needs both."""

    band_variables: tuple[str, ...] = ()
    percentiles: tuple[float, ...] = ()
    extreme_variables: tuple[str, ...] = ()
    channels: tuple[str, ...] = ()
    pooled: tuple[tuple[str, int], ...] = ()

    def __or__(self, other: Needs) -> Needs:
        return Needs(
            _union(self.band_variables, other.band_variables),
            tuple(sorted({*self.percentiles, *other.percentiles})),
            _union(self.extreme_variables, other.extreme_variables),
            _union(self.channels, other.channels),
            _union(self.pooled, other.pooled),
        )

    def variables(self) -> tuple[str, ...]:
        """Every variable the pass must read."""
        return _union(self.band_variables, self.extreme_variables, self.channels, (name for name, _ in self.pooled))


@dataclass
class TimeStatistics:
    """Statistics across the trials at every time: ``percentiles`` ``(len(q), n_time)``,
    ``minimum`` and ``maximum`` ``(n_time,)`` (NaN where every trial is NaN), ``n_missing`` NaNs."""

    percentiles: np.ndarray
    minimum: np.ndarray
    maximum: np.ndarray
    n_missing: int = 0


@dataclass
class Extreme:
    """One variable's per-trial maximum or minimum: ``value`` and ``sample`` ``(n_trials,)`` (NaN and
    −1 for a trial without a finite sample) and each channel's value at that sample."""

    value: np.ndarray
    sample: np.ndarray
    channels: dict[str, np.ndarray]

    @classmethod
    def empty(cls, n_trials: int, channels: Sequence[str]) -> Extreme:
        return cls(np.full(n_trials, np.nan), np.full(n_trials, -1, dtype=np.int64),
                   {c: np.full(n_trials, np.nan) for c in channels})

    @property
    def valid(self) -> np.ndarray:
        """Which trials have a finite sample."""
        return self.sample >= 0

    def update(self, kind: str, block: np.ndarray, blocks: Mapping[str, np.ndarray], start: int) -> None:
        """Merge the extremes of a block of samples ``start`` … of every trial: a later block wins
        only with a strictly larger (smaller) value, so the first sample of the extreme is kept."""
        finite = ~np.isnan(block)
        if kind == "max":
            filled = np.where(finite, block, -np.inf)
            local = np.argmax(filled, axis=1)
        else:
            filled = np.where(finite, block, np.inf)
            local = np.argmin(filled, axis=1)
        best = filled[np.arange(block.shape[0]), local]
        with np.errstate(invalid="ignore"):  # NaN: no extreme yet, taken by the first test
            better = best > self.value if kind == "max" else best < self.value
        take = np.flatnonzero(finite.any(axis=1) & ((self.sample < 0) | better))
        at = local[take]
        self.sample[take] = start + at
        self.value[take] = block[take, at]
        for channel, values in self.channels.items():
            values[take] = blocks[channel][take, at]


@dataclass
class EnsembleSummary:
    """What :func:`summarize_ensemble` kept: ``bands[name]``, ``extremes[(name, kind)]`` and
    ``pooled[(name, stride)]`` (float64), over ``percentiles`` (sorted, %)."""

    percentiles: np.ndarray
    bands: dict[str, TimeStatistics]
    extremes: dict[tuple[str, str], Extreme]
    pooled: dict[tuple[str, int], np.ndarray]

    def band(self, name: str, percentiles: np.ndarray) -> TimeStatistics:
        """The time statistics of ``name`` at the ``percentiles`` (a subset of the pass's)."""
        stats = self.bands[name]
        rows = np.minimum(np.searchsorted(self.percentiles, percentiles), self.percentiles.size - 1)
        if not np.array_equal(self.percentiles[rows], percentiles):
            raise ValueError(f"the pass has the percentiles {self.percentiles.tolist()}, not all of {list(percentiles)}")
        return TimeStatistics(stats.percentiles[rows], stats.minimum, stats.maximum, stats.n_missing)


def _block_dtype(da: xr.DataArray) -> type:
    return np.float32 if da.dtype == np.float32 else np.float64


def _time_statistics(block: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Percentiles (len(q), n), min (n) and max (n) over the trials (axis 0) in float64, and the count of NaNs."""
    # each time's trials contiguous: NumPy partitions a row twice as fast as a strided column
    by_time = np.ascontiguousarray(block.T, dtype=np.float64)
    n_missing = int(np.isnan(by_time).sum())
    if n_missing == 0:
        return np.percentile(by_time, q, axis=1), by_time.min(axis=1), by_time.max(axis=1), 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN times give NaN, as they should
        return np.nanpercentile(by_time, q, axis=1), np.nanmin(by_time, axis=1), np.nanmax(by_time, axis=1), n_missing


def summarize_ensemble(
    ensemble: xr.Dataset, needs: Needs, *, max_block_bytes: int = DEFAULT_BLOCK_BYTES
) -> EnsembleSummary:
    """Read the ``needs`` of the reductions from ``ensemble`` in one pass (the module docstring)."""
    names = ensemble_variables(ensemble, needs.variables())
    n_trials, n_time = int(ensemble.sizes[TRIAL_DIM]), int(ensemble.sizes[TIME_DIM])
    q = np.asarray(needs.percentiles, dtype=np.float64)
    itemsize = max(np.dtype(_block_dtype(ensemble[name])).itemsize for name in names)
    length = block_length(n_time, n_trials * len(names), max_block_bytes, chunk_hint(ensemble[names[0]], TIME_DIM),
                          itemsize=itemsize)
    bands = {name: TimeStatistics(np.empty((q.size, n_time)), np.empty(n_time), np.empty(n_time))
             for name in needs.band_variables}
    extremes = {(name, kind): Extreme.empty(n_trials, needs.channels)
                for name in needs.extreme_variables for kind in EXTREME_KINDS}
    pieces: dict[tuple[str, int], list[np.ndarray]] = {key: [] for key in needs.pooled}
    for sl in iter_blocks(n_time, length):
        blocks = {name: read_block(ensemble[name], time=sl, dtype=_block_dtype(ensemble[name])) for name in names}
        for name, stats in bands.items():
            stats.percentiles[:, sl], stats.minimum[sl], stats.maximum[sl], missing = _time_statistics(blocks[name], q)
            stats.n_missing += missing
        for (name, kind), extreme in extremes.items():
            extreme.update(kind, blocks[name], blocks, sl.start)
        for (name, stride), parts in pieces.items():
            parts.append(blocks[name][:, (-sl.start) % stride :: stride].copy())  # a view would hold the block
        del blocks
    pooled = {key: np.hstack(parts).astype(np.float64).ravel() for key, parts in pieces.items()}
    return EnsembleSummary(q, bands, extremes, pooled)


__all__ = ["EXTREME_KINDS", "EnsembleSummary", "Extreme", "Needs", "TimeStatistics", "summarize_ensemble"]
