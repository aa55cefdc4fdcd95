"""The ``mavplan`` command line: plan a survey into a file, or summarise a mission file.

Every failure a user can fix ends as one line ``mavplan: error: <problem>; <fix>`` with exit
status 2, and no output file is left behind (writers are atomic and run last).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
from dataclasses import replace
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
      --camera sony-a6000-16mm --altitude 60 -o helsinki.plan --preview h.png
"""

PREVIEW_EXAMPLE = """examples:
  mavplan preview helsinki.plan \\
      --obstacles missions/helsinki_centre/buildings.geojson -o helsinki.png
  mavplan preview helsinki.plan -o helsinki.html   # SVG offline, OSM online
  mavplan preview missions/flown_block/survey.plan \\
      --track missions/flown_block/full.tlog -o flown.png   # and a flight
"""


CHECK_EXAMPLE = """examples:
  mavplan check missions/flown_block/half.tlog \\
      --plan missions/flown_block/survey.plan
  mavplan check missions/flown_block/half.tlog \\
      --plan missions/flown_block/survey.plan \\
      --obstacles missions/flown_block/buildings.geojson -o refly.plan --json
"""


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as the one line every mavplan error is."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"mavplan: error: {message} (see '{self.prog} --help')\n")


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that fits one screen: the options :func:`_terse` marks share lines, the rest get one
    line each (help column wide enough for ``--footprint ACROSS ALONG``)."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=28)

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        """Descriptions and examples as written, but a line too long for the screen wrapped."""
        lines = [
            textwrap.fill(line, width, initial_indent=indent, subsequent_indent=indent)
            if len(indent + line) > width else indent + line
            for line in text.splitlines()
        ]  # fmt: skip
        return "\n".join(lines) + ("\n" if text.endswith("\n") else "")

    def add_arguments(self, actions) -> None:
        terse = [a for a in actions if getattr(a, "terse", False)]
        super().add_arguments([a for a in actions if a not in terse])
        if terse:
            self.add_text(_packed(terse, self._width - self._current_indent))


def _terse(group, *args, **kwargs) -> argparse.Action:
    """Add a rarely used option whose help is a short phrase, shown packed with the others."""
    action = group.add_argument(*args, **kwargs)
    action.terse = True
    return action


def option_synopsis(action: argparse.Action) -> str:
    """``--speed MPS``, ``--vehicle multirotor|fixedwing``, ``--portrait``: how it is typed."""
    if action.choices:
        value = "|".join(action.choices)
    elif action.nargs == 0:
        value = ""
    elif isinstance(action.metavar, tuple):
        value = " ".join(action.metavar)
    else:
        value = action.metavar or action.dest.upper()
    return f"{action.option_strings[-1]} {value}".strip()


def _packed(actions: list[argparse.Action], width: int) -> str:
    lines: list[str] = []
    for action in actions:
        entry = f"{option_synopsis(action)} {action.help or ''}".strip()
        if lines and len(lines[-1]) + 3 + len(entry) <= width:
            lines[-1] += "   " + entry
        else:
            lines.append(entry)
    return "\n".join(lines) + "\n"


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


def _percent(text: str) -> float:
    value = _number("any")(text)
    if not 0 <= value < 100:
        raise argparse.ArgumentTypeError(f"must be in [0, 100), got {text}")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive whole number, got {text}")
    return value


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
    """The ``mavplan`` argument parser: one subcommand per task, each defined by its own function.

    Returns
    -------
    argparse.ArgumentParser
        The parser :func:`main` runs; errors exit with status 2 and one line.

    Examples
    --------
    >>> build_parser().parse_args(["info", "out.plan"]).command
    'info'
    """
    parser = _Parser(
        prog="mavplan",
        description="Camera survey missions for drones over cities.",
        epilog="example:\n"
        "  mavplan plan missions/concave/aoi.geojson --footprint 40 30 \\\n"
        "      --altitude 60 -o out.plan\n"
        "  mavplan info out.plan\n  mavplan preview out.plan -o out.png",
        formatter_class=_HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mavplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_add_plan, _add_info, _add_upload, _add_download, _add_preview, _add_check,
                _add_cameras):  # fmt: skip
        add(sub)
    return parser


