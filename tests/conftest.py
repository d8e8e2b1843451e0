"""Shared fixtures: the study's third-party data beside the checkout (``../shared``)."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DIR = REPO_ROOT.parent / "shared"
AERODYN_TABLE = SHARED_DIR / "data" / "rotor" / "Betti_NREL_5MW.nc"
WAVE_REFERENCE = SHARED_DIR / "data" / "reference" / "wave_seed_9071735.npz"


def _require(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"needs the study's data at {path} (the shared/ folder beside the checkout)")
    return path


@pytest.fixture(scope="session")
def aerodyn_table_path() -> Path:
    """The authors' AeroDyn C_p/C_t table (third-party; never copied into the repository)."""
    return _require(AERODYN_TABLE)


@pytest.fixture(scope="session")
def wave_reference_path() -> Path:
    """The authors' wave elevation for seed 9071735 at x = -2.61426271 m."""
    return _require(WAVE_REFERENCE)
