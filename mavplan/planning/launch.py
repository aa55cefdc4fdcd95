"""A fixed wing's launch heading: the climb-out from home that keeps D_safe from every building.

ArduPlane's NAV_TAKEOFF (``Plane::do_takeoff`` / ``verify_takeoff``, ArduPlane's
``commands_logic.cpp``) does not steer to the item's latitude/longitude: it holds the ground
course it has when the aircraft is rolling (the heading it was armed facing), pushes its target
1 km ahead on it, and climbs at the take-off pitch until it is at the item's altitude above
home; only then does the next item start, and the aircraft turns onto it. That climb-out — a
straight run along the launch heading from the ground to the take-off altitude, then a turn of
the turn radius onto the first waypoint — is flown before the survey begins, so it is planned
and checked here like the rest of the path: :func:`climb_out` is its track as flown
(:func:`.flown.flown_track`, climbing at the vehicle's climb slope, :func:`.flown.slopes`),
:func:`choose_launch` the clear heading with the shortest way to the first waypoint (headings
every :data:`LAUNCH_HEADING_STEP_DEG`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import shapely

from ..model import Point3, Vehicle
from .clearance import ObstacleSet, path_violations
from .flown import flown_track, slopes

# The launch headings tried, every this many degrees from north (clockwise), ties to the
# lowest heading: deterministic, and fine enough for a climb-out a few hundred metres long.
LAUNCH_HEADING_STEP_DEG = 5.0
# The take-off ground roll before the wheels leave the ground: the climb starts this far
# along the heading (ArduPlane SITL's ``plane`` model lifts off within ~30 m; assumed, with
# margin, for a catapult or hand launch too).
LAUNCH_GROUND_RUN_M = 40.0
# The climb-out's closest approach is measured at points this far apart along it.
CLEARANCE_SAMPLE_M = 2.0


class Launch(NamedTuple):
    """A launch heading (degrees clockwise from north) and its climb-out: where the climb
    ends (ENU, at the take-off altitude) and the track as flown from the ground at home to the
    first waypoint; ``clearance_m``: its closest horizontal approach to a building above it
    (inf: none)."""

    heading_deg: float
    end: Point3
    track: np.ndarray
    clearance_m: float


def climb_run(vehicle: Vehicle, takeoff_altitude: float) -> float:
    """Horizontal metres from home to where ``vehicle`` is at ``takeoff_altitude``: the ground
    roll (:data:`LAUNCH_GROUND_RUN_M`) plus the climb at its climb slope.

    Examples
    --------
    >>> plane = Vehicle("fixedwing", 20.0, 50.0, firmware="ardupilot", climb_rate=5.0)
    >>> climb_run(plane, 60.0)
    280.0
    """
    return LAUNCH_GROUND_RUN_M + takeoff_altitude / slopes(vehicle)[0]


def climb_out(
    home: Sequence[float], heading_deg: float, takeoff_altitude: float,
    ahead: Sequence[Point3], vehicle: Vehicle,
) -> tuple[Point3, np.ndarray]:
    """The climb-out along ``heading_deg`` from ``home`` (x, y on the ground) and the turn onto
    ``ahead`` (the next waypoints, ENU), as ``vehicle`` flies it.

    Returns
    -------
    (the climb's end (x, y, takeoff altitude), the (m, 3) flown track from the ground at home).

    Examples
    --------
    >>> plane = Vehicle("fixedwing", 20.0, 50.0, firmware="ardupilot", climb_rate=5.0)
    >>> end, track = climb_out((0, 0), 90.0, 60.0, [(500, 0, 60)], plane)
    >>> [round(c, 6) for c in end], float(track[0, 2])
    ([280.0, 0.0, 60.0], 0.0)
    """
    a = math.radians(heading_deg)
    run = climb_run(vehicle, takeoff_altitude)
    x0, y0 = float(home[0]), float(home[1])
    lift = (x0 + LAUNCH_GROUND_RUN_M * math.sin(a), y0 + LAUNCH_GROUND_RUN_M * math.cos(a), 0.0)
    end = (x0 + run * math.sin(a), y0 + run * math.cos(a), float(takeoff_altitude))
    # The ground roll is flat, then the climb from lift-off (a straight line on to the climb's
    # end: flown_track would merge the two and spread the climb over the roll).
    points = [lift, end, *[tuple(map(float, p)) for p in ahead]]
    # The mission's first waypoint is the climb's end: the turn is anticipated before it.
    flown, _ = flown_track(points, vehicle)
    track = np.vstack([[x0, y0, 0.0], flown])
    return end, track


def choose_launch(
    home: Sequence[float], takeoff_altitude: float, ahead: Sequence[Point3],
    vehicle: Vehicle, rule: ObstacleSet, step_deg: float = LAUNCH_HEADING_STEP_DEG,
) -> Launch | None:
    """The launch heading whose climb-out (:func:`climb_out`) keeps ``rule`` (the clearance
    the flown track keeps, :func:`.turns.flown_rule`) with the shortest track to the first of
    ``ahead``; None when no heading every ``step_deg`` is clear.

    Examples
    --------
    >>> from mavplan.planning.clearance import obstacle_set
    >>> plane = Vehicle("fixedwing", 20.0, 50.0, firmware="ardupilot", climb_rate=5.0)
    >>> choose_launch((0, 0), 60.0, [(0, 600, 60)], plane, obstacle_set([], 18.0)).heading_deg
    0.0
    """
    best: tuple[float, Launch] | None = None
    for heading in np.arange(0.0, 360.0, step_deg):
        end, track = climb_out(home, float(heading), takeoff_altitude, ahead[:2], vehicle)
        if path_violations(rule, track):
            continue
        length = _length_to(track, ahead[0])
        if best is None or length < best[0] - 1e-6:
            best = (length, Launch(float(heading), end, track, closest_approach(rule, track)))
    return None if best is None else best[1]


def _length_to(track: np.ndarray, target: Point3) -> float:
    """Horizontal length of ``track`` up to its point nearest ``target``."""
    steps = np.hypot(*np.diff(track[:, :2], axis=0).T)
    k = int(np.argmin(np.hypot(track[:, 0] - target[0], track[:, 1] - target[1])))
    return float(steps[:k].sum())


def closest_approach(rule: ObstacleSet, track: np.ndarray) -> float:
    """The closest horizontal approach of ``track`` (ENU, (m, 3)) to an obstacle of ``rule``
    that reaches above it there (sampled every :data:`CLEARANCE_SAMPLE_M`, as a flight log's
    positions are); inf when none does.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.planning.clearance import obstacle_set
    >>> from mavplan.planning.problem import LocalObstacle
    >>> rule = obstacle_set([LocalObstacle(box(30, -5, 40, 5), 50.0)], 18.0)
    >>> closest_approach(rule, np.array([[0.0, 20, 10], [100, 20, 60]]))  # above 50 m at 80
    15.0
    """
    if len(rule) == 0 or len(track) == 0:
        return math.inf
    points = _samples(np.asarray(track, float), CLEARANCE_SAMPLE_M)
    near = shapely.distance(shapely.points(points[:, :2])[:, None], rule.footprints[None, :])
    above = rule.heights[None, :] > points[:, 2:3]
    return float(np.min(np.where(above, near, np.inf)))


def _samples(track: np.ndarray, step: float) -> np.ndarray:
    """Points along ``track`` at most ``step`` metres apart (its vertices included)."""
    out = [track[:1]]
    for p, q in zip(track[:-1], track[1:]):
        n = max(1, math.ceil(float(np.linalg.norm(q - p)) / step))
        out.append(p + (q - p) * (np.arange(1, n + 1)[:, None] / n))
    return np.vstack(out)


__all__ = ["LAUNCH_GROUND_RUN_M", "LAUNCH_HEADING_STEP_DEG", "Launch", "choose_launch",
           "climb_out", "climb_run", "closest_approach"]  # fmt: skip