def _add_plan(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a survey of an area: .plan, .waypoints, .geojson or .kml",
        usage="%(prog)s AOI CAMERA (--altitude M | --gsd CM) -o OUT [options]",
        description="Plan a complete-coverage camera survey of AOI and write it to OUT.",
        epilog=PLAN_EXAMPLE,
        formatter_class=_HelpFormatter,
        add_help=False,
    )
    _plan_area_options(p)
    _plan_camera_options(p)
    _plan_output_options(p)
    _plan_rare_options(p)


def _plan_area_options(p: argparse.ArgumentParser) -> None:
    area = p.add_argument_group("area and obstacles")
    area.add_argument("aoi", metavar="AOI", help="area: .geojson/.json, .kml or QGC .plan")
    # Packed (terse) so that the terrain options still leave --help on one screen.
    _terse(area, "--obstacles", metavar="FILE", help="buildings: GeoJSON with heights")
    _terse(area, "--nfz", metavar="FILE", help="no-fly zones: GeoJSON polygons")
    _terse(area, "--terrain", metavar="DEM", help="follow its ground (any CRS)")
    _terse(area, "--terrain-tolerance", type=_number("nonnegative"), default=5.0, metavar="M",
           help="±M above it [5]")  # fmt: skip


def _plan_camera_options(p: argparse.ArgumentParser) -> None:
    cam = p.add_argument_group("CAMERA (one of --camera, --footprint, --sensor) and altitude")
    cam.add_argument(
        "--camera", metavar="NAME", help=f"preset: {', '.join(sorted(CAMERA_PRESETS))}"
    )
    cam.add_argument(
        "--footprint",
        nargs=2,
        type=_number("positive"),
        metavar=("ACROSS", "ALONG"),
        help="ground footprint in metres (as in the paper: 20 30)",
    )
    height = cam.add_mutually_exclusive_group(required=True)
    height.add_argument(
        "--altitude", type=_number("positive"), metavar="M",
        help="survey altitude above home (--terrain: ground)",
    )
    height.add_argument(
        "--gsd", type=_number("positive"), metavar="CM", help="target GSD in cm/px (sets altitude)"
    )
    cam.add_argument("--side-overlap", type=_number("nonnegative"), metavar="PCT",
                     help="default 70 with a camera, 0 with --footprint")  # fmt: skip
    cam.add_argument("--front-overlap", type=_number("nonnegative"), metavar="PCT",
                     help="default 70 with a camera, 0 with --footprint")  # fmt: skip
    _terse(cam, "--sensor", nargs=2, type=_number("positive"), metavar=("W_MM", "H_MM"),
           help="custom camera, with --image, --focal")  # fmt: skip
    _terse(cam, "--image", nargs=2, type=_number("positive"), metavar=("W_PX", "H_PX"),
           help="(with --sensor)")  # fmt: skip
    _terse(cam, "--focal", type=_number("positive"), metavar="MM", help="(with --sensor)")
    _terse(cam, "--portrait", action="store_true", help="camera long side along the track")


def _plan_output_options(p: argparse.ArgumentParser) -> None:
    out = p.add_argument_group("output")
    out.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="OUT.plan, .waypoints, .geojson or .kml (Google Earth)",
    )
    out.add_argument("--preview", metavar="PNG_OR_HTML",
                     help="also draw the plan: PREVIEW.png or MAP.html")  # fmt: skip
    out.add_argument("--upload", metavar="URL",
                     help="also upload the mission to URL, verified")  # fmt: skip
    out.add_argument("--quiet", action="store_true",
                     help="print nothing on success (no progress either)")  # fmt: skip
    _terse(out, "-h", "--help", action="help", help="")
    # A survey too long for one battery or autopilot: sorties written as OUT-1 … OUT-k.
    _terse(out, "--endurance", type=_number("positive"), metavar="MIN",
           help="per battery")  # fmt: skip
    _terse(out, "--max-items", type=_count, metavar="N", help="per sortie")
    _terse(out, "--vehicles", type=_count, default=1, metavar="K", help="at once")


