"""A flight over its plan in a preview (``mavplan preview FILE.plan --track FLIGHT.tlog``).

The flown track and the photos the vehicle reported are drawn for any mission; the photos'
footprints on the ground (:func:`mavplan.flightlog.analysis.photo_footprints`) need the plan's
camera (its ``mavplan`` block), and are left out for a plan without one.

Examples
--------
>>> layers = with_flights(read_layers("survey.plan"), [read_flight_log("f.tlog")],
...                       read_mission("survey.plan"))                        # doctest: +SKIP
>>> len(layers.shot_footprints)                                               # doctest: +SKIP
38
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..mission.items import Mission
from ..preview.layers import PreviewLayers
from .check import flown_footprints
from .logs import FlightLog
from .survey import survey_settings


def with_flights(layers: PreviewLayers, logs: list[FlightLog], mission: Mission) -> PreviewLayers:
    """``layers`` with the flights of ``logs`` added, in the layers' own frame.

    Parameters
    ----------
    layers
        The plan's preview layers (:func:`mavplan.preview.layers.mission_layers`).
    logs
        Flights of that plan.
    mission
        The plan's mission (its camera places the footprints).

    Returns
    -------
    PreviewLayers
        With ``flown``, ``shots`` and (given a camera) ``shot_footprints`` set, and a row per
        flight in the details.
    """
    try:
        settings = survey_settings(mission)
    except InputError:
        settings = None
    direction = float((mission.metadata or {}).get("direction_deg", 0.0) or 0.0)
    tracks, shots, footprints, rows = [], [], [], []
    for log in logs:
        if settings is not None:
            flown = flown_footprints(log, layers.frame, settings, direction)
            footprints += [f for f in flown.footprints if f is not None]
            track, centres = flown.track, flown.centres
        else:
            track, centres = _enu(layers, log.track), _enu(layers, log.photos)
        tracks.append(track)
        shots.append(centres)
        rows.append(("flown", f"{Path(log.path).name}: {len(log.photos)} photos"))
    names = ", ".join(Path(log.path).name for log in logs)
    return replace(
        layers,
        title=f"{layers.title} + {names}" if layers.title else names,
        flown=tuple(t for t in tracks if len(t) > 1),
        shots=np.vstack(shots) if shots else np.zeros((0, 3)),
        shot_footprints=tuple(footprints),
        details=layers.details + tuple(rows),
    )


def _enu(layers: PreviewLayers, where) -> np.ndarray:
    """(n, 3) ENU positions (z above home) of a track's or photos' lat, lon, alt."""
    e, n, _ = layers.frame.to_enu(where.lon, where.lat, 0.0)
    return np.column_stack([e, n, where.alt]) if len(where.lat) else np.zeros((0, 3))
