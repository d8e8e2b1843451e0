"""Chosen trials as OpenFAST ASCII output files (``.out``), which pCrunch and OpenFAST's own
post-processors read.

One file per trial, ``<output>/trial<NNNNNNN>.out``: a description line, a blank line, the
channel names (tab-separated, ``Time`` first), their units in parentheses, then one row per
output sample. Channels, with OpenFAST's names (ElastoDyn, InflowWind, HydroDyn, ServoDyn):

- ``Time`` (s): ``time``, since the end of the spin-up;
- ``Wind1VelX`` (m/s): ``wind_speed``, the hub-height wind speed;
- ``Wave1Elev`` (m): ``wave_elevation``, at the mean surge position;
- ``PtfmSurge`` (m), ``PtfmTVxt`` (m/s): ``surge`` (downwind positive), ``surge_velocity``;
- ``PtfmHeave`` (m), ``PtfmTVzt`` (m/s): ``heave`` (upward positive, from the rest position),
  ``heave_velocity``;
- ``PtfmPitch`` (deg), ``PtfmRVyt`` (deg/s), ``PtfmRAyt`` (deg/s^2): ``pitch`` (fowt's sign),
  ``pitch_rate``, ``pitch_acceleration`` (for the paper preset the change of the pitch rate per
  sample, in deg/s, as stored);
- ``RotSpeed`` (rpm): ``rotor_speed``; ``BldPitch1`` (deg): ``blade_pitch`` (collective);
- ``TendonTen`` (N): the mean axial tension per tendon.

The tendon channel is the axial tension of :func:`fowt.analysis.loads.axial_tendon_tension`
(stored, or derived from the states for the paper preset), not the paper's diagnostic.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fowt.errors import FowtInputError

#: OpenFAST's spelling of the stored UDUNITS units.
OPENFAST_UNITS: dict[str, str] = {"s": "s", "m": "m", "m s-1": "m/s", "degree": "deg", "degree s-1": "deg/s",
                                  "degree s-2": "deg/s^2", "rpm": "rpm", "N": "N"}
#: (OpenFAST name, fowt variable, OpenFAST unit of the corrected preset), in file order after ``Time``.
CHANNELS: tuple[tuple[str, str, str], ...] = (
    ("Wind1VelX", "wind_speed", "m/s"),
    ("Wave1Elev", "wave_elevation", "m"),
    ("PtfmSurge", "surge", "m"),
    ("PtfmTVxt", "surge_velocity", "m/s"),
    ("PtfmHeave", "heave", "m"),
    ("PtfmTVzt", "heave_velocity", "m/s"),
    ("PtfmPitch", "pitch", "deg"),
    ("PtfmRVyt", "pitch_rate", "deg/s"),
    ("PtfmRAyt", "pitch_acceleration", "deg/s^2"),
    ("RotSpeed", "rotor_speed", "rpm"),
    ("BldPitch1", "blade_pitch", "deg"),
    ("TendonTen", "tendon_tension", "N"),
)


def _unit(ensemble: Any, name: str) -> str:
    """The OpenFAST unit of the stored channel ``name`` (as stored: the paper preset's pitch
    acceleration is in deg/s)."""
    from fowt.analysis.loads import channel_attrs

    units = channel_attrs(ensemble, name).get("units", "")
    return OPENFAST_UNITS.get(units, units.replace(" ", "*"))


def trial_file(output: str | os.PathLike, trial: int) -> Path:
    return Path(output) / f"trial{int(trial):07d}.out"


#: How the first line of every file :func:`export_trials` writes begins (what marks it as fowt's).
HEADER_START = "fowt "
HEADER_MODEL = "reduced Betti model"


def written_by_export(path: str | os.PathLike) -> bool:
    """Whether the file ``path`` is one :func:`export_trials` wrote (its first line says so)."""
    try:
        with open(path, "rb") as handle:
            first = handle.read(4096).split(b"\n", 1)[0].decode("utf-8", errors="replace")
    except OSError:
        return False
    return first.startswith(HEADER_START) and HEADER_MODEL in first


def check_destinations(output: str | os.PathLike, trials: Sequence[int], *, overwrite: bool = False) -> None:
    """Refuse (one line naming the file) unless every trial's file may be written in the folder ``output``:
    a file there is replaced only if this export wrote it and ``overwrite``; anything else, never."""
    from fowt import store

    for trial in trials:
        path = trial_file(output, trial)
        if path.is_file() and not path.is_symlink() and not written_by_export(path):
            raise FowtInputError(
                f"{path}: a file fowt did not write is there; it is left as it is (choose another folder, or remove it)"
            )
        store.check_destination(path, overwrite=overwrite)


def export_trials(results: str | os.PathLike, trials: Sequence[int], output: str | os.PathLike, *,
                  overwrite: bool = False) -> list[Path]:
    """Write each of ``trials`` of the ensemble in ``results`` (a folder, URL or ``ensemble.zarr``)
    as an OpenFAST ASCII output file in the folder ``output``; returns the files, in order.

    A file already there is replaced only if an export wrote it and ``overwrite``
    (:func:`check_destinations`, before anything is written); other files in ``output`` are left alone.
    """
    from fowt import store
    from fowt.analysis.loads import channel_block
    from fowt.model.trajectories import fowt_version

    trials = list(dict.fromkeys(int(t) for t in trials))
    ensemble = store.open_ensemble(results)
    known = {int(t): i for i, t in enumerate(ensemble["trial"].values)}
    unknown = [t for t in trials if int(t) not in known]
    if unknown or not trials:
        raise FowtInputError(f"export-openfast: trials {unknown or '(none)'} are not in the ensemble "
                             f"(it has trials {min(known)}..{max(known)})")
    check_destinations(output, trials, overwrite=overwrite)
    time_s = np.asarray(ensemble["time"].values, dtype=np.float64)
    preset = ensemble.attrs.get("physics_preset", "?")
    try:
        Path(output).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FowtInputError(f"{output}: the folder cannot be made ({exc.strerror or exc})") from None
    written = []
    for trial in trials:
        position = known[int(trial)]
        rows = slice(position, position + 1)
        columns = [time_s] + [channel_block(ensemble, name, rows)[0] for _, name, _ in CHANNELS]
        names = ["Time"] + [name for name, _, _ in CHANNELS]
        units = ["(s)"] + [f"({_unit(ensemble, name)})" for _, name, _ in CHANNELS]
        header = (f"{HEADER_START}{fowt_version()} trial {int(trial)} (preset {preset}): "
                  f"{HEADER_MODEL} of the NREL 5MW TLP\n\n"
                  + "\t".join(names) + "\n" + "\t".join(units) + "\n")
        path = trial_file(output, trial)
        body = "\n".join("\t".join(f"{v:.7E}" for v in row) for row in np.column_stack(columns))
        store.write_text_atomic(path, header + body + "\n", overwrite=overwrite)
        written.append(path)
    return written


__all__ = ["CHANNELS", "check_destinations", "export_trials", "trial_file", "written_by_export"]
