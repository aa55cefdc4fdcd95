"""Surveys cut into sorties (`plan --endurance/--max-items`): each fits its battery and the
autopilot, together they image what the single mission images, none breaks the clearance rule.

Every figure is read back from the files `mavplan plan` writes, as a user (or QGC) reads them:
flight time and items by `mavplan info`'s summary, photos and path from the items
(:func:`mavplan.mission.flown.flight_pieces`), ground coverage by the project's metric and
clearance by the planner's own check, both in the survey's ENU frame.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import examples
import numpy as np
import pytest
from mavsdk_harness import vehicle_link
from qgc_rules import assert_qgc_plan
from shapely.geometry import box, mapping

from mavplan.camera import camera_imaging, camera_preset
from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.geodesy import LocalFrame
from mavplan.inputs import read_area, read_obstacles
from mavplan.metrics import ground_coverage
from mavplan.mission.fleet import assign_sorties
from mavplan.mission.flown import flight_pieces
from mavplan.mission.summary import summarize
from mavplan.model import Sweep, Vehicle
from mavplan.pipeline import local_problem
from mavplan.planning.clearance import obstacle_set, path_violations, problem_obstacles
from mavplan.planning.free_space import extract_free_space
from mavplan.preview.style import VEHICLE_COLORS

HELSINKI = examples.MISSIONS / "helsinki_centre"
HOME = (60.1655, 24.9385)
CAMERA = "sony-a6000-16mm"
# The Helsinki example with 77 % side overlap: one mission of ~95 minutes (the survey).
LONG = ["--side-overlap", "77", "--altitude", "60"]
# The Helsinki example flown by a fixed-wing at 33 m: one mission of ~800 items.
# A fixed wing launches from open ground south of the example's home (no clear climb-out there).
# Without a geofence: at 33 m its keep-out polygons round Helsinki's buildings are more than
# PX4's fence store holds (mavplan plan says so; tests/test_fence.py), and the cut is the subject.
MANY_ITEMS = ["--vehicle", "fixedwing", "--altitude", "33", "--home", "60.1641525,24.9385",
              "--no-fence"]


def plan_cli(tmp_path: Path, name: str, *options: str) -> tuple[int, str, str]:
    """``mavplan plan`` of the Helsinki example with ``options`` into ``tmp_path/name``."""
    argv = ["plan", str(HELSINKI / "aoi.geojson"), "--obstacles",
            str(HELSINKI / "buildings.geojson"), "--camera", CAMERA,
            "--home", f"{HOME[0]},{HOME[1]}", *options, "-o", str(tmp_path / name)]  # fmt: skip
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def helsinki_problem(altitude: float, side_overlap: float, vehicle: Vehicle):
    """The survey's frame and problem as the planner sees them (public pipeline step)."""
    imaging = camera_imaging(camera_preset(CAMERA), altitude, side_overlap=side_overlap,
                             front_overlap=70.0)  # fmt: skip
    return local_problem(read_area(HELSINKI / "aoi.geojson"),
                         read_obstacles(HELSINKI / "buildings.geojson"), imaging, vehicle, HOME)


def flown(path: Path, frame: LocalFrame) -> tuple[np.ndarray, list[Sweep], float]:
    """The path the file's items fly (ENU, z above home), its camera-on stretches as sweeps and
    their trigger distance."""
    points, sweeps, trigger = [], [], 0.0
    for piece in flight_pieces(read_mission(path)):
        lat, lon, alt = np.asarray(piece.points, float).T
        e, n, _ = frame.to_enu(lon, lat, 0.0)
        xyz = np.column_stack([e, n, alt])
        points.append(xyz)
        if piece.kind == "sweep":
            trigger = piece.trigger_distance
            sweeps += [Sweep(tuple(a), tuple(b)) for a, b in zip(xyz, xyz[1:])]
    return np.vstack(points), sweeps, trigger


