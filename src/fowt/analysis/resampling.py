"""Statistics of many bootstrap resamples at once, each resample given by its counts.

A resample of n trials with replacement is a row of counts (how often each trial was drawn), so
statistics that are sums over trials become matrix products, and the rest need not build the
resampled arrays:

- :func:`resampled_percentiles`: per-time percentiles across trials (``np.percentile``, linear)
  of every resample, exactly, from one sort per time column;
- :func:`pair_sums` and :func:`pooled_r`: Pearson's r of pooled pairs for any resample of the
  trials (``counts @ pair_sums(x, y)``);
- :func:`fit_gev_weighted`: the maximum-likelihood GEV fit (SciPy's ``genextreme``, shape ``c``)
  of every resample, all at once.

Used by :mod:`fowt.analysis.compare` for its paired bootstrap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def resampled_percentiles(values: np.ndarray, counts: np.ndarray, percentiles: Sequence[float]) -> np.ndarray:
    """``np.percentile(values[pick], percentiles, axis=0)`` (linear) of every resample, shape (resample, q, time).

    ``counts[r, i]`` is how often resample r drew trial i (``values``: finite, trial × time).
    The resample's order statistic k of a time column is the sorted value where the cumulative
    count in sorted order first exceeds k. That crossing lies within a few √n of k, so only a
    window of the sorted column is summed; the counts before the window come from one matrix
    product. A column whose crossing leaves the window is summed whole: the result is exact.
    """
    n = values.shape[0]
    order = np.argsort(values, axis=0, kind="stable")
    ranks = np.empty_like(order)
    np.put_along_axis(ranks, order, np.arange(n)[:, None], axis=0)
    ordered = np.take_along_axis(values, order, axis=0)
    by_trial = np.ascontiguousarray(counts.T, dtype=np.int32)
    out = np.empty((counts.shape[0], len(percentiles), values.shape[1]))
    for q_index, q in enumerate(percentiles):
        position = q / 100.0 * (n - 1)
        k = int(math.floor(position))
        ks, fraction = (k, min(k + 1, n - 1)), position - k
        # six standard deviations of a resample's count below the position, and a margin
        half = int(math.ceil(6.0 * math.sqrt(n * (q / 100.0) * (1.0 - q / 100.0)))) + 16
        window = (max(0, k - half), min(n, ks[1] + half + 1))
        before = counts.astype(np.float64) @ (ranks < window[0]).astype(np.float64)
        for column in range(values.shape[1]):
            low, high = _order_statistics(ordered[:, column], order[:, column], by_trial, before[:, column], window, ks)
            out[:, q_index, column] = low + fraction * (high - low)
    return out


def _order_statistics(ordered: np.ndarray, order: np.ndarray, by_trial: np.ndarray, before: np.ndarray,
                      window: tuple[int, int], ks: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = window
    cumulative = before[None, :] + np.cumsum(by_trial[order[lo:hi]], axis=0)
    if (before > ks[0]).any() or (cumulative[-1] <= ks[1]).any():
        lo, cumulative = 0, np.cumsum(by_trial[order], axis=0)
    return tuple(ordered[lo + (cumulative <= k).sum(axis=0)] for k in ks)


def pair_sums(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Per trial: count, Σx, Σy, Σx², Σy², Σxy of the finite pairs (x, y about the pooled means)."""
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = np.where(keep, x - x[keep].mean(), 0.0), np.where(keep, y - y[keep].mean(), 0.0)
    return np.stack([keep.sum(axis=1), x.sum(axis=1), y.sum(axis=1), (x * x).sum(axis=1), (y * y).sum(axis=1),
                     (x * y).sum(axis=1)], axis=1).astype(np.float64)


