"""Mission Planner ``.waypoints`` files ("QGC WPL 110" text).

After the header line, one tab-separated row per item::

    seq  current  frame  command  param1  param2  param3  param4  lat  lon  alt  autocontinue

Row 0 is the planned home as Mission Planner writes it
(``0 1 0 16 0 0 0 0 lat lon alt_amsl 1``); the mission items follow with
seq = model seq + 1. Frames are stored in their float form (3 = relative
altitude), latitude and longitude with exactly 7 decimals (the int32 1e-7
degree value, so they survive unchanged), other numbers in the shortest form
that reads back to the same float. The format holds mission items only: no
fence, rally, firmware or speeds (reading gives ArduPilot, Mission Planner's
firmware, and the model's default speeds).
"""

from __future__ import annotations

import math

from ...core.jsonfields import shown
from ..item import MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, MissionItem, deg_to_e7
from ..model import Home, Mission
from .common import (
    MAX_COMMAND,
    MAX_FRAME,
    MAX_ITEMS,
    MissionFileError,
    altitude_fault,
    file_frame,
    home_fault,
    model_frame,
    param_fault,
)

HEADER = "QGC WPL 110"
_COLUMNS = ("seq", "current", "frame", "command", "param1", "param2", "param3", "param4",
            "latitude", "longitude", "altitude", "autocontinue")
_INTEGER_COLUMNS = (0, 1, 2, 3, 11)


def dumps(mission: Mission) -> str:
    """The ``.waypoints`` text of ``mission`` (which must have a home)."""
    if mission.home is None:
        raise MissionFileError("a .waypoints file needs a home position (row 0); the mission"
                               " has none")
    home = mission.home
    rows = [HEADER, "\t".join([
        "0", "1", str(MAV_FRAME_GLOBAL), str(MAV_CMD_NAV_WAYPOINT), "0", "0", "0", "0",
        _e7_text(deg_to_e7(home.lat)), _e7_text(deg_to_e7(home.lon)), _float_text(home.alt), "1",
    ])]
    for item in mission.items:
        rows.append("\t".join([
            str(item.seq + 1), str(item.current), str(file_frame(item.frame)), str(item.command),
            *(_float_text(p) for p in item.params),
            _e7_text(item.x), _e7_text(item.y), _float_text(item.z), str(item.autocontinue),
        ]))
    return "\n".join(rows) + "\n"


def loads(text: str, source: str) -> Mission:
    """Parse ``.waypoints`` text; faults raise :class:`MissionFileError` naming the line.

    Every row is checked against what ``MISSION_ITEM_INT`` can carry (see
    :mod:`.common`) before anything uses it.
    """
    lines = text.splitlines()
    if not lines or lines[0].strip().lstrip("\ufeff") != HEADER:
        first = lines[0].strip()[:40] if lines else ""
        raise MissionFileError(f"{source}: line 1: expected {HEADER!r}, got {first!r}")
    home = None
    items: list[MissionItem] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.startswith("#"):
            continue
        values = _parse_row(line, number, source)
        seq = int(values[0])
        expected = len(items) + (1 if home is not None else 0)
        if seq != expected:
            raise MissionFileError(f"{source}: line {number}: seq {seq}, expected {expected}")
        if seq == 0:
            fault = home_fault(values[8], values[9], values[10])
            if fault:
                raise MissionFileError(f"{source}: line {number}: home {fault}")
            home = Home(lat=values[8], lon=values[9], alt=values[10])
            continue
        if len(items) == MAX_ITEMS:
            raise MissionFileError(f"{source}: line {number}: more than the {MAX_ITEMS} items"
                                   " a MAVLink mission can hold")
        _check_item(values, number, source)
        items.append(MissionItem(
            seq=seq - 1, frame=model_frame(int(values[2])), command=int(values[3]),
            current=int(values[1]), autocontinue=int(values[11]),
            param1=values[4], param2=values[5], param3=values[6], param4=values[7],
            x=deg_to_e7(values[8]), y=deg_to_e7(values[9]), z=values[10],
        ))
    return Mission(items=items, home=home)


# column -> (low, high) of the integer columns, as MISSION_ITEM_INT holds them
_INTEGER_RANGES = {0: (0, MAX_ITEMS), 1: (0, 1), 2: (0, MAX_FRAME), 3: (0, MAX_COMMAND),
                   11: (0, 1)}


def _parse_row(line: str, number: int, source: str) -> list[float]:
    fields = line.split()
    if len(fields) != len(_COLUMNS):
        raise MissionFileError(
            f"{source}: line {number}: expected {len(_COLUMNS)} tab-separated values,"
            f" got {len(fields)}"
        )
    values = []
    for column, text in enumerate(fields):
        name = _COLUMNS[column]
        try:
            if column in _INTEGER_COLUMNS:
                if len(text) > 12:  # far beyond any range below, and int() is quadratic
                    raise OverflowError
                value = int(text)
                low, high = _INTEGER_RANGES[column]
                if not low <= value <= high:
                    raise OverflowError
            else:
                value = float(text)
        except ValueError:
            kind = "an integer" if column in _INTEGER_COLUMNS else "a number"
            raise MissionFileError(
                f"{source}: line {number}: {name} {shown(text)!r} is not {kind}"
            ) from None
        except OverflowError:
            low, high = _INTEGER_RANGES[column]
            raise MissionFileError(
                f"{source}: line {number}: {name} {shown(text)} is outside {low}..{high}"
            ) from None
        if column in (8, 9, 10) and not math.isfinite(value):
            raise MissionFileError(
                f"{source}: line {number}: {name} {shown(text)!r} is not finite")
        values.append(value)
    return values


def _check_item(values: list[float], number: int, source: str) -> None:
    for column in (4, 5, 6, 7):
        fault = param_fault(values[column])
        if fault:
            raise MissionFileError(f"{source}: line {number}: {_COLUMNS[column]} {fault}")
    for column, limit in ((8, 90.0), (9, 180.0)):
        if abs(values[column]) > limit:
            raise MissionFileError(f"{source}: line {number}: {values[column]} is outside"
                                   f" [-{limit:g}, {limit:g}] degrees")
    fault = altitude_fault(values[10], int(values[2]))
    if fault:
        raise MissionFileError(f"{source}: line {number}: {fault}")


def _e7_text(value: int) -> str:
    """Degrees x 1e7 as an exact decimal with 7 places."""
    sign = "-" if value < 0 else ""
    whole, fraction = divmod(abs(value), 10_000_000)
    return f"{sign}{whole}.{fraction:07d}"


def _float_text(value: float) -> str:
    """Shortest text that reads back to the same float ("nan" for NaN)."""
    return "nan" if math.isnan(value) else repr(float(value))
