"""The preview map: one self-contained HTML file, readable offline and interactive online.

Offline (in the field, no network) the page shows an inline SVG drawing of every layer in metres
from home, with a scale bar, a north arrow and layer check boxes: nothing to fetch. When Leaflet
loads from its CDN (pinned version, Subresource Integrity hash, so a changed file is refused) the
same layers, embedded as GeoJSON, go on a Leaflet map over OpenStreetMap tiles with a layer
control. No Python dependency beyond the standard library: the page is written as text.
"""

from __future__ import annotations

import html
import json
import os

import numpy as np

from ..formats.atomic import write_text_atomic
from ..metrics import DARK_REASONS
from .layers import PreviewLayers
from .style import COLORS, nice_length, palette

LEAFLET_VERSION = "1.9.4"
LEAFLET_JS = f"https://unpkg.com/leaflet@{LEAFLET_VERSION}/dist/leaflet.js"
LEAFLET_CSS = f"https://unpkg.com/leaflet@{LEAFLET_VERSION}/dist/leaflet.css"
# sha256 of the npm package's dist files (leaflet 1.9.4, as on leafletjs.com's download page).
LEAFLET_JS_SRI = "sha256-20nQCchB9co0qIjJZRGuk2/Z9VM+kNiyxNV1lvTlZBo="
LEAFLET_CSS_SRI = "sha256-p4NxAoJBhIIN+hmNHrzRCf9tD/miZyoHS5obTRR9BMY="
COORD_DECIMALS = 7  # ~1 cm

# (layer id, legend label) in drawing order, bottom to top; the SVG groups and the GeoJSON keys.
LAYERS = (
    ("aoi", "area of interest"),
    ("buildings", "buildings (shade = height)"),
    *((f"dark_{reason}", f"dark ground: {label}") for reason, label in DARK_REASONS.items()),
    ("inclusions", "geofence (inclusion)"),
    ("exclusions", "keep-out (fence exclusion)"),
    ("connections", "connections (camera off)"),
    ("climbs", "climbs over buildings"),
    ("sweeps", "sweeps (camera on)"),
    ("photos", "photo centres"),
    ("footprints", "real photo footprints"),
    ("track", "flown track"),
    ("shots", "photos taken"),
    ("markers", "home, survey start / end"),
)


def building_color(height: float, top: float) -> str:
    """The PNG's grey ramp: light for low buildings, dark for tall ones."""
    t = 0.0 if top <= 0 else min(1.0, max(0.0, height / top))
    lo = np.array([int(COLORS["building_low"][i : i + 2], 16) for i in (1, 3, 5)])
    hi = np.array([int(COLORS["building_high"][i : i + 2], 16) for i in (1, 3, 5)])
    rgb = np.rint(lo + t * (hi - lo)).astype(int)
    return "#" + "".join(f"{v:02x}" for v in rgb)


