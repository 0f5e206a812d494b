"""Autopilot conventions for mission items on the wire.

ArduPilot keeps its home position at mission seq 0, so a mission upload carries a
home item there and real items start at seq 1; PX4 and generic autopilots take the
first real item at seq 0. Fence and rally lists never carry a home item.

Frames go out in their float form (``MAV_FRAME_GLOBAL_RELATIVE_ALT`` 3, not the ``_INT``
6 that MAVLink deprecated in 2024), as QGroundControl sends them; what comes back is
turned into the model's ``_INT`` frames whichever form the vehicle reports.
"""

from __future__ import annotations

from dataclasses import replace

from pymavlink.dialects.v20 import common as mavlink

from ..mission.item import (
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_MISSION_TYPE_MISSION,
    MissionItem,
    deg_to_e7,
    float_frame,
    int_frame,
)
from ..mission.model import Home

AUTOPILOTS = ("ardupilot", "px4", "generic")


def autopilot_from_heartbeat(mav_autopilot: int) -> str:
    """``HEARTBEAT.autopilot`` (MAV_AUTOPILOT) → "ardupilot", "px4" or "generic"."""
    if mav_autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
        return "ardupilot"
    if mav_autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return "px4"
    return "generic"


def home_item(home: Home | None) -> MissionItem:
    """ArduPilot's seq-0 home item: absolute altitude (m AMSL); zeros when unknown."""
    if home is None:
        return MissionItem(seq=0, frame=MAV_FRAME_GLOBAL, command=MAV_CMD_NAV_WAYPOINT)
    return MissionItem(
        seq=0, frame=MAV_FRAME_GLOBAL, command=MAV_CMD_NAV_WAYPOINT,
        x=deg_to_e7(home.lat), y=deg_to_e7(home.lon), z=home.alt,
    )


def to_wire(
    items: list[MissionItem], autopilot: str, mission_type: int, home: Home | None = None,
) -> list[MissionItem]:
    """The items to send for one ``mission_type``, numbered from seq 0 on the wire.

    For ArduPilot missions a home item goes at seq 0 and the items follow from seq 1;
    the input is the model's list (seq from 0, never a home item), so there is never
    more than one home item.
    """
    typed = [replace(item, mission_type=mission_type, frame=float_frame(item.frame))
             for item in items]
    if autopilot == "ardupilot" and mission_type == MAV_MISSION_TYPE_MISSION:
        typed = [home_item(home), *typed]
    return [replace(item, seq=seq) for seq, item in enumerate(typed)]


def from_wire(
    items: list[MissionItem], autopilot: str, mission_type: int,
) -> tuple[list[MissionItem], Home | None]:
    """Split what a vehicle sent into the model's items (seq from 0) and its home.

    For ArduPilot missions seq 0 is home and is removed; otherwise home is ``None``.
    """
    home = None
    if autopilot == "ardupilot" and mission_type == MAV_MISSION_TYPE_MISSION and items:
        first, items = items[0], items[1:]
        home = Home(lat=first.lat, lon=first.lon, alt=first.z)
    return [replace(item, seq=seq, frame=int_frame(item.frame))
            for seq, item in enumerate(items)], home
