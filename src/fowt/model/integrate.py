"""Drive the numba kernel: pack physics, rotor table and wave fields; integrate a batch in parallel."""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import warnings
from collections.abc import Sequence
from typing import Any

import numba
import numba.core.caching as numba_caching
import numpy as np
from tqdm.auto import tqdm

from fowt.model import constants as c
from fowt.model.kernel import layout as pm
from fowt.model.kernel import rk4 as k
from fowt.model.kernel.lanes import LANES
from fowt.model.kernel.layout import MAX_COMPONENTS
from fowt.model.kernel.rhs import rhs_lanes
from fowt.model.physics import Physics, effective_physics
from fowt.model.rotor import RotorTable
from fowt.model.run import RunSettings
from fowt.model.sea import WaveField

TRAJECTORIES_PER_CALL = 4 * LANES


class CoarseTableWarning(UserWarning):
    """The paper's nearest-neighbour lookup was replaced by bilinear interpolation on a coarse table."""


def uses_nearest_lookup(physics: Physics, table: RotorTable) -> bool:
    """Whether the kernel looks C_p/C_t up by nearest neighbour: :func:`effective_physics`, with a
    warning where that differs from what was asked for."""
    effective = effective_physics(physics, table.is_fine)
    if effective.nearest_lookup != physics.nearest_lookup:
        warnings.warn(
            f"rotor table {table.source} is coarse; nearest-neighbour lookup there would be an artefact "
            "of the table, so the paper preset interpolates bilinearly",
            CoarseTableWarning,
            stacklevel=3,
        )
    return effective.nearest_lookup


def _wave_grid(waves: Sequence[WaveField | None]) -> WaveField | None:
    """The component grid shared by every wave field of a batch (None if all are still water)."""
    fields = [w for w in waves if w is not None]
    if not fields:
        return None
    first = fields[0]
    for other in fields[1:]:
        if not (
            np.array_equal(other.frequencies_hz, first.frequencies_hz)
            and np.array_equal(other.amplitudes_m, first.amplitudes_m)
            and other.gravity_mps2 == first.gravity_mps2
            and other.direction == first.direction
        ):
            raise ValueError("all wave fields of one batch must share frequencies, amplitudes, gravity and direction")
    frequencies = first.frequencies_hz
    if frequencies.size < 2 or not np.allclose(np.diff(frequencies), frequencies[1] - frequencies[0], rtol=1e-9, atol=0):
        raise ValueError("the kernel needs a uniform frequency grid")
    return first


def kernel_parameters(physics: Physics, table: RotorTable, grid: WaveField | None) -> np.ndarray:
    """The kernel's parameter vector (layout in :mod:`fowt.kernel`)."""
    prm = np.zeros(pm.N_PARAMS)
    prm[pm.P_DRAG_FACTOR] = 2.0 if physics.double_drag else 1.0
    prm[pm.P_PARALLEL_SIGN] = 1.0 if physics.parallel_drag_sign else -1.0
    prm[pm.P_BUOYANCY_QUIRK] = float(physics.buoyancy_lever_arm)
    prm[pm.P_WAVE_DIRECTION] = physics.wave_direction
    prm[pm.P_VERTICAL_SIGN] = 1.0 if physics.wave_vertical_sign else -1.0
    prm[pm.P_NEAREST] = float(uses_nearest_lookup(physics, table))
    prm[pm.P_INCREMENTAL_PID] = float(physics.incremental_pid)
    prm[pm.P_TENSION_QUIRK] = float(physics.tension_diagnostic)
    prm[pm.P_DEPTH_QUIRK] = float(physics.still_water_kinematics_depth)
    prm[pm.P_SIGNED_POWERS] = float(physics.signed_rotor_powers)
    prm[pm.P_AXIAL_INERTIA] = float(not physics.no_axial_wave_inertia)
    prm[pm.P_GENERATOR_TORQUE] = physics.generator_torque_nm
    prm[pm.P_FIXED_PITCH] = math.nan if physics.fixed_blade_pitch_rad is None else physics.fixed_blade_pitch_rad
    prm[pm.P_INITIAL_PITCH] = physics.initial_blade_pitch_rad
    gravity = physics.wave_gravity_mps2 if grid is None else grid.gravity_mps2
    prm[pm.P_WAVE_KAPPA] = (2.0 * math.pi) ** 2 / gravity
    if grid is not None:
        prm[pm.P_WAVE_F0] = grid.frequencies_hz[0]
        # numpy.linspace's own step: f[1] − f[0] would carry the rounding of f[1] (~1e-13 relative).
        prm[pm.P_WAVE_DF] = (grid.frequencies_hz[-1] - grid.frequencies_hz[0]) / (grid.frequencies_hz.size - 1)
        prm[pm.P_WAVE_DIRECTION] = grid.direction
    prm[pm.P_OUTPUT_X] = physics.initial_state[0]
    return prm


