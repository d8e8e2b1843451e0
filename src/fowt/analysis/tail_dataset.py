"""The tails as one Dataset (``tails.zarr``), and any stored conditional sample rebuilt from it.

Per score (its variables and dimensions prefixed by its name in the store, :func:`tails_dataset`;
:func:`score_view` gives them back plain): ``step`` (the table's levels), ``grid`` (the CCDF
curve), ``run`` (independent runs), ``scale_step`` (the steps of a level's chains), ``sample``
(every conditional sample of every level: the samples above each threshold, which seeded the next
level, and those above the last), ``move`` (a sample's accepted moves), ``tail`` (the levels of
the wind-or-waves question); shared by all: ``run`` and ``time`` (the typical extreme). The moves
of shorter lineages are padded with −1.

A sample is stored as its lineage (:class:`fowt.analysis.subset.Lineage`): ``sample_run``,
``sample_origin`` and ``sample_moves`` (level, chain, step; −1 padding), with the runs' step scales
``step_scale`` and the ``seed`` attribute. :func:`stored_inputs` replays it bit for bit, so a sample
re-simulated from the store gives exactly the score stored in ``sample_value``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from fowt.analysis.scores import Score
from fowt.analysis.subset import Lineage, replay
from fowt.analysis.tails import TailResult
from fowt.errors import FowtInputError

#: Columns of the per-level table stored along ``step``, with their units ("score": the score's).
TABLE_COLUMNS: dict[str, tuple[str, str]] = {
    "level": ("score", "level of the score (the mean of the runs' thresholds)"),
    "probability": ("1", "probability that a trial's score is beyond the level (runs combined)"),
    "cov": ("1", "coefficient of variation of the probability, Au & Beck (runs combined)"),
    "cov_spread": ("1", "coefficient of variation of the probability from the runs' spread"),
    "lower": ("1", "lower end of the 95 % interval of the probability"),
    "upper": ("1", "upper end of the 95 % interval of the probability"),
    "level_lower": ("score", "lower end of the 95 % interval of the level"),
    "level_upper": ("score", "upper end of the 95 % interval of the level"),
    "nominal": ("1", "probability of the level by construction (p0 to the power of the level, mean of runs)"),
    "acceptance": ("1", "mean acceptance rate of the chains that made the level"),
    "correlation": ("1", "mean pCN correlation rho of the level's last step"),
    "gamma": ("1", "Au & Beck's chain-correlation factor gamma (mean of runs)"),
    "distinct": ("1", "fraction of distinct samples at the level (mean of runs)"),
    "evaluations": ("1", "model runs of all runs up to this level"),
    "reliable": ("1", "true unless a diagnostic failed (see note)"),
}
CURVE_COLUMNS: dict[str, tuple[str, str]] = {
    "level": ("score", "level of the score"),
    "probability": ("1", "probability beyond the level (runs combined)"),
    "cov": ("1", "coefficient of variation, Au & Beck (runs combined)"),
    "cov_spread": ("1", "coefficient of variation from the runs' spread"),
    "lower": ("1", "lower end of the 95 % interval"),
    "upper": ("1", "upper end of the 95 % interval"),
}
ATTRIBUTION_COLUMNS: tuple[str, ...] = (
    "probability", "level", "samples", "realizations", "p_given_wind", "p_given_wind_lower", "p_given_wind_upper",
    "lift_wind", "p_given_waves", "p_given_waves_lower", "p_given_waves_upper", "lift_waves")


def _units(unit: str, score: Score) -> str:
    return score.units if unit == "score" else unit


def _samples(result: TailResult) -> dict[str, np.ndarray]:
    """Every conditional sample of every run: run, step, origin, moves, g."""
    rows = []
    for run in result.runs:
        for step, (lineages, scores) in enumerate(run.seeds_by_level):
            rows += [(run.run, step, lin, float(g)) for lin, g in zip(lineages, scores)]
        last = len(run.levels) - 1
        rows += [(run.run, last, lin, float(g)) for lin, g in zip(run.tail_lineages, run.tail_scores)]
    longest = max((len(row[2].moves) for row in rows), default=0)
    moves = np.full((len(rows), max(longest, 1), 3), -1, dtype=np.int32)
    for i, (_, _, lineage, _) in enumerate(rows):
        if lineage.moves:
            moves[i, : len(lineage.moves)] = lineage.moves
    return {
        "sample_run": np.array([row[0] for row in rows], dtype=np.int32),
        "sample_step": np.array([row[1] for row in rows], dtype=np.int32),
        "sample_origin": np.array([row[2].origin for row in rows], dtype=np.int32),
        "sample_moves": moves,
        "sample_value": result.score.level(np.array([row[3] for row in rows])),
    }


def score_dataset(result: TailResult, attribution: pd.DataFrame | None, typical: xr.Dataset | None) -> xr.Dataset:
    """One score's Dataset (no ``score`` dimension yet; :func:`tails_dataset` stacks them)."""
    score = result.score
    data: dict[str, tuple] = {}
    for column, (unit, long_name) in TABLE_COLUMNS.items():
        values = result.table[column].to_numpy()
        data[column] = ("step", values.astype(np.int8) if column == "reliable" else values,
                        {"units": _units(unit, score), "long_name": long_name})
    data["note"] = ("step", result.table["note"].to_numpy().astype(str), {"long_name": "why a level is not reliable"})
    for column, (unit, long_name) in CURVE_COLUMNS.items():
        data[f"curve_{column}"] = ("grid", result.curve[column].to_numpy(),
                                   {"units": _units(unit, score), "long_name": f"CCDF curve: {long_name}"})
    data["curve_run_probability"] = (("run", "grid"), np.stack([result.curve[f"run_{r.run}"].to_numpy() for r in result.runs]),
                                     {"units": "1", "long_name": "CCDF curve of each run"})
    n_steps = max(len(level.step_scales) for run in result.runs for level in run.levels)
    n_levels = max(len(run.levels) for run in result.runs)
    scales = np.full((len(result.runs), n_levels, max(n_steps, 1)), np.nan)
    thresholds = np.full((len(result.runs), n_levels), np.nan)
    for r, run in enumerate(result.runs):
        for j, level in enumerate(run.levels):
            scales[r, j, : len(level.step_scales)] = level.step_scales
            thresholds[r, j] = score.level(level.threshold)
    data["step_scale"] = (("run", "run_level", "scale_step"), scales,
                          {"units": "1", "long_name": "pCN step scale lambda = sqrt(1 - rho^2) of each chain step"})
    data["run_threshold"] = (("run", "run_level"), thresholds,
                             {"units": score.units, "long_name": "each run's level thresholds"})
    data["run_evaluations"] = ("run", np.array([run.evaluations for run in result.runs]),
                               {"units": "1", "long_name": "model runs of each run"})
    samples = _samples(result)
    for name, values in samples.items():
        dims = ("sample", "move", "lineage_part") if values.ndim == 3 else ("sample",)
        data[name] = (dims, values, {"units": score.units if name == "sample_value" else "1",
                                     "long_name": _SAMPLE_NAMES[name]})
    if attribution is not None and len(attribution):
        for column in ATTRIBUTION_COLUMNS:
            unit = score.units if column == "level" else "1"
            data[f"tail_{column}"] = ("tail", attribution[column].to_numpy(dtype=np.float64),
                                      {"units": unit, "long_name": f"wind-or-waves in the tail: {column.replace('_', ' ')}"})
        data["tail_verdict"] = ("tail", attribution["verdict"].to_numpy().astype(str),
                                {"long_name": "is the extreme made by the wind, the waves, or both together"})
    coords = {"run": ("run", np.array([run.run for run in result.runs]), {"units": "1", "long_name": "run"})}
    if typical is not None:
        for name in typical.data_vars:
            if typical[name].dims == ("trial", "time"):
                data[f"typical_{name}"] = ("time", typical[name].values[0],
                                           {**typical[name].attrs, "long_name": f"typical extreme: "
                                            f"{typical[name].attrs.get('long_name', name)}"})
        coords["time"] = ("time", typical["time"].values, dict(typical["time"].attrs))
    diverged = result.diverged()
    for key, long_name in (("probability", "probability that a trial diverges (leaves the model's envelope)"),
                           ("lower", "lower end of its 95 % interval"), ("upper", "upper end of its 95 % interval")):
        data[f"diverged_{key}"] = ((), diverged[key], {"units": "1", "long_name": long_name})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        score=score.name, score_units=score.units, score_description=score.describe(),
        evaluations=result.evaluations, diverged_runs=diverged["runs_with"],
        typical_score=float(typical.attrs["typical_score"]) if typical is not None else np.nan,
    )
    return ds


