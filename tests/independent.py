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


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance (m) from point ``p`` to the segment a-b: project, clamp, measure."""
    ab = b - a
    denominator = float(ab @ ab)
    t = 0.0 if denominator == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denominator))
    return float(np.linalg.norm(a + t * ab - p))


def file_legs(path, suffix, origin: dict):
    """Flown polyline (local ENU m) read from a .plan with json or a .waypoints with pymavlink.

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
    def local(lat, lon, alt):
        return enu(lat, lon, alt, origin["lat"], origin["lon"], origin["alt"])

    points = [local(*home)]
    rows_alt = [0.0]  # relative altitude of the last position
    for command, frame, lat, lon, alt in rows:
        if frame != mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT:
            assert command in (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                               mavlink.MAV_CMD_DO_CHANGE_SPEED)
            continue
        if command == mavlink.MAV_CMD_NAV_TAKEOFF:
            points.append(local(home[0], home[1], home[2] + alt))
        if command == mavlink.MAV_CMD_NAV_LAND:
            points.append(local(lat, lon, home[2] + rows_alt[-1]))
        points.append(local(lat, lon, home[2] + alt))
        rows_alt.append(alt)
    return np.array(points)


def leg_clearance(path: Path, scenario: dict) -> float:
    """Smallest distance (m) of the file's flown legs from any zone's surface."""
    legs = file_legs(path, path.suffix, scenario["origin"])
    return min(point_segment_distance(np.array(zone["center"], float), a, b) - zone["radius"]
               for a, b in zip(legs[:-1], legs[1:], strict=True) for zone in scenario["nfz"])


def column_at(lat, lon, z, origin):
    """Local (x, y) of the geodetic vertical through (lat, lon) at local height ``z``."""
    h = origin["alt"]
    for _ in range(4):
        p = enu(lat, lon, h, origin["lat"], origin["lon"], origin["alt"])
        h -= p[2] - z
    return p[:2]


def _height_bands(legs: np.ndarray) -> dict[float, list]:
    """The legs cut into pieces by 1 m height bands: {band height: [shapely 2D segments]}."""
    bands: dict[float, list] = {}
    for a, b in zip(legs[:-1], legs[1:], strict=True):
        low, high = sorted((a[2], b[2]))
        for z in range(round(low), round(high) + 1):
            if b[2] == a[2]:
                t0, t1 = 0.0, 1.0
            else:
                t0, t1 = sorted(((z - 0.5 - a[2]) / (b[2] - a[2]),
                                 (z + 0.5 - a[2]) / (b[2] - a[2])))
                t0, t1 = max(t0, 0.0), min(t1, 1.0)
            if t0 <= t1:
                p, q = a + t0 * (b - a), a + t1 * (b - a)
                bands.setdefault(float(z), []).append(shapely.LineString([p[:2], q[:2]]))
    return bands


def _column(lat: float, lon: float, origin: dict) -> tuple[np.ndarray, np.ndarray]:
    """The geodetic vertical through (lat, lon) in local x, y: (at z = 0, per metre of z).
    It is a straight line in ECEF, so in ENU too: two points give it exactly."""
    ground, high = column_at(lat, lon, 0.0, origin), column_at(lat, lon, 100.0, origin)
    return ground, (high - ground) / 100.0


def fence_gaps(doc: dict, legs: np.ndarray, origin: dict) -> list[float]:
    """Each written fence's least plan-view distance (m) from the polyline ``legs``
    (local ENU; shapely, exact per segment): negative for a circle a leg enters, 0 for a
    polygon a leg touches or crosses. The column is taken where the autopilot enforces
    it, the geodetic vertical over its latitudes and longitudes, at the legs' heights in
    1 m bands (40 km out the column leans 6 mm per metre of height)."""
    bands = _height_bands(legs)
    fence = doc.get("geoFence", {"circles": [], "polygons": []})
    gaps = []
    for circle in fence["circles"]:
        ground, lean = _column(*circle["circle"]["center"], origin)
        gap = min(float(shapely.distance(shapely.Point(ground + z * lean), pieces).min())
                  for z, pieces in bands.items())
        gaps.append(gap - circle["circle"]["radius"])
    for polygon in fence["polygons"]:
        columns = [_column(lat, lon, origin) for lat, lon in polygon["polygon"]]
        ground = np.array([c[0] for c in columns])
        lean = np.array([c[1] for c in columns])
        gaps.append(min(float(shapely.distance(shapely.Polygon(ground + z * lean), pieces).min())
                        for z, pieces in bands.items()))
    return gaps
