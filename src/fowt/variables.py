"""The output variables of a trajectory: stored names with their CF ``units`` and ``long_name``."""

from __future__ import annotations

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
#: The nine channels of the paper's event figures, in its panel order (the order of VARIABLES).
PAPER_EVENT_CHANNELS: tuple[str, ...] = tuple(VARIABLES)[:9]


#: The ensemble's variables in the paper's panel order (others follow alphabetically).
VARIABLE_ORDER: tuple[str, ...] = tuple(VARIABLES)



def ordered_variables(names: Sequence[str]) -> list[str]:
    """``names`` in :data:`VARIABLE_ORDER`, unknown names after them in alphabetical order."""
    rank = {name: i for i, name in enumerate(VARIABLE_ORDER)}
    return sorted(dict.fromkeys(names), key=lambda n: (rank.get(n, len(rank)), n))



def inverse_units(units: str | None) -> str:
    """The unit of a probability density of a quantity in ``units`` (``"1/m"``, ``"1/(m/s)"``)."""
    if not units or units == "1":
        return "1"
    return f"1/{units}" if all(ch not in units for ch in "/ *^") else f"1/({units})"