_SAMPLE_NAMES = {
    "sample_run": "run of the conditional sample",
    "sample_step": "level whose threshold the sample exceeds",
    "sample_origin": "index of the sample's level-0 origin",
    "sample_moves": "accepted moves (level, chain, step) of the sample's lineage, -1 padding",
    "sample_value": "the sample's score",
}


#: Dimensions shared by every score of a store (the others are the score's own, prefixed).
SHARED_DIMS: tuple[str, ...] = ("run", "time", "lineage_part")
SCORE_ATTRS: tuple[str, ...] = ("score", "score_units", "score_description", "evaluations", "typical_score",
                                "diverged_runs")


def _prefixed(name: str, score: str) -> str:
    return name if name in SHARED_DIMS else f"{score}_{name}"


def tails_dataset(per_score: Sequence[xr.Dataset], settings: dict, simulation: dict) -> xr.Dataset:
    """The scores' Datasets in one, each variable and own dimension prefixed by its score
    (``max_surge_probability(max_surge_step)``, as the extremes store names ``surge_max``), so that
    every variable keeps its own unit; the settings and the simulation in ``attrs``."""
    parts = []
    for ds in per_score:
        score = ds.attrs["score"]
        renamed = ds.rename({name: _prefixed(name, score) for name in [*ds.data_vars, *ds.dims] if name not in SHARED_DIMS})
        renamed.attrs = {}
        for key in SCORE_ATTRS:
            if key in ds.attrs:
                renamed.attrs[f"{score}_{key}"] = ds.attrs[key]
        parts.append(renamed)
    merged = xr.merge(parts, combine_attrs="no_conflicts", compat="equals", join="exact")
    merged.attrs.update(scores=json.dumps([ds.attrs["score"] for ds in per_score]),
                        settings=json.dumps(settings, sort_keys=True),
                        simulation_spec=json.dumps(simulation, sort_keys=True), seed=int(settings["seed"]))
    return merged


