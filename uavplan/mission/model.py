"""A mission as files and vehicles hold it: home, mission items, fence and rally items."""

from __future__ import annotations

from dataclasses import dataclass, field

from .item import MissionItem


@dataclass(frozen=True)
class Home:
    """Planned home position: WGS84 degrees and metres AMSL."""

    lat: float
    lon: float
    alt: float


@dataclass
class Mission:
    """Items in flight order, seq from 0, without the home item.

    ``items`` have ``mission_type`` MISSION, ``fence`` FENCE, ``rally`` RALLY.
    The ArduPilot convention of a home item at seq 0 is applied only on the wire
    (by the uploader) and in ``.waypoints`` row 0, never stored here.
    """

    items: list[MissionItem]
    home: Home | None = None
    fence: list[MissionItem] = field(default_factory=list)
    rally: list[MissionItem] = field(default_factory=list)
    firmware: str = "ardupilot"  # "ardupilot" | "px4" | "generic"
    vehicle: str = "multirotor"
    cruise_speed: float = 15.0  # m/s
    hover_speed: float = 5.0  # m/s
