"""The wind-or-waves question asked in the tail, and the typical extreme.

For the conditional samples u = (z, w) of a level of probability ≈ p (the samples of the runs above
their threshold b, e.g. p ≈ 1e-4 and ≈ 1e-6), each is re-run R times with its wind kept and new
waves, u' = (z, w'), and R times with its waves kept and new wind, u' = (z', w), the new inputs
fresh standard normals. Then

    P(exceed | this wind)  = mean over samples and re-runs of I(g(z, w') > b),
    P(exceed | these waves) = mean of I(g(z', w) > b),

each with a 95 % interval from a two-stage bootstrap (samples, then re-runs within each). The
verdict: ``wind`` when P(· | wind) is above ½ and its interval above that of the waves; ``waves``
likewise; ``both together`` when both intervals lie below ½ (neither input alone reproduces the
extreme); ``undetermined`` otherwise. ``lift_*`` divides by p: how much one input alone raises the
chance over an unconditioned trial.

The typical extreme is the mean of the last level's conditional inputs, mapped back to one wind
record and one sea and simulated: the direction in u along which the extremes lie.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from fowt.analysis.subset import replay
from fowt.analysis.tails import TailModel, TailResult
from fowt.errors import FowtInputError

VERDICTS: tuple[str, ...] = ("wind", "waves", "both together", "undetermined")
#: Bootstrap resamples of the intervals.
N_BOOTSTRAP = 2000
#: The re-run families: which part of u each keeps.
KEPT: tuple[str, ...] = ("wind", "waves")


def _level_for(result: TailResult, probability: float) -> int:
    """The level whose probability (p0^(j+1), the last one's as estimated) is nearest ``probability`` in log."""
    n_levels = min(len(run.levels) for run in result.runs)
    last = float(np.mean([run.levels[n_levels - 1].probability for run in result.runs]))
    nominal = np.array([result.settings.p0 ** (j + 1) for j in range(n_levels - 1)] + [max(last, np.finfo(float).tiny)])
    return int(np.argmin(np.abs(np.log(nominal) - math.log(probability))))


def conditional_samples(result: TailResult, level: int, limit: int,
                        dimension: int) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Up to ``limit`` distinct samples above ``level``'s threshold, taken from the runs in turn:
    their inputs (rebuilt from their lineages), their own run's threshold of g, and their run."""
    queues = []
    for run in result.runs:
        last = level == len(run.levels) - 1
        if last:
            lineages, inputs = run.tail_lineages, list(run.tail_inputs)
        else:
            lineages, _ = run.seeds_by_level[level]
            inputs = [None] * len(lineages)
        seen, queue = set(), []
        for lineage, u in zip(lineages, inputs):
            if lineage not in seen:
                seen.add(lineage)
                queue.append((run, lineage, u))
        queues.append(queue)
    picked = []
    while len(picked) < limit and any(queues):
        for queue in queues:
            if queue and len(picked) < limit:
                picked.append(queue.pop(0))
    if not picked:
        raise FowtInputError(f"tail level {level}: no conditional sample to re-run")
    inputs, thresholds, runs = [], [], []
    for run, lineage, u in picked:
        if u is None:
            u = replay(lineage, run.settings.seed, run.run, run.step_scales, dimension)
        inputs.append(u)
        thresholds.append(run.levels[level].threshold)
        runs.append(run.run)
    return np.stack(inputs), np.array(thresholds), runs


def _fresh(seed: int, key: tuple[int, ...], size: int) -> np.ndarray:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=key)).standard_normal(size)


def _bootstrap(exceed: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """95 % interval of the mean of ``exceed`` (samples, re-runs): resample samples, then re-runs."""
    n_samples, n_reruns = exceed.shape
    rows = rng.integers(0, n_samples, (N_BOOTSTRAP, n_samples))
    cols = rng.integers(0, n_reruns, (N_BOOTSTRAP, n_samples, n_reruns))
    means = exceed[rows[:, :, None], cols].mean(axis=(1, 2))
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def verdict(p_wind: tuple[float, float], p_waves: tuple[float, float]) -> str:
    """The verdict of the module docstring from the two intervals (low, high)."""
    if p_wind[0] > 0.5 and p_wind[0] > p_waves[1]:
        return "wind"
    if p_waves[0] > 0.5 and p_waves[0] > p_wind[1]:
        return "waves"
    if p_wind[1] < 0.5 and p_waves[1] < 0.5:
        return "both together"
    return "undetermined"


def attribute_tail(
    model: TailModel,
    result: TailResult,
    probabilities: Sequence[float] = (1e-4, 1e-6),
    *,
    samples: int = 16,
    realizations: int = 16,
    seed: int = 0,
) -> pd.DataFrame:
    """One row per tail level (the level nearest each of ``probabilities``): P(exceed | this wind) and
    P(exceed | these waves) with intervals, their lifts and the verdict (module docstring)."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise FowtInputError(f"samples: {samples!r} is not allowed; use an integer >= 1")
    if isinstance(realizations, bool) or not isinstance(realizations, int) or realizations < 2:
        raise FowtInputError(f"realizations: {realizations!r} is not allowed; use an integer >= 2")
    space = model.space
    g = model.score_function(result.score)
    rows, done = [], set()
    for wanted in probabilities:
        level = _level_for(result, wanted)
        if level in done:
            continue
        done.add(level)
        inputs, thresholds, runs = conditional_samples(result, level, samples, space.dimension)
        batch, kept_rows = [], []
        for k, u in enumerate(inputs):
            for family, kept in enumerate(KEPT):
                for r in range(realizations):
                    fresh = _fresh(seed, (level, k, family, r), space.n_waves if kept == "wind" else space.n_wind)
                    batch.append(np.concatenate([u[: space.n_wind], fresh]) if kept == "wind"
                                 else np.concatenate([fresh, u[space.n_wind:]]))
                    kept_rows.append((k, family, r))
        values = g(np.stack(batch))
        exceed = np.zeros((len(KEPT), inputs.shape[0], realizations))
        for (k, family, r), value in zip(kept_rows, values):
            exceed[family, k, r] = value > thresholds[k]
        rng = np.random.default_rng(seed + level)
        intervals = [_bootstrap(exceed[f], rng) for f in range(len(KEPT))]
        p_level = float(np.mean([run.levels[level].probability for run in result.runs]))
        row = {"score": result.score.name, "step": level, "probability": p_level,
               "level": float(result.score.level(np.mean(thresholds))), "units": result.score.units,
               "samples": int(inputs.shape[0]), "realizations": realizations, "runs": len(set(runs))}
        for f, kept in enumerate(KEPT):
            mean = float(exceed[f].mean())
            row[f"p_given_{kept}"] = mean
            row[f"p_given_{kept}_lower"], row[f"p_given_{kept}_upper"] = intervals[f]
            row[f"lift_{kept}"] = mean / p_level
        row["verdict"] = verdict(intervals[0], intervals[1])
        rows.append(row)
    return pd.DataFrame(rows)


def typical_extreme(model: TailModel, result: TailResult) -> xr.Dataset:
    """The trajectory of the mean of the last level's conditional inputs (module docstring), with its
    score and the level in ``attrs``."""
    inputs = np.concatenate([run.tail_inputs for run in result.runs if run.tail_inputs.size])
    if inputs.size == 0:
        raise FowtInputError("typical extreme: the last level has no conditional sample")
    mean = inputs.mean(axis=0, keepdims=True)
    ds = model.simulate(mean)
    value = float(result.score.values(ds)[0])
    level = float(result.table["level"].iloc[-1])
    ds.attrs.update(typical_score=value, typical_level=level, typical_samples=int(inputs.shape[0]),
                    typical_input_norm=float(np.linalg.norm(mean)))
    return ds


__all__ = ["KEPT", "VERDICTS", "attribute_tail", "conditional_samples", "typical_extreme", "verdict"]
