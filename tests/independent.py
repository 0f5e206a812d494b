"""Reference maths for judging mission files without uavplan's own code."""

from __future__ import annotations

import math

import numpy as np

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
