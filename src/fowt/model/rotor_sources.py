"""Where a study's rotor table comes from: the tables fowt ships, by name, or a user's file.

Light on purpose (no NumPy, no xarray): the config validation resolves ``rotor_table`` here.
Reading a table is :mod:`fowt.rotor`'s job.

Two tables are bundled (``fowt/data/``, provenance and licenses in its README):

- ``aerodyn``, the default: the authors' AeroDyn v15 C_p/C_t surface of the NREL 5MW rotor on a
  0.1° × 0.063 TSR grid (``Betti_NREL_5MW.nc``, BSD-2-Clause). The paper's numbers come from it.
- ``rosco``: NREL's NREL-5MW table from the ROSCO toolbox on a 1° × 0.5 TSR grid
  (``Cp_Ct_Cq.NREL5MW.txt``, Apache-2.0). Near the 20 m/s operating point its C_p and C_t are
  3–5 % below the AeroDyn table's, which widens the pitch bands (docs/physics.md).

Each bundled file's SHA-256 is checked whenever it is resolved, so a damaged installation is
one clear error rather than a silently different study.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from fowt.errors import FowtInputError

ROTOR_SUFFIXES = (".txt", ".nc")
ALLOWED_SUFFIXES = ".txt (ROSCO Cp_Ct_Cq text) or .nc (netCDF, AeroDyn layout)"


@dataclass(frozen=True)
class BundledTable:
    """A rotor table shipped in ``fowt/data``: its file, checksum, license and origin."""

    name: str
    file: str
    sha256: str
    license: str
    title: str
    provenance: str

    def path(self) -> Path:
        """The installed file, after checking its SHA-256 against the one fowt was released with."""
        path = Path(str(resources.files("fowt").joinpath("data", self.file)))
        if not path.is_file():
            raise FowtInputError(f"rotor table {self.name}: the bundled file {path} is missing; reinstall fowt")
        digest = file_sha256(path)
        if digest != self.sha256:
            raise FowtInputError(
                f"rotor table {self.name}: the bundled file {path} has SHA-256 {digest[:16]}…, "
                f"not {self.sha256[:16]}…; reinstall fowt"
            )
        return path


BUNDLED_TABLES: dict[str, BundledTable] = {
    table.name: table
    for table in (
        BundledTable(
            name="aerodyn",
            file="Betti_NREL_5MW.nc",
            sha256="33c6c91eefbf09418eed0ef61ee5bbd975baed1e4d5f399259e457bfeb107c1a",
            license="BSD-2-Clause",
            title="the authors' AeroDyn v15 C_p/C_t table of the NREL 5MW rotor (0.1 deg x 0.063 TSR)",
            provenance="github.com/mrnorman/portUrb, experiments/examples/inputs/Betti_NREL_5MW.nc, commit 950e507",
        ),
        BundledTable(
            name="rosco",
            file="Cp_Ct_Cq.NREL5MW.txt",
            sha256="a8d9c2d88bd1d9073287256b042d7752d2202a01e611c08e283b9109504caf5b",
            license="Apache-2.0",
            title="ROSCO's NREL-5MW C_p/C_t table (1 deg x 0.5 TSR)",
            provenance="rosco 2.10.6 (PyPI), Examples/Test_Cases/NREL-5MW/Cp_Ct_Cq.NREL5MW.txt",
        ),
    )
}
#: The paper study's table: the one the authors used.
DEFAULT_ROTOR_TABLE = "aerodyn"
ROTOR_TABLE_CHOICES = f"{' or '.join(repr(n) for n in BUNDLED_TABLES)} (bundled) or the path of a {ALLOWED_SUFFIXES} file"


def file_sha256(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


@dataclass(frozen=True)
class RotorSource:
    """A study's rotor table: a bundled one (``name``) or a user's file (``path``), and its content hash."""

    name: str | None
    path: Path | None
    sha256: str

    @classmethod
    def resolve(cls, value: str | os.PathLike, base_dir: str | os.PathLike | None = None) -> RotorSource:
        """``value`` is a bundled table's name or a file path (relative to ``base_dir``, default the cwd).

        Raises :class:`FowtInputError` (one line, without a field name: the caller adds it).
        """
        text = str(value)
        if text in BUNDLED_TABLES:
            table = BUNDLED_TABLES[text]
            table.path()  # raises if the installed file is missing or damaged
            return cls(name=text, path=None, sha256=table.sha256)
        path = Path(text)
        if path.suffix.lower() not in ROTOR_SUFFIXES:
            raise FowtInputError(f"{text!r} is not allowed; use {ROTOR_TABLE_CHOICES}")
        full = path if path.is_absolute() or base_dir is None else Path(base_dir) / path
        if not full.is_file():
            raise FowtInputError(
                f"{text!r} is not allowed: the file does not exist (looked in {full.parent.resolve()}); use {ROTOR_TABLE_CHOICES}"
            )
        return cls(name=None, path=path, sha256=file_sha256(full))

    @property
    def bundled(self) -> BundledTable | None:
        return BUNDLED_TABLES[self.name] if self.name is not None else None

    @property
    def label(self) -> str:
        """What the provenance records: ``aerodyn (bundled Betti_NREL_5MW.nc)`` or the user's path."""
        if self.bundled is not None:
            return f"{self.name} (bundled {self.bundled.file})"
        return str(self.path)

    @property
    def license(self) -> str:
        """The SPDX license of a bundled table; empty for a user's file (unknown to fowt)."""
        return self.bundled.license if self.bundled is not None else ""

    @property
    def suffix(self) -> str:
        return Path(self.bundled.file if self.bundled is not None else str(self.path)).suffix.lower()

    def file(self) -> Path:
        """The file to read (a bundled one is checked against its SHA-256)."""
        if self.bundled is not None:
            return self.bundled.path()
        assert self.path is not None
        return self.path

    def provenance(self) -> dict[str, str]:
        """The store and catalog attributes naming the table: label, SHA-256 and license."""
        return {"rotor_table": self.label, "rotor_table_sha256": self.sha256, "rotor_table_license": self.license}
