"""What the mission file formats share: their error, frame and firmware conventions."""

from __future__ import annotations

import math

from ...core.errors import InputError
from ..item import (
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    float_frame,
    int_frame,
)


class MissionFileError(InputError):
    """A mission file is unreadable or malformed; the message names file and line or key."""


# The ranges of MISSION_ITEM_INT and MISSION_COUNT, which every file is checked
# against before anything judges or sends it.
MAX_ITEMS = 65534  # per list: MISSION_COUNT is uint16, and ArduPilot adds home at seq 0
MAX_COMMAND = 65535  # command: uint16
MAX_FRAME = 255  # frame: uint8
FLOAT32_MAX = 3.4028234663852886e38  # param1..4, z: float32 on the wire
MAX_ALTITUDE = 1e6  # m: |z| of items with a global position (the scenario's coordinate bound)
HOME_ALTITUDE_RANGE = (-500.0, 10_000.0)  # m AMSL, as a scenario's origin.alt
MAX_SPEED = 1000.0  # m/s: a .plan's cruiseSpeed / hoverSpeed
GLOBAL_FRAMES = (MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL_TERRAIN_ALT,
                 MAV_FRAME_GLOBAL_INT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                 MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)


def param_fault(value: float) -> str | None:
    """Why ``value`` cannot be a MISSION_ITEM_INT param1..4 (NaN is allowed: "unchanged")."""
    if math.isnan(value):
        return None
    if not math.isfinite(value) or abs(value) > FLOAT32_MAX:
        return f"{value:g} does not fit a float32 (finite, |x| <= {FLOAT32_MAX:.4g}) or NaN"
    return None


def position_fault(lat: float, lon: float) -> str | None:
    """Why (``lat``, ``lon``) degrees cannot be an item's int32 1e-7 degree x, y."""
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return f"latitude and longitude must be numbers, got {lat:g}, {lon:g}"
    if not -90.0 <= lat <= 90.0:
        return f"latitude {lat:g} is outside [-90, 90] degrees"
    if not -180.0 <= lon <= 180.0:
        return f"longitude {lon:g} is outside [-180, 180] degrees"
    return None


def altitude_fault(z: float, frame: int) -> str | None:
    """Why ``z`` cannot be the altitude (param7) of an item in ``frame`` (file or model)."""
    if not math.isfinite(z):
        return f"altitude must be a finite number, got {z:g}"
    limit = MAX_ALTITUDE if frame in GLOBAL_FRAMES else FLOAT32_MAX
    if abs(z) > limit:
        return f"altitude {z:g} is outside [-{limit:g}, {limit:g}]"
    return None


def home_fault(lat: float, lon: float, alt: float) -> str | None:
    """Why (``lat``, ``lon``, ``alt`` m AMSL) cannot be a planned home."""
    fault = position_fault(lat, lon)
    if fault:
        return fault
    low, high = HOME_ALTITUDE_RANGE
    if not (math.isfinite(alt) and low <= alt <= high):
        return f"altitude {alt:g} m AMSL is outside [{low:g}, {high:g}]"
    return None


# MAV_AUTOPILOT values of QGC's "firmwareType"
FIRMWARE_TYPES = {"generic": 0, "ardupilot": 3, "px4": 12}
# MAV_TYPE values of QGC's "vehicleType"; reading maps every multirotor type to one
VEHICLE_TYPES = {"generic": 0, "fixedwing": 1, "multirotor": 2, "rover": 10, "vtol": 20}
_MULTIROTOR_TYPES = (2, 3, 4, 13, 14, 15)  # quad, coaxial, heli, hexa, octo, tri


# QGroundControl and Mission Planner store the float-coordinate frames, the model the
# _INT frames with the same meaning.
file_frame = float_frame
model_frame = int_frame


def firmware_name(firmware_type: int) -> str:
    """Model firmware name for a MAV_AUTOPILOT value (unknown ones are "generic")."""
    names = {value: name for name, value in FIRMWARE_TYPES.items()}
    return names.get(firmware_type, "generic")


def vehicle_name(vehicle_type: int) -> str:
    """Model vehicle name for a MAV_TYPE value (unknown ones are "generic")."""
    if vehicle_type in _MULTIROTOR_TYPES:
        return "multirotor"
    names = {value: name for name, value in VEHICLE_TYPES.items()}
    return names.get(vehicle_type, "vtol" if 19 <= vehicle_type <= 25 else "generic")


def mission_fault(mission) -> str | None:
    """Why ``mission`` (a :class:`~uavplan.mission.model.Mission`) cannot be written as a
    file the readers accept: the same ranges, checked on the model (a vehicle may send
    a NaN altitude, which no file should carry)."""
    if mission.home is not None:
        fault = home_fault(mission.home.lat, mission.home.lon, mission.home.alt)
        if fault:
            return f"home: {fault}"
    for name, items in (("mission", mission.items), ("fence", mission.fence),
                        ("rally", mission.rally)):
        if len(items) > MAX_ITEMS:
            return f"{name}: {len(items)} items, more than the {MAX_ITEMS} a file may hold"
        for item in items:
            where = f"{name} item {item.seq}"
            if not (0 <= item.command <= MAX_COMMAND and 0 <= item.frame <= MAX_FRAME):
                return f"{where}: command {item.command} / frame {item.frame} out of range"
            fault = (position_fault(item.lat, item.lon) or altitude_fault(item.z, item.frame)
                     or next(filter(None, map(param_fault, item.params)), None))
            if fault:
                return f"{where}: {fault}"
    return None
