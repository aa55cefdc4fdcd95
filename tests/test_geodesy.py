"""The local ENU frame: exact round trips and true tangent-plane geometry."""

import numpy as np
import pytest
from pyproj import Geod
from shapely.geometry import Polygon

from mavplan.geodesy import LocalFrame

GEOD = Geod(ellps="WGS84")


@pytest.mark.parametrize("lat0, lon0", [(60.17, 24.94), (-35.36, 149.16), (0.0, 0.0), (78.2, 15.6)])
def test_round_trip_under_a_millimetre_at_10_km(lat0, lon0):
    frame = LocalFrame(lat0, lon0, 30.0)
    az = np.linspace(0, 360, 37)
    lon, lat, _ = GEOD.fwd(np.full(37, lon0), np.full(37, lat0), az, np.full(37, 10_000.0))
    h = np.linspace(-50, 500, 37)
    e, n, u = frame.to_enu(lon, lat, h)
    assert e.shape == (37,)
    assert np.all(np.abs(np.hypot(e, n) - 10_000) < 2.0)  # tangent plane, not a projection
    back_lon, back_lat, back_h = frame.to_geodetic(e, n, u)
    _, _, dist = GEOD.inv(lon, lat, back_lon, back_lat)
    assert dist.max() < 1e-3
    assert np.abs(back_h - h).max() < 1e-3
    # Horizontal-only (how footprints and waypoints are converted): also exact.
    e0, n0, _ = frame.to_enu(lon, lat, 0.0)
    surf_lon, surf_lat = frame.surface_to_geodetic(e0, n0)
    _, _, dist = GEOD.inv(lon, lat, surf_lon, surf_lat)
    assert dist.max() < 1e-3


def test_enu_axes_point_east_north_up():
    frame = LocalFrame(60.17, 24.94)
    lon, lat, _ = GEOD.fwd(24.94, 60.17, 0.0, 100.0)
    e, n, u = frame.to_enu(lon, lat, 0.0)
    assert (float(e), float(n)) == pytest.approx((0.0, 100.0), abs=1e-3)
    lon, lat, _ = GEOD.fwd(24.94, 60.17, 90.0, 100.0)
    e, n, u = frame.to_enu(lon, lat, 10.0)
    assert (float(e), float(n), float(u)) == pytest.approx((100.0, 0.0, 10.0), abs=1e-3)


def test_polygon_area_is_preserved():
    frame = LocalFrame(60.17, 24.94)
    square = Polygon([(24.93, 60.16), (24.95, 60.16), (24.95, 60.18), (24.93, 60.18)])
    area_geod = abs(GEOD.geometry_area_perimeter(square)[0])
    local = frame.geometry_to_enu(square)
    assert local.area == pytest.approx(area_geod, rel=1e-4)
    back = frame.geometry_to_lonlat(local)
    assert np.allclose(
        np.asarray(back.exterior.coords), np.asarray(square.exterior.coords), atol=1e-9
    )
