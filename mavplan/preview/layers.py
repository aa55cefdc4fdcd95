"""What a preview draws, computed once from a mission file for every renderer (PNG, HTML).

The flown path is read back from the mission items alone, as the autopilot will fly them
(:func:`mavplan.mission.flown.flight_pieces`), not from the planner's internal legs: the picture
shows what is in the file, so a ``.plan`` edited in QGC or a ``.waypoints`` from Mission Planner
preview just as faithfully. Photo centres are placed along each sweep as
:func:`mavplan.metrics.photo_offsets` counts them (start line, every trigger distance, end line).

Everything is in metres in the ENU frame at home (:class:`mavplan.geodesy.LocalFrame`), the frame
the autopilot flies in.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from ..formats import read_mission
from ..geodesy import LocalFrame
from ..inputs import read_obstacles
from ..metrics import DARK_REASONS
from ..mission.flown import flight_pieces, photo_centres
from ..mission.items import Mission
from ..mission.summary import KeyFigures, key_figures

if TYPE_CHECKING:
    from .terrain import TerrainLayers

# A leg counts as a climb when it is flown this much above the survey altitude (altimeter-level
# differences are not climbs).
CLIMB_TOLERANCE_M = 0.5
# Buildings farther than this from the path or the AOI are not drawn (they only slow rendering).
BUILDING_MARGIN_M = 150.0


@dataclass(frozen=True)
class PreviewLayers:
    """The drawable layers, ENU metres at home; polygons are shapely, paths (n, 3) arrays.

    ``climbs`` are the path segments flown above the survey altitude (over buildings, the paper's
    "top" option, §3.6), drawn over the connections they belong to. ``dark`` is the ground to
    image no photo covers, by reason (:data:`mavplan.metrics.DARK_REASONS` order, reasons with
    none left out): (reason, its polygons, its area in m²).
    """

    frame: LocalFrame
    title: str
    figures: KeyFigures
    aoi: tuple[Polygon, ...] = ()
    buildings: tuple[tuple[Polygon, float], ...] = ()
    exclusions: tuple[Polygon, ...] = ()
    inclusions: tuple[Polygon, ...] = ()
    dark: tuple[tuple[str, tuple[Polygon, ...], float], ...] = ()
    sweeps: tuple[np.ndarray, ...] = ()
    connections: tuple[np.ndarray, ...] = ()
    climbs: tuple[np.ndarray, ...] = ()
    photos: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    home: tuple[float, float] = (0.0, 0.0)
    start: tuple[float, float] | None = None
    end: tuple[float, float] | None = None
    survey_altitude: float | None = None
    details: tuple[tuple[str, str], ...] = ()
    # A flight drawn over the plan (``mavplan preview --track``): its tracks (n, 3), the
    # photos it reported (m, 3) and their footprints on the ground.
    flown: tuple[np.ndarray, ...] = ()
    shots: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    shot_footprints: tuple[Polygon, ...] = ()
    # The vehicle a sortie file is for (``mavplan plan --vehicles``, 1-based): its sweeps are
    # drawn in that vehicle's colour (:func:`.style.palette`).
    vehicle: int | None = None
    # The ground under the plan and its altitude profile (with a DEM: preview --terrain).
    terrain: TerrainLayers | None = None

    def bounds(self) -> tuple[float, float, float, float]:
        """(min e, min n, max e, max n) of everything but the buildings, with margins."""
        xs: list[np.ndarray] = [np.array([self.home[0]])]
        ys: list[np.ndarray] = [np.array([self.home[1]])]
        for piece in (*self.sweeps, *self.connections, *self.flown):
            xs.append(piece[:, 0])
            ys.append(piece[:, 1])
        for poly in (*self.aoi, *self.exclusions, *self.inclusions):
            ring = np.asarray(poly.exterior.coords)
            xs.append(ring[:, 0])
            ys.append(ring[:, 1])
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        span = max(x.max() - x.min(), y.max() - y.min())
        pad = max(20.0, 0.04 * span)
        # A strip below the drawing for the scale bar, so it never hides home or the path.
        strip = 0.07 * span + pad
        return (
            float(x.min() - pad),
            float(y.min() - strip),
            float(x.max() + pad),
            float(y.max() + pad),
        )

    @property
    def start_label(self) -> str:
        """Survey start on a survey; a mission without sweeps just has a first waypoint."""
        return "survey start" if self.sweeps else "first waypoint"

    @property
    def end_label(self) -> str:
        return "survey end" if self.sweeps else "last waypoint"

    def to_lonlat(self, points) -> np.ndarray:
        """(n, 2+) ENU points → (n, 2) [lon, lat] degrees (for GeoJSON and Leaflet)."""
        pts = np.asarray(points, float).reshape(-1, np.shape(points)[-1])
        lon, lat = self.frame.surface_to_geodetic(pts[:, 0], pts[:, 1])
        return np.column_stack([np.atleast_1d(lon), np.atleast_1d(lat)])


def mission_layers(
    mission: Mission,
    *,
    obstacles: list | None = None,
    title: str = "",
) -> PreviewLayers:
    """All layers of ``mission`` (+ buildings from ``obstacles``, :class:`mavplan.model.Obstacle`).

    The AOI comes from the file's ``mavplan`` block (``aoi``, [lat, lon]); exclusions and the
    inclusion boundary from its geofence (mavplan writes the inflated keep-out zones there).
    """
    home_lat, home_lon, _ = mission.home
    frame = LocalFrame(home_lat, home_lon, 0.0)
    meta = mission.metadata or {}

    def enu_points(points) -> np.ndarray:
        arr = np.asarray(points, float).reshape(-1, 3)
        e, n, _ = frame.to_enu(arr[:, 1], arr[:, 0], 0.0)
        return np.column_stack([e, n, arr[:, 2]])

    def enu_ring(latlon) -> np.ndarray:
        arr = np.asarray(latlon, float).reshape(-1, 2)
        e, n, _ = frame.to_enu(arr[:, 1], arr[:, 0], 0.0)
        return np.column_stack([e, n])

    def enu_polygon(latlon, holes=()) -> Polygon | None:
        if len(latlon) < 3:
            return None
        return _valid_polygon(Polygon(enu_ring(latlon), [enu_ring(h) for h in holes]))

    pieces = flight_pieces(mission)
    sweeps = tuple(enu_points(p.points) for p in pieces if p.kind == "sweep")
    triggers = [p.trigger_distance for p in pieces if p.kind == "sweep"]
    connections = tuple(enu_points(p.points) for p in pieces if p.kind == "connection")
    photos = [photo_centres(s, t) for s, t in zip(sweeps, triggers)]

    survey_alt = meta.get("altitude_m")
    if not isinstance(survey_alt, (int, float)) and sweeps:
        survey_alt = float(np.median(np.concatenate([s[:, 2] for s in sweeps])))
    # A terrain-following plan's altitudes follow the ground, not one level: its climbs show in
    # the altitude profile (preview --terrain), not as legs above the survey altitude.
    level = survey_alt if "terrain" not in meta else None
    climbs = tuple(_climbs(connections, level)) if level is not None else ()

    # The survey area; a re-fly plan (`mavplan check -o`) has one per part in survey_areas.
    rings = meta.get("survey_areas") if isinstance(meta.get("survey_areas"), list) else None
    rings = rings or ([meta["aoi"]] if isinstance(meta.get("aoi"), list) else [])
    aoi = tuple(p for p in (enu_polygon(r) for r in rings) if p is not None)
    exclusions = []
    inclusions = []
    for fence in mission.fence_polygons:
        poly = enu_polygon(fence.vertices)
        if poly is not None:
            (inclusions if fence.inclusion else exclusions).append(poly)
    for circle in mission.fence_circles:
        e, n, _ = frame.to_enu(circle.center[1], circle.center[0], 0.0)
        disc = Point(float(e), float(n)).buffer(circle.radius, quad_segs=16)
        (inclusions if circle.inclusion else exclusions).append(disc)

    start = end = None
    if sweeps:  # where the survey begins and ends (home is drawn on its own)
        start, end = tuple(sweeps[0][0, :2]), tuple(sweeps[-1][-1, :2])
    else:
        airborne = [q for piece in pieces for q in piece.points if q[2] > 0]
        if airborne:
            start = tuple(enu_points([airborne[0]])[0, :2])
            end = tuple(enu_points([airborne[-1]])[0, :2])

    figures = key_figures(mission, survey_alt)
    layers = PreviewLayers(
        frame=frame,
        title=title,
        figures=figures,
        aoi=aoi,
        exclusions=tuple(exclusions),
        inclusions=tuple(inclusions),
        dark=_dark_ground(meta, enu_polygon),
        sweeps=sweeps,
        connections=connections,
        climbs=climbs,
        photos=np.vstack(photos) if photos else np.zeros((0, 3)),
        start=start,
        end=end,
        survey_altitude=float(survey_alt) if survey_alt is not None else None,
        details=_details(mission, meta),
        vehicle=_vehicle(meta),
    )
    if obstacles:
        layers = _with_buildings(layers, obstacles)
    return layers


def _dark_ground(meta: dict, enu_polygon) -> tuple[tuple[str, tuple[Polygon, ...], float], ...]:
    """The ``mavplan`` block's dark ground (``dark_ground``: per reason, polygons as [lat, lon]
    rings, outer first; ``dark_ground_m2``: their areas) in the preview's frame."""
    shapes, areas = meta.get("dark_ground"), meta.get("dark_ground_m2")
    if not isinstance(shapes, dict):
        return ()
    out = []
    for reason in DARK_REASONS:
        polys = []
        for rings in shapes.get(reason) or ():
            try:
                poly = enu_polygon(rings[0], rings[1:])
            except (IndexError, KeyError, TypeError, ValueError):
                continue  # an edited or damaged block: draw what can be drawn
            if poly is not None:
                polys.append(poly)
        area = areas.get(reason) if isinstance(areas, dict) else None
        if polys:
            out.append((reason, tuple(polys), float(area) if area is not None else
                        sum(p.area for p in polys)))  # fmt: skip
    return tuple(out)


