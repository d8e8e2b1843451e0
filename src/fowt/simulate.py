"""Simulate trajectories: stochastic trials from seeds, or given wind series and sea states."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import xarray as xr

from fowt.errors import FowtInputError
from fowt.inputs import seeds as sd
from fowt.inputs import waves as wv
from fowt.inputs.environment import Environment
from fowt.inputs.standard import InputSpace, phases_from_normals
from fowt.inputs.wind import hub_wind_from_normals, synthesize_hub_wind
from fowt.model import integrate as integ
from fowt.model import sea
from fowt.model.limits import DIVERGED_MODES, TRAJECTORY_ENVELOPE
from fowt.model.physics import Physics
from fowt.model.rotor import RotorTable
from fowt.model.run import RunSettings
from fowt.model.trajectories import to_dataset
from fowt.variables import VARIABLES

#: Float64 arrays held per output sample of a trial: the kernel's channels, the dataset, their float32 copy.
_OUTPUT_ARRAYS = 3 * len(VARIABLES)
#: Float64 arrays held per integration step of a trial: its wind and the synthesis' transforms of one trial.
_STEP_ARRAYS = 1
_SYNTHESIS_ARRAYS = 16


def available_memory_bytes() -> int:
    """The memory this machine can give a run now (MemAvailable on Linux, else the physical memory)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 2**63


def run_bytes(n_trials: int, run: RunSettings) -> int:
    """Bytes a run of ``n_trials`` trajectories on the grid ``run`` holds at its peak (estimate)."""
    per_trial = 8 * (_STEP_ARRAYS * (run.n_steps + 1) + _OUTPUT_ARRAYS * run.n_outputs)
    return n_trials * per_trial + 8 * _SYNTHESIS_ARRAYS * (run.n_steps + 1)


