"""Rotor aerodynamic tables C_p(TSR, pitch) and C_t(TSR, pitch) and their lookups (MODEL.md §5).

A table holds the power and thrust coefficients on a tip-speed-ratio grid (rows, TSR = ω_R·R/v,
dimensionless) times a blade-pitch grid (columns, degrees). Two file formats are read:

- ROSCO text (``Cp_Ct_Cq.*.txt``): ``#`` comment lines head the sections "Pitch angle vector"
  (one line, deg), "TSR vector" (one line), "Wind speed vector" (ignored), "Power coefficient",
  "Thrust coefficient" and "Torque coefficient" (ignored); each coefficient block has one row per
  TSR value and one column per pitch value.
- netCDF (the authors' AeroDyn table ``Betti_NREL_5MW.nc``, read with xarray): dimensions ``TSR_values`` and
  ``pitch_angles``, variables ``C_p`` and ``C_t`` over (TSR_values, pitch_angles) and the two grid
  variables, stored as float32. Every float32 is turned back into the short decimal the authors'
  text held (6 decimals, 2 for the pitch grid) by formatting and re-parsing it as float64.

A table file whose C_p exceeds Betz's limit 16/27 (beyond :data:`MAX_POWER_COEFFICIENT`) or whose
C_t leaves :data:`THRUST_COEFFICIENT_RANGE` anywhere in its grid is refused, naming the worst cell.

Two lookups: :func:`lookup_nearest`, the authors' nearest-neighbour rule, and
:func:`lookup_bilinear`, bilinear interpolation clamped to the grid.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from bisect import bisect_left, bisect_right
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fowt.errors import FowtInputError
from fowt.model.rotor_sources import (
    ALLOWED_SUFFIXES,
    BUNDLED_TABLES,
    DEFAULT_ROTOR_TABLE,
    ROTOR_SUFFIXES,
    RotorSource,
)

# The authors' grid is 0.1 deg x 0.063 TSR; nearest-neighbour lookup is only meaningful that fine.
FINE_PITCH_STEP_DEG = 0.2
FINE_TSR_STEP = 0.1
# Steps are differences of decimals, so allow for their rounding (e.g. 0.2 -> 0.20000000000000018).
_STEP_TOLERANCE = 1e-9

# ROSCO section headers (lower case, matched as substrings of the comment line).
_ROSCO_PITCH = "pitch angle vector"
_ROSCO_TSR = "tsr vector"
_ROSCO_CP = "power coefficient"
_ROSCO_CT = "thrust coefficient"

# netCDF layout of the authors' table, and the decimals their text held (MODEL.md §5).
_NC_TSR = "TSR_values"
_NC_PITCH = "pitch_angles"
_NC_CP = "C_p"
_NC_CT = "C_t"
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_NETCDF_SIGNATURES = (b"CDF\x01", b"CDF\x02", b"CDF\x05", _HDF5_SIGNATURE)
_COEFFICIENT_DECIMALS = 6
_TSR_DECIMALS = 6
_PITCH_DECIMALS = 2

#: Betz's limit: no rotor in an open stream extracts more than 16/27 of the wind's power.
BETZ_LIMIT = 16.0 / 27.0
#: The largest C_p a table file may hold: Betz's limit and a margin for a table's own rounding.
MAX_POWER_COEFFICIENT = 0.6
#: The C_t a table file may hold: momentum theory with Glauert's correction reaches about 2 in the
#: turbulent-wake state, so above 3 is absurd; strongly negative C_t is normal at high pitch and
#: high TSR (the bundled tables reach -5.0 and -2.8 there), so only below -10 is absurd.
THRUST_COEFFICIENT_RANGE = (-10.0, 3.0)


@dataclass(frozen=True)
class RotorTable:
    """C_p and C_t on a TSR x pitch grid; ``cp[i, j]`` belongs to ``(tsr[i], pitch_deg[j])``.

    The constructor copies the arrays to read-only, C-contiguous float64 (the table is shared,
    e.g. by the cache of :func:`default_rotor_table`) and validates them, raising
    :class:`FowtInputError` that names ``source``.
    """

    tsr: np.ndarray
    pitch_deg: np.ndarray
    cp: np.ndarray
    ct: np.ndarray
    source: str

    def __post_init__(self) -> None:
        for name in ("tsr", "pitch_deg", "cp", "ct"):
            values = np.array(getattr(self, name), dtype=np.float64, order="C", copy=True)
            values.setflags(write=False)
            object.__setattr__(self, name, values)
        self._validate()

    def _validate(self) -> None:
        for name, grid in (("TSR grid", self.tsr), ("pitch grid", self.pitch_deg)):
            _require_ascending_grid(self.source, name, grid)
        expected = (self.tsr.size, self.pitch_deg.size)
        for name, values in (("C_p", self.cp), ("C_t", self.ct)):
            if values.shape != expected:
                raise FowtInputError(
                    f"rotor table {self.source}: {name} has shape {values.shape}; "
                    f"allowed is (n_tsr, n_pitch) = {expected}"
                )
            if not np.isfinite(values).all():
                raise FowtInputError(
                    f"rotor table {self.source}: {name} has {np.count_nonzero(~np.isfinite(values))} "
                    "non-finite values; all values must be finite numbers"
                )

    @property
    def is_fine(self) -> bool:
        """True on a grid as fine as the authors' (:func:`grid_is_fine`)."""
        return grid_is_fine(self.tsr, self.pitch_deg)


