"""Controlled re-runs of flagged events and of sampled trials, and the wind-versus-wave verdict
(paper §III.B.3 "Long Correlated Tests").

Families (:data:`FAMILIES`), for one event of trial i with seeds (s_wind, s_wave):

==============================  ====================================  ==========================
family                          wind                                  waves
==============================  ====================================  ==========================
``original``                    s_wind (the trial's own)              s_wave (the trial's own)
``same_wind_new_waves``         s_wind                                R new wave seeds
``same_waves_new_wind``         R new wind seeds                      s_wave
``same_waves_constant_wind``    constant, the environment's mean      s_wave
``same_wind_still_water``       s_wind                                none (still water)
==============================  ====================================  ==========================

``original`` re-integrates the trial from its own seeds: it must reproduce the stored trajectory
(bitwise in float64 for the same code and machine; to the store's float32 precision against a
Zarr ensemble) and checks the whole chain. The two deterministic families have one member;
the random ones have R (``n_realizations``, default 32). New seeds are derived, never drawn:
realization r of stream s (0 wind, 1 waves, :class:`fowt.inputs.seeds.Stream`) of trial i is

    SeedSequence(root_seed, spawn_key=(i, s, 1000 + r)).generate_state(1, uint64)[0]

(the trial's own streams are ``spawn_key=(i, s)``, :mod:`fowt.seeds`), so re-running gives the
same re-runs and they are independent of the ensemble's streams. Every family of an event is
integrated in ONE :func:`fowt.simulate.simulate_series` batch on the ensemble's own time grid,
physics and rotor table (:class:`SimulationSetup`).

Output of :func:`run_reruns`: ``{family: Dataset}``, each with dims ``(realization, time)``, the
output variables of :func:`fowt.simulate.simulate_series`, per-realization coords
``wind_seed`` / ``wave_seed`` (uint64; 0 where unused) and ``wind_input`` / ``wave_input``
(``"seed"``, ``"constant 20 m/s"``, ``"still water"``), and attrs ``family``, ``event_trial``,
``window_start_s``, ``window_end_s``, ``seed_scheme``. :func:`realizations` splits one into
single-trajectory Datasets.

Verdict (:func:`verdict`, :func:`event_verdict`): the shares of the anomaly that the frozen wind
and the frozen waves reproduce, with bootstrap intervals over the R re-runs of each family, and
the label they imply (wind-dominant, wave-dominant or undetermined, with the reason):
:mod:`fowt.analysis.attribution`. Still water and constant wind are its limiting cases. The
re-runs share the original's record, so an event cut by its start or end stays cut: the verdict
says so (``starts_at_record_start``, ``ends_at_record_end`` and the end of its reason).
:func:`shares` gives the same numbers as a table.

Population (:func:`population_reruns`): for each sampled trial, one same-wind and one
same-waves re-run (realization 0 of its re-run seeds), reduced to per-trial measures as they are
integrated, for :func:`fowt.analysis.attribution.population_shares`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from fowt import spec as spec_json
from fowt.analysis.attribution import (
    CATEGORY_MEASURES,
    DEFAULT_MEASURES,
    event_attribution,
    flat_numbers,
    shares_table,
    trajectories,
    trial_measures,
)
from fowt.analysis.criteria import FAMILIES, LABELS, SAME_WAVES, SAME_WIND, AttributionRule
from fowt.analysis.defaults import REALIZATIONS
from fowt.errors import FowtInputError
from fowt.inputs import seeds as sd
from fowt.inputs.environment import Environment
from fowt.model.physics import Physics
from fowt.model.rotor import RotorTable
from fowt.model.run import RunSettings
from fowt.simulate import simulate_series, trial_wave_field, trial_wind_mps

REALIZATION_OFFSET = 1000
SEED_SCHEME = "SeedSequence(root_seed, spawn_key=(trial, stream, 1000 + r)).generate_state(1, uint64)[0]"


# ----------------------------------------------------------------------------------------------
# What a re-run needs to know about the ensemble's simulation
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SimulationSetup:
    """The ensemble's simulation settings: physics, environment, time grid, rotor table, seeds."""

    physics: Physics
    environment: Environment
    run: RunSettings
    rotor_table: RotorTable | None = None
    wave_phases: str = "seedsequence"
    root_seed: int = 0
    #: a re-run that diverges stops the stage (``stop``) or is left out of its family (``exclude``)
    diverged: str = "stop"

    @classmethod
    def from_attrs(cls, attrs: Mapping[str, Any], rotor_table: RotorTable | None = None) -> SimulationSetup:
        """From the pipeline ensemble's ``simulation_spec`` attribute (JSON text or a mapping)."""
        spec = attrs.get("simulation_spec")
        if spec is None:
            raise FowtInputError(
                "re-runs: the ensemble has no 'simulation_spec' attribute; give the SimulationSetup explicitly"
            )
        if isinstance(spec, str):
            try:
                spec = json.loads(spec)
            except json.JSONDecodeError as error:
                raise FowtInputError(f"re-runs: simulation_spec is not valid JSON ({error.msg})") from None
        try:
            return cls(
                physics=spec_json.physics_from_dict(spec["physics"]),
                environment=spec_json.environment_from_dict(spec["environment"]),
                run=spec_json.run_from_dict(spec["run"]),
                rotor_table=rotor_table,
                wave_phases=str(spec.get("wave_phases", "seedsequence")),
                root_seed=int(spec["seed_root"]),
            )
        except KeyError as error:
            raise FowtInputError(f"re-runs: simulation_spec lacks {error.args[0]!r}") from None