def scores_of(tails: xr.Dataset) -> list[str]:
    """The scores a tails store holds, in order."""
    return list(json.loads(tails.attrs["scores"]))


def score_view(tails: xr.Dataset, score: str) -> xr.Dataset:
    """One score's part of a tails store with its plain names (``probability(step)``, …), as :func:`score_dataset` made it."""
    if score not in scores_of(tails):
        raise FowtInputError(f"score: {score!r} is not in this tails store; it holds {', '.join(scores_of(tails))}")
    prefix = f"{score}_"
    names = [name for name in tails.data_vars if name.startswith(prefix)]
    view = tails[names]
    view = view.rename({name: name[len(prefix):] for name in [*view.data_vars, *view.dims] if name.startswith(prefix)})
    view.attrs = {key: tails.attrs[f"{prefix}{key}"] for key in SCORE_ATTRS if f"{prefix}{key}" in tails.attrs}
    view.attrs.update(settings=tails.attrs["settings"], seed=tails.attrs["seed"])
    return view


def stored_inputs(tails: xr.Dataset, score: str, sample: int) -> np.ndarray:
    """The inputs u of conditional sample ``sample`` of ``score``, replayed bit for bit from the store."""
    one = score_view(tails, score)
    if not 0 <= sample < one.sizes["sample"]:
        raise FowtInputError(f"sample: {sample} is not allowed; {score} has samples 0 .. {one.sizes['sample'] - 1}")
    run = int(one["sample_run"].values[sample])
    moves = [tuple(int(v) for v in m) for m in one["sample_moves"].values[sample] if m[0] >= 0]
    lineage = Lineage(int(one["sample_origin"].values[sample]), tuple(moves))
    run_index = int(np.flatnonzero(one["run"].values == run)[0])
    scales = one["step_scale"].values[run_index]
    dimension = int(json.loads(tails.attrs["settings"])["dimension"])
    return replay(lineage, int(tails.attrs["seed"]), run, [list(level) for level in scales], dimension)


__all__ = ["score_dataset", "score_view", "scores_of", "stored_inputs", "tails_dataset"]
