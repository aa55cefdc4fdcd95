"""Shared pytest fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

# ../shared beside the repository (CI clones the repo with shared/ next to it).
SHARED_DIR = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The shared reference data (samples/, reference/); fails loudly if it is not checked out."""
    if not (SHARED_DIR / "samples").is_dir():
        pytest.fail(f"shared data not found at {SHARED_DIR} (expected shared/ beside the repo)")
    return SHARED_DIR