def rerun_seed(root_seed: int, trial: int, stream: sd.Stream, realization: int) -> int:
    """The seed of re-run realization ``realization`` of a trial's stream (module docstring)."""
    sequence = np.random.SeedSequence(
        sd.check_root_seed(root_seed), spawn_key=(int(trial), int(stream), REALIZATION_OFFSET + int(realization))
    )
    return int(sequence.generate_state(1, np.uint64)[0])


@dataclass(frozen=True)
class RerunSpec:
    """One re-run: its family, realization number and inputs (``None`` seed = constant / still)."""

    family: str
    realization: int
    wind_seed: int | None
    wave_seed: int | None
    constant_wind_mps: float | None = None


@dataclass(frozen=True)
class RerunPlan:
    """All re-runs of one event."""

    trial: int
    window: tuple[float, float]
    wind_seed: int
    wave_seed: int
    root_seed: int
    runs: tuple[RerunSpec, ...] = field(default_factory=tuple)

    def family(self, name: str) -> list[RerunSpec]:
        return [r for r in self.runs if r.family == name]


def _event_field(event: Mapping[str, Any], key: str) -> Any:
    try:
        return event[key]
    except (KeyError, IndexError, TypeError):
        raise FowtInputError(f"event: has no {key!r} (give a row of the events table)") from None


def _check_families(families: Iterable[str]) -> list[str]:
    chosen = list(dict.fromkeys(families))
    for f in chosen:
        if f not in FAMILIES:
            raise FowtInputError(f"re-run family: {f!r} is not allowed; use one of {', '.join(FAMILIES)}")
    return chosen


