"""Per-trial random streams derived from one root seed.

Trial ``i``'s stream ``s`` (wind or waves) is seeded by
``SeedSequence(root, spawn_key=(i, s)).generate_state(1, uint64)``: it depends on the root, the
trial and the stream alone, so a trial is the same whatever the block size or core count.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Iterable

import numpy as np

from fowt.errors import FowtInputError


class Stream(IntEnum):
    WIND = 0
    WAVES = 1


def check_root_seed(root_seed: int) -> int:
    """The root seed as a non-negative int, or an input error."""
    if isinstance(root_seed, bool) or not isinstance(root_seed, (int, np.integer)) or root_seed < 0:
        raise FowtInputError(f"seed: {root_seed!r} is not allowed; use a non-negative integer")
    return int(root_seed)


def trial_seed(root_seed: int, trial: int, stream: Stream) -> int:
    """The 64-bit seed of one trial's stream."""
    sequence = np.random.SeedSequence(check_root_seed(root_seed), spawn_key=(int(trial), int(stream)))
    return int(sequence.generate_state(1, np.uint64)[0])


def stream_rng(seed: int) -> np.random.Generator:
    """The generator of a stream seed (PCG64)."""
    return np.random.default_rng(int(seed))


def seed_table(root_seed: int, trials: Iterable[int]) -> dict[str, np.ndarray]:
    """Columns ``trial``, ``wind_seed`` and ``wave_seed`` (uint64) for the given trials."""
    trial_ids = np.asarray(list(trials), dtype=np.int64)
    return {
        "trial": trial_ids,
        "wind_seed": np.array([trial_seed(root_seed, i, Stream.WIND) for i in trial_ids], dtype=np.uint64),
        "wave_seed": np.array([trial_seed(root_seed, i, Stream.WAVES) for i in trial_ids], dtype=np.uint64),
    }
