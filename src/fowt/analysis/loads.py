"""Fatigue loads of the ensemble: the tendon tension as a load channel and damage-equivalent loads.

Tendon tension (:func:`axial_tendon_tension`)
    The load channel is the mean axial tension per tendon of the three lumped rods, in N (MODEL.md
    §3.2 "Tie-rod forces"; the ``corrected`` preset's ``tendon_tension``)::

        T = (f_1 + f_2 + f_3) / 8,   f_i = max(0, K_i (l_i - l_0))

    with l_i the rod lengths from the hook and anchor positions at the platform's state (ζ, η, α).
    A run of the corrected preset stores it; the ``paper`` preset stores the diagnostic
    -sqrt(Q_t,ζ² + Q_t,η²)/8 instead (Q8), so there it is derived from the stored surge, heave and
    pitch (ζ = -surge, η = 37.55 m - heave, α = -pitch), in float64.

Damage-equivalent loads (:func:`damage_equivalent_loads`)
    Per trial, the rainflow ranges S_i with counts n_i (half cycles count 1/2; fatpack's ASTM
    E1049 counting of the signal's exact reversals, the residue as half cycles) give the constant-range load that does the
    same Palmgren-Miner damage in ``n_ref`` cycles for a Wöhler (S-N) exponent ``m``::

        DEL = (Σ_i n_i S_i^m / n_ref)^(1/m)

    in the channel's unit. ``n_ref`` is the reference cycle count (e.g. one cycle per second of
    the trial, the common "1 Hz equivalent" load; the study config's ``loads`` section). The result is a Dataset over ``trial``: ``<channel>_del`` per
    channel, with the ensemble's trial coordinate, and attrs ``wohler_exponent``,
    ``reference_cycles``; its distribution and return levels are those of the extremes module
    (:func:`fowt.analysis.extremes.fit_gev` on the per-trial DELs).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from fowt.analysis.blocks import block_length, chunk_hint, iter_blocks, read_block
from fowt.errors import FowtInputError
from fowt.model import constants as c

TRIAL_DIM = "trial"
TIME_DIM = "time"
TENSION = "tendon_tension"
#: The stored states the axial tension is derived from, in the order of tendon_tension_from_states.
STATES: tuple[str, ...] = ("surge", "heave", "pitch")
TENSION_ATTRS = {"units": "N", "long_name": "mean axial tension per tendon"}
#: The channels whose DELs the loads product holds by default.
DEFAULT_CHANNELS: tuple[str, ...] = (TENSION,)


#: The float64 bytes of one array of a block of trials: the derived tension holds about ten such
#: arrays at once (three states and its intermediates), and the per-trial rainflow count does not
#: get faster with bigger blocks, so a small block keeps the stage's memory small (10,000 trials:
#: 3.8 GB with 256 MiB blocks).
LOADS_BLOCK_BYTES: int = 32 * 2**20


def _is_axial(ensemble: xr.Dataset) -> bool:
    """Whether the stored ``tendon_tension`` is the axial tension (the Q8 switch off)."""
    import json

    switches = ensemble.attrs.get("physics_switches")
    if isinstance(switches, str):
        try:
            switches = json.loads(switches)
        except json.JSONDecodeError:
            return False
    return isinstance(switches, dict) and switches.get("tension_diagnostic") is False


def tendon_tension_from_states(surge_m: np.ndarray, heave_m: np.ndarray, pitch_deg: np.ndarray) -> np.ndarray:
    """The mean axial tension per tendon (N) at the platform states, (f_1 + f_2 + f_3)/8 (MODEL.md §3.2)."""
    zeta = -np.asarray(surge_m, dtype=np.float64)
    eta = c.HEAVE_REFERENCE_M - np.asarray(heave_m, dtype=np.float64)
    alpha = -np.deg2rad(np.asarray(pitch_deg, dtype=np.float64))
    s, co = np.sin(alpha), np.cos(alpha)
    depth = c.WATER_DEPTH_M - eta
    l_a, d_t = c.HOOK_ARM_M, c.BS_TO_HOOKS_M
    l_1 = np.hypot(depth - l_a * s - d_t * co, l_a - zeta - l_a * co + d_t * s)
    l_2 = np.hypot(depth + l_a * s - d_t * co, l_a + zeta - l_a * co - d_t * s)
    l_3 = np.hypot(depth - d_t * co, zeta - d_t * s)
    f_1 = np.maximum(0.0, c.STIFFNESS_LATERAL_NPM * (l_1 - c.TENDON_LENGTH_M))
    f_2 = np.maximum(0.0, c.STIFFNESS_LATERAL_NPM * (l_2 - c.TENDON_LENGTH_M))
    f_3 = np.maximum(0.0, c.STIFFNESS_CENTRAL_NPM * (l_3 - c.TENDON_LENGTH_M))
    return (f_1 + f_2 + f_3) / c.N_TENDONS


def _derives_tension(ensemble: xr.Dataset, name: str) -> bool:
    """Whether the load channel ``name`` is computed from the states (the tension of a paper run)."""
    if name != TENSION or (TENSION in ensemble and _is_axial(ensemble)):
        return False
    missing = [state for state in STATES if state not in ensemble]
    if missing:
        raise FowtInputError(f"loads: the ensemble lacks {', '.join(missing)}; the tendon tension needs them")
    return True


def channel_attrs(ensemble: xr.Dataset, name: str) -> dict[str, str]:
    """The CF attributes of the load channel ``name``."""
    if name == TENSION:
        return dict(TENSION_ATTRS)
    if name not in ensemble:
        raise FowtInputError(f"loads: no channel {name!r} in the ensemble")
    return {key: str(ensemble[name].attrs[key]) for key in ("units", "long_name") if key in ensemble[name].attrs}


def channel_block(ensemble: xr.Dataset, name: str, trials: slice) -> np.ndarray:
    """The float64 values (trial × time) of the load channel ``name`` for the ``trials`` (a slice
    of positions): the axial tendon tension for ``tendon_tension`` (stored, or derived from the
    states), else the stored variable."""
    if _derives_tension(ensemble, name):
        return tendon_tension_from_states(*(read_block(ensemble[state], trial=trials) for state in STATES))
    channel_attrs(ensemble, name)
    return read_block(ensemble[name], trial=trials)


def axial_tendon_tension(ensemble: xr.Dataset) -> xr.DataArray:
    """The tendon tension load channel (N, dims trial × time) in memory (see :func:`channel_block`)."""
    values = channel_block(ensemble, TENSION, slice(None))
    return xr.DataArray(values, dims=(TRIAL_DIM, TIME_DIM), coords={d: ensemble[d] for d in (TRIAL_DIM, TIME_DIM)
                        if d in ensemble.coords}, attrs=TENSION_ATTRS)


def reversals(signal: np.ndarray) -> np.ndarray:
    """The successive peaks and valleys of ``signal`` (NaNs dropped, plateaus merged), the first
    and last samples included: exact values, where fatpack's ``find_reversals`` rounds them to a
    grid of the signal's range."""
    x = np.asarray(signal, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return x
    x = x[np.concatenate([[True], np.diff(x) != 0])]
    if x.size < 3:
        return x
    slope = np.sign(np.diff(x))
    turning = np.flatnonzero(slope[1:] != slope[:-1]) + 1
    return x[np.concatenate([[0], turning, [x.size - 1]])]


def rainflow_ranges(signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rainflow ranges of ``signal`` and their cycle counts (1 a full cycle, 0.5 a half cycle
    of the residue): fatpack's four-point counting (ASTM E1049) of the exact :func:`reversals`."""
    import fatpack

    points = reversals(signal)
    if points.size < 2:
        return np.empty(0), np.empty(0)
    cycles, residue = fatpack.find_rainflow_cycles(points)
    full = np.abs(cycles[:, 1] - cycles[:, 0]) if cycles.size else np.empty(0)
    half = np.abs(np.diff(residue))
    return np.concatenate([full, half]), np.concatenate([np.ones(full.size), np.full(half.size, 0.5)])


def damage_equivalent_load(signal: np.ndarray, wohler_exponent: float, reference_cycles: float) -> float:
    """DEL = (Σ n_i S_i^m / n_ref)^(1/m) of one time series (in its unit); NaN with no cycles."""
    if wohler_exponent <= 0 or reference_cycles <= 0:
        raise FowtInputError("loads: the Wöhler exponent and the reference cycle count must be positive")
    ranges, counts = rainflow_ranges(signal)
    if ranges.size == 0:
        return float("nan")
    return float((np.sum(counts * ranges**wohler_exponent) / reference_cycles) ** (1.0 / wohler_exponent))


def damage_equivalent_loads(
    ensemble: xr.Dataset,
    channels: Sequence[str] = DEFAULT_CHANNELS,
    *,
    wohler_exponent: float,
    reference_cycles: float,
    max_block_bytes: int = LOADS_BLOCK_BYTES,
) -> xr.Dataset:
    """Per-trial DELs of ``channels`` (``<channel>_del``, dims ``trial``), reading the ensemble in
    blocks of whole trials of at most ``max_block_bytes`` float64 per array (see the module
    docstring for the definition and units)."""
    n_trials = int(ensemble.sizes[TRIAL_DIM])
    n_time = int(ensemble.sizes[TIME_DIM])
    out: dict[str, xr.DataArray] = {}
    for name in channels:
        attrs = channel_attrs(ensemble, name)
        source = ensemble[STATES[0] if _derives_tension(ensemble, name) else name]
        values = np.full(n_trials, np.nan)
        length = block_length(n_trials, n_time, max_block_bytes, chunk_hint(source, TRIAL_DIM))
        for sl in iter_blocks(n_trials, length):
            for i, row in enumerate(channel_block(ensemble, name, sl)):
                values[sl.start + i] = damage_equivalent_load(row, wohler_exponent, reference_cycles)
        long_name = attrs.get("long_name", name)
        out[f"{name}_del"] = xr.DataArray(values, dims=(TRIAL_DIM,), attrs={
            "units": attrs.get("units", "1"),
            "long_name": f"damage-equivalent load of {long_name} (m = {wohler_exponent:g}, {reference_cycles:g} cycles)",
            "source_variable": name,
        })
    coords = {}
    if TRIAL_DIM in ensemble.coords:
        coords[TRIAL_DIM] = xr.Variable(TRIAL_DIM, np.asarray(ensemble[TRIAL_DIM].values),
                                        attrs=dict(ensemble[TRIAL_DIM].attrs))
    attrs = {"wohler_exponent": float(wohler_exponent), "reference_cycles": float(reference_cycles),
             "channels": list(channels), "rainflow": "fatpack (ASTM E1049), residue as half cycles"}
    return xr.Dataset(out, coords=coords, attrs=attrs)


def summarize_loads(
    ensemble: xr.Dataset,
    channels: Sequence[str] = DEFAULT_CHANNELS,
    *,
    wohler_exponent: float,
    reference_cycles: float,
    bins: int = 40,
    n_boot: int = 200,
    seed: int = 0,
    return_periods: Sequence[float] = (10.0, 100.0, 1000.0),
    confidence: float = 0.95,
) -> tuple[xr.Dataset, pd.DataFrame]:
    """The loads product: :func:`damage_equivalent_loads` plus, per channel, the DELs' histogram
    density (``<channel>_del_density`` over ``bin``, edges ``<channel>_del_edges``, in the inverse
    of the load's unit), and the table of GEV fits of the per-trial DELs with "once in N trials"
    return levels (:func:`fowt.analysis.extremes.fit_gev`, made on standardised DELs, so the same
    whatever the load's unit; one row per channel, with the reason in ``note`` where no fit is
    possible or bootstrap refits did not converge)."""
    from fowt.analysis.distributions import histogram_density
    from fowt.analysis.extremes import fit_gev, gev_row
    from fowt.variables import inverse_units

    ds = damage_equivalent_loads(ensemble, channels, wohler_exponent=wohler_exponent, reference_cycles=reference_cycles)
    rows = []
    for i, name in enumerate(channels):
        var = ds[f"{name}_del"]
        units = str(var.attrs["units"])
        finite = var.values[np.isfinite(var.values)]
        density, edges = histogram_density(finite, bins)
        ds[f"{name}_del_density"] = xr.DataArray(density, dims=("bin",), attrs={
            "units": inverse_units(units), "long_name": f"histogram density of the per-trial {var.attrs['long_name']}",
            "source_variable": name})
        ds[f"{name}_del_edges"] = xr.DataArray(edges, dims=("edge",), attrs={
            "units": units, "long_name": f"{var.attrs['long_name']} (histogram bin edges)", "source_variable": name})
        try:
            fit = fit_gev(finite, n_boot, seed + i, return_periods=return_periods, confidence=confidence,
                          label=f"{name}_del")
        except FowtInputError as error:
            rows.append({"variable": f"{name}_del", "kind": "max", "units": units, "n": int(finite.size),
                         "note": str(error)})
            continue
        rows.append(gev_row(f"{name}_del", fit, units))
    return ds, pd.DataFrame(rows)


__all__ = [
    "DEFAULT_CHANNELS",
    "axial_tendon_tension",
    "damage_equivalent_load",
    "damage_equivalent_loads",
    "channel_attrs",
    "channel_block",
    "rainflow_ranges",
    "reversals",
    "summarize_loads",
    "tendon_tension_from_states",
]
