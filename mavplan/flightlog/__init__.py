"""Post-flight analysis: what a survey flight really did, from its log, against its plan.

One module per step, data flowing one way:

============  ===================================================================
:mod:`.logs`      the vehicle's track and photos from a ``.tlog`` or ``.bin`` (pymavlink)
:mod:`.survey`    the plan's camera, altitude, area and vehicle (its ``mavplan`` block)
:mod:`.analysis`  real photo footprints, ground covered, gaps, closest approach (ENU)
:mod:`.shares`    a survey's sortie files: which make up the survey, each one's share
:mod:`.check`     the check of logs against a plan (or sortie files): figures, text, JSON
:mod:`.refly`     a mission that images only the gaps (the planning pipeline again)
============  ===================================================================

``mavplan check`` and ``mavplan preview --track`` are built on these.
"""

from __future__ import annotations

from .analysis import (
    Approach,
    Coverage,
    closest_approach,
    ground_coverage,
    photo_footprints,
    track_headings,
)
from .check import (
    FlightCheck,
    FlownFootprints,
    SortieShare,
    check_flight,
    check_flights,
    check_table,
    flown_footprints,
)
from .logs import FlightLog, Photos, Track, log_kind, read_flight_log
from .refly import Refly, refly_areas, refly_survey
from .shares import LABEL_KEYS, SortieLabel, planned_footprints, sortie_label, sortie_set
from .survey import SurveySettings, survey_settings

__all__ = [
    "LABEL_KEYS",
    "Approach",
    "Coverage",
    "FlightCheck",
    "FlightLog",
    "FlownFootprints",
    "Photos",
    "Refly",
    "SortieLabel",
    "SortieShare",
    "SurveySettings",
    "Track",
    "check_flight",
    "check_flights",
    "check_table",
    "closest_approach",
    "flown_footprints",
    "ground_coverage",
    "log_kind",
    "photo_footprints",
    "planned_footprints",
    "read_flight_log",
    "refly_areas",
    "refly_survey",
    "sortie_label",
    "sortie_set",
    "survey_settings",
    "track_headings",
]
