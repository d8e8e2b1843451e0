"""Controlled re-runs of flagged events and the wind-versus-wave verdict (paper §III.B.3 "Long Correlated Tests").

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
the random ones have R (``n_realizations``, default 5). New seeds are derived, never drawn:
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

Similarity (:func:`similarity`) of a re-run to the original over the window [a, b]:

- envelope ``e(t)``: centred moving RMS (``envelope_window_s``) of ``variable`` (default pitch
  rate) minus the original's median over its whole record (the same centre for both);
- ``envelope_correlation``: Pearson r of the two envelopes over [a − context_s, b + context_s]
  (clipped to the record), so the onset and the decay count;
- ``persistence``: the fraction of [a, b] where the envelope is at or above a threshold θ. By
  default each trajectory is judged against its *own* normal: θ is the ``baseline_quantile``
  of its own envelope outside [a, b] (a still-water or constant-wind re-run moves less overall;
  what matters is whether it is elevated in the window relative to the rest of its record).
  A given ``threshold`` (e.g. the ensemble's normal level) is used for every trajectory instead;
- ``persistence_ratio`` = persistence(re-run) / persistence(original);
- ``rms_ratio`` (re-run / original RMS deviation over [a, b]) and ``signal_correlation``
  (Pearson r of the raw variable over [a, b]) are reported, not used;
- the re-run **keeps** the anomaly when ``envelope_correlation ≥ min_correlation`` and
  ``persistence_ratio ≥ min_persistence_ratio``.

Verdict (:func:`verdict`): with f_wind / f_waves the fractions of same-wind / same-waves
re-runs that keep the anomaly, **wind-driven** if f_wind ≥ ``keep_fraction`` and f_waves ≤
``lose_fraction``; **wave-driven** in the mirror case; otherwise **mixed** (both keep it, neither
does, the evidence is in between, a family is empty, or the original is not elevated in the
window at all) with the reason in ``numbers["reason"]``. It is a measurement: the rule and its
defaults (:class:`VerdictRule`) are fixed before looking at any result.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from fowt import spec as spec_json
from fowt.analysis.criteria import FAMILIES, LABELS, SAME_WAVES, SAME_WIND, VerdictRule
from fowt.analysis.events import moving_rms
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
    n_realizations: int = 5,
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
    n_realizations: int = 5,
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
                            threads=threads, progress=False)
    out: dict[str, xr.Dataset] = {}
    for family in FAMILIES:
        index = [i for i, s in enumerate(plan.runs) if s.family == family]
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
            event_trial=plan.trial,
            window_start_s=plan.window[0],
            window_end_s=plan.window[1],
            seed_root=plan.root_seed,
            seed_scheme=SEED_SCHEME,
        )
        out[family] = ds
    if original is not None and "original" in out:
        stored = _single(original, "original")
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


def realizations(ds: xr.Dataset) -> list[xr.Dataset]:
    """The single-trajectory Datasets of a family (or of any Dataset with one extra dim)."""
    dim = "realization" if "realization" in ds.dims else ("trial" if "trial" in ds.dims else None)
    if dim is None:
        return [ds]
    return [ds.isel({dim: i}) for i in range(ds.sizes[dim])]


# ----------------------------------------------------------------------------------------------
# Similarity and verdict
# ----------------------------------------------------------------------------------------------


def _single(ds: xr.Dataset, what: str) -> xr.Dataset:
    """A single-trajectory Dataset over ``time``: a ``trial`` / ``realization`` dim of size one is dropped."""
    if not isinstance(ds, xr.Dataset):
        raise FowtInputError(f"{what}: must be an xarray Dataset with a 'time' coordinate")
    if "time" not in ds.dims:
        raise FowtInputError(f"{what}: has no 'time' dimension")
    for dim in list(ds.dims):
        if dim == "time":
            continue
        if ds.sizes[dim] != 1:
            raise FowtInputError(f"{what}: give one trajectory (its {dim!r} dim has {ds.sizes[dim]} entries)")
        ds = ds.isel({dim: 0})
    return ds


def _series(ds: xr.Dataset, variable: str, what: str) -> tuple[np.ndarray, np.ndarray]:
    if variable not in ds.data_vars:
        raise FowtInputError(f"{what}: has no variable {variable!r}")
    return np.asarray(ds["time"].values, dtype=np.float64), np.asarray(ds[variable].values, dtype=np.float64)


def _window(window: Any) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in window)
    except (TypeError, ValueError):
        raise FowtInputError(f"window: {window!r} is not allowed; give (start_s, end_s)") from None
    if not (math.isfinite(a) and math.isfinite(b)) or b <= a:
        raise FowtInputError(f"window: {window!r} is not allowed; give finite start_s < end_s")
    return a, b


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.std(x) == 0 or np.std(y) == 0:
        return math.nan
    return float(np.corrcoef(x, y)[0, 1])


@dataclass
class _Original:
    time: np.ndarray
    values: np.ndarray
    center: float
    envelope: np.ndarray
    threshold: float
    threshold_source: str
    inside: np.ndarray
    context: np.ndarray
    persistence: float


def _own_level(env: np.ndarray, inside: np.ndarray, q: float) -> tuple[float, str]:
    """The ``q`` quantile of a trajectory's envelope outside the window (its own normal)."""
    outside = env[~inside]
    outside = outside[np.isfinite(outside)]
    if outside.size >= 10:
        return float(np.quantile(outside, q)), "own envelope outside the window"
    return float(np.nanquantile(env, q)), "own envelope, whole record (too little outside the window)"


