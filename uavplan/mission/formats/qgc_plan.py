"""QGroundControl ``.plan`` files (JSON, fileType "Plan", version 1; mission version 2).

Written as QGroundControl writes them: keys sorted, 4-space indent, frames in
their float form (``MAV_FRAME_GLOBAL_RELATIVE_ALT`` = 3; the model's ``_INT``
frames mean the same), ``params`` = [param1..param4, lat, lon, alt] with NaN
as ``null``, ``doJumpId`` = seq + 1, and ``Altitude``/``AltitudeMode``/
``AMSLAltAboveTerrain`` on items with a global position. ``plannedHomePosition``
is [lat, lon, alt m AMSL]. Fence circles and polygons and rally points map to
``Mission.fence`` / ``Mission.rally`` items; the file keeps polygons and circles
apart, so reading gives the polygon vertices first, then the circles, as MAVSDK
does. Only ``SimpleItem`` mission items are read; complex items (surveys,
corridors) are refused.
"""

from __future__ import annotations

import json
import math
from typing import Any

from ...core.jsonfields import FieldReader, kind, shown
from ..item import (
    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    MAV_CMD_NAV_RALLY_POINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_RALLY,
    MissionItem,
    deg_to_e7,
)
from ..model import Home, Mission
from .common import (
    FIRMWARE_TYPES,
    MAX_ALTITUDE,
    MAX_COMMAND,
    MAX_FRAME,
    MAX_ITEMS,
    MAX_SPEED,
    VEHICLE_TYPES,
    MissionFileError,
    altitude_fault,
    file_frame,
    firmware_name,
    home_fault,
    model_frame,
    param_fault,
    position_fault,
    vehicle_name,
)

# QGroundControl's AltitudeMode for a file frame
_ALTITUDE_MODE = {MAV_FRAME_GLOBAL_RELATIVE_ALT: 1, MAV_FRAME_GLOBAL: 2,
                  MAV_FRAME_GLOBAL_TERRAIN_ALT: 4}


def dumps(mission: Mission) -> str:
    """The ``.plan`` text of ``mission`` (which must have a home)."""
    if mission.home is None:
        raise MissionFileError("a .plan needs a planned home position; the mission has none")
    plan = {
        "fileType": "Plan",
        "groundStation": "QGroundControl",
        "version": 1,
        "geoFence": {**_fence_json(mission.fence), "version": 2},
        "rallyPoints": {
            "points": [[item.lat, item.lon, item.z] for item in mission.rally],
            "version": 2,
        },
        "mission": {
            "cruiseSpeed": mission.cruise_speed,
            "firmwareType": FIRMWARE_TYPES.get(mission.firmware, 0),
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": mission.hover_speed,
            "items": [_item_json(item) for item in mission.items],
            "plannedHomePosition": [mission.home.lat, mission.home.lon, mission.home.alt],
            "vehicleType": VEHICLE_TYPES.get(mission.vehicle, 0),
            "version": 2,
        },
    }
    return json.dumps(plan, indent=4, sort_keys=True, allow_nan=False) + "\n"


PLAN_VERSION = 1  # QGroundControl's current .plan "version"
MISSION_VERSION = 2  # "mission.version"
FENCE_VERSION = 2  # "geoFence.version" (version 1 held one "polygon"; not read)
RALLY_VERSION = 2  # "rallyPoints.version"


