"""Shared pytest fixtures."""

from __future__ import annotations

import os

from hypothesis import settings

# Property tests draw the same examples on every run (CI included): a red run is a
# reproducible one. HYPOTHESIS_PROFILE=explore searches new examples on each run instead.
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))
