"""The environment (wind and sea) and the time grid of a run, validated at construction."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from .errors import FowtInputError

WindModel = Literal["IECVKM", "IECKAI"]
WIND_MODELS: tuple[str, ...] = ("IECVKM", "IECKAI")
TURBULENCE_CLASSES: tuple[str, ...] = ("A", "B", "C")


def _positive(name: str, value: float, unit: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise FowtInputError(f"{name}: {value!r} is not allowed; use a positive, finite number of {unit}")


@dataclass(frozen=True)
class RunSettings:
    """Time grid: simulate ``duration_s`` at step ``dt_s``, keep every ``output_dt_s`` after ``spin_up_s``."""

    duration_s: float = 2000.0
    spin_up_s: float = 500.0
    dt_s: float = 0.05
    output_dt_s: float = 0.5

    def __post_init__(self) -> None:
        _positive("duration", self.duration_s, "seconds")
        _positive("dt", self.dt_s, "seconds")
        _positive("output_dt", self.output_dt_s, "seconds")
        if isinstance(self.spin_up_s, bool) or not math.isfinite(self.spin_up_s) or self.spin_up_s < 0:
            raise FowtInputError(f"spin_up: {self.spin_up_s!r} is not allowed; use a finite number of seconds >= 0")
        if self.spin_up_s >= self.duration_s:
            raise FowtInputError(
                f"spin_up: {self.spin_up_s!r} s is not allowed; it must be shorter than the duration ({self.duration_s!r} s)"
            )
        for name, value in (("duration", self.duration_s), ("spin_up", self.spin_up_s), ("output_dt", self.output_dt_s)):
            steps = value / self.dt_s
            if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
                raise FowtInputError(
                    f"{name}: {value!r} s is not allowed; it must be a whole number of steps of dt = {self.dt_s!r} s"
                )
        if (self.duration_s - self.spin_up_s) / self.output_dt_s > 10_000_000:
            raise FowtInputError("output_dt: too many output samples; use a larger output_dt")

    @property
    def n_steps(self) -> int:
        return round(self.duration_s / self.dt_s)

    @property
    def spin_up_steps(self) -> int:
        return round(self.spin_up_s / self.dt_s)

    @property
    def output_stride(self) -> int:
        return round(self.output_dt_s / self.dt_s)

    @property
    def n_outputs(self) -> int:
        return (self.n_steps - self.spin_up_steps) // self.output_stride + 1


@dataclass(frozen=True)
class Environment:
    """Mean hub wind, IEC turbulence and the sea state's reference wind."""

    mean_wind_mps: float = 20.0
    wind_model: WindModel = "IECVKM"
    turbulence_class: str = "B"
    hub_height_m: float = 90.0
    wave_reference_wind_mps: float | None = None

    def __post_init__(self) -> None:
        _positive("mean_wind", self.mean_wind_mps, "m/s")
        _positive("hub_height", self.hub_height_m, "m")
        if self.wind_model not in WIND_MODELS:
            raise FowtInputError(f"wind_model: {self.wind_model!r} is not allowed; use one of {', '.join(WIND_MODELS)}")
        if self.turbulence_class not in TURBULENCE_CLASSES:
            raise FowtInputError(
                f"turbulence_class: {self.turbulence_class!r} is not allowed; use one of {', '.join(TURBULENCE_CLASSES)}"
            )
        if self.wave_reference_wind_mps is not None:
            _positive("wave_reference_wind", self.wave_reference_wind_mps, "m/s")

    @property
    def wave_wind_mps(self) -> float:
        """U_19.5 of the wave spectrum: the hub mean unless set (D6)."""
        return self.mean_wind_mps if self.wave_reference_wind_mps is None else self.wave_reference_wind_mps
