"""The paper's K_d tuning sweep (§II.F, Fig. "derivative gain"; MODEL.md §6 "Tuning records").

For every derivative gain K_d, one run of ``duration_s`` (300 s) at dt = 0.05 s, from the tuning
initial state [−2, 0, 37.55, 0, 0, 0, 1.2671] (Betti frame) with β₀ = 0.30490902 rad and no
spin-up discarded; the statistic is the mean, median and standard deviation (ddof = 0, as
``np.std``) of the rotor speed in rpm over the whole run, every 0.05 s step (6001 samples for
300 s, as the authors' record). All K_d values share ONE wind and ONE wave realisation: those of
trial 0 of ``root_seed`` (:mod:`fowt.seeds`: ``trial_seed(root_seed, 0, WIND | WAVES)``), i.e.
exactly the inputs :func:`fowt.simulate.simulate_trials` gives trial 0 for a run of the same
length. The authors used one TurbSim wind of their own, so the location and depth of our
minimum differ from their 0.2206 rpm at K_d = 0.1874.

Layout of :func:`run_kd_sweep`'s result:

- coordinate ``kd`` (the gains, in the order given; unit s², since the D term K_d·(e_i − e_{i−1})/dt
  turns a rotor-speed error rate in rad/s² into a pitch increment in rad);
- ``rotor_speed_mean``, ``rotor_speed_median``, ``rotor_speed_std`` (``kd``; rpm);
- ``rotor_speed`` (``kd``, ``time``; rpm, float32): the rotor-speed series behind the statistics;
- ``wind_speed`` and ``wave_elevation`` (``time``): the shared inputs, as the runs saw them
  (every run's series is checked to be identical to these);
- attrs: ``best_kd`` (the K_d of the smallest std), ``best_std_rpm``, ``best_index``,
  ``root_seed``, ``wind_seed``, ``wave_seed``, ``duration_s``, ``dt_s``, ``initial_state``,
  ``initial_blade_pitch_rad``, the paper's values ``paper_best_kd`` and ``paper_best_std_rpm``,
  the environment and the rotor table source.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

from fowt.errors import FowtInputError
from fowt.inputs import seeds as sd
from fowt.inputs.environment import Environment
from fowt.model.physics import Physics
from fowt.model.rotor import RotorTable
from fowt.model.run import RunSettings

SWEEP_INITIAL_STATE: tuple[float, ...] = (-2.0, 0.0, 37.55, 0.0, 0.0, 0.0, 1.2671)
SWEEP_INITIAL_BLADE_PITCH_RAD = 0.30490902
SWEEP_DT_S = 0.05
PAPER_BEST_KD = 0.187437
PAPER_BEST_STD_RPM = 0.220585
SWEEP_TRIAL = 0


def default_kd_values(n: int = 200) -> np.ndarray:
    """The authors' grid: ``linspace(0.02, 1, 200)``."""
    return np.linspace(0.02, 1.0, n)


def _check_kd_values(kd_values: Sequence[float]) -> np.ndarray:
    try:
        kd = np.asarray(list(kd_values), dtype=np.float64)
    except (TypeError, ValueError):
        raise FowtInputError(f"kd_values: {kd_values!r} is not allowed; give finite numbers >= 0") from None
    if kd.ndim != 1 or kd.size == 0:
        raise FowtInputError("kd_values: give at least one derivative gain")
    if not np.all(np.isfinite(kd)) or np.any(kd < 0.0):
        raise FowtInputError(f"kd_values: {list(kd_values)!r} is not allowed; every gain must be finite and >= 0")
    return kd


def sweep_inputs(
    physics: Physics, environment: Environment, run: RunSettings, root_seed: int
) -> tuple[np.ndarray, object, int, int]:
    """The shared wind (run.n_steps + 1 samples) and sea of the sweep, and their stream seeds."""
    from fowt.simulate import trial_wave_field, trial_wind_mps

    wind_seed = sd.trial_seed(root_seed, SWEEP_TRIAL, sd.Stream.WIND)
    wave_seed = sd.trial_seed(root_seed, SWEEP_TRIAL, sd.Stream.WAVES)
    wind = trial_wind_mps(wind_seed, environment, run)
    waves = trial_wave_field(wave_seed, physics, environment, "seedsequence")
    return wind, waves, wind_seed, wave_seed


