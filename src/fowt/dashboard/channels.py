"""What the dashboard shows: its channels, their short names and order, and the percentile bands.

The percentile bands are those of the paper's event figures (MODEL.md §10): 12.5–87.5 % and
37.5–62.5 % shaded, the median and the min/max envelope across trials at every time. Shared by
the data layer (:mod:`fowt.dashboard.data`) and the figures (:mod:`fowt.dashboard.figures`);
no Panel here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from fowt.variables import CHANNEL_NOTES, PAPER_EVENT_CHANNELS, VARIABLES

#: The nine channels of the paper's event figures, in their order.
PAPER_CHANNELS: tuple[str, ...] = PAPER_EVENT_CHANNELS
#: The trajectory browser's default channels: the paper's nine, rotor speed and blade pitch.
DEFAULT_CHANNELS: tuple[str, ...] = PAPER_CHANNELS + ("rotor_speed", "blade_pitch")
#: Short panel titles (the CF long names are long for a 140 px panel).
SHORT_NAMES: dict[str, str] = {
    "wind_speed": "wind speed",
    "wave_elevation": "wave elevation",
    "surge": "surge",
    "surge_velocity": "surge rate",
    "heave": "heave",
    "heave_velocity": "heave rate",
    "pitch": "pitch",
    "pitch_rate": "pitch rate",
    "pitch_acceleration": "pitch acceleration",
    "rotor_speed": "rotor speed",
    "blade_pitch": "blade pitch",
    "tendon_tension": "tendon tension",
}
#: The ensemble's variables in the paper's panel order (fowt.variables).
CHANNEL_ORDER: tuple[str, ...] = tuple(VARIABLES)
OUTER_BAND: tuple[float, float] = (12.5, 87.5)
INNER_BAND: tuple[float, float] = (37.5, 62.5)
MEDIAN = 50.0


def ordered_channels(names: Sequence[str]) -> list[str]:
    """``names`` in the paper's panel order, unknown names after them alphabetically."""
    rank = {name: i for i, name in enumerate(CHANNEL_ORDER)}
    return sorted(dict.fromkeys(names), key=lambda n: (rank.get(n, len(rank)), n))


def band_key(p: float) -> str:
    """The column name of percentile ``p`` in a band source (``12.5`` -> ``"p12_5"``)."""
    return "p" + f"{p:g}".replace(".", "_")


def percentile_index(levels: np.ndarray, p: float) -> int | None:
    """The position of percentile ``p`` among ``levels``, or None if it is not there."""
    hit = np.flatnonzero(np.isclose(levels, p, rtol=0.0, atol=1e-9))
    return int(hit[0]) if hit.size else None


def short_name(name: str) -> str:
    """The short name of channel ``name`` (:data:`SHORT_NAMES`, else the name with spaces)."""
    return SHORT_NAMES.get(name, name.replace("_", " "))


def channel_label(name: str, units: Any) -> str:
    """``"surge [m]"``: the short name of channel ``name`` and its CF unit (none for ``"1"``)."""
    short = short_name(name)
    return short if units in (None, "", "1") else f"{short} [{units}]"


def channel_notes(names: Sequence[str]) -> list[str]:
    """``"surge: positive downwind."``: the notes (:data:`fowt.variables.CHANNEL_NOTES`) of the
    channels ``names`` that have one, in the paper's panel order."""
    return [f"{short_name(name)}: {CHANNEL_NOTES[name]}" for name in ordered_channels(names) if name in CHANNEL_NOTES]