def _details(mission: Mission, meta: dict) -> tuple[tuple[str, str], ...]:
    """The plan's settings worth a second look (label, value), from the items and ``mavplan``."""
    rows = [
        ("firmware", mission.firmware),
        ("mission items", str(len(mission.items))),
        ("fence polygons", str(len(mission.fence_polygons))),
    ]
    for key, label, unit in (
        ("footprint_m", "footprint (across x along)", " m"),
        ("spacing_m", "sweep spacing", " m"),
        ("trigger_distance_m", "trigger distance", " m"),
        ("side_overlap_pct", "side overlap", " %"),
        ("front_overlap_pct", "front overlap", " %"),
        ("direction_deg", "sweep heading", "°"),
        ("d_safe_m", "D_safe", " m"),
        ("area_m2", "area", " m²"),
    ):
        value = meta.get(key)
        if isinstance(value, list):
            rows.append((label, " x ".join(f"{v:.1f}" for v in value) + unit))
        elif isinstance(value, (int, float)):
            rows.append((label, f"{value:,.1f}{unit}" if key == "area_m2" else f"{value:g}{unit}"))
    return tuple(rows)


def _vehicle(meta: dict) -> int | None:
    """The vehicle of the block's ``vehicle`` [v, K], when it has one."""
    value = meta.get("vehicle")
    if isinstance(value, list) and value and isinstance(value[0], int) and value[0] >= 1:
        return value[0]
    return None


