"""Reference maths for judging mission files without uavplan's own code."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import shapely
from pymavlink import mavwp
from pymavlink.dialects.v20 import common as mavlink

A, F = 6378137.0, 1 / 298.257223563  # WGS84
E2 = F * (2 - F)


def ecef(lat: float, lon: float, h: float) -> np.ndarray:
    """Textbook geodetic (deg, deg, m) -> ECEF (m)."""
    phi, lam = math.radians(lat), math.radians(lon)
    n = A / math.sqrt(1 - E2 * math.sin(phi) ** 2)
    return np.array([(n + h) * math.cos(phi) * math.cos(lam),
                     (n + h) * math.cos(phi) * math.sin(lam),
                     (n * (1 - E2) + h) * math.sin(phi)])


def enu(lat: float, lon: float, h: float, lat0: float, lon0: float, h0: float) -> np.ndarray:
    """Textbook geodetic -> local east, north, up (m) at (lat0, lon0, h0)."""
    d = ecef(lat, lon, h) - ecef(lat0, lon0, h0)
    p, q = math.radians(lat0), math.radians(lon0)
    east = np.array([-math.sin(q), math.cos(q), 0.0])
    north = np.array([-math.sin(p) * math.cos(q), -math.sin(p) * math.sin(q), math.cos(p)])
    up = np.array([math.cos(p) * math.cos(q), math.cos(p) * math.sin(q), math.sin(p)])
    return np.array([east @ d, north @ d, up @ d])


def local(lat: float, lon: float, h: float, lat0: float, lon0: float, h0: float) -> np.ndarray:
    """The scenario frame uavplan.world.geodesy documents, rebuilt from the textbook: x, y the
    east and north ENU coordinates of the point's foot at the origin's altitude h0, z the
    altitude above h0 (m)."""
    east, north, _ = enu(lat, lon, h0, lat0, lon0, h0)
    return np.array([east, north, h - h0])


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance (m) from point ``p`` to the segment a-b: project, clamp, measure."""
    ab = b - a
    denominator = float(ab @ ab)
    t = 0.0 if denominator == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denominator))
    return float(np.linalg.norm(a + t * ab - p))


def file_geodetic_legs(path, suffix) -> np.ndarray:
    """Flown polyline (m, 3) of latitude deg, longitude deg, altitude m AMSL read from a
    .plan with json or a .waypoints with pymavlink.

    Our missions fly: home (ground) -> straight up to the takeoff altitude -> every
    positional item in order; a LAND item adds the descent at its position.
    """
    if suffix == ".plan":
        doc = json.loads(path.read_text())["mission"]
        home = doc["plannedHomePosition"]
        rows = [(it["command"], it["frame"], *it["params"][4:7]) for it in doc["items"]]
    else:
        loader = mavwp.MAVWPLoader()
        loader.load(str(path))
        first, *items = loader.wpoints
        home = [first.x, first.y, first.z]
        rows = [(w.command, w.frame, w.x, w.y, w.z) for w in items]
    points = [tuple(home)]
    rows_alt = [0.0]  # relative altitude of the last position
    for command, frame, lat, lon, alt in rows:
        if frame != mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT:
            assert command in (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                               mavlink.MAV_CMD_DO_CHANGE_SPEED)
            continue
        if command == mavlink.MAV_CMD_NAV_TAKEOFF:
            points.append((home[0], home[1], home[2] + alt))
        if command == mavlink.MAV_CMD_NAV_LAND:
            points.append((lat, lon, home[2] + rows_alt[-1]))
        points.append((lat, lon, home[2] + alt))
        rows_alt.append(alt)
    return np.array(points, dtype=float)


def file_legs(path, suffix, origin: dict):
    """:func:`file_geodetic_legs` in the scenario's local frame (m, :func:`local`)."""
    return np.array([local(lat, lon, alt, origin["lat"], origin["lon"], origin["alt"])
                     for lat, lon, alt in file_geodetic_legs(path, suffix)])


def leg_clearance(path: Path, scenario: dict) -> float:
    """Smallest distance (m) of the file's flown legs from any zone's surface."""
    legs = file_legs(path, path.suffix, scenario["origin"])
    return min(point_segment_distance(np.array(zone["center"], float), a, b) - zone["radius"]
               for a, b in zip(legs[:-1], legs[1:], strict=True) for zone in scenario["nfz"])


def column_at(lat, lon, origin):
    """Local (x, y) of the geodetic vertical through (lat, lon): in the scenario frame
    (:func:`local`) that vertical is the local vertical, the same x, y at every height."""
    return local(lat, lon, origin["alt"], origin["lat"], origin["lon"], origin["alt"])[:2]


def fence_gaps(doc: dict, legs: np.ndarray, origin: dict) -> list[float]:
    """Each written fence's least plan-view distance (m) from the polyline ``legs``
    (local frame; shapely, exact per segment): negative for a circle a leg enters, 0 for a
    polygon a leg touches or crosses. The column is where the autopilot enforces it, the
    geodetic vertical over the fence's latitudes and longitudes."""
    path = shapely.LineString(legs[:, :2])
    fence = doc.get("geoFence", {"circles": [], "polygons": []})
    gaps = []
    for circle in fence["circles"]:
        centre = shapely.Point(column_at(*circle["circle"]["center"], origin))
        gaps.append(float(shapely.distance(centre, path)) - circle["circle"]["radius"])
    for polygon in fence["polygons"]:
        ring = [column_at(lat, lon, origin) for lat, lon in polygon["polygon"]]
        gaps.append(float(shapely.distance(shapely.Polygon(ring), path)))
    return gaps
