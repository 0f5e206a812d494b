"""What an autopilot keeps of a mission item: the read-back a verified upload must match.

Measured by uploading items to ArduPilot Copter SITL (upstream 90700977c5, 2025-10) and
PX4 v1.16.0 SITL and reading them back; ``tests/test_sitl_upload.py`` keeps it true.

* Every autopilot: floats travel as float32; ``current`` is the vehicle's own state, not
  the mission's; a frame and its ``_INT`` twin mean the same and either may come back
  (ArduPilot answers 3 for 6, PX4 5 for 0); an item without a position
  (``MAV_FRAME_MISSION``: ``DO_*``, ``RETURN_TO_LAUNCH``) keeps no frame; fence and rally
  items keep no ``autocontinue``.
* ArduPilot: altitudes in whole centimetres, truncated (``int32(float32(z) * 100)``);
  ``NAV_WAYPOINT`` keeps its hold time (param1) in whole seconds and not params 2-4
  (Copter's acceptance radius is ``WPNAV_RADIUS``); ``NAV_TAKEOFF`` drops param4 and
  ``NAV_LAND`` reports param4 as 1.
* PX4: ``NAV_WAYPOINT`` drops param3 (pass-through radius).

Anything else must come back equal: latitude and longitude exactly (int32 1e-7 deg),
altitude within :data:`ALT_TOLERANCE` after the autopilot's own rounding, params within
:data:`PARAM_TOLERANCE` (relative; NaN equals NaN).

How much fence each keeps (:data:`FENCE_STORES`), measured on the same SITLs by
``scripts/sitl_fence_capacity.py`` (uploads of growing fences, each read back):

* ArduPilot Copter: at most 70 items (a larger ``MISSION_COUNT`` is
  ``MAV_MISSION_NO_SPACE``, "Only 70 items are supported": the fence storage's size / 8)
  in 560 bytes of fence storage (Copter's ``StorageFence`` areas on boards of 16 KB and
  more, 48 + 256 + 256), counted as AC_PolyFence_loader stores them: a 4-byte header,
  13 bytes per circle, 2 + 8 per vertex for each polygon and a 1-byte end marker. So
  42 circles fit and 43 do not, one polygon of 69 vertices fits and of 70 does not, a
  61-gon with 5 circles (560 bytes) fits. A larger fence is refused after its last item
  (``MAV_MISSION_ERROR``, "Fence exceeds storage size") and the earlier fence stays;
  but one that fits only without its end marker (561 bytes here) is accepted by the
  firmware's own check and the SITL then stops answering (it dumps core). A polygon has
  at most 255 vertices (uint8 count). Boards with the fence on the SD card
  (``BRD_SD_FENCE``) hold more, 4 KB boards far less.
* PX4: at most 64 items, polygon vertices and circles alike (dataman's fence points); a
  larger ``MISSION_COUNT`` is ``MAV_MISSION_NO_SPACE`` and the earlier fence stays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..mission.item import (
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_MISSION,
    MAV_MISSION_TYPE_MISSION,
    MissionItem,
    int_frame,
)

ALT_TOLERANCE = 1e-3  # m, after the autopilot's rounding; well inside the 2 cm export margin
PARAM_TOLERANCE = 1e-6  # relative: float32 keeps ~7 significant digits
FIELDS = (
    "frame", "command", "autocontinue", "param1", "param2", "param3", "param4",
    "x", "y", "z",
)
_DROPPED = {  # params an autopilot does not keep, per command
    "ardupilot": {
        MAV_CMD_NAV_TAKEOFF: ("param4",),
        MAV_CMD_NAV_WAYPOINT: ("param2", "param3", "param4"),
        MAV_CMD_NAV_LAND: ("param4",),
    },
    "px4": {MAV_CMD_NAV_WAYPOINT: ("param3",)},
}


def stored(item: MissionItem, autopilot: str) -> MissionItem:
    """``item`` rounded as ``autopilot`` stores it (ArduPilot: centimetre altitude and whole
    seconds of hold); the fields it does not keep are left as they are."""
    if autopilot != "ardupilot":
        return item
    z = item.z
    if item.frame != MAV_FRAME_MISSION and math.isfinite(z):
        z = math.trunc(float(np.float32(z) * np.float32(100.0))) / 100.0
    hold = item.param1
    if item.command == MAV_CMD_NAV_WAYPOINT and math.isfinite(hold):
        hold = float(math.trunc(hold))
    return replace(item, z=z, param1=hold)


def kept_fields(item: MissionItem, autopilot: str, mission_type: int) -> tuple[str, ...]:
    """The fields of ``item`` that ``autopilot`` keeps and a read-back must match."""
    dropped = set(_DROPPED.get(autopilot, {}).get(item.command, ()))
    if item.frame == MAV_FRAME_MISSION:
        dropped.add("frame")
    if mission_type != MAV_MISSION_TYPE_MISSION:
        dropped.add("autocontinue")
    return tuple(name for name in FIELDS if name not in dropped)


def differences(
    sent: MissionItem, vehicle: MissionItem, autopilot: str, mission_type: int,
) -> list[str]:
    """``field sent→vehicle`` for each field the vehicle should hold but does not."""
    expected = stored(sent, autopilot)
    return [
        f"{name} {getattr(sent, name)!r}→{getattr(vehicle, name)!r}"
        for name in kept_fields(sent, autopilot, mission_type)
        if not _same(name, getattr(expected, name), getattr(vehicle, name))
    ]


def _same(name: str, ours: float, theirs: float) -> bool:
    if name == "frame":
        return int_frame(int(ours)) == int_frame(int(theirs))
    if name == "z":
        return _close(ours, theirs, ALT_TOLERANCE)
    if name.startswith("param"):
        return _close(ours, theirs, PARAM_TOLERANCE * max(1.0, abs(ours)))
    return ours == theirs


def _close(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol


@dataclass(frozen=True)
class FenceStore:
    """How much fence an autopilot keeps: items, bytes of storage and vertices per polygon."""

    name: str  # as a message names it: "ArduPilot Copter"
    max_items: int
    max_bytes: int | None = None  # ArduPilot's fence storage; None: items are the limit
    max_vertices: int | None = None  # per polygon

    def needs(self, polygons: Sequence[int], circles: int) -> tuple[int, int]:
        """(items, bytes) a fence of polygons with these vertex counts and ``circles``
        circles takes (bytes in ArduPilot's encoding; 0 where bytes are not the limit)."""
        items = sum(polygons) + circles
        if self.max_bytes is None:
            return items, 0
        return items, 5 + 13 * circles + sum(2 + 8 * n for n in polygons)

    def holds(self, polygons: Sequence[int], circles: int) -> bool:
        """Whether that fence fits."""
        if self.max_vertices is not None and any(n > self.max_vertices for n in polygons):
            return False
        items, size = self.needs(polygons, circles)
        return items <= self.max_items and (self.max_bytes is None or size <= self.max_bytes)

    def limit(self) -> str:
        """What it holds, e.g. "at most 70 fence items in 560 bytes"."""
        size = f" in {self.max_bytes} bytes" if self.max_bytes is not None else ""
        return f"at most {self.max_items} fence items{size}"

    def usage(self, fence: Sequence[MissionItem]) -> str:
        """What ``fence`` (exclusion/inclusion items) takes, e.g. "64 items, 836 bytes"."""
        items, size = self.needs(*fence_shapes(fence))
        return f"{items} items" + (f", {size} bytes" if self.max_bytes is not None else "")


FENCE_STORES = {
    "ardupilot": FenceStore("ArduPilot Copter", max_items=70, max_bytes=560, max_vertices=255),
    "px4": FenceStore("PX4", max_items=64),
}
_VERTICES = (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION)


def fence_shapes(fence: Sequence[MissionItem]) -> tuple[list[int], int]:
    """The vertex count of each polygon in ``fence`` and the number of other items."""
    polygons: list[int] = []
    others = 0
    left = 0
    for item in fence:
        if item.command not in _VERTICES:
            others += 1
            left = 0
        elif left == 0:
            polygons.append(max(1, int(item.param1)))
            left = polygons[-1] - 1
        else:
            left -= 1
    return polygons, others
