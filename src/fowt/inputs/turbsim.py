"""TurbSim full-field binary wind (``.bts``): the hub point's or the rotor disk's u-component series.

A ``.bts`` file holds the three velocity components on a y–z grid normal to the mean wind
(y centred on the hub, z upward from the grid's bottom) at time steps dt, quantised to 16 bits
per component. It is read with the OpenFAST project's own reader,
``openfast_io.turbsim_file.TurbSimFile`` (the ``openfast`` extra: ``pip install 'fowt[openfast]'``),
once fowt has checked the header's sizes against the file's own size and a memory budget
(:data:`BTS_MEMORY_BUDGET_BYTES`): that reader allocates what the header claims.

The reduced model takes one wind speed per time (MODEL.md §8), so the field becomes one series:

- ``hub`` (default): u(t) at the grid point nearest to (y = 0, z = HubHt), HubHt being the hub
  height TurbSim writes into the header. TurbSim centres its grid on the hub, so with an odd
  number of points per side that point is the hub itself. The tower points of the file are not
  used.
- ``disk``: the plain mean of u(t) over the grid points inside the rotor disk,
  y² + (z − HubHt)² ≤ R², R = 63 m (NREL 5MW), a rotor-equivalent speed without weighting.

Sample k is the wind at t = k·dt, dt the file's own step (stored in single precision, rounded to
1e-8 s), as for a ``.hh`` file. Unlike the ``.hh`` HorSpd column, the series is the u-component
along the mean wind, not √(u² + v²); for a turbulent field the two differ by ~σ_v²/(2 Ū).
"""

from __future__ import annotations

import struct
import warnings
from pathlib import Path
from typing import Literal

import numpy as np

from fowt.errors import FowtInputError
from fowt.model.constants import ROTOR_RADIUS_M

BtsAverage = Literal["hub", "disk"]
BTS_AVERAGES: tuple[str, ...] = ("hub", "disk")
#: File identifiers TurbSim writes: 7 (ordinary) and 8 (periodic).
BTS_IDENTIFIERS: tuple[int, ...] = (7, 8)
#: Bytes before the header's description text: ID (int16), nz, ny, nTwr, nt (int32), dz, dy, dt,
#: uHub, zHub, zBottom and three (scale, offset) pairs (float32), the text's length (int32).
_FIXED_HEADER_BYTES = 2 + 4 * 4 + 6 * 4 + 6 * 4 + 4
#: The most memory (bytes) a file's field may take once read: openfast_io holds every component of
#: every grid and tower point as float64 (4 times the file's 16-bit values).
BTS_MEMORY_BUDGET_BYTES = 4 * 2**30
_FIELD_BYTES_PER_VALUE = 8


def _reader():
    try:
        from openfast_io.turbsim_file import TurbSimFile
    except ImportError:
        raise FowtInputError(
            "wind file: reading TurbSim .bts files needs the openfast-io package; install fowt[openfast]"
        ) from None
    return TurbSimFile


def _check_sizes(path: Path) -> None:
    """The header's identifier, grid and text length against the file's own size, before anything is allocated.

    openfast_io's reader allocates arrays of the sizes the header claims (even for the header
    alone), so a small file claiming a huge grid would take gigabytes before it is refused: the
    fixed header is unpacked here first, and its sizes must add up to the file's size and fit
    :data:`BTS_MEMORY_BUDGET_BYTES` once read as float64.
    """
    try:
        size = path.stat().st_size
        with path.open("rb") as stream:
            head = stream.read(_FIXED_HEADER_BYTES)
    except OSError as exc:
        raise FowtInputError(f"wind file {path}: cannot be read ({exc.strerror or type(exc).__name__})") from None
    if size == 0:
        raise FowtInputError(
            f"wind file {path}: is empty (0 bytes); a TurbSim .bts file starts with a {_FIXED_HEADER_BYTES}-byte header"
        )
    if len(head) < 2:
        raise FowtInputError(
            f"wind file {path}: not a readable TurbSim .bts file (its header is truncated: {size} bytes)"
        )
    (identifier,) = struct.unpack_from("<h", head)
    if identifier not in BTS_IDENTIFIERS:
        raise FowtInputError(
            f"wind file {path}: file identifier {identifier} is not allowed; TurbSim .bts files have "
            f"{' or '.join(map(str, BTS_IDENTIFIERS))}"
        )
    if len(head) < _FIXED_HEADER_BYTES:
        raise FowtInputError(
            f"wind file {path}: not a readable TurbSim .bts file (its header is truncated: {size} bytes, "
            f"while the header alone has {_FIXED_HEADER_BYTES})"
        )
    _, nz, ny, n_tower, nt = struct.unpack_from("<h4l", head)
    (n_chars,) = struct.unpack_from("<l", head, _FIXED_HEADER_BYTES - 4)
    if ny < 1 or nz < 1 or nt < 2 or n_tower < 0:
        raise FowtInputError(
            f"wind file {path}: grid of {ny} x {nz} points, {n_tower} tower points and {nt} time steps is not "
            "allowed; use at least 1 x 1 points, 0 tower points and 2 time steps"
        )
    if not 0 <= n_chars <= size - _FIXED_HEADER_BYTES:
        raise FowtInputError(
            f"wind file {path}: header's description length {n_chars} bytes is not allowed in a file of {size} bytes"
        )
    expected = _FIXED_HEADER_BYTES + n_chars + nt * 2 * 3 * (ny * nz + n_tower)
    if size != expected:
        state = "truncated" if size < expected else "longer than its header says"
        raise FowtInputError(
            f"wind file {path}: {state}: {size} bytes, while its header's grid ({ny} x {nz} points, "
            f"{n_tower} tower points, {nt} steps) needs {expected}"
        )
    in_memory = _FIELD_BYTES_PER_VALUE * 3 * nt * (ny * nz + n_tower)
    if in_memory > BTS_MEMORY_BUDGET_BYTES:
        raise FowtInputError(
            f"wind file {path}: its grid ({ny} x {nz} points, {n_tower} tower points, {nt} steps) takes "
            f"{in_memory / 2**30:.1f} GiB once read; at most {BTS_MEMORY_BUDGET_BYTES / 2**30:g} GiB is allowed "
            "(cut the file's duration or grid)"
        )


