"""Subset simulation with preconditioned Crank–Nicolson moves in a standard-normal space.

The rare event {g(u) > x}, u ~ N(0, I) of any dimension, is reached through nested events
{g > b_1} ⊃ {g > b_2} ⊃ … (Au & Beck 2001). Level 0 draws ``n_per_level`` = N samples from the
prior; each level's threshold b_{j+1} is the value that N·p0 of its samples exceed (midway between
the N·p0-th and the next largest score), so P(g > b_{j+1}) ≈ p0^(j+1). The N·p0 samples above it
seed as many Markov chains of N / (N·p0) states each, which fill level j+1 with samples of the
prior conditioned on {g > b_{j+1}}. A move is preconditioned Crank–Nicolson (Cotter et al. 2013),

    u' = ρ u + √(1 − ρ²) ξ,    ξ ~ N(0, I),

accepted iff g(u') > b_{j+1}: it keeps the prior, so no density ratio enters. ρ is adapted within
each level after every step of the chains toward an acceptance rate of 0.4 (Papaioannou et al.
2015: λ = √(1 − ρ²) ← λ exp((â − 0.4)/√i) after the i-th step), starting from the last level's.

Estimates. The CCDF between b_j and b_{j+1} is P(g > y) = p0^j · F_j(y), F_j the fraction of level
j's samples above y. Its coefficient of variation (Au & Beck's eq. 29 and 30) sums the levels',

    δ(y)² = Σ_{k<j} δ_k² + δ_j(y)²,     δ_k² = (1 − p)/(p N) (1 + γ_k),
    γ_k = 2 Σ_{t=1}^{N_s−1} (1 − t/N_s) ρ_k(t),

with ρ_k(t) the correlation of the indicator I(g > y) at lag t along level k's chains (N_s states
each; γ_0 = 0 for the independent level 0). The sum ignores the correlation between levels, so it
is a lower bound that is close in practice; the spread of independent runs checks it.

Randomness. Run r's level-0 sample i is drawn from ``SeedSequence(seed, spawn_key=(r, 0, i))``,
the move of chain c at step t of level j from ``(r, 1, j, c, t)``: every sample is a replayable
*lineage* (its level-0 origin and its accepted moves), so any conditional sample is rebuilt bit
for bit from a few integers (:func:`replay`), and runs are independent of one another and of how
they are batched. Independent runs advance in lockstep so that each step of every run's chains is
one batch of the score function (:func:`run_many`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field

import numpy as np

from fowt.errors import FowtInputError

ScoreFunction = Callable[[np.ndarray], np.ndarray]
#: The acceptance rate ρ is steered toward, and the band a level's mean acceptance should fall in.
TARGET_ACCEPTANCE = 0.4
ACCEPTANCE_BAND: tuple[float, float] = (0.3, 0.5)
#: Diagnostics below these make a level unreliable (docs/tails.md).
MIN_DISTINCT_FRACTION = 0.2
MIN_ACCEPTANCE = 0.1
#: Bounds of λ = √(1 − ρ²): a step never vanishes, and never exceeds a fresh draw.
STEP_SCALE_BOUNDS: tuple[float, float] = (0.01, 1.0)
_PRIOR, _MOVE = 0, 1


@dataclass(frozen=True)
class SubsetSettings:
    """One subset simulation: ``p0``, ``n_per_level`` (N), where to stop, the first ρ and the seed.

    It stops at the level of probability ``target_probability``, or once its threshold passes
    ``stop_level`` (a level of g), whichever comes first; ``max_levels`` bounds the levels.
    """

    p0: float = 0.1
    n_per_level: int = 1280
    target_probability: float | None = 1e-6
    stop_level: float | None = None
    max_levels: int = 20
    initial_correlation: float = 0.8
    seed: int = 0

    def __post_init__(self) -> None:
        inverse = 1.0 / self.p0 if isinstance(self.p0, (int, float)) and not isinstance(self.p0, bool) and self.p0 > 0 else 0.0
        if not 0.0 < self.p0 <= 0.5 or abs(inverse - round(inverse)) > 1e-9 * inverse:
            raise FowtInputError(
                f"p0: {self.p0!r} is not allowed; use 1/k for a whole k >= 2 (0.5, 0.25, 0.2, 0.1, 0.05, ...), so "
                "that each level's chains fill it exactly"
            )
        n = self.n_per_level
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 4:
            raise FowtInputError(f"n_per_level: {n!r} is not allowed; use an integer >= 4")
        if n % round(inverse) or n // round(inverse) < 2:
            raise FowtInputError(
                f"n_per_level: {n} is not allowed with p0 {self.p0:g}; use a multiple of {round(inverse)} (1/p0) that "
                f"gives at least 2 chains, e.g. {max(2, round(n / round(inverse))) * round(inverse)}"
            )
        if self.target_probability is None and self.stop_level is None:
            raise FowtInputError("target_probability: none given and no stop_level either; give one of them")
        if self.target_probability is not None and not 0.0 < float(self.target_probability) < 1.0:
            raise FowtInputError(f"target_probability: {self.target_probability!r} is not allowed; use a number in (0, 1)")
        if self.stop_level is not None and not math.isfinite(float(self.stop_level)):
            raise FowtInputError(f"stop_level: {self.stop_level!r} is not allowed; use a finite level")
        if isinstance(self.max_levels, bool) or not isinstance(self.max_levels, int) or not 1 <= self.max_levels <= 100:
            raise FowtInputError(f"max_levels: {self.max_levels!r} is not allowed; use an integer from 1 to 100")
        if not 0.0 <= float(self.initial_correlation) < 1.0:
            raise FowtInputError(f"initial_correlation: {self.initial_correlation!r} is not allowed; use a number in [0, 1)")

    @property
    def n_chains(self) -> int:
        return round(self.p0 * self.n_per_level)

    @property
    def chain_length(self) -> int:
        return self.n_per_level // self.n_chains

    def levels_needed(self) -> int:
        """Levels (after level 0) that reach ``target_probability``: ⌈log(target)/log(p0)⌉ − 1."""
        if self.target_probability is None:
            return self.max_levels
        return max(0, math.ceil(math.log(self.target_probability) / math.log(self.p0) - 1e-9) - 1)

    def runs_needed(self) -> int:
        """Score evaluations of one run to the target: N + (levels) · (N − N·p0)."""
        return self.n_per_level + self.levels_needed() * (self.n_per_level - self.n_chains)


# ----------------------------------------------------------------------------------------------
# Random streams and lineages
# ----------------------------------------------------------------------------------------------


def _normals(seed: int, key: tuple[int, ...], dimension: int) -> np.ndarray:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=key)).standard_normal(dimension)


def prior_sample(seed: int, run: int, index: int, dimension: int) -> np.ndarray:
    """Run ``run``'s level-0 sample ``index``."""
    return _normals(seed, (run, _PRIOR, index), dimension)


