"""The terrain in a preview: a hillshade under the plan and the altitude profile along the path.

Given the DEM (``mavplan preview FILE --terrain DEM``, or ``plan … --terrain DEM --preview``):

* the map gets the ground shaded (hillshade from the north-west, tinted by height) under the
  path, in the PNG and in the HTML map's offline drawing;
* a profile panel shows, along the flown path (horizontal distance from takeoff), the flight
  altitude (sweeps and connections), the ground, the band the survey altitude ± the terrain
  tolerance spans when the plan follows terrain, and the tops of the buildings the path passes
  over or beside (within D_safe) — everything AMSL, so a flat plan over a hill shows where it
  would meet the ground.

Both are computed once (:func:`terrain_layers`) into a :class:`TerrainLayers` value the
renderers draw; nothing here re-plans.
"""

from __future__ import annotations

import base64
import io
import math
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LightSource, LinearSegmentedColormap, Normalize
from matplotlib.figure import Figure

from ..geodesy import LocalFrame
from ..inputs.terrain import Dem, prepare_ground
from ..mission.flown import flight_pieces
from ..mission.items import Mission
from ..planning.problem import LocalObstacle
from ..planning.terrain import standing_obstacles
from .style import COLORS

# Hillshade raster: at most this many cells on its longer side.
SHADE_CELLS = 400
# Profile samples: every this many metres of the path, at most MAX_PROFILE_SAMPLES in all.
PROFILE_STEP_M = 2.0
MAX_PROFILE_SAMPLES = 20_000
# A building is drawn in the profile where the path passes within this of it (m), when the
# plan does not say its D_safe.
DEFAULT_NEAR_M = 10.0
TERRAIN_CMAP = LinearSegmentedColormap.from_list(
    "ground", ["#5b8a3a", "#a8b86b", "#d9c48f", "#b08d66", "#f2efe9"]
)
PROFILE_HEIGHT_IN = 2.6


@dataclass(frozen=True)
class TerrainLayers:
    """The terrain's drawable parts, in the preview's ENU frame (metres from home).

    ``shade`` is an RGBA image (rows north to south) covering ``extent`` (min e, max e, min n,
    max n); NaN ground is transparent. The profile: per sample its horizontal ``distance`` from
    takeoff, the ``flight`` and ``ground`` altitudes and the ``tops`` of buildings within D_safe
    (NaN where none), all AMSL; ``camera`` marks sweep samples. ``band`` is (altitude,
    tolerance) above ground when the plan follows terrain, else None.
    """

    shade: np.ndarray = field(repr=False)
    extent: tuple[float, float, float, float]
    ground_range: tuple[float, float]
    distance: np.ndarray = field(repr=False)
    flight: np.ndarray = field(repr=False)
    ground: np.ndarray = field(repr=False)
    tops: np.ndarray = field(repr=False)
    camera: np.ndarray = field(repr=False)
    band: tuple[float, float] | None = None
    dem: str = ""


def with_terrain(layers, mission: Mission, dem: Dem, obstacles: list | None = None):
    """``layers`` (:class:`~mavplan.preview.layers.PreviewLayers`) with the terrain of ``dem``
    under ``mission``'s path, and its climbs taken above the ground.

    Parameters
    ----------
    layers : the preview layers of ``mission`` (ENU at home).
    mission : the mission file's contents.
    dem : the opened DEM (:func:`mavplan.inputs.terrain.open_dem`).
    obstacles : buildings (:class:`mavplan.model.Obstacle`, height above their ground), for
        their tops in the profile.

    Returns
    -------
    The layers with ``terrain`` set.

    Raises
    ------
    InputError : the DEM does not cover the path, or has holes under it.
    """
    terrain = terrain_layers(mission, layers.frame, layers.bounds(), dem, obstacles or [])
    return replace(layers, terrain=terrain)


