"""The post-flight check: a flight's log against the plan it flew.

:func:`check_flight` reads nothing and writes nothing: it takes the logs
(:func:`mavplan.flightlog.logs.read_flight_log`), the mission and the buildings, and returns a
:class:`FlightCheck` with the figures ``mavplan check`` prints (:func:`check_table`) or gives as
JSON (:meth:`FlightCheck.as_dict`).

* photos taken (what the vehicle reported) against planned (``mavplan info``'s count);
* the ground covered by the photos taken, against the plan's coverage target — the AOI outside
  the D_safe zones of keep-out footprints, the target of the plan's own coverage ratio
  (:mod:`mavplan.planning.free_space`); the keep-out footprints are the buildings given and
  what the plan kept out of as planned (its block's ``keep_out_zones``: buildings flown round,
  no-fly zones, AOI holes), or, for a plan without them, its geofence exclusions (which may
  have been enlarged or merged to fit the fence store);
* the gaps, as polygons with their area (:mod:`.analysis`);
* with buildings: the closest approach of the flown track to a building under the planner's
  clearance rule — D_safe beside it (horizontally, below its roof + D_safe) or above its roof
  (a building flown over) — naming the building and which (:func:`.analysis.closest_approach`).

A survey flown in sorties (:mod:`.shares`) is checked the same way against its sortie files:
one sortie file alone against its own planned photos and its share of the ground (what that
battery was to image, not the whole survey), every sortie file of the survey (:func:`check_flights`)
against the whole survey's planned photos and target, with each sortie's share covered by the
photos of all the logs given.

Examples
--------
>>> check = check_flight([read_flight_log("f.tlog")], mission, "survey.plan")  # doctest: +SKIP
>>> check.photos_taken, round(check.coverage.ratio, 3)                          # doctest: +SKIP
(38, 0.512)
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import mapping
from shapely.geometry.base import BaseGeometry

from ..geodesy import LocalFrame, frame_at_centroid
from ..mission.items import Mission
from ..mission.summary import summarize
from ..model import Area, Obstacle
from ..pipeline import local_problem
from ..planning.free_space import extract_free_space
from .analysis import (
    AIRBORNE_M,
    Approach,
    Coverage,
    closest_approach,
    ground_coverage,
    photo_footprints,
    track_headings,
)
from .logs import FlightLog
from .shares import SortieLabel, planned_footprints, sortie_set
from .survey import SurveySettings, survey_settings

# Log clocks before this are not wall-clock times (a dataflash log without GPS time).
_PLAUSIBLE_UNIX_S = 946_684_800.0  # 2000-01-01


@dataclass(frozen=True)
class FlownFootprints:
    """A log's track and photo footprints in ENU: ``track`` (n, 3: e, n, z above home),
    ``centres`` (m, 3) and ``footprints`` (m shapely polygons; None for a photo on the ground)."""

    track: np.ndarray
    centres: np.ndarray
    footprints: np.ndarray


@dataclass(frozen=True)
class SortieShare:
    """One sortie file's part of a check: its planned photos, its share of the ground (m²) and
    how much of that share the photos of all the logs checked cover."""

    plan: str
    label: SortieLabel
    photos_planned: int
    share_m2: float
    covered_m2: float

    @property
    def ratio(self) -> float:
        return self.covered_m2 / self.share_m2 if self.share_m2 > 0 else 1.0


@dataclass(frozen=True)
class FlightCheck:
    """The figures of a post-flight check (ENU in ``frame``). ``scope``: what ``target`` is —
    ``plan`` (a whole survey's plan), ``sortie`` (one sortie file's share), ``survey`` (every
    sortie file of a survey: the whole target) or ``sorties`` (some of them: their shares)."""

    plan: str
    logs: tuple[FlightLog, ...]
    settings: SurveySettings
    frame: LocalFrame
    photos_planned: int
    planned_coverage: float | None
    target: BaseGeometry
    coverage: Coverage
    flown: tuple[FlownFootprints, ...]
    approach: Approach | None = None
    approach_log: int = 0
    buildings: tuple[Obstacle, ...] | None = None
    refly: dict | None = field(default=None)
    plans: tuple[str, ...] = ()
    scope: str = "plan"
    sorties: tuple[SortieShare, ...] = ()

    @property
    def photos_taken(self) -> int:
        return sum(len(log.photos) for log in self.logs)

    def lonlat(self, geom: BaseGeometry) -> BaseGeometry:
        return self.frame.geometry_to_lonlat(geom)

    def as_dict(self) -> dict:
        """Everything as plain JSON values (gaps as GeoJSON polygons, [lon, lat])."""
        cov = self.coverage
        d_safe = self.settings.vehicle.d_safe
        return {
            "plan": self.plan,
            "plans": list(self.plans or (self.plan,)),
            "scope": self.scope,
            "sorties": [_share_dict(s) for s in self.sorties],
            "logs": [_log_dict(log, f) for log, f in zip(self.logs, self.flown)],
            "photos": {"taken": self.photos_taken, "planned": self.photos_planned},
            "coverage": {
                "target_m2": round(cov.target_m2, 1),
                "covered_m2": round(cov.covered_m2, 1),
                "ratio": round(cov.ratio, 4),
                "planned_ratio": self.planned_coverage,
                "target": self._target_text(),
            },
            "gap_area_m2": round(cov.gap_m2, 1),
            "gaps": [self._gap_dict(g) for g in cov.gaps],
            "closest_approach": self._approach_dict(),
            "d_safe_m": d_safe,
            "refly": self.refly,
        }

    def _target_text(self) -> str:
        kept = ("the plan's keep-out zones" if self.settings.zones is not None
                else "geofence exclusions")  # fmt: skip
        given = "buildings given + " if self.buildings is not None else ""
        return f"reachable AOI ({given}{kept})"

    def _gap_dict(self, gap) -> dict:
        c = self.lonlat(gap.centroid)
        geometry = shapely.set_precision(self.lonlat(gap), 1e-8)
        return {"area_m2": round(gap.area, 1), "centroid": [round(c.y, 7), round(c.x, 7)],
                "geometry": mapping(geometry)}  # fmt: skip

    def _approach_dict(self) -> dict | None:
        a = self.approach
        if a is None:
            return None
        lon, lat = self.frame.surface_to_geodetic(a.point[0], a.point[1])
        building = self.buildings[a.building]
        return {
            "distance_m": round(a.distance_m, 2),
            "kind": a.kind,
            "horizontal_m": round(a.horizontal_m, 2),
            "above_roof_m": round(a.above_roof_m, 2) if math.isfinite(a.above_roof_m) else None,
            "building": building.name or f"building {a.building + 1}",
            "building_height_m": a.height_m,
            "vehicle_alt_m": round(a.point[2], 2),
            "position": [round(float(lat), 7), round(float(lon), 7)],
            "log": self.logs[self.approach_log].path,
            "boot_s": round(a.boot_s, 2),
            "time_utc": _utc(a.time_s),
            "below_d_safe": a.distance_m < self.settings.vehicle.d_safe,
        }


def _share_dict(share: SortieShare) -> dict:
    lab = share.label
    return {"plan": share.plan, "sortie": [lab.sortie, lab.of],
            "vehicle": [lab.vehicle, lab.vehicles] if lab.vehicle is not None else None,
            "photos_planned": share.photos_planned, "share_m2": round(share.share_m2, 1),
            "covered_m2": round(share.covered_m2, 1), "ratio": round(share.ratio, 4)}  # fmt: skip


def _log_dict(log: FlightLog, flown: FlownFootprints) -> dict:
    t = log.track
    return {
        "path": log.path,
        "kind": log.kind,
        "autopilot": log.autopilot,
        "system_id": log.system_id,
        "positions": len(t),
        "photos": len(log.photos),
        "photo_message": log.photo_message,
        "airborne_s": round(_airborne_s(t), 1),
        "track_length_m": round(_length(flown.track), 1),
        "max_alt_m": round(float(t.alt.max()), 1) if len(t) else 0.0,
    }


def _airborne_s(track) -> float:
    """Seconds (vehicle clock) from the first to the last position above AIRBORNE_M."""
    up = np.flatnonzero(track.alt > AIRBORNE_M)
    return float(track.boot_s[up[-1]] - track.boot_s[up[0]]) if len(up) else 0.0


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def _utc(t: float) -> str | None:
    if not math.isfinite(t) or t < _PLAUSIBLE_UNIX_S:
        return None
    return dt.datetime.fromtimestamp(t, tz=dt.timezone.utc).isoformat(timespec="milliseconds")


def coverage_target(
    settings: SurveySettings, buildings: list[Obstacle] | None
) -> tuple[LocalFrame, BaseGeometry]:
    """The plan's coverage target (ENU) in a frame at the survey area's centroid.

    Parameters
    ----------
    settings
        The plan's settings.
    buildings
        Buildings with heights, or None (then only the plan's keep-out zones, or its
        geofence's exclusions, are keep-out).

    Returns
    -------
    (LocalFrame, geometry)
        The frame and the reachable ground to image (the target of the plan's coverage ratio).
    """
    keep = settings.keep_out_obstacles() + list(buildings or [])
    frame = frame_at_centroid(shapely.union_all(list(settings.areas)))
    parts = []
    for area in settings.areas:
        local, problem = local_problem(Area(area), keep, settings.imaging, settings.vehicle,
                                       settings.home, settings.seed, settings.boundary)  # fmt: skip
        reachable = extract_free_space(problem).reachable_all
        parts.append(frame.geometry_to_enu(local.geometry_to_lonlat(reachable)))
    return frame, shapely.union_all(parts)


def flown_footprints(
    log: FlightLog, frame: LocalFrame, settings: SurveySettings, fallback_heading_deg: float
) -> FlownFootprints:
    """The log's track and its photos' footprints in ``frame`` (see :mod:`.analysis`)."""
    t, p = log.track, log.photos
    e, n, _ = frame.to_enu(t.lon, t.lat, 0.0)
    track = np.column_stack([e, n, t.alt]) if len(t) else np.zeros((0, 3))
    pe, pn, _ = frame.to_enu(p.lon, p.lat, 0.0)
    heading = np.where(np.isfinite(p.yaw_deg), p.yaw_deg,
                       track_headings(t.time_s, e, n, p.time_s))  # fmt: skip
    heading = np.where(np.isfinite(heading), heading, fallback_heading_deg)
    img = settings.imaging
    size = (img.footprint_across, img.footprint_along)
    footprints = photo_footprints(pe, pn, p.alt, heading, size, img.altitude)
    centres = np.column_stack([pe, pn, p.alt]) if len(p) else np.zeros((0, 3))
    return FlownFootprints(track, centres, footprints)


def check_flight(
    logs: list[FlightLog],
    mission: Mission,
    plan: str,
    buildings: list[Obstacle] | None = None,
) -> FlightCheck:
    """Check the flights in ``logs`` against ``mission`` (read from the file ``plan``).

    Parameters
    ----------
    logs
        One or more logs of flights of the mission (their photos count together).
    mission
        The mission flown, from a ``.plan`` mavplan wrote (it needs the camera information); a
        sortie file is checked against its own share (:func:`check_flights`).
    plan
        The plan file's name, for messages and the report.
    buildings
        Buildings with heights; None: no closest approach, keep-out from the geofence only.

    Returns
    -------
    FlightCheck

    Raises
    ------
    InputError
        The plan has no camera information or survey area.
    """
    return check_flights(logs, [(plan, mission)], buildings)


def check_flights(
    logs: list[FlightLog],
    plans: Sequence[tuple[str, Mission]],
    buildings: list[Obstacle] | None = None,
) -> FlightCheck:
    """Check the flights in ``logs`` against one plan, or against sortie files of one survey.

    Parameters
    ----------
    logs
        The logs of the flights (their photos count together).
    plans
        (file name, mission) of each plan: one plan (a whole survey: against its target; one
        sortie: against its share), or several sortie files of one survey (every sortie: the
        whole survey's target; some: the union of their shares).
    buildings
        Buildings with heights; None: no closest approach, keep-out from the geofence only.

    Returns
    -------
    FlightCheck
        ``photos_planned`` those of the plans given; ``sorties`` each sortie's share and how
        much of it the photos of all the logs cover.

    Raises
    ------
    InputError
        A plan without camera information or survey area; several plans that are not sortie
        files of one survey, or one sortie given twice.

    Examples
    --------
    >>> check = check_flights([a, b], [("h-1.plan", m1), ("h-2.plan", m2)])    # doctest: +SKIP
    >>> check.scope, round(check.coverage.ratio, 3)                            # doctest: +SKIP
    ('survey', 0.991)
    """
    name, mission = plans[0]
    settings = survey_settings(mission, name)
    for other, m in plans[1:]:
        survey_settings(m, other)
    labels, complete = sortie_set(plans)
    frame, target = coverage_target(settings, buildings)
    meta = mission.metadata or {}
    direction = float(meta.get("direction_deg", 0.0) or 0.0)
    flown = tuple(flown_footprints(log, frame, settings, direction) for log in logs)
    footprints = [fp for f in flown for fp in f.footprints if fp is not None]
    # Plans written before ground coverage existed call free-space coverage "coverage_ratio".
    planned = meta.get("free_space_coverage", meta.get("coverage_ratio"))
    planned = float(planned) if isinstance(planned, (int, float)) else None
    scope, shares = "plan", ()
    if labels is not None:
        scope, target, planned, shares = _sortie_scope(plans, labels, complete, frame, settings,
                                                       target, footprints)  # fmt: skip
    coverage = ground_coverage(target, footprints)
    approach, which = _closest(logs, flown, frame, settings, buildings)
    return FlightCheck(
        plan=", ".join(n for n, _ in plans),
        logs=tuple(logs),
        settings=settings,
        frame=frame,
        photos_planned=sum(summarize(m).photos for _, m in plans),
        planned_coverage=planned,
        target=target,
        coverage=coverage,
        flown=flown,
        approach=approach,
        approach_log=which,
        buildings=tuple(buildings) if buildings is not None else None,
        plans=tuple(n for n, _ in plans),
        scope=scope,
        sorties=shares,
    )


def _sortie_scope(plans, labels, complete, frame, settings, target, footprints):
    """(scope, target, planned ratio, shares) of a check against sortie files: every sortie —
    the whole target, planned the share of it under all their planned photos; some — the
    union of their shares (all planned: no planned ratio)."""
    taken = shapely.union_all(footprints) if footprints else shapely.Polygon()
    shares = []
    planned_ground = []
    for (name, mission), label in zip(plans, labels):
        fps = planned_footprints(mission, frame, settings)
        share = shapely.intersection(target, shapely.union_all(fps)) if fps else shapely.Polygon()
        planned_ground.append(share)
        shares.append(SortieShare(name, label, summarize(mission).photos, float(share.area),
                                  float(shapely.intersection(share, taken).area)))  # fmt: skip
    if complete and len(plans) > 1:
        ratio = shapely.union_all(planned_ground).area / target.area if target.area > 0 else 1.0
        return "survey", target, round(float(ratio), 4), tuple(shares)
    scope = "sortie" if len(plans) == 1 else "sorties"
    return scope, shapely.union_all(planned_ground), None, tuple(shares)


def _closest(logs, flown, frame, settings, buildings) -> tuple[Approach | None, int]:
    """The closest approach of any log's track to a building, and that log's index."""
    approach, which = None, 0
    if buildings:
        fps = list(frame.geometry_to_enu(np.array([b.footprint for b in buildings], dtype=object)))
        heights = np.array([b.height for b in buildings], float)
        # A building home is on is where the vehicle takes off (a roof): heights are above home.
        e, n, _ = frame.to_enu(settings.home[1], settings.home[0], 0.0)
        home = (float(e), float(n))
        heights[shapely.covers(np.asarray(fps, dtype=object), shapely.Point(home))] = -math.inf
        for k, (log, f) in enumerate(zip(logs, flown)):
            a = closest_approach(f.track, log.track.time_s, log.track.boot_s, fps, heights, home)
            if a is not None and (approach is None or a.distance_m < approach.distance_m):
                approach, which = a, k
    return approach, which


def check_table(check: FlightCheck) -> str:
    """``mavplan check``'s text: aligned ``label  value`` rows."""
    data = check.as_dict()
    logs = data["logs"]
    rows: list[tuple[str, str]] = []
    for log in logs:
        rows.append(("flight log", f"{Path(log['path']).name}: {log['autopilot']}, "
                     f"{log['positions']} positions, {log['airborne_s'] / 60:.1f} min in the air, "
                     f"{log['track_length_m'] / 1000:.2f} km flown, max {log['max_alt_m']:.1f} m "
                     "above home"))  # fmt: skip
    taken, planned = data["photos"]["taken"], data["photos"]["planned"]
    sources = sorted({log["photo_message"] for log in logs if log["photo_message"]})
    share = f": {100 * taken / planned:.0f} %" if planned else ""
    rows.append(("photos", f"{taken} taken{' (' + ', '.join(sources) + ')' if sources else ''}, "
                 f"{planned} planned{share}"))  # fmt: skip
    cov = data["coverage"]
    planned_ratio = cov["planned_ratio"]
    notes = [_scope_text(check)] if check.scope != "plan" else []
    if planned_ratio is not None:
        notes.append(f"planned {planned_ratio:.3f}")
    rows.append(("ground covered", f"{cov['ratio']:.3f} of {cov['target_m2']:,.0f} m²"
                 + (f" ({'; '.join(notes)})" if notes else "")))
    if len(check.sorties) > 1:
        for share in check.sorties:
            rows.append((share.label.text(), f"{Path(share.plan).name}: {share.photos_planned} "
                         f"photos planned, {share.ratio:.3f} of its {share.share_m2:,.0f} m² "
                         "covered"))  # fmt: skip
    gaps = data["gaps"]
    if gaps:
        big = gaps[0]
        rows.append(("gaps", f"{len(gaps)}, {data['gap_area_m2']:,.0f} m² (largest "
                     f"{big['area_m2']:,.0f} m² around {big['centroid'][0]:.6f}, "
                     f"{big['centroid'][1]:.6f})"))  # fmt: skip
    else:
        rows.append(("gaps", "none"))
    rows.append(("closest approach", _approach_text(data)))
    if data["refly"]:
        r = data["refly"]
        rows.append(("re-fly", f"{r['file']}: {r['items']} items, {r['sweeps']} sweeps, "
                     f"{r['photos']} photos, {r['path_length_m'] / 1000:.2f} km, "
                     f"~{r['flight_time_s'] / 60:.1f} min, covers {r['gap_coverage']:.3f} of "
                     "the gaps"))  # fmt: skip
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def _scope_text(check: FlightCheck) -> str:
    """What the ground covered is measured over, for a check against sortie files."""
    if check.scope == "sortie":
        return f"{check.sorties[0].label.text()}: its share of the survey"
    if check.scope == "survey":
        return f"the whole survey, {len(check.sorties)} sorties"
    return f"the shares of {len(check.sorties)} sorties"


def _approach_text(data: dict) -> str:
    a = data["closest_approach"]
    if a is None:
        if "buildings given" in data["coverage"]["target"]:
            return "never airborne near a building given"
        return "not checked (give the buildings with --obstacles)"
    when = f"{a['boot_s']:.1f} s after boot" + (f", {a['time_utc']}" if a["time_utc"] else "")
    warn = " — closer than D_safe" if a["below_d_safe"] else ""
    if a["distance_m"] == 0:
        where = f"through {a['building']}"
    elif a["kind"] == "above":
        where = f"{a['distance_m']:.2f} m above the roof of {a['building']}"
    else:
        where = f"{a['distance_m']:.2f} m beside {a['building']}"
    return (f"{where} ({a['building_height_m']:g} m tall) at {a['vehicle_alt_m']:.1f} m above "
            f"home, {when}; D_safe {data['d_safe_m']:g} m{warn}")