def layers_geojson(layers: PreviewLayers) -> dict[str, dict]:
    """Every layer as a GeoJSON FeatureCollection ([lon, lat] or [lon, lat, alt above home])."""

    def line(points) -> list[list[float]]:
        lonlat = layers.to_lonlat(points)
        return [
            [round(float(a), COORD_DECIMALS), round(float(b), COORD_DECIMALS), round(float(z), 2)]
            for (a, b), z in zip(lonlat, np.asarray(points)[:, 2])
        ]

    def ring(poly, holes: bool = False) -> list[list[list[float]]]:
        rings = (poly.exterior, *poly.interiors) if holes else (poly.exterior,)
        return [
            [[round(float(a), COORD_DECIMALS), round(float(b), COORD_DECIMALS)]
             for a, b in layers.to_lonlat(np.asarray(r.coords)[:, :2])]
            for r in rings
        ]  # fmt: skip

    def collection(features) -> dict:
        return {"type": "FeatureCollection", "features": list(features)}

    def feature(geometry: str, coords, **props) -> dict:
        return {
            "type": "Feature",
            "properties": props,
            "geometry": {"type": geometry, "coordinates": coords},
        }

    top = max((h for _, h in layers.buildings), default=0.0)
    markers = [("home", layers.home, "home (takeoff, RTL)")]
    if layers.start is not None:
        markers.append(("start", layers.start, layers.start_label))
    if layers.end is not None:
        markers.append(("end", layers.end, layers.end_label))
    photos = []
    if len(layers.photos):
        photos = [
            feature("MultiPoint", [c[:2] for c in line(layers.photos)], count=len(layers.photos))
        ]
    dark = {
        f"dark_{reason}": collection(
            feature("Polygon", ring(p, holes=True), reason=DARK_REASONS[reason]) for p in polys
        )
        for reason, polys, _ in layers.dark
    }
    return {
        "aoi": collection(feature("Polygon", ring(p)) for p in layers.aoi),
        **dark,
        "buildings": collection(
            feature("Polygon", ring(p), height=round(h, 1), fill=building_color(h, top))
            for p, h in layers.buildings
        ),
        "inclusions": collection(feature("Polygon", ring(p)) for p in layers.inclusions),
        "exclusions": collection(feature("Polygon", ring(p)) for p in layers.exclusions),
        "connections": collection(
            feature("LineString", line(p), index=i) for i, p in enumerate(layers.connections)
        ),
        "climbs": collection(
            feature("LineString", line(p), index=i, top_m=round(float(p[:, 2].max()), 1))
            for i, p in enumerate(layers.climbs)
        ),
        "sweeps": collection(
            feature("LineString", line(p), index=i, length_m=round(_length(p), 1))
            for i, p in enumerate(layers.sweeps)
        ),
        "photos": collection(photos),
        "footprints": collection(feature("Polygon", ring(p)) for p in layers.shot_footprints),
        "track": collection(feature("LineString", line(p), index=i)
                            for i, p in enumerate(layers.flown)),  # fmt: skip
        "shots": collection(
            [feature("MultiPoint", [c[:2] for c in line(layers.shots)], count=len(layers.shots))]
            if len(layers.shots) else []
        ),
        "markers": collection(
            feature("Point", line([[*xy, 0.0]])[0][:2], kind=kind, label=label)
            for kind, xy, label in markers
        ),
    }


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _fmt(x: float) -> str:
    return f"{x:.2f}".rstrip("0").rstrip(".")


def _points_attr(points: np.ndarray) -> str:
    """SVG coordinates: x = east, y = -north (SVG's y grows downwards)."""
    return " ".join(f"{_fmt(e)},{_fmt(-n)}" for e, n in np.asarray(points)[:, :2])


def _path_attr(poly) -> str:
    """An SVG path of a polygon and its holes (drawn with fill-rule evenodd)."""
    return " ".join(f"M {_points_attr(np.asarray(r.coords)[:-1])} Z"
                    for r in (poly.exterior, *poly.interiors))  # fmt: skip


def _group(name: str, attrs: str, body: list[str]) -> list[str]:
    """One layer as an SVG group ``id="layer-<name>"``."""
    return [f'<g id="layer-{name}" {attrs}>', *body, "</g>"]


def _svg_terrain(layers: PreviewLayers) -> list[str]:
    """The hillshade under every layer (with a DEM: preview --terrain), else nothing."""
    if layers.terrain is None:
        return []
    from .terrain import shade_svg

    return [shade_svg(layers.terrain)]


