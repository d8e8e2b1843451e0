"""The one pass over an ensemble (fowt.analysis.ensemble_pass) against slow NumPy reductions of the
whole array, for any block size, and one read of each stored chunk."""

from __future__ import annotations

import collections
import warnings

import numpy as np
import pytest
import xarray as xr
from zarr.storage import LocalStore

from fowt import store
from fowt.analysis.ensemble_pass import Needs, summarize_ensemble

N_TRIALS, N_TIME = 23, 97
NAMES = ("surge", "heave", "pitch")
Q = (0.0, 12.5, 50.0, 87.5, 100.0)
STRIDES = (1, 4, 7)


def ensemble(dtype=np.float32) -> xr.Dataset:
    rng = np.random.default_rng(5)
    data = {name: rng.normal(size=(N_TRIALS, N_TIME)).astype(dtype) for name in NAMES}
    data["surge"][3] = np.nan  # a diverged trial
    data["heave"][5, 10:40] = np.nan  # a gap
    data["pitch"][7, [2, 60]] = 9.0  # a tie, the first in an early block, the second in a late one
    data["pitch"][8, [11, 70]] = -9.0
    coords = {"trial": np.arange(N_TRIALS) + 100,
              "time": ("time", 500.0 + 0.5 * np.arange(N_TIME), {"units": "s", "long_name": "time"})}
    return xr.Dataset({name: (("trial", "time"), values, {"units": "m", "long_name": name})
                       for name, values in data.items()}, coords=coords)


NEEDS = Needs(band_variables=NAMES, percentiles=Q, extreme_variables=NAMES, channels=NAMES,
              pooled=tuple((name, stride) for name in NAMES for stride in STRIDES))


def reference_extreme(values: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Value and first sample of each row's extreme over the whole row (NaN, -1 for an all-NaN row)."""
    filled = np.where(np.isnan(values), -np.inf if kind == "max" else np.inf, values)
    sample = np.argmax(filled, axis=1) if kind == "max" else np.argmin(filled, axis=1)
    valid = ~np.isnan(values).all(axis=1)
    value = np.where(valid, values[np.arange(values.shape[0]), sample], np.nan)
    return value.astype(np.float64), np.where(valid, sample, -1)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("samples_per_block", [1, 10, N_TIME])
def test_the_pass_matches_numpy_over_the_whole_array(dtype, samples_per_block):
    ds = ensemble(dtype)
    itemsize = np.dtype(dtype).itemsize
    summary = summarize_ensemble(ds, NEEDS, max_block_bytes=itemsize * N_TRIALS * len(NAMES) * samples_per_block)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the all-NaN trial's columns
        for name in NAMES:
            values = ds[name].values.astype(np.float64)
            band = summary.band(name, np.asarray(Q))
            np.testing.assert_array_equal(band.percentiles, np.nanpercentile(values, Q, axis=0))
            np.testing.assert_array_equal(band.minimum, np.nanmin(values, axis=0))
            np.testing.assert_array_equal(band.maximum, np.nanmax(values, axis=0))
            assert band.n_missing == int(np.isnan(values).sum())
            for kind in ("max", "min"):
                extreme = summary.extremes[(name, kind)]
                value, sample = reference_extreme(values, kind)
                np.testing.assert_array_equal(extreme.value, value)
                np.testing.assert_array_equal(extreme.sample, sample)
                rows = np.flatnonzero(sample >= 0)
                for channel in NAMES:
                    expected = np.full(N_TRIALS, np.nan)
                    expected[rows] = ds[channel].values[rows, sample[rows]]
                    np.testing.assert_array_equal(extreme.channels[channel], expected)
            for stride in STRIDES:
                np.testing.assert_array_equal(summary.pooled[(name, stride)], values[:, ::stride].ravel())
    assert summary.extremes[("pitch", "max")].sample[7] == 2 and summary.extremes[("pitch", "min")].sample[8] == 11
    assert summary.extremes[("surge", "max")].sample[3] == -1 and not summary.extremes[("surge", "max")].valid[3]


def test_needs_join_without_repeats_and_the_bands_refuse_percentiles_not_computed():
    joined = Needs(band_variables=("surge",), percentiles=(50.0, 5.0)) | Needs(
        band_variables=("surge", "pitch"), percentiles=(95.0, 50.0), pooled=(("heave", 4),))
    assert joined.band_variables == ("surge", "pitch") and joined.percentiles == (5.0, 50.0, 95.0)
    assert joined.variables() == ("surge", "pitch", "heave")
    summary = summarize_ensemble(ensemble(), joined)
    with pytest.raises(ValueError, match="not all of"):
        summary.band("surge", np.array([5.0, 99.0]))


class CountingStore(LocalStore):
    """A local Zarr store that counts the reads of each key."""

    reads: collections.Counter

    async def get(self, key, prototype=None, byte_range=None):
        self.reads[key] += 1
        return await super().get(key, prototype, byte_range)


def counted(path) -> tuple[xr.Dataset, collections.Counter]:
    local = CountingStore(path, read_only=True)
    local.reads = collections.Counter()
    return xr.open_zarr(local, consolidated=True, chunks=None), local.reads


def test_every_stored_chunk_is_read_once_when_a_time_chunk_of_every_trial_fits(tmp_path):
    path = store.write_block(ensemble(), tmp_path / "block.zarr", chunk_trials=8, chunk_times=20)
    opened, reads = counted(path)
    one_chunk_of_every_trial = 4 * N_TRIALS * len(NAMES) * 20
    summarize_ensemble(opened, NEEDS, max_block_bytes=one_chunk_of_every_trial)
    chunks = {key: n for key, n in reads.items() if key.split("/")[0] in NAMES and "/c/" in key}
    assert len(chunks) == len(NAMES) * 3 * 5 and set(chunks.values()) == {1}  # 3 x 5 chunks per variable

    # a budget below one time chunk of every trial reads each chunk more than once
    opened, reads = counted(path)
    summarize_ensemble(opened, NEEDS, max_block_bytes=one_chunk_of_every_trial // 2)
    assert max(n for key, n in reads.items() if key.split("/")[0] in NAMES and "/c/" in key) > 1


def test_memory_stays_at_the_block_and_what_is_kept_not_the_ensemble(tmp_path):
    import tracemalloc

    rng = np.random.default_rng(2)
    n_trials, n_time = 64, 4000
    big = xr.Dataset(
        {name: (("trial", "time"), rng.normal(size=(n_trials, n_time)).astype(np.float32), {"units": "m", "long_name": name})
         for name in NAMES},
        coords={"trial": np.arange(n_trials), "time": ("time", np.arange(n_time) * 0.5, {"units": "s", "long_name": "time"})},
    )
    path = store.write_block(big, tmp_path / "big.zarr", chunk_trials=16, chunk_times=100)
    opened = xr.open_zarr(path, consolidated=True, chunks=None)
    needs = Needs(band_variables=NAMES, percentiles=Q, extreme_variables=NAMES, channels=NAMES,
                  pooled=tuple((name, 20) for name in NAMES))
    budget = 4 * n_trials * len(NAMES) * 100  # one time chunk of every trial: 77 kB
    tracemalloc.start()
    summary = summarize_ensemble(opened, needs, max_block_bytes=budget)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    kept = sum(a.nbytes for a in summary.pooled.values())
    ensemble_bytes = 4 * n_trials * n_time * len(NAMES)  # 3 MB
    assert peak < kept + ensemble_bytes / 2, (peak, kept, ensemble_bytes)  # 1.4 MB; holding the blocks: 4.3 MB