def loads(text: str, source: str) -> Mission:
    """Parse ``.plan`` text; faults raise :class:`MissionFileError` naming ``source`` and key.

    Every value is checked against what QGroundControl writes and what
    ``MISSION_ITEM_INT`` can carry (see :mod:`.common`) before anything uses it.
    """
    r = _Reader(source)
    data = r.obj(r.decode(text), "")
    if data.get("fileType") != "Plan":
        file_type = data.get("fileType")
        got = repr(shown(file_type)) if isinstance(file_type, str) else kind(file_type)
        r.fail("fileType", f"expected \"Plan\", got {got}")
    mission = r.obj(r.key(data, "mission", ""), "mission")
    r.version(data, "", PLAN_VERSION)
    r.version(mission, "mission", MISSION_VERSION)
    home = r.numbers(r.key(mission, "plannedHomePosition", "mission"),
                     "mission.plannedHomePosition", 3, nullable=True)
    fault = home_fault(*home)
    if fault:
        r.fail("mission.plannedHomePosition", fault)
    raw_items = r.key(mission, "items", "mission")
    if not isinstance(raw_items, list):
        r.fail("mission.items", "expected a list")
    r.count(raw_items, "mission.items")
    items = [r.item(raw, f"mission.items[{i}]", i) for i, raw in enumerate(raw_items)]
    fence_data = r.obj(data.get("geoFence", {"version": FENCE_VERSION}), "geoFence")
    rally_data = r.obj(data.get("rallyPoints", {"version": RALLY_VERSION}), "rallyPoints")
    r.version(fence_data, "geoFence", FENCE_VERSION)
    r.version(rally_data, "rallyPoints", RALLY_VERSION)
    return Mission(
        items=items,
        home=Home(lat=home[0], lon=home[1], alt=home[2]),
        fence=r.fence(fence_data),
        rally=r.rally(rally_data),
        firmware=firmware_name(r.integer(mission.get("firmwareType", 0),
                                         "mission.firmwareType", 0, 255)),
        vehicle=vehicle_name(r.integer(mission.get("vehicleType", 0), "mission.vehicleType",
                                       0, 255)),
        cruise_speed=r.bounded(mission.get("cruiseSpeed", Mission.cruise_speed),
                               "mission.cruiseSpeed", 0.0, MAX_SPEED, "speed (m/s)"),
        hover_speed=r.bounded(mission.get("hoverSpeed", Mission.hover_speed),
                              "mission.hoverSpeed", 0.0, MAX_SPEED, "speed (m/s)"),
    )


def _item_json(item: MissionItem) -> dict[str, Any]:
    frame = file_frame(item.frame)
    params = [item.param1, item.param2, item.param3, item.param4, item.lat, item.lon, item.z]
    saved: dict[str, Any] = {
        "autoContinue": bool(item.autocontinue),
        "command": item.command,
        "doJumpId": item.seq + 1,
        "frame": frame,
        "params": [None if math.isnan(p) else p for p in params],
        "type": "SimpleItem",
    }
    if frame in _ALTITUDE_MODE:
        saved.update({"AMSLAltAboveTerrain": None, "Altitude": item.z,
                      "AltitudeMode": _ALTITUDE_MODE[frame]})
    return saved