def _plan_rare_options(p: argparse.ArgumentParser) -> None:
    rare = p.add_argument_group("rarely needed [default]")
    _terse(rare, "--vehicle", choices=("multirotor", "fixedwing"), default="multirotor",
           help="[multirotor]")  # fmt: skip
    _terse(rare, "--speed", type=_number("positive"), metavar="MPS",
           help="survey speed [5, fixed-wing 15]")  # fmt: skip
    _terse(rare, "--turn-radius", type=_number("nonnegative"), metavar="M",
           help="[fixed-wing 50]")  # fmt: skip
    _terse(rare, "--takeoff-alt", type=_number("positive"), metavar="M",
           help="[survey altitude]")  # fmt: skip
    _terse(rare, "--firmware", choices=("px4", "ardupilot"), default="px4",
           help="[px4]")
    _terse(rare, "--home", type=_lat_lon, metavar="LAT,LON",
           help="[AOI's first vertex]")  # fmt: skip
    # No geofence in the mission (one that fits the autopilot's fence store otherwise).
    _terse(rare, "--no-fence", action="store_true", help="")
    _terse(rare, "--home-alt", type=_number("any"), metavar="M",
           help="AMSL [0 or DEM]")  # fmt: skip
    _terse(rare, "--dsafe", type=_number("nonnegative"), default=10.0, metavar="M",
           help="D_safe [10]")  # fmt: skip
    _terse(rare, "--tracking-margin", type=_number("nonnegative"), metavar="M",
           help="+ D_safe [2/8]")  # fmt: skip
    _terse(rare, "--hmin", type=_number("nonnegative"), default=25.0, metavar="M",
           help="[25]")  # fmt: skip
    _terse(rare, "--hmax", type=_number("positive"), default=150.0, metavar="M",
           help="[150]")  # fmt: skip
    _terse(rare, "--planner", default="mavplan", choices=("mavplan", "paper", "bcd", "grid"),
           help="[mavplan]")  # fmt: skip
    _terse(rare, "--seed", type=int, default=0, metavar="N", help="[0]")
    _terse(rare, "--end", choices=("rtl", "land"), default="rtl", help="[rtl]")
    # The passes beside walls (mavplan's), on unless this is given.
    _terse(rare, "--no-wall-passes", dest="wall_passes", action="store_false", help="")
    # Never climb over buildings too tall to overfly: round them; the courtyards they enclose
    # stay dark (unreachable pockets). On unless this is given.
    _terse(rare, "--no-roof-crossing", dest="roof_crossing", action="store_false", help="")
    # replan (the default) or report: what a fixed wing does with turns that, as flown, enter
    # D_safe (docs/algorithm.md, flying the plan)
    _terse(rare, "--flown-turns", choices=("report", "replan"), default="replan")
    _terse(rare, "--height-key", default="height", metavar="KEY", help="[height]")
    _terse(rare, "--default-height", type=_number("nonnegative"), metavar="M",
           help="where none [error]")  # fmt: skip
    _terse(rare, "--reserve", type=_percent, default=20.0, metavar="PCT",
           help="[20 %]")  # fmt: skip
    _terse(rare, "--acceptance-radius", type=_number("positive"), metavar="M",
           help="[autopilot]")  # fmt: skip
    _terse(rare, "--climb-rate", type=_number("positive"), metavar="MPS", help="")
    _terse(rare, "--sink-rate", type=_number("positive"), metavar="MPS",
           help="[both: autopilot]")  # fmt: skip


def _add_info(sub) -> None:
    i = sub.add_parser(
        "info",
        help="summarise a mission file",
        description="Items, sweeps, path length, photos and flight time of a .plan/.waypoints:\n"
        "a table (mission, survey, vehicle, timings), or JSON for scripts.",
        epilog="examples:\n  mavplan info helsinki.plan\n  mavplan info helsinki.plan --json",
        formatter_class=_HelpFormatter,
    )
    i.add_argument("file", metavar="FILE", help=".plan or .waypoints")
    i.add_argument("--json", action="store_true", help="machine-readable output")