def airborne(path: np.ndarray) -> list[tuple[float, float, float]]:
    """The flown path from the take-off height to the return over home: what the clearance
    rule is planned for (the climb and the descent over home are where the user put home)."""
    return [tuple(p) for p in path[1:-1]]


def sortie_files(tmp_path: Path, name: str) -> list[Path]:
    stem, suffix = name.rsplit(".", 1)
    files = sorted(tmp_path.glob(f"{stem}-*.{suffix}"), key=lambda p: int(p.stem.split("-")[-1]))
    assert [p.name for p in files] == [f"{stem}-{k}.{suffix}" for k in range(1, len(files) + 1)]
    return files


def test_endurance_25_cuts_a_95_minute_survey_into_sorties_that_fit_and_cover_it(tmp_path):
    code, _, err = plan_cli(tmp_path, "single.plan", *LONG)
    assert code == 0, err
    single = summarize(read_mission(tmp_path / "single.plan"))
    assert 85 * 60 < single.flight_time_s < 105 * 60  # the survey is ~95 min

    code, out, err = plan_cli(tmp_path, "h.plan", *LONG, "--endurance", "25")
    assert code == 0, err
    files = sortie_files(tmp_path, "h.plan")
    assert not (tmp_path / "h.plan").exists()
    usable = 25 * 60 * 0.8
    assert len(files) >= math.ceil(single.flight_time_s / usable)
    lines = out.splitlines()
    assert [line.split(":")[0] for line in lines[: len(files)]] == [str(p) for p in files]
    assert f"{len(files)} sorties" in lines[len(files)]

    frame, problem = helsinki_problem(60.0, 77.0, Vehicle())
    sweeps: list[Sweep] = []
    for k, path in enumerate(files, start=1):
        mission = read_mission(path)
        figures = summarize(mission)
        assert figures.flight_time_s <= usable, path
        assert f"sortie {k}/{len(files)}" in lines[k - 1]
        assert f"~{figures.flight_time_s / 60:.1f} min" in lines[k - 1]
        assert mission.metadata["sortie"] == [k, len(files)]
        _, part, trigger = flown(path, frame)
        sweeps += part
    _, whole, trigger = flown(tmp_path / "single.plan", frame)
    space = extract_free_space(problem)
    footprint = (problem.imaging.footprint_across, problem.imaging.footprint_along)
    one = ground_coverage(tuple(whole), trigger, footprint, space, problem.vehicle.d_safe)
    union = ground_coverage(tuple(sweeps), trigger, footprint, space, problem.vehicle.d_safe)
    assert one.ground_coverage > 0.99
    assert union.ground_coverage == pytest.approx(one.ground_coverage, abs=0.002)
    # The photos pick up where the last sortie stopped: not one flown twice but at the cuts.
    photos = sum(summarize(read_mission(p)).photos for p in files)
    assert single.photos <= photos <= single.photos + 2 * len(files)


def test_max_items_150_cuts_a_long_fixed_wing_mission_into_valid_clear_files(tmp_path):
    code, _, err = plan_cli(tmp_path, "single.plan", *MANY_ITEMS)
    assert code == 0, err
    single = read_mission(tmp_path / "single.plan")
    assert 600 <= len(single.items) <= 850

    code, _, err = plan_cli(tmp_path, "fw.plan", *MANY_ITEMS, "--max-items", "150")
    assert code == 0, err
    files = sortie_files(tmp_path, "fw.plan")
    assert len(files) >= math.ceil(len(single.items) / 150)
    frame, problem = helsinki_problem(33.0, 70.0, Vehicle("fixedwing", 15.0, 50.0))
    obstacles = obstacle_set(problem_obstacles(problem), problem.vehicle.d_safe)
    path, _, _ = flown(tmp_path / "single.plan", frame)
    assert path_violations(obstacles, airborne(path)) == []  # the check can pass ...
    for file in files:
        mission = read_mission(file)
        assert len(mission.items) <= 150
        assert_qgc_plan(file.read_text(), mission)
        path, _, _ = flown(file, frame)
        assert path[0][2] == 0 and path[-1][2] == 0  # take-off at home, back down at home
        assert path_violations(obstacles, airborne(path)) == [], file
    with vehicle_link() as link:  # ... and MAVSDK's QGC importer reads every file whole
        for file in files:
            imported = link.import_plan(file.read_text())
            assert len(imported.mission_items) == len(read_mission(file).items)
    sweeps = sum(summarize(read_mission(p)).sweeps for p in files)
    assert sweeps >= summarize(single).sweeps


