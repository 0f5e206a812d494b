"""The mission model: one typed item mirroring MAVLink ``MISSION_ITEM_INT``."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

from pymavlink.dialects.v20 import common as mavlink

# Enum values used across the package, named as in the MAVLink common dialect.
MAV_FRAME_GLOBAL = mavlink.MAV_FRAME_GLOBAL
MAV_FRAME_MISSION = mavlink.MAV_FRAME_MISSION
MAV_FRAME_GLOBAL_RELATIVE_ALT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
MAV_FRAME_GLOBAL_INT = mavlink.MAV_FRAME_GLOBAL_INT
MAV_FRAME_GLOBAL_TERRAIN_ALT = mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT
MAV_FRAME_GLOBAL_TERRAIN_ALT_INT = mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
TERRAIN_FRAMES = frozenset({MAV_FRAME_GLOBAL_TERRAIN_ALT, MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
MAV_CMD_NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
MAV_CMD_NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
MAV_CMD_NAV_LAND = mavlink.MAV_CMD_NAV_LAND
MAV_CMD_NAV_RETURN_TO_LAUNCH = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
MAV_CMD_NAV_LOITER_UNLIM = mavlink.MAV_CMD_NAV_LOITER_UNLIM
MAV_CMD_NAV_LOITER_TURNS = mavlink.MAV_CMD_NAV_LOITER_TURNS
MAV_CMD_NAV_LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
MAV_CMD_NAV_LOITER_TO_ALT = mavlink.MAV_CMD_NAV_LOITER_TO_ALT
MAV_CMD_NAV_DELAY = mavlink.MAV_CMD_NAV_DELAY
MAV_CMD_NAV_LAST = mavlink.MAV_CMD_NAV_LAST
MAV_CMD_DO_JUMP = mavlink.MAV_CMD_DO_JUMP
MAV_CMD_DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
MAV_CMD_NAV_RALLY_POINT = mavlink.MAV_CMD_NAV_RALLY_POINT
MAV_MISSION_TYPE_MISSION = mavlink.MAV_MISSION_TYPE_MISSION
MAV_MISSION_TYPE_FENCE = mavlink.MAV_MISSION_TYPE_FENCE
MAV_MISSION_TYPE_RALLY = mavlink.MAV_MISSION_TYPE_RALLY


# The float-coordinate frames and their _INT twins mean the same; MAVLink's common.xml
# deprecated the _INT ones in 2024. Files and the wire carry the float frames (as
# QGroundControl does), the model the _INT frames; vehicles report either.
_INT_FRAME = {
    MAV_FRAME_GLOBAL: MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT: MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
_FLOAT_FRAME = {int_frame: float_frame for float_frame, int_frame in _INT_FRAME.items()}


def int_frame(frame: int) -> int:
    """``frame`` as its ``_INT`` twin (3 → 6, 0 → 5, 10 → 11); others unchanged."""
    return _INT_FRAME.get(frame, frame)


def float_frame(frame: int) -> int:
    """``frame`` as its float twin (6 → 3, 5 → 0, 11 → 10); others unchanged."""
    return _FLOAT_FRAME.get(frame, frame)


@dataclass(frozen=True)
class MissionItem:
    """One ``MISSION_ITEM_INT``.

    ``x``/``y`` are latitude/longitude in degrees × 1e7 (int32); ``z`` is altitude
    in metres in ``frame`` (relative to home for ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``).
    ``param1``–``param4`` are command-specific (NaN means "unchanged/default").
    """

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = field(default=MAV_MISSION_TYPE_MISSION)

    @classmethod
    def from_attributes(cls, source: object) -> MissionItem:
        """An item from any object with ``MISSION_ITEM_INT``'s field names as attributes
        (a pymavlink message, a MAVSDK ``MissionRaw.MissionItem``)."""
        return cls(**{f.name: getattr(source, f.name) for f in fields(cls)})

    def as_fields(self) -> dict[str, int | float]:
        """The ``MISSION_ITEM_INT`` fields by name, e.g. for MAVSDK's item constructor."""
        return asdict(self)

    @property
    def lat(self) -> float:
        """Latitude, degrees."""
        return self.x / 1e7

    @property
    def lon(self) -> float:
        """Longitude, degrees."""
        return self.y / 1e7

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.param1, self.param2, self.param3, self.param4)

    def same_as(self, other: MissionItem, alt_tol: float = 1e-3, param_tol: float = 1e-6) -> bool:
        """Equal as ``MISSION_ITEM_INT``: ints exact, altitude within ``alt_tol`` m,
        params within ``param_tol`` relative (float32 precision), NaN == NaN."""
        ints = ("seq", "frame", "command", "autocontinue", "x", "y", "mission_type")
        if any(getattr(self, k) != getattr(other, k) for k in ints):
            return False
        pairs = [(self.z, other.z, alt_tol)] + [
            (a, b, param_tol * max(1.0, abs(a)))
            for a, b in zip(self.params, other.params, strict=True)
        ]
        return all(_close(a, b, tol) for a, b, tol in pairs)


def deg_to_e7(degrees: float) -> int:
    """Degrees → int32 degrees × 1e7, rounded to nearest."""
    return int(round(degrees * 1e7))


def _close(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol
