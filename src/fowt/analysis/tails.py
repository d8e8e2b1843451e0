"""Tail probabilities of a per-trial score on the model, by subset simulation, with intervals.

A trial is a function of its standard-normal inputs u (:mod:`fowt.inputs.standard`), so the
probability that a score (:mod:`fowt.analysis.scores`) exceeds a level is a rare-event integral
over u, which :mod:`fowt.analysis.subset` estimates down to 1e-6 with a few ten thousand trials.
``runs`` independent runs (advanced in lockstep: every step of all their chains is one kernel
batch) are combined on common levels:

    P̂(y) = (1/R) Σ_r P̂_r(y),
    δ_stated(y) = √(Σ_r δ_r(y)²) / R            (Au & Beck per run, levels independent)
    δ_spread(y) = std_r P̂_r(y) / (√R P̂(y))      (the runs' own spread)

and the 95 % interval is log-normal with the larger of the two, P̂ exp(∓1.96 √(log(1 + δ²))), so an
interval is never narrower than what the runs show. The table's rows are the levels of the runs
(level j: the mean over runs of their thresholds b_{j+1}, the last one at the target probability);
each row carries the level's diagnostics and says when it is not reliable.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fowt.analysis.scores import Score
from fowt.analysis.subset import ACCEPTANCE_BAND, SubsetRun, SubsetSettings, run_many
from fowt.errors import FowtInputError
from fowt.inputs.environment import Environment
from fowt.inputs.standard import InputSpace
from fowt.model.physics import Physics
from fowt.model.rotor import RotorTable
from fowt.model.run import RunSettings

#: z of the two-sided 95 % intervals.
Z_95 = 1.959963984540054
#: Levels of the CCDF curve of the figure and the dashboard.
CURVE_POINTS = 200
#: Trials the model integrates at once (bounds a batch's memory: ≈ 1.2 MB per trial of 2000 s).
MODEL_BATCH = 1024


@dataclass(frozen=True)
class TailModel:
    """What a trial of the tails needs: physics, environment, time grid, rotor table, threads."""

    physics: Physics
    environment: Environment
    run: RunSettings
    rotor_table: RotorTable
    threads: int | None = None

    @property
    def space(self) -> InputSpace:
        from fowt.simulate import input_space

        return input_space(self.physics, self.run)

    def simulate(self, inputs: np.ndarray):
        """Trajectories of the inputs (n, dimension); a diverged trial's values are NaN."""
        from fowt.simulate import simulate_inputs

        return simulate_inputs(inputs, physics=self.physics, environment=self.environment, run=self.run,
                               rotor_table=self.rotor_table, threads=self.threads, diverged="exclude")

    def score_function(self, score: Score, counter: Callable[[int], None] | None = None) -> Callable[[np.ndarray], np.ndarray]:
        """g(u) of ``score`` (:meth:`Score.exceedance`) for a batch of inputs, in batches of :data:`MODEL_BATCH`."""

        def g(inputs: np.ndarray) -> np.ndarray:
            out = np.empty(inputs.shape[0])
            for start in range(0, inputs.shape[0], MODEL_BATCH):
                part = inputs[start: start + MODEL_BATCH]
                out[start: start + part.shape[0]] = score.exceedance(score.values(self.simulate(part)))
                if counter is not None:
                    counter(part.shape[0])
            return out

        return g


@dataclass
class TailResult:
    """The runs of one score, the combined table (one row per level) and CCDF curve."""

    score: Score
    settings: SubsetSettings
    runs: list[SubsetRun]
    table: pd.DataFrame
    curve: pd.DataFrame

    @property
    def evaluations(self) -> int:
        return sum(run.evaluations for run in self.runs)

    def diverged(self) -> dict[str, float]:
        """P(a trial leaves the model's envelope) from the runs' last levels (:func:`diverged_probability`)."""
        return diverged_probability(self.runs)