def move_normals(seed: int, run: int, level: int, chain: int, step: int, dimension: int) -> np.ndarray:
    """ξ of the move of ``chain`` at ``step`` of ``level`` in run ``run``."""
    return _normals(seed, (run, _MOVE, level, chain, step), dimension)


@dataclass(frozen=True)
class Lineage:
    """How a sample was made: its level-0 origin and its accepted moves ``(level, chain, step)``, in order."""

    origin: int
    moves: tuple[tuple[int, int, int], ...] = ()

    def moved(self, level: int, chain: int, step: int) -> Lineage:
        return Lineage(self.origin, self.moves + ((level, chain, step),))


def correlation(step_scale: float) -> float:
    """ρ = √(1 − λ²) of a step scale λ, computed one way everywhere so that a replay is exact."""
    return math.sqrt(1.0 - step_scale * step_scale)


def replay(lineage: Lineage, seed: int, run: int, step_scales: Sequence[Sequence[float]], dimension: int) -> np.ndarray:
    """A sample rebuilt bit for bit from its lineage; ``step_scales[j][t]`` is the λ of step t of level j."""
    u = prior_sample(seed, run, lineage.origin, dimension)
    for level, chain, step in lineage.moves:
        scale = step_scales[level][step]
        u = correlation(scale) * u + scale * move_normals(seed, run, level, chain, step, dimension)
    return u


