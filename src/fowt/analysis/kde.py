"""A one-dimensional Gaussian KDE on a grid, summing only the kernels that matter.

``scipy.stats.gaussian_kde`` evaluates every sample's kernel at every point: n × m exponentials,
85 s for the twelve pooled-state PDFs of a 10,000-trial study (1.5 million samples each). A
kernel ``exp(−(x − xᵢ)²/2h²)`` is below 5e-32 of its peak beyond ``CUTOFF_BANDWIDTHS`` = 12
bandwidths, so each grid point sums the kernels of the (sorted) samples within that reach only, at
n × (points within 24 bandwidths) cost. The density is SciPy's to rounding wherever it exceeds
5e-32 of the largest value a single sample gives (1/(n h √(2π))); in gaps between far outliers,
where SciPy gives some 1e-38, it is 0.
"""

from __future__ import annotations

import math

import numpy as np

#: Kernels are summed within this many bandwidths of their sample (exp(−72) ≈ 5e-32 beyond).
CUTOFF_BANDWIDTHS: float = 12.0


def gaussian_kde_on_grid(samples: np.ndarray, x: np.ndarray, bandwidth: float) -> np.ndarray:
    """f(x_j) = Σᵢ exp(−(x_j − xᵢ)² / 2h²) / (n h √(2π)) at every point of ``x``.

    ``bandwidth`` is h (the unit of the samples); the result has the samples' inverse unit. Each
    sample contributes to the points within ``CUTOFF_BANDWIDTHS`` · h of it.
    """
    ordered = np.sort(np.asarray(samples, dtype=np.float64).ravel())
    x = np.asarray(x, dtype=np.float64)
    if ordered.size == 0:
        return np.full(x.size, np.nan)
    reach = CUTOFF_BANDWIDTHS * bandwidth
    first = np.searchsorted(ordered, x - reach, side="left")
    last = np.searchsorted(ordered, x + reach, side="right")
    density = np.zeros(x.size)
    for j in np.flatnonzero(last > first):
        z = (x[j] - ordered[first[j]:last[j]]) / bandwidth
        density[j] = np.exp(-0.5 * z * z).sum()
    return density / (ordered.size * bandwidth * math.sqrt(2.0 * math.pi))