def _prepare_original(original: xr.Dataset, window: tuple[float, float], rule: VerdictRule,
                      threshold: float | None) -> _Original:
    ds = _single(original, "original")
    t, x = _series(ds, rule.variable, "original")
    if t.size < 3:
        raise FowtInputError("original: needs at least 3 time samples")
    dt = float(np.median(np.diff(t)))
    center = float(np.nanmedian(x))
    env = moving_rms(x - center, max(0, round(rule.envelope_window_s / (2 * dt))))
    inside = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    if not inside.any():
        raise FowtInputError(f"window: {window[0]:g}..{window[1]:g} s does not overlap the original's time axis")
    context = (t >= window[0] - rule.context_s - 1e-9) & (t <= window[1] + rule.context_s + 1e-9)
    if threshold is not None:
        if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not math.isfinite(threshold) \
                or threshold < 0:
            raise FowtInputError(f"threshold: {threshold!r} is not allowed; give the envelope level (>= 0)")
        level, source = float(threshold), "given"
    else:
        level, source = _own_level(env, inside, rule.baseline_quantile)
    persistence = float(np.mean(env[inside] >= level))
    return _Original(t, x, center, env, level, source, inside, context, persistence)


def _similarity(orig: _Original, rerun: xr.Dataset, rule: VerdictRule, what: str) -> dict[str, Any]:
    ds = _single(rerun, what)
    t, x = _series(ds, rule.variable, what)
    if t.shape != orig.time.shape or not np.allclose(t, orig.time, rtol=0, atol=1e-6):
        x = np.interp(orig.time, t, x, left=np.nan, right=np.nan)
    dt = float(np.median(np.diff(orig.time)))
    env = moving_rms(np.nan_to_num(x - orig.center), max(0, round(rule.envelope_window_s / (2 * dt))))
    level = orig.threshold if orig.threshold_source == "given" else _own_level(env, orig.inside, rule.baseline_quantile)[0]
    persistence = float(np.mean(env[orig.inside] >= level))
    ratio = persistence / orig.persistence if orig.persistence > 0 else math.nan
    correlation = _pearson(orig.envelope[orig.context], env[orig.context])
    dev_o = orig.values[orig.inside] - orig.center
    dev_r = x[orig.inside] - orig.center
    rms_o = float(np.sqrt(np.nanmean(dev_o**2)))
    rms_ratio = float(np.sqrt(np.nanmean(dev_r**2)) / rms_o) if rms_o > 0 else math.nan
    keeps = bool(
        math.isfinite(correlation) and correlation >= rule.min_correlation
        and math.isfinite(ratio) and ratio >= rule.min_persistence_ratio
    )
    return {
        "envelope_correlation": correlation,
        "persistence_original": orig.persistence,
        "persistence": persistence,
        "persistence_ratio": ratio,
        "rms_ratio": rms_ratio,
        "signal_correlation": _pearson(orig.values[orig.inside], x[orig.inside]),
        "threshold_original": orig.threshold,
        "threshold": level,
        "keeps": keeps,
    }


