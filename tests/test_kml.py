"""KML export for Google Earth: what `mavplan plan -o x.kml` writes must parse as KML 2.2 and
carry exactly the mission's coordinates, sweeps and connections apart, with the altitude reference
said in ``altitudeMode``."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import examples
import numpy as np
import pytest

from mavplan.cli import main
from mavplan.formats import read_mission, write_mission
from mavplan.formats.kml_out import mission_kml
from mavplan.mission.items import DO_SET_CAM_TRIGG_DIST, NAV_TAKEOFF

# No climbing: Hotelli Torni stays a fence exclusion (a keep-out polygon here).
HELSINKI = [*examples.HELSINKI, "--hmax", "60"]
K = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture(scope="module")
def helsinki(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("kml")
    plan, kml = out / "helsinki.plan", out / "helsinki.kml"
    assert main(["plan", *HELSINKI, "-o", str(plan), "--quiet"]) == 0
    assert main(["plan", *HELSINKI, "-o", str(kml), "--quiet"]) == 0
    return {"plan": plan, "kml": kml}


def _pieces(root: ET.Element) -> list[tuple[str, str, list[tuple[float, float, float]]]]:
    """(style, altitudeMode, [(lon, lat, alt)]) of every path LineString, in flight order."""
    found = []
    for mark in root.iter(f"{K}Placemark"):
        line = mark.find(f"{K}LineString")
        if line is None:
            continue
        order = int(mark.find(f"{K}ExtendedData/{K}Data[@name='order']/{K}value").text)
        coords = [tuple(float(v) for v in c.split(",")) for c in
                  line.find(f"{K}coordinates").text.split()]  # fmt: skip
        style = mark.find(f"{K}styleUrl").text
        found.append((order, style, line.find(f"{K}altitudeMode").text, coords))
    return [(s, m, c) for _, s, m, c in sorted(found)]


def _flown_items(mission) -> list[tuple[float, float, float, bool]]:
    """(lon, lat, alt, camera on after it) of the positional items, in order."""
    out, camera = [], False
    for item in mission.items:
        if item.command == DO_SET_CAM_TRIGG_DIST:
            camera = item.params[0] > 0
            if out:
                out[-1] = (*out[-1][:3], camera)
        elif item.is_positional and item.command != NAV_TAKEOFF:
            out.append((item.lon, item.lat, item.alt, camera))
    return out


def test_plan_kml_parses_and_its_path_is_the_missions(helsinki) -> None:
    """`plan -o x.kml` writes the same path the .plan of the same inputs flies, to the mm."""
    root = ET.parse(helsinki["kml"]).getroot()
    assert root.tag == f"{K}kml"
    mission = read_mission(helsinki["plan"])
    pieces = _pieces(root)
    assert {m for _, m, _ in pieces} == {"relativeToGround"}  # home altitude 0: not absolute
    assert sum(s == "#sweep" for s, _, _ in pieces) == mission.metadata["sweeps"] == 30

    path = [p for _, _, coords in pieces for p in coords]
    # Consecutive pieces share their junction vertex; drop the repeats to get the flown polyline.
    flown = [p for i, p in enumerate(path) if i == 0 or p != path[i - 1]]
    items = _flown_items(mission)
    j = 0
    for lon, lat, alt, _ in items:  # every item, in order, as a vertex of the KML path
        while j < len(flown) and not (abs(flown[j][0] - lon) < 1e-8
                                      and abs(flown[j][1] - lat) < 1e-8
                                      and abs(flown[j][2] - alt) < 0.005):  # fmt: skip
            j += 1
        assert j < len(flown), f"item at {lat}, {lon}, {alt} m is not on the KML path"
    # Sweeps are exactly the stretches between a waypoint that starts the camera and the next.
    sweep_coords = [coords for s, _, coords in pieces if s == "#sweep"]
    starts = [(lon, lat) for lon, lat, _, on in items if on]
    assert np.allclose([c[0][:2] for c in sweep_coords], starts, rtol=0, atol=1e-8)


def test_kml_holds_the_aoi_and_keep_out_polygons(helsinki) -> None:
    root = ET.parse(helsinki["kml"]).getroot()
    mission = read_mission(helsinki["plan"])
    polys = {m.find(f"{K}name").text: m for m in root.iter(f"{K}Placemark")
             if m.find(f"{K}Polygon") is not None}  # fmt: skip
    ring = polys["area of interest"].find(f".//{K}LinearRing/{K}coordinates").text.split()
    lonlat = [tuple(float(v) for v in c.split(",")[:2]) for c in ring]
    aoi = [(lon, lat) for lat, lon in mission.metadata["aoi"]]
    assert np.allclose(lonlat, aoi, rtol=0, atol=1e-8)
    exclusions = [f for f in mission.fence_polygons if not f.inclusion]
    assert sum(name.startswith("keep-out") for name in polys) == len(exclusions) == 1


def test_absolute_altitudes_add_the_home_altitude(helsinki, tmp_path) -> None:
    mission = read_mission(helsinki["plan"])
    lat, lon, _ = mission.home
    high = dataclasses.replace(mission, home=(lat, lon, 412.5))
    root = ET.fromstring(mission_kml(high).encode())
    pieces = _pieces(root)
    assert {m for _, m, _ in pieces} == {"absolute"}  # a home altitude is given: absolute
    sweep_alts = {round(p[2], 2) for s, _, c in pieces if s == "#sweep" for p in c}
    assert sweep_alts == {472.5}  # 60 m above a home at 412.5 m AMSL
    relative = ET.fromstring(mission_kml(high, altitude_mode="relativeToGround").encode())
    assert {round(p[2], 2) for s, _, c in _pieces(relative) if s == "#sweep" for p in c} == {60.0}
    # Written through the suffix dispatch as well.
    out = tmp_path / "high.kml"
    write_mission(out, high)
    assert ET.parse(out).getroot().find(f".//{K}altitudeMode").text == "absolute"


def test_kml_cannot_be_read_back_as_a_mission(helsinki, capsys) -> None:
    """KML is an export only: reading one says which files a mission can come from."""
    assert main(["info", str(helsinki["kml"])]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mavplan: error: ") and ".plan" in err and err.count("\n") == 1
