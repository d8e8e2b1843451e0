"""A trial as a function of standard-normal inputs: u = (z, w).

A stochastic trial is a deterministic function of a finite set of random numbers: the wind's
4 (N // 2) standard normals ``z`` (:func:`fowt.inputs.wind.components_from_normals`, in the order
the wind synthesis draws them) and one uniform phase per wave component. Each phase is written as a
standard normal ``w`` through the normal CDF Φ,

    φ_k = 2π Φ(w_k),    w_k = Φ⁻¹(φ_k / 2π),

so the whole trial is a function of ``u = (z, w) ~ N(0, I)`` of dimension 4 (N // 2) + n_waves
(80,400 for the study's 2000 s at 0.05 s with 400 components). In that space a move that keeps the
prior is simple (preconditioned Crank–Nicolson, :mod:`fowt.analysis.subset`).

:func:`trial_inputs` gives the ``u`` of a seeded trial: its wind normals exactly, its wave normals
from its phases. Mapped back, the wind is the trial's bit for bit and the phases differ from the
trial's by rounding in Φ(Φ⁻¹(·)) only: at most 1.8e-15 rad over a million phases. The model is
sensitive enough that this last-bit difference grows over a 2000 s trial to 0.13 % of the largest
surge (0.8 % of the largest heave, 0.7 % of the pitch; 16 of the study's trials, measured); over 40 s
the trajectories agree to 1e-9 (``tests/inputs/test_standard.py``). Inputs stored as ``u`` (the
tails stage's conditional samples) are re-simulated bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from fowt.errors import FowtInputError
from fowt.inputs import seeds as sd
from fowt.inputs.wind import wind_normal_count

#: Wave normals are clipped here so that a uniform draw of exactly 0 (probability 2⁻⁵³) maps to a
#: finite normal; Φ(−38.5) underflows to 0 in double precision anyway.
_NORMAL_LIMIT = 38.5


@dataclass(frozen=True)
class InputSpace:
    """The standard-normal space of one kind of trial: ``n_wind`` wind normals, then ``n_waves`` wave normals."""

    n_wind: int
    n_waves: int

    @classmethod
    def of(cls, n_wind_samples: int, n_wave_components: int) -> InputSpace:
        """The space of trials whose wind holds ``n_wind_samples`` samples (``run.n_steps + 1``)."""
        return cls(wind_normal_count(n_wind_samples), int(n_wave_components))

    @property
    def dimension(self) -> int:
        return self.n_wind + self.n_waves

    def split(self, inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(z, w)`` of one input vector or of a batch (…, dimension)."""
        inputs = np.asarray(inputs, dtype=np.float64)
        if inputs.shape[-1] != self.dimension:
            raise FowtInputError(
                f"inputs: last dimension {inputs.shape[-1]} is not allowed; this space has {self.dimension} "
                f"({self.n_wind} wind normals and {self.n_waves} wave normals)"
            )
        return inputs[..., : self.n_wind], inputs[..., self.n_wind:]


def phases_from_normals(wave_normals: np.ndarray) -> np.ndarray:
    """Wave phases φ = 2π Φ(w) in rad, in [0, 2π), from standard normals ``w``."""
    return 2.0 * math.pi * special.ndtr(np.asarray(wave_normals, dtype=np.float64))


def normals_from_phases(phases_rad: np.ndarray) -> np.ndarray:
    """Standard normals w = Φ⁻¹(φ / 2π) of phases in [0, 2π) (the inverse of :func:`phases_from_normals`)."""
    normals = special.ndtri(np.asarray(phases_rad, dtype=np.float64) / (2.0 * math.pi))
    return np.clip(normals, -_NORMAL_LIMIT, _NORMAL_LIMIT)


def trial_inputs(wind_seed: int, wave_seed: int, space: InputSpace) -> np.ndarray:
    """The ``u`` of the trial whose streams are seeded ``wind_seed`` and ``wave_seed`` (:mod:`fowt.inputs.seeds`)."""
    z = sd.stream_rng(wind_seed).standard_normal(space.n_wind)
    phases = 2.0 * math.pi * sd.stream_rng(wave_seed).random(space.n_waves)
    return np.concatenate([z, normals_from_phases(phases)])


__all__ = ["InputSpace", "normals_from_phases", "phases_from_normals", "trial_inputs"]
