"""Reading an ensemble in blocks: its (trial, time) variables, chunk-aligned block lengths, block reads.

The analyses stream over the ensemble in blocks of at most ``max_block_bytes`` (float64), aligned
with the store's chunks where they can be, so that a 10,000-trial ensemble never has to be in
memory at once. A block changes only where a computation starts and ends, never its values.
"""

from __future__ import annotations

from typing import Iterator, Sequence

import numpy as np
import xarray as xr

from fowt.errors import FowtInputError
from fowt.variables import ordered_variables

DEFAULT_BLOCK_BYTES: int = 256 * 2**20
TRIAL_DIM = "trial"
TIME_DIM = "time"


def ensemble_variables(ensemble: xr.Dataset, variables: Sequence[str] | None = None) -> list[str]:
    """The data variables with both a ``trial`` and a ``time`` dim, in the paper's panel order.

    ``variables`` selects (and orders) a subset; a name that is missing or lacks the dims is an
    input error.
    """
    for dim in (TRIAL_DIM, TIME_DIM):
        if dim not in ensemble.dims:
            raise FowtInputError(f"ensemble: has no {dim!r} dimension (dims: {', '.join(map(str, ensemble.dims))})")
    eligible = [
        str(name)
        for name, da in ensemble.data_vars.items()
        if set(da.dims) == {TRIAL_DIM, TIME_DIM} and np.issubdtype(da.dtype, np.number)
    ]
    if variables is None:
        names = ordered_variables(eligible)
    else:
        names = list(dict.fromkeys(variables))
        for name in names:
            if name not in eligible:
                raise FowtInputError(
                    f"variable: {name!r} is not a numeric (trial, time) variable of the ensemble; "
                    f"available: {', '.join(ordered_variables(eligible)) or 'none'}"
                )
    if not names:
        raise FowtInputError("ensemble: no numeric variable with dims (trial, time)")
    if ensemble.sizes[TRIAL_DIM] < 1 or ensemble.sizes[TIME_DIM] < 1:
        raise FowtInputError("ensemble: it is empty (no trials or no time samples)")
    return names


def chunk_hint(da: xr.DataArray, dim: str) -> int | None:
    """The storage chunk length of ``da`` along ``dim`` (dask chunks or the on-disk encoding)."""
    if da.chunks is not None:
        sizes = da.chunksizes.get(dim)
        if sizes:
            return int(sizes[0])
    preferred = da.encoding.get("preferred_chunks") or {}
    if dim in preferred:
        return int(preferred[dim])
    chunks = da.encoding.get("chunks")
    if chunks is not None and len(chunks) == da.ndim:
        return int(chunks[da.dims.index(dim)])
    return None


def block_length(n_along: int, n_across: int, max_block_bytes: int, hint: int | None = None, *, itemsize: int = 8) -> int:
    """How many samples along a dim fit in a block of ``n_across`` × length values of ``itemsize`` bytes.

    The length is rounded down to a multiple of the storage chunk ``hint`` when at least one
    chunk fits, and is at least 1.
    """
    if isinstance(max_block_bytes, bool) or not isinstance(max_block_bytes, (int, np.integer)) or max_block_bytes < 1:
        raise FowtInputError(f"max_block_bytes: {max_block_bytes!r} is not allowed; use a positive integer")
    length = max(1, int(max_block_bytes) // (itemsize * max(1, n_across)))
    if hint and hint < length:
        length = (length // hint) * hint
    return min(length, n_along)


def iter_blocks(n: int, length: int) -> Iterator[slice]:
    """Consecutive slices of at most ``length`` covering ``range(n)``."""
    for start in range(0, n, length):
        yield slice(start, min(n, start + length))


def read_block(da: xr.DataArray, dtype: type = np.float64, **indexers: slice) -> np.ndarray:
    """The values of ``da[indexers]`` as ``dtype``, dims ordered (trial, time); loads only that block."""
    block = da.transpose(TRIAL_DIM, TIME_DIM).isel(indexers)
    return np.asarray(block.values, dtype=dtype)


def time_variable(ensemble: xr.Dataset) -> xr.Variable:
    """The ensemble's time coordinate (values and attrs) as an in-memory variable."""
    time = ensemble[TIME_DIM]
    return xr.Variable(TIME_DIM, np.asarray(time.values), attrs=dict(time.attrs))
