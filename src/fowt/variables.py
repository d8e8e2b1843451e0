"""The output variables of a trajectory: stored names with their CF ``units``, ``long_name`` and
``standard_name``.

Units are UDUNITS strings (what cf-xarray's pint registry and any CF reader parse). A variable
has a CF ``standard_name`` where the CF standard-name table has one for what it is; rotor speed,
blade pitch, pitch acceleration and the tendon tension have none. The trial axis is a CF
realization axis (:data:`TRIAL_ATTRS`): trials are members of one stochastic ensemble.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

VARIABLES: dict[str, tuple[str, str]] = {
    "wind_speed": ("m s-1", "hub-height horizontal wind speed"),
    "wave_elevation": ("m", "wave surface elevation at the mean surge position"),
    "surge": ("m", "platform surge (downwind positive)"),
    "surge_velocity": ("m s-1", "platform surge velocity"),
    "heave": ("m", "platform heave (upward positive, from the rest position)"),
    "heave_velocity": ("m s-1", "platform heave velocity"),
    "pitch": ("degree", "platform pitch"),
    "pitch_rate": ("degree s-1", "platform pitch rate"),
    "pitch_acceleration": ("degree s-2", "platform pitch acceleration"),
    "rotor_speed": ("rpm", "rotor (low-speed shaft) speed"),
    "blade_pitch": ("degree", "collective blade pitch angle"),
    "tendon_tension": ("N", "mean axial tension per tendon"),
}
#: CF standard names (https://cfconventions.org/Data/cf-standard-names/current/build/cf-standard-name-table.html).
STANDARD_NAMES: dict[str, str] = {
    "wind_speed": "wind_speed",
    "wave_elevation": "sea_surface_height_above_mean_sea_level",
    "surge": "platform_surge",
    "surge_velocity": "platform_surge_rate",
    "heave": "platform_heave",
    "heave_velocity": "platform_heave_rate",
    "pitch": "platform_pitch",
    "pitch_rate": "platform_pitch_rate",
}
#: The trial coordinate's attributes: a realization (ensemble member) axis.
TRIAL_ATTRS: dict[str, str] = {"long_name": "trial number", "standard_name": "realization", "units": "1"}
#: The paper's pitch "acceleration" (Q9) is the change of the pitch rate over one output sample.
PAPER_ACCELERATION_ATTRS: dict[str, str] = {
    "units": "degree s-1",
    "long_name": "change of the platform pitch rate over one output sample (paper, not divided by the spacing)",
}


#: What a reader must know to read a channel that its name does not say, one sentence each (to
#: follow the channel's name and a colon): its sign convention, or what the paper preset stores
#: in its place (docs/physics.md, Q8 and Q9). The figures' captions and the dashboard's panels
#: show these whole, so panel titles can be plain names.
CHANNEL_NOTES: dict[str, str] = {
    "wave_elevation": "the sea surface at a fixed point, the platform's mean surge position.",
    "surge": "positive downwind.",
    "heave": "positive upward, from the rest position.",
    "pitch_acceleration": (
        "the paper preset's (Q9) is a one-step difference, the change of the pitch rate over one output sample, "
        "not divided by the spacing (so in deg/s); the corrected preset's is the acceleration in deg/s²."
    ),
    "rotor_speed": "of the low-speed shaft.",
    "tendon_tension": (
        "the paper preset's (Q8) is the diagnostic −√(Q_t,ζ² + Q_t,η²)/8 with the tendon weight, negative by the "
        "model's sign convention and not a tension; the corrected preset's is the mean axial tension per tendon, "
        "positive."
    ),
}


def cf_attrs(name: str) -> dict[str, str]:
    """The CF attributes of the output variable ``name``: ``units``, ``long_name`` and, where CF has
    one, ``standard_name``."""
    units, long_name = VARIABLES[name]
    attrs = {"units": units, "long_name": long_name}
    if name in STANDARD_NAMES:
        attrs["standard_name"] = STANDARD_NAMES[name]
    return attrs


#: The nine channels of the paper's event figures, in its panel order (the order of VARIABLES).
PAPER_EVENT_CHANNELS: tuple[str, ...] = tuple(VARIABLES)[:9]


#: The ensemble's variables in the paper's panel order (others follow alphabetically).
VARIABLE_ORDER: tuple[str, ...] = tuple(VARIABLES)


def ordered_variables(names: Sequence[str]) -> list[str]:
    """``names`` in :data:`VARIABLE_ORDER`, unknown names after them in alphabetical order."""
    rank = {name: i for i, name in enumerate(VARIABLE_ORDER)}
    return sorted(dict.fromkeys(names), key=lambda n: (rank.get(n, len(rank)), n))


def inverse_units(units: str | None) -> str:
    """The UDUNITS unit of a probability density of a quantity in ``units``: each factor's
    exponent negated (``"m"`` -> ``"m-1"``, ``"m s-1"`` -> ``"m-1 s"``, ``"degree s-2"`` ->
    ``"degree-1 s2"``); ``"1/(...)"`` for a unit that is not a product of plain powers."""
    if not units or units == "1":
        return "1"
    factors = []
    for factor in units.split():
        match = re.fullmatch(r"([A-Za-z_]+)(-?\d+)?", factor)
        if match is None:
            return f"1/({units})"
        power = -int(match.group(2) or 1)
        factors.append(match.group(1) if power == 1 else f"{match.group(1)}{power}")
    return " ".join(factors)
