"""Local ENU metres <-> WGS84 geodetic coordinates, by pymap3d.

The local frame is the scenario's: x east, y north, z up, metres, tangent to the
WGS84 ellipsoid at ``origin`` (whose ``alt`` is the height of local z = 0).
Heights are treated as ellipsoidal by pymap3d; since only differences from the
origin's height enter, the geoid-ellipsoid separation cancels over a scenario.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d


@dataclass(frozen=True)
class Origin:
    """Geodetic origin of the local frame: WGS84 degrees, altitude metres AMSL."""

    lat: float
    lon: float
    alt: float


def local2geodetic(points: np.ndarray, origin: Origin) -> np.ndarray:
    """Local ENU points (N, 3) m -> (N, 3) of latitude deg, longitude deg, altitude m."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    lat, lon, alt = pymap3d.enu2geodetic(
        points[:, 0], points[:, 1], points[:, 2], origin.lat, origin.lon, origin.alt
    )
    return np.column_stack([lat, lon, alt])


def geodetic2local(coords: np.ndarray, origin: Origin) -> np.ndarray:
    """(N, 3) of latitude deg, longitude deg, altitude m -> local ENU points (N, 3) m."""
    coords = np.atleast_2d(np.asarray(coords, dtype=float))
    east, north, up = pymap3d.geodetic2enu(
        coords[:, 0], coords[:, 1], coords[:, 2], origin.lat, origin.lon, origin.alt
    )
    return np.column_stack([east, north, up])
