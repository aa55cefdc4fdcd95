"""What a flight really did, in the local ENU frame: photo footprints, ground covered, gaps, and
the closest approach of the flown track to a building.

Plain functions over arrays and shapely geometries (metres, z above home), so the command, the
preview and the tests all use the same figures.

* **Real photo footprint** — the plan's footprint (across × along at the survey altitude) scaled
  by the photo's own altitude above home over the survey altitude (a pinhole camera looking
  straight down at flat ground at home's level), centred on the photo's position, its along
  side on the heading the photo reports (the vehicle's yaw, ``CAMERA_FEEDBACK`` /
  ``CAMERA_IMAGE_CAPTURED`` / ``CAM``), or, when it reports none, on the direction the track
  was flown at that moment. Tilt is not modelled (a mapping camera is on a gimbal).
* **Ground covered** — the target area under the union of those footprints; the ratio is by
  area (exact polygons, not a raster).
* **Gaps** — the parts of the target no footprint covers, as polygons; slivers narrower than
  ``min_gap_m`` (1 m: within the position accuracy of a GNSS track) are not gaps, but their area
  still counts as not covered.
* **Closest approach** — under the planner's clearance rule (:mod:`mavplan.planning.clearance`:
  a point is unsafe for a building when it is horizontally within D_safe of its footprint *and*
  below its roof + D_safe): the largest D_safe the flown track (its segments, not only its
  samples) still keeps, found with the rule itself (:func:`~mavplan.planning.clearance.
  segments_clear`, to :data:`APPROACH_TOLERANCE_M`). At a point that is the larger of its
  horizontal distance to the building and its height above the roof: *beside* a building
  (the horizontal distance decides: at flight level, below the roof or just above it) or
  *above* it (the height above the roof of a building flown over). Building heights are above
  the ground, the ground at home's level; only airborne (above :data:`AIRBORNE_M`) segments
  count, and not the climb and descent straight over home (within :data:`HOME_COLUMN_M` of it):
  the plan's path starts and ends at home at its take-off altitude, and home is where the user
  put it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..planning.clearance import obstacle_set, segments_clear
from ..planning.problem import LocalObstacle, polygons_of

# Photos taken this low (on the ground, a test shot at takeoff) image no survey ground.
MIN_PHOTO_ALT_M = 1.0
# A track segment counts for the closest approach when the vehicle is above this (in flight).
AIRBORNE_M = 1.0
# The track's direction at a photo, when the photo reports no heading: over this many seconds.
HEADING_WINDOW_S = 1.0
MIN_GAP_M = 1.0
# Gaps smaller than this are not listed (a crumb at a footprint's corner).
MIN_GAP_AREA_M2 = 1.0
# Track segments within this of home horizontally are the climb and the descent at home.
HOME_COLUMN_M = 3.0
# The closest approach is found to this much (bisection on the clearance rule's D_safe).
APPROACH_TOLERANCE_M = 0.001
# Points per segment the place of the closest approach is looked for at.
APPROACH_SAMPLES = 201


@dataclass(frozen=True)
class Coverage:
    """Ground covered by the photos over ``target``: areas in m², ``gaps`` the uncovered parts
    wider than the sliver width (largest first)."""

    target_m2: float
    covered_m2: float
    gaps: tuple[Polygon, ...]

    @property
    def ratio(self) -> float:
        return self.covered_m2 / self.target_m2 if self.target_m2 > 0 else 1.0

    @property
    def gap_m2(self) -> float:
        return float(sum(g.area for g in self.gaps))


@dataclass(frozen=True)
class Approach:
    """The closest approach under the clearance rule: ``distance_m`` (the largest D_safe the
    track keeps) at ``point`` (e, n, z above home) of the track from building ``building``
    (its index in the list given) of ``height_m``, ``kind`` "beside" (``horizontal_m`` from
    its footprint decides) or "above" (``above_roof_m`` over its roof decides), at ``time_s``
    on the log's clock (``boot_s`` on the vehicle's)."""

    distance_m: float
    building: int
    height_m: float
    point: tuple[float, float, float]
    time_s: float
    boot_s: float
    kind: str = "beside"
    horizontal_m: float = 0.0
    above_roof_m: float = 0.0


def track_headings(
    times: np.ndarray,
    e: np.ndarray,
    n: np.ndarray,
    at: np.ndarray,
    window_s: float = HEADING_WINDOW_S,
) -> np.ndarray:
    """Direction of travel (degrees clockwise from north) of a track at times ``at``: from its
    position ``window_s`` before to ``window_s`` after; NaN where it moved less than 0.5 m.

    Examples
    --------
    >>> t = np.array([0.0, 1.0, 2.0])
    >>> float(track_headings(t, np.array([0.0, 5, 10]), np.zeros(3), np.array([1.0]))[0])
    90.0
    """
    at = np.asarray(at, float)
    if len(times) < 2:
        return np.full(len(at), np.nan)
    de = np.interp(at + window_s, times, e) - np.interp(at - window_s, times, e)
    dn = np.interp(at + window_s, times, n) - np.interp(at - window_s, times, n)
    heading = np.degrees(np.arctan2(de, dn)) % 360.0
    return np.where(np.hypot(de, dn) >= 0.5, heading, np.nan)


def photo_footprints(
    e: np.ndarray,
    n: np.ndarray,
    alt: np.ndarray,
    heading_deg: np.ndarray,
    footprint: tuple[float, float],
    altitude: float,
) -> np.ndarray:
    """Ground rectangles of photos taken at (e, n, alt above home) on ``heading_deg``.

    Parameters
    ----------
    e, n, alt, heading_deg
        One value per photo; the heading is of the footprint's *along* side.
    footprint
        (across, along) in metres at ``altitude`` (the plan's).
    altitude
        The survey altitude the footprint is for.

    Returns
    -------
    numpy.ndarray
        One shapely Polygon per photo; None for photos below :data:`MIN_PHOTO_ALT_M`.

    Examples
    --------
    >>> fp = photo_footprints(np.zeros(1), np.zeros(1), np.array([60.0]), np.zeros(1),
    ...                       (40.0, 30.0), 30.0)
    >>> round(fp[0].area)
    4800
    """
    e, n, alt, h = (np.asarray(v, float) for v in (e, n, alt, heading_deg))
    scale = alt / altitude
    half_across = footprint[0] / 2 * scale
    half_along = footprint[1] / 2 * scale
    rad = np.radians(h)
    along = np.column_stack([np.sin(rad), np.cos(rad)]) * half_along[:, None]
    across = np.column_stack([np.cos(rad), -np.sin(rad)]) * half_across[:, None]
    centre = np.column_stack([e, n])
    corners = np.stack([centre + along + across, centre + along - across,
                        centre - along - across, centre - along + across], axis=1)  # fmt: skip
    shapes = shapely.polygons(corners)
    out = np.empty(len(e), dtype=object)
    ok = alt >= MIN_PHOTO_ALT_M
    out[ok] = shapes[ok]
    return out


def ground_coverage(
    target: BaseGeometry, footprints, min_gap_m: float = MIN_GAP_M
) -> Coverage:
    """How much of ``target`` the ``footprints`` cover, and where they leave gaps.

    Parameters
    ----------
    target
        The ground to image (ENU polygons).
    footprints
        Photo footprints (None entries are skipped).
    min_gap_m
        Uncovered slivers narrower than this are not gaps (their area is still uncovered).

    Returns
    -------
    Coverage

    Examples
    --------
    >>> from shapely.geometry import box
    >>> c = ground_coverage(box(0, 0, 100, 10), [box(0, 0, 50, 10)])
    >>> round(c.ratio, 3), len(c.gaps), round(c.gap_m2)
    (0.5, 1, 500)
    """
    shapes = [f for f in footprints if f is not None and not f.is_empty]
    covered = shapely.union_all(shapes) if shapes else Polygon()
    target = shapely.make_valid(target)
    uncovered = shapely.make_valid(target.difference(covered))
    r = min_gap_m / 2
    gaps = []
    for piece in polygons_of(uncovered):
        # An opening (erode, dilate; mitred so square corners stay square) keeps only the parts
        # at least min_gap_m wide.
        opened = piece.buffer(-r, join_style="mitre").buffer(r, join_style="mitre")
        gaps += [g for g in polygons_of(opened.intersection(piece)) if g.area >= MIN_GAP_AREA_M2]
    gaps.sort(key=lambda g: -g.area)
    target_m2 = float(target.area)
    return Coverage(target_m2, target_m2 - float(uncovered.area), tuple(gaps))


def closest_approach(
    points: np.ndarray,
    times: np.ndarray,
    boot: np.ndarray,
    footprints: list[Polygon],
    heights: np.ndarray,
    home: tuple[float, float] | None = None,
) -> Approach | None:
    """The closest the track ``points`` (n, 3: e, n, z above home) came to a building under
    the clearance rule (see the module docstring).

    Parameters
    ----------
    points, times, boot
        The track in ENU, its log clock and its vehicle clock (seconds), in time order.
    footprints, heights
        The buildings' footprints (ENU) and heights above the ground (inf for a no-fly zone,
        -inf for one the rule leaves out: the roof home is on).
    home
        Home (e, n): the segments within :data:`HOME_COLUMN_M` of it are left out (the climb
        and descent at home); None: none are.

    Returns
    -------
    Approach or None
        None when the track was never airborne or there is no building.

    Examples
    --------
    A 30 m building whose nearest corner is 12 m east of a track flown north at 20 m, passed
    half-way along (the track's one closest point, so the time of the approach is defined),
    and the same flown over at 45 m (15 m above its roof):

    >>> from shapely.geometry import Polygon
    >>> track = np.array([[0.0, -50, 20], [0.0, 50, 20]])
    >>> tower = Polygon([(12, 0), (20, -5), (20, 5)])
    >>> a = closest_approach(track, np.array([0.0, 20]), np.array([0.0, 20]),
    ...                      [tower], np.array([30.0]))
    >>> round(a.distance_m, 2), a.kind, round(a.time_s, 1), a.point
    (12.0, 'beside', 10.0, (0.0, 0.0, 20.0))
    >>> over = np.array([[15.0, -50, 45], [15.0, 50, 45]])
    >>> a = closest_approach(over, np.array([0.0, 20]), np.array([0.0, 20]),
    ...                      [tower], np.array([30.0]))
    >>> round(a.distance_m, 2), a.kind, round(a.above_roof_m, 2)
    (15.0, 'above', 15.0)
    """
    pts = np.asarray(points, float)
    heights = np.asarray(heights, float)
    if len(pts) < 2 or not len(footprints):
        return None
    a, b = pts[:-1], pts[1:]
    airborne = np.maximum(a[:, 2], b[:, 2]) > AIRBORNE_M
    if home is not None:
        at_home = [np.hypot(*(end[:, :2] - np.asarray(home)).T) <= HOME_COLUMN_M for end in (a, b)]
        airborne &= ~(at_home[0] & at_home[1])
    keep = np.flatnonzero(airborne)
    ruled = np.flatnonzero(heights > -math.inf)
    if not len(keep) or not len(ruled):
        return None
    fps = np.asarray(footprints, dtype=object)
    buildings = [LocalObstacle(fps[j], float(heights[j])) for j in ruled]
    bound = _approach_bound(pts, keep, fps[ruled], heights[ruled])
    lo, hi = 0.0, bound + APPROACH_TOLERANCE_M
    while hi - lo > APPROACH_TOLERANCE_M:
        mid = (lo + hi) / 2
        if segments_clear(obstacle_set(buildings, mid), a[keep], b[keep]).all():
            lo = mid
        else:
            hi = mid
    s, j, (f, horizontal, above) = _breach(buildings, a[keep], b[keep], hi)
    seg = int(keep[s])
    z = float(a[seg, 2] + f * (b[seg, 2] - a[seg, 2]))
    xy = a[seg, :2] + f * (b[seg, :2] - a[seg, :2])
    return Approach(
        distance_m=lo,
        building=int(ruled[j]),
        height_m=float(heights[ruled[j]]),
        point=(float(xy[0]), float(xy[1]), z),
        time_s=float(times[seg] + f * (times[seg + 1] - times[seg])),
        boot_s=float(boot[seg] + f * (boot[seg + 1] - boot[seg])),
        kind="above" if above >= horizontal else "beside",
        horizontal_m=horizontal,
        above_roof_m=above,
    )


def _approach_bound(pts, keep, fps, heights) -> float:
    """An upper bound of the closest approach: at the airborne segments' ends, each one's
    larger of horizontal distance and height above the roof of its horizontally nearest
    building (a point of the track, so the track keeps no more than that)."""
    ends = np.unique(np.concatenate([keep, keep + 1]))
    where = shapely.points(pts[ends, :2])
    near = shapely.STRtree(fps).nearest(where)
    horizontal = shapely.distance(where, fps[near])
    return float(np.min(np.maximum(horizontal, pts[ends, 2] - heights[near])))


def _breach(buildings, a, b, d) -> tuple[int, int, tuple[float, float, float]]:
    """(segment, building, its :func:`_place`) where the track breaks the rule at D_safe ``d``
    (the closest approach, just past it): of the (segment, building) pairs that do, the one
    whose place is closest (then the first in time)."""
    bad = np.flatnonzero(~segments_clear(obstacle_set(buildings, d), a, b))
    if not len(bad):  # floating point at the bound itself: every segment is a candidate
        bad = np.arange(len(a))
    best = None
    for j, o in enumerate(buildings):
        for s in bad[~segments_clear(obstacle_set([o], d), a[bad], b[bad])]:
            place = _place(a[s], b[s], o)
            key = (round(max(place[1], place[2]), 6), min(place[1], place[2]), int(s))
            if best is None or key < best[0]:
                best = (key, int(s), j, place)
    if best is None:  # nothing breaks it even there: the bound's own segment and building
        return int(bad[0]), 0, _place(a[bad[0]], b[bad[0]], buildings[0])
    return best[1], best[2], best[3]


def _place(p, q, building) -> tuple[float, float, float]:
    """(fraction along p–q, horizontal distance, height above the roof) of the segment's point
    where the larger of the two is least (where the closest approach is); of equal ones the
    first where the smaller is least (over a roof, not at the edge of its D_safe zone)."""
    f = np.linspace(0.0, 1.0, APPROACH_SAMPLES)
    xy = p[:2] + f[:, None] * (q[:2] - p[:2])
    horizontal = shapely.distance(shapely.points(xy), building.footprint)
    above = p[2] + f * (q[2] - p[2]) - building.height
    larger = np.round(np.maximum(horizontal, above), 6)
    k = int(np.lexsort((np.minimum(horizontal, above), larger))[0])
    return float(f[k]), float(horizontal[k]), float(above[k])