def pooled_r(sums: np.ndarray) -> np.ndarray:
    """Pearson r from summed :func:`pair_sums` rows (…, 6): (NΣxy − ΣxΣy) / √((NΣx² − (Σx)²)(NΣy² − (Σy)²))."""
    n, sx, sy, sxx, syy, sxy = np.moveaxis(sums, -1, 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (n * sxy - sx * sy) / np.sqrt((n * sxx - sx**2) * (n * syy - sy**2))


def _gev_terms(x: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, ...]:
    """c, σ, z, y = 1 − c z, L = log(y)/c and u = exp(L) = y^(1/c) of each sample under each row (c, loc, log σ)."""
    c, loc, log_scale = (theta[:, k, None] for k in range(3))
    scale = np.exp(log_scale)
    z = (x[None, :] - loc) / scale
    y = 1.0 - c * z
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if np.any(np.abs(c) < 1e-10):
            small = np.abs(c) < 1e-10
            big_l = np.where(small, -z - c * z**2 / 2, np.log1p(-c * z) / np.where(small, 1.0, c))
        else:
            big_l = np.log1p(-c * z) / c
        return c, scale, z, y, big_l, np.exp(big_l)


def _weighted_sums(parts: Sequence[np.ndarray], weights: np.ndarray) -> np.ndarray:
    """Σ_i w_i part_i per row, for each part; a sample a row does not draw counts 0 even where it is not finite."""
    with np.errstate(invalid="ignore"):
        sums = np.stack([np.einsum("ij,ij->i", part, weights) for part in parts], axis=1)
        bad = ~np.isfinite(sums).all(axis=1)
        if bad.any():
            drawn = weights[bad] > 0
            sums[bad] = np.stack([np.where(drawn, part[bad] * weights[bad], 0.0).sum(axis=1) for part in parts],
                                 axis=1)
    return sums


def gev_loglik(x: np.ndarray, weights: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Σ_i w_i log f(x_i) per row of ``theta`` (c, loc, log σ), SciPy's genextreme; −inf outside the support.

    log f = −log σ + (1 − c) L − exp(L), L = log(1 − c z)/c, z = (x − loc)/σ (L = −z at c = 0).
    """
    c, scale, _, y, big_l, u = _gev_terms(x, theta)
    with np.errstate(invalid="ignore"):
        terms = np.where(y > 0, (1.0 - c) * big_l - u - np.log(scale), -np.inf)
    return _weighted_sums([terms], weights)[:, 0]


def gev_gradient(x: np.ndarray, weights: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """∂/∂(c, loc, log σ) of :func:`gev_loglik`, per row (analytic; near c = 0 the series of ∂/∂c)."""
    c, scale, z, y, big_l, u = _gev_terms(x, theta)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        pull = (1.0 - c - u) / y
        d_c = -((1.0 - u) * big_l + z * pull) / c
        if np.any(np.abs(c) < 1e-7):
            d_c = np.where(np.abs(c) < 1e-7, z - (1.0 - u) * z**2 / 2, d_c)
        return _weighted_sums([d_c, pull / scale, pull * z - 1.0], weights)


def _hessian(x: np.ndarray, weights: np.ndarray, theta: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """The log-likelihood's Hessian in (c, loc, log σ) per row: forward differences of the analytic gradient."""
    gradient = gev_gradient(x, weights, theta)
    columns = [(gev_gradient(x, weights, theta + np.eye(3)[k] * steps[k]) - gradient) / steps[k] for k in range(3)]
    hessian = np.stack(columns, axis=2)
    return (hessian + np.swapaxes(hessian, 1, 2)) / 2


def fit_gev_weighted(x: np.ndarray, weights: np.ndarray, start: tuple[float, float, float], *,
                     max_iterations: int = 100, tolerance: float = 1e-7) -> np.ndarray:
    """Maximum-likelihood GEV parameters (c, loc, scale) for each row of ``weights`` (counts of a resample).

    All rows at once from ``start`` (the full sample's fit), by Newton steps on (c, loc, log σ)
    with the Hessian of the full sample at ``start`` kept fixed (a chord method: a resample's
    likelihood differs from the full sample's by O(1/√n), so the steps shrink geometrically and
    each costs one gradient), halved while they lower the log-likelihood. Rows that do not
    converge (steps above ``tolerance``, relative to the scale for loc) are NaN.
    """
    weights = np.asarray(weights, dtype=np.float64)
    n_rows, n = weights.shape
    if n_rows == 0:
        return np.empty((0, 3))
    theta = np.tile([start[0], start[1], math.log(start[2])], (n_rows, 1))
    units = np.array([1.0, start[2], 1.0])
    uniform = np.full((1, n), weights.sum() / (n_rows * n))
    inverse = np.linalg.inv(_hessian(x, uniform, theta[:1], 1e-6 * units)[0])
    current = gev_loglik(x, weights, theta)
    active, done = np.ones(n_rows, dtype=bool), np.zeros(n_rows, dtype=bool)
    for _ in range(max_iterations):
        index = np.flatnonzero(active)
        if index.size == 0:
            break
        step = -gev_gradient(x, weights[index], theta[index]) @ inverse.T
        theta[index], current[index], stuck = _halving(x, weights[index], theta[index], step, current[index])
        finished = stuck | (np.abs(step) / units < tolerance).all(axis=1)
        done[index[finished]] = True
        active[index[finished]] = False
    params = theta.copy()
    params[:, 2] = np.exp(params[:, 2])
    params[~done] = np.nan
    return params


def _halving(x: np.ndarray, weights: np.ndarray, theta: np.ndarray, step: np.ndarray,
             current: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ + t·step with t = 1, ½, ¼ … per row, the first that does not lower the log-likelihood (and
    that log-likelihood); rows where 30 halvings do not help stay put, flagged."""
    scale = np.ones(theta.shape[0])
    pending = np.ones(theta.shape[0], dtype=bool)
    out, value = theta.copy(), current.copy()
    for _ in range(30):
        rows = np.flatnonzero(pending)
        trial = theta[rows] + scale[rows, None] * step[rows]
        trial_value = gev_loglik(x, weights[rows], trial)
        # a fall at the level of the sum's rounding is no fall: at the maximum every step is noise
        better = trial_value >= current[rows] - 1e-10 * np.abs(current[rows])
        out[rows[better]], value[rows[better]] = trial[better], trial_value[better]
        pending[rows[better]] = False
        scale[pending] /= 2
        if not pending.any():
            break
    return out, value, pending