def _add_upload(sub) -> None:
    u = sub.add_parser(
        "upload",
        help="upload a mission file to a vehicle, verified",
        description="Upload FILE's mission, geofence and rally points and verify them by "
        "downloading them back; on failure the vehicle's previous lists are restored.",
        epilog="examples:\n"
        "  mavplan upload helsinki.plan --connect udpin://0.0.0.0:14540   # PX4 SITL\n"
        "  mavplan upload helsinki.plan --connect tcpout://127.0.0.1:5760  # ArduPilot SITL",
        formatter_class=_HelpFormatter,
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


def _add_download(sub) -> None:
    d = sub.add_parser(
        "download",
        help="download a vehicle's mission, fence and rally points as a .plan",
        description="Write the vehicle's mission, geofence and rally points to OUT.plan.",
        epilog="example:\n  mavplan download --connect tcpout://127.0.0.1:5760 -o onboard.plan",
        formatter_class=_HelpFormatter,
    )
    d.add_argument("--connect", required=True, metavar="URL", help="MAVSDK connection URL")
    d.add_argument("--timeout", type=_number("positive"), default=10.0, metavar="S",
                   help="seconds to wait for the vehicle (default 10)")  # fmt: skip
    d.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.plan or .waypoints")
    d.add_argument("--quiet", action="store_true",
                   help="print nothing on success (no progress bar either)")  # fmt: skip


def _add_preview(sub) -> None:
    v = sub.add_parser(
        "preview",
        help="draw a mission file as a PNG picture or an HTML map",
        description="Draw FILE's path (sweeps, connections, climbs, photos) over the AOI, "
        "keep-out zones and, with --obstacles, the buildings.",
        epilog=PREVIEW_EXAMPLE,
        formatter_class=_HelpFormatter,
    )
    v.add_argument("file", metavar="FILE", help=".plan or .waypoints")
    v.add_argument("--obstacles", metavar="FILE", help="buildings: GeoJSON polygons with height")
    v.add_argument("--height-key", default="height", metavar="KEY",
                   help="obstacle height property (default: height)")  # fmt: skip
    v.add_argument("--default-height", type=_number("nonnegative"), metavar="M",
                   help="height for obstacles that have none")  # fmt: skip
    v.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="OUT.png (picture) or OUT.html (map)")  # fmt: skip

    v.add_argument("--track", metavar="FLIGHT", action="append",
                   help="also draw a flight (.tlog/.bin): track, photo footprints")  # fmt: skip
    v.add_argument("--terrain", metavar="DEM",
                   help="shade this DEM's ground and draw the altitude profile")  # fmt: skip


def _add_check(sub) -> None:
    c = sub.add_parser(
        "check",
        help="check a flight's log against its plan: photos, coverage, gaps, clearance",
        usage="%(prog)s FLIGHT.tlog|FLIGHT.bin ... --plan FILE.plan ... [options]",
        description="Photos taken vs planned, the ground the real photos cover, the gaps left "
        "(polygons with area), the closest approach to a building under the planner's clearance "
        "rule (D_safe beside it or above its roof, with --obstacles), and with "
        "-o a mission that images only the gaps. (The example: a real PX4 SITL flight sent "
        "home halfway.)",
        epilog=CHECK_EXAMPLE,
        formatter_class=_HelpFormatter,
    )
    c.add_argument("logs", nargs="+", metavar="FLIGHT",
                   help=".tlog (telemetry) or .bin (ArduPilot); photos of all add up")  # fmt: skip
    c.add_argument("--plan", required=True, nargs="+", metavar="FILE",
                   help="the .plan mavplan wrote for it; of a survey flown in sorties, one "
                   "sortie's file (its share of the ground) or several (all: the whole "
                   "survey)")  # fmt: skip
    c.add_argument("--obstacles", metavar="FILE", help="buildings: GeoJSON polygons with height")
    c.add_argument("--height-key", default="height", metavar="KEY",
                   help="obstacle height property (default: height)")  # fmt: skip
    c.add_argument("--default-height", type=_number("nonnegative"), metavar="M",
                   help="height for obstacles that have none")  # fmt: skip
    c.add_argument("-o", "--output", metavar="REFLY",
                   help="REFLY.plan or .waypoints: a mission imaging only the gaps")  # fmt: skip
    c.add_argument("--json", action="store_true", help="machine-readable output")


