"""The preview a surveyor looks at before flying: the PNG picture and the HTML map.

The Helsinki example (README command) is planned once with ``--preview``; the picture must show
the path where the area is, the map must carry the mission's own coordinates and load in a
browser without script errors. Bad requests fail with one line, exit 2 and no file.
"""

from __future__ import annotations

import functools
import http.server
import json
import os
import re
import shlex
import shutil
import subprocess
import threading
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import examples
import numpy as np
import pytest
from shapely.geometry import LineString, Point

from mavplan.cli import main
from mavplan.formats import read_mission, write_mission
from mavplan.formats.atomic import write_bytes_atomic
from mavplan.mission.items import NAV_TAKEOFF
from mavplan.preview.html import LEAFLET_JS, LEAFLET_VERSION
from mavplan.preview.layers import read_layers
from mavplan.preview.png import write_png
from mavplan.preview.style import COLORS

ROOT = examples.ROOT
BUILDINGS = examples.HELSINKI_BUILDINGS
HELSINKI = examples.HELSINKI
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def helsinki(tmp_path_factory) -> dict[str, Path]:
    """The README example planned once, with the PNG preview written by `plan --preview`."""
    out = tmp_path_factory.mktemp("helsinki")
    plan, png = out / "helsinki.plan", out / "plan-preview.png"
    assert main(["plan", *HELSINKI, "-o", str(plan), "--preview", str(png), "--quiet"]) == 0
    html = out / "helsinki.html"
    assert main(["preview", str(plan), "--obstacles", str(BUILDINGS), "-o", str(html)]) == 0
    return {"dir": out, "plan": plan, "png": png, "html": html}


def _rgb(hex_color: str) -> np.ndarray:
    return np.array([int(hex_color[i : i + 2], 16) for i in (1, 3, 5)], float)


def _color_mask(path: Path, hex_color: str, tol: float = 12) -> np.ndarray:
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    return np.abs(img[..., :3] * 255 - _rgb(hex_color)).max(axis=2) <= tol


# ------------------------------------------------------------------------------------------ PNG


def test_plan_preview_writes_a_png_of_the_mission(helsinki) -> None:
    data = helsinki["png"].read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    # Sweep-coloured pixels are there, not a blank or an error picture.
    assert _color_mask(helsinki["png"], COLORS["sweep"]).sum() > 10_000


def test_helsinki_png_shows_the_path_inside_the_area(helsinki) -> None:
    layers = read_layers(helsinki["plan"], obstacles_path=BUILDINGS)
    out = helsinki["dir"] / "check.png"
    info = write_png(out, layers)
    mask = _color_mask(out, COLORS["sweep"])
    assert mask.shape == (info.height, info.width)
    assert info.width >= 1200 and info.height >= 1000  # legible when printed or zoomed

    x0, y0, x1, y1 = info.aoi_box_px
    ys, xs = np.nonzero(mask)
    inside = (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)
    # Each metre of sweep is at least a pixel of line (the AOI box gives the picture's scale).
    aoi_width_m = layers.aoi[0].bounds[2] - layers.aoi[0].bounds[0]
    px_per_m = (x1 - x0) / aoi_width_m
    sweep_m = sum(float(np.linalg.norm(np.diff(s[:, :2], axis=0), axis=1).sum())
                  for s in layers.sweeps)  # fmt: skip
    assert inside.sum() >= sweep_m * px_per_m
    assert inside.mean() > 0.95  # the rest is the legend's swatch
    # The sweeps cover the area from its south to its north edge.
    assert np.ptp(ys[inside]) > 0.85 * (y1 - y0)
    # The climb over Hotelli Torni (the only building above 50 m) is drawn.
    assert _color_mask(out, COLORS["climb"]).sum() > 100


def test_layers_follow_the_mission_items(helsinki) -> None:
    mission = read_mission(helsinki["plan"])
    layers = read_layers(helsinki["plan"], obstacles_path=BUILDINGS)
    meta = mission.metadata
    assert len(layers.sweeps) == meta["sweeps"]
    assert len(layers.photos) == meta["photos"]  # as mavplan.metrics counts them
    assert layers.figures.ground_coverage == meta["ground_coverage"]
    assert layers.figures.attainable == meta["attainable"]
    assert layers.figures.free_space_coverage == meta["free_space_coverage"]
    assert layers.survey_altitude == meta["altitude_m"]
    # Sweeps are flown at the survey altitude; only connections climb, and over 60 m.
    assert all(np.allclose(s[:, 2], 60.0) for s in layers.sweeps)
    assert layers.climbs and all(c[:, 2].max() > 60.5 for c in layers.climbs)
    # Photos lie on the sweeps: on the start line, then one trigger distance apart, on the end.
    line = LineString(layers.sweeps[0][:, :2])
    on_first = [p for p in layers.photos if line.distance(Point(p[:2])) < 1e-6]
    along = np.sort([line.project(Point(p[:2])) for p in on_first])
    assert along[0] == pytest.approx(0, abs=1e-6)
    assert along[-1] == pytest.approx(line.length, abs=1e-6)
    assert np.diff(along)[:-1] == pytest.approx(meta["trigger_distance_m"], abs=1e-6)
    assert all(any(LineString(s[:, :2]).distance(Point(p[:2])) < 1e-6 for s in layers.sweeps)
               for p in layers.photos[::37])  # fmt: skip
    # Buildings near the survey, with their heights; the keep-out zones from the fence (none here:
    # the only building above 50 m, Hotelli Torni, is climbed over, and a fence polygon has no
    # height, so it is not an exclusion; test_cli checks that with --hmax 60 it is).
    assert len(layers.buildings) > 100 and max(h for _, h in layers.buildings) == 70
    assert len(layers.exclusions) == sum(not f.inclusion for f in mission.fence_polygons) == 0