def _sum_weights(grid: WaveField | None) -> tuple[np.ndarray, np.ndarray]:
    """Weights turning Im(K_j P_j) = ω_j a_j sin θ_j into elevations.

    Three-point mean over the floater: (1 + 2 cos k_j r_g)/(3 ω_j), since
    sin(θ − k r) + sin(θ + k r) = 2 sin θ cos k r; point elevation: 1/ω_j.
    """
    if grid is None:
        return np.zeros(1), np.zeros(1)
    omegas = grid.omegas_radps
    mean = (1.0 + 2.0 * np.cos(grid.wavenumbers_radpm * c.FLOATER_RADIUS_M)) / (3.0 * omegas)
    return mean, 1.0 / omegas


def _groups(n_trajectories: int) -> np.ndarray:
    """Trajectory index per (group, lane); −1 pads the last group."""
    n_groups = -(-n_trajectories // LANES)
    groups = np.full(n_groups * LANES, -1, dtype=np.int64)
    groups[:n_trajectories] = np.arange(n_trajectories)
    return groups.reshape(n_groups, LANES)


def _lane_amplitudes(waves: Sequence[WaveField | None], groups: np.ndarray, n_comp: int) -> tuple[np.ndarray, ...]:
    """Complex amplitudes ω_j a_j e^{iφ_j} laid out (group, component, lane), and which groups have waves."""
    k_re = np.zeros((groups.shape[0], n_comp, LANES))
    k_im = np.zeros_like(k_re)
    waves_on = np.zeros(groups.shape[0], dtype=np.bool_)
    for g, lanes in enumerate(groups):
        for lane, traj in enumerate(lanes):
            field = waves[traj] if traj >= 0 else None
            if field is None:
                continue
            scaled = field.omegas_radps * field.amplitudes_m
            k_re[g, :, lane] = scaled * np.cos(field.phases_rad)
            k_im[g, :, lane] = scaled * np.sin(field.phases_rad)
            waves_on[g] = True
    return k_re, k_im, waves_on


def integrate(
    physics: Physics,
    table: RotorTable,
    run: RunSettings,
    wind_mps: np.ndarray,
    waves: Sequence[WaveField | None],
    threads: int | None = None,
    progress: bool = False,
    derivative_gains: np.ndarray | None = None,
) -> np.ndarray:
    """Integrate trajectories; returns raw channels ``out[channel, trajectory, sample]`` (Betti frame).

    ``wind_mps`` is (n_traj, run.n_steps + 1), sample i held during step i; ``waves[i]`` None is still water;
    ``derivative_gains`` (n_traj,) overrides ``physics.derivative_gain`` per trajectory (a K_d sweep in one batch).
    """
    wind = np.ascontiguousarray(wind_mps, dtype=np.float64)
    n_traj = wind.shape[0]
    if wind.ndim != 2 or wind.shape[1] < run.n_steps + 1:
        raise ValueError(f"wind must be (n_trajectories, {run.n_steps + 1}); got {wind.shape}")
    if len(waves) != n_traj:
        raise ValueError(f"{len(waves)} wave fields for {n_traj} trajectories")
    if any(w is not None and w.frequencies_hz.size > MAX_COMPONENTS for w in waves):
        raise ValueError(f"the kernel takes at most {MAX_COMPONENTS} wave components")
    wind = np.ascontiguousarray(wind[:, : run.n_steps + 1])
    grid = _wave_grid(waves)
    prm = kernel_parameters(physics, table, grid)
    omegas = grid.omegas_radps if grid is not None else np.zeros(1)
    n_comp = omegas.size
    mean_weights, point_weights = _sum_weights(grid)
    gains = np.full(n_traj, physics.derivative_gain) if derivative_gains is None else np.asarray(
        derivative_gains, dtype=np.float64
    )
    if gains.shape != (n_traj,) or not np.all(np.isfinite(gains)):
        raise ValueError(f"derivative_gains must be {n_traj} finite numbers")
    x0 = np.asarray(physics.initial_state, dtype=np.float64)
    out = np.empty((k.N_CHANNELS, n_traj, run.n_outputs))
    previous_threads = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        with tqdm(total=n_traj, unit="trial", disable=not progress, desc="simulate") as bar:
            for start in range(0, n_traj, TRAJECTORIES_PER_CALL):
                stop = min(start + TRAJECTORIES_PER_CALL, n_traj)
                groups = _groups(stop - start)
                k_re, k_im, waves_on = _lane_amplitudes(waves[start:stop], groups, n_comp)
                view = out[:, start:stop]
                chunk = np.empty((k.N_CHANNELS, stop - start, run.n_outputs))
                _run_cached(
                    k.integrate_batch,
                    prm, x0, wind[start:stop], gains[start:stop], groups, run.dt_s, run.n_steps, run.spin_up_steps,
                    run.output_stride, table.tsr, table.pitch_deg, table.cp, table.ct, waves_on, k_re, k_im,
                    mean_weights, point_weights, omegas, chunk,
                )
                view[...] = chunk
                bar.update(stop - start)
    finally:
        numba.set_num_threads(previous_threads)
    return out


#: Set in the child process that compiles the kernel for its parent (:func:`_run_cached`).
COMPILING_CHILD = "FOWT_KERNEL_COMPILING_CHILD"


def _in_cache(dispatcher: Any, signature: tuple) -> bool:
    """Whether numba's cache holds ``dispatcher``'s machine code for ``signature`` (nothing compiled or loaded)."""
    cache = getattr(dispatcher, "_cache", None)
    if not isinstance(cache, numba_caching.FunctionCache):
        return True  # caching is off: there is no cached code to agree with
    # numba's own cache key and index, read as its dispatcher does before it compiles
    key = cache._index_key(signature, dispatcher.targetctx.codegen())
    return key in (cache._cache_file._load_index() or {})


def _run_cached(dispatcher: Any, *args: Any) -> None:
    """Call the kernel ``dispatcher`` with the machine code numba caches for ``args``, never a fresh compile.

    The code numba compiles in a process and the code every later process loads from its cache
    differ in their last bits (measured: 55 of 64 of the study's trials end differently), so a
    trial would depend on whether its job was the one that compiled the kernel. When the cache
    lacks the kernel for these argument types, a child process compiles it into the cache
    first, and this process loads it from there like every other.
    """
    if not dispatcher.overloads and not os.environ.get(COMPILING_CHILD):
        signature = tuple(dispatcher.typeof_pyval(arg) for arg in args)
        if not _in_cache(dispatcher, signature):
            code = (f"import pickle, sys; from {dispatcher.py_func.__module__} import {dispatcher.__name__} as kernel; "
                    "kernel.compile(pickle.loads(sys.stdin.buffer.read()))")
            subprocess.run([sys.executable, "-c", code], input=pickle.dumps(signature), check=True,
                           env={**os.environ, COMPILING_CHILD: "1"})
    dispatcher(*args)


def rhs(
    physics: Physics,
    table: RotorTable,
    state: np.ndarray,
    t_s: float,
    wind_mps: float,
    blade_pitch_rad: float,
    waves: WaveField | None,
) -> tuple[np.ndarray, float]:
    """The kernel's dx/dt (Betti frame) and tension output at one state, for tests and diagnostics."""
    grid = _wave_grid([waves])
    prm = kernel_parameters(physics, table, grid)
    groups = _groups(1)
    omegas = grid.omegas_radps if grid is not None else np.zeros(1)
    k_re, k_im, waves_on = _lane_amplitudes([waves], groups, omegas.size)
    mean_weights, _ = _sum_weights(grid)
    x = np.repeat(np.asarray(state, dtype=np.float64)[:, None], LANES, axis=1)
    dxdt = np.empty((7, LANES))
    tension = np.empty(LANES)
    y_re = np.empty((omegas.size, LANES))
    y_im = np.empty_like(y_re)
    rhs_lanes(
        prm, x, float(t_s), np.full(LANES, float(wind_mps)), np.full(LANES, float(blade_pitch_rad)),
        table.tsr, table.pitch_deg, table.cp, table.ct, bool(waves_on[0]), k_re[0], k_im[0], mean_weights,
        omegas, y_re, y_im, np.empty((12, LANES)), dxdt, tension,
    )
    return dxdt[:, 0].copy(), float(tension[0])
