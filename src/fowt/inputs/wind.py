"""Hub-height wind: IEC 61400-1 ed. 3 normal turbulence, spectral synthesis, file readers, hold.

Turbulence (MODEL.md §8, IEC 61400-1 ed. 3 §6.3 and Annex B, TurbSim conventions):

    σ1 = I_ref (0.75 V + 5.6)            (m/s; I_ref = 0.16 | 0.14 | 0.12 for class A | B | C)
    Λ1 = 0.7 min(z_hub, 60 m)            (m)

- ``IECVKM`` (isotropic von Kármán): σ_u = σ_v = σ1, L = 3.5 Λ1 for both components;
- ``IECKAI`` (Kaimal): σ_u = σ1, σ_v = 0.8 σ1, L_u = 8.1 Λ1, L_v = 2.7 Λ1.

Synthesis (:func:`synthesize_components`). A record of N samples at Δt has the FFT grid
f_k = k Δf, Δf = 1/(N Δt), k = 1 .. N//2. Each component c ∈ {u, v} gets the Fourier coefficients

    X_k = (N/2) √(S_c(f_k) Δf) (a_k + i b_k),    a_k, b_k ~ N(0, 1),

so that x = irfft(X) has variance S_c(f_k) Δf in bin k. The DC coefficient is zero (zero-mean
record). For even N the Nyquist coefficient is real, √2 (N/2) √(S_c Δf) a_k, because that bin holds
half a bin's width of a one-sided spectrum; its b_k is drawn but unused. The record misses the
variance below Δf/2 and above the Nyquist frequency, so, like TurbSim, each component is then
rescaled to the exact target standard deviation (its mean stays exactly zero); records of any length
are then comparable.

Draw order: one call ``rng.standard_normal((2, 2, N // 2))`` indexed (component u|v, real|imag,
bin k = 1 .. N//2), i.e. all u real parts, all u imaginary parts, all v real parts, all v imaginary
parts. Exactly 4 (N // 2) normals are consumed, whatever the model, so a series depends only on the
generator's state (never on NumPy's global state), and both models share the same random phases.
"""

from __future__ import annotations

import functools
import math
import os
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fowt.errors import FowtInputError
from fowt.inputs.environment import TURBULENCE_CLASSES, WIND_MODELS
from fowt.inputs.turbsim import BTS_MEMORY_BUDGET_BYTES, BtsAverage, read_bts_wind

IEC_REFERENCE_INTENSITY: dict[str, float] = {"A": 0.16, "B": 0.14, "C": 0.12}
# TurbSim/IEC rounded constants; the exact von Kármán values are 70.780... and 8/3 of it.
VON_KARMAN_DENOMINATOR = 70.8
VON_KARMAN_V_NUMERATOR = 188.4
VON_KARMAN_LENGTH_FACTOR = 3.5
KAIMAL_LENGTH_FACTORS: dict[str, float] = {"u": 8.1, "v": 2.7}
KAIMAL_SIGMA_FACTORS: dict[str, float] = {"u": 1.0, "v": 0.8}
COMPONENTS: tuple[str, ...] = ("u", "v")

WIND_FILE_SUFFIXES: tuple[str, ...] = (".hh", ".npy", ".csv", ".txt", ".bts")
TIME_UNIFORMITY_REL = 1e-6
_COMMENT_PREFIXES = ("!", "#")
_FIELD_SEPARATORS = re.compile(r"[,;\s]+")


