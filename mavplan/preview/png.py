"""The preview picture: the plan over the buildings, in metres, as a surveyor checks it.

Drawn with matplotlib's Agg canvas directly (no pyplot, no screen, no global state), in the ENU
frame at home: equal aspect, a scale bar, a north arrow (north at home: the frame's +y), a legend
and the key numbers (length, photos, flight time, coverage) in the title block.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PathCollection, PolyCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.path import Path
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
from shapely.geometry.polygon import orient

from ..formats.atomic import write_bytes_atomic
from ..metrics import DARK_REASONS
from .layers import PreviewLayers
from .style import COLORS, nice_length, palette

BUILDING_CMAP = LinearSegmentedColormap.from_list(
    "buildings", [COLORS["building_low"], COLORS["building_high"]]
)
DPI = 120
MAP_WIDTH_IN = 8.5
PANEL_WIDTH_IN = 3.4
# Direction arrows on sweeps: enough to read the order, not so many they clutter a big survey.
MAX_SWEEP_ARROWS = 300
MAX_CLIMB_LABELS = 30


@dataclass(frozen=True)
class RenderedPng:
    """What was written: the image size and the AOI's box in image pixels (x0, y0, x1, y1), rows
    counted from the top, so a check can look at the pixels inside the area."""

    width: int
    height: int
    aoi_box_px: tuple[float, float, float, float] | None


def render_png(layers: PreviewLayers) -> tuple[bytes, RenderedPng]:
    """The preview as PNG bytes, and where the AOI landed in the picture."""
    minx, miny, maxx, maxy = layers.bounds()
    dx, dy = maxx - minx, maxy - miny
    map_h = min(11.0, max(4.5, MAP_WIDTH_IN * dy / dx))
    left, right_gap, right, top, bottom = 0.85, 0.35, 0.2, 1.05, 0.65
    if layers.terrain is not None:  # the altitude profile goes under the map
        from .terrain import PROFILE_HEIGHT_IN

        bottom += PROFILE_HEIGHT_IN
    width_in = left + MAP_WIDTH_IN + right_gap + PANEL_WIDTH_IN + right
    height_in = top + map_h + bottom
    fig = Figure(figsize=(width_in, height_in), dpi=DPI, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes(
        (left / width_in, bottom / height_in, MAP_WIDTH_IN / width_in, map_h / height_in)
    )
    ax.set_facecolor("#fafafa")
    # Limits that fill the map box at equal scale (the shorter side's range grows, centred).
    scale = max(dx / MAP_WIDTH_IN, dy / map_h)
    cx, cy = (minx + maxx) / 2, (miny + maxy) / 2
    ax.set_xlim(cx - scale * MAP_WIDTH_IN / 2, cx + scale * MAP_WIDTH_IN / 2)
    ax.set_ylim(cy - scale * map_h / 2, cy + scale * map_h / 2)
    ax.set_aspect("equal", adjustable="box")

    handles = _draw_layers(ax, layers)
    if layers.terrain is not None:
        from .terrain import PROFILE_HEIGHT_IN, draw_profile, draw_shade, legend_entry

        draw_shade(ax, layers.terrain)
        handles.append(legend_entry(layers.terrain))
        box = (left, 0.5, MAP_WIDTH_IN, PROFILE_HEIGHT_IN - 0.85)  # inches
        scale_in = (width_in, height_in, width_in, height_in)
        draw_profile(fig.add_axes(tuple(v / s for v, s in zip(box, scale_in))), layers.terrain)

    ax.set_xlabel("east of home (m)")
    ax.set_ylabel("north of home (m)")
    ax.grid(True, color="#d0d0d0", linewidth=0.5, zorder=0)
    ax.tick_params(labelsize=8)
    _scale_bar(ax, dx)
    _north_arrow(ax)
    _title_block(fig, layers, width_in, height_in)
    _side_panel(fig, canvas, handles, layers, (left + MAP_WIDTH_IN + right_gap) / width_in,
                (top, bottom, width_in, height_in))  # fmt: skip
    canvas.draw()
    box = None
    if layers.aoi:
        x0, y0, x1, y1 = layers.aoi[0].bounds
        (px0, py0), (px1, py1) = ax.transData.transform([(x0, y0), (x1, y1)])
        h_px = canvas.get_width_height()[1]
        box = (float(px0), float(h_px - py1), float(px1), float(h_px - py0))
    buf = io.BytesIO()
    canvas.print_png(buf)
    width_px, height_px = canvas.get_width_height()
    info = RenderedPng(int(width_px), int(height_px), box)
    return buf.getvalue(), info


def _title_block(fig: Figure, layers: PreviewLayers, width_in: float, height_in: float) -> None:
    """The title and the key numbers above the map."""
    figs = layers.figures
    fig.text(
        0.5 / width_in,
        1 - 0.32 / height_in,
        f"mavplan preview — {layers.title}",
        fontsize=15,
        fontweight="bold",
        va="center",
    )
    fig.text(0.5 / width_in, 1 - 0.64 / height_in, figs.line(), fontsize=12.5, va="center")
    fig.text(
        0.5 / width_in,
        1 - 0.9 / height_in,
        figs.detail(),
        fontsize=9.5,
        va="center",
        color="#444444",
    )


def _side_panel(fig: Figure, canvas, handles: list, layers: PreviewLayers, panel_x: float,
                box: tuple[float, float, float, float]) -> None:  # fmt: skip
    """Right of the map: the legend, the building height bar, the details table and home.

    ``box`` is (top margin, bottom margin, figure width, figure height) in inches."""
    top, bottom, width_in, height_in = box
    norm = _building_norm(layers)
    panel_top = 1 - top / height_in
    legend = fig.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(panel_x, panel_top),
        frameon=False,
        fontsize=9,
        handlelength=2.6,
        borderaxespad=0.0,
    )
    if norm is not None:
        cax = fig.add_axes(
            (
                panel_x,
                bottom / height_in + 0.95 / height_in,
                (PANEL_WIDTH_IN - 0.4) / width_in,
                0.16 / height_in,
            )
        )
        bar = fig.colorbar(_scalar_mappable(norm), cax=cax, orientation="horizontal")
        bar.set_label("building height (m above ground)", fontsize=8.5)
        bar.ax.tick_params(labelsize=8)
        if layers.survey_altitude is not None and layers.survey_altitude <= norm.vmax:
            bar.ax.axvline(layers.survey_altitude, color=COLORS["sweep"], linewidth=2)
            bar.ax.text(
                layers.survey_altitude,
                1.25,
                "survey alt.",
                color=COLORS["sweep"],
                fontsize=7.5,
                ha="center",
                va="bottom",
                transform=bar.ax.get_xaxis_transform(),
            )
    if layers.details:  # under the legend, wherever its last entry ended
        legend_bottom = legend.get_window_extent(canvas.get_renderer()).y0 / fig.bbox.height
        table = "\n".join(f"{k}: {v}" for k, v in layers.details)
        fig.text(
            panel_x,
            legend_bottom - 0.25 / height_in,
            table,
            fontsize=8.5,
            va="top",
            color="#333333",
            linespacing=1.45,
        )
    home_lat, home_lon = layers.frame.lat0, layers.frame.lon0
    fig.text(
        panel_x,
        bottom / height_in + 0.3 / height_in,
        f"home {home_lat:.6f}, {home_lon:.6f}\nENU metres from home; north up",
        fontsize=8,
        color="#555555",
        va="bottom",
    )


def write_png(path: str | os.PathLike[str], layers: PreviewLayers) -> RenderedPng:
    """Render and write the PNG atomically (rendered fully in memory first)."""
    data, info = render_png(layers)
    write_bytes_atomic(path, data)
    return info


def _building_norm(layers: PreviewLayers) -> Normalize | None:
    if not layers.buildings:
        return None
    top = max(h for _, h in layers.buildings)
    return Normalize(0.0, max(top, 1.0))


def _scalar_mappable(norm: Normalize):
    from matplotlib.cm import ScalarMappable

    return ScalarMappable(norm=norm, cmap=BUILDING_CMAP)


def _path(poly) -> Path:
    """A polygon with its holes as one matplotlib path (holes left unfilled)."""
    poly = orient(poly, 1.0)  # holes wound against the outer ring: left unfilled
    return Path.make_compound_path(*[Path(np.asarray(ring.coords)[:, :2], closed=True)
                                     for ring in (poly.exterior, *poly.interiors)])  # fmt: skip


def _rings(polys) -> list[np.ndarray]:
    return [np.asarray(p.exterior.coords)[:, :2] for p in polys if not p.is_empty]


def _lines(ax, handles: list, paths, label: str, *, color: str, width: float, zorder: float,
           style="solid", **extra) -> None:  # fmt: skip
    """Polylines and their legend entry, drawn from one style."""
    ax.add_collection(LineCollection(paths, colors=color, linewidths=width, linestyles=style,
                                     zorder=zorder, **extra))  # fmt: skip
    handles.append(Line2D([], [], color=color, linewidth=width, linestyle=style, label=label))


def _areas(ax, handles: list, rings, label: str, *, face: str, edge: str, width: float,
           zorder: float, hatch: str | None = None,
           legend_face: str | None = None) -> None:  # fmt: skip
    """Polygons and their legend entry, drawn from one style (``legend_face`` when the fill is
    drawn elsewhere)."""
    ax.add_collection(PolyCollection(rings, facecolors=face, edgecolors=edge, linewidths=width,
                                     hatch=hatch, zorder=zorder))  # fmt: skip
    handles.append(Patch(facecolor=legend_face or face, edgecolor=edge, linewidth=width,
                         hatch=hatch, label=label))  # fmt: skip


def _draw_layers(ax, layers: PreviewLayers) -> list:
    """Every layer in drawing order; returns the legend handles."""
    handles: list = []
    _draw_ground(ax, handles, layers)
    _draw_path(ax, handles, layers)
    _draw_flight(ax, handles, layers)
    _draw_markers(ax, handles, layers)
    return handles


def _draw_ground(ax, handles: list, layers: PreviewLayers) -> None:
    """The polygons under the path: AOI, buildings, dark ground, fence."""
    c = COLORS
    if layers.aoi:
        ax.add_collection(
            PolyCollection(
                _rings(layers.aoi), facecolors=c["aoi_fill"], edgecolors="none", zorder=0.5
            )
        )
    if layers.buildings:
        norm = _building_norm(layers)
        polys = [np.asarray(p.exterior.coords)[:, :2] for p, _ in layers.buildings]
        heights = np.array([h for _, h in layers.buildings])
        coll = PolyCollection(
            polys,
            array=heights,
            cmap=BUILDING_CMAP,
            norm=norm,
            edgecolors="#9e9e9e",
            linewidths=0.3,
            zorder=1,
        )
        ax.add_collection(coll)
        handles.append(
            Patch(
                facecolor="#9e9e9e",
                edgecolor="#757575",
                label=f"buildings ({len(layers.buildings)}), shade = height",
            )
        )
    for reason, polys, area in layers.dark:
        colour = c[f"dark_{reason}"]
        ax.add_collection(PathCollection([_path(p) for p in polys], facecolors=colour,
                                         edgecolors=colour, linewidths=0.3, alpha=0.9,
                                         zorder=1.2))  # fmt: skip
        handles.append(Patch(facecolor=colour, edgecolor=colour,
                             label=f"dark ground: {DARK_REASONS[reason]} ({area:,.0f} m²)"))
    if layers.inclusions:
        _lines(ax, handles, _rings(layers.inclusions), "geofence (inclusion)",
               color=c["inclusion"], width=1.0, style=(0, (1, 2)), zorder=2)  # fmt: skip
    if layers.exclusions:
        _areas(ax, handles, _rings(layers.exclusions),
               f"keep-out (fence exclusion, {len(layers.exclusions)})", face="#c6282833",
               edge=c["exclusion"], width=1.2, hatch="////", zorder=2.5)  # fmt: skip
    if layers.aoi:  # its fill is drawn first, under everything
        _areas(ax, handles, _rings(layers.aoi), "area of interest", face="none",
               edge=c["aoi"], width=2.0, zorder=3, legend_face=c["aoi_fill"])  # fmt: skip


def _draw_path(ax, handles: list, layers: PreviewLayers) -> None:
    """The planned path: connections, climbs (labelled with their top), sweeps, photo centres."""
    c = palette(layers.vehicle)
    if layers.connections:
        _lines(ax, handles, [p[:, :2] for p in layers.connections], "connection (camera off)",
               color=c["connection"], width=1.3, style=(0, (4, 2.5)), zorder=4)  # fmt: skip
    if layers.climbs:
        top = max(float(p[:, 2].max()) for p in layers.climbs)
        _lines(ax, handles, [p[:, :2] for p in layers.climbs],
               f"climb over buildings (up to {top:.1f} m)", color=c["climb"], width=3.2,
               zorder=4.2, capstyle="round")  # fmt: skip
        for p in layers.climbs[:MAX_CLIMB_LABELS]:
            k = int(np.argmax(p[:, 2]))
            ax.annotate(
                f"{p[k, 2]:.1f} m",
                xy=(p[k, 0], p[k, 1]),
                xytext=(6, 0),
                textcoords="offset points",
                fontsize=8,
                color=c["climb"],
                fontweight="bold",
                va="center",
                zorder=9,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
            )
    if layers.sweeps:
        _lines(ax, handles, [p[:, :2] for p in layers.sweeps],
               f"sweep, camera on ({len(layers.sweeps)})", color=c["sweep"], width=1.8,
               zorder=4.5)  # fmt: skip
        _sweep_arrows(ax, layers)
    if len(layers.photos):
        ax.plot(
            layers.photos[:, 0],
            layers.photos[:, 1],
            linestyle="none",
            marker="o",
            markersize=2.4,
            markerfacecolor="white",
            markeredgecolor=c["photo"],
            markeredgewidth=0.6,
            zorder=6,
        )
        handles.append(
            Line2D(
                [],
                [],
                linestyle="none",
                marker="o",
                markersize=4,
                markerfacecolor="white",
                markeredgecolor=c["photo"],
                label=f"photo centres ({len(layers.photos)})",
            )
        )


def _draw_markers(ax, handles: list, layers: PreviewLayers) -> None:
    """Survey start and end, and home on top."""
    c = COLORS
    for key, point, marker, label, size in (
        ("start", layers.start, "o", layers.start_label, 9),
        ("end", layers.end, "s", layers.end_label, 8),
        ("home", layers.home, "^", "home (takeoff, RTL)", 11),
    ):
        if point is None:
            continue
        ax.plot(
            [point[0]],
            [point[1]],
            marker=marker,
            markersize=size,
            color=c[key],
            markeredgecolor="white",
            markeredgewidth=1.2,
            linestyle="none",
            zorder=8,
        )
        handles.append(
            Line2D(
                [],
                [],
                marker=marker,
                markersize=size * 0.8,
                color=c[key],
                markeredgecolor="white",
                linestyle="none",
                label=label,
            )
        )


def _draw_flight(ax, handles: list, layers: PreviewLayers) -> None:
    """A flight over the plan: real photo footprints (translucent), the track, photo centres."""
    c = COLORS
    if layers.shot_footprints:
        _areas(ax, handles, _rings(layers.shot_footprints),
               f"real photo footprints ({len(layers.shot_footprints)})", face=c["shot"] + "26",
               edge=c["shot"] + "99", width=0.5, zorder=3.4)  # fmt: skip
    if layers.flown:
        _lines(ax, handles, [p[:, :2] for p in layers.flown], "flown track", color=c["track"],
               width=1.1, zorder=5.5)  # fmt: skip
    if len(layers.shots):
        ax.plot(layers.shots[:, 0], layers.shots[:, 1], linestyle="none", marker="x",
                markersize=3.2, color=c["shot"], markeredgewidth=0.9, zorder=6.5)  # fmt: skip
        handles.append(Line2D([], [], linestyle="none", marker="x", markersize=4.5,
                              color=c["shot"], label=f"photos taken ({len(layers.shots)})"))


def _sweep_arrows(ax, layers: PreviewLayers) -> None:
    """A small arrowhead mid-sweep shows the direction each line is flown."""
    if len(layers.sweeps) > MAX_SWEEP_ARROWS:
        return
    for piece in layers.sweeps:
        a, b = piece[0, :2], piece[-1, :2]
        length = float(np.hypot(*(b - a)))
        if length < 1e-6:
            continue
        mid = (a + b) / 2
        step = (b - a) / length * min(1.0, length / 10)
        ax.annotate(
            "",
            xy=tuple(mid + step),
            xytext=tuple(mid - step),
            arrowprops={
                "arrowstyle": "-|>,head_length=0.6,head_width=0.3",
                "color": palette(layers.vehicle)["sweep"],
                "linewidth": 0,
            },
            zorder=4.6,
        )


def _scale_bar(ax, span: float) -> None:
    length = nice_length(span)
    label = f"{length / 1000:g} km" if length >= 1000 else f"{length:g} m"
    bar = AnchoredSizeBar(
        ax.transData,
        length,
        label,
        loc="lower left",
        pad=0.6,
        borderpad=0.8,
        sep=4,
        frameon=True,
        size_vertical=span / 250,
        color="black",
        fontproperties={"size": 9},
    )
    bar.patch.set_alpha(0.85)
    bar.patch.set_edgecolor("#999999")
    bar.set_zorder(10)
    ax.add_artist(bar)


def _north_arrow(ax) -> None:
    ax.annotate(
        "N",
        xy=(0.955, 0.965),
        xytext=(0.955, 0.855),
        xycoords="axes fraction",
        textcoords="axes fraction",
        ha="center",
        va="center",
        fontsize=12,
        fontweight="bold",
        zorder=10,
        bbox={"boxstyle": "circle,pad=0.2", "fc": "white", "ec": "#999999"},
        arrowprops={
            "arrowstyle": "-|>,head_length=0.8,head_width=0.4",
            "color": "black",
            "linewidth": 2,
        },
    )


__all__ = ["COLORS", "RenderedPng", "render_png", "write_png"]
