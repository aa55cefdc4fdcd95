"""The ``mavplan`` command line: plan a survey into a file, or summarise a mission file.

Every failure a user can fix ends as one line ``mavplan: error: <problem>; <fix>`` with exit
status 2, and no output file is left behind (writers are atomic and run last).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from . import __version__
from .camera import (
    CAMERA_PRESETS,
    altitude_for_gsd,
    camera_imaging,
    camera_preset,
    custom_camera,
    footprint_imaging,
)
from .errors import InputError, MavplanError
from .model import Vehicle

OUTPUT_SUFFIXES = (".plan", ".waypoints", ".geojson", ".kml")
DEFAULT_SPEED = {"multirotor": 5.0, "fixedwing": 15.0}
DEFAULT_TURN_RADIUS = {"multirotor": 0.0, "fixedwing": 50.0}

PLAN_EXAMPLE = """example:
  mavplan plan missions/helsinki_centre/aoi.geojson \\
      --obstacles missions/helsinki_centre/buildings.geojson \\
      --camera sony-a6000-16mm --altitude 60 --home 60.1655,24.9385 -o helsinki.plan \\
      --preview helsinki.png
"""

PREVIEW_EXAMPLE = """examples:
  mavplan preview helsinki.plan --obstacles missions/helsinki_centre/buildings.geojson \\
      -o helsinki.png
  mavplan preview helsinki.plan -o helsinki.html   # map: SVG offline, OSM tiles online
