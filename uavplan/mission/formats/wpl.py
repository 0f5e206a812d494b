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

from ..item import MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, MissionItem, deg_to_e7
from ..model import Home, Mission
from .common import MissionFileError, file_frame, model_frame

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
    """Parse ``.waypoints`` text; faults raise :class:`MissionFileError` naming the line."""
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
            home = Home(lat=values[8], lon=values[9], alt=values[10])
            continue
        items.append(MissionItem(
            seq=seq - 1, frame=model_frame(int(values[2])), command=int(values[3]),
            current=int(values[1]), autocontinue=int(values[11]),
            param1=values[4], param2=values[5], param3=values[6], param4=values[7],
            x=_e7(values[8], number, source, 90.0), y=_e7(values[9], number, source, 180.0),
            z=values[10],
        ))
    return Mission(items=items, home=home)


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
            value = int(text) if column in _INTEGER_COLUMNS else float(text)
        except ValueError:
            kind = "an integer" if column in _INTEGER_COLUMNS else "a number"
            raise MissionFileError(
                f"{source}: line {number}: {name} {text!r} is not {kind}"
            ) from None
        if column in (8, 9, 10) and not math.isfinite(value):
            raise MissionFileError(f"{source}: line {number}: {name} {text!r} is not finite")
        values.append(value)
    return values


def _e7(degrees: float, number: int, source: str, limit: float) -> int:
    if abs(degrees) > limit:
        raise MissionFileError(
            f"{source}: line {number}: {degrees} is outside [-{limit:g}, {limit:g}] degrees"
        )
    return deg_to_e7(degrees)


def _e7_text(value: int) -> str:
    """Degrees x 1e7 as an exact decimal with 7 places."""
    sign = "-" if value < 0 else ""
    whole, fraction = divmod(abs(value), 10_000_000)
    return f"{sign}{whole}.{fraction:07d}"


def _float_text(value: float) -> str:
    """Shortest text that reads back to the same float ("nan" for NaN)."""
    return "nan" if math.isnan(value) else repr(float(value))