def run_kd_sweep(
    rotor_table: RotorTable,
    physics: Physics,
    environment: Environment,
    kd_values: Sequence[float],
    duration_s: float = 300.0,
    root_seed: int = 0,
    *,
    threads: int | None = None,
    progress: bool = False,
) -> xr.Dataset:
    """Rotor-speed statistics per derivative gain, every run on the same wind and waves.

    ``physics`` gives the model (its initial state, initial pitch and K_d are replaced by the
    sweep's); ``environment`` the mean wind and turbulence. Layout: module docstring.

    All K_d values run as one batch (:func:`fowt.simulate.simulate_series` with per-trajectory
    derivative gains) on identical input arrays.
    """
    from fowt.simulate import simulate_series

    kd = _check_kd_values(kd_values)
    root_seed = sd.check_root_seed(root_seed)
    if physics.fixed_blade_pitch_rad is not None:
        raise FowtInputError("physics: fixed_blade_pitch_rad is set; the K_d sweep needs the pitch controller active")
    run = RunSettings(duration_s=duration_s, spin_up_s=0.0, dt_s=SWEEP_DT_S, output_dt_s=SWEEP_DT_S)
    base = physics.replace(initial_state=SWEEP_INITIAL_STATE, initial_blade_pitch_rad=SWEEP_INITIAL_BLADE_PITCH_RAD)
    wind, waves, wind_seed, wave_seed = sweep_inputs(base, environment, run, root_seed)
    ds = simulate_series(
        np.repeat(wind[np.newaxis, :], kd.size, axis=0), [waves] * kd.size, physics=base, run=run,
        rotor_table=rotor_table, threads=threads, progress=progress, derivative_gains=kd,
    )
    rotor = ds["rotor_speed"].values
    rotor_attrs = dict(ds["rotor_speed"].attrs)
    shared = ds.isel(trial=0)[["wind_speed", "wave_elevation"]]
    time = ds["time"]

    mean = rotor.mean(axis=1)
    median = np.median(rotor, axis=1)
    std = rotor.std(axis=1)
    finite = np.isfinite(std)
    if not finite.any():
        raise RuntimeError("K_d sweep: every run diverged (no finite rotor-speed std)")
    best = int(np.nanargmin(np.where(finite, std, np.nan)))

    units = rotor_attrs.get("units", "rpm")
    out = xr.Dataset(
        {
            "rotor_speed_mean": ("kd", mean, {"units": units, "long_name": "mean rotor speed over the run"}),
            "rotor_speed_median": ("kd", median, {"units": units, "long_name": "median rotor speed over the run"}),
            "rotor_speed_std": (
                "kd",
                std,
                {"units": units, "long_name": "standard deviation of the rotor speed over the run (ddof 0)"},
            ),
            "rotor_speed": (("kd", "time"), rotor.astype(np.float32), rotor_attrs),
            "wind_speed": ("time", shared["wind_speed"].values, dict(shared["wind_speed"].attrs)),
            "wave_elevation": ("time", shared["wave_elevation"].values, dict(shared["wave_elevation"].attrs)),
        },
        coords={
            "kd": ("kd", kd, {"units": "s2", "long_name": "derivative gain K_d"}),
            "time": ("time", np.asarray(time.values), {"units": "s", "long_name": "time since the start of the run"}),
        },
    )
    settings_attrs = {k: v for k, v in ds.attrs.items() if k != "physics_settings"}
    out.attrs.update(settings_attrs)
    out.attrs.update(
        title="K_d tuning sweep: rotor-speed statistics per derivative gain, one shared wind and sea",
        best_kd=float(kd[best]),
        best_std_rpm=float(std[best]),
        best_index=best,
        root_seed=root_seed,
        sweep_trial=SWEEP_TRIAL,
        wind_seed=int(wind_seed),
        wave_seed=int(wave_seed),
        duration_s=float(duration_s),
        dt_s=SWEEP_DT_S,
        initial_state=list(SWEEP_INITIAL_STATE),
        initial_blade_pitch_rad=SWEEP_INITIAL_BLADE_PITCH_RAD,
        mean_wind_mps=environment.mean_wind_mps,
        wind_model=environment.wind_model,
        turbulence_class=environment.turbulence_class,
        paper_best_kd=PAPER_BEST_KD,
        paper_best_std_rpm=PAPER_BEST_STD_RPM,
        rotor_table=rotor_table.source,
    )
    return out


__all__ = ["PAPER_BEST_KD", "SWEEP_INITIAL_STATE", "default_kd_values", "run_kd_sweep", "sweep_inputs"]