def _svg_areas(layers: PreviewLayers) -> list[str]:
    """The polygon layers under the path: AOI, buildings, dark ground, fence."""
    c = COLORS
    top = max((h for _, h in layers.buildings), default=0.0)
    out = _group(
        "aoi",
        f'fill="{c["aoi_fill"]}" stroke="{c["aoi"]}" stroke-width="2.5"',
        [f'<polygon points="{_points_attr(p.exterior.coords)}"/>' for p in layers.aoi],
    )
    out += _group(
        "buildings",
        'stroke="#9e9e9e" stroke-width="0.4"',
        [
            f'<polygon points="{_points_attr(p.exterior.coords)}" fill="{building_color(h, top)}">'
            f"<title>building {h:g} m</title></polygon>"
            for p, h in layers.buildings
        ],
    )
    for reason, polys, _ in layers.dark:
        colour = c[f"dark_{reason}"]
        out += _group(
            f"dark_{reason}",
            f'fill="{colour}" fill-opacity="0.9" fill-rule="evenodd" stroke="none"',
            [f'<path d="{_path_attr(p)}"><title>dark ground: {DARK_REASONS[reason]}</title>'
             "</path>" for p in polys],
        )  # fmt: skip
    out += _group(
        "inclusions",
        f'fill="none" stroke="{c["inclusion"]}" stroke-width="1.2" stroke-dasharray="2 3"',
        [f'<polygon points="{_points_attr(p.exterior.coords)}"/>' for p in layers.inclusions],
    )
    out += _group(
        "exclusions",
        f'fill="{c["exclusion"]}" fill-opacity="0.25" stroke="{c["exclusion"]}" stroke-width="1.5"',
        [f'<polygon points="{_points_attr(p.exterior.coords)}"/>' for p in layers.exclusions],
    )
    return out


def _svg_path(layers: PreviewLayers, r: float) -> list[str]:
    """The planned path (connections, climbs, sweeps, photo centres; ``r`` the dot radius)."""
    c = palette(layers.vehicle)
    out = _group(
        "connections",
        f'fill="none" stroke="{c["connection"]}" stroke-width="1.5" stroke-dasharray="6 4"',
        [f'<polyline class="connection" points="{_points_attr(p)}"/>' for p in layers.connections],
    )
    out += _group(
        "climbs",
        f'fill="none" stroke="{c["climb"]}" stroke-width="4" stroke-linecap="round"',
        [
            f'<polyline class="climb" points="{_points_attr(p)}"><title>climb to '
            f"{p[:, 2].max():.1f} m</title></polyline>"
            for p in layers.climbs
        ],
    )
    out += _group(
        "sweeps",
        f'fill="none" stroke="{c["sweep"]}" stroke-width="2"',
        [
            f'<polyline class="sweep" points="{_points_attr(p)}"><title>sweep {i + 1}: '
            f"{_length(p):.0f} m</title></polyline>"
            for i, p in enumerate(layers.sweeps)
        ],
    )
    out += _group(
        "photos",
        f'fill="white" stroke="{c["photo"]}" stroke-width="0.8"',
        [f'<circle cx="{_fmt(e)}" cy="{_fmt(-n)}" r="{_fmt(r)}"/>' for e, n, _ in layers.photos],
    )
    return out


def _svg_flight(layers: PreviewLayers, r: float) -> list[str]:
    """A flight over the plan: real photo footprints, the track, the photos taken."""
    c = COLORS
    out = _group(
        "footprints",
        f'fill="{c["shot"]}" fill-opacity="0.15" stroke="{c["shot"]}" stroke-width="0.6"',
        [f'<polygon points="{_points_attr(p.exterior.coords)}"/>' for p in layers.shot_footprints],
    )
    out += _group(
        "track",
        f'fill="none" stroke="{c["track"]}" stroke-width="1.3"',
        [f'<polyline class="track" points="{_points_attr(p)}"/>' for p in layers.flown],
    )
    out += _group(
        "shots",
        f'fill="{c["shot"]}" stroke="none"',
        [f'<circle cx="{_fmt(e)}" cy="{_fmt(-n)}" r="{_fmt(r)}"/>' for e, n, _ in layers.shots],
    )
    return out


def _svg_markers(layers: PreviewLayers, span: float) -> list[str]:
    """Survey start and end, and home on top."""
    marks = []
    for key, point, label in (
        ("start", layers.start, layers.start_label),
        ("end", layers.end, layers.end_label),
        ("home", layers.home, "home (takeoff, RTL)"),
    ):
        if point is not None:
            marks.append(
                f'<circle cx="{_fmt(point[0])}" cy="{_fmt(-point[1])}" '
                f'r="{_fmt(span / 110)}" fill="{COLORS[key]}" stroke="white" '
                f'stroke-width="1.5"><title>{label}</title></circle>'
            )
    return _group("markers", "", marks)


