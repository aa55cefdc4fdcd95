"""Camera math against QGC's formulas (CameraCalc::_recalcTriggerDistance), worked by hand."""

import pytest

from mavplan.camera import (
    Camera,
    altitude_for_gsd,
    camera_imaging,
    camera_preset,
    footprint_imaging,
)
from mavplan.errors import InputError


def test_sony_a6000_at_60m_worked_example():
    # GSD = 60 m · 23.5 mm · 100 / (6000 px · 16 mm) = 141000 / 96000 = 1.46875 cm/px
    # footprint: 6000 px · 1.46875 cm = 88.125 m across, 4000 px · 1.46875 cm = 58.75 m along
    # spacing = 88.125 · 0.30 = 26.4375 m, trigger = 58.75 · 0.30 = 17.625 m
    img = camera_imaging(camera_preset("sony-a6000-16mm"), 60.0, 70.0, 70.0)
    assert img.gsd_cm == pytest.approx(1.46875)
    assert img.footprint_across == pytest.approx(88.125)
    assert img.footprint_along == pytest.approx(58.75)
    assert img.spacing == pytest.approx(26.4375)
    assert img.trigger_distance == pytest.approx(17.625)


def test_qx1_like_custom_camera_matches_qgc_reference_figures():
    # shared/reference/qgc-plan-format.md §9: 23.2 x 15.4 mm, 5456 x 3632 px, f = 16 mm, 50 m,
    # 70/70 → GSD 1.3288 cm/px, footprint 72.50 x 48.26 m, spacing 21.75 m, trigger 14.48 m.
    # By hand: 50 · 23.2 · 100 / (5456 · 16) = 116000 / 87296 = 1.328812 cm/px.
    cam = Camera("qx1", 23.2, 15.4, 5456, 3632, 16.0)
    img = camera_imaging(cam, 50.0, 70.0, 70.0)
    assert img.gsd_cm == pytest.approx(116000 / 87296)
    assert img.footprint_across == pytest.approx(72.50, abs=0.005)
    assert img.footprint_along == pytest.approx(48.26, abs=0.005)
    assert img.spacing == pytest.approx(21.75, abs=0.005)
    assert img.trigger_distance == pytest.approx(14.4787, abs=1e-4)
    # Portrait swaps the footprint sides (and so spacing and trigger).
    portrait = camera_imaging(cam, 50.0, 70.0, 70.0, landscape=False)
    assert portrait.footprint_across == pytest.approx(img.footprint_along)
    assert portrait.trigger_distance == pytest.approx(img.footprint_across * 0.3)


def test_altitude_for_gsd_inverts_gsd():
    cam = camera_preset("dji-phantom4pro")
    assert camera_imaging(cam, altitude_for_gsd(cam, 2.0)).gsd_cm == pytest.approx(2.0)


def test_direct_footprint_as_in_the_paper():
    img = footprint_imaging(20.0, 30.0, 60.0)
    assert (img.spacing, img.trigger_distance, img.gsd_cm) == (20.0, 30.0, None)


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda: camera_preset("nikon-z9"), "unknown camera 'nikon-z9'; choose one of"),
        (lambda: footprint_imaging(-20, 30, 60), "footprint across must be a positive number"),
        (
            lambda: footprint_imaging(20, 30, 60, side_overlap=100),
            "side overlap must be a percentage",
        ),
    ],
)
def test_bad_camera_input_is_named(call, fragment):
    with pytest.raises(InputError, match=fragment):
        call()
