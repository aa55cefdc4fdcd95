"""The `mavplan` command as a user runs it: outputs that real consumers accept, clear errors."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import examples
import pytest
from mavsdk_harness import FENCE, assert_received_equals_file, vehicle_link

from mavplan.cli import main
from mavplan.formats import read_mission

ROOT = examples.ROOT
MISSIONS = examples.MISSIONS
HELSINKI = examples.HELSINKI
CONCAVE = [str(MISSIONS / "concave/aoi.geojson"), "--footprint", "40", "30", "--altitude", "60"]


def run(args: list[str]) -> int:
    return main(["plan", *args, "--quiet"])


def test_console_script_plans_the_readme_example(tmp_path: Path) -> None:
    out = tmp_path / "helsinki.plan"
    exe = Path(sys.executable).with_name("mavplan")
    proc = subprocess.run([str(exe), "plan", *HELSINKI, "-o", str(out)], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "sweeps" in proc.stdout and "ground coverage 1.000" in proc.stdout
    assert "free-space coverage 1.000" in proc.stdout
    info = subprocess.run([str(exe), "info", str(out), "--json"], capture_output=True, text=True,
                          timeout=60)  # fmt: skip
    data = json.loads(info.stdout)
    assert data["sweeps"] == data["survey"]["sweeps"] > 10
    assert data["photos"] == data["survey"]["photos"]
    assert data["survey"]["gsd_cm"] == pytest.approx(1.46875, abs=1e-4)


def test_planned_city_mission_reaches_a_mavlink_vehicle_unchanged(tmp_path: Path) -> None:
    """mavplan plan → .plan → MAVSDK's importer → mission upload → MAVSDK's vehicle side."""
    out = tmp_path / "x.plan"
    # --hmax 60: no climbing, so Hotelli Torni is flown round and fenced off (a building the path
    # climbs over gets no exclusion polygon: fence polygons have no height).
    assert run([*HELSINKI, "--hmax", "60", "-o", str(out)]) == 0
    text = out.read_text()
    plan = json.loads(text)
    with vehicle_link() as link:
        imported = link.import_plan(text)
        received = link.upload(imported.mission_items)
        fence = link.upload(imported.geofence_items, FENCE)
    assert_received_equals_file(received, plan["mission"]["items"])
    commands = [item["command"] for item in plan["mission"]["items"]]
    assert commands[:2] == [22, 178] and commands[-1] == 20
    # One inclusion polygon (5001) and Hotelli Torni (70 m > 60 m − D_safe) as exclusion (5002).
    assert {i.command for i in fence} == {5001, 5002}


def test_camera_triggers_bracket_every_sweep(tmp_path: Path) -> None:
    out = tmp_path / "u.plan"
    assert run([*CONCAVE, "--side-overlap", "20", "--front-overlap", "70", "-o", str(out)]) == 0
    items = read_mission(out).items
    starts = [i for i, it in enumerate(items) if it.command == 206 and it.params[0] > 0]
    stops = [i for i, it in enumerate(items) if it.command == 206 and it.params[0] == 0]
    # First the camera off (no photo), whatever a mission flown before left it at.
    assert stops[0] == 2 < min(starts) and items[2].params == (0.0, 0.0, 0.0, 0.0)
    stops = stops[1:]
    assert len(starts) == len(stops) > 3
    for start, stop in zip(starts, stops):
        assert items[start].params == (pytest.approx(9.0), 0.0, 1.0, 0.0)  # 30 m · 30 %
        assert items[start - 1].command == 16  # waypoint at the sweep start
        assert [it.command for it in items[start + 1 : stop]] == [16]  # the sweep's end
    # PX4 dialect: DO commands in MAV_FRAME_MISSION, positions relative to home.
    assert {it.frame for it in items if it.command in (178, 206, 20)} == {2}
    assert {it.frame for it in items if it.command in (16, 22)} == {3}


def test_waypoints_file_loads_in_pymavlink_with_the_same_items(tmp_path: Path) -> None:
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavwp

    out = tmp_path / "u.waypoints"
    assert run([*CONCAVE, "--firmware", "ardupilot", "-o", str(out)]) == 0
    ours = read_mission(out)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(out)) == len(ours.items) + 1  # + home row 0
    home = loader.wp(0)
    assert (home.x, home.y) == pytest.approx(ours.home[:2], abs=1e-8)
    for seq, item in enumerate(ours.items, start=1):
        wp = loader.wp(seq)
        assert (wp.command, wp.frame) == (item.command, item.frame)
        if item.is_positional:
            assert (wp.x, wp.y, wp.z) == pytest.approx((item.lat, item.lon, item.alt), abs=1e-7)


@pytest.mark.parametrize("suffix", [".plan", ".waypoints", ".geojson"])
def test_same_input_and_seed_give_byte_identical_files(tmp_path: Path, suffix: str) -> None:
    a, b = tmp_path / f"a{suffix}", tmp_path / f"b{suffix}"
    assert run([*HELSINKI, "--seed", "7", "-o", str(a)]) == 0
    assert run([*HELSINKI, "--seed", "7", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()


def test_geojson_export_has_path_sweeps_and_photos(tmp_path: Path) -> None:
    out = tmp_path / "u.geojson"
    assert run([*CONCAVE, "-o", str(out)]) == 0
    layers = [f["properties"]["layer"] for f in json.loads(out.read_text())["features"]]
    assert layers.count("path") == 1 and layers.count("sweep") > 3 and layers.count("photo") > 20
    lon, lat, alt = json.loads(out.read_text())["features"][0]["geometry"]["coordinates"][1]
    assert 24 < lon < 26 and 60 < lat < 61 and alt == 60  # RFC 7946 order: lon, lat


def _write(tmp_path: Path, name: str, content: str) -> str:
    path = tmp_path / name
    path.write_text(content)
    return str(path)


def _polygon(coords) -> str:
    return json.dumps({"type": "Polygon", "coordinates": [coords]})


SQUARE = [[24.94, 60.17], [24.95, 60.17], [24.95, 60.175], [24.94, 60.175], [24.94, 60.17]]


def _square(tmp_path: Path, *options: str, footprint: tuple[str, str] = ("40", "30")) -> list[str]:
    """Arguments planning the SQUARE area with a footprint and ``options``."""
    return [_write(tmp_path, "a.geojson", _polygon(SQUARE)), "--footprint", *footprint, *options]
BAD_INPUTS = {
    "latitude out of range": (
        lambda t: [_write(t, "a.geojson", _polygon([[-120, 95.0], [-119, 95], [-119, 96],
                                                    [-120, 95]])),
                   "--footprint", "40", "30", "--altitude", "60"],
        "latitude 95.0 is outside [-90, 90]",
    ),
    "lat/lon swapped": (
        lambda t: [_write(t, "a.geojson", _polygon([[35.68, 139.76], [35.69, 139.76],
                                                    [35.69, 139.77], [35.68, 139.76]])),
                   "--footprint", "40", "30", "--altitude", "60"],
        "looks like (lat, lon) order; GeoJSON wants [lon, lat]",
    ),
    "self-intersecting polygon": (
        lambda t: [_write(t, "a.geojson", _polygon([[24.94, 60.17], [24.95, 60.175],
                                                    [24.95, 60.17], [24.94, 60.175],
                                                    [24.94, 60.17]])),
                   "--footprint", "40", "30", "--altitude", "60"],
        "self-intersection near lat 60.17250, lon 24.94500",
    ),
    "empty geometry": (
        lambda t: [_write(t, "a.geojson", '{"type": "Polygon", "coordinates": []}'),
                   "--footprint", "40", "30", "--altitude", "60"],
        "empty",
    ),
    "not a polygon": (
        lambda t: [_write(t, "a.geojson", '{"type": "Point", "coordinates": [24.9, 60.1]}'),
                   "--footprint", "40", "30", "--altitude", "60"],
        "found a Point; expected a Polygon",
    ),
    "AOI over 100 km2": (
        lambda t: [_write(t, "a.geojson", _polygon([[24.8, 60.1], [24.98, 60.1], [24.98, 60.19],
                                                    [24.8, 60.19], [24.8, 60.1]])),
                   "--footprint", "40", "30", "--altitude", "60"],
        "(limit 100 km²)",
    ),
    "AOI wider than 20 km": (
        lambda t: [_write(t, "a.geojson", _polygon([[24.5, 60.1], [24.95, 60.1], [24.95, 60.11],
                                                    [24.5, 60.11], [24.5, 60.1]])),
                   "--footprint", "40", "30", "--altitude", "60"],
        "wide east-west (limit 20 km)",
    ),
    "footprint wider than the AOI": (
        lambda t: [_write(t, "a.geojson", _polygon([[24.94, 60.17], [24.9402, 60.17],
                                                    [24.9402, 60.1701], [24.94, 60.17]])),
                   "--footprint", "400", "300", "--altitude", "60"],
        "the camera footprint (400 x 300 m) is larger than the AOI",
    ),
    "altitude above H_max": (
        lambda t: _square(t, "--altitude", "200"),
        "altitude 200 m is above H_max 150 m; fly lower or raise --hmax",
    ),
    "altitude below H_min": (
        lambda t: _square(t, "--altitude", "10"),
        "altitude 10 m is below H_min 25 m",
    ),
    "negative altitude": (
        lambda t: _square(t, "--altitude", "-60"),
        "argument --altitude: must be a positive number, got -60",
    ),
    "NaN speed": (
        lambda t: _square(t, "--altitude", "60", "--speed", "nan"),
        "argument --speed: 'nan' is not a finite number",
    ),
    "negative footprint": (
        lambda t: _square(t, "--altitude", "60", footprint=("-40", "30")),
        "argument --footprint: must be a positive number, got -40",
    ),
    "overlap of 100 %": (
        lambda t: _square(t, "--altitude", "60", "--side-overlap", "100"),
        "side overlap must be a percentage in [0, 100)",
    ),
    "missing file": (
        lambda t: [str(t / "nope.geojson"), "--footprint", "40", "30", "--altitude", "60"],
        "no such file; check the path",
    ),
    "file is not JSON": (
        lambda t: [_write(t, "a.geojson", "{not json"), "--footprint", "40", "30",
                   "--altitude", "60"],
        "not valid JSON",
    ),
    "obstacle without height": (
        lambda t: [_write(t, "a.geojson", _polygon(SQUARE)), "--obstacles",
                   _write(t, "b.geojson", json.dumps({"type": "FeatureCollection", "features": [
                       {"type": "Feature", "properties": {"name": "hall"},
                        "geometry": json.loads(_polygon(SQUARE))}]})),
                   "--footprint", "40", "30", "--altitude", "60"],
        "has no 'height' property",
    ),
    "home swapped": (
        lambda t: _square(t, "--altitude", "60", "--home", "124.94,60.17"),
        "latitude 124.94 is outside [-90, 90]",
    ),
    "home far away": (
        lambda t: _square(t, "--altitude", "60", "--home", "24.94,60.17"),
        "home is more than 20 km from the AOI",
    ),
    "no camera": (
        lambda t: [_write(t, "a.geojson", _polygon(SQUARE)), "--altitude", "60"],
        "give exactly one camera",
    ),
    "unknown camera": (
        lambda t: [_write(t, "a.geojson", _polygon(SQUARE)), "--camera", "leica", "--altitude",
                   "60"],
        "unknown camera 'leica'",
    ),
}  # fmt: skip


def exit_code(args: list[str]) -> int:
    """The status the shell would see (argparse exits instead of returning)."""
    try:
        return run(args)
    except SystemExit as exc:
        return int(exc.code)


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_bad_input_is_one_clear_line_exit_2_and_no_file(tmp_path, capsys, case, suffix):
    make_args, fragment = BAD_INPUTS[case]
    out = tmp_path / f"out{suffix}"
    code = exit_code([*make_args(tmp_path), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("mavplan: error: ") and err.count("\n") == 1, err
    assert fragment in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith("out")] == []


def test_unknown_output_type_is_refused_before_planning(tmp_path, capsys):
    assert exit_code([*CONCAVE, "-o", str(tmp_path / "x.kmz")]) == 2
    err = capsys.readouterr().err
    assert "unknown output type '.kmz'; use one of .plan, .waypoints, .geojson" in err


def test_target_gsd_sets_the_altitude(tmp_path: Path) -> None:
    out = tmp_path / "g.plan"
    field = str(MISSIONS / "field/aoi.geojson")
    assert run([field, "--camera", "dji-phantom4pro", "--gsd", "2.0", "-o", str(out)]) == 0
    meta = read_mission(out).metadata
    assert meta["gsd_cm"] == pytest.approx(2.0)
    # altitude = 5472 px · 2 cm · 8.8 mm / (13.2 mm · 100) = 72.96 m
    assert meta["altitude_m"] == pytest.approx(72.96, abs=1e-3)


def test_a_plan_we_wrote_is_an_aoi_that_replans_to_the_same_mission(tmp_path: Path) -> None:
    first, second = tmp_path / "first.plan", tmp_path / "second.plan"
    assert run([*CONCAVE, "-o", str(first)]) == 0
    assert run([str(first), *CONCAVE[1:], "-o", str(second)]) == 0
    assert json.loads(first.read_text())["mission"] == json.loads(second.read_text())["mission"]


@pytest.mark.parametrize(
    "extra", [[], ["--planner", "paper", "--altitude", "40"]], ids=["mavplan", "paper-40m"]
)
def test_the_planned_path_never_crosses_its_own_fence_exclusions(tmp_path: Path, extra) -> None:
    """Fence polygons have no height on PX4 or ArduPilot: a building the path climbs over (Eq.
    7's "top" option; Helsinki's return leg climbs over Hotelli Torni) must not be an exclusion
    zone, or the vehicle would breach its own fence on the planned flight."""
    from shapely.geometry import LineString, Polygon

    out = tmp_path / "x.plan"
    assert run([*HELSINKI, *extra, "-o", str(out)]) == 0
    mission = read_mission(out)
    track = LineString([(it.lon, it.lat) for it in mission.items if it.is_positional])
    exclusions = [p for p in mission.fence_polygons if not p.inclusion]
    if extra:  # at 40 m, tall buildings the path goes round are still fenced off
        assert exclusions
    for p in exclusions:
        assert not track.intersects(Polygon([(lon, lat) for lat, lon in p.vertices]))
    alts = [it.alt for it in mission.items if it.is_positional]
    assert max(alts) > min(a for a in alts if a > 0) + 1  # some leg does climb over a building


def test_info_is_a_table_grouped_mission_survey_vehicle_timings(tmp_path: Path, capsys) -> None:
    plan, wps = tmp_path / "u.plan", tmp_path / "u.waypoints"
    assert run([*CONCAVE, "-o", str(plan)]) == 0
    assert run([*CONCAVE, "--firmware", "ardupilot", "-o", str(wps)]) == 0
    capsys.readouterr()
    assert main(["info", str(plan), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert main(["info", str(plan)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line for line in lines if not line.startswith(" ")] == [
        "mission", "survey", "vehicle", "timings"]  # fmt: skip
    rows = dict(line.strip().split("  ", 1) for line in lines if line.startswith("  "))
    rows = {k: v.strip() for k, v in rows.items()}
    value_columns = {len(line) - len(line[2:].split("  ", 1)[1].lstrip())
                     for line in lines if line.startswith("  ")}  # fmt: skip
    assert len(value_columns) == 1  # one aligned value column across all groups
    assert rows["sweeps (camera on)"] == str(data["sweeps"])
    assert rows["photos"] == str(data["photos"])
    assert rows["path length"] == f"{data['path_length_m'] / 1000:.3f} km"
    survey = data["survey"]
    assert rows["free-space coverage"] == f"{survey['free_space_coverage']:.4f}"
    assert rows["ground coverage"] == f"{survey['ground_coverage']:.4f}"
    assert rows["attainable"] == f"{survey['attainable']:.4f}"
    assert rows["ground to image"] == f"{survey['ground_m2']:,.0f} m²"
    dark = survey["dark_ground_m2"]
    assert rows["dark ground"].startswith(f"{sum(dark.values()):,.0f} m²: beside walls ")
    assert "dark_ground" not in survey  # the polygons are for previews, not the summary
    assert rows["type"] == "multirotor" and rows["speed"] == "5.0 m/s"
    # --footprint 40 30 has no front overlap: a photo every 30 m, at 5 m/s every 6 s.
    assert rows["trigger distance"] == "30 m" and rows["photo interval"] == "6.0 s"
    assert main(["info", str(wps)]) == 0  # a .waypoints has no mavplan block: no survey group
    groups = [line for line in capsys.readouterr().out.splitlines() if not line.startswith(" ")]
    assert groups == ["mission", "vehicle", "timings"]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plan_shows_progress_on_a_terminal_only(tmp_path, monkeypatch, capsys) -> None:
    from mavplan.progress import TextProgress, terminal_progress

    args = ["plan", *CONCAVE, "-o", str(tmp_path / "u.plan")]
    assert main(args) == 0
    assert capsys.readouterr().err == ""  # stderr is not a terminal here
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert main([*args, "--quiet"]) == 0
    assert sys.stderr.getvalue() == ""  # --quiet: not even on a terminal
    assert isinstance(terminal_progress(False, _Terminal()), TextProgress)
    assert terminal_progress(True, _Terminal()) is None
    assert terminal_progress(False, io.StringIO()) is None


def test_plan_survey_draws_the_stages_longer_than_the_threshold() -> None:
    from mavplan.camera import footprint_imaging
    from mavplan.inputs import read_area
    from mavplan.model import Vehicle
    from mavplan.pipeline import plan_survey
    from mavplan.progress import TextProgress

    area = read_area(MISSIONS / "concave/aoi.geojson")
    imaging = footprint_imaging(40, 30, 60, 0, 0)
    for after_s, drawn in ((0.0, True), (60.0, False)):  # every stage "long", then none
        terminal = _Terminal()
        plan_survey(area, [], imaging, Vehicle(), progress=TextProgress(terminal),
                    progress_after_s=after_s)  # fmt: skip
        err = terminal.getvalue()
        assert ("planning (mavplan) [" in err and err.endswith("4/4 100%\n")) is drawn, err
        assert drawn or err == ""


def test_only_stages_longer_than_the_threshold_are_drawn() -> None:
    from mavplan.pipeline import StageProgress

    calls = []
    stages = StageProgress(lambda *a: calls.append(a), total=2, after_s=0.3)
    with stages("quick"):
        pass
    with stages("slow"):
        time.sleep(0.6)
    assert calls == [("slow", 1, 2), ("slow", 2, 2)]


@pytest.mark.parametrize("args, fragment", [
    (["--footprint", "40", "30"], "one of the arguments --altitude --gsd is required"),
    (["--footprint", "40", "30", "--altitude", "60", "--gsd", "2"],
     "argument --gsd: not allowed with argument --altitude"),
])  # fmt: skip
def test_altitude_or_gsd_exactly_one_is_a_usage_error(tmp_path, capsys, args, fragment) -> None:
    out = tmp_path / "x.plan"
    assert exit_code([CONCAVE[0], *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mavplan: error: ") and err.count("\n") == 1 and fragment in err
    assert not out.exists()


@pytest.mark.parametrize("vehicle", ["multirotor", "fixedwing"])
def test_plan_prints_the_figures_info_reads_from_the_file(tmp_path: Path, capsys, vehicle) -> None:
    """What `plan` reports is what the file holds: photos include a fixed-wing's camera-on
    overshoots, the length includes the takeoff climb (as `mavplan info` counts them)."""
    import re

    out = tmp_path / "u.plan"
    assert main(["plan", *CONCAVE, "--vehicle", vehicle, "-o", str(out)]) == 0
    said = capsys.readouterr().out
    items, sweeps, km, photos, minutes = re.search(
        r"(\d+) items, (\d+) sweeps, ([\d.]+) km, (\d+) photos, ~([\d.]+) min", said
    ).groups()
    assert main(["info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (int(items), int(sweeps), int(photos)) == (info["items"], info["sweeps"], info["photos"])
    assert float(km) == pytest.approx(info["path_length_m"] / 1000, abs=0.005)
    assert float(minutes) == pytest.approx(info["flight_time_s"] / 60, abs=0.05)