def _svg_furniture(bounds: tuple[float, float, float, float]) -> list[str]:
    """Scale bar (bottom left) and north arrow (top right), sized in metres like everything
    else."""
    minx, miny, maxx, maxy = bounds
    dx, dy = maxx - minx, maxy - miny
    span = max(dx, dy)
    length = nice_length(dx)
    x0, y0 = minx + dx * 0.04, -(miny + dy * 0.035)
    label = f"{length / 1000:g} km" if length >= 1000 else f"{length:g} m"
    font = span / 45
    scale_bar = (
        f'<g id="scale-bar"><rect x="{_fmt(x0 - font * 0.5)}" y="{_fmt(y0 - font * 1.9)}" '
        f'width="{_fmt(length + font)}" height="{_fmt(font * 2.5)}" fill="white" '
        f'fill-opacity="0.85" stroke="#999"/>'
        f'<rect x="{_fmt(x0)}" y="{_fmt(y0)}" width="{_fmt(length)}" '
        f'height="{_fmt(span / 250)}" fill="black"/>'
        f'<text x="{_fmt(x0 + length / 2)}" y="{_fmt(y0 - font * 0.4)}" font-size="{_fmt(font)}" '
        f'text-anchor="middle" font-family="sans-serif">{label}</text></g>'
    )
    nx, ny, h = maxx - dx * 0.05, -(maxy - dy * 0.04), span / 14
    north = (
        f'<g id="north-arrow"><path d="M {_fmt(nx)} {_fmt(ny)} l {_fmt(h / 4)} {_fmt(h)} '
        f'l {_fmt(-h / 4)} {_fmt(-h / 4)} l {_fmt(-h / 4)} {_fmt(h / 4)} z" fill="black"/>'
        f'<text x="{_fmt(nx)}" y="{_fmt(ny + h + font * 1.2)}" font-size="{_fmt(font * 1.2)}" '
        f'text-anchor="middle" font-weight="bold" font-family="sans-serif">N</text></g>'
    )
    return [scale_bar, north]