def test_waypoints_file_previews_without_survey_metadata(helsinki, tmp_path) -> None:
    """A Mission Planner file has no AOI or figures block: the path is still drawn."""
    wp = tmp_path / "helsinki.waypoints"
    write_mission(wp, read_mission(helsinki["plan"]))
    out = tmp_path / "wp.png"
    assert main(["preview", str(wp), "-o", str(out)]) == 0
    layers = read_layers(wp)
    assert layers.aoi == () and len(layers.sweeps) == 30
    assert _color_mask(out, COLORS["sweep"]).sum() > 10_000


# ----------------------------------------------------------------------------------------- HTML


class _Page(HTMLParser):
    """Collects the embedded JSON scripts and the inline SVG's source span."""

    def __init__(self) -> None:
        super().__init__()
        self.scripts: dict[str, str] = {}
        self._script: str | None = None
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs) -> None:
        self.tags.append(tag)
        attrs = dict(attrs)
        if tag == "script" and attrs.get("type") == "application/json":
            self._script = attrs["id"]
            self.scripts[self._script] = ""

    def handle_endtag(self, tag) -> None:
        if tag == "script":
            self._script = None

    def handle_data(self, data) -> None:
        if self._script is not None:
            self.scripts[self._script] += data


def test_html_map_holds_the_mission_coordinates_and_parses(helsinki) -> None:
    text = helsinki["html"].read_text(encoding="utf-8")
    page = _Page()
    page.feed(text)
    assert {"svg", "polyline", "script"} <= set(page.tags)
    data = json.loads(page.scripts["mavplan-layers"])
    # The inline drawing is well-formed SVG with a sweep group of one polyline per sweep.
    svg = ET.fromstring(text[text.index("<svg") : text.index("</svg>") + 6])
    ns = "{http://www.w3.org/2000/svg}"
    sweeps = svg.find(f".//{ns}g[@id='layer-sweeps']")
    assert len(sweeps.findall(f"{ns}polyline")) == len(data["sweeps"]["features"]) == 30

    vertices = np.array([c for layer in ("sweeps", "connections")
                         for f in data[layer]["features"]
                         for c in f["geometry"]["coordinates"]])  # fmt: skip
    mission = read_mission(helsinki["plan"])
    for item in mission.items:
        if item.is_positional and item.command != NAV_TAKEOFF:
            # 7 decimals: ~1 cm; the same place may be a vertex at two heights (takeoff, RTL)
            d = np.abs(vertices - [item.lon, item.lat, 0.0])
            match = (d[:, :2].max(axis=1) < 2e-7) & (np.abs(vertices[:, 2] - item.alt) < 0.01)
            assert match.any(), item
    photos = data["photos"]["features"][0]["geometry"]["coordinates"]
    assert len(photos) == mission.metadata["photos"]
    aoi = data["aoi"]["features"][0]["geometry"]["coordinates"][0]
    assert np.allclose(aoi, [[lon, lat] for lat, lon in mission.metadata["aoi"]], atol=2e-7)
    # Online, Leaflet comes pinned and integrity-checked.
    assert f'src="{LEAFLET_JS}" integrity="sha256-' in text and LEAFLET_VERSION in LEAFLET_JS


def _chromium_dom(url: str, profile: Path, rules: str) -> tuple[str, str]:
    proc = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         f"--user-data-dir={profile}", f"--host-resolver-rules={rules}",
         "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000", "--dump-dom", url],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout, proc.stderr


def _console_errors(stderr: str) -> list[str]:
    """Uncaught exceptions and console.error lines Chromium logged for the page."""
    return [line for line in stderr.splitlines()
            if "CONSOLE" in line and ("Uncaught" in line or "Error" in line)]  # fmt: skip


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
def test_html_map_loads_offline_in_chromium_without_js_errors(helsinki, tmp_path) -> None:
    # No network at all: the CDN cannot be reached, so the page must fall back to its drawing.
    dom, log = _chromium_dom(helsinki["html"].as_uri(), tmp_path / "profile", "MAP * ~NOTFOUND")
    assert _console_errors(log) == []
    assert "<html lang=\"en\" data-js-errors" not in dom
    assert 'data-map-state="offline"' in dom
    group = re.search(r'<g id="layer-sweeps"[^>]*>(.*?)</g>', dom, re.S)
    assert group is not None and group.group(1).count('<polyline class="sweep"') == 30


