"""Statistics of many bootstrap resamples at once, each resample given by its counts.

A resample of n trials with replacement is a row of counts (how often each trial was drawn), so
statistics that are sums over trials become matrix products, and the rest need not build the
resampled arrays:

- :func:`resampled_percentiles`: per-time percentiles across trials (``np.percentile``, linear)
  of every resample, exactly, from one sort per time column;
- :func:`pair_sums` and :func:`pooled_r`: Pearson's r of pooled pairs for any resample of the
  trials (``counts @ pair_sums(x, y)``);
- :func:`fit_gev_weighted`: the maximum-likelihood GEV fit (SciPy's ``genextreme``, shape ``c``)
  of every resample, all at once, made on the standardised sample (:func:`standardisation`) so
  that it does not depend on the units or origin of the data.

Used by :mod:`fowt.analysis.compare` for its paired bootstrap and by
:func:`fowt.analysis.extremes.fit_gev`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from fowt.errors import FowtInputError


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


def _hessian(x: np.ndarray, weights: np.ndarray, theta: np.ndarray, gradient: np.ndarray, step: float) -> np.ndarray:
    """The log-likelihood's Hessian in (c, loc, log σ) per row, given its ``gradient`` there.

    The (loc, log σ) block is analytic: with pull = (1 − c − u)/y and its slope
    D = ∂pull/∂z = (u/y + c·pull)/y, ∂²/∂loc² = −D/σ², ∂²/∂loc∂log σ = −(z D + pull)/σ,
    ∂²/∂(log σ)² = −z (z D + pull), each summed with the weights. The c row and column (whose
    closed forms need series near c = 0) are a forward difference of the analytic gradient in c.
    """
    c, scale, z, y, _, u = _gev_terms(x, theta)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        pull = (1.0 - c - u) / y
        slope = (u / y + c * pull) / y
        spread = z * slope + pull
        block = _weighted_sums([-slope / scale**2, -spread / scale, -z * spread], weights)
    shifted = theta.copy()
    shifted[:, 0] += step
    along_c = (gev_gradient(x, weights, shifted) - gradient) / step
    hessian = np.empty((theta.shape[0], 3, 3))
    hessian[:, 0, :] = along_c
    hessian[:, 1:, 0] = along_c[:, 1:]
    hessian[:, 1, 1], hessian[:, 1, 2], hessian[:, 2, 2] = block[:, 0], block[:, 1], block[:, 2]
    hessian[:, 2, 1] = block[:, 1]
    return hessian


def standardisation(x: np.ndarray) -> tuple[float, float]:
    """The centre m (the median) and spread s (the standard deviation) of ``x``: z = (x − m)/s is unit-free.

    Both move with the data (a·x + b, a > 0, has a·m + b and a·s), so a fit made on z, mapped back,
    does not depend on the units or the origin of x.
    """
    return float(np.median(x)), float(np.std(x))


#: The largest Newton step, per coordinate of the standardised (c, loc, log σ): the full sample's
#: fit is O(1/√n) from a resample's, and a longer step leaves the region where the likelihood is
#: near its quadratic model (and may cross into ξ <= −1, where it has no maximum).
_MAX_STEP = 0.5
#: Forward-difference step in c of the Hessian (standardised coordinates are of order 1).
_HESSIAN_STEP = 1e-6


def fit_gev_weighted(x: np.ndarray, weights: np.ndarray, start: tuple[float, float, float], *,
                     max_iterations: int = 60, tolerance: float = 1e-9) -> np.ndarray:
    """Maximum-likelihood GEV parameters (c, loc, scale) for each row of ``weights`` (counts of a resample).

    Made on the standardised sample z = (x − m)/s (:func:`standardisation`): each row maximises
    ℓ(c, μ, log σ) = Σ_i w_i [−log σ + (1 − c) L_i − exp(L_i)], L_i = log(1 − c (z_i − μ)/σ)/c, and
    the result is mapped back, loc = m + s·μ, scale = s·σ, c unchanged. So a·x + b (a > 0) gives the
    same c and the transformed loc and scale, whatever the units and origin of x.

    All rows at once from ``start`` (on the scale of x, e.g. the full sample's fit) by Newton steps
    on (c, μ, log σ), each row with its own Hessian (:func:`_hessian`). Where a Hessian is not
    negative definite, the magnitudes of its eigenvalues are used, which still gives an ascent
    direction. Steps are capped at ``_MAX_STEP`` per coordinate and halved while they lower the
    log-likelihood. A row has converged when its Hessian is negative definite and its Newton step
    is below ``tolerance`` in every coordinate: a maximum, located to that precision. A row that reaches c ≥ 1 (ξ ≤ −1) stops there: the likelihood grows without bound as
    the upper end point nears the sample's maximum, so it has no maximum. Rows that stop, do not
    converge within ``max_iterations`` or whose likelihood no halved step raises are NaN.
    """
    weights = np.asarray(weights, dtype=np.float64)
    n_rows = weights.shape[0]
    if n_rows == 0:
        return np.empty((0, 3))
    centre, spread = standardisation(x)
    if not spread > 0:
        raise FowtInputError("gev: every value of the sample is the same; a GEV fit needs spread")
    z = (np.asarray(x, dtype=np.float64) - centre) / spread
    theta = np.tile([start[0], (start[1] - centre) / spread, math.log(start[2] / spread)], (n_rows, 1))
    current = gev_loglik(z, weights, theta)
    active = np.isfinite(current)
    converged = np.zeros(n_rows, dtype=bool)
    for _ in range(max_iterations):
        index = np.flatnonzero(active)
        if index.size == 0:
            break
        step, at_maximum = _newton_steps(z, weights[index], theta[index])
        # at c >= 1 (ξ <= −1) the likelihood grows without bound toward the upper end point: no maximum there
        lost = (theta[index, 0] >= 1.0) | ~np.isfinite(step).all(axis=1)
        final = ~lost & at_maximum & (np.abs(step) < tolerance).all(axis=1)
        theta[index[final]] += step[final]  # Newton's quadratic convergence: the last, tiny step is exact enough
        converged[index[final]] = True
        active[index[final | lost]] = False
        moving = ~final & ~lost
        rows = index[moving]
        theta[rows], current[rows], stuck = _halving(z, weights[rows], theta[rows], step[moving], current[rows])
        active[rows[stuck]] = False
    params = theta.copy()
    params[:, 1] = centre + spread * params[:, 1]
    params[:, 2] = spread * np.exp(params[:, 2])
    params[~converged] = np.nan
    return params


def _newton_steps(z: np.ndarray, weights: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row the Newton step −H⁻¹g of the log-likelihood (gradient g, Hessian H) where H is negative
    definite (flagged), else V |Λ|⁻¹ Vᵀ g from H = V Λ Vᵀ (eigenvalues' magnitudes floored at 10⁻⁶ of
    the largest); capped at ``_MAX_STEP`` per coordinate. Rows whose derivatives are not finite are NaN."""
    gradient = gev_gradient(z, weights, theta)
    hessian = _hessian(z, weights, theta, gradient, _HESSIAN_STEP)
    finite = np.isfinite(gradient).all(axis=1) & np.isfinite(hessian).all(axis=(1, 2))
    step = np.full(theta.shape, np.nan)
    at_maximum = np.zeros(theta.shape[0], dtype=bool)
    if finite.any():
        values, vectors = np.linalg.eigh(-hessian[finite])
        at_maximum[finite] = values.min(axis=1) > 0
        magnitudes = np.maximum(np.abs(values), 1e-6 * np.abs(values).max(axis=1, keepdims=True))
        newton = np.einsum("kij,kj,klj,kl->ki", vectors, 1.0 / magnitudes, vectors, gradient[finite])
        longest = np.abs(newton).max(axis=1, keepdims=True)
        step[finite] = newton * np.minimum(1.0, _MAX_STEP / np.maximum(longest, 1e-300))
    return step, at_maximum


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