def _fence_json(fence: list[MissionItem]) -> dict[str, list]:
    circles, polygons = [], []
    k = 0
    while k < len(fence):
        item = fence[k]
        if item.command in (MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
            circles.append({
                "circle": {"center": [item.lat, item.lon], "radius": item.param1},
                "inclusion": item.command == MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                "version": 1,
            })
            k += 1
        elif item.command in (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                              MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
            vertices = fence[k : k + max(1, int(item.param1))]
            polygons.append({
                "inclusion": item.command == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                "polygon": [[v.lat, v.lon] for v in vertices],
                "version": 1,
            })
            k += len(vertices)
        else:
            raise MissionFileError(f"fence seq {item.seq}: command {item.command} has no"
                                   " .plan form (circles and polygons only)")
    return {"circles": circles, "polygons": polygons}


class _Reader(FieldReader):
    """The ``.plan`` schema on top of :class:`FieldReader`; faults are MissionFileError."""

    def __init__(self, source: str):
        super().__init__(source, MissionFileError)

    def version(self, data: dict, where: str, expected: int) -> None:
        value = self.integer(self.key(data, "version", where),
                             f"{where}.version" if where else "version")
        if value != expected:
            self.fail(f"{where}.version" if where else "version",
                      f"version {value} is not supported (QGroundControl writes {expected})")

    def count(self, values: list, where: str) -> None:
        if len(values) > MAX_ITEMS:
            self.fail(where, f"{len(values)} items, more than the {MAX_ITEMS} a MAVLink"
                      " mission can hold")

    def item(self, raw: Any, where: str, seq: int) -> MissionItem:
        raw = self.obj(raw, where)
        item_type = self.key(raw, "type", where)
        if item_type != "SimpleItem":
            got = repr(shown(item_type)) if isinstance(item_type, str) else kind(item_type)
            self.fail(f"{where}.type", f"{got} items are not supported (SimpleItem only)")
        params = self.numbers(self.key(raw, "params", where), f"{where}.params", 7, True)
        auto = self.key(raw, "autoContinue", where)
        if not isinstance(auto, bool):
            self.fail(f"{where}.autoContinue", f"expected true or false, got {kind(auto)}")
        frame = self.integer(self.key(raw, "frame", where), f"{where}.frame", 0, MAX_FRAME)
        command = self.integer(self.key(raw, "command", where), f"{where}.command", 0,
                               MAX_COMMAND)
        for k, value in enumerate(params[:4]):
            fault = param_fault(value)
            if fault:
                self.fail(f"{where}.params[{k}]", fault)
        lat, lon = self.coordinate(params[4:6], f"{where}.params")
        fault = altitude_fault(params[6], frame)
        if fault:
            self.fail(f"{where}.params[6]", fault)
        return MissionItem(
            seq=seq,
            frame=model_frame(frame),
            command=command,
            current=int(seq == 0),
            autocontinue=int(auto),
            param1=params[0], param2=params[1], param3=params[2], param4=params[3],
            x=lat, y=lon, z=params[6],
        )

    def coordinate(self, latlon: list[float], where: str) -> tuple[int, int]:
        fault = position_fault(*latlon)
        if fault:
            self.fail(where, fault)
        return deg_to_e7(latlon[0]), deg_to_e7(latlon[1])

    def fence(self, data: dict) -> list[MissionItem]:
        """Polygon vertices, then circles, in file order (as MAVSDK imports them)."""
        fields: list[dict] = []
        for i, raw in enumerate(self.list(data, "polygons", "geoFence")):
            where = f"geoFence.polygons[{i}]"
            vertices = self.key(self.obj(raw, where), "polygon", where)
            if not isinstance(vertices, list) or len(vertices) < 3:
                self.fail(f"{where}.polygon", "expected a list of at least 3 [lat, lon]")
            command = (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if self.flag(raw, where)
                       else MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
            for j, vertex in enumerate(vertices):
                x, y = self.coordinate(self.numbers(vertex, f"{where}.polygon[{j}]", 2,
                                                    nullable=True), f"{where}.polygon[{j}]")
                fields.append(dict(command=command, param1=float(len(vertices)), x=x, y=y))
        for i, raw in enumerate(self.list(data, "circles", "geoFence")):
            where = f"geoFence.circles[{i}]"
            circle = self.obj(self.key(self.obj(raw, where), "circle", where), f"{where}.circle")
            center = self.numbers(self.key(circle, "center", f"{where}.circle"),
                                  f"{where}.circle.center", 2, nullable=True)
            inclusion = self.flag(raw, where)
            x, y = self.coordinate(center, f"{where}.circle.center")
            radius = self.bounded(self.key(circle, "radius", f"{where}.circle"),
                                  f"{where}.circle.radius", 0.0, MAX_ALTITUDE, "radius (m)")
            command = (MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if inclusion
                       else MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
            fields.append(dict(command=command, param1=radius, x=x, y=y))
        self.count(fields, "geoFence")
        return [
            MissionItem(seq=seq, frame=MAV_FRAME_GLOBAL, current=int(seq == 0), autocontinue=0,
                        mission_type=MAV_MISSION_TYPE_FENCE, **f)
            for seq, f in enumerate(fields)
        ]

    def rally(self, data: dict) -> list[MissionItem]:
        items = []
        points = self.list(data, "points", "rallyPoints")
        self.count(points, "rallyPoints.points")
        for i, raw in enumerate(points):
            lat, lon, alt = self.numbers(raw, f"rallyPoints.points[{i}]", 3, nullable=True)
            x, y = self.coordinate([lat, lon], f"rallyPoints.points[{i}]")
            fault = altitude_fault(alt, MAV_FRAME_GLOBAL_RELATIVE_ALT)
            if fault:
                self.fail(f"rallyPoints.points[{i}][2]", fault)
            items.append(MissionItem(
                seq=i, frame=MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=MAV_CMD_NAV_RALLY_POINT,
                current=int(i == 0), autocontinue=0, x=x, y=y, z=alt,
                mission_type=MAV_MISSION_TYPE_RALLY,
            ))
        return items

    def list(self, data: dict, key: str, where: str) -> list:
        value = data.get(key, [])
        if not isinstance(value, list):
            self.fail(f"{where}.{key}", f"expected a list, got {kind(value)}")
        return value

    def flag(self, raw: dict, where: str) -> bool:
        value = self.key(raw, "inclusion", where)
        if not isinstance(value, bool):
            self.fail(f"{where}.inclusion", f"expected true or false, got {kind(value)}")
        return value

