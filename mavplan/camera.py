"""Camera geometry: ground sample distance, footprint, sweep spacing and trigger distance.

The formulas are QGroundControl's (``CameraCalc::_recalcTriggerDistance``, see
``shared/reference/survey-mavlink-notes.md`` §A.1) so that a mavplan survey and a QGC survey
with the same camera, altitude and overlaps fly the same spacing and trigger distance:

* GSD [cm/px] = altitude · sensor_width · 100 / (image_width · focal_length)
* landscape: footprint across = image_width · GSD / 100, along = image_height · GSD / 100
  (portrait swaps them)
* spacing = footprint_across · (100 − side_overlap) / 100
* trigger distance = footprint_along · (100 − front_overlap) / 100

Or, as in the paper (§4: F_w = 20 m, F_l = 30 m), the ground footprint is given directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError


@dataclass(frozen=True)
class Camera:
    """A camera body + lens. ``source`` says where the numbers come from."""

    name: str
    sensor_width_mm: float
    sensor_height_mm: float
    image_width_px: int
    image_height_px: int
    focal_length_mm: float
    source: str = ""


# Presets: sensor and lens figures from the makers' published specifications (``source``).
CAMERA_PRESETS: dict[str, Camera] = {
    c.name: c
    for c in (
        Camera(
            "sony-a6000-16mm",
            23.5,
            15.6,
            6000,
            4000,
            16.0,
            "Sony ILCE-6000 spec sheet (APS-C 23.5x15.6 mm, 6000x4000) + SEL16F28",
        ),
        Camera(
            "sony-rx100-ii",
            13.2,
            8.8,
            5472,
            3648,
            10.4,
            "Sony DSC-RX100M2 spec sheet (1in 13.2x8.8 mm, 5472x3648, 10.4 mm wide end)",
        ),
        Camera(
            "dji-phantom4pro",
            13.2,
            8.8,
            5472,
            3648,
            8.8,
            "DJI Phantom 4 Pro specs (1in CMOS 13.2x8.8 mm, 5472x3648, FOV 84 deg, 8.8 mm)",
        ),
        Camera(
            "dji-mavic3e",
            17.3,
            13.0,
            5280,
            3956,
            12.29,
            "DJI Mavic 3 Enterprise specs (4/3 CMOS 17.3x13 mm, 5280x3956, 24 mm equiv.)",
        ),
    )
}


@dataclass(frozen=True)
class Imaging:
    """What the planner needs from the camera at one altitude.

    ``footprint_across`` / ``footprint_along`` are the ground footprint F_w / F_l in metres
    (across / along the flight direction); ``gsd_cm`` is None when the footprint was given directly.
    """

    altitude: float
    footprint_across: float
    footprint_along: float
    side_overlap: float
    front_overlap: float
    gsd_cm: float | None = None
    camera: Camera | None = None
    landscape: bool = True

    @property
    def spacing(self) -> float:
        """Distance between adjacent sweeps (QGC's AdjustedFootprintSide)."""
        return self.footprint_across * (100.0 - self.side_overlap) / 100.0

    @property
    def trigger_distance(self) -> float:
        """Distance flown between photos (QGC's AdjustedFootprintFrontal)."""
        return self.footprint_along * (100.0 - self.front_overlap) / 100.0


def ground_sample_distance(camera: Camera, altitude: float) -> float:
    """GSD in cm/px at ``altitude`` metres (QGC: only the sensor width enters; square pixels)."""
    return (
        altitude * camera.sensor_width_mm * 100.0 / (camera.image_width_px * camera.focal_length_mm)
    )


def altitude_for_gsd(camera: Camera, gsd_cm: float) -> float:
    """Altitude in metres that gives ``gsd_cm`` (QGC's ValueSetIsDistance = false branch)."""
    return (
        camera.image_width_px * gsd_cm * camera.focal_length_mm / (camera.sensor_width_mm * 100.0)
    )


def camera_imaging(
    camera: Camera,
    altitude: float,
    side_overlap: float = 70.0,
    front_overlap: float = 70.0,
    landscape: bool = True,
) -> Imaging:
    """Footprint, spacing and trigger distance of ``camera`` at ``altitude`` (QGC's formulas)."""
    _check_positive("altitude", altitude, "m")
    _check_overlaps(side_overlap, front_overlap)
    gsd = ground_sample_distance(camera, altitude)
    width_m = camera.image_width_px * gsd / 100.0
    height_m = camera.image_height_px * gsd / 100.0
    across, along = (width_m, height_m) if landscape else (height_m, width_m)
    return Imaging(altitude, across, along, side_overlap, front_overlap, gsd, camera, landscape)


def footprint_imaging(
    across: float,
    along: float,
    altitude: float,
    side_overlap: float = 0.0,
    front_overlap: float = 0.0,
) -> Imaging:
    """Imaging from a ground footprint given directly (the paper's F_w × F_l)."""
    _check_positive("footprint across", across, "m")
    _check_positive("footprint along", along, "m")
    _check_positive("altitude", altitude, "m")
    _check_overlaps(side_overlap, front_overlap)
    return Imaging(altitude, across, along, side_overlap, front_overlap)


def custom_camera(
    sensor_w_mm: float, sensor_h_mm: float, image_w_px: float, image_h_px: float, focal_mm: float
) -> Camera:
    for label, value in (
        ("sensor width", sensor_w_mm),
        ("sensor height", sensor_h_mm),
        ("image width", image_w_px),
        ("image height", image_h_px),
        ("focal length", focal_mm),
    ):
        _check_positive(label, value, "")
    return Camera(
        "custom",
        sensor_w_mm,
        sensor_h_mm,
        int(image_w_px),
        int(image_h_px),
        focal_mm,
        "given on the command line",
    )


def camera_preset(name: str) -> Camera:
    try:
        return CAMERA_PRESETS[name]
    except KeyError:
        names = ", ".join(sorted(CAMERA_PRESETS))
        raise InputError(f"unknown camera '{name}'; choose one of: {names}") from None


def _check_positive(label: str, value: float, unit: str) -> None:
    if not math.isfinite(value) or value <= 0:
        raise InputError(
            f"{label} must be a positive number{' in ' + unit if unit else ''}, got {value}"
        )


def _check_overlaps(side: float, front: float) -> None:
    for label, value in (("side overlap", side), ("front overlap", front)):
        if not math.isfinite(value) or not 0.0 <= value < 100.0:
            raise InputError(f"{label} must be a percentage in [0, 100), got {value}")
