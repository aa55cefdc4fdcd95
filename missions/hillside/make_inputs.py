"""Make this example's inputs: a 400 × 300 m block, three buildings and a synthetic hill DEM.

    python missions/hillside/make_inputs.py

Deterministic (no randomness): the same files on every machine. The DEM is ETRS-TM35FIN
(EPSG:3067), 5 m cells over ±600 m around 60.2 N, 24.9 E: a plain rising 5 m per 100 m east
with a 90 m hill north-east of the centre (a Gaussian, 140 × 110 m radii). The place is real,
the ground is not: it shows terrain following, not Helsinki.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import rasterio
from pyproj import Transformer
from rasterio.transform import from_origin

HERE = Path(__file__).resolve().parent
TM35 = Transformer.from_crs("EPSG:4326", "EPSG:3067", always_xy=True)
X0, Y0 = TM35.transform(24.90, 60.20)
CELL, HALF = 5.0, 600.0
BUILDINGS = [  # (x0, y0, x1, y1) m from the centre, height above its own ground
    ((40, -40, 80, -10), 45.0),  # on the hill's flank
    ((-130, 60, -100, 90), 38.0),  # on the plain
    ((90, 40, 115, 60), 36.0),  # on the hill's steep side
]


def ground(x, y):
    return 40 + 0.05 * x + 90 * np.exp(-(((x - 60) / 140) ** 2 + ((y + 20) / 110) ** 2))


def lonlat(x, y):
    lon, lat = TM35.transform(X0 + x, Y0 + y, direction="INVERSE")
    return [round(lon, 8), round(lat, 8)]


def ring(x0, y0, x1, y1):
    return [lonlat(x0, y0), lonlat(x1, y0), lonlat(x1, y1), lonlat(x0, y1), lonlat(x0, y0)]


def main() -> None:
    aoi = {"type": "Feature", "properties": {"name": "hillside"},
           "geometry": {"type": "Polygon", "coordinates": [ring(-200, -150, 200, 150)]}}
    (HERE / "aoi.geojson").write_text(json.dumps(aoi, indent=1) + "\n")
    features = [{"type": "Feature", "properties": {"height": h, "name": f"b{k}"},
                 "geometry": {"type": "Polygon", "coordinates": [ring(*b)]}}
                for k, (b, h) in enumerate(BUILDINGS)]
    collection = {"type": "FeatureCollection", "features": features}
    (HERE / "buildings.geojson").write_text(json.dumps(collection, indent=1) + "\n")
    n = int(2 * HALF / CELL)
    x = -HALF + CELL * (np.arange(n) + 0.5)
    y = HALF - CELL * (np.arange(n) + 0.5)
    z = ground(*np.meshgrid(x, y)).astype("float32")
    with rasterio.open(HERE / "dem.tif", "w", driver="GTiff", width=n, height=n, count=1,
                       dtype="float32", crs="EPSG:3067", nodata=-9999, compress="deflate",
                       predictor=3, transform=from_origin(X0 - HALF, Y0 + HALF, CELL, CELL)) as d:
        d.write(z, 1)
        d.units = ("metre",)


if __name__ == "__main__":
    main()