def terrain_layers(
    mission: Mission,
    frame: LocalFrame,
    bounds: tuple[float, float, float, float],
    dem: Dem,
    obstacles: list,
) -> TerrainLayers:
    """The hillshade over ``bounds`` and the profile of ``mission``'s path (see the module).

    Parameters
    ----------
    mission : the mission file's contents (its items give the path, its block the band).
    frame : the preview's ENU frame (at home).
    bounds : (min e, min n, max e, max n) of the map, metres.
    dem : the opened DEM.
    obstacles : buildings (geodetic, height above their ground) for the tops in the profile.

    Returns
    -------
    TerrainLayers

    Examples
    --------
    ``tests/test_terrain.py::test_preview_shades_the_ground_and_draws_the_profile``.
    """
    x, y, above_home, camera = _path_samples(mission, frame)
    path = shapely.MultiPoint(np.column_stack([x, y])).convex_hull.buffer(5.0)
    ground = prepare_ground(dem, frame, path, "the mission's path")
    g = ground.heights(x, y)
    meta = mission.metadata or {}
    home_amsl = mission.home[2]
    if home_amsl == 0.0 and "terrain" not in meta:
        # A plan made without terrain and without --home-alt: home taken on the DEM's ground.
        home_amsl = float(ground.heights(np.zeros(1), np.zeros(1))[0])
    flight = home_amsl + above_home
    near = float(meta.get("d_safe_m", DEFAULT_NEAR_M))
    tops = _tops_along(x, y, obstacles, frame, ground, near)
    band = None
    if isinstance(meta.get("terrain"), dict) and isinstance(meta.get("altitude_m"), (int, float)):
        band = (float(meta["altitude_m"]), float(meta["terrain"].get("tolerance_m", 0.0)))
    shade, extent, zr = _hillshade(ground, bounds)
    distance = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return TerrainLayers(shade, extent, zr, distance, flight, g, tops, camera, band, dem.name)


def _path_samples(mission: Mission, frame: LocalFrame):
    """The flown path (from takeoff to landing) every PROFILE_STEP_M (or coarser, for a long
    path): ENU x, y, altitude above home, and whether the camera is on."""
    xs, ys, zs, cam = [], [], [], []
    for piece in flight_pieces(mission):
        p = np.asarray(piece.points, float)
        e, n, _ = frame.to_enu(p[:, 1], p[:, 0], 0.0)
        xs.append(np.asarray(e))
        ys.append(np.asarray(n))
        zs.append(p[:, 2])
        cam.append(np.full(len(p), piece.kind == "sweep"))
    x, y, z, c = (np.concatenate(a) for a in (xs, ys, zs, cam))
    d = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    step = max(PROFILE_STEP_M, d[-1] / MAX_PROFILE_SAMPLES)
    # Vertices kept (the profile's corners), samples between them every `step`.
    s = np.union1d(d, np.arange(0.0, d[-1], step))
    # Where the path climbs or descends in place (takeoff, landing), keep both altitudes.
    order = np.searchsorted(d, s, side="left")
    xi = np.interp(s, d, x)
    yi = np.interp(s, d, y)
    zi = _interp_steps(s, d, z)
    ci = c[np.clip(order, 0, len(c) - 1)]
    return xi, yi, zi, ci