def check_fits(n_trials: int, run: RunSettings, available: int | None = None) -> None:
    """Raise a one-line :class:`FowtInputError` unless ``n_trials`` trajectories on ``run`` fit in memory."""
    available = available_memory_bytes() if available is None else available
    needed = run_bytes(n_trials, run)
    if needed <= available:
        return
    gib = 2.0**30
    one = run_bytes(1, run)
    if one > available:
        raise FowtInputError(
            f"run: one trial of {run.n_steps} steps ({run.duration_s:g} s at dt {run.dt_s:g} s) needs "
            f"{one / gib:.3g} GiB, more than the {available / gib:.3g} GiB available; use a shorter duration or a larger dt"
        )
    fits = max(1, (available - 8 * _SYNTHESIS_ARRAYS * (run.n_steps + 1)) // (one - 8 * _SYNTHESIS_ARRAYS * (run.n_steps + 1)))
    raise FowtInputError(
        f"trials: {n_trials} trials of {run.n_steps} steps need {needed / gib:.3g} GiB, more than the "
        f"{available / gib:.3g} GiB available; at most {fits} trials fit at these settings"
    )


def _departures(ds: xr.Dataset) -> dict[int, tuple[int, str, float]]:
    """Per trajectory index that became non-finite or left :data:`~fowt.model.limits.TRAJECTORY_ENVELOPE`:
    its first such output (time index, variable, value)."""
    first: dict[int, tuple[int, str, float]] = {}
    for name in VARIABLES:
        if name not in ds:
            continue
        values = ds[name].values
        low, high = TRAJECTORY_ENVELOPE.get(name, (-np.inf, np.inf))
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(values) | (values < low) | (values > high)
        for trial_index in np.flatnonzero(bad.any(axis=1)):
            time_index = int(np.argmax(bad[trial_index]))
            if trial_index not in first or time_index < first[trial_index][0]:
                first[int(trial_index)] = (time_index, name, float(values[trial_index, time_index]))
    return first


def _reason(ds: xr.Dataset, trial_index: int, departure: tuple[int, str, float]) -> str:
    time_index, name, value = departure
    units = ds[name].attrs.get("units", "")
    bounds = TRAJECTORY_ENVELOPE.get(name)
    where = f"outside the model's envelope {bounds[0]:g} .. {bounds[1]:g} {units}" if bounds and np.isfinite(value) else "not finite"
    return (f"trial {int(ds['trial'].values[trial_index])}: {name} is {value:g} {units} at t = "
            f"{float(ds['time'].values[time_index]):g} s after the spin-up, {where}")


def check_envelope(ds: xr.Dataset) -> None:
    """Raise a one-line :class:`FowtInputError` naming the trial, the time and the variable where a
    trajectory first became non-finite or left :data:`~fowt.model.limits.TRAJECTORY_ENVELOPE`."""
    departures = _departures(ds)
    if not departures:
        return
    trial_index = min(departures, key=lambda index: (departures[index][0], index))
    raise FowtInputError(
        f"{_reason(ds, trial_index, departures[trial_index])}; the trajectory diverged "
        "(use a smaller dt or inputs within their documented ranges, or diverged_trials: exclude)"
    )


def exclude_diverged(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with every diverged trajectory's values NaN and ``attrs["diverged_trials"]`` listing
    them, ``[{"trial": id, "reason": one line}, ...]`` (no attribute when none diverged: the
    result is then exactly what ``stop`` gives)."""
    departures = _departures(ds)
    if departures:
        ds.attrs["diverged_trials"] = [
            {"trial": int(ds["trial"].values[index]), "reason": _reason(ds, index, departures[index])}
            for index in sorted(departures)
        ]
        rows = np.array(sorted(departures))
        for name in ds.data_vars:
            if ds[name].dims and ds[name].dims[0] == "trial" and np.issubdtype(ds[name].dtype, np.floating):
                ds[name].values[rows] = np.nan
    return ds


def output_times_s(run: RunSettings) -> np.ndarray:
    """Output time axis (s since the end of the spin-up)."""
    return np.arange(run.n_outputs) * run.output_dt_s


def trial_wind_mps(wind_seed: int, environment: Environment, run: RunSettings) -> np.ndarray:
    """A trial's hub wind, one sample per integration step (n_steps + 1), from its wind stream."""
    return synthesize_hub_wind(
        environment.mean_wind_mps,
        run.n_steps + 1,
        run.dt_s,
        sd.stream_rng(wind_seed),
        model=environment.wind_model,
        turbulence_class=environment.turbulence_class,
        hub_height_m=environment.hub_height_m,
    )


def trial_wave_field(wave_seed: int, physics: Physics, environment: Environment, wave_phases: str) -> sea.WaveField:
    """A trial's sea: phases from its wave stream, or the authors' legacy draw of the seed's low 32 bits."""
    if wave_phases == "seedsequence":
        phases = wv.stream_phases_rad(sd.stream_rng(wave_seed), physics.wave_components)
    elif wave_phases == "numpy-legacy":
        phases = wv.legacy_phases_rad(int(wave_seed) % 2**32, physics.wave_components)
    else:
        raise FowtInputError(
            f"wave_phases: {wave_phases!r} is not allowed; use one of {', '.join(wv.PHASE_METHODS)}"
        )
    return wv.make_wave_field(physics, environment.sea, phases)


def trial_winds_mps(wind_seeds: Sequence[int], environment: Environment, run: RunSettings) -> np.ndarray:
    """The hub wind of several trials, (n_trials, n_steps + 1), one row per wind seed."""
    wind_mps = np.empty((len(wind_seeds), run.n_steps + 1))
    for row, seed in enumerate(wind_seeds):
        wind_mps[row] = trial_wind_mps(seed, environment, run)
    return wind_mps


def trial_seas(
    wave_seeds: Sequence[int], physics: Physics, environment: Environment, wave_phases: str
) -> list[sea.WaveField]:
    """The sea of several trials, one per wave seed."""
    return [trial_wave_field(s, physics, environment, wave_phases) for s in wave_seeds]


def simulate_series(
    wind_mps: np.ndarray,
    waves: Sequence[sea.WaveField | None],
    *,
    physics: Physics,
    run: RunSettings,
    rotor_table: RotorTable,
    trials: Sequence[int] | None = None,
    threads: int | None = None,
    progress: bool = False,
    derivative_gains: Sequence[float] | None = None,
    diverged: str = "stop",
) -> xr.Dataset:
    """Trajectories for given inputs: ``wind_mps`` (n_traj, run.n_steps + 1) held per step, ``waves[i]`` None = still water.

    ``derivative_gains`` sets K_d per trajectory (default: ``physics.derivative_gain`` for all).
    ``diverged`` (:data:`DIVERGED_MODES`): a trajectory that leaves the model's envelope stops the
    run with an error (``stop``) or is excluded (``exclude``: :func:`exclude_diverged`).
    """
    if diverged not in DIVERGED_MODES:
        raise FowtInputError(f"diverged: {diverged!r} is not allowed; use one of {', '.join(DIVERGED_MODES)}")
    wind = np.atleast_2d(np.asarray(wind_mps, dtype=np.float64))
    if wind.shape[1] < run.n_steps + 1:
        raise FowtInputError(
            f"wind series: {wind.shape[1]} samples cover {(wind.shape[1] - 1) * run.dt_s:g} s; "
            f"the run needs {run.n_steps + 1} samples ({run.duration_s:g} s at dt {run.dt_s:g} s)"
        )
    check_fits(wind.shape[0], run)
    if not np.all(np.isfinite(wind[:, : run.n_steps + 1])):
        raise FowtInputError("wind series: contains non-finite values; every sample must be a finite speed in m/s")
    raw = integ.integrate(
        physics, rotor_table, run, wind[:, : run.n_steps + 1], waves, threads, progress,
        None if derivative_gains is None else np.asarray(derivative_gains, dtype=np.float64),
    )
    trial_ids = np.arange(wind.shape[0]) if trials is None else np.asarray(trials)
    ds = to_dataset(raw, output_times_s(run), physics, trial_ids)
    ds.attrs["rotor_table"] = rotor_table.source
    if diverged == "exclude":
        return exclude_diverged(ds)
    check_envelope(ds)
    return ds


def simulate_trials(
    trials: Sequence[int],
    root_seed: int,
    *,
    physics: Physics,
    environment: Environment,
    run: RunSettings,
    rotor_table: RotorTable,
    wave_phases: str = wv.DEFAULT_PHASE_METHOD,
    threads: int | None = None,
    progress: bool = True,
    diverged: str = "stop",
) -> xr.Dataset:
    """Stochastic trials: trial i's wind and waves come from (root_seed, i) alone (:mod:`fowt.seeds`);
    ``diverged`` as in :func:`simulate_series`."""
    check_fits(len(trials), run)
    table = sd.seed_table(root_seed, trials)
    wind = trial_winds_mps(table["wind_seed"], environment, run)
    waves = trial_seas(table["wave_seed"], physics, environment, wave_phases)
    ds = simulate_series(
        wind, waves, physics=physics, run=run, rotor_table=rotor_table, trials=table["trial"],
        threads=threads, progress=progress, diverged=diverged,
    )
    ds["wind_seed"] = ("trial", table["wind_seed"], {"long_name": "seed of the trial's wind stream"})
    ds["wave_seed"] = ("trial", table["wave_seed"], {"long_name": "seed of the trial's wave stream"})
    ds.attrs.update(
        seed_root=int(root_seed),
        wave_phases=wave_phases,
        mean_wind_mps=environment.mean_wind_mps,
        wind_model=environment.wind_model,
        turbulence_class=environment.turbulence_class,
        **wv.sea_attributes(physics, environment.sea),
    )
    return ds


def input_space(physics: Physics, run: RunSettings) -> InputSpace:
    """The standard-normal space of this physics' and time grid's trials (:mod:`fowt.inputs.standard`)."""
    return InputSpace.of(run.n_steps + 1, physics.wave_components)


def simulate_inputs(
    inputs: np.ndarray,
    *,
    physics: Physics,
    environment: Environment,
    run: RunSettings,
    rotor_table: RotorTable,
    threads: int | None = None,
    progress: bool = False,
    diverged: str = "stop",
) -> xr.Dataset:
    """Trajectories of standard-normal inputs ``u = (z, w)``, (n_traj, dimension) (:mod:`fowt.inputs.standard`):
    the wind from ``z`` as the synthesis makes it from its draws, the phases φ = 2π Φ(w), then
    :func:`simulate_series` (the same kernel, batched). ``diverged`` as there."""
    space = input_space(physics, run)
    wind_normals, wave_normals = space.split(np.atleast_2d(inputs))
    check_fits(wind_normals.shape[0], run)
    wind = np.empty((wind_normals.shape[0], run.n_steps + 1))
    for row, normals in enumerate(wind_normals):
        wind[row] = hub_wind_from_normals(
            environment.mean_wind_mps, run.n_steps + 1, run.dt_s, normals, model=environment.wind_model,
            turbulence_class=environment.turbulence_class, hub_height_m=environment.hub_height_m,
        )
    waves = [wv.make_wave_field(physics, environment.sea, phases_from_normals(w)) for w in wave_normals]
    ds = simulate_series(wind, waves, physics=physics, run=run, rotor_table=rotor_table, threads=threads,
                         progress=progress, diverged=diverged)
    ds.attrs.update(mean_wind_mps=environment.mean_wind_mps, wind_model=environment.wind_model,
                    turbulence_class=environment.turbulence_class, **wv.sea_attributes(physics, environment.sea))
    return ds
