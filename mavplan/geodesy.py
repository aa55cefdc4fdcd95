"""The local East-North-Up frame the planner works in.

A true topocentric tangent frame (geodetic → ECEF → ENU, PROJ's ``topocentric`` conversion), not a
map projection: distances and angles are exact at the origin and the frame is the one MAVLink
autopilots use around home. Flatness error grows with distance (about d²/2R: 8 m of "drop" at
10 km), which is why inputs wider than 20 km are refused (:mod:`mavplan.inputs.validate`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from pyproj import Transformer
from shapely.geometry.base import BaseGeometry


@dataclass(frozen=True)
class LocalFrame:
    """ENU frame with origin at (lat0, lon0, h0) on the WGS84 ellipsoid; h in metres."""

    lat0: float
    lon0: float
    h0: float = 0.0

    @cached_property
    def _transformer(self) -> Transformer:
        pipeline = (
            "+proj=pipeline +step +proj=cart +ellps=WGS84 "
            f"+step +proj=topocentric +ellps=WGS84 +lat_0={self.lat0!r} +lon_0={self.lon0!r} "
            f"+h_0={self.h0!r}"
        )
        return Transformer.from_pipeline(pipeline)

    def to_enu(self, lon, lat, h=0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Geodetic degrees (and ellipsoidal height) to east, north, up metres. Vectorised."""
        lon, lat, h = np.broadcast_arrays(
            np.asarray(lon, float), np.asarray(lat, float), np.asarray(h, float)
        )
        e, n, u = self._transformer.transform(lon, lat, h)
        return np.asarray(e), np.asarray(n), np.asarray(u)

    def to_geodetic(self, e, n, u=0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """East, north, up metres back to (lon, lat, h). Vectorised inverse of :meth:`to_enu`."""
        e, n, u = np.broadcast_arrays(
            np.asarray(e, float), np.asarray(n, float), np.asarray(u, float)
        )
        lon, lat, h = self._transformer.transform(e, n, u, direction="INVERSE")
        return np.asarray(lon), np.asarray(lat), np.asarray(h)

    def geometry_to_enu(self, geom: BaseGeometry) -> BaseGeometry:
        """A shapely geometry in (lon, lat) to the same geometry in (east, north) metres.

        Points are placed on the ellipsoid (h = 0) and the small "up" component of the tangent
        plane is dropped: horizontal positions are what the planner needs.
        """

        def convert(coords: np.ndarray) -> np.ndarray:
            e, n, _ = self.to_enu(coords[:, 0], coords[:, 1], 0.0)
            return np.column_stack([e, n])

        return shapely.transform(geom, convert)

    def surface_to_geodetic(self, e, n) -> tuple[np.ndarray, np.ndarray]:
        """(lon, lat) of the ellipsoid point whose horizontal ENU position is (e, n).

        Exact inverse of ``to_enu(lon, lat, 0)[:2]``: the tangent plane falls away from the
        ellipsoid, so the "up" of a surface point is solved for (fixed-point iteration, converging
        by a factor of ~d/R per step) instead of being taken as 0, which would shift positions by
        ~1 cm at 10 km.
        """
        e = np.asarray(e, float)
        n = np.asarray(n, float)
        target_e, target_n = e, n
        up = -(e**2 + n**2) / (2 * 6_371_000.0)
        for _ in range(3):
            lon, lat, _ = self.to_geodetic(e, n, up)
            e1, n1, up = self.to_enu(lon, lat, 0.0)
            e = e + (target_e - e1)
            n = n + (target_n - n1)
        lon, lat, _ = self.to_geodetic(e, n, up)
        return lon, lat

    def geometry_to_lonlat(self, geom: BaseGeometry) -> BaseGeometry:
        """Inverse of :meth:`geometry_to_enu`."""

        def convert(coords: np.ndarray) -> np.ndarray:
            lon, lat = self.surface_to_geodetic(coords[:, 0], coords[:, 1])
            return np.column_stack([lon, lat])

        return shapely.transform(geom, convert)


def frame_at_centroid(geom: BaseGeometry) -> LocalFrame:
    """The frame the planner uses for an AOI: origin at its (lon, lat) centroid, h0 = 0."""
    c = geom.centroid
    return LocalFrame(lat0=float(c.y), lon0=float(c.x), h0=0.0)