def _interp_steps(s: np.ndarray, d: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``z`` along distance ``d`` at ``s``, where ``d`` may repeat (a climb or descent in place,
    takeoff and landing): each repeat is moved a micrometre on, so that just before it the
    altitude is the one before the climb and just after it the one after."""
    return np.interp(s, d + 1e-6 * np.arange(len(d)), z)


def _tops_along(x, y, obstacles: list, frame: LocalFrame, ground, near: float) -> np.ndarray:
    """The top (AMSL) of the tallest building within ``near`` of each sample, NaN where none."""
    tops = np.full(len(x), np.nan)
    buildings = [o for o in obstacles if math.isfinite(o.height)]
    if not buildings:
        return tops
    footprints = frame.geometry_to_enu(np.array([o.footprint for o in buildings], dtype=object))
    local = tuple(LocalObstacle(fp, o.height, o.name) for o, fp in zip(buildings, footprints))
    standing = standing_obstacles(local, ground, near, 0.0).tops
    points = shapely.points(x, y)
    tree = shapely.STRtree([o.footprint for o in standing])
    sample, building = tree.query(points, predicate="dwithin", distance=near)
    heights = np.array([o.height for o in standing])
    np.fmax.at(tops, sample, heights[building])
    return tops


def _hillshade(ground, bounds):
    """RGBA hillshade (tinted by height) of ``ground`` over ``bounds``, its extent and the
    ground's range there."""
    minx, miny, maxx, maxy = bounds
    cell = max(maxx - minx, maxy - miny) / SHADE_CELLS
    xs = np.arange(minx + cell / 2, maxx, cell)
    ys = np.arange(maxy - cell / 2, miny, -cell)
    gx, gy = np.meshgrid(xs, ys)
    z = ground.heights(gx.ravel(), gy.ravel()).reshape(gx.shape)
    known = np.isfinite(z)
    if not known.any():
        return np.zeros((1, 1, 4)), (minx, maxx, miny, maxy), (math.nan, math.nan)
    lo, hi = float(np.nanmin(z)), float(np.nanmax(z))
    filled = np.where(known, z, lo)
    light = LightSource(azdeg=315, altdeg=45)
    norm = Normalize(lo, hi if hi > lo else lo + 1.0)
    rgb = light.shade(filled, cmap=TERRAIN_CMAP, norm=norm, blend_mode="soft", dx=cell, dy=cell)
    rgb[..., 3] = np.where(known, 1.0, 0.0)
    extent = (float(xs[0] - cell / 2), float(xs[-1] + cell / 2), float(ys[-1] - cell / 2),
              float(ys[0] + cell / 2))  # fmt: skip
    return rgb, extent, (lo, hi)


def draw_shade(ax, terrain: TerrainLayers) -> None:
    """The hillshade on the map axes ``ax``, over the AOI's fill and under the buildings.

    Parameters
    ----------
    ax : matplotlib axes in ENU metres. terrain : from :func:`terrain_layers`.

    Returns
    -------
    None

    Examples
    --------
    Called by :func:`mavplan.preview.png.render_png` when the layers carry terrain.
    """
    ax.imshow(terrain.shade, extent=terrain.extent, origin="upper", alpha=0.6, zorder=0.6,
              interpolation="bilinear")  # fmt: skip


def draw_profile(ax, terrain: TerrainLayers) -> None:
    """The altitude profile on ``ax``: ground, tolerance band, building tops, flight.

    Parameters
    ----------
    ax : matplotlib axes (x: distance along the path, y: m AMSL). terrain : the profile.

    Returns
    -------
    None

    Examples
    --------
    Called by :func:`mavplan.preview.png.render_png` and :func:`profile_img`.
    """
    d, g, z = terrain.distance, terrain.ground, terrain.flight
    unit, scale = ("km", 1000.0) if d[-1] > 5000 else ("m", 1.0)
    x = d / scale
    floor = float(np.nanmin(g)) - 10.0
    ax.fill_between(x, floor, g, color="#b08d66", alpha=0.55, linewidth=0, label="ground")
    ax.plot(x, g, color="#6d4c41", linewidth=0.8)
    if terrain.band is not None:
        alt, tol = terrain.band
        ax.fill_between(x, g + alt - tol, g + alt + tol, color=COLORS["sweep"], alpha=0.12,
                        linewidth=0, label=f"{alt:g} ± {tol:g} m above ground")  # fmt: skip
    if np.isfinite(terrain.tops).any():
        ax.fill_between(x, g, terrain.tops, where=np.isfinite(terrain.tops), color="#616161",
                        alpha=0.7, linewidth=0, label="building tops (within D_safe)")  # fmt: skip
    on = np.where(terrain.camera, z, np.nan)
    off = np.where(terrain.camera, np.nan, z)
    ax.plot(x, off, color=COLORS["connection"], linewidth=1.0, linestyle="--",
            label="flight (camera off)")  # fmt: skip
    ax.plot(x, on, color=COLORS["sweep"], linewidth=1.2, label="flight (sweeps)")
    ax.set_xlim(0, x[-1] if x[-1] > 0 else 1)
    top = np.nanmax(np.r_[z, g, terrain.tops[np.isfinite(terrain.tops)]])
    ax.set_ylim(floor, top + 0.08 * (top - floor))
    ax.set_xlabel(f"distance along the path ({unit})", fontsize=8.5)
    ax.set_ylabel("m AMSL", fontsize=8.5)
    ax.tick_params(labelsize=8)
    ax.grid(True, color="#d0d0d0", linewidth=0.5)
    ax.legend(loc="upper right", fontsize=7.5, ncol=3, frameon=True, framealpha=0.85)
    airborne = (d > 0) & (d < d[-1])  # not the takeoff and landing at home
    lowest = np.nanmin((z - g)[airborne]) if airborne.any() else math.nan
    ax.set_title(f"altitude profile over {terrain.dem}: lowest {lowest:.1f} m above ground "
                 "(takeoff and landing left out)", fontsize=9, loc="left")  # fmt: skip


def legend_entry(terrain: TerrainLayers):
    """The map legend's entry for the hillshade.

    Parameters
    ----------
    terrain : from :func:`terrain_layers`.

    Returns
    -------
    matplotlib Patch labelled with the DEM and its height range under the map.

    Examples
    --------
    ``legend_entry(terrain).get_label()`` → ``"ground (dem.tif, 31-130 m AMSL)"``.
    """
    from matplotlib.patches import Patch

    lo, hi = terrain.ground_range
    return Patch(facecolor="#d9c48f", edgecolor="#b08d66",
                 label=f"ground ({terrain.dem}, {lo:.0f}-{hi:.0f} m AMSL)")  # fmt: skip


def png_bytes(draw, terrain: TerrainLayers, size: tuple[float, float], dpi: int = 110) -> bytes:
    """``draw(ax, terrain)`` alone on a figure of ``size`` inches, as PNG bytes (for HTML).

    Parameters
    ----------
    draw : a drawing function such as :func:`draw_profile`. terrain : what it draws.
    size : (width, height) in inches. dpi : resolution.

    Returns
    -------
    bytes of a PNG file.

    Examples
    --------
    ``png_bytes(draw_profile, terrain, (9.0, 2.6))[:4] == b"\\x89PNG"``.
    """
    fig = Figure(figsize=size, dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.08, 0.18, 0.9, 0.7))
    draw(ax, terrain)
    buf = io.BytesIO()
    canvas.print_png(buf)
    return buf.getvalue()


