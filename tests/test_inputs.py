"""mavplan.inputs: every supported format parses to the same area, and bad input says why."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from examples import DATA, MISSIONS
from pyproj import Geod
from shapely.geometry import Polygon

from mavplan.errors import InputError
from mavplan.inputs import read_area, read_no_fly_zones, read_obstacles
from mavplan.model import Area, Obstacle

# City data (tests/data/SOURCES.md): the files, and the figures their converter wrote about them.
HELSINKI = MISSIONS / "helsinki_centre"
KOTKA = DATA / "kotka_karhula"
CITIES = {"helsinki": (HELSINKI, DATA / "helsinki_centre/stats.json"),
          "kotka": (KOTKA, KOTKA / "stats.json")}  # fmt: skip

# A 555 m x 556 m block in central Helsinki with a courtyard hole, (lon, lat).
OUTER = [(24.94, 60.165), (24.95, 60.165), (24.95, 60.17), (24.94, 60.17), (24.94, 60.165)]
HOLE = [(24.944, 60.166), (24.946, 60.166), (24.946, 60.168), (24.944, 60.168), (24.944, 60.166)]
TRIANGLE = [(24.94, 60.165), (24.95, 60.17), (24.94, 60.17)]
BOWTIE = [(24.94, 60.165), (24.95, 60.17), (24.95, 60.165), (24.94, 60.17), (24.94, 60.165)]

KML_NS = 'xmlns="http://www.opengis.net/kml/2.2"'


def ring(points: list[tuple[float, float]]) -> list[list[float]]:
    return [list(p) for p in points]


def polygon(*rings: list[tuple[float, float]]) -> dict[str, Any]:
    return {"type": "Polygon", "coordinates": [ring(r) for r in rings]}


def feature(geometry: dict[str, Any] | None, **properties: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def collection(*features: dict[str, Any]) -> dict[str, Any]:
    return {"type": "FeatureCollection", "features": list(features)}


def kml(outer: str, *inner: str, namespace: str = KML_NS, wrapper: str = "Placemark") -> str:
    holes = "".join(
        f"<innerBoundaryIs><LinearRing><coordinates>{c}</coordinates></LinearRing>"
        "</innerBoundaryIs>"
        for c in inner
    )
    return (
        f'<?xml version="1.0" encoding="UTF-8"?><kml {namespace}><Document><{wrapper}>'
        f"<name>block</name><Polygon><outerBoundaryIs><LinearRing><coordinates>{outer}"
        f"</coordinates></LinearRing></outerBoundaryIs>{holes}</Polygon></{wrapper}>"
        "</Document></kml>"
    )


def kml_coords(points: list[tuple[float, float]], sep: str = ",", alt: bool = False) -> str:
    return "\n ".join(sep.join(map(str, (*p, 0.0) if alt else p)) for p in points)


def latlon(points: list[tuple[float, float]]) -> list[list[float]]:
    return [[lat, lon] for lon, lat in points[:-1]]  # QGC: [lat, lon], ring left open


def plan(items: list[Any] | None = None, fences: list[Any] | None = None, version: int = 2) -> Any:
    return {
        "fileType": "Plan",
        "groundStation": "QGroundControl",
        "version": 1,
        "mission": {"version": 2, "items": items or [], "plannedHomePosition": [60.1, 24.9, 0]},
        "geoFence": {"version": version, "circles": [], "polygons": fences or []},
        "rallyPoints": {"version": 2, "points": []},
    }


def survey(points: list[tuple[float, float]]) -> dict[str, Any]:
    return {
        "type": "ComplexItem",
        "complexItemType": "survey",
        "version": 5,
        "polygon": latlon(points),
    }


def fence(points: list[tuple[float, float]], inclusion: bool = True) -> dict[str, Any]:
    return {"inclusion": inclusion, "polygon": latlon(points), "version": 1}


WAYPOINT = {"type": "SimpleItem", "command": 16, "params": [0, 0, 0, 0, 60.1, 24.9, 50]}


def write(tmp_path: Path, name: str, content: Any) -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_text(json.dumps(content), encoding="utf-8")
    return path


def assert_block(area: Area, holes: int) -> None:
    """The parsed area is OUTER (in lon, lat order) with ``holes`` copies of HOLE."""
    assert isinstance(area, Area)
    assert area.polygon.equals(Polygon(OUTER, [HOLE] * holes))
    min_lon, min_lat, max_lon, max_lat = area.polygon.bounds
    assert (min_lon, min_lat, max_lon, max_lat) == (24.94, 60.165, 24.95, 60.17)
    assert len(area.polygon.interiors) == holes
    if holes:
        assert area.polygon.interiors[0].bounds == (24.944, 60.166, 24.946, 60.168)


# --- areas that parse ----------------------------------------------------------------------

GOOD_AREAS = [
    pytest.param("a.geojson", polygon(OUTER, HOLE), 1, id="geojson-polygon"),
    pytest.param(
        "a.geojson",
        {"type": "MultiPolygon", "coordinates": [polygon(OUTER, HOLE)["coordinates"]]},
        1,
        id="geojson-multipolygon-of-one",
    ),
    pytest.param("a.json", feature(polygon(OUTER, HOLE), name="block"), 1, id="geojson-feature"),
    pytest.param("a.geojson", collection(feature(polygon(OUTER))), 0, id="geojson-collection"),
    pytest.param(
        "a.GeoJSON",
        collection(
            feature({"type": "Point", "coordinates": [24.9, 60.1]}), feature(polygon(OUTER))
        ),
        0,
        id="geojson-collection-ignores-markers",
    ),
    pytest.param("a.kml", kml(kml_coords(OUTER), kml_coords(HOLE)), 1, id="kml-namespaced"),
    pytest.param(
        "a.kml",
        kml(kml_coords(OUTER, alt=True), kml_coords(HOLE, sep=", "), namespace=""),
        1,
        id="kml-no-namespace-alt-and-spaces",
    ),
    pytest.param(
        "a.kml",
        kml(kml_coords(OUTER), wrapper="Folder").replace("<Folder>", "<Folder><Point/>"),
        0,
        id="kml-nested",
    ),
    pytest.param("a.plan", plan([WAYPOINT, survey(OUTER)]), 0, id="plan-survey"),
    pytest.param(
        "a.plan",
        plan(fences=[fence(BOWTIE, inclusion=False), fence(OUTER), fence(HOLE)]),
        0,
        id="plan-first-inclusion-fence",
    ),
    pytest.param(
        "a.plan",
        plan([survey(OUTER)], fences=[fence(HOLE)]),
        0,
        id="plan-survey-beats-fence",
    ),
    pytest.param("a.json", plan([survey(OUTER)]), 0, id="plan-saved-as-json"),
]


@pytest.mark.parametrize(("name", "content", "holes"), GOOD_AREAS)
def test_read_area_formats(tmp_path: Path, name: str, content: Any, holes: int) -> None:
    assert_block(read_area(write(tmp_path, name, content)), holes)


@pytest.mark.parametrize(
    ("name", "content", "expected"),
    [
        ("block.geojson", feature(polygon(OUTER), name="Kamppi"), "Kamppi"),
        ("block.geojson", polygon(OUTER), "block"),
        ("block.kml", kml(kml_coords(OUTER)), "block"),
        ("block.plan", plan([survey(OUTER)]), "block"),
    ],
)
def test_area_name(tmp_path: Path, name: str, content: Any, expected: str) -> None:
    assert read_area(write(tmp_path, name, content)).name == expected


def test_read_area_accepts_str_path(tmp_path: Path) -> None:
    assert_block(read_area(str(write(tmp_path, "a.geojson", polygon(OUTER)))), 0)


# --- city data -----------------------------------------------------------------------------


def test_helsinki_area() -> None:
    area = read_area(HELSINKI / "aoi.geojson")
    assert area.name == "helsinki_centre_aoi"
    assert area.polygon.bounds == (24.9385, 60.1655, 24.951, 60.1725)
    m2 = abs(Geod(ellps="WGS84").geometry_area_perimeter(area.polygon)[0])
    assert m2 == pytest.approx(541208, rel=1e-3)


def test_kotka_area_is_its_concave_outline() -> None:
    stats = json.loads((KOTKA / "stats.json").read_text())
    area = read_area(KOTKA / "aoi.geojson")
    assert area.name == "kotka_karhula_aoi"
    assert len(area.polygon.exterior.coords) - 1 == stats["aoi_n_vertices"]
    assert area.polygon.area < 0.7 * area.polygon.convex_hull.area
    m2 = abs(Geod(ellps="WGS84").geometry_area_perimeter(area.polygon)[0])
    assert m2 == pytest.approx(stats["aoi_area_m2"], rel=1e-3)


@pytest.mark.parametrize(("city", "count"), [("helsinki", 446), ("kotka", 439)])
def test_city_buildings(city: str, count: int) -> None:
    folder, stats_file = CITIES[city]
    stats = json.loads(stats_file.read_text())
    obstacles = read_obstacles(folder / "buildings.geojson")
    assert len(obstacles) == count == stats["n_buildings"]
    assert all(isinstance(o, Obstacle) and o.footprint.is_valid for o in obstacles)
    assert all(0 < o.height < math.inf for o in obstacles)
    assert min(o.height for o in obstacles) == stats["height_min_m"]
    assert max(o.height for o in obstacles) == stats["height_max_m"]
    assert all(o.name and not o.name.startswith("feature ") for o in obstacles)


def test_helsinki_buildings_keep_courtyards() -> None:
    obstacles = read_obstacles(HELSINKI / "buildings.geojson")
    assert obstacles[1].name == "way/8033120"  # Ateneum
    assert any(o.footprint.interiors for o in obstacles)


# --- obstacles and no-fly zones ------------------------------------------------------------


def test_obstacles_heights_names_and_parts(tmp_path: Path) -> None:
    multi = {
        "type": "MultiPolygon",
        "coordinates": [polygon(OUTER, HOLE)["coordinates"], polygon(TRIANGLE)["coordinates"]],
    }
    doc = collection(
        {**feature(polygon(OUTER), height=12), "id": 7},
        feature(multi, id="b2", height="30.5"),
        feature(polygon(HOLE), name="kiosk", height=0),
        feature(polygon(OUTER), height=3.25),
    )
    obstacles = read_obstacles(write(tmp_path, "b.geojson", doc))
    assert [(o.name, o.height) for o in obstacles] == [
        ("7", 12.0),
        ("b2", 30.5),
        ("b2", 30.5),
        ("kiosk", 0.0),
        ("feature 3", 3.25),
    ]
    assert len(obstacles[1].footprint.interiors) == 1
    assert not any(o.is_no_fly_zone for o in obstacles)


@pytest.mark.parametrize(
    ("properties", "kwargs", "height"),
    [
        ({"height": 20}, {"default_height": 9.0}, 20.0),
        ({}, {"default_height": 9.0}, 9.0),
        ({"height": None}, {"default_height": 9}, 9.0),
        ({"height": "tall"}, {"default_height": 9.0}, 9.0),
        ({"roof_m": " 14 "}, {"height_key": "roof_m"}, 14.0),
        ({"height": "1e1"}, {}, 10.0),
    ],
)
def test_obstacle_height_sources(
    tmp_path: Path, properties: dict[str, Any], kwargs: dict[str, Any], height: float
) -> None:
    path = write(tmp_path, "b.geojson", collection(feature(polygon(OUTER), **properties)))
    [obstacle] = read_obstacles(path, **kwargs)
    assert obstacle.height == height


def test_empty_obstacle_file_is_no_obstacles(tmp_path: Path) -> None:
    assert read_obstacles(write(tmp_path, "b.geojson", collection())) == []


def test_no_fly_zones(tmp_path: Path) -> None:
    doc = collection(feature(polygon(OUTER, HOLE), name="airport"), feature(polygon(HOLE)))
    zones = read_no_fly_zones(write(tmp_path, "nfz.geojson", doc))
    assert [z.name for z in zones] == ["airport", "feature 1"]
    assert all(z.height == math.inf and z.is_no_fly_zone for z in zones)
    assert len(zones[0].footprint.interiors) == 1


# --- bad input -----------------------------------------------------------------------------

Reader = Callable[..., Any]
# Tokyo written the wrong way round for whichever format it is put in.
TOKYO_SWAPPED = [(35.68, 139.76), (35.69, 139.76), (35.69, 139.77), (35.68, 139.76)]
HUGE = [(24.0, 0.0), (24.2, 0.0), (24.2, 0.2), (24.0, 0.2), (24.0, 0.0)]
WIDE = [(24.0, 60.0), (24.4, 60.0), (24.4, 60.01), (24.0, 60.01), (24.0, 60.0)]
TALL = [(24.0, 60.0), (24.01, 60.0), (24.01, 60.2), (24.0, 60.2), (24.0, 60.0)]
OUTSIDE = [(24.96, 60.166), (24.97, 60.166), (24.97, 60.168), (24.96, 60.166)]


def nfz(path: Path) -> Any:
    return read_no_fly_zones(path)


BAD = [
    # coordinates
    pytest.param(
        "a.geojson",
        polygon(TOKYO_SWAPPED),
        read_area,
        {},
        [
            "a.geojson",
            "point 0 of the outer ring [35.68, 139.76]",
            "latitude 139.76 is outside",
            "looks like (lat, lon) order; GeoJSON wants [lon, lat]",
        ],
        id="geojson-swapped",
    ),
    pytest.param(
        "a.kml",
        kml(kml_coords(TOKYO_SWAPPED)),
        read_area,
        {},
        ["first <Polygon>", "point 0 of the outer ring", "looks like (lat, lon) order; KML wants"],
        id="kml-swapped",
    ),
    pytest.param(
        "a.plan",
        plan([survey(TOKYO_SWAPPED)]),
        read_area,
        {},
        [
            "mission item 0 (survey)",
            "latitude 139.76",
            "looks like (lon, lat) order; QGC .plan wants [lat, lon]",
        ],
        id="plan-swapped",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(TOKYO_SWAPPED), height=5)),
        read_obstacles,
        {},
        ["b.geojson: feature 0", "looks like (lat, lon) order"],
        id="obstacle-swapped",
    ),
    pytest.param(
        "z.geojson",
        collection(feature(polygon(TOKYO_SWAPPED))),
        nfz,
        {},
        ["z.geojson: feature 0", "looks like (lat, lon) order"],
        id="nfz-swapped",
    ),
    pytest.param(
        "a.geojson",
        polygon([(200.0, 10.0), (201.0, 10.0), (201.0, 11.0)]),
        read_area,
        {},
        ["longitude 200.0 is outside [-180, 180]", "must be WGS84 degrees"],
        id="lon-out-of-range",
    ),
    pytest.param(
        "a.geojson",
        polygon([(385000.0, 6672000.0), (386000.0, 6672000.0), (386000.0, 6673000.0)]),
        read_area,
        {},
        [
            "latitude 6672000.0 is outside",
            "longitude 385000.0 is outside",
            "projected",
            "EPSG:4326",
        ],
        id="projected-metres",
    ),
    pytest.param(
        "a.geojson",
        '{"type": "Polygon", "coordinates": [[[24.94, NaN], [24.95, 60.1], [24.95, 60.2]]]}',
        read_area,
        {},
        ["point 0 of the outer ring", "finite", "nan"],
        id="nan-coordinate",
    ),
    pytest.param(
        "a.geojson",
        polygon([("24.94", 60.1), (24.95, 60.1), (24.95, 60.2)]),
        read_area,
        {},
        ["'24.94' is not a number"],
        id="string-coordinate",
    ),
    pytest.param(
        "a.geojson",
        {"type": "Polygon", "coordinates": [[[24.94], [24.95, 60.1], [24.95, 60.2]]]},
        read_area,
        {},
        ["point 0 of the outer ring is [24.94]", "two numbers"],
        id="short-position",
    ),
    pytest.param(
        "a.kml",
        kml("24.94,60.165 abc,60.165 24.95,60.17"),
        read_area,
        {},
        ["point 1 of the outer ring", "'abc' is not a number", "KML wants lon,lat[,alt]"],
        id="kml-bad-number",
    ),
    pytest.param(
        "a.geojson",
        polygon(OUTER, [(24.944, 60.166), (24.946, 200.0), (24.946, 60.168)]),
        read_area,
        {},
        ["point 1 of hole 1", "latitude 200.0"],
        id="hole-out-of-range",
    ),
    # geometry
    pytest.param(
        "a.geojson",
        {"type": "Polygon", "coordinates": []},
        read_area,
        {},
        ["geometry is empty"],
        id="empty-polygon",
    ),
    pytest.param(
        "a.geojson",
        {"type": "Polygon", "coordinates": [[]]},
        read_area,
        {},
        ["outer ring is empty"],
        id="empty-ring",
    ),
    pytest.param(
        "a.geojson",
        {"type": "MultiPolygon", "coordinates": []},
        read_area,
        {},
        ["geometry is empty"],
        id="empty-multipolygon",
    ),
    pytest.param(
        "a.kml",
        kml(""),
        read_area,
        {},
        ["outer ring is empty"],
        id="kml-empty-coordinates",
    ),
    pytest.param(
        "a.geojson",
        polygon([(24.94, 60.1), (24.95, 60.1), (24.94, 60.1)]),
        read_area,
        {},
        ["outer ring has 2 distinct vertices; a polygon needs at least 3"],
        id="two-vertices",
    ),
    pytest.param(
        "a.plan",
        plan([survey([(24.94, 60.1), (24.95, 60.1), (24.95, 60.1)])]),
        read_area,
        {},
        ["mission item 0 (survey)", "2 distinct vertices"],
        id="plan-two-vertices",
    ),
    pytest.param(
        "a.geojson",
        feature({"type": "Point", "coordinates": [24.9, 60.1]}),
        read_area,
        {},
        ["feature 0", "found a Point; expected a Polygon or MultiPolygon"],
        id="point",
    ),
    pytest.param(
        "a.geojson",
        {"type": "LineString", "coordinates": [[24.9, 60.1], [24.91, 60.1]]},
        read_area,
        {},
        ["found a LineString"],
        id="linestring",
    ),
    pytest.param(
        "a.geojson",
        collection(
            *[feature({"type": "LineString", "coordinates": ring(OUTER)})] * 2, feature(None)
        ),
        read_area,
        {},
        ["contains no polygon (found 2 LineString, 1 no geometry)", "one Polygon feature"],
        id="collection-without-polygon",
    ),
    pytest.param(
        "a.geojson",
        collection(),
        read_area,
        {},
        ["contains no polygon;"],
        id="empty-collection",
    ),
    pytest.param(
        "a.geojson",
        feature(None),
        read_area,
        {},
        ["feature 0: has no geometry (null)"],
        id="null-geometry",
    ),
    pytest.param(
        "a.kml",
        "<kml><Placemark><Point><coordinates>24.9,60.1</coordinates></Point></Placemark></kml>",
        read_area,
        {},
        ["no <Polygon> in the KML (found Point)"],
        id="kml-point",
    ),
    pytest.param(
        "a.kml",
        "<kml><Polygon><innerBoundaryIs/></Polygon></kml>",
        read_area,
        {},
        ["no outerBoundaryIs/LinearRing/coordinates"],
        id="kml-no-outer",
    ),
    pytest.param(
        "b.geojson",
        collection(feature({"type": "Point", "coordinates": [24.9, 60.1]}, id="mast", height=30)),
        read_obstacles,
        {},
        ["feature 0 (id 'mast')", "found a Point"],
        id="obstacle-point",
    ),
    pytest.param(
        "z.geojson",
        collection(
            feature(polygon(OUTER)), feature({"type": "LineString", "coordinates": ring(OUTER)})
        ),
        nfz,
        {},
        ["feature 1", "found a LineString"],
        id="nfz-linestring",
    ),
    pytest.param(
        "a.geojson",
        polygon(BOWTIE),
        read_area,
        {},
        ["polygon is invalid: self-intersection near lat 60.16750, lon 24.94500"],
        id="self-intersection",
    ),
    pytest.param(
        "a.plan",
        plan(fences=[fence(BOWTIE)]),
        read_area,
        {},
        ["geoFence polygon 0", "self-intersection near lat 60.16750, lon 24.94500"],
        id="plan-fence-self-intersection",
    ),
    pytest.param(
        "b.geojson",
        collection(
            feature(polygon(OUTER), height=1), feature(polygon(BOWTIE), name="bow", height=1)
        ),
        read_obstacles,
        {},
        ["feature 1 (name 'bow')", "self-intersection near lat 60.16750"],
        id="obstacle-self-intersection",
    ),
    pytest.param(
        "a.geojson",
        polygon(OUTER, OUTSIDE),
        read_area,
        {},
        ["hole lies outside shell near lat 60.16600, lon 24.96000"],
        id="hole-outside-shell",
    ),
    pytest.param(
        "a.geojson",
        polygon([(24.94, 60.1), (24.95, 60.1), (24.96, 60.1)]),
        read_area,
        {},
        ["zero area"],
        id="collinear",
    ),
    # one area only
    pytest.param(
        "a.geojson",
        collection(feature(polygon(OUTER)), feature(polygon(HOLE)), feature(polygon(OUTER))),
        read_area,
        {},
        ["contains 3 polygons", "pass a file with just one"],
        id="collection-of-three",
    ),
    pytest.param(
        "a.geojson",
        {
            "type": "MultiPolygon",
            "coordinates": [polygon(OUTER)["coordinates"], polygon(HOLE)["coordinates"]],
        },
        read_area,
        {},
        ["contains 2 polygons", "pass a file with just one"],
        id="multipolygon-of-two",
    ),
    pytest.param(
        "a.plan",
        plan([survey(OUTER), WAYPOINT, survey(HOLE)]),
        read_area,
        {},
        ["contains 2 survey items", "keep one survey"],
        id="plan-two-surveys",
    ),
    pytest.param(
        "a.plan",
        plan([WAYPOINT], fences=[fence(OUTER, inclusion=False)]),
        read_area,
        {},
        ["no survey polygon and no inclusion geofence polygon"],
        id="plan-no-area",
    ),
    pytest.param(
        "a.plan",
        plan(fences=[fence(OUTER)], version=1),
        read_area,
        {},
        ["geoFence version 1 is not supported (expected 2)"],
        id="plan-old-fence",
    ),
    pytest.param(
        "a.plan",
        polygon(OUTER),
        read_area,
        {},
        ["not a QGroundControl plan"],
        id="plan-not-a-plan",
    ),
    # AOI limits
    pytest.param(
        "a.geojson",
        polygon(HUGE),
        read_area,
        {},
        ["km² (limit 100 km²)", "split the area"],
        id="area-too-large",
    ),
    pytest.param(
        "a.kml",
        kml(kml_coords(WIDE)),
        read_area,
        {},
        ["km wide east-west (limit 20 km)", "local frame", "split the area"],
        id="area-too-wide",
    ),
    pytest.param(
        "a.plan",
        plan([survey(TALL)]),
        read_area,
        {},
        ["km wide north-south (limit 20 km)"],
        id="area-too-tall",
    ),
    pytest.param(
        "a.geojson",
        polygon([(-179.0, 10.0), (179.0, 10.0), (179.0, 10.1), (-179.0, 10.1)]),
        read_area,
        {},
        ["antimeridian"],
        id="area-antimeridian",
    ),
    # GeoJSON structure
    pytest.param(
        "a.geojson",
        {**polygon(OUTER), "crs": {"type": "name", "properties": {"name": "EPSG:3067"}}},
        read_area,
        {},
        ["declares CRS 'EPSG:3067'", "ogr2ogr -t_srs EPSG:4326"],
        id="projected-crs",
    ),
    pytest.param(
        "a.geojson",
        [1, 2],
        read_area,
        {},
        ["expected a GeoJSON object, found a JSON list"],
        id="json-list",
    ),
    pytest.param(
        "a.geojson",
        {"type": "Topology"},
        read_area,
        {},
        ["not GeoJSON ('type' is 'Topology')"],
        id="not-geojson",
    ),
    pytest.param(
        "b.geojson",
        {"type": "FeatureCollection", "features": [polygon(OUTER)]},
        read_obstacles,
        {},
        ["feature 0 is not a GeoJSON Feature"],
        id="bare-geometry-in-collection",
    ),
    # heights
    pytest.param(
        "b.geojson",
        collection(
            feature(polygon(OUTER), height=3),
            {**feature(polygon(OUTER), levels=4, roof="flat"), "id": "b"},
        ),
        read_obstacles,
        {},
        [
            "b.geojson: feature 1 (id 'b'): has no 'height' property "
            "(its properties: levels, roof)",
            "give it a 'height' property in metres, choose another key with --height-key, "
            "or pass --default-height M",
        ],
        id="height-missing",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), name="Ateneum", height=None)),
        read_obstacles,
        {},
        ["feature 0 (name 'Ateneum'): has 'height': null", "--default-height M"],
        id="height-null",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), height="tall")),
        read_obstacles,
        {},
        ["has 'height': 'tall', not a number", "--height-key"],
        id="height-not-numeric",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), height=True)),
        read_obstacles,
        {},
        ["has 'height': True, not a number"],
        id="height-bool",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), height=12)),
        read_obstacles,
        {"height_key": "roof_m"},
        ["has no 'roof_m' property (its properties: height)", "give it a 'roof_m' property"],
        id="height-key-missing",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), height=-4)),
        read_obstacles,
        {"default_height": 9.0},
        ["feature 0: 'height' is -4 m, negative"],
        id="height-negative",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), height="NaN")),
        read_obstacles,
        {},
        ["feature 0: 'height' is NaN"],
        id="height-nan",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER), height="inf")),
        read_obstacles,
        {},
        ["'height' is infinite", "no-fly-zone file"],
        id="height-infinite",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER))),
        read_obstacles,
        {"default_height": -1.0},
        ["--default-height is -1 m, negative"],
        id="default-height-negative",
    ),
    pytest.param(
        "b.geojson",
        collection(feature(polygon(OUTER))),
        read_obstacles,
        {"default_height": math.nan},
        ["--default-height is NaN"],
        id="default-height-nan",
    ),
    # files
    pytest.param(
        "a.geojson", b"\xff\xfe{}", read_area, {}, ["not UTF-8", "offset 0"], id="not-utf8"
    ),
    pytest.param(
        "b.geojson",
        b'{"type": "Feature"\xe9}',
        read_obstacles,
        {},
        ["not UTF-8"],
        id="obstacles-not-utf8",
    ),
    pytest.param("a.kml", b"<kml>\xe9</kml>", read_area, {}, ["not UTF-8"], id="kml-not-utf8"),
    pytest.param(
        "a.geojson",
        '{"type": "Polygon",',
        read_area,
        {},
        ["not valid JSON", "line 1 column"],
        id="not-json",
    ),
    pytest.param("z.geojson", "", nfz, {}, ["the file is empty"], id="empty-file"),
    pytest.param("a.plan", "<plan/>", read_area, {}, ["not valid JSON"], id="plan-not-json"),
    pytest.param("a.kml", "<kml><Polygon>", read_area, {}, ["not valid XML"], id="not-xml"),
    pytest.param("a.kml", "{}", read_area, {}, ["not valid XML"], id="kml-is-json"),
    pytest.param(
        "a.shp",
        "",
        read_area,
        {},
        ["unsupported area file type '.shp'", ".geojson/.json", ".kml", ".plan"],
        id="unknown-suffix",
    ),
    pytest.param("a.kmz", b"PK", read_area, {}, ["'.kmz'", "unzip it"], id="kmz"),
    pytest.param("a", "", read_area, {}, ["'(no suffix)'"], id="no-suffix"),
]


@pytest.mark.parametrize(("name", "content", "reader", "kwargs", "fragments"), BAD)
def test_bad_input(
    tmp_path: Path,
    name: str,
    content: Any,
    reader: Reader,
    kwargs: dict[str, Any],
    fragments: list[str],
) -> None:
    path = write(tmp_path, name, content)
    with pytest.raises(InputError) as caught:
        reader(path, **kwargs)
    message = str(caught.value)
    assert message.startswith(str(path)) or message.startswith("--default-height")
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message


def test_no_swap_hint_when_swapping_does_not_help(tmp_path: Path) -> None:
    path = write(tmp_path, "a.geojson", polygon([(200.0, 10.0), (201.0, 10.0), (201.0, 11.0)]))
    with pytest.raises(InputError, match="longitude") as caught:
        read_area(path)
    assert "looks like" not in str(caught.value)


@pytest.mark.parametrize("reader", [read_area, read_obstacles, read_no_fly_zones])
def test_missing_file(tmp_path: Path, reader: Reader) -> None:
    path = tmp_path / "nowhere.geojson"
    with pytest.raises(InputError, match=r"nowhere\.geojson: no such file"):
        reader(path)


@pytest.mark.parametrize("reader", [read_area, read_obstacles, read_no_fly_zones])
def test_directory(tmp_path: Path, reader: Reader) -> None:
    path = tmp_path / "dir.geojson"
    path.mkdir()
    with pytest.raises(InputError, match=r"dir\.geojson: is a directory"):
        reader(path)