def plan_reruns(
    event: Mapping[str, Any],
    n_realizations: int = REALIZATIONS,
    *,
    root_seed: int | None = None,
    constant_wind_mps: float = 20.0,
    families: Sequence[str] = FAMILIES,
) -> RerunPlan:
    """The re-runs of one event (an events-table row with ``trial``, ``start_s``, ``end_s``,
    ``wind_seed``, ``wave_seed``). ``root_seed`` defaults to the row's ``seed_root``."""
    if isinstance(n_realizations, bool) or not isinstance(n_realizations, (int, np.integer)) or n_realizations < 1:
        raise FowtInputError(f"n_realizations: {n_realizations!r} is not allowed; use an integer >= 1")
    if root_seed is None:
        if not hasattr(event, "keys") or "seed_root" not in event:
            raise FowtInputError("re-runs: give root_seed (the ensemble's seed_root)")
        root_seed = int(event["seed_root"])
    if not math.isfinite(constant_wind_mps) or constant_wind_mps <= 0:
        raise FowtInputError(f"constant_wind_mps: {constant_wind_mps!r} is not allowed; use a positive speed")
    chosen = _check_families(families)
    trial = int(_event_field(event, "trial"))
    wind_seed, wave_seed = int(_event_field(event, "wind_seed")), int(_event_field(event, "wave_seed"))
    window = (float(_event_field(event, "start_s")), float(_event_field(event, "end_s")))
    runs: list[RerunSpec] = []
    for family in FAMILIES:
        if family not in chosen:
            continue
        if family == "original":
            runs.append(RerunSpec(family, 0, wind_seed, wave_seed))
        elif family == "same_wind_new_waves":
            runs += [RerunSpec(family, r, wind_seed, rerun_seed(root_seed, trial, sd.Stream.WAVES, r))
                     for r in range(n_realizations)]
        elif family == "same_waves_new_wind":
            runs += [RerunSpec(family, r, rerun_seed(root_seed, trial, sd.Stream.WIND, r), wave_seed)
                     for r in range(n_realizations)]
        elif family == "same_waves_constant_wind":
            runs.append(RerunSpec(family, 0, None, wave_seed, float(constant_wind_mps)))
        elif family == "same_wind_still_water":
            runs.append(RerunSpec(family, 0, wind_seed, None))
    return RerunPlan(trial, window, wind_seed, wave_seed, int(root_seed), tuple(runs))


def run_reruns(
    event: Mapping[str, Any],
    setup: SimulationSetup,
    n_realizations: int = REALIZATIONS,
    *,
    families: Sequence[str] = FAMILIES,
    constant_wind_mps: float | None = None,
    original: xr.Dataset | None = None,
    threads: int | None = None,
) -> dict[str, xr.Dataset]:
    """Integrate every re-run of one event in one batch; ``{family: Dataset}`` (module docstring).

    ``constant_wind_mps`` defaults to ``setup.environment.mean_wind_mps`` (the paper's 20 m/s).
    With ``original`` (the event's stored trajectory) the ``original`` family's attrs get
    ``reproduction_max_abs_diff`` (JSON: variable → max |re-run − stored| over time).
    """
    if setup.rotor_table is None:
        raise FowtInputError("re-runs: the SimulationSetup needs the ensemble's rotor table")
    constant = setup.environment.mean_wind_mps if constant_wind_mps is None else float(constant_wind_mps)
    plan = plan_reruns(event, n_realizations, root_seed=setup.root_seed, constant_wind_mps=constant, families=families)
    run = setup.run
    wind_cache: dict[int, np.ndarray] = {}
    wave_cache: dict[int, Any] = {}

    def wind_of(spec: RerunSpec) -> np.ndarray:
        if spec.wind_seed is None:
            return np.full(run.n_steps + 1, float(spec.constant_wind_mps))
        if spec.wind_seed not in wind_cache:
            wind_cache[spec.wind_seed] = trial_wind_mps(spec.wind_seed, setup.environment, run)
        return wind_cache[spec.wind_seed]

    def waves_of(spec: RerunSpec) -> Any:
        if spec.wave_seed is None:
            return None
        if spec.wave_seed not in wave_cache:
            wave_cache[spec.wave_seed] = trial_wave_field(spec.wave_seed, setup.physics, setup.environment,
                                                          setup.wave_phases)
        return wave_cache[spec.wave_seed]

    wind = np.stack([wind_of(s) for s in plan.runs])
    sea = [waves_of(s) for s in plan.runs]
    batch = simulate_series(wind, sea, physics=setup.physics, run=run, rotor_table=setup.rotor_table,
                            threads=threads, progress=False, diverged=setup.diverged)
    diverged = {entry["trial"] for entry in batch.attrs.pop("diverged_trials", [])}
    out: dict[str, xr.Dataset] = {}
    for family in FAMILIES:
        members = [i for i, s in enumerate(plan.runs) if s.family == family]
        index = [i for i in members if i not in diverged]
        if not index:
            continue
        specs = [plan.runs[i] for i in index]
        ds = batch.isel(trial=index).rename({"trial": "realization"})
        ds = ds.assign_coords(
            realization=("realization", np.array([s.realization for s in specs], dtype=np.int64)),
            wind_seed=("realization", np.array([s.wind_seed or 0 for s in specs], dtype=np.uint64)),
            wave_seed=("realization", np.array([s.wave_seed or 0 for s in specs], dtype=np.uint64)),
            wind_input=("realization", ["seed" if s.wind_seed is not None else f"constant {s.constant_wind_mps:g} m/s"
                                        for s in specs]),
            wave_input=("realization", ["seed" if s.wave_seed is not None else "still water" for s in specs]),
        )
        ds.attrs.update(
            family=family,
            diverged_realizations=len(members) - len(index),
            event_trial=plan.trial,
            window_start_s=plan.window[0],
            window_end_s=plan.window[1],
            seed_root=plan.root_seed,
            seed_scheme=SEED_SCHEME,
        )
        out[family] = ds
    if original is not None and "original" in out:
        stored = trajectories(original, "original")[0]
        rerun = out["original"].isel(realization=0)
        diffs = {}
        for name in rerun.data_vars:
            if name in stored.data_vars and stored[name].dims == ("time",):
                a = np.asarray(rerun[name].values, dtype=np.float64)
                b = np.asarray(stored[name].values, dtype=np.float64)
                if a.shape == b.shape:
                    diffs[str(name)] = float(np.nanmax(np.abs(a - b))) if a.size else 0.0
        out["original"].attrs["reproduction_max_abs_diff"] = json.dumps(diffs, sort_keys=True)
    return out