# ----------------------------------------------------------------------------------------------
# One run
# ----------------------------------------------------------------------------------------------


@dataclass
class Level:
    """Level j of a run: its samples' scores in chain order (N_c, N_s), its threshold b_{j+1} and diagnostics."""

    index: int
    scores: np.ndarray
    threshold: float
    probability: float
    conditional: float
    cov: float
    gamma: float
    acceptance: float
    correlation: float
    distinct: float
    evaluations: int
    step_scales: list[float] = field(default_factory=list)

    @property
    def moved(self) -> bool:
        """False when the threshold is not above the level's own lower bound (ties at the top)."""
        return bool(np.isfinite(self.threshold))

    def notes(self, previous_threshold: float) -> list[str]:
        """Why this level's estimate is not reliable (empty: it is)."""
        notes = []
        if self.distinct < MIN_DISTINCT_FRACTION:
            notes.append(f"only {100 * self.distinct:.0f} % distinct samples")
        if self.index > 0 and self.acceptance < MIN_ACCEPTANCE:
            notes.append(f"acceptance collapsed to {self.acceptance:.2f}")
        if not self.threshold > previous_threshold:
            notes.append("the level did not move")
        return notes


@dataclass
class SubsetRun:
    """One run's levels, the samples above its last threshold (lineages, inputs, scores) and its costs.

    ``stopped``: why it ended (``target``, ``stop_level``, ``max_levels``, ``stalled``: a threshold
    that did not rise, or ``diverged``: the level's samples beyond its threshold all have g = +∞, so
    every deeper level is a divergence). ``seeds_by_level[j]``: the lineages and scores of the samples above level j's
    threshold, which seeded level j + 1 (P ≈ p0^(j+1); rebuild their inputs with :func:`replay`)."""

    run: int
    settings: SubsetSettings
    levels: list[Level]
    tail_lineages: list[Lineage]
    tail_inputs: np.ndarray
    tail_scores: np.ndarray
    evaluations: int
    stopped: str
    seeds_by_level: list[tuple[list[Lineage], np.ndarray]] = field(default_factory=list)

    def ccdf(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """P(g > y) and its coefficient of variation at each ``y`` (module docstring); NaN CoV where no sample exceeds y."""
        return run_ccdf(self, y)

    @property
    def step_scales(self) -> list[list[float]]:
        """λ of each step of each level's chains (``[j][t]``; what :func:`replay` takes)."""
        return [level.step_scales for level in self.levels]


def _gamma(indicator: np.ndarray) -> float:
    """Au & Beck's γ of an indicator laid out (N_c chains, N_s states)."""
    n_chains, n_states = indicator.shape
    p = float(indicator.mean())
    variance = p * (1.0 - p)
    if n_states < 2 or variance <= 0.0:
        return 0.0
    x = indicator.astype(np.float64)
    gamma = 0.0
    for lag in range(1, n_states):
        covariance = float(np.mean(x[:, :-lag] * x[:, lag:])) - p * p
        gamma += 2.0 * (1.0 - lag / n_states) * covariance / variance
    return max(gamma, 0.0)


def _fraction_cov(scores: np.ndarray, y: float, chained: bool) -> tuple[float, float, float]:
    """F(y), δ(y) and γ(y) of one level's samples (N_c, N_s)."""
    indicator = scores > y
    fraction = float(indicator.mean())
    if fraction <= 0.0:
        return 0.0, math.nan, math.nan
    gamma = _gamma(indicator) if chained else 0.0
    cov = math.sqrt((1.0 - fraction) / (fraction * scores.size) * (1.0 + gamma))
    return fraction, cov, gamma


def run_ccdf(run: SubsetRun, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """See :meth:`SubsetRun.ccdf`."""
    y = np.atleast_1d(np.asarray(y, dtype=np.float64))
    lower = [-np.inf] + [level.threshold for level in run.levels[:-1]]
    probability, cov = np.zeros(y.size), np.full(y.size, math.nan)
    for i, value in enumerate(y):
        j = max(k for k in range(len(run.levels)) if value >= lower[k])
        level = run.levels[j]
        fraction, delta, _ = _fraction_cov(level.scores, value, chained=level.index > 0)
        before = sum(run.levels[k].cov ** 2 for k in range(j))
        probability[i] = run.settings.p0 ** j * fraction
        cov[i] = math.sqrt(before + delta**2) if fraction > 0 else math.nan
    return probability, cov


def _top(buffer: tuple[np.ndarray, np.ndarray, np.ndarray, list[Lineage]] | None,
         keys: np.ndarray, scores: np.ndarray, inputs: np.ndarray, lineages: list[Lineage],
         keep: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[Lineage]]:
    """The ``keep`` samples of largest score among the buffer and the new ones (ties: smaller key first)."""
    if buffer is not None:
        keys = np.concatenate([buffer[0], keys])
        scores = np.concatenate([buffer[1], scores])
        inputs = np.concatenate([buffer[2], inputs])
        lineages = buffer[3] + lineages
    order = np.lexsort((keys, -scores))[:keep]
    return keys[order], scores[order], inputs[order], [lineages[i] for i in order]


def _threshold(sorted_desc: np.ndarray, count: int) -> float:
    """Midway between the ``count``-th largest score and the next: ``count`` samples lie above it."""
    above, below = sorted_desc[count - 1], sorted_desc[count]
    if not np.isfinite(above) and not np.isfinite(below):
        return math.inf
    return float(0.5 * (above + below)) if np.isfinite(above) else float(below)


def subset_run(settings: SubsetSettings, dimension: int, run: int = 0) -> Generator[np.ndarray, np.ndarray, SubsetRun]:
    """One subset simulation as a generator: it yields batches of inputs (n, dimension) and is sent
    their scores g (n,); it returns the :class:`SubsetRun`. :func:`run_many` drives several at once."""
    n, n_chains, n_states, p0 = settings.n_per_level, settings.n_chains, settings.chain_length, settings.p0
    # Level 0 in batches of n_chains, keeping only the n_chains largest (the next level's seeds).
    buffer = None
    prior_scores = np.empty(n)
    for start in range(0, n, n_chains):
        indices = np.arange(start, start + n_chains)
        prior = np.stack([prior_sample(settings.seed, run, int(i), dimension) for i in indices])
        prior_scores[indices] = np.asarray((yield prior), dtype=np.float64)
        buffer = _top(buffer, indices, prior_scores[indices], prior, [Lineage(int(i)) for i in indices], n_chains)
    scores = prior_scores.reshape(n_chains, n_states)
    levels: list[Level] = []
    seeds_by_level = []
    evaluations, previous, step_scale = n, -math.inf, math.sqrt(1.0 - settings.initial_correlation**2)
    level_scales: list[float] = []
    acceptance = math.nan
    distinct = 1.0
    stopped = "max_levels"
    for j in range(settings.max_levels + 1):
        ordered = np.sort(scores.ravel())[::-1]
        probability_here = p0**j
        last = settings.target_probability is not None and probability_here * p0 <= settings.target_probability * (1 + 1e-9)
        count = n_chains
        if last:
            count = max(1, min(n - 1, round(settings.target_probability / probability_here * n)))
        threshold = _threshold(ordered, count)
        if settings.stop_level is not None and threshold >= settings.stop_level:
            threshold, last, stopped = float(settings.stop_level), True, "stop_level"
        elif last:
            stopped = "target"
        fraction, cov, gamma = _fraction_cov(scores, threshold, chained=j > 0)
        levels.append(Level(j, scores, threshold, probability_here * fraction, fraction, cov, gamma, acceptance,
                            correlation(level_scales[-1]) if level_scales else math.nan, distinct, evaluations,
                            level_scales))
        if not last and not math.isfinite(threshold):
            stopped = "diverged"
            break
        if last or j == settings.max_levels or threshold <= previous:
            if not (last or j == settings.max_levels):
                stopped = "stalled"
            break
        previous = threshold
        seed_keys, seed_scores, seed_inputs, seed_lineages = buffer
        seeds_by_level.append((seed_lineages, seed_scores))
        states, state_scores, state_lineages = seed_inputs.copy(), seed_scores.copy(), list(seed_lineages)
        chain_scores = np.empty((n_chains, n_states))
        chain_scores[:, 0] = state_scores
        level_lineages: list[Lineage] = list(state_lineages)
        buffer = _top(None, np.arange(n_chains) * n_states, state_scores, states, state_lineages, n_chains)
        level_scales = [math.nan]
        accepted_total = 0
        for step in range(1, n_states):
            rho = correlation(step_scale)
            level_scales.append(step_scale)
            xi = np.stack([move_normals(settings.seed, run, j + 1, c, step, dimension) for c in range(n_chains)])
            candidates = rho * states + step_scale * xi
            candidate_scores = np.asarray((yield candidates), dtype=np.float64)
            evaluations += n_chains
            accept = candidate_scores > threshold
            states[accept] = candidates[accept]
            state_scores[accept] = candidate_scores[accept]
            state_lineages = [lin.moved(j + 1, c, step) if accept[c] else lin for c, lin in enumerate(state_lineages)]
            chain_scores[:, step] = state_scores
            level_lineages += state_lineages
            accepted_total += int(accept.sum())
            buffer = _top(buffer, np.arange(n_chains) * n_states + step, state_scores, states, state_lineages, n_chains)
            rate = float(accept.mean())
            step_scale = float(np.clip(step_scale * math.exp((rate - TARGET_ACCEPTANCE) / math.sqrt(step)),
                                       *STEP_SCALE_BOUNDS))
        acceptance = accepted_total / (n_chains * (n_states - 1))
        distinct = len(set(level_lineages)) / n
        scores = chain_scores
    tail_keys, tail_scores, tail_inputs, tail_lineages = buffer
    final = levels[-1]
    above = tail_scores > final.threshold
    return SubsetRun(run, settings, levels, [lin for lin, a in zip(tail_lineages, above) if a], tail_inputs[above],
                     tail_scores[above], evaluations, stopped, seeds_by_level)


def run_many(settings: SubsetSettings, dimension: int, score: ScoreFunction, runs: Sequence[int],
             progress: Callable[[int], None] | None = None) -> list[SubsetRun]:
    """Independent runs ``runs`` advanced in lockstep: each round's batches of every run go to ``score``
    at once (one kernel batch for all chains of all runs). ``progress(n)`` is told each batch's size."""
    generators = {r: subset_run(settings, dimension, r) for r in runs}
    pending = {r: next(gen) for r, gen in generators.items()}
    results: dict[int, SubsetRun] = {}
    while pending:
        order = list(pending)
        batch = np.concatenate([pending[r] for r in order])
        values = np.asarray(score(batch), dtype=np.float64)
        if values.shape != (batch.shape[0],):
            raise ValueError(f"the score function returned shape {values.shape} for {batch.shape[0]} inputs")
        if progress is not None:
            progress(batch.shape[0])
        offset = 0
        for r in order:
            size = pending[r].shape[0]
            try:
                pending[r] = generators[r].send(values[offset: offset + size])
            except StopIteration as finished:
                results[r] = finished.value
                del pending[r]
            offset += size
    return [results[r] for r in runs]


__all__ = [
    "ACCEPTANCE_BAND",
    "Level",
    "Lineage",
    "SubsetRun",
    "SubsetSettings",
    "move_normals",
    "prior_sample",
    "replay",
    "run_ccdf",
    "run_many",
    "subset_run",
]