def similarity(
    original: xr.Dataset,
    rerun: xr.Dataset,
    window: tuple[float, float],
    *,
    rule: VerdictRule = VerdictRule(),
    threshold: float | None = None,
) -> dict[str, Any]:
    """How well ``rerun`` reproduces the original's anomaly over ``window`` (module docstring).

    Keys: ``envelope_correlation``, ``persistence_original``, ``persistence``,
    ``persistence_ratio``, ``rms_ratio``, ``signal_correlation``, ``threshold``, ``keeps``.
    """
    w = _window(window)
    orig = _prepare_original(original, w, rule, threshold)
    return _similarity(orig, rerun, rule, "re-run")


def _as_list(runs: Any, what: str) -> list[xr.Dataset]:
    if runs is None:
        return []
    if isinstance(runs, xr.Dataset):
        return realizations(runs)
    out: list[xr.Dataset] = []
    for r in runs:
        if not isinstance(r, xr.Dataset):
            raise FowtInputError(f"{what}: give a list of xarray Datasets")
        out += realizations(r) if any(d in r.dims and r.sizes[d] > 1 for d in ("realization", "trial")) else [r]
    return out


def _family_numbers(sims: list[dict[str, Any]]) -> dict[str, float]:
    if not sims:
        return {"n": 0, "keep_fraction": math.nan, "mean_correlation": math.nan, "mean_persistence_ratio": math.nan}

    def mean(key: str) -> float:
        vals = np.array([s[key] for s in sims], dtype=float)
        vals = vals[np.isfinite(vals)]
        return float(vals.mean()) if vals.size else math.nan

    return {
        "n": len(sims),
        "keep_fraction": float(np.mean([s["keeps"] for s in sims])),
        "mean_correlation": mean("envelope_correlation"),
        "mean_persistence_ratio": mean("persistence_ratio"),
    }


