"""Shared pytest fixtures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (CI included): a red run is a
# reproducible one. HYPOTHESIS_PROFILE=explore searches new examples on each run instead.
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))

# ../shared beside the repository (CI clones the repo with shared/ next to it).
SHARED_DIR = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The shared reference data (samples/, reference/); fails loudly if it is not checked out."""
    if not (SHARED_DIR / "samples").is_dir():
        pytest.fail(f"shared data not found at {SHARED_DIR} (expected shared/ beside the repo)")
    return SHARED_DIR