def population_reruns(
    trials: pd.DataFrame,
    setup: SimulationSetup,
    *,
    batch_trials: int = 50,
    threads: int | None = None,
    envelope_window_s: float = AttributionRule.envelope_window_s,
    progress: Any = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-trial measures (:func:`fowt.analysis.attribution.trial_measures`) of each trial's
    same-wind and same-waves re-run: ``trials`` has the columns ``trial``, ``wind_seed`` and
    ``wave_seed``. Integrated ``batch_trials`` trials at a time (memory stays bounded);
    ``progress(done, total)`` is called after each batch."""
    if setup.rotor_table is None:
        raise FowtInputError("re-runs: the SimulationSetup needs the ensemble's rotor table")
    rows = trials.sort_values("trial").to_dict("records")
    same_wind, same_waves = [], []
    for first in range(0, len(rows), max(1, int(batch_trials))):
        chunk = rows[first:first + max(1, int(batch_trials))]
        specs = [(int(r["trial"]), int(r["wind_seed"]), rerun_seed(setup.root_seed, int(r["trial"]), sd.Stream.WAVES, 0))
                 for r in chunk]
        specs += [(int(r["trial"]), rerun_seed(setup.root_seed, int(r["trial"]), sd.Stream.WIND, 0), int(r["wave_seed"]))
                  for r in chunk]
        wind = np.stack([trial_wind_mps(w, setup.environment, setup.run) for _, w, _ in specs])
        sea = [trial_wave_field(v, setup.physics, setup.environment, setup.wave_phases) for _, _, v in specs]
        batch = simulate_series(wind, sea, physics=setup.physics, run=setup.run, rotor_table=setup.rotor_table,
                                threads=threads, progress=False, diverged=setup.diverged)
        # a trial is left out when either of its re-runs diverged (the pairs must stay whole)
        diverged = {entry["trial"] % len(chunk) for entry in batch.attrs.pop("diverged_trials", [])}
        kept = [i for i in range(len(chunk)) if i not in diverged]
        # float32 like the stored originals, so that no share reflects the store's rounding
        batch = batch.assign_coords(trial=[t for t, _, _ in specs]).astype(np.float32)
        measures = trial_measures(batch, envelope_window_s)
        same_wind.append(measures.iloc[:len(chunk)].iloc[kept])
        same_waves.append(measures.iloc[len(chunk):].iloc[kept])
        if progress is not None:
            progress(first + len(chunk), len(rows))
    return pd.concat(same_wind), pd.concat(same_waves)


def realizations(ds: xr.Dataset) -> list[xr.Dataset]:
    """The single-trajectory Datasets of a family (or of any Dataset with one extra dim)."""
    dim = "realization" if "realization" in ds.dims else ("trial" if "trial" in ds.dims else None)
    if dim is None:
        return [ds]
    return [ds.isel({dim: i}) for i in range(ds.sizes[dim])]


# ----------------------------------------------------------------------------------------------
# Attribution and verdict
# ----------------------------------------------------------------------------------------------


def verdict(
    original: xr.Dataset,
    same_wind: Sequence[xr.Dataset] | xr.Dataset,
    same_waves: Sequence[xr.Dataset] | xr.Dataset,
    window: tuple[float, float],
    **options: Any,
) -> tuple[str, dict[str, Any]]:
    """``(label, numbers)``: is the anomaly in ``window`` wind-dominant, wave-dominant or undetermined?

    ``original``: the trajectory (a ``trial`` dim of size one is accepted); ``same_wind`` /
    ``same_waves``: re-runs keeping the original's wind / waves, any number of each (lists of
    single-trajectory Datasets, or Datasets with a ``realization`` dim). ``options``: those of
    :func:`fowt.analysis.attribution.event_attribution` (``measures``, ``still_water``,
    ``constant_wind``, ``baseline``, ``rule``), whose result ``numbers`` is: every share with
    its interval, the label and its reason, and whether the window is cut by the record's start
    or end (``starts_at_record_start``, ``ends_at_record_end``; the reason then says so).
    """
    numbers = event_attribution(original, same_wind, same_waves, window, **options)
    return numbers["label"], numbers


def shares(
    original: xr.Dataset,
    same_wind: Sequence[xr.Dataset] | xr.Dataset,
    same_waves: Sequence[xr.Dataset] | xr.Dataset,
    window: tuple[float, float],
    **options: Any,
) -> pd.DataFrame:
    """The shares behind :func:`verdict` (same arguments) as a table: one row per (measure,
    quantity) with ``estimate``, ``low`` and ``high`` (:func:`fowt.analysis.attribution.shares_table`)."""
    return shares_table(verdict(original, same_wind, same_waves, window, **options)[1])


def event_verdict(
    reruns: Mapping[str, xr.Dataset],
    window: tuple[float, float] | None = None,
    *,
    original: xr.Dataset | None = None,
    category: str | None = None,
    baseline: Sequence[xr.Dataset] | xr.Dataset = (),
    rule: AttributionRule = AttributionRule(),
) -> tuple[str, dict[str, Any]]:
    """:func:`verdict` of a :func:`run_reruns` result, with the measures of the event's
    ``category`` (:data:`CATEGORY_MEASURES`), still water and constant wind as the limiting
    cases. ``original`` defaults to the reproduction (family ``original``); ``window`` to the
    families' ``window_start_s`` / ``window_end_s``."""
    if original is None:
        if "original" not in reruns:
            raise FowtInputError("event verdict: give the original trajectory or an 'original' family")
        original = reruns["original"]
    if window is None:
        any_ds = next(iter(reruns.values()))
        window = (any_ds.attrs["window_start_s"], any_ds.attrs["window_end_s"])
    if category is not None and category not in CATEGORY_MEASURES:
        raise FowtInputError(f"event verdict: category {category!r} is not allowed; use one of {', '.join(CATEGORY_MEASURES)}")
    return verdict(
        original,
        reruns.get(SAME_WIND[0], []),
        reruns.get(SAME_WAVES[0], []),
        window,
        measures=CATEGORY_MEASURES[category] if category else DEFAULT_MEASURES,
        still_water=reruns.get(SAME_WIND[1]),
        constant_wind=reruns.get(SAME_WAVES[1]),
        baseline=baseline,
        rule=rule,
    )


