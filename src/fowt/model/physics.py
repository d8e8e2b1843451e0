"""Physics presets: ``paper`` (the authors' model, quirk for quirk) and ``corrected``.

Each quirk of MODEL.md §11 is one named boolean switch of :class:`Physics`; ``True`` keeps the
authors' behaviour. ``docs/physics.md`` states, for every switch, what the paper does, what the
corrected physics is and why.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from fowt.errors import FowtInputError
from fowt.model import constants as c
from fowt.model.kernel.layout import MAX_COMPONENTS

QUIRK_SWITCHES: dict[str, str] = {
    "double_drag": "Q1: hydrodynamic drag (with bottom drag) summed twice",
    "parallel_drag_sign": "Q2: parallel and bottom drag projected onto surge with +sin(alpha)",
    "buoyancy_lever_arm": "Q3: buoyancy lever arm eta - h_sub/2 instead of h_sub/2 - d_Sbott",
    "waves_against_wind": "Q4a: waves travel toward +zeta, against the wind",
    "wave_vertical_sign": "Q4b: upward-positive wave kinematics combined with downward-positive heave",
    "truncated_wave_band": "Q5: wave band 0.1 Hz .. 3 f_pm, above the spectral peak",
    "incremental_pid": "Q6: PID output added to the pitch every step (dt-dependent law)",
    "nearest_lookup": "Q7: nearest-neighbour Cp/Ct lookup",
    "tension_diagnostic": "Q8: tension output is -sqrt(Qt_zeta^2 + Qt_eta^2)/8 with tendon weight",
    "pitch_acceleration_per_sample": "Q9: pitch acceleration is diff(pitch rate) per 0.5 s sample",
    "wave_gravity_9_81": "Q10: wave routine uses g = 9.81",
    "still_water_kinematics_depth": "Q11: strip depths from the submerged height, no lower bound",
    "signed_rotor_powers": "Q12: thrust uses signed v_in^2, no guard for v_in or omega_R near 0",
    "no_axial_wave_inertia": "Q13: wave inertia acts only across the floater axis",
}

SpectrumName = Literal["pierson-moskowitz", "jonswap"]


@dataclass(frozen=True)
class Physics:
    """Model switches and per-run physical settings.

    Quirk switches (``True`` = the authors' behaviour) are listed in :data:`QUIRK_SWITCHES`.
    """

    name: str = "paper"
    double_drag: bool = True
    parallel_drag_sign: bool = True
    buoyancy_lever_arm: bool = True
    waves_against_wind: bool = True
    wave_vertical_sign: bool = True
    truncated_wave_band: bool = True
    incremental_pid: bool = True
    nearest_lookup: bool = True
    tension_diagnostic: bool = True
    pitch_acceleration_per_sample: bool = True
    wave_gravity_9_81: bool = True
    still_water_kinematics_depth: bool = True
    signed_rotor_powers: bool = True
    no_axial_wave_inertia: bool = True

    generator_torque_nm: float = c.GENERATOR_TORQUE_PAPER_NM
    derivative_gain: float = c.DERIVATIVE_GAIN_PAPER
    initial_blade_pitch_rad: float = c.INITIAL_BLADE_PITCH_RAD
    fixed_blade_pitch_rad: float | None = None
    wave_components: int = 400
    wave_spectrum: SpectrumName = "pierson-moskowitz"
    jonswap_gamma: float = 3.3
    wave_band_low_fpm: float = 0.6
    wave_band_high_fpm: float = 5.0
    initial_state: tuple[float, ...] = field(default_factory=lambda: tuple(c.INITIAL_STATE))

    def __post_init__(self) -> None:
        _check_finite("generator_torque_nm", self.generator_torque_nm)
        _check_finite("derivative_gain", self.derivative_gain)
        _check_finite("initial_blade_pitch_rad", self.initial_blade_pitch_rad)
        if self.fixed_blade_pitch_rad is not None:
            _check_finite("fixed_blade_pitch_rad", self.fixed_blade_pitch_rad)
        if not isinstance(self.wave_components, int) or not 2 <= self.wave_components <= MAX_COMPONENTS:
            raise FowtInputError(
                f"wave_components: {self.wave_components!r} is not allowed; use an integer from 2 to {MAX_COMPONENTS}"
            )
        if self.wave_spectrum not in ("pierson-moskowitz", "jonswap"):
            raise FowtInputError(
                f"wave_spectrum: {self.wave_spectrum!r} is not allowed; use 'pierson-moskowitz' or 'jonswap'"
            )
        if not 0.0 < self.wave_band_low_fpm < self.wave_band_high_fpm:
            raise FowtInputError(
                "wave_band_low_fpm/wave_band_high_fpm: "
                f"{self.wave_band_low_fpm!r}/{self.wave_band_high_fpm!r} must satisfy 0 < low < high"
            )
        if len(self.initial_state) != 7 or not np.all(np.isfinite(self.initial_state)):
            raise FowtInputError(
                f"initial_state: {self.initial_state!r} is not allowed; give 7 finite numbers "
                "[surge, surge velocity, heave, heave velocity, pitch, pitch rate, rotor speed] in the Betti frame"
            )

    @property
    def wave_gravity_mps2(self) -> float:
        """Gravity used by the wave routine (Q10)."""
        return c.GRAVITY_WAVES_PAPER_MPS2 if self.wave_gravity_9_81 else c.GRAVITY_MPS2

    @property
    def wave_direction(self) -> float:
        """+1 where waves travel toward +zeta (upwind, Q4a), -1 where they travel with the wind."""
        return 1.0 if self.waves_against_wind else -1.0

    def replace(self, **changes: object) -> "Physics":
        """A copy with ``changes`` applied; unknown names are an input error."""
        known = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise FowtInputError(
                f"physics: unknown setting {unknown[0]!r}; allowed: {', '.join(sorted(known - {'name'}))}"
            )
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


def _check_finite(name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or not np.isfinite(value):
        raise FowtInputError(f"{name}: {value!r} is not allowed; use a finite number")


PAPER = Physics()
CORRECTED = Physics(
    name="corrected",
    wave_components=800,
    derivative_gain=0.0,
    **{switch: False for switch in QUIRK_SWITCHES},
)
PRESETS: dict[str, Physics] = {"paper": PAPER, "corrected": CORRECTED}


def preset(name: str, **overrides: object) -> Physics:
    """The preset called ``name`` (``paper`` or ``corrected``) with ``overrides`` applied."""
    try:
        base = PRESETS[name]
    except KeyError:
        raise FowtInputError(
            f"physics: unknown preset {name!r}; allowed: {', '.join(PRESETS)}"
        ) from None
    return base.replace(**overrides) if overrides else base


def effective_physics(physics: Physics, table_is_fine: bool) -> Physics:
    """The physics actually integrated with a rotor table (Q7).

    The paper's nearest-neighbour lookup is its behaviour only on the authors' fine grid; on a
    coarse table it would be an artefact of the table, so bilinear interpolation is used there.
    Every other setting is integrated as given.
    """
    if physics.nearest_lookup and not table_is_fine:
        return physics.replace(nearest_lookup=False)
    return physics

