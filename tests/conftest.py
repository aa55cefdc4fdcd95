"""Shared pytest fixtures."""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
from pathlib import Path

from hypothesis import settings

import mavplan

# Property tests draw the same examples on every run (CI included): a red run is a
# reproducible one. HYPOTHESIS_PROFILE=explore searches new examples on each run instead.
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))

# Hypothesis also draws, now and then, literals of the project's modules loaded when it draws
# (its "local constants": every non-test module outside site-packages in sys.modules), so even
# derandomized its examples depend on which modules the test files selected imported before:
# a property run alone drew other cities than run after tests/test_footprint_planner.py. All
# of them are imported here, first, so every selection of test files draws the same examples.
for _module in pkgutil.walk_packages(mavplan.__path__, "mavplan."):
    if not _module.name.endswith("__main__"):
        importlib.import_module(_module.name)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
importlib.import_module("maps")  # the benchmarks' map generators, which tests import
