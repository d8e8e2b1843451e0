"""Per-trial scores of the tail analyses: a channel's maximum, minimum or largest magnitude.

A score is named ``<sense>_<variable>``: ``max_surge``, ``absmax_pitch``, ``min_heave``, … for any
(trial, time) variable of the trajectories (:data:`fowt.variables.VARIABLES`) and any sense of
:data:`SENSES`, taken over every output sample of the trial, as the extremes stage takes them
(:mod:`fowt.analysis.extremes`):

    max:     s = max_t x(t)          P(s > level): the level is exceeded
    min:     s = min_t x(t)          P(s < level): the trial falls below the level
    absmax:  s = max_t |x(t)|        P(s > level)

Subset simulation studies the upper tail of the *exceedance* g = s (max, absmax) or g = −s (min),
so every level is reported on the channel's own scale, in its unit. A trial that left the model's
envelope (NaN after ``diverged="exclude"``) has g = +∞: it exceeds every level, and is counted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fowt.errors import FowtInputError
from fowt.variables import VARIABLES

if TYPE_CHECKING:  # the config validates score names without loading xarray
    import xarray as xr

SENSES: tuple[str, ...] = ("max", "min", "absmax")
#: The scores the issue names, offered first in help texts.
COMMON_SCORES: tuple[str, ...] = ("max_surge", "absmax_pitch", "max_pitch_rate", "max_tendon_tension", "min_heave")


@dataclass(frozen=True)
class Score:
    """One score: ``sense`` (:data:`SENSES`) of ``variable`` over a trial."""

    variable: str
    sense: str

    @classmethod
    def parse(cls, name: str, *, field: str = "score") -> Score:
        """The score called ``name`` (``max_surge``), or a one-line error naming ``field``."""
        if isinstance(name, str):
            sense, _, variable = name.partition("_")
            if sense in SENSES and variable in VARIABLES:
                return cls(variable, sense)
        raise FowtInputError(
            f"{field}: {name!r} is not allowed; use <sense>_<variable> with sense one of {', '.join(SENSES)} and a "
            f"variable of {', '.join(VARIABLES)} (e.g. {', '.join(COMMON_SCORES)})"
        )

    @property
    def name(self) -> str:
        return f"{self.sense}_{self.variable}"

    @property
    def units(self) -> str:
        return VARIABLES[self.variable][0]

    @property
    def sign(self) -> float:
        """+1 where a larger score is rarer, −1 for a minimum."""
        return -1.0 if self.sense == "min" else 1.0

    def describe(self) -> str:
        """``the per-trial maximum of surge`` and the like."""
        word = {"max": "maximum", "min": "minimum", "absmax": "largest magnitude"}[self.sense]
        return f"the per-trial {word} of {self.variable.replace('_', ' ')}"

    def values(self, trajectories: "xr.Dataset") -> np.ndarray:
        """The score of each trial of ``trajectories`` (trial, time), NaN for a trial with no finite sample."""
        if self.variable not in trajectories:
            raise FowtInputError(f"score {self.name}: the trajectories have no variable {self.variable!r}")
        x = np.asarray(trajectories[self.variable].values, dtype=np.float64)
        finite = np.isfinite(x).all(axis=1)
        x = np.where(np.isfinite(x), x, 0.0)
        value = {"max": x.max(axis=1), "min": x.min(axis=1), "absmax": np.abs(x).max(axis=1)}[self.sense]
        return np.where(finite, value, np.nan)

    def exceedance(self, values: np.ndarray) -> np.ndarray:
        """g of the module docstring: ``sign · values``, +∞ where a value is NaN (a diverged trial)."""
        g = self.sign * np.asarray(values, dtype=np.float64)
        return np.where(np.isnan(g), np.inf, g)

    def level(self, exceedance_level: np.ndarray | float) -> np.ndarray | float:
        """A level of g back on the channel's scale."""
        return self.sign * exceedance_level


def brute_force_columns(variables: tuple[str, ...]) -> tuple[str, ...]:
    """The scores a brute-force run keeps per trial: the max and min of each variable (absmax follows)."""
    return tuple(f"{sense}_{v}" for v in variables for sense in ("max", "min"))


def from_extremes(score: Score, maxima: np.ndarray, minima: np.ndarray) -> np.ndarray:
    """A score from per-trial maxima and minima of its variable (the extremes stage's, or a brute-force run's)."""
    if score.sense == "max":
        return np.asarray(maxima, dtype=np.float64)
    if score.sense == "min":
        return np.asarray(minima, dtype=np.float64)
    return np.maximum(np.asarray(maxima, dtype=np.float64), -np.asarray(minima, dtype=np.float64))


__all__ = ["COMMON_SCORES", "SENSES", "Score", "brute_force_columns", "from_extremes"]