def _add_cameras(sub) -> None:
    sub.add_parser("cameras", help="list camera presets", description="The camera presets "
                   "--camera takes: sensor, image size, focal length and their source.",
                   epilog="example:\n  mavplan cameras", formatter_class=_HelpFormatter)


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
    from .pipeline import StageProgress, plan_survey
    from .progress import terminal_progress

    kind = _output_kind(args.output)
    if args.preview:
        from .preview import preview_kind

        preview_kind(args.preview)  # a bad name fails before planning, not after
    imaging = _imaging(args)
    limits = _sortie_limits(args, kind)
    vehicle = _plan_vehicle(args)
    area = read_area(args.aoi)
    obstacles = []
    if args.obstacles:
        obstacles += read_obstacles(args.obstacles, args.height_key, args.default_height)
    if args.nfz:
        obstacles += read_no_fly_zones(args.nfz)
    dem = None
    if args.terrain:
        from .inputs.terrain import open_dem

        dem = open_dem(args.terrain)
    bar = terminal_progress(args.quiet)  # None off a terminal or with --quiet
    try:
        survey = plan_survey(
            area,
            obstacles,
            imaging,
            vehicle,
            home=args.home,
            home_alt_amsl=args.home_alt,
            planner=args.planner,
            wall_passes=args.wall_passes,
            seed=args.seed,
            end_action=args.end,
            progress=bar,
            dem=dem,
            terrain_tolerance=args.terrain_tolerance,
            with_fence=not args.no_fence,
        )
        if limits.limited or args.vehicles > 1:
            with StageProgress(bar, total=1)("sorties"):
                entries = _sortie_entries(args, survey, limits)
            if len(entries) > 1:
                _write_sorties(args, kind, survey, entries, obstacles, bar, dem)
                _warn_band(survey, args, vehicle)
                return 0
        if kind == ".geojson":
            write_geojson(args.output, survey.plan, survey.frame)
        else:
            write_mission(args.output, survey.mission)
        if args.preview:
            from .preview import write_preview
            from .preview.layers import mission_layers

            with StageProgress(bar, total=1)("drawing preview"):
                layers = mission_layers(survey.mission, obstacles=obstacles,
                                        title=Path(args.output).name)  # fmt: skip
                if dem is not None:
                    from .preview.terrain import with_terrain

                    layers = with_terrain(layers, survey.mission, dem, obstacles)
                write_preview(args.preview, layers)
        if args.upload:
            from .vehicle.upload import upload_verified

            upload_verified(args.upload, survey.mission, firmware=args.firmware,
                            log=bar.note if bar else lambda _msg: None, progress=bar)  # fmt: skip
    finally:
        if bar:
            bar.close()
    if args.upload and not args.quiet:
        print(f"{args.upload}: uploaded and verified")
    if not args.quiet:
        from .mission.summary import summarize

        # The figures of the mission as flown (takeoff, camera on through fixed-wing
        # overshoots), the same that `mavplan info` prints for the file.
        m, flown = survey.metrics, summarize(survey.mission)
        print(
            f"{args.output}: {flown.items} items, {flown.sweeps} sweeps, "
            f"{flown.path_length_m / 1000:.2f} km, {flown.photos} photos, "
            f"~{flown.flight_time_s / 60:.1f} min, ground coverage {m.ground.ground_coverage:.3f} "
            f"(attainable {m.ground.attainable:.3f}), free-space coverage "
            f"{m.free_space_coverage:.3f}, "
            f"planned in {sum(survey.plan.timings.values()):.2f} s"
        )
        if survey.terrain is not None:
            print(terrain_line(survey.mission.metadata["terrain"]))
    _warn_band(survey, args, vehicle)
    return 0


def _plan_vehicle(args: argparse.Namespace) -> Vehicle:
    """The vehicle of ``plan``'s options (speed and turn radius defaulted per vehicle type)."""
    speed = args.speed or DEFAULT_SPEED[args.vehicle]
    turn = args.turn_radius if args.turn_radius is not None else DEFAULT_TURN_RADIUS[args.vehicle]
    return Vehicle(
        args.vehicle, speed, turn, args.takeoff_alt, args.hmin, args.hmax, args.dsafe,
        args.firmware, acceptance_radius=args.acceptance_radius, climb_rate=args.climb_rate,
        sink_rate=args.sink_rate, tracking_margin=args.tracking_margin,
        flown_turns=args.flown_turns, roof_crossing=args.roof_crossing,
    )  # fmt: skip


def _warn_band(survey, args: argparse.Namespace, vehicle: Vehicle) -> None:
    """The warnings on stderr: a fixed wing's breaches as flown (:func:`flown_warning`), and
    :func:`terrain_band_warning` for a terrain survey (its sorties are draped as it is: the
    survey's figures say where its sweeps fly)."""
    from .mission.fence import fence_warning

    warnings = [flown_warning(survey.mission.metadata.get("flown")), fence_warning(survey.mission)]
    if survey.terrain is not None:
        warnings.append(terrain_band_warning(
            survey.mission.metadata["terrain"], args.altitude, args.terrain_tolerance, vehicle
        ))  # fmt: skip
    for warning in filter(None, warnings):
        print(f"mavplan: warning: {warning}", file=sys.stderr)