def _positive(name: str, value: float, unit: str) -> float:
    """``value`` as a float, or an input error unless it is a positive finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise FowtInputError(f"{name}: {value!r} is not allowed; use a positive, finite number of {unit}")
    if not math.isfinite(value) or value <= 0:
        raise FowtInputError(f"{name}: {value!r} is not allowed; use a positive, finite number of {unit}")
    return float(value)


def _choice(name: str, value: str, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise FowtInputError(f"{name}: {value!r} is not allowed; use one of {', '.join(allowed)}")
    return value


def _count(name: str, value: int, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise FowtInputError(f"{name}: {value!r} is not allowed; use an integer >= {minimum}")
    return int(value)


def _frequencies(frequencies_hz: np.ndarray) -> np.ndarray:
    f = np.asarray(frequencies_hz, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise FowtInputError("frequencies_hz: values are not allowed; use finite frequencies >= 0 Hz")
    return f


def iec_reference_intensity(turbulence_class: str) -> float:
    """I_ref of IEC 61400-1 ed. 3: 0.16 (A), 0.14 (B), 0.12 (C)."""
    return IEC_REFERENCE_INTENSITY[_choice("turbulence_class", turbulence_class, TURBULENCE_CLASSES)]


def iec_sigma1_mps(mean_speed_mps: float, turbulence_class: str) -> float:
    """Normal turbulence model σ1 = I_ref (0.75 V + 5.6) in m/s (V, hub mean speed, in m/s)."""
    mean_speed_mps = _positive("mean_speed_mps", mean_speed_mps, "m/s")
    return iec_reference_intensity(turbulence_class) * (0.75 * mean_speed_mps + 5.6)


def turbulence_scale_m(hub_height_m: float) -> float:
    """Longitudinal turbulence scale parameter Λ1 = 0.7 min(z_hub, 60 m), in m."""
    return 0.7 * min(_positive("hub_height_m", hub_height_m, "m"), 60.0)


def von_karman_psd(
    frequencies_hz: np.ndarray, mean_speed_mps: float, sigma_mps: float, length_m: float, component: str
) -> np.ndarray:
    """One-sided von Kármán spectrum in m²/s²/Hz, with x = f L / V (f in Hz, L in m, V in m/s):

    S_u(f) = 4 σ² (L/V) / [1 + 70.8 x²]^(5/6),
    S_v(f) = 4 σ² (L/V) [1 + 188.4 (2x)²] / [1 + 70.8 (2x)²]^(11/6).
    """
    f = _frequencies(frequencies_hz)
    speed = _positive("mean_speed_mps", mean_speed_mps, "m/s")
    sigma = _positive("sigma_mps", sigma_mps, "m/s")
    length = _positive("length_m", length_m, "m")
    _choice("component", component, COMPONENTS)
    x = f * length / speed
    scale = 4.0 * sigma**2 * length / speed
    if component == "u":
        return scale / (1.0 + VON_KARMAN_DENOMINATOR * x**2) ** (5.0 / 6.0)
    x2 = (2.0 * x) ** 2
    return scale * (1.0 + VON_KARMAN_V_NUMERATOR * x2) / (1.0 + VON_KARMAN_DENOMINATOR * x2) ** (11.0 / 6.0)


def kaimal_psd(frequencies_hz: np.ndarray, mean_speed_mps: float, sigma_mps: float, length_m: float) -> np.ndarray:
    """One-sided Kaimal spectrum S(f) = 4 σ² (L/V) / (1 + 6 f L/V)^(5/3) in m²/s²/Hz."""
    f = _frequencies(frequencies_hz)
    speed = _positive("mean_speed_mps", mean_speed_mps, "m/s")
    sigma = _positive("sigma_mps", sigma_mps, "m/s")
    length = _positive("length_m", length_m, "m")
    return 4.0 * sigma**2 * (length / speed) / (1.0 + 6.0 * f * length / speed) ** (5.0 / 3.0)


def turbulence_parameters(
    mean_speed_mps: float, model: str = "IECVKM", turbulence_class: str = "B", hub_height_m: float = 90.0
) -> dict[str, tuple[float, float]]:
    """Standard deviation (m/s) and length scale (m) of each component: {"u": (σ_u, L_u), "v": (σ_v, L_v)}."""
    sigma1 = iec_sigma1_mps(mean_speed_mps, turbulence_class)
    scale = turbulence_scale_m(hub_height_m)
    if _choice("model", model, WIND_MODELS) == "IECVKM":
        return {c: (sigma1, VON_KARMAN_LENGTH_FACTOR * scale) for c in COMPONENTS}
    return {c: (KAIMAL_SIGMA_FACTORS[c] * sigma1, KAIMAL_LENGTH_FACTORS[c] * scale) for c in COMPONENTS}


def target_psd(
    frequencies_hz: np.ndarray,
    mean_speed_mps: float,
    component: str,
    model: str = "IECVKM",
    turbulence_class: str = "B",
    hub_height_m: float = 90.0,
) -> np.ndarray:
    """One-sided spectrum (m²/s²/Hz) of component ``component`` of ``model`` at the hub."""
    sigma, length = turbulence_parameters(mean_speed_mps, model, turbulence_class, hub_height_m)[
        _choice("component", component, COMPONENTS)
    ]
    if model == "IECVKM":
        return von_karman_psd(frequencies_hz, mean_speed_mps, sigma, length, component)
    return kaimal_psd(frequencies_hz, mean_speed_mps, sigma, length)


@functools.lru_cache(maxsize=8)
def _coefficient_amplitudes(
    mean_speed_mps: float, n_samples: int, dt_s: float, model: str, turbulence_class: str, hub_height_m: float
) -> np.ndarray:
    """(N/2) √(S_c(f_k) Δf) for c = u, v and k = 1 .. N//2, shape (2, N//2), read-only.

    The same for every trial of a study, so computed once per process.
    """
    n_bins = n_samples // 2
    df_hz = 1.0 / (n_samples * dt_s)
    f_hz = df_hz * np.arange(1, n_bins + 1)
    psd = np.stack([target_psd(f_hz, mean_speed_mps, c, model, turbulence_class, hub_height_m) for c in COMPONENTS])
    amplitude = 0.5 * n_samples * np.sqrt(psd * df_hz)
    amplitude.flags.writeable = False
    return amplitude


def wind_normal_count(n_samples: int) -> int:
    """How many standard normals one record of ``n_samples`` draws: 4 (N // 2) (module docstring)."""
    return len(COMPONENTS) * 2 * (_count("n_samples", n_samples, 2) // 2)


def synthesize_components(
    mean_speed_mps: float,
    n_samples: int,
    dt_s: float,
    rng: np.random.Generator,
    model: str = "IECVKM",
    turbulence_class: str = "B",
    hub_height_m: float = 90.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Zero-mean Gaussian turbulence (u, v) in m/s at the hub, each of std exactly σ_u, σ_v.

    Spectral synthesis on the record's FFT grid; see the module docstring for the coefficients,
    the rescaling and the draw order from ``rng``.
    """
    n_samples = _count("n_samples", n_samples, 2)
    if not isinstance(rng, np.random.Generator):
        raise FowtInputError(f"rng: {type(rng).__name__} is not allowed; use a numpy.random.Generator")
    normals = rng.standard_normal(wind_normal_count(n_samples))
    return components_from_normals(mean_speed_mps, n_samples, dt_s, normals, model, turbulence_class, hub_height_m)


def components_from_normals(
    mean_speed_mps: float,
    n_samples: int,
    dt_s: float,
    normals: np.ndarray,
    model: str = "IECVKM",
    turbulence_class: str = "B",
    hub_height_m: float = 90.0,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`synthesize_components` from its standard normals, given in the draw order of the module
    docstring (:func:`wind_normal_count` of them): a record as a deterministic function of them."""
    n_samples = _count("n_samples", n_samples, 2)
    dt_s = _positive("dt_s", dt_s, "seconds")
    parameters = turbulence_parameters(mean_speed_mps, model, turbulence_class, hub_height_m)
    n_bins = n_samples // 2
    normals = np.asarray(normals, dtype=np.float64)
    if normals.shape != (wind_normal_count(n_samples),):
        raise FowtInputError(
            f"wind normals: shape {normals.shape} is not allowed; a record of {n_samples} samples takes "
            f"{wind_normal_count(n_samples)}"
        )
    normals = normals.reshape(len(COMPONENTS), 2, n_bins)
    amplitude = _coefficient_amplitudes(
        float(mean_speed_mps), n_samples, dt_s, model, turbulence_class, float(hub_height_m)
    )
    coefficients = np.zeros((len(COMPONENTS), n_bins + 1), dtype=complex)
    coefficients.real[:, 1:] = amplitude * normals[:, 0]
    coefficients.imag[:, 1:] = amplitude * normals[:, 1]
    if n_samples % 2 == 0:
        coefficients[:, -1] = math.sqrt(2.0) * amplitude[:, -1] * normals[:, 0, -1]
    # SciPy's pocketfft gives NumPy's bits (tests/inputs/test_wind.py checks it) and transforms a
    # study's odd record length (n_steps + 1 = 40001 = 13 · 17 · 181) about 1.5 times as fast;
    # imported here, since importing it (0.2 s) would slow every command that only reads results.
    import scipy.fft

    series = scipy.fft.irfft(coefficients, n=n_samples, axis=1)
    sigma = np.array([parameters[c][0] for c in COMPONENTS])
    series *= (sigma / series.std(axis=1))[:, np.newaxis]
    return series[0], series[1]


def synthesize_hub_wind(
    mean_speed_mps: float,
    n_samples: int,
    dt_s: float,
    rng: np.random.Generator,
    model: str = "IECVKM",
    turbulence_class: str = "B",
    hub_height_m: float = 90.0,
) -> np.ndarray:
    """Horizontal hub speed √((V + u)² + v²) in m/s, shape (n_samples,), sample i at t = i dt_s.

    Its mean is V + σ_v²/(2V) + O(σ⁴/V³), slightly above V, as TurbSim's HorSpd is.
    """
    u, v = synthesize_components(mean_speed_mps, n_samples, dt_s, rng, model, turbulence_class, hub_height_m)
    return np.hypot(float(mean_speed_mps) + u, v)


def hub_wind_from_normals(
    mean_speed_mps: float,
    n_samples: int,
    dt_s: float,
    normals: np.ndarray,
    model: str = "IECVKM",
    turbulence_class: str = "B",
    hub_height_m: float = 90.0,
) -> np.ndarray:
    """:func:`synthesize_hub_wind` from the record's standard normals (:func:`components_from_normals`)."""
    u, v = components_from_normals(mean_speed_mps, n_samples, dt_s, normals, model, turbulence_class, hub_height_m)
    return np.hypot(float(mean_speed_mps) + u, v)


def _text_table(path: Path, max_header_lines: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Numeric rows of a text file and their 1-based line numbers.

    Blank lines and lines starting with ``!`` or ``#`` are skipped anywhere; up to
    ``max_header_lines`` (None: any number of) non-numeric lines are allowed before the first
    numeric row; after it, every line must be numeric with the first row's column count.
    """
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise FowtInputError(f"wind file {path}: cannot be read as text ({type(error).__name__})") from None
    rows: list[list[float]] = []
    line_numbers: list[int] = []
    header_lines = 0
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith(_COMMENT_PREFIXES):
            continue
        try:
            row = [float(field) for field in _FIELD_SEPARATORS.split(text)]
        except ValueError:
            if rows:
                raise FowtInputError(f"wind file {path}: line {number} is not numeric: {text[:40]!r}") from None
            header_lines += 1
            if max_header_lines is not None and header_lines > max_header_lines:
                raise FowtInputError(
                    f"wind file {path}: line {number} is not numeric; at most {max_header_lines} header line is allowed"
                ) from None
            continue
        if rows and len(row) != len(rows[0]):
            raise FowtInputError(
                f"wind file {path}: line {number} has {len(row)} columns, expected {len(rows[0])} "
                f"like line {line_numbers[0]}"
            )
        rows.append(row)
        line_numbers.append(number)
    if not rows:
        raise FowtInputError(f"wind file {path}: no numeric data rows; expected a wind speed series")
    return np.array(rows, dtype=float), np.array(line_numbers)


def _npy_speeds(path: Path) -> np.ndarray:
    # Mapped, not read: a header claiming more samples than the file holds fails here, before any
    # allocation, and the claimed size is checked against the budget before the copy.
    try:
        array = np.load(path, allow_pickle=False, mmap_mode="r")
    except (OSError, ValueError, EOFError) as error:
        raise FowtInputError(f"wind file {path}: not a readable .npy array, or shorter than its header says "
                             f"({type(error).__name__})") from None
    if isinstance(array, np.ndarray) and array.size * 8 > BTS_MEMORY_BUDGET_BYTES:
        raise FowtInputError(f"wind file {path}: holds {array.size} samples ({array.size * 8 / 2**30:.3g} GiB as float64); "
                             f"at most {BTS_MEMORY_BUDGET_BYTES / 2**30:g} GiB of wind is read")
    if not isinstance(array, np.ndarray) or array.dtype.kind not in "fiu":
        kind = array.dtype if isinstance(array, np.ndarray) else type(array).__name__
        raise FowtInputError(f"wind file {path}: holds {kind}; expected a 1-D array of real speeds (m/s)")
    if array.ndim != 1:
        raise FowtInputError(f"wind file {path}: has shape {array.shape}; expected a 1-D array of speeds (m/s)")
    return array.astype(float)


def _check_finite(values: np.ndarray, what: str, path: Path, locate: Callable[[int], str]) -> None:
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise FowtInputError(
            f"wind file {path}: {what} at {locate(bad[0])} is {float(values[bad[0]]):.10g}; values must be finite"
        )


def _check_speeds(speed_mps: np.ndarray, path: Path, locate: Callable[[int], str]) -> np.ndarray:
    if speed_mps.size == 0:
        raise FowtInputError(f"wind file {path}: the series is empty; expected at least one speed")
    _check_finite(speed_mps, "speed", path, locate)
    negative = np.flatnonzero(speed_mps < 0)
    if negative.size:
        raise FowtInputError(
            f"wind file {path}: speed at {locate(negative[0])} is {float(speed_mps[negative[0]]):.10g} m/s; "
            "speeds must be >= 0"
        )
    return np.ascontiguousarray(speed_mps, dtype=np.float64)


def _time_step_s(time_s: np.ndarray, path: Path, locate: Callable[[int], str]) -> float:
    """The uniform step of a time column (s), uniform to TIME_UNIFORMITY_REL, or an input error."""
    _check_finite(time_s, "time", path, locate)
    if time_s.size < 2:
        raise FowtInputError(f"wind file {path}: one time row gives no time step; expected at least 2 rows")
    step_s = (time_s[-1] - time_s[0]) / (time_s.size - 1)
    deviation = np.abs(np.diff(time_s) - step_s)
    worst = int(np.argmax(deviation))
    if step_s <= 0 or deviation[worst] > TIME_UNIFORMITY_REL * step_s:
        raise FowtInputError(
            f"wind file {path}: time is not uniformly increasing at {locate(worst + 1)} "
            f"(step {float(time_s[worst + 1] - time_s[worst]):.10g} s, mean step {float(step_s):.10g} s)"
        )
    return float(step_s)


def _resolve_dt(file_dt_s: float | None, dt_s: float | None, path: Path, dt_name: str) -> float:
    if file_dt_s is None:
        if dt_s is None:
            raise FowtInputError(f"wind file {path}: has no time column; give {dt_name} (the sample spacing in s)")
        return dt_s
    if dt_s is not None and abs(dt_s - file_dt_s) > TIME_UNIFORMITY_REL * file_dt_s:
        raise FowtInputError(
            f"wind file {path}: time step {float(file_dt_s):.10g} s disagrees with {dt_name} {float(dt_s):.10g} s"
        )
    return file_dt_s


def read_wind_series(
    path: str | os.PathLike[str],
    dt_s: float | None = None,
    bts_average: BtsAverage = "hub",
    *,
    dt_name: str = "dt_s",
) -> tuple[np.ndarray, float]:
    """Hub wind speed (m/s, float64, sample i at t = i dt) and its sample spacing dt (s) from a file.

    - ``.hh`` (TurbSim/AeroDyn hub-height): ``!`` header lines, then columns Time, HorSpd, WndDir, …;
      the speed is HorSpd (column 2), dt comes from Time;
    - ``.bts`` (TurbSim full-field binary): the u-component at the hub point, or averaged over the
      rotor disk with ``bts_average="disk"`` (:mod:`fowt.inputs.turbsim`); dt comes from the file;
    - ``.npy``: a 1-D real array of speeds; ``dt_s`` is required;
    - ``.csv``/``.txt``: one column (speed; ``dt_s`` required) or two (time, speed), comma, semicolon
      or whitespace separated, with at most one header line.

    The first sample is taken as t = 0 whatever the file's first time. ``dt_s``, when given for a file
    with a time column, must agree with it to 1e-6 relative. ``dt_name`` is what the messages call
    ``dt_s`` (the caller's name for it, e.g. ``--wind-dt``).
    """
    path = Path(path)
    if dt_s is not None:
        try:
            dt_s = _positive(dt_name, dt_s, "seconds")
        except FowtInputError as error:
            raise FowtInputError(f"wind file {path}: {error}") from None
    suffix = path.suffix.lower()
    if suffix not in WIND_FILE_SUFFIXES:
        allowed = ", ".join(WIND_FILE_SUFFIXES)
        raise FowtInputError(f"wind file {path}: suffix {suffix!r} is not allowed; use one of {allowed}")
    if not path.is_file():
        raise FowtInputError(f"wind file {path}: does not exist or is not a file")
    if suffix == ".npy":
        speed = _check_speeds(_npy_speeds(path), path, lambda i: f"index {i}")
        return speed, _resolve_dt(None, dt_s, path, dt_name)
    if suffix == ".bts":
        speed, file_dt_s = read_bts_wind(path, bts_average)
        return _check_speeds(speed, path, lambda i: f"time step {i}"), _resolve_dt(file_dt_s, dt_s, path, dt_name)
    table, line_numbers = _text_table(path, max_header_lines=None if suffix == ".hh" else 1)
    locate = lambda i: f"line {line_numbers[i]}"  # noqa: E731
    n_columns = table.shape[1]
    if suffix == ".hh" and n_columns < 2:
        raise FowtInputError(f"wind file {path}: has {n_columns} column; expected Time, HorSpd, ... (>= 2 columns)")
    if suffix != ".hh" and n_columns > 2:
        raise FowtInputError(f"wind file {path}: has {n_columns} columns; expected 1 (speed) or 2 (time, speed)")
    speed = _check_speeds(table[:, 0] if n_columns == 1 else table[:, 1], path, locate)
    file_dt_s = None if n_columns == 1 else _time_step_s(table[:, 0], path, locate)
    return speed, _resolve_dt(file_dt_s, dt_s, path, dt_name)


def hold_on_steps(
    speed_mps: np.ndarray, series_dt_s: float, step_dt_s: float, n_values: int, source: str
) -> np.ndarray:
    """Zero-order hold: the speed in force at each step start t_i = i step_dt_s, i = 0 .. n_values-1.

    Value i is sample floor(t_i / series_dt_s + 1e-9) (the 1e-9 keeps t_i that fall on a sample
    from rounding down to the previous one). An input error naming ``source`` if the series is
    too short.
    """
    speed = np.asarray(speed_mps, dtype=float)
    if speed.ndim != 1 or speed.size == 0:
        raise FowtInputError(f"{source}: wind series of shape {speed.shape} is not allowed; use a non-empty 1-D array")
    try:
        series_dt_s = _positive("series_dt_s", series_dt_s, "seconds")
        step_dt_s = _positive("step_dt_s", step_dt_s, "seconds")
        n_values = _count("n_values", n_values, 1)
    except FowtInputError as error:
        raise FowtInputError(f"{source}: {error}") from None
    index = np.floor(np.arange(n_values) * step_dt_s / series_dt_s + 1e-9).astype(np.int64)
    needed = int(index[-1]) + 1
    if needed > speed.size:
        raise FowtInputError(
            f"{source}: wind series has {speed.size} samples at {series_dt_s!r} s; "
            f"{n_values} steps of {step_dt_s!r} s need at least {needed}"
        )
    return speed[index]