def verdict(
    original: xr.Dataset,
    same_wind: Sequence[xr.Dataset] | xr.Dataset,
    same_waves: Sequence[xr.Dataset] | xr.Dataset,
    window: tuple[float, float],
    *,
    rule: VerdictRule = VerdictRule(),
    threshold: float | None = None,
) -> tuple[str, dict[str, Any]]:
    """``(label, numbers)``: is the anomaly in ``window`` wind-driven, wave-driven or mixed?

    ``original``: the trajectory (a ``trial`` dim of size one is accepted); ``same_wind`` /
    ``same_waves``: re-runs keeping the original's wind / waves (lists of single-trajectory
    Datasets, or Datasets with a ``realization`` dim). Rule in the module docstring.
    """
    w = _window(window)
    orig = _prepare_original(original, w, rule, threshold)
    wind_runs, wave_runs = _as_list(same_wind, "same_wind"), _as_list(same_waves, "same_waves")
    wind_sims = [_similarity(orig, r, rule, f"same_wind[{i}]") for i, r in enumerate(wind_runs)]
    wave_sims = [_similarity(orig, r, rule, f"same_waves[{i}]") for i, r in enumerate(wave_runs)]
    fw, fv = _family_numbers(wind_sims), _family_numbers(wave_sims)
    if orig.persistence == 0:
        label, reason = "mixed", "the original is not elevated in the window (persistence 0): nothing to explain"
    elif fw["n"] == 0 or fv["n"] == 0:
        label, reason = "mixed", "a family is empty: both same-wind and same-waves re-runs are needed"
    else:
        wind_keeps, wind_loses = fw["keep_fraction"] >= rule.keep_fraction, fw["keep_fraction"] <= rule.lose_fraction
        wave_keeps, wave_loses = fv["keep_fraction"] >= rule.keep_fraction, fv["keep_fraction"] <= rule.lose_fraction
        if wind_keeps and wave_loses:
            label, reason = "wind-driven", "same wind keeps the anomaly, same waves lose it"
        elif wave_keeps and wind_loses:
            label, reason = "wave-driven", "same waves keep the anomaly, same wind loses it"
        elif wind_keeps and wave_keeps:
            label, reason = "mixed", "both same-wind and same-waves re-runs keep the anomaly"
        elif wind_loses and wave_loses:
            label, reason = "mixed", "neither same-wind nor same-waves re-runs keep the anomaly"
        else:
            label, reason = "mixed", "weak evidence: a keep fraction lies between lose_fraction and keep_fraction"
    numbers: dict[str, Any] = {
        "label": label,
        "reason": reason,
        "window_start_s": w[0],
        "window_end_s": w[1],
        "variable": rule.variable,
        "threshold": orig.threshold,
        "threshold_source": orig.threshold_source,
        "original_persistence": orig.persistence,
        "n_same_wind": fw["n"],
        "n_same_waves": fv["n"],
        "same_wind_keep_fraction": fw["keep_fraction"],
        "same_waves_keep_fraction": fv["keep_fraction"],
        "same_wind_mean_correlation": fw["mean_correlation"],
        "same_waves_mean_correlation": fv["mean_correlation"],
        "same_wind_mean_persistence_ratio": fw["mean_persistence_ratio"],
        "same_waves_mean_persistence_ratio": fv["mean_persistence_ratio"],
        "same_wind_keeps": bool(fw["n"] and fw["keep_fraction"] >= rule.keep_fraction),
        "same_waves_lose": bool(fv["n"] and fv["keep_fraction"] <= rule.lose_fraction),
        "runs": {"same_wind": wind_sims, "same_waves": wave_sims},
        "rule": asdict(rule),
    }
    return label, numbers


def event_verdict(
    reruns: Mapping[str, xr.Dataset],
    window: tuple[float, float] | None = None,
    *,
    original: xr.Dataset | None = None,
    rule: VerdictRule = VerdictRule(),
    threshold: float | None = None,
) -> tuple[str, dict[str, Any]]:
    """:func:`verdict` of a :func:`run_reruns` result: same wind = new waves + still water, same
    waves = new wind + constant wind. ``original`` defaults to the reproduction (family
    ``original``); ``window`` to the families' ``window_start_s`` / ``window_end_s``. Adds
    ``families`` (per-family keep fraction, mean correlation, mean persistence ratio)."""
    if original is None:
        if "original" not in reruns:
            raise FowtInputError("event verdict: give the original trajectory or an 'original' family")
        original = reruns["original"]
    if window is None:
        any_ds = next(iter(reruns.values()))
        window = (any_ds.attrs["window_start_s"], any_ds.attrs["window_end_s"])
    same_wind = [r for f in SAME_WIND if f in reruns for r in realizations(reruns[f])]
    same_waves = [r for f in SAME_WAVES if f in reruns for r in realizations(reruns[f])]
    label, numbers = verdict(original, same_wind, same_waves, window, rule=rule, threshold=threshold)
    orig = _prepare_original(original, _window(window), rule, threshold)
    families = {}
    for f in (*SAME_WIND, *SAME_WAVES):
        if f in reruns:
            sims = [_similarity(orig, r, rule, f) for r in realizations(reruns[f])]
            families[f] = _family_numbers(sims)
    numbers["families"] = families
    return label, numbers


