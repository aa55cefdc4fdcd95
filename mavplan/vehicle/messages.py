"""Why an upload failed, in one line: the refused item, the vehicle's words, the fix.

:class:`Failure` is what one upload (or its verification) of one list ended with; the
functions turn it into the sentence ``mavplan upload`` prints (``docs/upload.md``, Errors).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..mission.items import FRAME_MISSION, MissionItem
from .echo import FENCE, LIST_NAMES, MISSION, RALLY, mavlink_name

# Answers that a retry cannot change (MAVSDK's result names): the vehicle refuses these items.
REFUSALS = frozenset({"TOO_MANY_MISSION_ITEMS", "UNSUPPORTED", "DENIED", "INVALID_ARGUMENT"})
# MAV_MISSION_RESULT (common.xml): what the vehicle said, in words, and which are refusals.
ACK_WORDS = {
    1: "generic error",
    2: "coordinate frame not supported",
    3: "command not supported",
    4: "no space for the items",
    5: "a parameter is invalid",
    6: "param1 is invalid",
    7: "param2 is invalid",
    8: "param3 is invalid",
    9: "param4 is invalid",
    10: "x / latitude is invalid",
    11: "y / longitude is invalid",
    12: "param7 / altitude is invalid",
    13: "item out of sequence",
    14: "not accepting missions from this ground station",
    15: "operation cancelled",
}
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_DENIED = 14
REFUSED_ACKS = frozenset({2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14})


@dataclass(frozen=True)
class Failure:
    """Why one upload, or its verification, of one list failed."""

    reason: str  # MissionRawResult name, or what the verification found
    ack: int | None = None  # MISSION_ACK error type the vehicle answered, if one was heard
    seq: int | None = None  # highest item the vehicle had asked for when it answered
    supported: int | None = None  # item limit the vehicle stated (STATUSTEXT), if any
    booting: bool = False  # NO_SPACE while the heartbeat says BOOT / CALIBRATING
    mismatch: bool = False  # the upload went through but the vehicle holds something else

    @property
    def refused(self) -> bool:
        """A retry cannot change this answer (a vehicle that stores a field differently
        stores it so again)."""
        if self.mismatch:
            return True
        if self.ack is not None:
            return self.ack in REFUSED_ACKS
        return self.reason in REFUSALS

    @property
    def no_space(self) -> bool:
        return self.ack == MAV_MISSION_NO_SPACE or self.reason == "TOO_MANY_MISSION_ITEMS"


def refusal_reason(reason: str, items: list[MissionItem], firmware: str, name: str) -> str:
    """A one-line account of a refused upload, naming the first item the vehicle cannot take
    where the dialect rules (survey-mavlink-notes §C.3) tell which one it is."""
    if reason == "TOO_MANY_MISSION_ITEMS":
        return (
            f"the vehicle has no room for {len(items)} {name} items (NO_SPACE); split the "
            "area into smaller surveys, or fly higher / with less overlap for fewer sweeps"
        )
    for seq, it in enumerate(items):
        if firmware == "px4" and not it.is_positional and it.frame != FRAME_MISSION:
            return (f"the vehicle refused the {name} ({reason}): item {seq} (command {it.command}) "
                    f"is in frame {it.frame}, PX4 takes commands without a position only in "
                    "frame 2; re-plan or re-save the file for px4")  # fmt: skip
        if firmware == "px4" and it.frame in (10, 11):
            return (f"the vehicle refused the {name} ({reason}): item {seq} (command {it.command}) "
                    "uses a terrain frame, which PX4 rejects")  # fmt: skip
    return (f"the vehicle refused the {name} ({reason}); mavplan cannot tell which item: check the "
            "commands and frames this firmware supports")  # fmt: skip


def _fix_for(failure: Failure, item: MissionItem) -> str:
    cmd = mavlink_name("MAV_CMD", item.command)
    ack = failure.ack
    if ack == 2:
        frame = mavlink_name("MAV_FRAME", item.frame)
        return (f"this vehicle does not take {cmd} in frame {frame}: plan or re-save the file "
                "for its firmware (--firmware px4|ardupilot)")  # fmt: skip
    if ack == 3:
        return (f"this vehicle does not support {cmd}: plan for its firmware "
                "(--firmware px4|ardupilot) or leave the command out")  # fmt: skip
    if ack is not None and 6 <= ack <= 12:
        values = (*item.params, item.lat, item.lon, item.alt)
        names = ("param1", "param2", "param3", "param4", "latitude", "longitude", "altitude")
        k = ack - 6
        return (f"{names[k]} = {values[k]:g} is out of range for this vehicle: change the "
                "planning option that sets it, or check the vehicle's parameters")  # fmt: skip
    if ack == MAV_MISSION_DENIED:
        return ("the vehicle takes no mission now (another ground station may be uploading, "
                "or it is flying the mission): wait or disconnect the other one, then upload "
                "again")  # fmt: skip
    return "check the item's command, frame and parameters against the firmware's documentation"


def _no_room_fix(kind: int) -> str:
    return {
        MISSION: "split the area into smaller surveys, or fly higher / with less overlap for "
        "fewer sweeps",
        FENCE: "simplify the obstacles and no-fly zones (fewer vertices) or upload with --no-fence",
        RALLY: "use fewer rally points or upload with --no-rally",
    }[kind]


def no_room_message(failure: Failure, items: list[MissionItem], kind: int, home_first: bool) -> str:
    """NO_SPACE in the user's count of items (an ArduPilot mission's home item, seq 0, is not
    one of the plan's): "the vehicle holds fewer than N …; re-plan with fewer items: …"."""
    home = 1 if home_first and kind == MISSION else 0
    n = len(items) - home
    noun = {MISSION: "mission items", FENCE: "geofence items", RALLY: "rally points"}[kind]
    besides = " besides its home" if home else ""
    if failure.supported is not None:
        room = f" (it holds at most {failure.supported - home}{besides})"
    elif failure.seq is not None and 0 < failure.seq < len(items):
        room = (f" (it ran out of room at {LIST_NAMES[kind]} item {failure.seq}: it holds at most "
                f"{failure.seq - home}{besides})")  # fmt: skip
    else:
        room = " (NO_SPACE; it did not say how many it holds)"
    return f"the vehicle holds fewer than {n} {noun}{room}; re-plan with fewer items: " \
           f"{_no_room_fix(kind)}"  # fmt: skip


