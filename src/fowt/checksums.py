"""Checksums of a Zarr store: the SHA-256 of every file, recorded when it is written, checked when
it is read (``fowt verify``, the pipeline's planning, :func:`fowt.store.open_ensemble`).

A block's chunk files are hard-linked into the ensemble, so one corrupted file would be in both:
each store's list names it, and the pipeline simulates the block again rather than serve it.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

#: The file inside a Zarr store that lists the SHA-256 of every other file of the store (Zarr ignores it).
CHECKSUMS_FILE = "fowt-checksums.json"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for piece in iter(lambda: handle.read(1 << 20), b""):
            digest.update(piece)
    return digest.hexdigest()


def _store_files(store: Path) -> list[str]:
    return sorted(
        p.relative_to(store).as_posix() for p in store.rglob("*") if p.is_file() and p.name != CHECKSUMS_FILE
    )


def record_checksums(store: str | os.PathLike) -> Path:
    """Write the SHA-256 of every file of the Zarr store ``store`` (chunks and metadata) into it."""
    store = Path(store)
    sums = {name: _sha256(store / name) for name in _store_files(store)}
    target = store / CHECKSUMS_FILE
    target.write_text(json.dumps({"algorithm": "sha256", "files": sums}, indent=0, sort_keys=True) + "\n", encoding="utf-8")
    return target


def has_checksums(store: str | os.PathLike) -> bool:
    return (Path(store) / CHECKSUMS_FILE).is_file()


def verify_store(store: str | os.PathLike) -> list[str]:
    """The problems of the Zarr store ``store`` against its recorded checksums, one line each: a
    missing or corrupted chunk or metadata file (empty: it is intact, or it records no checksums)."""
    store = Path(store)
    try:
        document = json.loads((store / CHECKSUMS_FILE).read_text(encoding="utf-8"))
        recorded = dict(document["files"])
    except FileNotFoundError:
        return [] if store.is_dir() else [f"{store} is missing"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return [f"its checksum list {CHECKSUMS_FILE} is unreadable ({exc})"]
    problems = []
    for name, expected in recorded.items():
        path = store / name
        if not path.is_file():
            problems.append(f"chunk {name} is missing")
        elif _sha256(path) != expected:
            problems.append(f"chunk {name} is corrupted (its SHA-256 differs from the one recorded when it was written)")
    return problems
