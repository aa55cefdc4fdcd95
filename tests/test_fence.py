"""The geofence a plan writes fits the autopilot's fence store (issue 15), and still fences the
flight: every point of the planned path, with its tracking margin, inside the inclusion polygon
and outside every keep-out polygon; the inclusion within a stated distance of the flight
boundary. Where not all keep-outs fit, ``mavplan plan`` says how many it left out.

The dense test city (``tests/data/sitl_city/dense-copter-*``, written by
``tests/sitl_flight.py``) has 14 buildings above flight level at 40 m: with the flight
boundary's rounded corners, more fence items than ArduCopter or PX4 hold.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from qgc_rules import assert_qgc_plan
from shapely.geometry import LineString, Point, Polygon
from sitl_flight import HOME, city_files, city_map

from mavplan.camera import camera_imaging, camera_preset
from mavplan.cli import main
from mavplan.errors import PlanningError
from mavplan.formats import read_mission
from mavplan.geodesy import LocalFrame
from mavplan.inputs import read_area, read_obstacles
from mavplan.mission.fence import (
    FENCE_MAX_GROWTH_M,
    FENCE_STORAGE,
    FenceStorage,
    enclosing_polygon,
    fit_fence,
)
from mavplan.mission.flown import flight_pieces
from mavplan.model import Vehicle
from mavplan.pipeline import plan_survey

DENSE = city_files("dense-copter")
ALTITUDE = 40.0


def _plan_args(aoi: Path, buildings: Path, firmware: str, out: Path, *extra: str) -> list[str]:
    return ["plan", str(aoi), "--obstacles", str(buildings), "--camera", "sony-a6000-16mm",
            "--altitude", f"{ALTITUDE:g}", "--firmware", firmware,
            "--home", f"{HOME[0]},{HOME[1]}", "--home-alt", f"{HOME[2]:g}", "-o", str(out),
            "--quiet", *extra]  # fmt: skip


def _enu(frame: LocalFrame, latlon) -> list[tuple[float, float]]:
    out = []
    for lat, lon in latlon:
        e, n, _ = frame.to_enu(lon, lat, 0.0)
        out.append((float(e), float(n)))
    return out


@pytest.mark.parametrize("firmware", ["px4", "ardupilot"])
def test_dense_city_fence_fits_the_store_and_holds_the_path(firmware: str, tmp_path: Path) -> None:
    out = tmp_path / "dense.plan"
    assert main(_plan_args(*DENSE, firmware, out)) == 0
    mission = read_mission(out)
    assert_qgc_plan(out.read_text(), mission)
    store = FENCE_STORAGE[firmware, "multirotor"]
    counts = [len(p.vertices) for p in mission.fence_polygons]
    assert store.fits(counts) and sum(counts) <= store.items
    keep_outs = [p for p in mission.fence_polygons if not p.inclusion]
    assert len(keep_outs) >= 10  # the map's buildings above flight level are fenced off
    assert sum(counts) > 4 * len(keep_outs) + 3  # and the inclusion polygon is still a polygon

    frame = LocalFrame(mission.home[0], mission.home[1], 0.0)
    margin = Vehicle(firmware=firmware).limits.tracking_margin
    (inclusion,) = [Polygon(_enu(frame, p.vertices))
                    for p in mission.fence_polygons if p.inclusion]  # fmt: skip
    exclusions = [Polygon(_enu(frame, p.vertices)) for p in keep_outs]
    inside = inclusion.buffer(-margin)
    for piece in flight_pieces(mission):
        line = LineString(_enu(frame, [(lat, lon) for lat, lon, _ in piece.points]))
        if line.length == 0:
            continue
        assert inside.covers(line), piece.kind
        assert all(line.distance(e) >= margin - 1e-3 for e in exclusions)


def test_the_fitted_inclusion_stays_near_the_flight_boundary() -> None:
    """The inclusion polygon lies within D_safe + FENCE_MAX_GROWTH_M of the flight boundary."""
    vehicle = Vehicle(firmware="px4")
    imaging = camera_imaging(camera_preset("sony-a6000-16mm"), ALTITUDE)
    survey = plan_survey(read_area(DENSE[0]), read_obstacles(DENSE[1]), imaging, vehicle,
                         home=(HOME[0], HOME[1]), home_alt_amsl=HOME[2])  # fmt: skip
    (fence,) = [p for p in survey.mission.fence_polygons if p.inclusion]
    inclusion = Polygon(_enu(survey.frame, fence.vertices))
    reach = survey.plan.boundary.buffer(vehicle.d_safe + FENCE_MAX_GROWTH_M + 0.01)
    assert reach.covers(inclusion)
    assert inclusion.buffer(1e-6).covers(survey.plan.boundary)


def test_keep_outs_that_cannot_fit_are_left_out_nearest_last_with_a_warning(
    tmp_path: Path, capsys
) -> None:
    """Twenty-eight buildings above flight level with sweeps between them: their keep-out
    polygons alone are more than PX4 holds. The fence keeps its inclusion polygon and the
    keep-outs nearest the path that fit, and ``plan`` says how many it left out and the fixes;
    ``--no-fence`` writes the plan without a fence."""
    aoi, buildings = city_map(tmp_path, HOME, size_m=(420.0, 360.0), altitude=ALTITUDE,
                              grid=(7, 6), building_m=14.0, name="crowded")  # fmt: skip
    out = tmp_path / "crowded.plan"
    capsys.readouterr()
    assert main(_plan_args(aoi, buildings, "px4", out)) == 0
    err = capsys.readouterr().err.strip()
    store = FENCE_STORAGE["px4", "multirotor"]
    assert f"({store.limit_text()}): those buildings are kept clear by the planned path" in err
    assert "--no-fence" in err and len(err.splitlines()) == 1
    mission = read_mission(out)
    counts = [len(p.vertices) for p in mission.fence_polygons]
    assert store.fits(counts) and [p.inclusion for p in mission.fence_polygons].count(True) == 1
    left = mission.metadata["fence_keep_outs_left_out"]
    assert left > 0 and f"not {left} more" in err
    assert main(_plan_args(aoi, buildings, "px4", out, "--no-fence")) == 0
    mission = read_mission(out)
    assert mission.fence_polygons == () and mission.items


def test_enclosing_polygon_only_grows_and_keeps_within_its_limit() -> None:
    disc = Point(0, 0).buffer(50, quad_segs=16)  # 64 vertices
    limit = Point(0, 0).buffer(60)
    for most in (40, 20, 12):
        ring = enclosing_polygon(disc, most, limit)
        assert len(ring.exterior.coords) - 1 <= most
        assert ring.buffer(1e-6).covers(disc) and limit.covers(ring)
    # a square round a disc reaches 50·√2 from its centre: not inside 60 m
    assert enclosing_polygon(disc, 4, limit) is None


def test_fit_fence_merges_keep_outs_only_where_no_path_runs_between() -> None:
    inclusion = Polygon([(-200, -200), (200, -200), (200, 200), (-200, 200)])
    pair = [Polygon([(0, 0), (10, 0), (10, 10), (0, 10)]),
            Polygon([(15, 0), (25, 0), (25, 10), (15, 10)])]  # fmt: skip
    store = FenceStorage("small", 4 + 4 + 3)  # the inclusion and a single merged keep-out
    path_far = LineString([(-150, -150), (150, -150)]).buffer(2)
    fitted = fit_fence(inclusion, pair, path_far, store)
    assert len(fitted.exclusions) == 1 and fitted.left_out == 0
    assert fitted.exclusions[0].covers(pair[0]) and fitted.exclusions[0].covers(pair[1])
    assert math.isclose(fitted.inclusion.area, inclusion.area)
    # a path between them: no merge; the keep-out nearer the path stays, the other is left out
    between = LineString([(11.5, -50), (11.5, 50)]).buffer(0.5)
    fitted = fit_fence(inclusion, pair, between, store)
    assert fitted.left_out == 1 and fitted.exclusions == [pair[0]]
    with pytest.raises(PlanningError, match="inclusion polygon needs 4 items"):
        fit_fence(inclusion, pair, between, FenceStorage("tiny", 3))
