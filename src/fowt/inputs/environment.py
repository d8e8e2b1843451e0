"""The environment of a study (mean wind, turbulence, the sea's reference wind), validated at construction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from fowt.errors import FowtInputError
from fowt.model.run import positive

WindModel = Literal["IECVKM", "IECKAI"]
WIND_MODELS: tuple[str, ...] = ("IECVKM", "IECKAI")
TURBULENCE_CLASSES: tuple[str, ...] = ("A", "B", "C")


@dataclass(frozen=True)
class Environment:
    """Mean hub wind, IEC turbulence and the sea state's reference wind."""

    mean_wind_mps: float = 20.0
    wind_model: WindModel = "IECVKM"
    turbulence_class: str = "B"
    hub_height_m: float = 90.0
    wave_reference_wind_mps: float | None = None

    def __post_init__(self) -> None:
        positive("mean_wind", self.mean_wind_mps, "m/s")
        positive("hub_height", self.hub_height_m, "m")
        if self.wind_model not in WIND_MODELS:
            raise FowtInputError(f"wind_model: {self.wind_model!r} is not allowed; use one of {', '.join(WIND_MODELS)}")
        if self.turbulence_class not in TURBULENCE_CLASSES:
            raise FowtInputError(
                f"turbulence_class: {self.turbulence_class!r} is not allowed; use one of {', '.join(TURBULENCE_CLASSES)}"
            )
        if self.wave_reference_wind_mps is not None:
            positive("wave_reference_wind", self.wave_reference_wind_mps, "m/s")

    @property
    def wave_wind_mps(self) -> float:
        """U_19.5 of the wave spectrum: the hub mean unless set (D6)."""
        return self.mean_wind_mps if self.wave_reference_wind_mps is None else self.wave_reference_wind_mps