def test_a_survey_that_fits_is_written_as_one_file_as_without_limits(tmp_path):
    code, _, err = plan_cli(tmp_path, "plain.plan", "--altitude", "60")
    assert code == 0, err
    code, _, err = plan_cli(tmp_path, "fits.plan", "--altitude", "60", "--endurance", "120",
                            "--max-items", "500")
    assert code == 0, err
    assert not list(tmp_path.glob("fits-*"))
    assert (tmp_path / "fits.plan").read_text() == (tmp_path / "plain.plan").read_text()


# A 0.55 x 0.55 km square (~27 min at 5 m/s with a 40 x 30 m footprint), home at its corner.
SQUARE = box(24.94, 60.17, 24.95, 60.175)
BAD_LIMITS = {
    "endurance shorter than the flight there and back": (
        ["--home", "60.16,24.94", "--endurance", "3"], "raise --endurance to at least"),
    "too few items for take-off, one sweep and return": (["--max-items", "4"],
                                                          "raise --max-items to"),
    "zero endurance": (["--endurance", "0"], "--endurance: must be a positive number"),
    "negative endurance": (["--endurance", "-20"], "--endurance: must be a positive number"),
    "zero items": (["--max-items", "0"], "--max-items: must be a positive whole number"),
    "fractional items": (["--max-items", "99.5"], "--max-items: '99.5' is not a whole number"),
    "reserve of 100 %": (["--endurance", "20", "--reserve", "100"],
                         "--reserve: must be in [0, 100)"),
    "negative reserve": (["--endurance", "20", "--reserve", "-5"],
                         "--reserve: must be in [0, 100)"),
    "upload of a survey of several sorties": (
        ["--endurance", "10", "--upload", "udpin://0.0.0.0:14540"], "--upload takes one mission"),
}


@pytest.mark.parametrize("case", sorted(BAD_LIMITS))
def test_limits_no_sortie_can_keep_are_one_clear_error_and_no_file(case, tmp_path, capsys):
    aoi = tmp_path / "aoi.geojson"
    aoi.write_text(json.dumps(mapping(SQUARE)))
    options, message = BAD_LIMITS[case]
    try:  # an option argparse rejects exits from the parser, the rest return from main
        code = main(["plan", str(aoi), "--footprint", "40", "30", "--altitude", "60", *options,
                     "-o", str(tmp_path / "out.plan")])  # fmt: skip
    except SystemExit as exit_:
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("mavplan: error: ") and err.count("\n") == 1, err
    assert message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["aoi.geojson"]