def _read_header(path: Path):
    """The file's header (no field yet), its sizes checked against the file's size first."""
    _check_sizes(path)
    turbsim_file = _reader()()
    try:
        # The reader centres y with a mean, which warns on an empty grid; the grid was checked above.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            turbsim_file.read(str(path), header_only=True)
    except (struct.error, UnicodeDecodeError, ValueError, OSError):
        raise FowtInputError(
            f"wind file {path}: not a readable TurbSim .bts file (its header is truncated or malformed)"
        ) from None
    dt_s = float(turbsim_file["dt"])
    if not np.isfinite(dt_s) or dt_s <= 0:
        raise FowtInputError(f"wind file {path}: time step {dt_s:g} s is not allowed; it must be positive")
    return turbsim_file


def _hub_indices(path: Path, y_m: np.ndarray, z_m: np.ndarray, hub_height_m: float) -> tuple[int, int]:
    dz_m = float(z_m[1] - z_m[0]) if z_m.size > 1 else 0.0
    if not z_m[0] - dz_m / 2 <= hub_height_m <= z_m[-1] + dz_m / 2:
        raise FowtInputError(
            f"wind file {path}: hub height {hub_height_m:g} m lies outside the grid's heights "
            f"{z_m[0]:g} … {z_m[-1]:g} m; the grid must span the hub"
        )
    return int(np.argmin(np.abs(y_m))), int(np.argmin(np.abs(z_m - hub_height_m)))


def read_bts_wind(
    path: str | Path, average: BtsAverage = "hub", rotor_radius_m: float = ROTOR_RADIUS_M
) -> tuple[np.ndarray, float]:
    """u-component series (m/s, sample k at t = k·dt) and the file's dt (s) of a TurbSim ``.bts`` file.

    ``average``: ``hub``, the grid point nearest the hub, or ``disk``, the mean over the grid points
    within ``rotor_radius_m`` of the hub (see the module's doc).
    """
    path = Path(path)
    if average not in BTS_AVERAGES:
        raise FowtInputError(
            f"wind file {path}: average {average!r} is not allowed; use one of {', '.join(BTS_AVERAGES)}"
        )
    header = _read_header(path)
    y_m, z_m = np.asarray(header["y"], dtype=float), np.asarray(header["z"], dtype=float)
    hub_height_m = float(header["zRef"])
    iy, iz = _hub_indices(path, y_m, z_m, hub_height_m)
    field = _reader()()
    field.read(str(path))
    u_mps = np.asarray(field["u"][0], dtype=np.float64)  # (nt, ny, nz)
    if average == "hub":
        series = u_mps[:, iy, iz]
    else:
        inside = np.hypot(y_m[:, None], z_m[None, :] - hub_height_m) <= rotor_radius_m
        if not inside.any():
            raise FowtInputError(
                f"wind file {path}: no grid point lies within the rotor radius {rotor_radius_m:g} m of the hub; "
                "use average 'hub' or a finer grid"
            )
        series = u_mps[:, inside].mean(axis=1)
    return np.ascontiguousarray(series), float(header["dt"])