"""


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as the one line every mavplan error is."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"mavplan: error: {message} (see '{self.prog} --help')\n")


def _number(kind: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"'{text}' is not a finite number")
        if kind == "positive" and value <= 0:
            raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
        if kind == "nonnegative" and value < 0:
            raise argparse.ArgumentTypeError(f"must not be negative, got {text}")
        return value

    return parse


def _lat_lon(text: str) -> tuple[float, float]:
    parts = text.replace(" ", "").split(",")
    try:
        lat, lon = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not LAT,LON (e.g. 60.1655,24.9385)"
        ) from None
    if not (math.isfinite(lat) and math.isfinite(lon)):
        raise argparse.ArgumentTypeError(f"'{text}' is not LAT,LON with finite numbers")
    if abs(lat) > 90:
        hint = " (looks like LON,LAT: give LAT first)" if abs(lon) <= 90 else ""
        raise argparse.ArgumentTypeError(f"latitude {lat} is outside [-90, 90]{hint}")
    if abs(lon) > 180:
        raise argparse.ArgumentTypeError(f"longitude {lon} is outside [-180, 180]")
    return lat, lon


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="mavplan",
        description="Camera survey missions for drones over cities.",
        epilog="example:\n  mavplan plan aoi.geojson --footprint 40 30 --altitude 60 -o out.plan\n"
        "  mavplan info out.plan\n  mavplan preview out.plan -o out.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mavplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser(
        "plan",
        help="plan a survey of an area and write .plan / .waypoints / .geojson",
        description="Plan a complete-coverage camera survey of AOI (GeoJSON, KML or .plan).",
        epilog=PLAN_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("aoi", metavar="AOI", help="area: .geojson/.json, .kml or QGC .plan")
    p.add_argument("--obstacles", metavar="FILE", help="buildings: GeoJSON polygons with height")
    p.add_argument("--nfz", metavar="FILE", help="no-fly zones: GeoJSON polygons")
    p.add_argument(
        "--height-key",
        default="height",
        metavar="KEY",
        help="obstacle height property, metres above ground (default: height)",
    )
    p.add_argument(
        "--default-height",
        type=_number("nonnegative"),
        metavar="M",
        help="height for obstacles that have none",
    )
    cam = p.add_argument_group("camera (one of)")
    cam.add_argument(
        "--camera", metavar="NAME", help=f"preset: {', '.join(sorted(CAMERA_PRESETS))}"
    )
    cam.add_argument("--sensor", nargs=2, type=_number("positive"), metavar=("W_MM", "H_MM"))
    cam.add_argument("--image", nargs=2, type=_number("positive"), metavar=("W_PX", "H_PX"))
    cam.add_argument("--focal", type=_number("positive"), metavar="MM")
    cam.add_argument(
        "--footprint",
        nargs=2,
        type=_number("positive"),
        metavar=("ACROSS", "ALONG"),
        help="ground footprint in metres (as in the paper: 20 30)",
    )
    height = p.add_mutually_exclusive_group(required=True)
    height.add_argument(
        "--altitude", type=_number("positive"), metavar="M", help="survey altitude above home"
    )
    height.add_argument(
        "--gsd", type=_number("positive"), metavar="CM", help="target GSD in cm/px (sets altitude)"
    )
    p.add_argument(
        "--side-overlap",
        type=_number("nonnegative"),
        metavar="PCT",
        help="default 70 with a camera, 0 with --footprint",
    )
    p.add_argument(
        "--front-overlap",
        type=_number("nonnegative"),
        metavar="PCT",
        help="default 70 with a camera, 0 with --footprint",
    )
    p.add_argument("--portrait", action="store_true", help="camera long side along the track")
    p.add_argument("--vehicle", choices=("multirotor", "fixedwing"), default="multirotor")
    p.add_argument(
        "--speed",
        type=_number("positive"),
        metavar="MPS",
        help="survey speed (default 5 multirotor, 15 fixed-wing)",
    )
    p.add_argument(
        "--turn-radius",
        type=_number("nonnegative"),
        metavar="M",
        help="fixed-wing turn radius (default 50)",
    )
    p.add_argument(
        "--takeoff-alt",
        type=_number("positive"),
        metavar="M",
        help="takeoff altitude (default: survey altitude)",
    )
    p.add_argument("--firmware", choices=("px4", "ardupilot"), default="px4")
    p.add_argument(
        "--home",
        type=_lat_lon,
        metavar="LAT,LON",
        help="takeoff and landing point (default: the AOI's first vertex)",
    )
    p.add_argument(
        "--home-alt",
        type=_number("any"),
        default=0.0,
        metavar="M",
        help="home altitude AMSL for the planned home position (default 0)",
    )
    p.add_argument(
        "--dsafe",
        type=_number("nonnegative"),
        default=10.0,
        metavar="M",
        help="clearance from obstacles, D_safe (default 10)",
    )
    p.add_argument(
        "--hmin",
        type=_number("nonnegative"),
        default=25.0,
        metavar="M",
        help="lowest allowed altitude, H_min (default 25)",
    )
    p.add_argument(
        "--hmax",
        type=_number("positive"),
        default=150.0,
        metavar="M",
        help="highest allowed altitude, H_max (default 150)",
    )
    p.add_argument(
        "--planner",
        default="mavplan",
        choices=("mavplan", "paper", "bcd", "grid"),
        help="mavplan (default: the paper's pipeline, improved), paper (as published), "
        "bcd (boustrophedon cell decomposition baseline), grid (QGC-style)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default 0)")
    p.add_argument("--end", choices=("rtl", "land"), default="rtl", help="end action")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="output: OUT.plan, OUT.waypoints, OUT.geojson or OUT.kml (Google Earth)",
    )
    p.add_argument("--preview", metavar="PNG_OR_HTML",
                   help="also draw the plan: PREVIEW.png or MAP.html")  # fmt: skip
    p.add_argument("--upload", metavar="URL",
                   help="also upload the mission to the vehicle at URL, verified")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="print nothing on success")

    i = sub.add_parser(
        "info",
        help="summarise a mission file",
        description="Items, sweeps, path length, photos and flight time of a .plan/.waypoints.",
        epilog="example:\n  mavplan info helsinki.plan --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    i.add_argument("file", metavar="FILE")
    i.add_argument("--json", action="store_true", help="machine-readable output")

    u = sub.add_parser(
        "upload",
        help="upload a mission file to a vehicle, verified",
        description="Upload FILE's mission, geofence and rally points and verify them by "
        "downloading them back; on failure the vehicle's previous lists are restored.",
        epilog="examples:\n"
        "  mavplan upload helsinki.plan --connect udpin://0.0.0.0:14540   # PX4 SITL\n"
        "  mavplan upload helsinki.plan --connect tcpout://127.0.0.1:5760  # ArduPilot SITL",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    u.add_argument("file", metavar="FILE", help=".plan or .waypoints")
    u.add_argument("--connect", required=True, metavar="URL", help="MAVSDK connection URL")
    u.add_argument(
        "--firmware",
        choices=("auto", "px4", "ardupilot"),
        default="auto",
        help="dialect (default: from the vehicle's heartbeat)",
    )
    u.add_argument(
        "--timeout",
        type=_number("positive"),
        default=10.0,
        metavar="S",
        help="seconds to wait for the vehicle (default 10)",
    )
    u.add_argument("--no-fence", action="store_true", help="leave the vehicle's geofence alone")
    u.add_argument("--no-rally", action="store_true", help="leave the rally points alone")
    u.add_argument("--quiet", action="store_true",
                   help="print nothing on success (no progress bar either)")  # fmt: skip

    d = sub.add_parser(
        "download",
        help="download a vehicle's mission, fence and rally points as a .plan",
        description="Write the vehicle's mission, geofence and rally points to OUT.plan.",
        epilog="example:\n  mavplan download --connect tcpout://127.0.0.1:5760 -o onboard.plan",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    d.add_argument("--connect", required=True, metavar="URL", help="MAVSDK connection URL")
    d.add_argument("--timeout", type=_number("positive"), default=10.0, metavar="S",
                   help="seconds to wait for the vehicle (default 10)")  # fmt: skip
    d.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.plan or .waypoints")
    d.add_argument("--quiet", action="store_true",
                   help="print nothing on success (no progress bar either)")  # fmt: skip

    v = sub.add_parser(
        "preview",
        help="draw a mission file as a PNG picture or an HTML map",
        description="Draw FILE's path (sweeps, connections, climbs, photos) over the AOI, "
        "keep-out zones and, with --obstacles, the buildings.",
        epilog=PREVIEW_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    v.add_argument("file", metavar="FILE", help=".plan or .waypoints")
    v.add_argument("--obstacles", metavar="FILE", help="buildings: GeoJSON polygons with height")
    v.add_argument("--height-key", default="height", metavar="KEY",
                   help="obstacle height property (default: height)")  # fmt: skip
    v.add_argument("--default-height", type=_number("nonnegative"), metavar="M",
                   help="height for obstacles that have none")  # fmt: skip
    v.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="OUT.png (picture) or OUT.html (map)")  # fmt: skip

    sub.add_parser("cameras", help="list camera presets")
    return parser


def _imaging(args: argparse.Namespace):
    given = [
        n
        for n, v in (
            ("--camera", args.camera),
            ("--sensor", args.sensor),
            ("--footprint", args.footprint),
        )
        if v is not None
    ]
    if len(given) != 1:
        raise InputError(
            "give exactly one camera: --camera NAME, --sensor W H --image W H --focal MM, "
            f"or --footprint ACROSS ALONG (got {', '.join(given) or 'none'})"
        )
    if args.footprint is not None:
        if args.gsd is not None:
            raise InputError(
                "--gsd needs a camera (--camera or --sensor); with --footprint give --altitude"
            )
        return footprint_imaging(
            args.footprint[0],
            args.footprint[1],
            args.altitude,
            side_overlap=args.side_overlap if args.side_overlap is not None else 0.0,
            front_overlap=args.front_overlap if args.front_overlap is not None else 0.0,
        )
    if args.camera is not None:
        camera = camera_preset(args.camera)
    else:
        if args.image is None or args.focal is None:
            raise InputError("--sensor needs --image W_PX H_PX and --focal MM as well")
        camera = custom_camera(*args.sensor, *args.image, args.focal)
    altitude = args.altitude if args.gsd is None else altitude_for_gsd(camera, args.gsd)
    return camera_imaging(
        camera,
        altitude,
        side_overlap=args.side_overlap if args.side_overlap is not None else 70.0,
        front_overlap=args.front_overlap if args.front_overlap is not None else 70.0,
        landscape=not args.portrait,
    )


def _output_kind(path: str) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in OUTPUT_SUFFIXES:
        raise InputError(
            f"cannot write '{path}': unknown output type '{suffix or '(none)'}'; "
            f"use one of {', '.join(OUTPUT_SUFFIXES)}"
        )
    parent = Path(path).resolve().parent
    if not parent.is_dir():
        raise InputError(f"cannot write '{path}': directory {parent} does not exist")
    return suffix


def cmd_plan(args: argparse.Namespace) -> int:
    from .formats import write_mission
    from .formats.geojson_out import write_geojson
    from .inputs import read_area, read_no_fly_zones, read_obstacles
    from .pipeline import plan_survey

    kind = _output_kind(args.output)
    if args.preview:
        from .preview import preview_kind

        preview_kind(args.preview)  # a bad name fails before planning, not after
    imaging = _imaging(args)
    speed = args.speed or DEFAULT_SPEED[args.vehicle]
    turn = args.turn_radius if args.turn_radius is not None else DEFAULT_TURN_RADIUS[args.vehicle]
    vehicle = Vehicle(
        args.vehicle, speed, turn, args.takeoff_alt, args.hmin, args.hmax, args.dsafe, args.firmware
    )
    area = read_area(args.aoi)
    obstacles = []
    if args.obstacles:
        obstacles += read_obstacles(args.obstacles, args.height_key, args.default_height)
    if args.nfz:
        obstacles += read_no_fly_zones(args.nfz)
    survey = plan_survey(
        area,
        obstacles,
        imaging,
        vehicle,
        home=args.home,
        home_alt_amsl=args.home_alt,
        planner=args.planner,
        seed=args.seed,
        end_action=args.end,
    )
    if kind == ".geojson":
        write_geojson(args.output, survey.plan, survey.frame)
    else:
        write_mission(args.output, survey.mission)
    if args.preview:
        from .preview import write_preview
        from .preview.layers import mission_layers

        layers = mission_layers(survey.mission, obstacles=obstacles, title=Path(args.output).name)
        write_preview(args.preview, layers)
    if args.upload:
        from .vehicle.upload import upload_verified

        upload_verified(args.upload, survey.mission, firmware=args.firmware)
        if not args.quiet:
            print(f"{args.upload}: uploaded and verified")
    if not args.quiet:
        m = survey.metrics
        print(
            f"{args.output}: {len(survey.mission.items)} items, {m.sweeps} sweeps, "
            f"{m.path_length_m / 1000:.2f} km, {m.photos} photos, "
            f"~{m.flight_time_s / 60:.1f} min, coverage {m.coverage_ratio:.3f}, "
            f"planned in {sum(survey.plan.timings.values()):.2f} s"
        )
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from .formats import read_mission
    from .mission.summary import summarize

    mission = read_mission(args.file)
    data = summarize(mission).as_dict()
    if args.json:
        data["survey"] = mission.metadata
        print(json.dumps(data, indent=2, sort_keys=True))
        return 0
    rows = [
        ("file", args.file),
        ("firmware", data["firmware"]),
        ("mission items", data["items"]),
        ("waypoints", data["waypoints"]),
        ("sweeps (camera on)", data["sweeps"]),
        ("photos", data["photos"]),
        ("path length", f"{data['path_length_m'] / 1000:.3f} km"),
        ("speed", f"{data['speed_mps']:.1f} m/s"),
        ("max altitude", f"{data['max_altitude_m']:.1f} m above home"),
        ("est. flight time", f"{data['flight_time_s'] / 60:.1f} min"),
        ("fence polygons", data["fence_polygons"]),
        ("rally points", data["rally_points"]),
    ]
    meta = mission.metadata
    for key, label, unit in (
        ("planner", "planner", ""),
        ("camera", "camera", ""),
        ("area_m2", "area", " m²"),
        ("altitude_m", "survey altitude", " m"),
        ("gsd_cm", "GSD", " cm/px"),
        ("footprint_m", "footprint (across x along)", " m"),
        ("spacing_m", "sweep spacing", " m"),
        ("trigger_distance_m", "trigger distance", " m"),
        ("coverage_ratio", "coverage ratio", ""),
        ("turns", "turns", ""),
        ("path_overlap_m", "path overlapping", " m"),
    ):
        if key in meta:
            value = meta[key]
            if isinstance(value, list):
                value = " x ".join(f"{v:g}" for v in value)
            rows.append((label, f"{value}{unit}"))
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    return 0


def cmd_upload(args: argparse.Namespace) -> int:
    from .formats import read_mission
    from .progress import terminal_progress
    from .vehicle.upload import upload_verified

    mission = read_mission(args.file)
    bar = terminal_progress(args.quiet)  # None off a terminal or with --quiet
    try:
        report = upload_verified(
            args.connect,
            mission,
            firmware=args.firmware,
            timeout_s=args.timeout,
            with_fence=not args.no_fence,
            with_rally=not args.no_rally,
            log=bar.note if bar else lambda _msg: None,
            progress=bar,
        )
    finally:
        if bar:
            bar.close()
    counts = ", ".join(f"{n} {k}" for k, n in zip(("mission items", "fence items", "rally points"),
                                                  report.counts.values()))  # fmt: skip
    if not args.quiet:
        print(f"{args.connect}: uploaded and verified ({report.firmware}): {counts}")
    return 0


def cmd_download(args: argparse.Namespace) -> int:
    from .formats import write_mission
    from .vehicle.upload import download_lists

    suffix = Path(args.output).suffix.lower()
    if suffix not in (".plan", ".waypoints"):
        raise InputError(f"cannot write '{args.output}': use OUT.plan or OUT.waypoints")
    from .progress import terminal_progress

    bar = terminal_progress(args.quiet)  # None off a terminal or with --quiet
    try:
        mission = download_lists(args.connect, args.timeout, progress=bar)
    finally:
        if bar:
            bar.close()
    write_mission(args.output, mission)
    if not args.quiet:
        print(f"{args.output}: {len(mission.items)} items, {len(mission.fence_polygons)} fence "
              f"polygons, {len(mission.rally_points)} rally points")  # fmt: skip
    return 0


def cmd_preview(args: argparse.Namespace) -> int:
    from .preview import preview_kind, write_preview
    from .preview.layers import read_layers

    preview_kind(args.output)
    layers = read_layers(args.file, obstacles_path=args.obstacles, height_key=args.height_key,
                         default_height=args.default_height)  # fmt: skip
    write_preview(args.output, layers)
    f = layers.figures
    print(f"{args.output}: {f.line()}")
    return 0


def cmd_cameras(_args: argparse.Namespace) -> int:
    for name in sorted(CAMERA_PRESETS):
        c = CAMERA_PRESETS[name]
        print(
            f"{name:<18} {c.sensor_width_mm}x{c.sensor_height_mm} mm, "
            f"{c.image_width_px}x{c.image_height_px} px, f={c.focal_length_mm} mm  [{c.source}]"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    handlers = {
        "plan": cmd_plan,
        "info": cmd_info,
        "upload": cmd_upload,
        "download": cmd_download,
        "preview": cmd_preview,
        "cameras": cmd_cameras,
    }
    try:
        return handlers[args.command](args)
    except MavplanError as exc:
        print(f"mavplan: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(
            f"mavplan: error: {where}{exc.strerror or exc}; check the path and permissions",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    sys.exit(main())
