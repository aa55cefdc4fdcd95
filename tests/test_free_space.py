"""Free-space extraction (paper §3.2): what is ground to image and what the vehicle can reach."""

from __future__ import annotations

import pytest
from shapely.geometry import Polygon, box

from mavplan.camera import footprint_imaging
from mavplan.model import Vehicle
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.problem import LocalObstacle, Problem


def courtyard(x: float, y: float, outer: float, wall: float) -> Polygon:
    """A square block of buildings around a courtyard no one can fly into."""
    return box(x, y, x + outer, y + outer).difference(
        box(x + wall, y + wall, x + outer - wall, y + outer - wall)
    )


@pytest.mark.parametrize("d_safe", [3.0, 10.0])
def test_walled_in_courtyards_count_only_within_a_footprint_of_the_flight_space(d_safe):
    # Two tall courtyard blocks: a thin-walled one whose courtyard edge is within half a footprint
    # (15 m) of the street when D_safe is 3 m, and a thick-walled one whose courtyard is not.
    thin = courtyard(60, 60, 120, 4)
    thick = courtyard(240, 240, 120, 30)
    problem = Problem(
        box(0, 0, 400, 400),
        (LocalObstacle(thin, 100.0), LocalObstacle(thick, 100.0)),
        (-20.0, -20.0),
        footprint_imaging(40, 30, 60, 20, 70),
        Vehicle(d_safe=d_safe, tracking_margin=0.0),  # the zones are D_safe wide exactly
        0,
    )
    fs = extract_free_space(problem)
    reach = 15.0
    # The definition: ground to image outside every D_safe zone within reach of the flight space.
    expected = fs.free_target.intersection(fs.flight.buffer(reach, quad_segs=4))
    assert fs.reachable.symmetric_difference(expected).area < 1e-6 * expected.area
    thin_yard = box(64, 64, 176, 176).buffer(-d_safe)
    thick_yard = box(270, 270, 330, 330).buffer(-d_safe)
    assert fs.reachable.intersection(thick_yard).area == 0
    strip = fs.reachable.intersection(thin_yard).area
    if d_safe == 3.0:
        # the yard's rim, 15 - (3 + 4 + 3) = 5 m wide, is imaged from the street; its middle is not
        assert 0.8 * 4 * 5 * 100 < strip < thin_yard.area - 80**2
    else:
        assert strip == 0
    assert fs.reachable.covers(box(0, 0, 40, 40))