def diverged_probability(runs: Sequence[SubsetRun]) -> dict[str, float]:
    """The probability that a trial diverges (g = +∞), runs combined: per run p0^m · F_m(∞), the share of
    its last level's samples that diverged, averaged, with the runs' spread as CoV and a log-normal
    95 % interval. Runs whose last level holds no divergence count as 0 (the estimator stays unbiased);
    ``runs_with`` counts those that found one."""
    per_run = np.array([run.settings.p0 ** (len(run.levels) - 1) * float(np.mean(np.isinf(run.levels[-1].scores)))
                        for run in runs])
    mean = float(per_run.mean())
    if mean == 0.0:
        return {"probability": 0.0, "lower": math.nan, "upper": math.nan, "cov": math.nan, "runs_with": 0}
    cov = float(per_run.std(ddof=1) / (math.sqrt(len(runs)) * mean)) if len(runs) > 1 else math.nan
    lower, upper = lognormal_interval(np.array([mean]), np.array([cov]))
    return {"probability": mean, "lower": float(lower[0]), "upper": float(upper[0]), "cov": cov,
            "runs_with": int(np.count_nonzero(per_run))}


def lognormal_interval(probability: np.ndarray, cov: np.ndarray, z: float = Z_95) -> tuple[np.ndarray, np.ndarray]:
    """P exp(∓z σ), σ² = log(1 + δ²): the interval of a positive estimate with coefficient of variation δ."""
    sigma = np.sqrt(np.log1p(np.square(cov)))
    return probability * np.exp(-z * sigma), probability * np.exp(z * sigma)


