"""A fixed wing's launch heading: its climb-out from home keeps D_safe, the plan and ``info`` say
it, a boxed-in home is refused, and multirotor plans have none (through ``mavplan plan``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from sitl_flight import ring

from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.geodesy import LocalFrame
from mavplan.inputs import read_obstacles
from mavplan.mission.flown import flight_pieces
from mavplan.model import Vehicle
from mavplan.planning.clearance import obstacle_set, path_violations
from mavplan.planning.launch import climb_out
from mavplan.planning.problem import LocalObstacle

HOME = (60.1700, 24.9400)
ALTITUDE = 60.0
D_SAFE = 10.0


def _write(directory: Path, buildings: list[tuple[float, float, float, float, float]]):
    """An AOI 450-650 m north of home and ``buildings`` (n0, e0, n1, e1, height) near it."""
    aoi = directory / "aoi.geojson"
    aoi.write_text(json.dumps({"type": "Polygon", "coordinates": [ring(HOME, 450, -100, 650,
                                                                       100)]}))  # fmt: skip
    features = [{"type": "Feature", "properties": {"name": f"t{k}", "height": h},
                 "geometry": {"type": "Polygon", "coordinates": [ring(HOME, *box)]}}
                for k, (*box, h) in enumerate(buildings)]  # fmt: skip
    path = directory / "buildings.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return aoi, path


def _plan(aoi: Path, buildings: Path, out: Path, *kind: str) -> int:
    return main(["plan", str(aoi), "--obstacles", str(buildings), "--footprint", "60", "40",
                 "--altitude", f"{ALTITUDE:g}", *kind, "--firmware", "ardupilot",
                 "--home", f"{HOME[0]},{HOME[1]}", "--dsafe", f"{D_SAFE:g}", "-o", str(out),
                 "--quiet"])  # fmt: skip


def _plane() -> Vehicle:
    return Vehicle("fixedwing", 15.0, 50.0, firmware="ardupilot", d_safe=D_SAFE)


def _local(buildings: Path) -> list[LocalObstacle]:
    frame = LocalFrame(HOME[0], HOME[1])
    out = []
    for o in read_obstacles(str(buildings)):
        out.append(LocalObstacle(frame.geometry_to_enu(o.footprint), o.height, o.name))
    return out


# A tower 120-160 m straight north of home (the default heading), taller than the climb-out.
TOWER = (120.0, -20.0, 160.0, 20.0, 90.0)


def test_the_launch_heading_turns_away_from_a_tower_ahead_and_keeps_d_safe(tmp_path, capsys):
    aoi, buildings = _write(tmp_path, [TOWER])
    out = tmp_path / "s.plan"
    assert _plan(aoi, buildings, out, "--vehicle", "fixedwing") == 0
    block = json.loads(out.read_text())["mavplan"]
    heading = block["launch_heading_deg"]
    frame = LocalFrame(HOME[0], HOME[1])
    items = json.loads(out.read_text())["mission"]["items"]
    wps = [it["params"][4:7] for it in items if it["command"] == 16][:3]
    ahead = [(*map(float, frame.to_enu(lon, lat, 0.0)[:2]), alt) for lat, lon, alt in wps[1:]]
    rule = obstacle_set(_local(buildings), D_SAFE)
    _, track = climb_out((0.0, 0.0), heading, ALTITUDE, ahead, _plane())
    assert path_violations(rule, track) == []
    _, north = climb_out((0.0, 0.0), 0.0, ALTITUDE, ahead, _plane())
    assert path_violations(rule, north) != []  # straight ahead would have hit the tower
    assert main(["info", str(out)]) == 0
    assert f"launch heading       {heading:g}°" in capsys.readouterr().out
    # The path the mission flies (mavplan check's prediction) climbs out along it, not over home.
    first = flight_pieces(read_mission(out))[0].points
    assert first[0] == (HOME[0], HOME[1], 0.0)
    assert first[1] == pytest.approx((*wps[0][:2], ALTITUDE))


def test_a_home_boxed_in_by_tall_buildings_is_refused_in_one_line(tmp_path, capsys):
    """Walls 60-80 m round home, 45 m tall: overflown at 60 m, but the climb from the ground
    meets them on every heading."""
    walls = [(60, -80, 80, 80, 45.0), (-80, -80, -60, 80, 45.0),
             (-80, 60, 80, 80, 45.0), (-80, -80, 80, -60, 45.0)]  # fmt: skip
    aoi, buildings = _write(tmp_path, walls)
    out = tmp_path / "s.plan"
    assert _plan(aoi, buildings, out, "--vehicle", "fixedwing") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no clear fixed-wing climb-out from home" in err[0]
    assert "move --home to open ground" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("buildings", [[TOWER], []])
def test_a_multirotor_plan_has_no_launch_heading(tmp_path, buildings):
    aoi, path = _write(tmp_path, buildings)
    out = tmp_path / "s.plan"
    assert _plan(aoi, path, out) == 0
    assert "launch_heading_deg" not in json.loads(out.read_text())["mavplan"]