def grid_is_fine(tsr: np.ndarray, pitch_deg: np.ndarray) -> bool:
    """True if every pitch step is <= 0.2 deg and every TSR step <= 0.1 (the authors' grid)."""
    return (
        float(np.diff(pitch_deg).max()) <= FINE_PITCH_STEP_DEG + _STEP_TOLERANCE
        and float(np.diff(tsr).max()) <= FINE_TSR_STEP + _STEP_TOLERANCE
    )


def read_rotor_grid(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """The (TSR, pitch in deg) grid of a table file, without reading its coefficients or xarray."""
    path = Path(path)
    if path.suffix.lower() == ".nc":
        _require_netcdf_signature(path)
        import netCDF4

        try:
            with netCDF4.Dataset(path) as dataset:
                tsr, pitch_deg = (_netcdf_values(dataset.variables[name]) for name in (_NC_TSR, _NC_PITCH))
        except (OSError, KeyError, RuntimeError) as exc:
            raise FowtInputError(f"rotor table {path}: no readable {_NC_TSR} and {_NC_PITCH} grids ({_one_line(exc)})") from exc
        return _text_decimals(tsr, _TSR_DECIMALS), _text_decimals(pitch_deg, _PITCH_DECIMALS) + 0.0
    sections = _rosco_sections(path.read_text(encoding="utf-8"), str(path))
    return _rosco_vector(sections, _ROSCO_TSR, str(path)), _rosco_vector(sections, _ROSCO_PITCH, str(path))


def _require_ascending_grid(source: str, name: str, grid: np.ndarray) -> None:
    if grid.ndim != 1 or grid.size < 2:
        raise FowtInputError(
            f"rotor table {source}: {name} has shape {grid.shape}; allowed is a 1-D grid of at least 2 values"
        )
    if not np.isfinite(grid).all():
        raise FowtInputError(f"rotor table {source}: {name} has non-finite values; all values must be finite")
    if not (np.diff(grid) > 0.0).all():
        raise FowtInputError(f"rotor table {source}: {name} is not strictly ascending; it must be")


def load_rotor_table(path: str | os.PathLike) -> RotorTable:
    """Read a rotor table, by suffix: ``.txt`` (ROSCO text) or ``.nc`` (netCDF, AeroDyn layout)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ROTOR_SUFFIXES:
        raise FowtInputError(f"rotor table {path}: unknown suffix {path.suffix!r}; allowed: {ALLOWED_SUFFIXES}")
    if not path.is_file():
        raise FowtInputError(f"rotor table {path}: file not found; give an existing {ALLOWED_SUFFIXES} file")
    if suffix == ".nc":
        return _check_coefficients(_read_netcdf(path))
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FowtInputError(f"rotor table {path}: cannot be read as text ({_one_line(exc)})") from exc
    return _check_coefficients(_parse_rosco_text(text, str(path)))


def _check_coefficients(table: RotorTable) -> RotorTable:
    """Refuse a table file holding a C_p beyond Betz's limit or an absurd C_t, naming the worst cell.

    Such a table is not a rotor's (coefficients in percent, C_p and C_t swapped, ...); the
    bundled tables hold none (tests/model/test_rotor.py).
    """
    low_ct, high_ct = THRUST_COEFFICIENT_RANGE
    for name, values, beyond, limit in (
        ("C_p", table.cp, table.cp > MAX_POWER_COEFFICIENT,
         f"no rotor exceeds Betz's limit 16/27 ≈ {BETZ_LIMIT:.3f}; allowed is C_p <= {MAX_POWER_COEFFICIENT:g}"),
        ("C_t", table.ct, (table.ct > high_ct) | (table.ct < low_ct),
         f"allowed is C_t from {low_ct:g} to {high_ct:g} (momentum theory gives at most about 2)"),
    ):
        count = int(np.count_nonzero(beyond))
        if count:
            excess = np.where(beyond, np.abs(values), -np.inf)
            i, j = np.unravel_index(int(np.argmax(excess)), values.shape)
            raise FowtInputError(
                f"rotor table {table.source}: {name} is {float(values[i, j]):g} at TSR {float(table.tsr[i]):g}, "
                f"pitch {float(table.pitch_deg[j]):g} deg ({count} of {values.size} cells beyond the limit); {limit}"
            )
    return table


@functools.cache
def bundled_rotor_table(name: str = DEFAULT_ROTOR_TABLE) -> RotorTable:
    """A table fowt ships (``aerodyn``, the default, or ``rosco``), checksum-checked and read once."""
    if name not in BUNDLED_TABLES:
        raise FowtInputError(f"rotor table {name!r}: no such bundled table; use one of {', '.join(BUNDLED_TABLES)}")
    source = RotorSource(name=name, path=None, sha256=BUNDLED_TABLES[name].sha256)
    return dataclasses.replace(load_rotor_table(source.file()), source=source.label)


def default_rotor_table() -> RotorTable:
    """The paper study's table: the bundled AeroDyn table (:data:`~fowt.model.rotor_sources.DEFAULT_ROTOR_TABLE`)."""
    return bundled_rotor_table(DEFAULT_ROTOR_TABLE)


def rotor_table(value: str | os.PathLike) -> RotorTable:
    """A bundled table by name, or a table file by path (a one-line error names the choices)."""
    source = RotorSource.resolve(value)
    return bundled_rotor_table(source.name) if source.name is not None else load_rotor_table(source.file())


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


# --- ROSCO text -------------------------------------------------------------------------------


def _parse_rosco_text(text: str, source: str) -> RotorTable:
    """Parse the ROSCO ``Cp_Ct_Cq`` text by its section headers; keep only C_p and C_t."""
    sections = _rosco_sections(text, source)
    pitch_deg = _rosco_vector(sections, _ROSCO_PITCH, source)
    tsr = _rosco_vector(sections, _ROSCO_TSR, source)
    cp = _rosco_block(sections, _ROSCO_CP, source, tsr.size, pitch_deg.size)
    ct = _rosco_block(sections, _ROSCO_CT, source, tsr.size, pitch_deg.size)
    return RotorTable(tsr=tsr, pitch_deg=pitch_deg, cp=cp, ct=ct, source=source)


def _rosco_sections(text: str, source: str) -> dict[str, tuple[str, list[tuple[int, str]]]]:
    """Map each known header keyword to (header text, [(line number, data line), ...])."""
    keywords = (_ROSCO_PITCH, _ROSCO_TSR, _ROSCO_CP, _ROSCO_CT)
    sections: dict[str, tuple[str, list[tuple[int, str]]]] = {}
    current: list[tuple[int, str]] | None = None
    for line_number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            header = stripped.lstrip("#").strip()
            keyword = next((k for k in keywords if k in header.lower()), None)
            if keyword in sections:
                raise FowtInputError(
                    f"rotor table {source} line {line_number}: second {header!r} section; allowed is one"
                )
            # Unknown sections (wind speed, torque, banners) collect into a discarded list.
            current = []
            if keyword is not None:
                sections[keyword] = (header, current)
        elif stripped and current is not None:
            current.append((line_number, stripped))
    return sections


def _rosco_section(
    sections: dict[str, tuple[str, list[tuple[int, str]]]], keyword: str, source: str
) -> list[tuple[int, str]]:
    if keyword not in sections:
        raise FowtInputError(
            f"rotor table {source}: no '# {keyword.capitalize()}' section; a ROSCO table needs "
            "'Pitch angle vector', 'TSR vector', 'Power coefficient' and 'Thrust coefficient'"
        )
    return sections[keyword][1]


def _rosco_row(line_number: int, line: str, source: str) -> list[float]:
    try:
        return [float(token) for token in line.split()]
    except ValueError as exc:
        raise FowtInputError(
            f"rotor table {source} line {line_number}: {_one_line(exc)}; allowed are numbers separated by spaces"
        ) from exc


def _rosco_vector(sections: dict[str, tuple[str, list[tuple[int, str]]]], keyword: str, source: str) -> np.ndarray:
    lines = _rosco_section(sections, keyword, source)
    header = sections[keyword][0]
    if len(lines) != 1:
        raise FowtInputError(
            f"rotor table {source}: section {header!r} has {len(lines)} data lines; allowed is exactly 1"
        )
    return np.array(_rosco_row(*lines[0], source), dtype=np.float64)


def _rosco_block(
    sections: dict[str, tuple[str, list[tuple[int, str]]]], keyword: str, source: str, n_tsr: int, n_pitch: int
) -> np.ndarray:
    lines = _rosco_section(sections, keyword, source)
    header = sections[keyword][0]
    if len(lines) != n_tsr:
        raise FowtInputError(
            f"rotor table {source}: section {header!r} has {len(lines)} rows; allowed is one per TSR value ({n_tsr})"
        )
    rows = [_rosco_row(line_number, line, source) for line_number, line in lines]
    for (line_number, _), row in zip(lines, rows):
        if len(row) != n_pitch:
            raise FowtInputError(
                f"rotor table {source} line {line_number}: {header!r} row has {len(row)} columns; "
                f"allowed is one per pitch value ({n_pitch})"
            )
    return np.array(rows, dtype=np.float64)


# --- netCDF -----------------------------------------------------------------------------------


def _read_netcdf(path: Path) -> RotorTable:
    """Read the AeroDyn-layout netCDF and recover the decimals of the authors' text.

    Read with netCDF4 itself: xarray's opener costs every job that loads a table 0.3 s more.
    """
    _require_netcdf_signature(path)
    try:
        import netCDF4

        with netCDF4.Dataset(path) as dataset:
            _require_netcdf_layout(dataset.variables, path)
            tsr, pitch_deg = (_netcdf_values(dataset.variables[name]) for name in (_NC_TSR, _NC_PITCH))
            cp, ct = (
                _netcdf_values(dataset.variables[name]).transpose(
                    [dataset.variables[name].dimensions.index(dim) for dim in (_NC_TSR, _NC_PITCH)]
                )
                for name in (_NC_CP, _NC_CT)
            )
    except FowtInputError:
        raise
    except (OSError, ValueError, RuntimeError, IndexError) as exc:
        # netCDF4 reports malformed files with these; keep the report to one line.
        raise FowtInputError(f"rotor table {path}: not a readable netCDF file ({_one_line(exc)})") from exc
    return RotorTable(
        tsr=_text_decimals(tsr, _TSR_DECIMALS),
        # + 0.0 turns the stored -0.0 pitch into +0.0.
        pitch_deg=_text_decimals(pitch_deg, _PITCH_DECIMALS) + 0.0,
        cp=_text_decimals(cp, _COEFFICIENT_DECIMALS),
        ct=_text_decimals(ct, _COEFFICIENT_DECIMALS),
        source=str(path),
    )


def _netcdf_values(variable: Any) -> np.ndarray:
    """A netCDF variable's values as CF decoding gives them (scale and offset applied, fill values NaN)."""
    return np.ma.filled(np.ma.asarray(variable[:], dtype=np.float64), np.nan)


def _require_netcdf_signature(path: Path) -> None:
    # Checked up front, so that a file of another kind is named as such rather than by HDF5's error.
    try:
        with path.open("rb") as stream:
            head = stream.read(len(_HDF5_SIGNATURE))
    except OSError as exc:
        raise FowtInputError(f"rotor table {path}: cannot be read ({_one_line(exc)})") from exc
    if not head.startswith(_NETCDF_SIGNATURES):
        raise FowtInputError(
            f"rotor table {path}: not a netCDF file (no netCDF-3 or HDF5 signature); "
            "allowed is a netCDF file with the AeroDyn layout"
        )


def _require_netcdf_layout(variables: Mapping[str, Any], path: Path) -> None:
    missing = [name for name in (_NC_CP, _NC_CT, _NC_TSR, _NC_PITCH) if name not in variables]
    if missing:
        raise FowtInputError(
            f"rotor table {path}: missing variable(s) {', '.join(missing)}; "
            f"needed are {_NC_CP}, {_NC_CT}, {_NC_TSR}, {_NC_PITCH}"
        )
    for name, dims in ((_NC_TSR, (_NC_TSR,)), (_NC_PITCH, (_NC_PITCH,))):
        if tuple(variables[name].dimensions) != dims:
            raise FowtInputError(
                f"rotor table {path}: variable {name} has dimensions {tuple(variables[name].dimensions)}; "
                f"allowed is {dims}"
            )
    for name in (_NC_CP, _NC_CT):
        dims = tuple(variables[name].dimensions)
        if set(dims) != {_NC_TSR, _NC_PITCH} or len(dims) != 2:
            raise FowtInputError(
                f"rotor table {path}: variable {name} has dimensions {dims}; allowed is ({_NC_TSR}, {_NC_PITCH})"
            )


def _text_decimals(values: np.ndarray, decimals: int) -> np.ndarray:
    """float64(f"{x:.{decimals}f}") for each value: the decimal the authors' text held (MODEL.md §5).

    That decimal is N / 10^d with N the integer nearest x · 10^d, and parsing it gives the double
    nearest N / 10^d, which IEEE division of the exact integer N by the exact 10^d also gives. So
    N = rint(x · 10^d) and one division per value, except where the rounded product lies so near a
    half-integer that its own rounding could have moved N: those values go through the text.
    """
    array = np.asarray(values, dtype=np.float64)
    scaled = array * 10.0**decimals
    nearest = np.rint(scaled)
    result = nearest / 10.0**decimals
    with np.errstate(invalid="ignore"):  # inf and nan go through the text below
        doubtful = np.abs(np.abs(scaled - nearest) - 0.5) <= 4 * np.spacing(np.abs(scaled))
    doubtful |= ~np.isfinite(scaled) | (np.abs(scaled) >= 2.0**52)
    result[doubtful] = [_text_decimal(value, decimals) for value in array[doubtful].tolist()]
    return result


def _text_decimal(value: float, decimals: int) -> float:
    """float(f"{value:.{decimals}f}"): the obvious, slow definition of :func:`_text_decimals`."""
    return float(f"{value:.{decimals}f}")


# --- lookups ----------------------------------------------------------------------------------


def _nearest_index(grid: Sequence[float], value: float) -> int:
    """The authors' rule: bisect_left, then step down unless the upper neighbour is as close."""
    idx = bisect_left(grid, value)
    if idx > 0 and (idx == len(grid) or abs(value - grid[idx - 1]) < abs(value - grid[idx])):
        idx -= 1
    return idx


def lookup_nearest(table: RotorTable, tsr: float, pitch_deg: float) -> tuple[float, float]:
    """(C_p, C_t) at the nearest grid node; ties go to the upper node, outside points clamp.

    Plain-Python reference of MODEL.md §5: for each axis idx = bisect_left(grid, value), and
    idx -= 1 if idx > 0 and (idx == len(grid) or |value - grid[idx-1]| < |value - grid[idx]|).
    """
    tsr_idx = _nearest_index(table.tsr.tolist(), tsr)
    pitch_idx = _nearest_index(table.pitch_deg.tolist(), pitch_deg)
    return float(table.cp[tsr_idx, pitch_idx]), float(table.ct[tsr_idx, pitch_idx])


def _cell(grid: Sequence[float], value: float) -> tuple[int, float]:
    """(i, t) with grid[i] <= value <= grid[i+1], i in [0, n-2], t = (value - grid[i]) / step."""
    value = min(max(value, grid[0]), grid[-1])
    idx = min(bisect_right(grid, value) - 1, len(grid) - 2)
    return idx, (value - grid[idx]) / (grid[idx + 1] - grid[idx])


def lookup_bilinear(table: RotorTable, tsr: float, pitch_deg: float) -> tuple[float, float]:
    """(C_p, C_t) by bilinear interpolation, the point clamped into the grid first.

    C = (1-t)(1-u)·C[i,j] + t(1-u)·C[i+1,j] + (1-t)u·C[i,j+1] + tu·C[i+1,j+1], with t and u the
    fractional positions in the TSR and pitch cells. The weight form returns nodes exactly.
    """
    i, t = _cell(table.tsr.tolist(), tsr)
    j, u = _cell(table.pitch_deg.tolist(), pitch_deg)

    def interpolate(values: np.ndarray) -> float:
        return float(
            (1.0 - t) * (1.0 - u) * values[i, j]
            + t * (1.0 - u) * values[i + 1, j]
            + (1.0 - t) * u * values[i, j + 1]
            + t * u * values[i + 1, j + 1]
        )

    return interpolate(table.cp), interpolate(table.ct)