def _sortie_limits(args: argparse.Namespace, kind: str):
    """The sortie limits of ``plan``'s options (none without --endurance or --max-items)."""
    from .mission.sorties import SortieLimits, check_limits

    home = int(kind == ".waypoints" or args.firmware == "ardupilot")  # a home item counts
    limits = SortieLimits(args.endurance * 60 if args.endurance else None, args.reserve / 100,
                          args.max_items, home)  # fmt: skip
    check_limits(limits)
    return limits


def sortie_path(output: str, sortie: int, vehicle: int | None = None) -> str:
    """``OUT-2.plan`` (sortie 2) or ``OUT-v1-2.plan`` (vehicle 1's sortie 2) for ``OUT.plan``.

    Examples
    --------
    >>> sortie_path("out/h.plan", 2), sortie_path("h.kml", 1, vehicle=3)
    ('out/h-2.plan', 'h-v3-1.kml')
    """
    path = Path(output)
    tag = f"v{vehicle}-{sortie}" if vehicle is not None else f"{sortie}"
    return str(path.with_name(f"{path.stem}-{tag}{path.suffix}"))


def _sortie_entries(args, survey, limits) -> list[tuple[str | None, int, int, object]]:
    """(label for the preview name, vehicle or None, sortie, Sortie) per file to write."""
    from .pipeline import survey_fleet, survey_sorties

    if args.vehicles > 1:
        fleet = survey_fleet(survey, limits, args.vehicles, home_alt_amsl=survey.mission.home[2],
                             end_action=args.end)  # fmt: skip
        return [(f"vehicle {v}, sortie {k}/{len(own)}", v, k, s)
                for v, own in enumerate(fleet, 1) for k, s in enumerate(own, 1)]  # fmt: skip
    sorties = survey_sorties(survey, limits, home_alt_amsl=survey.mission.home[2],
                             end_action=args.end)  # fmt: skip
    return [(f"sortie {k}/{len(sorties)}", None, k, s) for k, s in enumerate(sorties, 1)]


def _write_sorties(args, kind, survey, entries, obstacles, bar, dem=None) -> None:
    """Write the sorties' files (all or none), their previews (with ``dem``, the ground shaded
    and each sortie's profile), and a line per sortie."""
    from .formats import write_mission
    from .formats.atomic import write_all_atomic
    from .formats.geojson_out import write_geojson
    from .mission.summary import summarize
    from .pipeline import StageProgress

    if args.upload:
        raise InputError(f"the survey needs {len(entries)} sorties and --upload takes one "
                         "mission; leave out --upload and upload each file before its flight "
                         "with 'mavplan upload FILE --connect URL'")  # fmt: skip
    paths = [sortie_path(args.output, k, v) for _, v, k, _ in entries]
    sorties = [s for *_, s in entries]

    def writer(sortie):
        if kind == ".geojson":
            return lambda p: write_geojson(p, sortie.plan, survey.frame)
        return lambda p: write_mission(p, sortie.mission)

    write_all_atomic([(p, writer(s)) for p, s in zip(paths, sorties)])
    if args.preview:
        from .preview import write_preview
        from .preview.layers import mission_layers

        pictures = [sortie_path(args.preview, k, v) for _, v, k, _ in entries]
        for path, picture, sortie in zip(paths, pictures, sorties):
            with StageProgress(bar, total=1)("drawing preview"):
                layers = mission_layers(sortie.mission, obstacles=obstacles,
                                        title=Path(path).name)  # fmt: skip
                if dem is not None:
                    from .preview.terrain import with_terrain

                    layers = with_terrain(layers, sortie.mission, dem, obstacles)
                write_preview(picture, layers)
    if bar:
        bar.close()
    if args.quiet:
        return
    for path, (label, *_, sortie) in zip(paths, entries):
        f = summarize(sortie.mission)
        print(f"{path}: {label}: {f.items} items, {f.sweeps} sweeps, "
              f"{f.path_length_m / 1000:.2f} km, {f.photos} photos, "
              f"~{f.flight_time_s / 60:.1f} min")
    m = survey.metrics
    limit = []
    if args.endurance:
        limit.append(f"{args.endurance * (1 - args.reserve / 100):.1f} min ({args.endurance:g} "
                     f"min less {args.reserve:g} % reserve)")  # fmt: skip
    if args.max_items:
        limit.append(f"{args.max_items} items")
    total = sum(s.flight_time_s for s in sorties) / 60
    fleet = ""
    if args.vehicles > 1:
        spans = [sum(s.flight_time_s for _, v, _, s in entries if v == u)
                 for u in range(1, args.vehicles + 1)]  # fmt: skip
        fleet = (f"{args.vehicles} vehicles (the last lands after ~{max(spans) / 60:.1f} min), ")
    within = f", each within {' and '.join(limit)}" if limit else ""
    print(f"{fleet}{len(sorties)} sorties, ~{total:.1f} min in all{within}; "
          f"ground coverage {m.ground.ground_coverage:.3f} (attainable {m.ground.attainable:.3f})"
          f", free-space coverage {m.free_space_coverage:.3f}, "
          f"planned in {sum(survey.plan.timings.values()):.2f} s")