# ----------------------------------------------------------------------------------------------
# Tables
# ----------------------------------------------------------------------------------------------


def _records(verdicts: Any) -> list[dict[str, Any]]:
    if isinstance(verdicts, pd.DataFrame):
        return verdicts.to_dict("records")
    out = []
    for item in verdicts:
        if isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], Mapping):
            out.append({**item[1], "label": item[0]})
        elif isinstance(item, Mapping):
            out.append(dict(item))
        else:
            raise FowtInputError("verdicts: give (label, numbers) pairs, dicts or a DataFrame")
    return out


def verdict_table(verdicts: Any) -> pd.DataFrame:
    """One row per event: the scalar numbers of each verdict (lists and dicts left out)."""
    rows = []
    for rec in _records(verdicts):
        row = {}
        for key, value in rec.items():
            if isinstance(value, (Mapping, list, tuple)):
                if key == "families":
                    for fam, nums in value.items():
                        row[f"{fam}_keep_fraction"] = nums.get("keep_fraction")
                continue
            row[key] = value
        rows.append(row)
    return pd.DataFrame(rows)


def summary_table(verdicts: Any) -> pd.DataFrame:
    """How often the paper's conclusion holds: one row for all events and one per category.

    Columns: ``category``, ``n_events``, ``wind_driven``, ``wave_driven``, ``mixed``,
    ``same_wind_keeps`` (same-wind keep fraction ≥ keep_fraction), ``same_waves_lose`` (same-waves
    keep fraction ≤ lose_fraction), ``paper_conclusion_holds`` (both: same wind keeps the anomaly
    and same waves lose it), ``paper_conclusion_fraction``, ``mean_same_wind_keep_fraction``,
    ``mean_same_waves_keep_fraction``.
    """
    records = _records(verdicts)
    groups: dict[str, list[dict[str, Any]]] = {"all": records}
    for rec in records:
        if "category" in rec and rec["category"] is not None:
            groups.setdefault(str(rec["category"]), []).append(rec)
    rows = []
    for name, recs in groups.items():
        n = len(recs)
        labels = [r.get("label") for r in recs]
        keeps = [bool(r.get("same_wind_keeps", False)) for r in recs]
        loses = [bool(r.get("same_waves_lose", False)) for r in recs]
        holds = sum(k and lo for k, lo in zip(keeps, loses))

        def mean(key: str, recs: list[dict[str, Any]] = recs) -> float:
            vals = np.array([r.get(key, math.nan) for r in recs], dtype=float)
            vals = vals[np.isfinite(vals)]
            return float(vals.mean()) if vals.size else math.nan

        rows.append({
            "category": name,
            "n_events": n,
            "wind_driven": labels.count("wind-driven"),
            "wave_driven": labels.count("wave-driven"),
            "mixed": labels.count("mixed"),
            "same_wind_keeps": int(sum(keeps)),
            "same_waves_lose": int(sum(loses)),
            "paper_conclusion_holds": int(holds),
            "paper_conclusion_fraction": holds / n if n else math.nan,
            "mean_same_wind_keep_fraction": mean("same_wind_keep_fraction"),
            "mean_same_waves_keep_fraction": mean("same_waves_keep_fraction"),
        })
    return pd.DataFrame(rows)


__all__ = [
    "FAMILIES",
    "LABELS",
    "SAME_WAVES",
    "SAME_WIND",
    "RerunPlan",
    "RerunSpec",
    "SimulationSetup",
    "VerdictRule",
    "event_verdict",
    "plan_reruns",
    "realizations",
    "rerun_seed",
    "run_reruns",
    "similarity",
    "summary_table",
    "verdict",
    "verdict_table",
]