def test_the_square_needs_several_sorties_and_each_file_reads_back(tmp_path, capsys):
    """The square of the bad-input cases with a limit it can keep: k files, info reads each."""
    aoi = tmp_path / "aoi.geojson"
    aoi.write_text(json.dumps(mapping(SQUARE)))
    for out in ("sq.waypoints", "sq.kml", "sq.geojson"):
        code = main(["plan", str(aoi), "--footprint", "40", "30", "--altitude", "60",
                     "--endurance", "10", "--firmware", "ardupilot", "--max-items", "20",
                     "-o", str(tmp_path / out), "--quiet"])  # fmt: skip
        assert code == 0, capsys.readouterr().err
    files = sortie_files(tmp_path, "sq.waypoints")
    assert len(files) > 1
    assert len(sortie_files(tmp_path, "sq.kml")) == len(sortie_files(tmp_path, "sq.geojson"))
    assert len(sortie_files(tmp_path, "sq.kml")) == len(files)
    assert not any((tmp_path / n).exists() for n in ("sq.waypoints", "sq.kml", "sq.geojson"))
    for file in files:
        mission = read_mission(file)
        assert len(mission.items) + 1 <= 20  # the home row counts
        assert summarize(mission).flight_time_s <= 10 * 60 * 0.8
        assert main(["info", str(file), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["items"] == len(mission.items)


@pytest.mark.parametrize("seed", range(6))
def test_sorties_shared_among_vehicles_land_the_last_one_earliest(seed):
    """Against every assignment (brute force) of random sortie times."""
    import itertools

    rng = np.random.default_rng(seed)
    times = list(rng.uniform(5.0, 25.0, size=int(rng.integers(3, 9))))
    vehicles = int(rng.integers(2, 4))
    shares = assign_sorties(times, vehicles)
    assert sorted(k for share in shares for k in share) == list(range(len(times)))
    assert all(share == sorted(share) for share in shares)  # each in route order
    span = max(sum(times[k] for k in share) for share in shares)
    best = min(max(sum(t for t, v in zip(times, pick) if v == u) for u in range(vehicles))
               for pick in itertools.product(range(vehicles), repeat=len(times)))  # fmt: skip
    assert span == pytest.approx(best)


def test_three_vehicles_share_the_95_minute_survey(tmp_path):
    code, out, err = plan_cli(tmp_path, "h.plan", *LONG, "--endurance", "25", "--vehicles", "3")
    assert code == 0, err
    files = sorted(tmp_path.glob("h-v*-*.plan"))
    by_vehicle: dict[int, list[Path]] = {}
    for p in files:
        v, k = (int(x) for x in p.stem.removeprefix("h-v").split("-"))
        by_vehicle.setdefault(v, []).append(p)
    assert sorted(by_vehicle) == [1, 2, 3] and not (tmp_path / "h.plan").exists()
    spans, times = [], []
    for v, own in by_vehicle.items():
        own.sort(key=lambda p: int(p.stem.split("-")[-1]))
        figures = [summarize(read_mission(p)) for p in own]
        assert all(f.flight_time_s <= 25 * 60 * 0.8 for f in figures)
        assert [read_mission(p).metadata["vehicle"] for p in own] == [[v, 3]] * len(own)
        spans.append(sum(f.flight_time_s for f in figures))
        times += [f.flight_time_s for f in figures]
    assert f"the last lands after ~{max(spans) / 60:.1f} min" in out
    # No better share of these sorties exists than the one written.
    best = max(sum(times[k] for k in share) for share in assign_sorties(times, 3))
    assert max(spans) == pytest.approx(best, abs=1e-6)

    # Each vehicle's sweeps in its own colour in the preview of its files.
    for v in (1, 2):
        assert main(["preview", str(by_vehicle[v][0]), "-o", str(tmp_path / f"v{v}.html")]) == 0
        svg = (tmp_path / f"v{v}.html").read_text()
        assert f'stroke="{VEHICLE_COLORS[v - 1]}" stroke-width="2"' in svg
        assert f'stroke="{VEHICLE_COLORS[2 - v]}" stroke-width="2"' not in svg

    frame, problem = helsinki_problem(60.0, 77.0, Vehicle())
    sweeps = [s for p in files for s in flown(p, frame)[1]]
    code, _, err = plan_cli(tmp_path, "single.plan", *LONG)
    _, whole, trigger = flown(tmp_path / "single.plan", frame)
    space = extract_free_space(problem)
    footprint = (problem.imaging.footprint_across, problem.imaging.footprint_along)
    one = ground_coverage(tuple(whole), trigger, footprint, space, problem.vehicle.d_safe)
    union = ground_coverage(tuple(sweeps), trigger, footprint, space, problem.vehicle.d_safe)
    assert union.ground_coverage == pytest.approx(one.ground_coverage, abs=0.002)
