"""What QGroundControl needs of a ``.plan`` it loads, as one check the tests share.

QGC's ``PlanMasterController`` / ``MissionController`` load a plan file version 1 with a
``mission`` of version 2 (firmware and vehicle type, cruise and hover speeds, planned home as
[lat, lon, alt AMSL]), ``geoFence`` and ``rallyPoints`` of version 2, and mission items as
``SimpleItem`` with ``doJumpId`` and 7 params; an item with a position in a relative frame
carries QGC's altitude keys (``AltitudeMode`` 1, ``Altitude`` = ``AMSLAltAboveTerrain`` =
param 7), a command without one carries none.
"""

from __future__ import annotations

import json

from mavplan.mission.items import AUTOPILOT_ARDUPILOT, AUTOPILOT_PX4, Mission

ALT_KEYS = {"AltitudeMode", "Altitude", "AMSLAltAboveTerrain"}


def assert_qgc_plan(text: str, mission: Mission) -> dict:
    """Assert that ``text`` (a ``.plan`` written for ``mission``) follows QGC's rules; return
    the parsed file."""
    plan = json.loads(text)
    assert (plan["fileType"], plan["version"], plan["groundStation"]) == ("Plan", 1, "mavplan")
    m = plan["mission"]
    firmware = AUTOPILOT_ARDUPILOT if mission.firmware == "ardupilot" else AUTOPILOT_PX4
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, firmware,
                                                                   mission.vehicle_type)
    assert m["cruiseSpeed"] == mission.cruise_speed and m["hoverSpeed"] == mission.hover_speed
    assert m["globalPlanAltitudeMode"] == 1
    assert m["plannedHomePosition"] == list(mission.home)
    assert plan["geoFence"]["version"] == 2 and plan["rallyPoints"]["version"] == 2
    assert len(m["items"]) == len(mission.items)
    for seq, (item, src) in enumerate(zip(m["items"], mission.items), start=1):
        assert item["type"] == "SimpleItem" and item["doJumpId"] == seq
        assert item["command"] == src.command and len(item["params"]) == 7
        if src.is_positional and src.frame == 3:
            assert item["AltitudeMode"] == 1
            assert item["Altitude"] == item["AMSLAltAboveTerrain"] == item["params"][6]
            assert isinstance(item["AMSLAltAboveTerrain"], (int, float))
        else:
            assert not ALT_KEYS & item.keys()
    return plan
