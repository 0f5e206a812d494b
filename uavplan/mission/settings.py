"""What the user chooses about an export (``uavplan plan``'s mission options): kept apart
from :mod:`uavplan.mission.build` so that the CLI can offer the choices without importing
the MAVLink definitions."""

from __future__ import annotations

from dataclasses import dataclass

END_ACTIONS = ("rtl", "land", "loiter", "none")
FIRMWARES = ("ardupilot", "px4")
ALTITUDE_FRAMES = ("relative", "amsl", "terrain")  # --altitude-frame


@dataclass(frozen=True)
class ExportSettings:
    """How a path becomes a mission. Metres and metres per second."""

    end: str = "land"  # one of END_ACTIONS; land keeps every flown leg checked
    speed: float | None = None  # ground speed set after takeoff; None keeps the vehicle's
    acceptance_radius: float = 1.0  # waypoint param2
    tolerance: float = 1.0  # largest distance of a leg from the smoothed path
    max_items: int = 700  # mission items (home excluded); ~724 fit a 16 KB ArduPilot board
    firmware: str = "ardupilot"  # one of FIRMWARES
    track_margin: float | None = None  # m the track strays from the legs; None: firmware's
    # waypoint altitudes: relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT), amsl
    # (MAV_FRAME_GLOBAL) or terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT: above the DEM ground)
    altitude_frame: str = "relative"
