"""The data the tests read, all in the repository: the bundled example missions as the tests plan
them, and ``tests/data/`` (origin and licence in ``tests/data/SOURCES.md``). One place for the
paths and options."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"
DATA = ROOT / "tests" / "data"
# Real mission files written by QGC, MAVSDK and ArduPilot (their test suites' samples).
SAMPLES = DATA / "samples"
HELSINKI_BUILDINGS = MISSIONS / "helsinki_centre/buildings.geojson"
# `mavplan plan` arguments for the README's Helsinki example, without the output.
HELSINKI = [
    str(MISSIONS / "helsinki_centre/aoi.geojson"),
    "--obstacles",
    str(HELSINKI_BUILDINGS),
    "--camera",
    "sony-a6000-16mm",
    "--altitude",
    "60",
    "--home",
    "60.1655,24.9385",
]