# A local copy of the pinned Leaflet's dist/ (.ci/run fetches it with `npm pack leaflet@1.9.4`).
LEAFLET_DIST = os.environ.get("MAVPLAN_LEAFLET_DIST", "")


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
@pytest.mark.skipif(
    not (Path(LEAFLET_DIST) / "leaflet.js").is_file() if LEAFLET_DIST else True,
    reason=f"set MAVPLAN_LEAFLET_DIST to a leaflet {LEAFLET_VERSION} dist/ directory "
    "(npm pack leaflet@1.9.4) to test the online map",
)
def test_html_map_builds_the_leaflet_map_when_leaflet_loads(helsinki, tmp_path) -> None:
    """The online branch, with Leaflet served from a local copy of the npm package's dist/."""
    dist = LEAFLET_DIST
    site = tmp_path / "site"
    shutil.copytree(dist, site / "dist")
    page = helsinki["html"].read_text(encoding="utf-8")
    (site / "map.html").write_text(
        page.replace(f"https://unpkg.com/leaflet@{LEAFLET_VERSION}", ""), encoding="utf-8"
    )
    handler = functools.partial(_QuietHandler, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/map.html"
        dom, log = _chromium_dom(url, tmp_path / "profile", "MAP * ~NOTFOUND, EXCLUDE 127.0.0.1")
    finally:
        server.shutdown()
        thread.join()
    assert _console_errors(log) == []
    assert 'data-map-state="leaflet"' in dom  # Leaflet ran: its integrity hash matched
    assert dom.count("leaflet-interactive") >= 30 + 1138  # sweeps, photos... as map vectors


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


def test_the_preview_commands_in_the_helsinki_readme_run(helsinki, tmp_path, monkeypatch) -> None:
    """The README's preview commands, as written, on the README's helsinki.plan (cwd = repo)."""
    readme = (ROOT / "missions/helsinki_centre/README.md").read_text(encoding="utf-8")
    commands = [shlex.split(line) for line in readme.splitlines()
                if line.startswith(".venv/bin/mavplan preview ")]  # fmt: skip
    assert {c[-1] for c in commands} == {"helsinki.png", "helsinki.html"}
    work = tmp_path / "repo"
    work.mkdir()
    (work / "missions").symlink_to(ROOT / "missions")
    shutil.copy(helsinki["plan"], work / "helsinki.plan")
    monkeypatch.chdir(work)
    for argv in commands:
        assert main(argv[1:]) == 0, argv
        assert (work / argv[-1]).stat().st_size > 10_000


# ------------------------------------------------------------------------------------ bad input


def _fails_cleanly(argv: list[str], capsys, *absent: Path) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("mavplan: error: ") and err.count("\n") == 1, err
    for path in absent:
        assert not path.exists()
    return err


def test_preview_of_a_missing_file_fails_with_one_line(tmp_path, capsys) -> None:
    out = tmp_path / "p.png"
    err = _fails_cleanly(["preview", str(tmp_path / "nope.plan"), "-o", str(out)], capsys, out)
    assert "nope.plan" in err


def test_preview_to_an_unknown_type_fails_before_reading(helsinki, tmp_path, capsys) -> None:
    out = tmp_path / "p.jpg"
    err = _fails_cleanly(["preview", str(helsinki["plan"]), "-o", str(out)], capsys, out)
    assert ".png" in err and ".html" in err
    assert list(tmp_path.iterdir()) == []  # no temporary file left either


def test_preview_of_an_unknown_input_type_fails(tmp_path, capsys) -> None:
    src = tmp_path / "mission.kmz"
    src.write_bytes(b"PK")
    out = tmp_path / "p.png"
    err = _fails_cleanly(["preview", str(src), "-o", str(out)], capsys, out)
    assert ".plan" in err


def test_preview_with_missing_buildings_file_writes_nothing(helsinki, tmp_path, capsys) -> None:
    out = tmp_path / "p.html"
    argv = ["preview", str(helsinki["plan"]), "--obstacles", str(tmp_path / "no.geojson"),
            "-o", str(out)]  # fmt: skip
    _fails_cleanly(argv, capsys, out)


def test_plan_with_a_bad_preview_name_writes_no_plan(tmp_path, capsys) -> None:
    plan, out = tmp_path / "x.plan", tmp_path / "x.svg"
    _fails_cleanly(["plan", *HELSINKI, "-o", str(plan), "--preview", str(out)], capsys, plan, out)


def test_a_failed_picture_write_leaves_the_old_file(tmp_path) -> None:
    """Atomic: when writing fails midway, the previous picture stays and no temporary is left."""
    out = tmp_path / "keep.png"
    out.write_bytes(b"old picture")
    with pytest.raises(TypeError):
        write_bytes_atomic(out, "not bytes")  # type: ignore[arg-type]
    assert out.read_bytes() == b"old picture"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.png"]