def failure_message(failure: Failure, items: list[MissionItem], kind: int, firmware: str) -> str:
    """One line on a refused upload: the item and command the vehicle refused (the highest seq
    it had requested, :mod:`.link_watch`), the reason in words and the fix; for NO_SPACE the
    vehicle's limit where it stated one. ``firmware`` is the dialect ``items`` are in
    (ArduPilot: seq 0 is the home)."""
    name = LIST_NAMES[kind]
    if failure.mismatch:
        return f"the vehicle does not hold the {name} that was sent: {failure.reason}"
    if failure.no_space:
        return no_room_message(failure, items, kind, home_first=firmware == "ardupilot")
    if failure.ack == MAV_MISSION_DENIED and failure.seq is None:
        return (f"the vehicle refused the {name} (MAV_MISSION_DENIED): it takes no mission now "
                "(another ground station may be uploading, or it is flying the mission); wait "
                "or disconnect the other one, then upload again")  # fmt: skip
    if failure.ack is not None and failure.seq is not None and 0 <= failure.seq < len(items):
        item = items[failure.seq]
        ack_name = mavlink_name("MAV_MISSION_RESULT", failure.ack, prefix="")
        return (f"the vehicle refused {name} item {failure.seq} "
                f"({mavlink_name('MAV_CMD', item.command)}): {ACK_WORDS.get(failure.ack, '?')} "
                f"({ack_name}); {_fix_for(failure, item)}")  # fmt: skip
    return refusal_reason(failure.reason, items, firmware, name)