def flown_warning(flown: dict | None) -> str | None:
    """The warning for a fixed-wing plan whose track as flown (turns of the turn radius) enters
    D_safe zones, or that dropped sweeps it could not fly; None when neither.

    Examples
    --------
    >>> flown_warning({"breach_m": 0.0, "sweeps_dropped": 0}) is None
    True
    >>> flown_warning({"breach_m": 12.5, "inside_buildings_m": 0.0, "buildings": 1,
    ...                "unflyable_connections": 1, "sweeps_dropped": 0})[:40]
    'as flown (turns of the turn radius), the'
    """
    if not flown:
        return None
    parts = []
    if flown.get("breach_m", 0.0) > 0:
        fix = ("it is the climb-out from home (none is left in the survey): move home"
               if flown.get("flown_turns") == "replan" else "re-plan with --flown-turns replan")
        parts.append(
            f"as flown (turns of the turn radius), the track runs {flown['breach_m']:.0f} m "
            f"within D_safe of {flown['buildings']} buildings ({flown['inside_buildings_m']:.0f} m "
            f"inside them) in {flown['unflyable_connections']} connections (the plan's mavplan "
            f"block: flown.at); {fix}, fly above the roofs, or use a multirotor"
        )
    dropped, beyond = flown.get("sweeps_dropped", 0), flown.get("beyond_budget", False)
    if dropped > 0 or beyond:
        parts.append(
            (f"to fly clear as flown, {dropped} sweeps were left out or pulled back beyond the "
             f"0.5 % budget: {100 * flown['replan_dark_share']:.1f} % of the target went dark"
             if beyond else f"{dropped} sweeps a fixed wing cannot fly as flown were left out")
            + " (the ground coverage above counts only what the sweeps flown image)"
            + ("; fly higher, or use a multirotor" if beyond else "")
        )
    return "; ".join(parts) or None


def terrain_band_warning(t: dict, altitude: float, tolerance: float, vehicle) -> str | None:
    """What to tell the pilot when the sweeps leave the ±tolerance band: a fixed wing that
    cannot climb or sink as steeply as the ground flies higher than asked there (never lower).

    Examples
    --------
    >>> from mavplan.model import Vehicle
    >>> t = {"sweep_height_above_ground_m": [55.5, 84.9]}
    >>> terrain_band_warning(t, 60, 5, Vehicle(kind="fixedwing", cruise_speed=15.0))[:48]
    'sweeps fly up to 84.9 m above ground, above the '
    >>> terrain_band_warning({"sweep_height_above_ground_m": [55.5, 64.5]}, 60, 5, Vehicle())
    """
    low, high = t["sweep_height_above_ground_m"]
    if high <= altitude + tolerance + 0.05:
        return None
    lim = vehicle.limits
    return (
        f"sweeps fly up to {high:.1f} m above ground, above the {altitude:g} ± {tolerance:g} m "
        f"asked (lowest {low:.1f} m): the ground is steeper than the vehicle climbs "
        f"({lim.climb_rate:g} m/s) or sinks ({lim.sink_rate:g} m/s) at {vehicle.cruise_speed:g} "
        f"m/s; photos there have a coarser GSD. Fly slower (--speed) or raise --terrain-tolerance"
    )