# ----------------------------------------------------------------------------------------------
# Tables
# ----------------------------------------------------------------------------------------------


def _records(verdicts: Any) -> list[dict[str, Any]]:
    """Flat records (:func:`fowt.analysis.attribution.flat_numbers`) of verdicts given as
    ``(label, numbers)`` pairs, attribution results, flat dicts or a DataFrame."""
    if isinstance(verdicts, pd.DataFrame):
        return verdicts.to_dict("records")
    out = []
    for item in verdicts:
        if isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], Mapping):
            item = item[1]
        if not isinstance(item, Mapping):
            raise FowtInputError("verdicts: give (label, numbers) pairs, dicts or a DataFrame")
        out.append({**{k: v for k, v in item.items() if k != "measures"}, **flat_numbers(item)}
                   if "measures" in item else dict(item))
    return out


def verdict_table(verdicts: Any) -> pd.DataFrame:
    """One row per event: the scalar numbers of each verdict (nested values left out)."""
    return pd.DataFrame([{k: v for k, v in rec.items() if not isinstance(v, (Mapping, list, tuple))}
                         for rec in _records(verdicts)])


def summary_table(verdicts: Any) -> pd.DataFrame:
    """How often and how strongly the paper's conclusion (wind drives the anomalies) holds: one
    row for all events and one per category.

    Columns: ``category``, ``n_events``, ``wind_dominant``, ``wave_dominant``, ``undetermined``,
    ``paper_conclusion_fraction`` (wind-dominant / events), and over the events the mean of the
    primary measure's ``wind_share``, ``waves_share`` and their ``difference``, and
    ``min_difference_low`` (the smallest lower bound of the difference).
    """
    records = _records(verdicts)
    groups: dict[str, list[dict[str, Any]]] = {"all": records}
    for rec in records:
        if rec.get("category") is not None:
            groups.setdefault(str(rec["category"]), []).append(rec)
    rows = []
    for name, recs in groups.items():
        n = len(recs)
        labels = [r.get("label") for r in recs]

        def mean(key: str, recs: list[dict[str, Any]] = recs) -> float:
            vals = np.array([r.get(key, math.nan) for r in recs], dtype=float)
            vals = vals[np.isfinite(vals)]
            return float(vals.mean()) if vals.size else math.nan

        lows = np.array([r.get("difference_low", math.nan) for r in recs], dtype=float)
        rows.append({
            "category": name,
            "n_events": n,
            "wind_dominant": labels.count(LABELS[0]),
            "wave_dominant": labels.count(LABELS[1]),
            "undetermined": labels.count(LABELS[2]),
            "paper_conclusion_fraction": labels.count(LABELS[0]) / n if n else math.nan,
            "mean_wind_share": mean("wind_share"),
            "mean_waves_share": mean("waves_share"),
            "mean_difference": mean("difference"),
            "min_difference_low": float(np.nanmin(lows)) if np.isfinite(lows).any() else math.nan,
        })
    return pd.DataFrame(rows)


__all__ = [
    "CATEGORY_MEASURES",
    "FAMILIES",
    "LABELS",
    "SAME_WAVES",
    "SAME_WIND",
    "AttributionRule",
    "RerunPlan",
    "RerunSpec",
    "SimulationSetup",
    "event_verdict",
    "plan_reruns",
    "population_reruns",
    "realizations",
    "rerun_seed",
    "run_reruns",
    "shares",
    "summary_table",
    "verdict",
    "verdict_table",
]