def _valid_polygon(poly: Polygon) -> Polygon | None:
    """A drawable polygon: self-intersecting rings repaired, the largest part kept."""
    if poly.is_valid:
        return poly if not poly.is_empty else None
    fixed = shapely.make_valid(poly)
    parts = [g for g in getattr(fixed, "geoms", [fixed]) if isinstance(g, Polygon)]
    return max(parts, key=lambda g: g.area) if parts else None


def _climbs(connections, survey_alt: float):
    """Runs of connection segments flown above the survey altitude, horizontal extent > 0.

    The takeoff climb and the final descent are vertical (no horizontal extent): not drawn.
    """
    for piece in connections:
        above = (piece[:-1, 2] > survey_alt + CLIMB_TOLERANCE_M) | (
            piece[1:, 2] > survey_alt + CLIMB_TOLERANCE_M
        )
        horizontal = np.linalg.norm(np.diff(piece[:, :2], axis=0), axis=1) > 0.5
        flags = above & horizontal
        i = 0
        while i < len(flags):
            if not flags[i]:
                i += 1
                continue
            j = i
            while j + 1 < len(flags) and flags[j + 1]:
                j += 1
            yield piece[i : j + 2]
            i = j + 1


def _with_buildings(layers: PreviewLayers, obstacles: list) -> PreviewLayers:
    """Add the buildings near the path or the AOI, in ENU, with their heights."""
    buildings = [o for o in obstacles if math.isfinite(o.height)]
    if not buildings:
        return layers
    footprints = layers.frame.geometry_to_enu(
        np.array([o.footprint for o in buildings], dtype=object)
    )
    minx, miny, maxx, maxy = layers.bounds()
    view = shapely.box(minx, miny, maxx, maxy).buffer(BUILDING_MARGIN_M)
    near = shapely.intersects(footprints, view)
    kept = tuple(
        (fp, float(o.height))
        for fp, o, k in zip(footprints, buildings, near)
        if k and not fp.is_empty
    )
    return replace(layers, buildings=kept)


def read_layers(
    path: str | os.PathLike[str],
    *,
    obstacles_path: str | os.PathLike[str] | None = None,
    height_key: str = "height",
    default_height: float | None = None,
) -> PreviewLayers:
    """Read a ``.plan`` / ``.waypoints`` (and optionally buildings) into preview layers."""
    mission = read_mission(path)
    obstacles = (
        read_obstacles(obstacles_path, height_key, default_height) if obstacles_path else None
    )
    return mission_layers(mission, obstacles=obstacles, title=os.path.basename(os.fspath(path)))


__all__ = [
    "PreviewLayers",
    "mission_layers",
    "photo_centres",
    "read_layers",
]