def combine(runs: Sequence[SubsetRun], levels_g: np.ndarray) -> dict[str, np.ndarray]:
    """The runs' CCDFs at the levels ``levels_g`` (of g) combined as in the module docstring."""
    each = [run.ccdf(levels_g) for run in runs]
    p = np.stack([e[0] for e in each])
    delta = np.stack([e[1] for e in each])
    mean = p.mean(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        stated = np.sqrt(np.nansum(np.square(delta * p), axis=0)) / (len(runs) * mean)
        spread = p.std(axis=0, ddof=1) / (math.sqrt(len(runs)) * mean) if len(runs) > 1 else np.full(mean.shape, np.nan)
    used = np.fmax(stated, spread)
    lower, upper = lognormal_interval(mean, used)
    return {"probability": mean, "cov": stated, "cov_spread": spread, "lower": lower, "upper": upper,
            "run_probability": p}


def _level_rows(result_runs: Sequence[SubsetRun], score: Score) -> pd.DataFrame:
    """One row per level of the runs (module docstring)."""
    n_levels = min(len(run.levels) for run in result_runs)
    thresholds = np.array([[run.levels[j].threshold for j in range(n_levels)] for run in result_runs])
    levels_g = thresholds.mean(axis=0)
    combined = combine(result_runs, levels_g)
    rows = []
    for j in range(n_levels):
        per_run = [run.levels[j] for run in result_runs]
        previous = [run.levels[j - 1].threshold if j else -math.inf for run in result_runs]
        notes = sorted({note for level, before in zip(per_run, previous) for note in level.notes(before)})
        acceptance = float(np.mean([level.acceptance for level in per_run])) if j else math.nan
        if j and not ACCEPTANCE_BAND[0] - 0.1 <= acceptance <= ACCEPTANCE_BAND[1] + 0.1:
            notes.append(f"mean acceptance {acceptance:.2f} outside {ACCEPTANCE_BAND[0]:g}-{ACCEPTANCE_BAND[1]:g}")
        diverged = sum(not math.isfinite(level.threshold) for level in per_run)
        if diverged:
            notes.append(f"in {diverged} of {len(per_run)} runs every sample above the level diverged (left the "
                         "model's envelope): the level is a divergence, see the diverged probability")
        elif not np.isfinite(combined["cov"][j]):
            notes.append("no sample above the level in some run")
        spread = thresholds[:, j].std(ddof=1) / math.sqrt(len(result_runs)) if len(result_runs) > 1 else math.nan
        rows.append({
            "score": score.name,
            "step": j,
            "level": float(score.level(levels_g[j])),
            "units": score.units,
            "probability": float(combined["probability"][j]),
            "cov": float(combined["cov"][j]),
            "lower": float(combined["lower"][j]),
            "upper": float(combined["upper"][j]),
            "cov_spread": float(combined["cov_spread"][j]),
            "level_lower": float(min(bounds := (score.level(levels_g[j] - Z_95 * spread),
                                                score.level(levels_g[j] + Z_95 * spread)))),
            "level_upper": float(max(bounds)),
            "nominal": float(np.mean([level.probability for level in per_run])),
            "acceptance": acceptance,
            "correlation": float(np.mean([level.correlation for level in per_run])) if j else math.nan,
            "gamma": float(np.mean([level.gamma for level in per_run])),
            "distinct": float(np.mean([level.distinct for level in per_run])),
            "evaluations": int(sum(level.evaluations for level in per_run)),
            "runs": len(result_runs),
            "reliable": not notes,
            "note": "; ".join(notes),
        })
    return pd.DataFrame(rows)


def _curve(result_runs: Sequence[SubsetRun], score: Score, points: int = CURVE_POINTS) -> pd.DataFrame:
    """The combined CCDF on ``points`` levels from the level-0 median to the deepest finite threshold of any
    run: beyond a run's own last threshold, its last level's samples estimate its share (0 where none
    lie beyond), so the curve reaches as deep as the runs together do."""
    low = float(np.median(np.concatenate([run.levels[0].scores.ravel() for run in result_runs])))
    high = max(max(level.threshold for level in run.levels if math.isfinite(level.threshold)) for run in result_runs)
    levels_g = np.linspace(low, high, points) if high > low else np.array([low])
    combined = combine(result_runs, levels_g)
    frame = pd.DataFrame({"score": score.name, "level": score.level(levels_g),
                          **{k: v for k, v in combined.items() if k != "run_probability"}})
    for index, run in enumerate(result_runs):
        frame[f"run_{run.run}"] = combined["run_probability"][index]
    return frame


def check_reached(result_runs: Sequence[SubsetRun], settings: SubsetSettings, score: Score) -> None:
    """A one-line error when a run ended before its target (a stop level above any sample, or too few levels)."""
    for run in result_runs:
        if run.stopped in ("target", "stop_level", "diverged"):
            continue
        reached = score.level(run.levels[-1].threshold)
        probability = run.levels[-1].probability
        if run.stopped == "stalled":
            raise FowtInputError(
                f"score {score.name}: run {run.run} stalled at level {reached:g} {score.units} (P ≈ {probability:.2g}): "
                "its samples tie at the top (a saturated or diverging channel); choose another score or a larger n_per_level"
            )
        what = (f"stop level {score.level(settings.stop_level):g} {score.units}" if settings.stop_level is not None
                else f"target probability {settings.target_probability:g}")
        raise FowtInputError(
            f"max_levels: {settings.max_levels} levels reached {reached:g} {score.units} (P ≈ {probability:.2g}) "
            f"but not the {what}; raise max_levels, or ask for a level the model reaches"
        )


def tail_probabilities(
    model: TailModel,
    score: Score,
    settings: SubsetSettings,
    runs: int = 4,
    *,
    budget: int | None = None,
    progress: bool = True,
) -> TailResult:
    """``runs`` independent subset simulations of ``score`` on ``model``, combined (module docstring).

    ``budget`` (trials, all runs together) refuses a study that would need more before it starts.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise FowtInputError(f"runs: {runs!r} is not allowed; use an integer >= 1")
    needed = runs * settings.runs_needed()
    if budget is not None and needed > budget:
        raise FowtInputError(
            f"budget: {budget} trials are too few to reach P = {settings.target_probability:g} with {runs} runs of "
            f"n_per_level {settings.n_per_level} and p0 {settings.p0:g}; they need {needed}"
        )
    from tqdm.auto import tqdm

    with tqdm(total=needed, unit="trial", desc=f"tails {score.name}", disable=not progress) as bar:
        g = model.score_function(score)
        found = run_many(settings, model.space.dimension, g, range(runs), progress=bar.update)
    check_reached(found, settings, score)
    return TailResult(score, settings, found, _level_rows(found, score), _curve(found, score))


def brute_force_ccdf(values: np.ndarray, score: Score, levels: np.ndarray) -> pd.DataFrame:
    """The empirical P(score beyond level) of brute-force per-trial scores, with Clopper–Pearson 95 % intervals."""
    from scipy import stats

    g = score.exceedance(np.asarray(values, dtype=np.float64))
    n = g.size
    levels_g = score.sign * np.asarray(levels, dtype=np.float64)
    count = (g[None, :] > levels_g[:, None]).sum(axis=1)
    lower = np.where(count > 0, stats.beta.ppf(0.025, count, n - count + 1), 0.0)
    upper = np.where(count < n, stats.beta.ppf(0.975, count + 1, n - count), 1.0)
    return pd.DataFrame({"level": levels, "count": count, "n": n, "probability": count / n,
                         "lower": lower, "upper": upper})


__all__ = [
    "TailModel",
    "TailResult",
    "brute_force_ccdf",
    "combine",
    "diverged_probability",
    "lognormal_interval",
    "tail_probabilities",
]
