"""The paper's steady-state validation (§II.E; MODEL.md §13.1 and §12 D5).

Still water, constant wind, the blade pitch held fixed and a constant generator torque; the
structure starts from ``physics.initial_state`` and settles. Two cases, as the authors' code ran
them (the paper's text says "18°" and "40 000 N·m", the code used the values below, D5):

- ``20mps``: 20 m/s, β = 0.30490902 rad (17.47°), T_E = 43 093.55 N·m (region 3);
- ``11mps``: 11 m/s, β = 0, T_E = 40 400 N·m (rated wind, region 2).

Each run lasts 3000 s at the ``run``'s dt and output spacing; nothing is discarded, so the
figure shows the approach to equilibrium. The summary statistics are over the last 500 s.

Layout of :func:`run_steady`'s result:

- dims ``(case, time)``: the 12 output variables of :func:`fowt.simulate.simulate_series`
  (CF attrs kept), ``time`` in s from the start;
- coordinates on ``case``: ``case`` (``"20mps"``, ``"11mps"``), ``case_wind_speed`` (m s-1),
  ``case_blade_pitch`` (rad), ``case_generator_torque`` (N m);
- summary over the last ``window_s`` (dims ``(case,)``): ``rotor_speed_mean``, ``surge_mean``,
  ``surge_std``, ``heave_mean``, ``pitch_mean`` and, for completeness, ``rotor_speed_std``,
  ``heave_std``, ``pitch_std`` (std with ddof = 0, as ``np.std``);
- the values the authors' code gives with their AeroDyn table (MODEL.md §13.1), for comparison:
  ``<name>_reference`` next to each summary that has one (NaN where none);
- attrs: ``duration_s``, ``spin_up_s``, ``dt_s``, ``output_dt_s``, ``summary_window_s``,
  ``target_rotor_speed_rpm`` (12.1, the paper's rated speed), the physics provenance and the
  rotor table source.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import xarray as xr

from fowt.errors import FowtInputError
from fowt.model.physics import Physics
from fowt.model.rotor import RotorTable
from fowt.model.run import RunSettings

TARGET_ROTOR_SPEED_RPM = 12.1
STEADY_DURATION_S = 3000.0
SUMMARY_WINDOW_S = 500.0


@dataclass(frozen=True)
class SteadyCase:
    """One steady validation run: constant wind, fixed blade pitch and generator torque."""

    name: str
    wind_speed_mps: float
    blade_pitch_rad: float
    generator_torque_nm: float
    label: str


STEADY_CASES: tuple[SteadyCase, ...] = (
    SteadyCase("20mps", 20.0, 0.30490902, 43_093.55, "20 m/s, β = 17.47°, T_E = 43 093.55 N·m"),
    SteadyCase("11mps", 11.0, 0.0, 40_400.0, "11 m/s, β = 0°, T_E = 40 400 N·m"),
)

#: What the authors' code gives (AeroDyn table, paper preset; MODEL.md §13.1): case -> summary -> value.
REFERENCE: dict[str, dict[str, float]] = {
    "20mps": {"rotor_speed_mean": 12.127, "surge_mean": 2.10, "surge_std": 0.05, "heave_mean": -0.006, "pitch_mean": 0.096},
    "11mps": {"rotor_speed_mean": 12.089, "surge_mean": 3.728, "heave_mean": -0.037, "pitch_mean": 0.188},
}

SUMMARY: tuple[tuple[str, str], ...] = (
    ("rotor_speed", "mean"),
    ("rotor_speed", "std"),
    ("surge", "mean"),
    ("surge", "std"),
    ("heave", "mean"),
    ("heave", "std"),
    ("pitch", "mean"),
    ("pitch", "std"),
)


def steady_run_settings(run: RunSettings, duration_s: float = STEADY_DURATION_S) -> RunSettings:
    """``run``'s dt and output spacing, with the steady runs' duration and no spin-up."""
    return RunSettings(duration_s=duration_s, spin_up_s=0.0, dt_s=run.dt_s, output_dt_s=run.output_dt_s)


def run_steady(
    rotor_table: RotorTable,
    run: RunSettings,
    physics: Physics,
    *,
    cases: Sequence[SteadyCase] = STEADY_CASES,
    duration_s: float = STEADY_DURATION_S,
    window_s: float = SUMMARY_WINDOW_S,
    threads: int | None = None,
) -> xr.Dataset:
    """Run the steady validation cases (still water, constant wind, fixed β and T_E).

    ``run`` supplies dt and the output spacing; the runs last ``duration_s`` from
    ``physics.initial_state`` with nothing discarded. Summary statistics are over the last
    ``window_s`` seconds (samples with t > duration − window). Layout: module docstring.
    """
    from fowt.simulate import simulate_series  # the simulator pulls in numba; import it when needed

    if not cases:
        raise FowtInputError("steady cases: give at least one case")
    steady_run = steady_run_settings(run, duration_s)
    if isinstance(window_s, bool) or not isinstance(window_s, (int, float)) or not 0.0 < window_s <= duration_s:
        raise FowtInputError(f"summary window: {window_s!r} s is not allowed; use a number in (0, {duration_s:g}] s")

    runs, settings = [], []
    for case in cases:
        case_physics = physics.replace(
            fixed_blade_pitch_rad=float(case.blade_pitch_rad),
            generator_torque_nm=float(case.generator_torque_nm),
        )
        wind = np.full((1, steady_run.n_steps + 1), float(case.wind_speed_mps))
        ds = simulate_series(
            wind, [None], physics=case_physics, run=steady_run, rotor_table=rotor_table, threads=threads
        )
        settings.append(str(ds.attrs.pop("physics_settings", "")))
        runs.append(ds.isel(trial=0, drop=True))
    out = xr.concat(runs, dim="case", combine_attrs="override", coords="minimal", compat="override")
    out = out.assign_coords(
        case=("case", [c.name for c in cases], {"long_name": "steady validation case"}),
        case_wind_speed=("case", [float(c.wind_speed_mps) for c in cases], {"units": "m s-1", "long_name": "constant wind speed"}),
        case_blade_pitch=("case", [float(c.blade_pitch_rad) for c in cases], {"units": "rad", "long_name": "fixed blade pitch"}),
        case_generator_torque=(
            "case",
            [float(c.generator_torque_nm) for c in cases],
            {"units": "N m", "long_name": "constant generator torque"},
        ),
        case_label=("case", [c.label for c in cases]),
        case_physics_settings=("case", settings, {"long_name": "physics settings of the case's run (JSON)"}),
    )

    out["time"].attrs.update(long_name="time since the start of the run", units="s")
    last = out.sel(time=out["time"] > duration_s - window_s)
    for name, stat in SUMMARY:
        values = getattr(last[name], stat)("time")
        attrs: dict[str, Any] = {
            "units": out[name].attrs.get("units"),
            "long_name": f"{out[name].attrs.get('long_name', name)} ({'mean' if stat == 'mean' else 'standard deviation'} "
            f"over the last {window_s:g} s)",
            "cell_methods": f"time: {'mean' if stat == 'mean' else 'standard_deviation'}",
        }
        out[f"{name}_{stat}"] = ("case", np.asarray(values.values, dtype=float), attrs)
        reference = [REFERENCE.get(c.name, {}).get(f"{name}_{stat}", np.nan) for c in cases]
        if np.any(np.isfinite(reference)):
            out[f"{name}_{stat}_reference"] = (
                "case",
                np.asarray(reference, dtype=float),
                {
                    "units": attrs["units"],
                    "long_name": f"{name}_{stat} of the authors' code with their AeroDyn table (MODEL.md 13.1)",
                },
            )

    out.attrs.update(
        duration_s=float(duration_s),
        spin_up_s=0.0,
        dt_s=float(steady_run.dt_s),
        output_dt_s=float(steady_run.output_dt_s),
        summary_window_s=float(window_s),
        target_rotor_speed_rpm=TARGET_ROTOR_SPEED_RPM,
        rotor_table=rotor_table.source,
        title="Steady-state validation: still water, constant wind, fixed blade pitch and generator torque",
    )
    return out


__all__ = ["REFERENCE", "STEADY_CASES", "SteadyCase", "run_steady", "steady_run_settings"]