def terrain_line(t: dict) -> str:
    """The terrain figures of a plan, on one line (``plan`` prints it after the summary).

    Parameters
    ----------
    t : the ``terrain`` object of a ``mavplan`` block.

    Returns
    -------
    str

    Examples
    --------
    >>> line = terrain_line({"dem": "d.tif", "ground_amsl_m": [31, 130], "waypoints_added": 16,
    ...     "sweep_height_above_ground_m": [55.5, 64.5], "home_ground_amsl_m": 30.7,
    ...     "trigger_distance_m": [16.22, 17.55], "path_height_above_ground_min_m": 55.5})
    >>> line.split(", ")[:2]
    ['terrain d.tif: ground 31-130 m AMSL', 'sweeps 55.5-64.5 m above ground']
    """
    g, h, d = t["ground_amsl_m"], t["sweep_height_above_ground_m"], t["trigger_distance_m"]
    return (f"terrain {t['dem']}: ground {g[0]:.0f}-{g[1]:.0f} m AMSL, sweeps {h[0]:.1f}-"
            f"{h[1]:.1f} m above ground, path >= {t['path_height_above_ground_min_m']:.1f} m, "
            f"{t['waypoints_added']} waypoints added, trigger {d[0]:.2f}-{d[1]:.2f} m, "
            f"home {t['home_ground_amsl_m']:.1f} m AMSL")  # fmt: skip


def cmd_info(args: argparse.Namespace) -> int:
    from .formats import read_mission
    from .mission.summary import info_table, summarize

    mission = read_mission(args.file)
    if args.json:
        data = summarize(mission).as_dict()
        # The block's figures; the dark ground's polygons (for previews) and the keep-out zones
        # (for check) are no summary.
        shapes = ("dark_ground", "keep_out_zones")
        data["survey"] = {k: v for k, v in mission.metadata.items() if k not in shapes}
        print(json.dumps(data, indent=2, sort_keys=True))
        return 0
    print(info_table(mission, args.file))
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
    if args.track:
        from .flightlog import read_flight_log
        from .flightlog.drawing import with_flights
        from .formats import read_mission

        logs = [read_flight_log(path) for path in args.track]
        layers = with_flights(layers, logs, read_mission(args.file))
    if args.terrain:
        from .formats import read_mission
        from .inputs import read_obstacles
        from .inputs.terrain import open_dem
        from .preview.terrain import with_terrain

        buildings = (read_obstacles(args.obstacles, args.height_key, args.default_height)
                     if args.obstacles else [])  # fmt: skip
        layers = with_terrain(layers, read_mission(args.file), open_dem(args.terrain), buildings)
    write_preview(args.output, layers)
    f = layers.figures
    print(f"{args.output}: {f.line()}")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from .flightlog import LABEL_KEYS, check_flights, check_table, read_flight_log, refly_survey
    from .formats import read_mission, write_mission
    from .inputs import read_obstacles
    from .mission.summary import summarize

    if args.output:
        suffix = Path(args.output).suffix.lower()
        if suffix not in (".plan", ".waypoints"):
            raise InputError(f"cannot write '{args.output}': use REFLY.plan or REFLY.waypoints")
        parent = Path(args.output).resolve().parent
        if not parent.is_dir():
            raise InputError(f"cannot write '{args.output}': directory {parent} does not exist")
    plans = [(path, read_mission(path)) for path in dict.fromkeys(args.plan)]
    logs = [read_flight_log(path) for path in args.logs]
    buildings = (read_obstacles(args.obstacles, args.height_key, args.default_height)
                 if args.obstacles else None)  # fmt: skip
    check = check_flights(logs, plans, buildings)
    refly = None
    if args.output and check.coverage.gaps:
        if check.settings.climbs and buildings is None and check.settings.zones is None:
            raise InputError(f"{plans[0][0]} climbs over buildings its geofence does not hold; "
                             "give them with --obstacles FILE so that the re-fly avoids them")
        meta = {k: v for k, v in plans[0][1].metadata.items() if k not in LABEL_KEYS}
        meta["refly_of"] = ", ".join(Path(path).name for path, _ in plans)
        refly = refly_survey(check.coverage.gaps, check.frame, check.settings,
                             check.settings.keep_out_obstacles() + list(buildings or []),
                             metadata=meta)  # fmt: skip
        flown = summarize(refly.mission)
        check = replace(check, refly={
            "file": args.output, "items": flown.items, "sweeps": flown.sweeps,
            "photos": flown.photos, "path_length_m": round(flown.path_length_m, 1),
            "flight_time_s": round(flown.flight_time_s, 1),
            "gap_coverage": round(refly.metrics.free_space_coverage or 0.0, 4),
            "areas": len(refly.areas)})  # fmt: skip
    if refly is not None:
        write_mission(args.output, refly.mission)
    if args.json:
        print(json.dumps(check.as_dict(), indent=2, sort_keys=True))
    else:
        print(check_table(check))
        if args.output and refly is None:
            print(f"re-fly: none needed (no gaps); {args.output} not written")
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
        "check": cmd_check,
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