def shade_svg(terrain: TerrainLayers) -> str:
    """The hillshade as an SVG ``<image>`` (inline PNG) in the drawing's metres (y = −north).

    Parameters
    ----------
    terrain : from :func:`terrain_layers`.

    Returns
    -------
    str: one ``<g id="layer-terrain">`` element.

    Examples
    --------
    ``shade_svg(terrain).startswith('<g id="layer-terrain"')``.
    """
    from matplotlib.image import imsave

    buf = io.BytesIO()
    imsave(buf, np.clip(terrain.shade, 0, 1), format="png")
    x0, x1, y0, y1 = terrain.extent
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return (f'<g id="layer-terrain" opacity="0.6"><image x="{x0:.2f}" y="{-y1:.2f}" '
            f'width="{x1 - x0:.2f}" height="{y1 - y0:.2f}" preserveAspectRatio="none" '
            f'href="data:image/png;base64,{data}"/></g>')  # fmt: skip


def profile_img(terrain: TerrainLayers) -> str:
    """The altitude profile as an inline PNG ``<img>`` (for the HTML map page).

    Parameters
    ----------
    terrain : from :func:`terrain_layers`.

    Returns
    -------
    str: a ``<figure id="profile">`` element.

    Examples
    --------
    ``profile_img(terrain).startswith('<figure id="profile"')``.
    """
    data = base64.b64encode(png_bytes(draw_profile, terrain, (9.0, 2.6))).decode("ascii")
    return (f'<figure id="profile" style="margin:0"><img alt="altitude profile along the path" '
            f'style="max-width:100%" src="data:image/png;base64,{data}"></figure>')  # fmt: skip
