"""The numba RK4 kernel: a batch of trajectories in parallel (threads over groups of LANES lanes).

Each group integrates LANES trajectories in lockstep (:mod:`fowt.lanes`) with the right-hand side
of :mod:`fowt.rhs` and the controllers of :mod:`fowt.controller`; a trajectory's result is bitwise
the same whatever the batch size, its position in the batch or the thread count. The group
kernel allows LLVM to fuse multiplies and adds (``fastmath={"contract"}``, no reassociation):
about 13 % faster, and the same fused code runs in every lane (tested lane by lane).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from fowt.model import constants as c
from fowt.model.kernel.controller import paper_pid, scheduled_gains, standard_pid
from fowt.model.kernel.jit import inline, jit
from fowt.model.kernel.lanes import LANES, stack_7, stack_9, stack_12, stack_28, stack_components
from fowt.model.kernel.layout import P_FIXED_PITCH, P_INCREMENTAL_PID, P_INITIAL_PITCH, P_OUTPUT_X
from fowt.model.kernel.rhs import rhs_lanes
from fowt.model.kernel.wave_sums import wave_products

# Recorded channels, out[channel, trajectory, sample]
CH_STATE = 0  # 7 channels: the Betti-frame state
CH_BLADE_PITCH = 7
CH_WIND = 8
CH_TENSION = 9
CH_OMEGA_DOT = 10
CH_ELEVATION = 11
N_CHANNELS = 12


@jit()
def _record(out: np.ndarray, trajectories: np.ndarray, sample: int, x: np.ndarray, beta: np.ndarray,
            wind: np.ndarray, tension: np.ndarray, omega_dot: np.ndarray, elevation: np.ndarray) -> None:
    for lane in range(LANES):
        traj = trajectories[lane]
        if traj < 0:
            continue
        for q in range(7):
            out[CH_STATE + q, traj, sample] = x[q, lane]
        out[CH_BLADE_PITCH, traj, sample] = beta[lane]
        out[CH_WIND, traj, sample] = wind[lane]
        out[CH_TENSION, traj, sample] = tension[lane]
        out[CH_OMEGA_DOT, traj, sample] = omega_dot[lane]
        out[CH_ELEVATION, traj, sample] = elevation[lane]


@jit(fastmath={"contract"})
def integrate_group(
    prm: np.ndarray, x0: np.ndarray, wind: np.ndarray, gains: np.ndarray, trajectories: np.ndarray, dt: float,
    n_steps: int,
    first_output: int, stride: int, tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray,
    ct: np.ndarray, waves_on: bool, k_re: np.ndarray, k_im: np.ndarray, mean_weights: np.ndarray,
    point_weights: np.ndarray, omegas: np.ndarray, out: np.ndarray,
) -> None:
    """RK4 for one group of LANES trajectories; ``trajectories[lane]`` is its row in ``out`` (−1: padding).

    ``wind[lane, i]`` is held during step i; the controller updates β after each step. Every work
    array lives on the stack (:mod:`fowt.lanes`), so the wave sums vectorize across lanes. The four
    stages of a step share one call of the right-hand side (a loop over the stages), so the
    compiler builds and optimizes its large inlined body once rather than four times.
    """
    y_re = stack_components()
    y_im = stack_components()
    scratch = stack_12()
    x = stack_7()
    xs = stack_7()
    slopes = stack_28()
    lane_state = stack_9()
    beta = lane_state[0]
    integral = lane_state[1]
    error_prev = lane_state[2]
    tension = lane_state[3]
    tension_scratch = lane_state[4]
    wind_now = lane_state[5]
    point_elevation = lane_state[6]
    x_out = lane_state[7]
    kd = lane_state[8]
    for lane in range(LANES):
        kd[lane] = gains[lane]
        integral[lane] = 0.0
        error_prev[lane] = 0.0
        point_elevation[lane] = 0.0
        x_out[lane] = prm[P_OUTPUT_X]
    fixed_pitch = prm[P_FIXED_PITCH]
    controlled = math.isnan(fixed_pitch)
    incremental = prm[P_INCREMENTAL_PID] != 0.0
    for lane in range(LANES):
        for q in range(7):
            x[q, lane] = x0[q]
        beta[lane] = prm[P_INITIAL_PITCH] if controlled else fixed_pitch
        if controlled and not incremental:
            error_prev[lane] = x0[6] - c.RATED_ROTOR_SPEED_RADPS
            kp, _ = scheduled_gains(beta[lane])
            integral[lane] = beta[lane] - kp * c.GEARBOX_RATIO * error_prev[lane]
    half = 0.5 * dt
    for i in range(n_steps + 1):
        t = i * dt
        for lane in range(LANES):
            wind_now[lane] = wind[lane, i]
        for stage in range(4):
            # k1 = f(x, t), k2 = f(x + dt/2 k1, t + dt/2), k3 = f(x + dt/2 k2, t + dt/2), k4 = f(x + dt k3, t + dt)
            if stage == 0:
                t_stage = t
                for q in range(7):
                    for lane in range(LANES):
                        xs[q, lane] = x[q, lane]
            else:
                t_stage = t + half if stage < 3 else t + dt
                weight = half if stage < 3 else dt
                previous = slopes[7 * (stage - 1) : 7 * stage]
                for q in range(7):
                    for lane in range(LANES):
                        xs[q, lane] = x[q, lane] + weight * previous[q, lane]
            rhs_lanes(prm, xs, t_stage, wind_now, beta, tsr_grid, pitch_grid_deg, cp, ct, waves_on, k_re, k_im,
                      mean_weights, omegas, y_re, y_im, scratch, slopes[7 * stage : 7 * stage + 7],
                      tension if stage == 0 else tension_scratch)
            if stage == 0:
                if i >= first_output and (i - first_output) % stride == 0:
                    if waves_on:
                        wave_products(prm, t, x_out, k_re, k_im, point_weights, y_re, y_im, point_elevation)
                    _record(out, trajectories, (i - first_output) // stride, x, beta, wind_now, tension, slopes[5],
                            point_elevation)
                if i == n_steps:
                    break
        if i < n_steps:
            _update(x, slopes, dt, beta, integral, error_prev, controlled, incremental, kd)


@inline
def _update(
    x: np.ndarray, slopes: np.ndarray, dt: float, beta: np.ndarray, integral: np.ndarray, error_prev: np.ndarray,
    controlled: bool, incremental: bool, kd: np.ndarray,
) -> None:
    """x ← x + dt/6 (k1 + 2 k2 + 2 k3 + k4) (``slopes`` rows 7(s−1) … 7s − 1 hold k_s), then the controller update of β."""
    for lane in range(LANES):
        rotor_pre = x[6, lane]
        for q in range(7):
            x[q, lane] = x[q, lane] + dt / 6.0 * (
                slopes[q, lane] + 2.0 * slopes[7 + q, lane] + 2.0 * slopes[14 + q, lane] + slopes[21 + q, lane]
            )
        if controlled:
            if incremental:
                beta[lane], integral[lane], error_prev[lane] = paper_pid(
                    beta[lane], integral[lane], error_prev[lane], rotor_pre, dt, kd[lane]
                )
            else:
                beta[lane], integral[lane], error_prev[lane] = standard_pid(
                    beta[lane], integral[lane], error_prev[lane], x[6, lane], dt, kd[lane]
                )


@jit(parallel=True)
def integrate_batch(
    prm: np.ndarray, x0: np.ndarray, wind: np.ndarray, gains: np.ndarray, groups: np.ndarray, dt: float,
    n_steps: int,
    first_output: int, stride: int, tsr_grid: np.ndarray, pitch_grid_deg: np.ndarray, cp: np.ndarray,
    ct: np.ndarray, waves_on: np.ndarray, k_re: np.ndarray, k_im: np.ndarray, mean_weights: np.ndarray,
    point_weights: np.ndarray, omegas: np.ndarray, out: np.ndarray,
) -> None:
    """All groups in parallel (threads over groups).

    ``groups[g, lane]`` is the trajectory index (−1 for padding); ``wind`` is (n_traj, n_steps + 1);
    ``gains`` is each trajectory's derivative gain K_d;
    ``k_re``/``k_im`` are (n_groups, N, LANES) complex amplitudes ω_j a_j e^{iφ_j}.
    """
    for g in prange(groups.shape[0]):
        lane_wind = np.empty((LANES, n_steps + 1))
        lane_gains = np.empty(LANES)
        for lane in range(LANES):
            traj = groups[g, lane]
            source = traj if traj >= 0 else groups[g, 0]
            lane_wind[lane, :] = wind[source, :]
            lane_gains[lane] = gains[source]
        integrate_group(prm, x0, lane_wind, lane_gains, groups[g], dt, n_steps, first_output, stride, tsr_grid,
                        pitch_grid_deg, cp, ct, waves_on[g], k_re[g], k_im[g], mean_weights, point_weights,
                        omegas, out)
