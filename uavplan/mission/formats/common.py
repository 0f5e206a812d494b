"""What the mission file formats share: their error, frame and firmware conventions."""

from __future__ import annotations

from ...errors import InputError
from ..item import float_frame, int_frame


class MissionFileError(InputError):
    """A mission file is unreadable or malformed; the message names file and line or key."""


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
