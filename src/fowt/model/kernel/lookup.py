"""Numba C_p/C_t lookups on a rotor table's grid: the authors' nearest neighbour (Q7) or bilinear.

The slow references are :func:`fowt.model.rotor.lookup_nearest` and :func:`fowt.model.rotor.lookup_bilinear`.
"""

from __future__ import annotations

import numpy as np

from fowt.model.kernel.jit import inline, jit


@inline
def _grid_index(grid: np.ndarray, value: float) -> int:
    """bisect_left(grid, value) on an ascending grid, started from the uniform-grid guess."""
    n = grid.size
    step = (grid[n - 1] - grid[0]) / (n - 1)
    guess = (value - grid[0]) / step
    if not guess > 0.0:
        idx = 0
    elif guess >= n:
        idx = n
    else:
        idx = int(guess)
    while idx > 0 and grid[idx - 1] >= value:
        idx -= 1
    while idx < n and grid[idx] < value:
        idx += 1
    return idx


@inline
def _nearest(grid: np.ndarray, value: float) -> int:
    """The authors' nearest-neighbour index: ties go to the upper node, outside values clamp."""
    idx = _grid_index(grid, value)
    if idx > 0 and (idx == grid.size or abs(value - grid[idx - 1]) < abs(value - grid[idx])):
        idx -= 1
    return idx


@inline
def _bracket(grid: np.ndarray, value: float) -> tuple[int, float]:
    """Lower node and weight in [0, 1] of the clamped linear interpolation on ``grid``."""
    idx = min(max(_grid_index(grid, value) - 1, 0), grid.size - 2)
    weight = (value - grid[idx]) / (grid[idx + 1] - grid[idx])
    return idx, min(max(weight, 0.0), 1.0)


@jit()
def rotor_coefficients(
    tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray, ct: np.ndarray,
    tsr: float, pitch_deg: float, nearest: bool,
) -> tuple[float, float]:
    """(C_p, C_t) at (λ, β): nearest node (Q7) or bilinear, both clamped to the table."""
    if nearest:
        i = _nearest(tsr_grid, tsr)
        j = _nearest(pitch_grid_deg, pitch_deg)
        return cp[i, j], ct[i, j]
    i, u = _bracket(tsr_grid, tsr)
    j, v = _bracket(pitch_grid_deg, pitch_deg)
    w00, w01, w10, w11 = (1 - u) * (1 - v), (1 - u) * v, u * (1 - v), u * v
    cp_value = w00 * cp[i, j] + w01 * cp[i, j + 1] + w10 * cp[i + 1, j] + w11 * cp[i + 1, j + 1]
    ct_value = w00 * ct[i, j] + w01 * ct[i, j + 1] + w10 * ct[i + 1, j] + w11 * ct[i + 1, j + 1]
    return cp_value, ct_value