def svg_drawing(layers: PreviewLayers) -> str:
    """The offline drawing: every layer as an SVG group ``id="layer-<name>"``, in metres.

    Parameters
    ----------
    layers : PreviewLayers
        What to draw, in metres east / north of home.

    Returns
    -------
    str
        One ``<svg>`` element, y flipped (SVG's y grows downwards), north up.

    Examples
    --------
    >>> svg_drawing(layers).startswith('<svg id="drawing-svg"')  # doctest: +SKIP
    True
    """
    minx, miny, maxx, maxy = layers.bounds()
    dx, dy = maxx - minx, maxy - miny
    span = max(dx, dy)
    r = span / 450
    return "\n".join([
        f'<svg id="drawing-svg" xmlns="http://www.w3.org/2000/svg" role="img" '
        f'viewBox="{_fmt(minx)} {_fmt(-maxy)} {_fmt(dx)} {_fmt(dy)}" '
        f'preserveAspectRatio="xMidYMid meet">',
        f"<title>{html.escape(layers.title)}: the plan in metres from home, north up</title>",
        f'<rect x="{_fmt(minx)}" y="{_fmt(-maxy)}" width="{_fmt(dx)}" height="{_fmt(dy)}" '
        'fill="#fafafa"/>',
        *_svg_terrain(layers),
        *_svg_areas(layers),
        *_svg_path(layers, r),
        *_svg_flight(layers, r),
        *_svg_markers(layers, span),
        *_svg_furniture((minx, miny, maxx, maxy)),
        "</svg>",
    ])  # fmt: skip


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 0; color: #222; }
header { padding: 10px 16px 6px; border-bottom: 1px solid #ddd; }
h1 { font-size: 20px; margin: 0 0 4px; }
.figures { font-size: 16px; margin: 2px 0; }
.detail, #status { font-size: 13px; color: #555; margin: 2px 0; }
main { display: flex; gap: 12px; padding: 10px 16px; align-items: flex-start; }
#view { flex: 1 1 auto; min-width: 0; }
#map { height: 82vh; min-height: 400px; border: 1px solid #ccc; }
#drawing svg { width: 100%; height: 82vh; min-height: 400px; border: 1px solid #ccc;
  background: #fafafa; }
#drawing svg * { vector-effect: non-scaling-stroke; }
aside { flex: 0 0 290px; font-size: 13px; }
aside label { display: flex; align-items: center; gap: 6px; margin: 3px 0; }
.swatch { display: inline-block; width: 26px; height: 10px; border: 1px solid #888; }
table { border-collapse: collapse; margin-top: 10px; }
td { padding: 1px 6px 1px 0; vertical-align: top; }
button { margin: 6px 0; }
"""

# Records uncaught errors in the page itself (data-js-errors), so a headless check can see them.
_ERROR_TRAP = """
window.mavplanErrors = [];
window.addEventListener("error", function (e) {
  window.mavplanErrors.push(String(e.message || e));
  document.documentElement.setAttribute("data-js-errors", window.mavplanErrors.join(" | "));
});
"""

_OFFLINE_JS = """
document.querySelectorAll("aside input[data-layer]").forEach(function (box) {
  box.addEventListener("change", function () {
    var g = document.getElementById("layer-" + box.dataset.layer);
    if (g) { g.style.display = box.checked ? "" : "none"; }
    if (window.mavplanOverlays && window.mavplanMap) {
      var layer = window.mavplanOverlays[box.dataset.layer];
      if (layer) {
        if (box.checked) { layer.addTo(window.mavplanMap); }
        else { window.mavplanMap.removeLayer(layer); }
      }
    }
  });
});
document.body.setAttribute("data-map-state", "offline");
"""

_LEAFLET_JS = """
(function () {
  if (typeof L === "undefined") { return; }  // offline: the SVG drawing stays
  var data = JSON.parse(document.getElementById("mavplan-layers").textContent);
  var colors = JSON.parse(document.getElementById("mavplan-colors").textContent);
  var mapDiv = document.getElementById("map");
  mapDiv.hidden = false;
  document.getElementById("drawing").hidden = true;
  var map = L.map(mapDiv, { preferCanvas: false });
  var osm = L.tileLayer("https://tile.openstreetmap.org/{z}/{x}/{y}.png", {
    maxZoom: 19,
    attribution: '&copy; <a href="https://www.openstreetmap.org/copyright">' +
      'OpenStreetMap</a> contributors'
  }).addTo(map);
  var line = function (color, weight, dash) {
    return function () { return { color: color, weight: weight, dashArray: dash, opacity: 0.95 }; };
  };
  var dark = function (key) {
    return { color: colors[key], weight: 0.5, fillColor: colors[key], fillOpacity: 0.75 };
  };
  var overlays = {
    aoi: L.geoJSON(data.aoi, { style: { color: colors.aoi, weight: 3, fillOpacity: 0.08 } }),
    buildings: L.geoJSON(data.buildings, {
      style: function (f) { return { color: "#757575", weight: 0.5, fillColor: f.properties.fill,
                                     fillOpacity: 0.75 }; },
      onEachFeature: function (f, l) { l.bindTooltip("building " + f.properties.height + " m"); }
    }),
    dark_beside_walls: L.geoJSON(data.dark_beside_walls, { style: dark("dark_beside_walls") }),
    dark_unreachable_pockets: L.geoJSON(data.dark_unreachable_pockets,
                                        { style: dark("dark_unreachable_pockets") }),
    dark_slivers: L.geoJSON(data.dark_slivers, { style: dark("dark_slivers") }),
    inclusions: L.geoJSON(data.inclusions, { style: { color: colors.inclusion, weight: 1.5,
                                                      dashArray: "2 4", fill: false } }),
    exclusions: L.geoJSON(data.exclusions, { style: { color: colors.exclusion, weight: 2,
                                                      fillOpacity: 0.3 } }),
    connections: L.geoJSON(data.connections, { style: line(colors.connection, 2, "6 4") }),
    climbs: L.geoJSON(data.climbs, {
      style: line(colors.climb, 5, null),
      onEachFeature: function (f, l) { l.bindTooltip("climb to " + f.properties.top_m + " m"); }
    }),
    sweeps: L.geoJSON(data.sweeps, {
      style: line(colors.sweep, 2.5, null),
      onEachFeature: function (f, l) {
        l.bindTooltip("sweep " + (f.properties.index + 1) + ": " + f.properties.length_m + " m");
      }
    }),
    photos: L.geoJSON(data.photos, {
      pointToLayer: function (f, latlng) {
        return L.circleMarker(latlng, { radius: 2, color: colors.photo, weight: 1,
                                        fillColor: "#ffffff", fillOpacity: 1 });
      }
    }),
    footprints: L.geoJSON(data.footprints, { style: { color: colors.shot, weight: 0.8,
                                                      fillOpacity: 0.15 } }),
    track: L.geoJSON(data.track, { style: line(colors.track, 2, null) }),
    shots: L.geoJSON(data.shots, {
      pointToLayer: function (f, latlng) {
        return L.circleMarker(latlng, { radius: 2, color: colors.shot, weight: 1,
                                        fillColor: colors.shot, fillOpacity: 1 });
      }
    }),
    markers: L.geoJSON(data.markers, {
      pointToLayer: function (f, latlng) {
        return L.circleMarker(latlng, { radius: 7, color: "#ffffff", weight: 2,
                                        fillColor: colors[f.properties.kind], fillOpacity: 1 })
          .bindTooltip(f.properties.label);
      }
    })
  };
  // Bottom to top (the order of `overlays`); the legend's check boxes and the layer control
  // stay in step whichever is used.
  var control = {};
  var boxes = {};
  document.querySelectorAll("aside input[data-layer]").forEach(function (box) {
    boxes[box.dataset.layer] = box;
  });
  Object.keys(overlays).forEach(function (name) {
    var box = boxes[name];
    if (!box) { return; }
    if (box.checked) { overlays[name].addTo(map); }
    control[box.parentNode.textContent.trim()] = overlays[name];
  });
  var sync = function (checked) {
    return function (e) {
      Object.keys(overlays).forEach(function (name) {
        if (overlays[name] === e.layer && boxes[name]) { boxes[name].checked = checked; }
      });
    };
  };
  map.on("overlayadd", sync(true));
  map.on("overlayremove", sync(false));
  L.control.layers({ "OpenStreetMap": osm }, control, { collapsed: true }).addTo(map);
  L.control.scale({ metric: true, imperial: false }).addTo(map);
  var bounds = L.featureGroup([overlays.aoi, overlays.sweeps, overlays.connections,
                               overlays.track]).getBounds();
  map.fitBounds(bounds.isValid() ? bounds : overlays.markers.getBounds(), { padding: [20, 20] });
  window.mavplanMap = map;
  window.mavplanOverlays = overlays;
  document.getElementById("status").textContent =
    "Online map (Leaflet " + L.version + ", OpenStreetMap tiles). The offline drawing: ";
  var toggle = document.createElement("button");
  toggle.textContent = "show drawing";
  toggle.addEventListener("click", function () {
    var drawing = document.getElementById("drawing");
    drawing.hidden = !drawing.hidden;
    mapDiv.hidden = !drawing.hidden;
    toggle.textContent = drawing.hidden ? "show drawing" : "show map";
    if (!mapDiv.hidden) { map.invalidateSize(); }
  });
  document.getElementById("status").appendChild(toggle);
  document.body.setAttribute("data-map-state", "leaflet");
})();
"""


def _script_json(data) -> str:
    """JSON safe inside <script>: no "</" can close the element early."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def _legend_boxes(layers: PreviewLayers) -> str:
    """The legend: a check box per non-empty layer, top layer first, with its count or area."""
    esc = html.escape
    legend_style = {
        "aoi": f"background:{COLORS['aoi_fill']};border:2px solid {COLORS['aoi']}",
        "buildings": f"background:linear-gradient(90deg,{COLORS['building_low']},"
        f"{COLORS['building_high']})",
        **{f"dark_{r}": f"background:{COLORS[f'dark_{r}']}" for r in DARK_REASONS},
        "inclusions": f"border:0;border-top:2px dotted {COLORS['inclusion']}",
        "exclusions": f"background:{COLORS['exclusion']}55;border-color:{COLORS['exclusion']}",
        "connections": f"border:0;border-top:2px dashed {COLORS['connection']}",
        "climbs": f"border:0;border-top:4px solid {COLORS['climb']}",
        "sweeps": f"border:0;border-top:3px solid {COLORS['sweep']}",
        "photos": f"border-radius:50%;width:8px;height:8px;border-color:{COLORS['photo']}",
        "footprints": f"background:{COLORS['shot']}26;border-color:{COLORS['shot']}",
        "track": f"border:0;border-top:2px solid {COLORS['track']}",
        "shots": f"border-radius:50%;width:6px;height:6px;background:{COLORS['shot']}",
        "markers": f"background:{COLORS['home']};width:10px",
    }
    dark_areas = {f"dark_{reason}": f"{area:,.0f} m²" for reason, _, area in layers.dark}
    counts = {
        **{f"dark_{r}": 0 for r in DARK_REASONS},
        **{f"dark_{reason}": len(polys) for reason, polys, _ in layers.dark},
        "aoi": len(layers.aoi),
        "buildings": len(layers.buildings),
        "inclusions": len(layers.inclusions),
        "exclusions": len(layers.exclusions),
        "connections": len(layers.connections),
        "climbs": len(layers.climbs),
        "sweeps": len(layers.sweeps),
        "photos": len(layers.photos),
        "footprints": len(layers.shot_footprints),
        "track": len(layers.flown),
        "shots": len(layers.shots),
        "markers": 1 + (layers.start is not None) + (layers.end is not None),
    }
    return "\n".join(
        f'<label><input type="checkbox" data-layer="{name}" checked>'
        f'<span class="swatch" style="{legend_style[name]}"></span>{esc(label)} '
        f"({esc(dark_areas.get(name, str(counts[name])))})</label>"
        for name, label in reversed(LAYERS)
        if counts[name]
    )


def render_html(layers: PreviewLayers) -> str:
    """The whole page as text (UTF-8)."""
    esc = html.escape
    figs = layers.figures
    boxes = _legend_boxes(layers)
    details = "\n".join(
        f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>"
        for k, v in (
            ("home", f"{layers.frame.lat0:.6f}, {layers.frame.lon0:.6f}"),
            *layers.details,
        )
    )
    title = f"mavplan map — {layers.title}"
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="mavplan">
<title>{esc(title)}</title>
<script>{_ERROR_TRAP}</script>
<link rel="stylesheet" href="{LEAFLET_CSS}" integrity="{LEAFLET_CSS_SRI}" crossorigin="">
<style>{_STYLE}</style>
</head>
<body data-map-state="loading">
<header>
<h1>{esc(title)}</h1>
<p class="figures">{esc(figs.line())}</p>
<p class="detail">{esc(figs.detail())}</p>
<p id="status">Offline drawing in metres from home, north up (no map tiles; online, the page
shows an OpenStreetMap map).</p>
</header>
<main>
<div id="view">
<div id="map" hidden></div>
<figure id="drawing" style="margin:0">
{svg_drawing(layers)}
</figure>
{_profile_html(layers)}
</div>
<aside>
<strong>Layers</strong>
{boxes}
<table>{details}</table>
</aside>
</main>
<script type="application/json" id="mavplan-layers">{_script_json(layers_geojson(layers))}</script>
<script type="application/json" id="mavplan-colors">{_script_json(COLORS)}</script>
<script>{_OFFLINE_JS}</script>
<script src="{LEAFLET_JS}" integrity="{LEAFLET_JS_SRI}" crossorigin=""></script>
<script>{_LEAFLET_JS}</script>
</body>
</html>
"""


def _profile_html(layers: PreviewLayers) -> str:
    """The altitude profile (with a DEM) as an inline PNG under the map, else nothing."""
    if layers.terrain is None:
        return ""
    from .terrain import profile_img

    return profile_img(layers.terrain)


def write_html(path: str | os.PathLike[str], layers: PreviewLayers) -> None:
    """Write the map page atomically."""
    write_text_atomic(path, render_html(layers))


__all__ = ["layers_geojson", "render_html", "svg_drawing", "write_html"]
